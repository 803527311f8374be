#pragma once
// The virtual and real environments with their parts in other processes: RemoteEnv implements
// envs::Env, so experiment::run_learning runs unchanged whether its environment is embedded or
// remote. It is the "computer for learning and control" of the paper: it plans each decision's
// minimum-jerk move and sends one set point per control period to the robot node. Virtual: it
// relays the simulated hand truth to the device node and the device reading to the
// virtual-space node, and returns the virtual space's state. Real: it relays the marker truth
// to the tracker node and runs the pendulum estimator (envs::RealSpace, as envs::RealEnv does)
// on the frames the tracker sends back.

#include <array>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <optional>

#include "vrl/devices/tracker.h"
#include "vrl/envs/control_loop.h"
#include "vrl/envs/env.h"
#include "vrl/envs/spaces.h"
#include "vrl/experiment/config.h"
#include "vrl/net/nodes.h"
#include "vrl/net/realtime.h"
#include "vrl/net/remote_hardware.h"
#include "vrl/net/session.h"
#include "vrl/net/transport.h"
#include "vrl/robot/min_jerk.h"

namespace vrl::net {

/// Where the nodes listen. Virtual uses robot, device and virt; real uses robot and tracker.
struct Endpoints {
  std::string robot;
  std::string device;
  std::string virt;
  std::string tracker;
};

struct RemoteOptions {
  Endpoints endpoints;
  ClientSecurity security;
  /// Set asynchronously to stop: the current decision ends as a fault and every node is
  /// sent Stop.
  const std::atomic<bool>* stop = nullptr;
  /// Safety events and link faults (the caller's; may be null).
  EventLog* log = nullptr;
  /// Name in Hello, for the nodes' logs.
  std::string name = "learner";
};

class RemoteEnv final : public envs::Env {
 public:
  /// Checks the config (throws core::InputError; run.env must be "virtual" or "real") and
  /// prepares the links; nothing is sent until the first reset().
  RemoteEnv(const experiment::Config& c, const RemoteOptions& options);
  /// Sends Stop to every node (best effort), so the arm is left stopped.
  ~RemoteEnv() override;

  std::string_view name() const override { return experiment::to_string(c_.run.env); }
  /// Opens the sessions if needed (waiting up to net.resume_timeout_s for silent nodes), then
  /// starts a trial on every node and runs the sensors' warm-up. When a node does not return,
  /// the trial is void: the next step() reports kFault and gave_up() turns true.
  envs::Observation reset(core::Rng& rng) override;
  envs::StepResult step(double u_m, core::Rng& rng) override;
  int control_steps_per_decision() const override { return steps_per_decision_; }
  double control_dt_s() const override { return c_.timing.control_dt_s; }

  std::string_view fault() const override { return fault_; }
  /// True when a lost node did not return within net.resume_timeout_s: the run cannot go on.
  bool gave_up() const { return gave_up_; }
  /// Sends Stop to every node with an open session (a session stopped is no longer open, so a
  /// node is told once).
  void stop_all(const std::string& reason);
  /// The safety supervisor's ends (envs::Env): the run's normal end and its faults both stop
  /// every node at once, once, before the environment is destroyed (the robot holds the arm,
  /// the sensors deactivate); the destructor then sends nothing more. Call them from the thread
  /// that runs the trials.
  void shutdown() override { stop_all("the learner finished"); }
  void estop(std::string_view reason) override { stop_all(std::string(reason)); }
  /// No driver thread: every call on a link has its own reply timeout (net.reply_timeout_s) and
  /// a node that does not answer faults its piece, so nothing here can hang.
  bool needs_watchdog() const override { return false; }
  std::vector<LinkStats> link_stats() const;
  /// Realtime timing so far (empty in lockstep). Read it after stop_all().
  const TimingLog& timing() const { return timing_; }
  /// Realtime: decisions that were not ready at their period (the move went on meanwhile).
  std::uint64_t late_decisions() const { return late_decisions_; }

 private:
  bool open_all(double wait_s);
  // one exchange on a session: the reply, or null with the run's fault set
  const pb::Envelope* exchange(NodeSession& l, pb::Envelope& req);
  // what a client's exchange means for the run: true on kOk; otherwise the fault is set (and a
  // lost link stops every node)
  bool accept(LinkStatus s, RemoteClient& c);
  void lose(NodeSession& l, const std::string& why);
  bool period(std::int64_t index, double t_start_s, double t_end_s, bool hold, double x_m, double xdot_m_s,
              double& x_measured_m);
  // the measuring half of a period, after the robot's state
  bool measure_virtual(std::int64_t index, double t_end_s, const pb::RobotState& rs, double& x_measured_m);
  bool measure_real(std::int64_t index, double t_end_s, const pb::RobotState& rs, double& x_measured_m);
  bool stop_requested() const { return options_.stop != nullptr && options_.stop->load(); }
  // one control period's outcome, as the learner's thread consumes it
  using PeriodOut = envs::PeriodResult;
  bool control_period(double late_s, PeriodOut& out);
  void start_loop();
  void stop_loop();

  experiment::Config c_;
  RemoteOptions options_;
  bool realtime_ = false;
  std::unique_ptr<zmq::context_t> ctx_;
  std::vector<std::unique_ptr<NodeSession>> links_;
  // the interface clients over the links, used through their period face
  std::unique_ptr<RemoteArm> robot_;
  std::unique_ptr<RemoteDevice> device_;    // virtual
  NodeSession* virt_ = nullptr;             // virtual
  std::unique_ptr<RemoteTracker> tracker_;  // real
  // real: the estimator on the learner's side
  std::optional<envs::RealSpace> real_;
  int steps_per_decision_;
  robot::HandPlanner plan_;
  double t_s_ = 0.0;
  std::int64_t period_ = 0;
  std::int64_t trial_ = 0;
  envs::Observation obs_;
  bool obs_valid_ = false;
  std::atomic<bool> pending_fault_{false};
  bool gave_up_ = false;
  bool ever_open_ = false;
  bool ever_warmed_ = false;  // a trial's warm-up gave a valid measurement (the set-up works)
  std::string fault_;
  // realtime: absolute deadlines and the timing of every period
  PeriodClock clock_;
  TimingLog timing_;
  double obs_stamp_s_ = 0.0;  // source time of the measurement behind obs_, learner's clock
  int overruns_in_a_row_ = 0;
  // realtime: the control thread, the decision it is handed, and the periods it hands back
  std::thread loop_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool quit_loop_ = false;
  bool has_u_ = false;
  double u_ = 0.0;
  std::array<PeriodOut, 64> results_{};
  std::uint64_t head_ = 0, tail_ = 0;
  std::uint64_t late_decisions_ = 0;
  envs::Observation last_obs_;  // the learner thread's view of the newest state
  bool last_valid_ = false;
};

}  // namespace vrl::net
