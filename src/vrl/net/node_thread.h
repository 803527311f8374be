#pragma once
// A node served on its own thread, for tests and benchmarks that need the nodes in one
// process (vrl node runs the same serve loop as a process).

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "vrl/experiment/config.h"
#include "vrl/net/nodes.h"
#include "vrl/net/transport.h"

namespace vrl::net {

/// Builds the node for `role` (robot, device, virtual or tracker). Throws core::InputError for
/// another role.
/// `robot_model_path` is the robot's own arm.model_path (empty: the bundled model).
std::unique_ptr<NodeLogic> make_node(pb::Role role, const experiment::NetParams& local, EventLog& log,
                                     const std::string& robot_model_path = {});

class NodeThread {
 public:
  /// Binds `host:port` (port 0: ephemeral) and starts serving. Events go to the log only
  /// when `echo` is true.
  NodeThread(pb::Role role, const experiment::NetParams& local, const ServerSecurity& sec = {}, int port = 0,
             bool echo = false);
  /// Ends the serve loop and joins the thread.
  ~NodeThread();
  NodeThread(const NodeThread&) = delete;
  NodeThread& operator=(const NodeThread&) = delete;

  const std::string& endpoint() const { return endpoint_; }
  /// The port bound.
  int port() const;
  /// Ends the serve loop: from outside, the node is gone.
  void quit();
  /// The node's state as last reported.
  std::string state() const;
  /// The loop's counters; complete once quit() returned.
  ServeStats stats() const;
  /// Clients refused by CURVE so far (call from the thread that owns the NodeThread).
  std::uint64_t refused_clients() const { return server_ ? server_->refused_clients() : refused_.load(); }
  EventLog& log() { return log_; }

 private:
  std::unique_ptr<zmq::context_t> ctx_;
  EventLog log_;
  std::unique_ptr<NodeLogic> node_;
  std::unique_ptr<Server> server_;
  std::string endpoint_;
  std::atomic<std::uint64_t> refused_{0};
  std::atomic<bool> quit_{false};
  mutable std::mutex mu_;
  std::string state_;
  ServeStats stats_;
  std::thread thread_;
};

}  // namespace vrl::net
