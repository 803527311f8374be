#include "vrl/net/session.h"

#include <fmt/format.h>

#include "vrl/core/check.h"

namespace vrl::net {

NodeSession::NodeSession(zmq::context_t& ctx, pb::Role role, const std::string& endpoint,
                         const ClientSecurity& security, const SessionSettings& settings)
    : role_(role),
      settings_(settings),
      client_(std::make_unique<Client>(ctx, endpoint, security,
                                       static_cast<std::size_t>(settings.max_message_bytes))) {
  stats_.role = std::string(role_name(role));
  auto* h = hello_.mutable_hello();
  h->set_protocol_min(kProtocolMinVersion);
  h->set_protocol_max(kProtocolVersion);
  h->set_role(pb::LEARNER);
  h->set_expect(role);
  h->set_name(settings_.name);
  h->set_clock(settings_.clock);
  h->set_run_seed(settings_.run_seed);
  h->set_config_toml(settings_.config_toml);
  stop_.mutable_stop()->set_from(pb::LEARNER);
}

void NodeSession::sample_offset(double t0, double t1, double server_s) {
  if (t1 - t0 < aged_rtt_s(t1)) {
    best_rtt_s_ = t1 - t0;
    best_at_s_ = t1;
    offset_s_ = server_s - 0.5 * (t0 + t1);
  }
}

LinkStats NodeSession::stats() const {
  auto s = stats_;
  s.rejected_replies = client_->rejects().total() + client_->replayed_replies();
  return s;
}

bool NodeSession::open(double deadline_s, const std::atomic<bool>* stop) {
  for (;;) {
    const double t0 = monotonic_s();
    const pb::Envelope* r = client_->request(hello_, settings_.reply_timeout_s);
    const double t1 = monotonic_s();
    if (r != nullptr && r->has_refused()) {
      // a refusal is an answer: the node is there but will not take this run
      throw core::InputError(fmt::format("the {} node at {} refused the session: {}",
                                         role_name(role_), client_->endpoint(),
                                         r->refused().reason()));
    }
    if (r != nullptr && r->has_welcome()) {
      const auto& w = r->welcome();
      if (negotiate(w.protocol(), w.protocol()) == 0) {
        throw core::InputError(fmt::format("the {} node at {}: {}", role_name(role_),
                                           client_->endpoint(),
                                           version_mismatch(w.protocol(), w.protocol())));
      }
      if (role_ == pb::TRACKER && w.protocol() < kTrackerProtocolVersion) {
        throw core::InputError(
            fmt::format("the tracker node at {} agreed protocol version {}; the tracker's messages "
                        "need version {}",
                        client_->endpoint(), w.protocol(), kTrackerProtocolVersion));
      }
      // every later message of the session speaks the version agreed
      client_->set_protocol(w.protocol());
      session_ = w.session();
      best_rtt_s_ = 1e300;
      sample_offset(t0, t1, w.server_time_s());
      up_ = true;
      ++stats_.sessions;
      return true;
    }
    ++stats_.timeouts;
    // drop whatever is queued for a dead peer and try again until the deadline
    client_->reconnect();
    if (monotonic_s() >= deadline_s || (stop != nullptr && stop->load())) return false;
  }
}

const pb::Envelope* NodeSession::exchange(pb::Envelope& req, Outcome& outcome, std::string& why) {
  req.set_session(session_);
  ++stats_.requests;
  const auto before = client_->rejects();
  const double t0 = monotonic_s();
  last_sent_s_ = t0;
  const pb::Envelope* r = client_->request(req, settings_.reply_timeout_s);
  const double t1 = monotonic_s();
  if (r == nullptr) {
    // a lost link is opened again before it is used again
    outcome = Outcome::kLost;
    up_ = false;
    if (const auto n = client_->oversized_request(); n > 0) {
      why = fmt::format(
          "the request to the {} node at {} would take {} bytes, more than the frame limit of {} "
          "bytes (net.max_message_bytes)",
          role_name(role_), client_->endpoint(), n, settings_.max_message_bytes);
      return nullptr;
    }
    ++stats_.timeouts;
    if (const auto k = client_->rejected_in_request(); k > 0) {
      // it answered, but nothing it sent could be taken: say so, not that it was silent
      const auto& now = client_->rejects();
      std::string causes;
      const auto add = [&](std::uint64_t a, std::uint64_t b, const char* what) {
        if (a > b) causes += fmt::format("{}{} {}", causes.empty() ? "" : ", ", a - b, what);
      };
      add(now.oversized, before.oversized, "oversized");
      add(now.malformed, before.malformed, "malformed");
      add(now.version, before.version, "of another version");
      add(now.no_body, before.no_body, "without a body");
      add(now.bad_value, before.bad_value, "with a bad value");
      add(now.framing, before.framing, "badly framed");
      const auto decoded = now.total() - before.total();
      if (k > decoded)
        causes += fmt::format("{}{} replayed (seq not larger than the last)",
                              causes.empty() ? "" : ", ", k - decoded);
      why =
          fmt::format("the {} node at {} sent no acceptable reply within {} s ({} rejected: {})",
                      role_name(role_), client_->endpoint(), settings_.reply_timeout_s, k, causes);
      return nullptr;
    }
    why = fmt::format("the {} node at {} went silent (no reply within {} s)", role_name(role_),
                      client_->endpoint(), settings_.reply_timeout_s);
    return nullptr;
  }
  sample_offset(t0, t1, r->stamp_s());
  if (r->has_refused()) {
    outcome = Outcome::kRefused;
    why = fmt::format("the {} node refused a request: {}", role_name(role_), r->refused().reason());
    // a refusal means the node left its session (stopped, or replaced): open it again next trial
    up_ = false;
    return nullptr;
  }
  outcome = Outcome::kReply;
  return r;
}

void NodeSession::stop(std::string_view reason, double timeout_s) {
  if (!up_) return;
  stop_.mutable_stop()->set_reason(std::string(reason));
  stop_.set_session(session_);
  client_->request(stop_, timeout_s);
  up_ = false;
}

}  // namespace vrl::net
