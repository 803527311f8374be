#pragma once
// The logic of a networked node, without sockets: each node turns one request into one reply,
// so that tests drive it directly and `serve` runs it behind a Server. The nodes themselves are
// one per file (robot_node.h, device_node.h, tracker_node.h, virtual_node.h; nodes.h has all).

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "vrl/experiment/config.h"
#include "vrl/net/event_log.h"
#include "vrl/net/protocol.h"
#include "vrl/net/transport.h"

namespace vrl::net {

/// Throws core::InputError naming the first bad net.* value.
void validate(const experiment::NetParams& n);

/// Where a node listens by default, as an offset from net.base_port: robot 0, device 1,
/// virtual 2, tracker 3.
int port_offset(pb::Role role);

/// A config from TOML text (as sent in Hello.config_toml): defaults, then the text. Throws
/// core::InputError naming the problem, with `source` as the file name in messages.
/// `before_validate`, when given, sees (and may change or refuse, by throwing) the config before
/// it is validated, which may look at files it names.
experiment::Config config_from_toml(
    const std::string& text, const std::string& source,
    const std::function<void(experiment::Config&)>& before_validate = {});

/// The part a node adds to the shared session handling of `serve`.
class NodeLogic {
 public:
  virtual ~NodeLogic() = default;
  virtual pb::Role role() const = 0;
  /// Opens a session from a Hello: builds the node for the run. Returns an empty string, or
  /// the reason to refuse the session.
  virtual std::string open(const pb::Hello& hello) = 0;
  /// Answers one request of the open session by filling `reply`'s body. `now_s` is the
  /// monotonic time the request arrived.
  virtual void handle(const pb::Envelope& request, double now_s, pb::Envelope& reply) = 0;
  /// Called at every poll of the serve loop with the monotonic time, for watchdogs.
  virtual void tick(double /*now_s*/) {}
  /// Obeys a Stop: goes to the node's safe state until the next session.
  virtual void stop(std::string_view reason) = 0;
  /// The node's state in one word, for Ack and `vrl up`.
  virtual std::string_view state() const = 0;
  /// The limits announced in Welcome (robot only).
  virtual void limits(pb::SafetyLimits& /*out*/) const {}
  /// The oldest protocol version a session with this node may speak.
  virtual std::uint32_t min_protocol() const { return kProtocolMinVersion; }
};

/// Options of `serve`.
struct ServeOptions {
  const std::atomic<bool>* quit = nullptr;  ///< the loop ends when it turns true
  double poll_s = 0.02;                     ///< longest wait between ticks
  /// Called with the node's state whenever it changes (for `vrl up`).
  std::function<void(std::string_view)> on_state;
};

/// Counters of a serve loop, for logs and tests.
struct ServeStats {
  std::uint64_t requests = 0;
  std::uint64_t refused = 0;  ///< requests answered with Refused
  RejectCounts rejects;       ///< frames rejected: failed decoding, another version, bad framing
  std::uint64_t bad_frames = 0;  ///< of those, the badly framed ones (rejects.framing)
};

/// Runs a node behind `server` until options.quit: the Hello/version handshake, one session
/// at a time (a newer Hello replaces it), sequence checks on every request, Heartbeat, Stop,
/// and the node's own requests. Malformed frames are answered with Refused and counted.
ServeStats serve(Server& server, NodeLogic& node, EventLog& log, const ServeOptions& options);

}  // namespace vrl::net
