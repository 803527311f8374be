#include "vrl/envs/io_record.h"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "vrl/core/check.h"
#include "vrl/core/fnv1a.h"

namespace vrl::envs {
namespace {

static_assert(std::endian::native == std::endian::little, "the record format is little-endian");

constexpr char kMagic[8] = {'V', 'R', 'L', 'I', 'O', 'R', 'E', 'C'};
constexpr char kChunk[4] = {'T', 'R', 'I', 'A'};
// a chunk larger than this is damage, not a trial (a 10-minute trial at 1 ms control is ~40 MB)
constexpr std::uint32_t kMaxChunkBytes = 1u << 30;

using core::fnv1a;

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

void put_text(std::string& out, const std::string& s) {
  put(out, static_cast<std::uint32_t>(s.size()));
  out += s;
}

void put_obs(std::string& out, const Observation& o) {
  put(out, o.theta_rad);
  put(out, o.theta_dot_rad_s);
  put(out, o.x_m);
  put(out, o.x_dot_m_s);
}

// reads fields from a byte string; false once it would read past the end
struct Reader {
  const std::string& in;
  std::size_t at = 0;
  std::size_t end;
  Reader(const std::string& s, std::size_t from, std::size_t to) : in(s), at(from), end(to) {}
  template <class T>
  bool get(T& v) {
    if (end - at < sizeof(T)) return false;
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
    return true;
  }
  bool get_text(std::string& s) {
    std::uint32_t n = 0;
    if (!get(n) || end - at < n) return false;
    s.assign(in, at, n);
    at += n;
    return true;
  }
  bool get_obs(Observation& o) {
    return get(o.theta_rad) && get(o.theta_dot_rad_s) && get(o.x_m) && get(o.x_dot_m_s);
  }
};

// plays the 'C' events at r to `observer`; returns the tag that follows them (0 at the end)
char play_control_periods(Reader& r, ControlObserver* observer) {
  char tag = 0;
  ControlSample s;
  while (r.get(tag) && tag == 'C') {
    if (!(r.get(s.t_s) && r.get(s.x_command_m) && r.get(s.x_measured_m) && r.get(s.theta_rad))) return 0;
    if (observer != nullptr) observer->on_control_step(s);
  }
  return tag;
}

std::int64_t ns_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
      .count();
}

}  // namespace

RecordingEnv::RecordingEnv(Env& inner, const std::filesystem::path& path, IoRecordHeader header)
    : inner_(inner), path_(path), t0_(std::chrono::steady_clock::now()) {
  // "x": never over an existing file, which may be another run's record
  file_ = std::fopen(path.c_str(), "wbx");
  if (file_ == nullptr) {
    throw core::InputError(
        fmt::format("cannot create the record '{}': {}", path.string(), std::strerror(errno)));
  }
  std::string out(kMagic, sizeof(kMagic));
  put(out, kIoRecordVersion);
  put_text(out, header.env_name);
  put(out, header.control_dt_s);
  put(out, static_cast<std::int32_t>(header.control_steps_per_decision));
  put_text(out, header.meta);
  put_text(out, header.attachment);
  put(out, fnv1a(out.data(), out.size()));
  if (std::fwrite(out.data(), 1, out.size(), file_) != out.size() || std::fflush(file_) != 0) {
    const std::string why = std::strerror(errno);
    std::fclose(file_);
    file_ = nullptr;
    throw core::InputError(fmt::format("writing the record '{}' failed: {}", path.string(), why));
  }
  // a trial's events, reserved once: a 10-minute trial at 20 ms control takes about 1.3 MB
  chunk_.reserve(4u << 20);
  inner_.set_observer(this);
}

RecordingEnv::~RecordingEnv() {
  inner_.set_observer(nullptr);
  if (file_ != nullptr) {
    // an exception is on its way (the run failed): keep what can be kept, quietly, and the
    // trial it cut short marked void, so that a replay ends where the run's files do
    if (trial_ != 0 && !voided_) void_trial();
    try {
      flush_trial();
    } catch (const core::InputError&) {
    }
    std::fclose(file_);
  }
}

void RecordingEnv::flush_trial() {
  if (trial_ == 0) return;
  std::string head(kChunk, sizeof(kChunk));
  put(head, static_cast<std::uint32_t>(trial_));
  put(head, static_cast<std::uint32_t>(chunk_.size()));
  const std::uint64_t sum = fnv1a(chunk_.data(), chunk_.size(), fnv1a(head.data(), head.size()));
  const bool ok = std::fwrite(head.data(), 1, head.size(), file_) == head.size() &&
                  std::fwrite(chunk_.data(), 1, chunk_.size(), file_) == chunk_.size() &&
                  std::fwrite(&sum, 1, sizeof(sum), file_) == sizeof(sum) &&
                  std::fflush(file_) == 0;
  chunk_.clear();
  trial_ = 0;
  voided_ = false;
  if (!ok) {
    throw core::InputError(
        fmt::format("writing the record '{}' failed: {}", path_.string(), std::strerror(errno)));
  }
}

Observation RecordingEnv::reset(core::Rng& rng) {
  flush_trial();
  trial_ = ++trials_begun_;
  Observation o;
  try {
    o = inner_.reset(rng);
  } catch (...) {
    // a trial that never started is not in the record: a replay ends after the one before
    trial_ = 0;
    --trials_begun_;
    throw;
  }
  chunk_ += 'R';
  put_obs(chunk_, o);
  put(chunk_, ns_since(t0_));
  return o;
}

StepResult RecordingEnv::step(double u_m, core::Rng& rng) {
  StepResult r;
  try {
    r = inner_.step(u_m, rng);
  } catch (...) {
    // the trial cut short is void in the record, as the run makes it
    void_trial();
    throw;
  }
  chunk_ += 'S';
  put(chunk_, u_m);
  put(chunk_, static_cast<std::uint8_t>(r.status == StepStatus::kRunning  ? 0
                                        : r.status == StepStatus::kFailed ? 1
                                                                          : 2));
  put(chunk_, static_cast<std::int32_t>(r.control_steps));
  put_obs(chunk_, r.obs);
  put(chunk_, ns_since(t0_));
  if (r.status == StepStatus::kFault) put_text(chunk_, std::string(inner_.fault()));
  return r;
}

void RecordingEnv::on_control_step(const ControlSample& s) {
  chunk_ += 'C';
  put(chunk_, s.t_s);
  put(chunk_, s.x_command_m);
  put(chunk_, s.x_measured_m);
  put(chunk_, s.theta_rad);
  if (observer_ != nullptr) observer_->on_control_step(s);
}

void RecordingEnv::void_trial() {
  if (voided_) return;
  chunk_ += 'V';
  voided_ = true;
}

void RecordingEnv::close() {
  if (file_ == nullptr) return;
  try {
    flush_trial();
  } catch (...) {
    std::fclose(file_);
    file_ = nullptr;
    throw;
  }
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) {
    throw core::InputError(
        fmt::format("closing the record '{}' failed: {}", path_.string(), std::strerror(errno)));
  }
}

ReplayEnv::ReplayEnv(const std::filesystem::path& path) : path_(path.string()) {
  const auto fail = [&](const std::string& why) {
    return core::InputError(fmt::format("record '{}': {}", path_, why));
  };
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (!fs::exists(st)) throw fail("cannot open (a run writes it with --record-io)");
  if (!fs::is_regular_file(st)) throw fail("not a regular file");
  std::ifstream f(path, std::ios::binary);
  std::string in(sizeof(kMagic), '\0');
  f.read(in.data(), sizeof(kMagic));
  if (f.gcount() != sizeof(kMagic) || std::memcmp(in.data(), kMagic, sizeof(kMagic)) != 0) {
    throw fail("not a vrl record (bad magic)");
  }
  in.assign(std::istreambuf_iterator<char>(f), {});
  in.insert(0, kMagic, sizeof(kMagic));
  if (!f.eof() && f.fail()) throw fail("cannot read");

  Reader r(in, sizeof(kMagic), in.size());
  std::uint32_t version = 0;
  if (!r.get(version)) throw fail("truncated inside the header");
  if (version != kIoRecordVersion) {
    throw fail(fmt::format("format version {} is not supported (this vrl reads version {})",
                           version, kIoRecordVersion));
  }
  std::int32_t per_decision = 0;
  if (!r.get_text(header_.env_name) || !r.get(header_.control_dt_s) || !r.get(per_decision) ||
      !r.get_text(header_.meta) || !r.get_text(header_.attachment)) {
    throw fail("truncated inside the header");
  }
  header_.control_steps_per_decision = per_decision;
  const std::size_t header_end = r.at;
  std::uint64_t sum = 0;
  if (!r.get(sum)) throw fail("truncated inside the header");
  if (sum != fnv1a(in.data(), header_end)) throw fail("corrupted header: checksum mismatch");
  if (!(header_.control_dt_s > 0.0) || per_decision < 1)
    throw fail("corrupted header: implausible timing");

  // the chunks; only the last may be torn, by a crash while it was written
  while (r.at < in.size()) {
    const std::size_t begin = r.at;
    const std::size_t left = in.size() - begin;
    std::uint32_t number = 0, n = 0;
    const bool head = left >= 12 && std::memcmp(in.data() + begin, kChunk, sizeof(kChunk)) == 0;
    if (head) {
      r.at += sizeof(kChunk);
      r.get(number);
      r.get(n);
    }
    if (!head && left >= 12)
      throw fail(fmt::format("corrupted at byte {}: no trial starts there", begin));
    if (!head || n > kMaxChunkBytes || left < 12 + std::size_t{n} + 8) {
      if (head && n > kMaxChunkBytes)
        throw fail(fmt::format("corrupted at byte {}: a trial of {} bytes", begin, n));
      torn_ = fmt::format("the record ends inside trial {} ({} bytes of it were written)",
                          head ? std::to_string(number) : "after " + std::to_string(trials_.size()),
                          left);
      break;
    }
    const std::size_t events = r.at;
    r.at += n;
    r.get(sum);
    if (sum != fnv1a(in.data() + begin, 12 + std::size_t{n})) {
      if (r.at == in.size()) {
        torn_ = fmt::format("the record's last trial ({}) fails its checksum", number);
        break;
      }
      throw fail(fmt::format("trial {} is corrupted (checksum mismatch)", number));
    }
    if (number != trials_.size() + 1) {
      throw fail(fmt::format("trial {} follows trial {}", number, trials_.size()));
    }
    Trial t;
    t.number = static_cast<int>(number);
    t.events.assign(in, events, n);
    t.voided = !t.events.empty() && t.events.back() == 'V';
    trials_.push_back(std::move(t));
  }
  if (trials_.empty()) raise_stops_at_end();
}

void ReplayEnv::pass_user_stop(const std::atomic<bool>* user_stop,
                               const std::atomic<bool>* user_stop_now) {
  user_stop_ = user_stop;
  user_stop_now_ = user_stop_now;
}

void ReplayEnv::mismatch(const std::string& what) const {
  const int trial = next_trial_ == 0 ? 0 : trials_[next_trial_ - 1].number;
  throw BadInput(fmt::format(
      "record '{}', trial {}, decision {}: {}; the learner did not do what the recorded one did "
      "(another config, initial model or vrl version than the record's?)",
      path_, trial, decision_, what));
}

void ReplayEnv::raise_stops_at_end() {
  // the learner stops where the recorded one stopped: after the last trial, or inside it when
  // the recorded run made it void
  if (next_trial_ < trials_.size()) return;
  const Trial* t = next_trial_ == 0 ? nullptr : &trials_[next_trial_ - 1];
  if (t != nullptr && at_ + (t->voided ? 1 : 0) < t->events.size()) return;
  stop_.store(true);
  if (t != nullptr && t->voided) stop_now_.store(true);
}

Observation ReplayEnv::reset(core::Rng& /*rng*/) {
  if (next_trial_ >= trials_.size()) mismatch("the learner began a trial past the record's end");
  const Trial& t = trials_[next_trial_++];
  at_ = 0;
  decision_ = 0;
  fault_.clear();
  Reader r(t.events, 0, t.events.size());
  // control periods before the first measurement (none today), then the measurement
  const char tag = play_control_periods(r, observer_);
  Observation o;
  std::int64_t wall = 0;
  if (tag != 'R' || !r.get_obs(o) || !r.get(wall))
    mismatch("the record has no reset where the learner began its trial");
  at_ = r.at;
  check_finite(o, "reset");
  raise_stops_at_end();
  return o;
}

void ReplayEnv::check_finite(const Observation& o, const char* where) const {
  // a record is input: checksums prove it whole, not sane (issue 22 item 7)
  const double v[] = {o.theta_rad, o.theta_dot_rad_s, o.x_m, o.x_dot_m_s};
  const char* names[] = {"theta", "theta_dot", "x", "x_dot"};
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(v[i])) {
      const int trial = next_trial_ == 0 ? 0 : trials_[next_trial_ - 1].number;
      throw BadInput(fmt::format("record '{}', trial {}, decision {}: the recorded {} observation has {} = {}, "
                                 "which no measurement gives",
                                 path_, trial, decision_, where, names[i], v[i]));
    }
  }
}

StepResult ReplayEnv::step(double u_m, core::Rng& /*rng*/) {
  if (next_trial_ == 0) mismatch("the learner stepped before any reset");
  const Trial& t = trials_[next_trial_ - 1];
  ++decision_;
  Reader r(t.events, at_, t.events.size());
  const char tag = play_control_periods(r, observer_);
  double u_rec = 0.0;
  std::uint8_t status = 0;
  std::int32_t steps = 0;
  StepResult out;
  std::int64_t wall = 0;
  if (tag != 'S' || !r.get(u_rec) || !r.get(status) || !r.get(steps) || !r.get_obs(out.obs) ||
      !r.get(wall) || status > 2) {
    mismatch(fmt::format("the learner commanded u = {} m where the record has no decision", u_m));
  }
  if (std::bit_cast<std::uint64_t>(u_rec) != std::bit_cast<std::uint64_t>(u_m)) {
    mismatch(
        fmt::format("the learner commanded u = {:.17g} m, the recorded run {:.17g} m", u_m, u_rec));
  }
  out.status = status == 0   ? StepStatus::kRunning
               : status == 1 ? StepStatus::kFailed
                             : StepStatus::kFault;
  out.control_steps = steps;
  check_finite(out.obs, "step's");
  if (out.status == StepStatus::kFault && !r.get_text(fault_))
    mismatch("the record's fault has no reason");
  at_ = r.at;
  raise_stops_at_end();
  if (user_stop_ != nullptr && user_stop_->load()) stop_.store(true);
  if (user_stop_now_ != nullptr && user_stop_now_->load()) {
    stop_.store(true);
    stop_now_.store(true);
  }
  return out;
}

}  // namespace vrl::envs
