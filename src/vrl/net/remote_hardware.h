#pragma once
// The network clients of the hardware interfaces: RemoteArm is a robot::Arm, RemoteDevice a
// devices::InputDevice and RemoteTracker a devices::MotionTracker whose implementation is a node
// speaking docs/protocol.md. Each checks what its node sends (sequence, capture times, stamps
// from the future) before anything reaches an estimator, so a node is as trustworthy as an
// embedded class. net::RemoteEnv runs its periods through them; envs::VirtualComposition and
// envs::RealComposition take them like any other implementation (with NodePlant relaying a
// simulated robot node's truth to simulated sensor nodes).
//
// Each client has two faces. The period face (start_trial, set_point, exchange) reports how an
// exchange ended and leaves the lifecycle alone: RemoteEnv decides what a lost link means for the
// run. The interface face (configure, activate, command, latest, poll) opens the session when
// configured, starts the node's trial when activated, and turns any failure into kError with the
// node named in error().

#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vrl/core/lifecycle.h"
#include "vrl/devices/input_device.h"
#include "vrl/devices/tracker.h"
#include "vrl/envs/arm_envs.h"
#include "vrl/experiment/config.h"
#include "vrl/net/event_log.h"
#include "vrl/net/session.h"
#include "vrl/robot/arm.h"

namespace vrl::net {

/// How one exchange of a client with its node ended.
enum class LinkStatus {
  kOk,
  kLost,     ///< no acceptable reply, or the wrong message: the link is lost (why())
  kRefused,  ///< the node refused the request and left its session (why())
  kFault,    ///< the node answered with a fault: a safety event or a sensor error (why(), event())
};

/// What every client needs besides its session.
struct ClientOptions {
  double resume_timeout_s = 10.0;  ///< configure(): how long to wait for the node to answer Hello
  /// net.max_data_age_s: sensors: slack for a stamp ahead of this side's clock, and the oldest a
  /// reply's data may be when its request was sent (s)
  double max_data_age_s = 0.1;
  EventLog* log = nullptr;         ///< rejected readings and frames (may be null)
  const std::atomic<bool>* stop = nullptr;  ///< configure() gives up waiting when it turns true
};

/// The Hello of a run's sessions: its name, clock, seed and resolved config, with the net.*
/// timeouts and frame limit of `c`.
SessionSettings session_settings(const experiment::Config& c, std::string_view name = "learner");
/// The clients' options from `c`'s net.* settings.
ClientOptions client_options(const experiment::Config& c, EventLog* log = nullptr,
                             const std::atomic<bool>* stop = nullptr);

/// The state every client keeps: its session, its options, its lifecycle and its last failure.
class RemoteClient {
 public:
  /// The reason of the last exchange that did not end kOk.
  const std::string& why() const { return why_; }
  /// For kFault: the line for the event log ("" for none).
  const std::string& event() const { return event_; }
  NodeSession& session() { return session_; }
  /// The reason the last reading or frame was refused since the trial began ("" for none).
  const std::string& last_refusal() const { return last_refusal_; }
  /// Period face: TrialStart (trial 1-based; the angle matters to a simulated robot carrying the
  /// pole and to a virtual space, the home to the robot).
  LinkStatus start_trial(std::int64_t trial, double theta0_rad, double home_x_m);

 protected:
  RemoteClient(NodeSession& session, const ClientOptions& options)
      : session_(session), options_(options) {}
  // one exchange: kOk with the reply, or the outcome with why_ set
  LinkStatus exchange(pb::Envelope& req, const pb::Envelope*& reply);
  // interface face: open the session if needed and restart the lifecycle; true when kInactive
  bool configure_session(core::LifecycleState& life);
  // interface face: TrialStart and kActive; false (kError) when the node did not start it
  bool start_trial_session(core::LifecycleState& life, std::int64_t trial, double theta0_rad,
                           double home_x_m);
  // Stop to the node (best effort) and kEstopped, latched until configure()
  void estop_session(core::LifecycleState& life, std::string_view reason);
  // counts a refused reading or frame and logs it (the first ten, then every thousandth)
  void reject(std::uint64_t& counter, std::string_view what, const std::string& why);
  // a stamp from the node, on this side's clock, and whether it is not from the future
  bool stamp_believed(double source_stamp_s, double& local_s) const;
  // whether data stamped `local_s` (this side's clock) was older than net.max_data_age_s when the
  // request that fetched it was sent; if so why_ and event_ name the piece ("device: reading is
  // 5.00 s old ...")
  bool too_old(double local_s, std::string_view what);

  NodeSession& session_;
  ClientOptions options_;
  std::string why_;
  std::string event_;
  std::string last_refusal_;
  std::int64_t trials_ = 0;
};

/// A robot node as a robot::Arm. activate() starts a trial on the node (TrialStart, with the
/// angle set by set_trial_angle() for a simulated node carrying the pole); command() sends one
/// SetPoint and waits for the RobotState, which measure() then reports.
class RemoteArm final : public robot::Arm, public RemoteClient {
 public:
  RemoteArm(NodeSession& session, const ClientOptions& options) : RemoteClient(session, options) {}

  void configure() override;
  void activate(double home_x_m) override;
  void deactivate() override { life_.deactivate(); }
  /// Sends Stop to the node (the arm makes a controlled stop) and latches kEstopped.
  void estop(std::string_view reason) override;
  core::Lifecycle state() const override { return life_.state(); }
  std::string_view error() const override { return life_.error(); }
  void command(const robot::SetPoint& sp) override;
  /// The hand the node reported after the last set point or hold, at the period's end.
  robot::HandMeasurement measure() const override;

  /// The initial pendulum angle the next TrialStart carries: a simulated robot node carrying the
  /// pole starts it there; a real arm ignores it.
  void set_trial_angle(double theta0_rad) { theta0_rad_ = theta0_rad; }
  /// A warm-up period from trial time `t_start_s`: the node holds the hand and answers with the
  /// period's truth. Faults the arm (kError) when the period does not run.
  void hold(std::int64_t period, double t_start_s);

  /// Period face: one SetPoint; on kOk, reply() is the node's RobotState (its event empty and the
  /// arm active). A safety event or an inactive arm is kFault, with why() "robot: ...".
  LinkStatus set_point(std::int64_t period, double t_s, double x_m, double xdot_m_s, bool hold,
                       double data_age_s);
  /// The last RobotState, valid after a kOk set_point() until the session's next request.
  const pb::RobotState& reply() const { return *reply_; }
  bool has_reply() const { return reply_ != nullptr; }

 private:
  core::LifecycleState life_;
  double theta0_rad_ = 0.0;
  bool have_seq_ = false;
  std::uint64_t last_seq_ = 0;
  const pb::RobotState* reply_ = nullptr;
};

/// A device node as a devices::InputDevice. Each control period's exchange (driven by NodePlant,
/// or by RemoteEnv) asks for the readings delivered by the period's end; latest(now) then answers
/// from them: the stream entry of the newest physics step at or before `now`, or the newest
/// reading once `now` reaches the period's end. Readings that fail check_reading or come stamped
/// from the future are delivered as no reading, counted and logged. The protocol carries no force
/// command: send_force() checks its input and renders nothing.
class RemoteDevice final : public devices::InputDevice, public RemoteClient {
 public:
  RemoteDevice(NodeSession& session, const ClientOptions& options);

  void configure() override;
  void activate() override;
  void deactivate() override { life_.deactivate(); }
  void estop(std::string_view reason) override;
  core::Lifecycle state() const override { return life_.state(); }
  std::string_view error() const override { return life_.error(); }
  devices::DeviceReading latest(double now_s) const override;
  void send_force(double fx_N, double fy_N, double fz_N) override;

  /// Period face: the node's trial restarts; the checks forget the last trial's readings.
  void begin_trial();
  /// Period face: DeviceInput for the period ending at `t_end_s`, with the hand truth of
  /// `truth` (a simulated robot's RobotState; null for none), and the checks of the reply.
  /// A device error is kFault with why() "device: ...".
  LinkStatus exchange(std::int64_t period, double t_end_s, const pb::RobotState* truth);
  /// The last reply as checked: refused readings marked invalid (what a virtual node is given).
  const pb::DeviceReading& reading() const { return checked_; }
  /// Whether the last reply's stamp was believed, and that stamp on this side's clock.
  bool stamp_ok() const { return stamp_ok_; }
  double stamp_local_s() const { return stamp_local_s_; }
  /// Stream entries received since begin_trial() in replies whose stamp was believed.
  std::uint64_t stream_entries() const { return stream_entries_; }
  /// Stream entries received since begin_trial(), whatever became of them.
  std::uint64_t stream_received() const { return stream_received_; }
  /// Stream entries since begin_trial() that passed every check and carried a reading.
  std::uint64_t stream_accepted() const { return stream_accepted_; }

  /// Interface face: the exchange of a period, faulting the device when it fails.
  void run_period(std::int64_t period, double t_end_s, const pb::RobotState* truth);

 private:
  mutable core::LifecycleState life_;
  pb::DeviceReading checked_;
  std::vector<double> stream_truth_t_s_;  // the truth time of each stream entry
  double t_end_s_ = 0.0;
  bool have_period_ = false;
  bool stamp_ok_ = false;
  double stamp_local_s_ = 0.0;
  std::uint64_t last_stream_seq_ = 0, last_reading_seq_ = 0;
  double last_stream_t_s_ = 0.0, last_reading_t_s_ = 0.0;
  std::uint64_t stream_entries_ = 0;
  std::uint64_t stream_received_ = 0;
  std::uint64_t stream_accepted_ = 0;
};

/// A tracker node as a devices::MotionTracker. Each control period's exchange asks for the frames
/// delivered by the period's end; poll(now) hands them out, oldest first, once `now` reaches the
/// period's last physics step (its end, without truth). Frames that fail check_frame, or all of a
/// reply stamped from the future, are dropped, counted and logged: the estimator sees a missing
/// frame, as on a dropout.
class RemoteTracker final : public devices::MotionTracker, public RemoteClient {
 public:
  RemoteTracker(NodeSession& session, const ClientOptions& options);

  void configure() override;
  void activate() override;
  void deactivate() override { life_.deactivate(); }
  void estop(std::string_view reason) override;
  core::Lifecycle state() const override { return life_.state(); }
  std::string_view error() const override { return life_.error(); }
  bool poll(double now_s, devices::TrackerFrame& out) override;

  /// Period face: the node's trial restarts; the checks forget the last trial's frames.
  void begin_trial();
  /// Period face: TrackerInput for the period ending at `t_end_s`, with the marker truth of
  /// `truth` when it has any (null for none). A tracker error is kFault with why() "tracker: ...".
  LinkStatus exchange(std::int64_t period, double t_end_s, const pb::RobotState* truth);
  /// The frames of the last exchange that passed the checks, oldest first.
  const std::vector<devices::TrackerFrame>& frames() const { return frames_; }
  bool stamp_ok() const { return stamp_ok_; }
  double stamp_local_s() const { return stamp_local_s_; }

  /// Interface face: the exchange of a period, faulting the tracker when it fails.
  void run_period(std::int64_t period, double t_end_s, const pb::RobotState* truth);

 private:
  core::LifecycleState life_;
  std::vector<devices::TrackerFrame> frames_;
  std::size_t next_ = 0;    // the next frame poll() hands out
  double release_s_ = 0.0;  // poll() hands frames out from this trial time on
  bool stamp_ok_ = false;
  double stamp_local_s_ = 0.0;
  std::uint64_t last_frame_seq_ = 0;
  double last_frame_t_s_ = 0.0;
};

/// The plant of a composition over simulated nodes in lockstep: the robot node steps its own
/// world, and each control period this relays its truth to the sensor nodes (one exchange each
/// per period), so the composition over RemoteArm and RemoteDevice or RemoteTracker computes the
/// embedded run's numbers. With real hardware behind the nodes use envs::WallClockPlant instead.
class NodePlant final : public envs::Plant {
 public:
  /// `device` or `tracker` may be null (the stage has one of them).
  NodePlant(RemoteArm& arm, RemoteDevice* device, RemoteTracker* tracker)
      : arm_(arm), device_(device), tracker_(tracker) {}
  void begin_trial(double theta0_rad) override { arm_.set_trial_angle(theta0_rad); }
  void begin_period(std::int64_t index, double t_start_s, double t_end_s, bool hold) override;
  void physics_step(double /*t_s*/, bool /*hold*/, core::Rng& /*rng*/) override {}

 private:
  RemoteArm& arm_;
  RemoteDevice* device_;
  RemoteTracker* tracker_;
};

}  // namespace vrl::net
