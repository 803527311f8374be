#pragma once
// The logic of the networked nodes, without sockets: each node turns one request into one
// reply, so that tests drive it directly and `serve` runs it behind a Server. The simulated
// nodes wrap the same pieces as the embedded environments (envs::VirtualEnv, envs::RealEnv):
// the MuJoCo servo arm (with the pole for the real stage), the simulated haptic device and
// motion tracker with their own noise stream, and envs::VirtualSpace feeding eq. (1).

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "vrl/core/rng.h"
#include "vrl/devices/estimator.h"
#include "vrl/devices/input_device.h"
#include "vrl/devices/tracker.h"
#include "vrl/envs/spaces.h"
#include "vrl/experiment/config.h"
#include "vrl/net/protocol.h"
#include "vrl/net/transport.h"
#include "vrl/physics/arm_world.h"
#include "vrl/tasks/pendulum.h"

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

/// The wall-clock time now in UTC, ISO-8601 with milliseconds: "2026-12-16T14:30:05.123Z".
std::string utc_stamp();

/// Where safety events and link faults go: one line each, "[<UTC ISO-8601>] <node>: <cause>", to
/// stderr and, when opened, to a file that is flushed at every line. Safe to call from several
/// threads (a server's authenticator logs refused clients from its own).
class EventLog {
 public:
  explicit EventLog(std::string node) : node_(std::move(node)) {}
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;
  /// Also writes to `path` (appending). Throws core::InputError when it cannot be opened.
  void open(const std::string& path);
  void log(std::string_view cause);
  /// Events logged so far.
  std::uint64_t count() const { return count_.load(); }
  /// Why a line could not be written to the file ("" while every line was): the file keeps
  /// its whole lines, and the caller reports this at the end of the run.
  std::string write_error() const {
    std::lock_guard<std::mutex> lock(mu_);
    return write_error_;
  }
  /// When false, lines go only to the file.
  void set_echo(bool echo) { echo_ = echo; }
  /// A callback for a server's security events (ServerSecurity::log) that logs here.
  SecurityLog security_log() {
    return [this](const std::string& line) { log(line); };
  }

 private:
  std::string node_;
  mutable std::mutex mu_;
  std::FILE* file_ = nullptr;
  std::string path_;
  std::string write_error_;
  std::atomic<std::uint64_t> count_{0};
  bool echo_ = true;
};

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

/// The robot side's checks on set points (docs/protocol.md, "Safety"): workspace, velocity
/// and acceleration limits, sequence, and age. No allocation unless an event is reported.
class SetPointGuard {
 public:
  SetPointGuard(const experiment::NetParams& net, double control_dt_s);
  /// Starts a trial with the hand at rest at `home_x_m`.
  void reset(double home_x_m);
  /// Why `sp` must not be executed, or an empty string. `delay_s` is the time between the
  /// client stamping the message and its arrival (clock offset included); the smallest delay
  /// seen is taken as the offset, so a message delayed by more than the watchdog is stale.
  std::string check(const pb::SetPoint& sp, bool lockstep, double delay_s);
  /// Records an executed set point.
  void accept(const pb::SetPoint& sp);
  /// True when the violation named by the last check() must stop the arm (not a duplicate).
  bool must_stop() const { return must_stop_; }

 private:
  experiment::NetParams net_;
  double dt_;
  bool started_ = false;
  std::int64_t last_period_ = 0;
  double last_xdot_ = 0.0;
  double min_delay_ = 1e300;
  bool must_stop_ = false;
};

/// The robot node. Simulated: a MuJoCo servo arm (physics::ArmWorld) stepped 1 ms at a time,
/// with the hand truth of every physics step in each RobotState for a simulated device. For the
/// real stage (run.env = "real") the arm carries the MuJoCo pole, as in envs::RealEnv, and each
/// RobotState also holds the true hand and pole-tip markers of every step for a simulated tracker.
/// Safety limits and the watchdog come from the node's own config, never from the client.
class RobotNode final : public NodeLogic {
 public:
  /// `own_model_path` is the node's own arm.model_path (empty: the bundled model); a session
  /// that names another model is refused.
  RobotNode(const experiment::NetParams& local, EventLog& log, std::string own_model_path = {});
  ~RobotNode() override;
  pb::Role role() const override { return pb::ROBOT; }
  std::string open(const pb::Hello& hello) override;
  void handle(const pb::Envelope& request, double now_s, pb::Envelope& reply) override;
  void tick(double now_s) override;
  void stop(std::string_view reason) override;
  std::string_view state() const override;
  void limits(pb::SafetyLimits& out) const override;
  pb::ArmState arm_state() const { return state_; }

 private:
  void controlled_stop(pb::ArmState to, std::string_view cause);

  experiment::NetParams local_;
  EventLog& log_;
  std::string own_model_path_;
  std::unique_ptr<physics::ArmWorld> world_;
  std::unique_ptr<SetPointGuard> guard_;
  experiment::Config cfg_;
  bool lockstep_ = true;
  bool with_pole_ = false;
  int physics_per_control_ = 20;
  pb::ArmState state_ = pb::ARM_INACTIVE;
  double home_x_m_ = 0.0;
  double last_command_s_ = 0.0;
  std::string event_;
};

/// The device node: the simulated haptic device, sampling the hand truth it is sent with
/// noise from its own stream, seeded envs::sensor_seed(run seed) as in the embedded run.
class DeviceNode final : public NodeLogic {
 public:
  explicit DeviceNode(EventLog& log) : log_(log) {}
  pb::Role role() const override { return pb::DEVICE; }
  std::string open(const pb::Hello& hello) override;
  void handle(const pb::Envelope& request, double now_s, pb::Envelope& reply) override;
  void stop(std::string_view reason) override;
  std::string_view state() const override;

 private:
  EventLog& log_;
  std::unique_ptr<devices::SimHapticDevice> device_;
  core::Rng rng_;
  bool stopped_ = false;
};

/// The tracker node: the simulated motion tracker (devices::SimTracker), sampling the marker
/// truth it is sent with noise and dropouts from its own stream, seeded envs::sensor_seed(run
/// seed) as in the embedded envs::RealEnv, and answering with the frames delivered in the period.
/// The estimator is not here: it runs in the learner (envs::RealSpace), where RealEnv runs it.
class TrackerNode final : public NodeLogic {
 public:
  explicit TrackerNode(EventLog& log) : log_(log) {}
  pb::Role role() const override { return pb::TRACKER; }
  std::string open(const pb::Hello& hello) override;
  void handle(const pb::Envelope& request, double now_s, pb::Envelope& reply) override;
  void stop(std::string_view reason) override;
  std::string_view state() const override;
  /// The tracker's messages are new in version 2.
  std::uint32_t min_protocol() const override { return kTrackerProtocolVersion; }

 private:
  EventLog& log_;
  std::unique_ptr<devices::SimTracker> tracker_;
  core::Rng rng_;
  devices::TrackerFrame frame_;
  bool stopped_ = false;
};

/// The virtual-space node: envs::VirtualSpace, the same class as in envs::VirtualEnv, fed with
/// the device readings it is sent (DeviceReading.stream_* at the device's rate, and the newest
/// reading at the period's end).
class VirtualNode final : public NodeLogic {
 public:
  explicit VirtualNode(EventLog& log) : log_(log) {}
  pb::Role role() const override { return pb::VIRTUAL; }
  std::string open(const pb::Hello& hello) override;
  void handle(const pb::Envelope& request, double now_s, pb::Envelope& reply) override;
  void stop(std::string_view reason) override;
  std::string_view state() const override;

 private:
  EventLog& log_;
  std::unique_ptr<envs::VirtualSpace> space_;
  bool stopped_ = false;
  bool in_trial_ = false;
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
  RejectCounts rejects;       ///< frames that failed decoding
  std::uint64_t bad_frames = 0;
};

/// Runs a node behind `server` until options.quit: the Hello/version handshake, one session
/// at a time (a newer Hello replaces it), sequence checks on every request, Heartbeat, Stop,
/// and the node's own requests. Malformed frames are answered with Refused and counted.
ServeStats serve(Server& server, NodeLogic& node, EventLog& log, const ServeOptions& options);

}  // namespace vrl::net
