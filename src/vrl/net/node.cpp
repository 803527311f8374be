#include "vrl/net/node.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/net/replies.h"

namespace vrl::net {

void validate(const experiment::NetParams& n) {
  if (n.bind_host.empty()) throw core::InputError("config: net.bind_host must not be empty");
  core::require(n.base_port >= 0 && n.base_port <= 65532, "net.base_port", "in [0, 65532]", n.base_port);
  core::require(n.heartbeat_s > 0.0 && n.heartbeat_s <= 10.0, "net.heartbeat_s", "in (0, 10]", n.heartbeat_s);
  core::require(n.reply_timeout_s > 0.0 && n.reply_timeout_s <= 60.0, "net.reply_timeout_s", "in (0, 60]",
                n.reply_timeout_s);
  core::require(n.resume_timeout_s >= 0.0 && n.resume_timeout_s <= 3600.0, "net.resume_timeout_s",
                "in [0, 3600]", n.resume_timeout_s);
  core::require(n.watchdog_s > 0.0 && n.watchdog_s <= 60.0, "net.watchdog_s", "in (0, 60]", n.watchdog_s);
  core::require(n.max_data_age_s > 0.0, "net.max_data_age_s", "> 0", n.max_data_age_s);
  core::require(n.max_data_age_s <= 60.0, "net.max_data_age_s", "in (0, 60]", n.max_data_age_s);
  core::require(std::abs(n.x_min_m) <= 10.0, "net.x_min_m", "in [-10, 10]", n.x_min_m);
  core::require(std::abs(n.x_max_m) <= 10.0, "net.x_max_m", "in [-10, 10]", n.x_max_m);
  core::require(n.x_min_m < n.x_max_m, "net.x_min_m", "< net.x_max_m", n.x_min_m);
  core::require(n.v_max_m_s > 0.0, "net.v_max_m_s", "> 0", n.v_max_m_s);
  core::require(n.v_max_m_s <= 100.0, "net.v_max_m_s", "in (0, 100]", n.v_max_m_s);
  core::require(n.a_max_m_s2 > 0.0, "net.a_max_m_s2", "> 0", n.a_max_m_s2);
  core::require(n.a_max_m_s2 <= 1e4, "net.a_max_m_s2", "in (0, 1e4]", n.a_max_m_s2);
  core::require(n.max_overruns >= 1, "net.max_overruns", ">= 1", n.max_overruns);
  core::require(n.max_overruns <= 1000000, "net.max_overruns", "in [1, 1e6]", n.max_overruns);
  core::require(n.max_message_bytes >= 1024 && n.max_message_bytes <= (1 << 24), "net.max_message_bytes",
                "in [1024, 16777216]", n.max_message_bytes);
}

int port_offset(pb::Role role) {
  switch (role) {
    case pb::ROBOT: return 0;
    case pb::DEVICE: return 1;
    case pb::VIRTUAL: return 2;
    case pb::TRACKER: return 3;
    default: break;
  }
  VRL_CHECK(false && "no node listens in this role");
  return 0;
}

experiment::Config config_from_toml(const std::string& text, const std::string& source,
                                    const std::function<void(experiment::Config&)>& before_validate) {
  toml::table table;
  try {
    table = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw core::InputError(fmt::format("{}: malformed TOML: {}", source, e.description()));
  }
  experiment::Config c;
  core::TomlReader reader(table, source);
  experiment::visit(reader, c);
  reader.reject_unknown_keys();
  if (before_validate) before_validate(c);
  experiment::validate(c);
  validate(c.net);
  return c;
}

ServeStats serve(Server& server, NodeLogic& node, EventLog& log, const ServeOptions& options) {
  ServeStats stats;
  Decoder decoder(server.max_bytes());
  // one reply envelope per request type, so that the oneof keeps its storage between requests
  std::array<pb::Envelope, 32> replies;
  std::uint64_t session = 0;
  std::uint32_t session_protocol = 0;  // the version the open session agreed
  std::uint64_t next_session = static_cast<std::uint64_t>(monotonic_s() * 1e3) << 16;
  std::uint64_t last_seq = 0;
  std::uint64_t seq = 0;
  std::string shown;
  const auto report = [&] {
    if (options.on_state && node.state() != shown) {
      shown = std::string(node.state());
      options.on_state(shown);
    }
  };
  report();
  while (options.quit == nullptr || !options.quit->load()) {
    node.tick(monotonic_s());
    report();
    const auto got = server.receive(options.poll_s);
    if (got == Server::Received::kNothing) continue;
    const double now = monotonic_s();
    const pb::Envelope* req = nullptr;
    auto status = DecodeStatus::kFraming;
    std::string why_rejected;
    if (got == Server::Received::kBadFraming) {
      // not one Envelope after an optional delimiter: answered like any frame that cannot be read
      decoder.reject(status);
      why_rejected = fmt::format(
          "rejected: framing message ({} frames; a request is one Envelope frame, after an empty delimiter "
          "frame or alone)",
          server.frames());
    } else {
      status = decoder.decode(server.data(), server.size(), req);
      if (req != nullptr && session != 0 && req->session() == session && bound_to_session_version(*req) &&
          req->protocol() != session_protocol) {
        // a message of the open session speaks the version the session agreed, and no other
        why_rejected = session_version_mismatch(req->protocol(), session_protocol);
        req = nullptr;
        status = DecodeStatus::kVersion;
        decoder.reject(status);
      }
    }
    pb::Envelope& out = replies[req != nullptr ? static_cast<std::size_t>(req->body_case()) % replies.size() : 0];
    // a reply speaks the version of its request (a Welcome: the version agreed), or the nearest
    // one this node speaks (a refused Hello from a newer peer)
    out.set_protocol(req != nullptr ? std::clamp(req->protocol(), kProtocolMinVersion, kProtocolVersion)
                                    : kProtocolVersion);
    out.set_seq(++seq);
    out.set_stamp_s(now);
    out.set_session(session);
    out.set_reply_to(req != nullptr ? req->seq() : 0);
    if (req == nullptr) {
      const auto n = decoder.rejects().total();
      if (n <= 10 || n % 1000 == 0) {
        log.log(fmt::format("rejected a {} message of {} bytes ({} rejected so far){}{}", to_string(status),
                            server.size(), n, why_rejected.empty() ? "" : ": ", why_rejected));
      }
      if (!why_rejected.empty()) {
        set_refused(out, why_rejected);
      } else if (status == DecodeStatus::kVersion) {
        set_refused(out, version_mismatch(decoder.last_protocol(), decoder.last_protocol()));
      } else {
        set_refused(out, fmt::format("rejected: {} message", to_string(status)));
      }
      server.reply(out);
      continue;
    }
    ++stats.requests;
    if (req->has_hello()) {
      const auto& h = req->hello();
      const std::uint32_t v = negotiate(h.protocol_min(), h.protocol_max(), node.min_protocol());
      std::string why;
      if (v == 0) {
        why = version_mismatch(h.protocol_min(), h.protocol_max(), node.min_protocol());
      } else if (h.expect() != pb::ROLE_UNSPECIFIED && h.expect() != node.role()) {
        why = fmt::format("this node is the {}, not the {}", role_name(node.role()), role_name(h.expect()));
      } else {
        why = node.open(h);
      }
      if (!why.empty()) {
        log.log(fmt::format("refused a session from '{}': {}", h.name(), why));
        set_refused(out, why);
        ++stats.refused;
      } else {
        session = ++next_session;
        session_protocol = v;
        last_seq = req->seq();
        out.set_protocol(v);
        auto* w = out.mutable_welcome();
        w->set_protocol(v);
        w->set_role(node.role());
        w->set_name(std::string(role_name(node.role())));
        w->set_session(session);
        w->set_server_time_s(now);
        node.limits(*w->mutable_limits());
        out.set_session(session);
        log.log(fmt::format("session {} opened by '{}' ({}, protocol {})", session, h.name(), role_name(h.role()), v));
      }
    } else if (req->has_stop()) {
      // a stop is obeyed from any client that got through authentication, session or not
      node.stop(req->stop().reason());
      set_ack(out, node.state());
    } else if (req->has_heartbeat()) {
      set_ack(out, node.state());
    } else if (session == 0 || req->session() != session) {
      set_refused(out, session == 0 ? std::string("no open session: send Hello first")
                                    : fmt::format("session {} is not open (the open one is {})", req->session(), session));
      ++stats.refused;
    } else if (req->seq() <= last_seq) {
      const auto why = fmt::format("{} message seq {} rejected (last was {})",
                                   req->seq() == last_seq ? "duplicated" : "out-of-order", req->seq(), last_seq);
      log.log(why);
      set_refused(out, why);
      ++stats.refused;
    } else {
      last_seq = req->seq();
      node.handle(*req, now, out);
      if (out.has_refused()) ++stats.refused;
    }
    // a request may imply a reply larger than a frame (many truth samples): refused, never sent
    if (const std::size_t n = out.ByteSizeLong(); n > server.max_bytes()) {
      const auto why = fmt::format("the {} reply would take {} bytes, more than the frame limit of {} bytes "
                                   "(net.max_message_bytes)", body_name(out), n, server.max_bytes());
      log.log(why);
      set_refused(out, why);
      ++stats.refused;
    }
    server.reply(out);
    report();
  }
  stats.rejects = decoder.rejects();
  stats.bad_frames = server.bad_frames();
  return stats;
}

}  // namespace vrl::net
