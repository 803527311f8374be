#include "vrl/net/protocol.h"

#include <google/protobuf/arena.h>
#include <google/protobuf/stubs/logging.h>

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "vrl/core/check.h"

namespace vrl::net {
namespace {

bool finite(double v) { return std::isfinite(v); }

template <class R>
bool all_finite(const R& values) {
  for (double v : values) {
    if (!finite(v)) return false;
  }
  return true;
}

bool truth_ok(const google::protobuf::RepeatedField<double>& t,
              const google::protobuf::RepeatedField<double>& x,
              const google::protobuf::RepeatedField<double>& z) {
  return t.size() == x.size() && t.size() == z.size() && all_finite(t) && all_finite(x) && all_finite(z);
}

bool reading_ok(const pb::DeviceReading& r) {
  // an invalid reading carries NaN coordinates (devices::DeviceReading); only valid ones must be finite
  if (!finite(r.source_stamp_s()) || (r.valid() && !finite(r.t_capture_s()))) return false;
  const int n = r.stream_t_capture_s_size();
  if (r.stream_seq_size() != n || r.stream_x_m_size() != n || r.stream_valid_size() != n) return false;
  for (int i = 0; i < n; ++i) {
    if (r.stream_valid(i) && !(finite(r.stream_t_capture_s(i)) && finite(r.stream_x_m(i)))) return false;
  }
  return !r.valid() || (finite(r.x_m()) && finite(r.y_m()) && finite(r.z_m()));
}

bool marker_ok(const pb::Marker& m) {
  return !m.visible() || (finite(m.x_m()) && finite(m.y_m()) && finite(m.z_m()));
}

// marker truth: x, y, z per truth time
bool xyz_ok(const google::protobuf::RepeatedField<double>& t, const google::protobuf::RepeatedField<double>& xyz,
            bool may_be_empty) {
  return ((may_be_empty && xyz.empty()) || xyz.size() == 3 * t.size()) && all_finite(xyz);
}

}  // namespace

std::string_view to_string(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::kOk: return "ok";
    case DecodeStatus::kOversized: return "oversized";
    case DecodeStatus::kMalformed: return "malformed";
    case DecodeStatus::kVersion: return "version";
    case DecodeStatus::kNoBody: return "no body";
    case DecodeStatus::kBadValue: return "bad value";
    case DecodeStatus::kFraming: return "framing";
  }
  return "?";
}

void RejectCounts::count(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::kOk: break;
    case DecodeStatus::kOversized: ++oversized; break;
    case DecodeStatus::kMalformed: ++malformed; break;
    case DecodeStatus::kVersion: ++version; break;
    case DecodeStatus::kNoBody: ++no_body; break;
    case DecodeStatus::kBadValue: ++bad_value; break;
    case DecodeStatus::kFraming: ++framing; break;
  }
}

struct Decoder::Impl {
  // the first arena block is owned here, so a normal message never reaches the heap
  std::vector<char> block;
  google::protobuf::Arena arena;
  static google::protobuf::ArenaOptions options(std::vector<char>& b) {
    google::protobuf::ArenaOptions o;
    o.initial_block = b.data();
    o.initial_block_size = b.size();
    return o;
  }
  explicit Impl(std::size_t size) : block(size), arena(options(block)) {}
};

Decoder::Decoder(std::size_t max_bytes)
    : impl_(std::make_unique<Impl>(4 * max_bytes + 4096)), max_bytes_(max_bytes) {
  VRL_CHECK(max_bytes > 0);
  // a hostile peer must not fill the log: rejected frames are counted, not printed by protobuf
  static const bool quiet = [] {
    google::protobuf::SetLogHandler(nullptr);
    return true;
  }();
  (void)quiet;
}

Decoder::~Decoder() = default;

DecodeStatus Decoder::decode(const void* data, std::size_t size, const pb::Envelope*& out) {
  out = nullptr;
  DecodeStatus s = DecodeStatus::kOk;
  impl_->arena.Reset();
  if (size > max_bytes_) {
    s = DecodeStatus::kOversized;
  } else {
    auto* e = google::protobuf::Arena::CreateMessage<pb::Envelope>(&impl_->arena);
    if (!e->ParseFromArray(data, static_cast<int>(size))) {
      s = DecodeStatus::kMalformed;
    } else if (!e->has_hello() && negotiate(e->protocol(), e->protocol()) == 0) {
      // a Hello is always read, so that the refusal can name the versions it offers
      last_protocol_ = e->protocol();
      s = DecodeStatus::kVersion;
    } else if (e->body_case() == pb::Envelope::BODY_NOT_SET) {
      s = DecodeStatus::kNoBody;
    } else {
      s = check_values(*e);
    }
    if (s == DecodeStatus::kOk) out = e;
  }
  rejects_.count(s);
  return s;
}

DecodeStatus check_values(const pb::Envelope& e) {
  bool ok = finite(e.stamp_s());
  switch (e.body_case()) {
    case pb::Envelope::kHello:
      ok = ok && pb::Role_IsValid(e.hello().role()) && pb::Role_IsValid(e.hello().expect()) &&
           pb::ClockMode_IsValid(e.hello().clock());
      break;
    case pb::Envelope::kWelcome: {
      const auto& l = e.welcome().limits();
      ok = ok && finite(e.welcome().server_time_s()) && finite(l.x_min_m()) && finite(l.x_max_m()) &&
           finite(l.v_max_m_s()) && finite(l.a_max_m_s2()) && finite(l.watchdog_s());
      break;
    }
    case pb::Envelope::kTrialStart:
      ok = ok && finite(e.trial_start().theta0_rad()) && finite(e.trial_start().home_x_m());
      break;
    case pb::Envelope::kSetPoint: {
      const auto& m = e.set_point();
      ok = ok && finite(m.t_s()) && finite(m.x_m()) && finite(m.xdot_m_s()) && finite(m.data_age_s());
      break;
    }
    case pb::Envelope::kRobotState: {
      const auto& m = e.robot_state();
      ok = ok && finite(m.t_s()) && finite(m.hand_x_m()) && finite(m.hand_xdot_m_s()) &&
           finite(m.source_stamp_s()) && truth_ok(m.truth_t_s(), m.truth_x_m(), m.truth_z_m()) &&
           xyz_ok(m.truth_t_s(), m.truth_hand_marker_m(), true) && xyz_ok(m.truth_t_s(), m.truth_tip_marker_m(), true) &&
           m.truth_hand_marker_m_size() == m.truth_tip_marker_m_size();
      break;
    }
    case pb::Envelope::kTrackerInput: {
      const auto& m = e.tracker_input();
      ok = ok && finite(m.t_s()) && all_finite(m.truth_t_s()) && xyz_ok(m.truth_t_s(), m.truth_hand_m(), false) &&
           xyz_ok(m.truth_t_s(), m.truth_tip_m(), false);
      break;
    }
    case pb::Envelope::kTrackerFrames: {
      // frame by frame, a bad one is rejected on its own by check_frame; only what makes the
      // whole message untrustworthy is rejected here
      const auto& m = e.tracker_frames();
      ok = ok && finite(m.t_s()) && finite(m.source_stamp_s());
      break;
    }
    case pb::Envelope::kDeviceInput: {
      const auto& m = e.device_input();
      ok = ok && finite(m.t_s()) && truth_ok(m.truth_t_s(), m.truth_x_m(), m.truth_z_m());
      break;
    }
    case pb::Envelope::kDeviceReading:
      ok = ok && reading_ok(e.device_reading());
      break;
    case pb::Envelope::kVirtualInput:
      ok = ok && finite(e.virtual_input().t_s()) && reading_ok(e.virtual_input().reading());
      break;
    case pb::Envelope::kVirtualState: {
      const auto& m = e.virtual_state();
      ok = ok && finite(m.t_s()) && all_finite(std::array{m.theta_rad(), m.theta_dot_rad_s(), m.x_m(), m.x_dot_m_s()});
      break;
    }
    case pb::Envelope::kStop:
      ok = ok && pb::Role_IsValid(e.stop().from());
      break;
    default:
      break;
  }
  return ok ? DecodeStatus::kOk : DecodeStatus::kBadValue;
}

std::size_t encode(const pb::Envelope& e, void* buf, std::size_t cap) {
  const std::size_t n = e.ByteSizeLong();
  if (n > cap) return 0;
  VRL_CHECK(e.SerializeToArray(buf, static_cast<int>(n)));
  return n;
}

pb::ArmState arm_state(core::Lifecycle s) {
  switch (s) {
    case core::Lifecycle::kActive: return pb::ARM_ACTIVE;
    case core::Lifecycle::kError: return pb::ARM_STOPPED;
    case core::Lifecycle::kEstopped: return pb::ARM_ESTOPPED;
    case core::Lifecycle::kUnconfigured:
    case core::Lifecycle::kInactive: return pb::ARM_INACTIVE;
  }
  return pb::ARM_INACTIVE;
}

std::string_view arm_state_name(pb::ArmState s) {
  switch (s) {
    case pb::ARM_INACTIVE: return "inactive";
    case pb::ARM_ACTIVE: return "active";
    case pb::ARM_STOPPED: return "stopped";
    case pb::ARM_ESTOPPED: return "estopped";
    default: return "unspecified";
  }
}

std::string_view role_name(pb::Role r) {
  switch (r) {
    case pb::ROBOT: return "robot";
    case pb::DEVICE: return "device";
    case pb::TRACKER: return "tracker";
    case pb::VIRTUAL: return "virtual";
    case pb::LEARNER: return "learner";
    case pb::MONITOR: return "monitor";
    default: return "unspecified";
  }
}

pb::Role role_from_name(std::string_view name) {
  for (pb::Role r : {pb::ROBOT, pb::DEVICE, pb::TRACKER, pb::VIRTUAL, pb::LEARNER, pb::MONITOR}) {
    if (role_name(r) == name) return r;
  }
  return pb::ROLE_UNSPECIFIED;
}

std::string version_mismatch(std::uint32_t peer_min, std::uint32_t peer_max, std::uint32_t own_min) {
  return "protocol version mismatch: the peer speaks versions " + std::to_string(peer_min) + ".." +
         std::to_string(peer_max) + ", this node speaks " + std::to_string(own_min) + ".." +
         std::to_string(kProtocolVersion);
}

std::string session_version_mismatch(std::uint32_t got, std::uint32_t agreed) {
  return fmt::format("rejected: version message: protocol version {} in a session that agreed version {}", got,
                     agreed);
}

bool bound_to_session_version(const pb::Envelope& e) {
  return !(e.has_hello() || e.has_stop() || e.has_heartbeat() || e.has_refused());
}

std::uint32_t negotiate(std::uint32_t peer_min, std::uint32_t peer_max, std::uint32_t own_min) {
  const std::uint32_t hi = std::min(peer_max, kProtocolVersion);
  const std::uint32_t lo = std::max(peer_min, own_min);
  return (lo <= hi) ? hi : 0;
}

std::string check_frame(const pb::TrackerFrame& f, std::uint64_t last_seq, double last_t_capture_s, double t_s) {
  if (!finite(f.t_capture_s())) return "tracker frame with a non-finite capture time";
  if (!marker_ok(f.hand()) || !marker_ok(f.tip())) {
    return "tracker frame " + std::to_string(f.frame_seq()) + ": a visible marker has a non-finite coordinate";
  }
  if (f.frame_seq() <= last_seq) {
    return "tracker frame " + std::to_string(f.frame_seq()) + " is not newer than frame " + std::to_string(last_seq);
  }
  if (last_seq != 0 && !(f.t_capture_s() > last_t_capture_s)) {
    return "tracker frame " + std::to_string(f.frame_seq()) + " was captured at " + std::to_string(f.t_capture_s()) +
           " s, not after the previous frame (" + std::to_string(last_t_capture_s) + " s)";
  }
  if (f.t_capture_s() > t_s + 1e-9) {
    return "tracker frame " + std::to_string(f.frame_seq()) + " was captured at " + std::to_string(f.t_capture_s()) +
           " s, after the period's end (" + std::to_string(t_s) + " s)";
  }
  return {};
}

std::string check_reading(bool valid, std::uint64_t seq, double t_capture_s, std::uint64_t last_seq,
                          double last_t_capture_s, double t_s) {
  if (!valid) return {};
  if (!finite(t_capture_s)) return "device reading with a non-finite capture time";
  if (seq == 0) return "device reading with reading_seq 0 (the first reading of a trial is 1)";
  if (seq == last_seq) {
    if (t_capture_s != last_t_capture_s) {
      return fmt::format("device reading_seq {} repeated with another capture time ({} s, was {} s)", seq,
                         t_capture_s, last_t_capture_s);
    }
    return {};  // no new reading
  }
  if (seq < last_seq) return fmt::format("device reading_seq {} went backwards (last was {})", seq, last_seq);
  if (last_seq != 0 && !(t_capture_s > last_t_capture_s)) {
    return fmt::format("device reading {} was captured at {} s, not after the previous reading ({} s)", seq,
                       t_capture_s, last_t_capture_s);
  }
  if (t_capture_s > t_s + 1e-9) {
    return fmt::format("device reading {} was captured at {} s, after the period's end ({} s)", seq, t_capture_s,
                       t_s);
  }
  return {};
}

}  // namespace vrl::net
