#pragma once
// The record of a run's input and output: every measurement that entered the learner and
// every command that left it, with times, so that a run can be audited afterwards and its
// learner run again without any world (ReplayEnv).
//
// Layout (little-endian), format version kIoRecordVersion:
//   8 bytes  magic "VRLIOREC"
//   u32      format version
//   u32      length N, then N bytes: the environment's name
//   f64      control period (s); i32 control periods per decision
//   u32      length M, then M bytes: the writer's description (vrl: JSON with the config)
//   u32      length A, then A bytes: an attachment kept whole (vrl: the initial model file)
//   u64      FNV-1a checksum of every byte before it
// then one chunk per trial, written when the trial is over (so a crash loses at most the
// trial in progress):
//   4 bytes  "TRIA"; u32 trial (from 1); u32 payload length P; P bytes of events
//   u64      FNV-1a checksum of the chunk's bytes before it
// Events, each a tag byte and its fields:
//   'R' reset: f64 theta, theta_dot, x, x_dot (the first measurement); i64 wall ns
//   'C' control period: f64 t_s, x_command_m, x_measured_m, theta_rad
//   'S' decision: f64 u_m (the learner's command); u8 status (0 running, 1 failed, 2 fault);
//       i32 control periods; f64 theta, theta_dot, x, x_dot (the measurement after it);
//       i64 wall ns; for a fault, u32 length and the reason's text
//   'V' the trial was made void by the user's second stop (nothing of it was learned)
// Wall times are nanoseconds of a monotonic clock since the record was opened: they are what
// the run's timing was, not reproducible.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "vrl/envs/env.h"

namespace vrl::envs {

inline constexpr std::uint32_t kIoRecordVersion = 1;

/// What a record holds besides its stream. The environment's name and timing are the
/// recorded environment's; `meta` and `attachment` are the writer's, kept verbatim.
struct IoRecordHeader {
  std::string env_name;
  double control_dt_s = 0.0;
  int control_steps_per_decision = 0;
  std::string meta;
  std::string attachment;
};

/// An environment that passes every call to another one and writes what went in and out to a
/// record file. The caller must keep `inner` alive, and set observers on this one.
class RecordingEnv final : public Env, private ControlObserver {
 public:
  /// Creates `path` (refusing one that exists) and writes the header. Throws core::InputError
  /// naming the file when it cannot be created or written.
  RecordingEnv(Env& inner, const std::filesystem::path& path, IoRecordHeader header);
  ~RecordingEnv() override;
  RecordingEnv(const RecordingEnv&) = delete;
  RecordingEnv& operator=(const RecordingEnv&) = delete;

  std::string_view name() const override { return inner_.name(); }
  Observation reset(core::Rng& rng) override;
  StepResult step(double u_m, core::Rng& rng) override;
  int control_steps_per_decision() const override { return inner_.control_steps_per_decision(); }
  double control_dt_s() const override { return inner_.control_dt_s(); }
  std::string_view fault() const override { return inner_.fault(); }
  void shutdown() override { inner_.shutdown(); }
  void estop(std::string_view reason) override { inner_.estop(reason); }
  std::string_view safety_stop() const override { return inner_.safety_stop(); }
  std::int64_t late_periods() const override { return inner_.late_periods(); }
  bool paced() const override { return inner_.paced(); }
  bool needs_watchdog() const override { return inner_.needs_watchdog(); }
  safety::CallMonitor* call_monitor() override { return inner_.call_monitor(); }

  /// Writes the trial just ended (else the next reset() or close() does). Throws
  /// core::InputError naming the file when the write fails.
  void end_trial() { flush_trial(); }
  /// Marks the trial in progress void: the run ended it by a second stop or a fault.
  void void_trial();
  /// Writes the trial in progress and closes the file. Throws core::InputError naming the
  /// file when a write fails; what was written before stays whole.
  void close();

 private:
  void on_control_step(const ControlSample& s) override;
  void flush_trial();

  Env& inner_;
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::string chunk_;  // the trial in progress, its events only
  int trial_ = 0;      // the trial in progress; 0 before the first
  bool voided_ = false;  // the trial in progress was marked void
  int trials_begun_ = 0;
  std::chrono::steady_clock::time_point t0_;
};

/// The counterpart: an environment that plays a record back to a learner, and checks that
/// every command the learner gives is bit for bit the recorded one.
class ReplayEnv final : public Env {
 public:
  /// Reads the whole record. A last chunk cut short by a crash is dropped and reported by
  /// torn(); anything else malformed throws core::InputError naming the file and the place.
  explicit ReplayEnv(const std::filesystem::path& path);

  const IoRecordHeader& header() const { return header_; }
  int trials() const { return static_cast<int>(trials_.size()); }
  /// The trials the learner has begun so far (reset() played them).
  int played() const { return static_cast<int>(next_trial_); }
  /// Why the record's end was dropped (a crash mid-write); empty when the record is whole.
  const std::string& torn() const { return torn_; }
  /// The learner's stop requests, raised when the record runs out: `stop` after its last
  /// trial; `stop_now` too when the recorded run made that trial void. A user's stop
  /// (`user_stop`, `user_stop_now`, may be null) is passed through at every decision.
  const std::atomic<bool>* stop() const { return &stop_; }
  const std::atomic<bool>* stop_now() const { return &stop_now_; }
  void pass_user_stop(const std::atomic<bool>* user_stop, const std::atomic<bool>* user_stop_now);

  std::string_view name() const override { return header_.env_name; }
  Observation reset(core::Rng& rng) override;
  StepResult step(double u_m, core::Rng& rng) override;
  int control_steps_per_decision() const override { return header_.control_steps_per_decision; }
  double control_dt_s() const override { return header_.control_dt_s; }
  std::string_view fault() const override { return fault_; }

 private:
  struct Trial {
    int number = 0;
    std::string events;
    bool voided = false;
  };
  [[noreturn]] void mismatch(const std::string& what) const;
  // throws BadInput naming the trial when a recorded observation is not finite
  void check_finite(const Observation& o, const char* where) const;
  void raise_stops_at_end();

  std::string path_;
  IoRecordHeader header_;
  std::vector<Trial> trials_;
  std::string torn_;
  std::size_t next_trial_ = 0;  // index of the trial reset() plays next
  std::size_t at_ = 0;          // read position in the current trial's events
  int decision_ = 0;
  std::string fault_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> stop_now_{false};
  const std::atomic<bool>* user_stop_ = nullptr;
  const std::atomic<bool>* user_stop_now_ = nullptr;
};

}  // namespace vrl::envs
