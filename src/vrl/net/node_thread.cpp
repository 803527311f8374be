#include "vrl/net/node_thread.h"

#include "vrl/core/check.h"

namespace vrl::net {

std::unique_ptr<NodeLogic> make_node(pb::Role role, const experiment::NetParams& local, EventLog& log,
                                     const std::string& robot_model_path) {
  switch (role) {
    case pb::ROBOT: return std::make_unique<RobotNode>(local, log, robot_model_path);
    case pb::DEVICE: return std::make_unique<DeviceNode>(log);
    case pb::VIRTUAL: return std::make_unique<VirtualNode>(log);
    case pb::TRACKER: return std::make_unique<TrackerNode>(log);
    default: break;
  }
  throw core::InputError("no node plays the role '" + std::string(role_name(role)) +
                         "' in this build (robot, device, virtual, tracker)");
}

NodeThread::NodeThread(pb::Role role, const experiment::NetParams& local, const ServerSecurity& sec, int port,
                       bool echo)
    : ctx_(std::make_unique<zmq::context_t>(1)), log_(std::string(role_name(role))) {
  log_.set_echo(echo);
  node_ = make_node(role, local, log_);
  // refused client keys go to the node's event log
  ServerSecurity own = sec;
  if (!own.log) own.log = log_.security_log();
  server_ = std::make_unique<Server>(*ctx_, local.bind_host, port, own, static_cast<std::size_t>(local.max_message_bytes));
  endpoint_ = server_->endpoint();
  thread_ = std::thread([this] {
    ServeOptions o;
    o.quit = &quit_;
    o.poll_s = 0.01;
    o.on_state = [this](std::string_view s) {
      refused_.store(server_->refused_clients());
      std::lock_guard<std::mutex> lock(mu_);
      state_ = std::string(s);
    };
    auto st = serve(*server_, *node_, log_, o);
    std::lock_guard<std::mutex> lock(mu_);
    stats_ = st;
  });
}

NodeThread::~NodeThread() { quit(); }

void NodeThread::quit() {
  quit_.store(true);
  if (thread_.joinable()) thread_.join();
  // the socket closes with the thread's end, as when a process dies
  if (server_ != nullptr) {
    server_->close();
    refused_.store(server_->refused_clients());
  }
  server_.reset();
  // closing the context waits until libzmq has released the port
  if (ctx_ != nullptr) ctx_->close();
}

int NodeThread::port() const {
  return std::stoi(endpoint_.substr(endpoint_.rfind(':') + 1));
}

std::string NodeThread::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return state_;
}

ServeStats NodeThread::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace vrl::net
