#pragma once
// The learner's side of one session with one node: the ZeroMQ client, the Hello/Welcome
// handshake, one request and its checked reply, the node's clock offset and the link's counters.
// net::RemoteEnv and the interface clients (remote_hardware.h) talk to nodes only through it, so
// a silent, refusing or garbling node is named the same way whoever asked.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "vrl/net/protocol.h"
#include "vrl/net/transport.h"

namespace vrl::net {

/// Per-link counters.
struct LinkStats {
  std::string role;
  std::uint64_t requests = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t rejected_replies = 0;  ///< replies that failed decoding
  std::uint64_t sessions = 0;          ///< sessions opened (1 + reconnections)
  std::uint64_t rejected_frames =
      0;  ///< tracker: frames refused by check_frame, never estimated from
  std::uint64_t rejected_readings =
      0;  ///< device: readings refused by check_reading or for their stamp
};

/// What the learner says in every Hello, and how long it waits for an answer.
struct SessionSettings {
  std::string name = "learner";  ///< Hello.name, for the nodes' logs
  pb::ClockMode clock = pb::LOCKSTEP;
  std::uint64_t run_seed = 0;    ///< simulated nodes seed their noise from it
  std::string config_toml;       ///< the run's resolved config; simulated nodes build from it
  double reply_timeout_s = 1.0;  ///< net.reply_timeout_s
  int max_message_bytes = static_cast<int>(kDefaultMaxMessageBytes);  ///< net.max_message_bytes
};

/// One session with the node playing `role` at `endpoint`. Not thread-safe: one thread uses it
/// at a time.
class NodeSession {
 public:
  /// How an exchange ended.
  enum class Outcome {
    kReply,    ///< a decoded, accepted reply
    kLost,     ///< no acceptable reply in time, or a request too large to send: the link is lost
    kRefused,  ///< the node answered Refused: it left the session, which must be opened again
  };

  /// Prepares the client and the Hello; nothing is sent until open().
  NodeSession(zmq::context_t& ctx, pb::Role role, const std::string& endpoint,
              const ClientSecurity& security, const SessionSettings& settings);

  pb::Role role() const { return role_; }
  const std::string& endpoint() const { return client_->endpoint(); }
  /// True while a session is open (set by open(); cleared by a lost or refused exchange,
  /// mark_down() and stop()).
  bool up() const { return up_; }
  void mark_down() { up_ = false; }
  std::uint64_t session() const { return session_; }

  /// Sends Hello until the node welcomes the session, reconnecting after each silent try, until
  /// the monotonic `deadline_s` or `*stop` (may be null). Returns false when it gave up. Throws
  /// core::InputError naming the node when it refuses the session or speaks no version in common
  /// (a tracker needs kTrackerProtocolVersion).
  bool open(double deadline_s, const std::atomic<bool>* stop = nullptr);

  /// Sends `req` in the open session and waits net.reply_timeout_s for its reply. On kReply it
  /// returns the reply (valid until the next request on this session); otherwise null, with the
  /// reason in `why` naming the node and the session marked down.
  const pb::Envelope* exchange(pb::Envelope& req, Outcome& outcome, std::string& why);

  /// Sends Stop (best effort, waiting at most `timeout_s`) when a session is open, and marks it
  /// down.
  void stop(std::string_view reason, double timeout_s);

  /// When the last exchange()'s request was sent (this side's monotonic clock).
  double last_sent_s() const { return last_sent_s_; }

  /// The node's monotonic stamp on this side's clock.
  double local(double stamp_s) const { return stamp_s - offset_s_; }
  /// How far a node's stamp may lie ahead of this side's clock at `now_s` (the offset's error,
  /// plus `extra_s`) before it is a stamp from the future.
  double slack_s(double now_s, double extra_s) const { return 0.5 * aged_rtt_s(now_s) + extra_s; }

  /// The counters; rejected_replies includes the client's decoding rejects and replays.
  LinkStats stats() const;
  /// The counters a user of the session adds to (rejected frames and readings).
  LinkStats& counters() { return stats_; }

  /// Request envelopes kept for reuse, so a message's storage lasts from period to period.
  pb::Envelope trial, work;

 private:
  // the node's monotonic clock minus ours, from the exchange of the session with the shortest
  // round trip so far (a reply held up by a stall says little about the offset: its error is up
  // to half the round trip). The kept exchange's error grows as the two clocks drift apart, so
  // its round trip is aged by twice kDriftBound per second: a later, slightly slower exchange
  // then replaces it.
  static constexpr double kDriftBound = 1e-4;  // 100 ppm, well above quartz clocks' drift
  double aged_rtt_s(double now_s) const {
    return best_rtt_s_ + 2.0 * kDriftBound * (now_s - best_at_s_);
  }
  void sample_offset(double t0, double t1, double server_s);

  pb::Role role_;
  SessionSettings settings_;
  std::unique_ptr<Client> client_;
  pb::Envelope hello_, stop_;
  std::uint64_t session_ = 0;
  bool up_ = false;
  double offset_s_ = 0.0;
  double best_rtt_s_ = 1e300;
  double best_at_s_ = 0.0;
  double last_sent_s_ = 0.0;
  LinkStats stats_;
};

}  // namespace vrl::net
