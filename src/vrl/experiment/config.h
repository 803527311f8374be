#pragma once
// The whole configuration of a run: plain structs with defaults, read and written in one place.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "vrl/envs/arm_envs.h"
#include "vrl/envs/env.h"
#include "vrl/envs/sim_env.h"
#include "vrl/learning/learner.h"
#include "vrl/learning/actor_critic.h"

namespace vrl::experiment {

/// Rewards of eq. (3), on vrl's levels (see docs/paper-notes.md).
struct RewardParams {
  double alive = 0.0;     ///< r while inside the region
  double failure = -1.0;  ///< r on leaving it
};

/// The stage of the study a run learns in (run.env).
enum class EnvKind {
  kSim,      ///< the ideal arm and eq. (1): the paper's computer simulation
  kVirtual,  ///< the servo arm moves the input device; eq. (1) is driven by the measured hand
  kReal,     ///< the servo arm carries the pole, seen through the motion tracker
};

/// "sim", "virtual" or "real".
std::string_view to_string(EnvKind e);
/// Parses run.env; throws core::InputError for an unknown name.
void from_string(std::string_view text, EnvKind& out);
/// The environment named `text`, or nothing for a name that is none.
std::optional<EnvKind> find_env_kind(std::string_view text);
/// The names of a chain of stages, as folders, JSON and pages write them.
std::vector<std::string> stage_names(const std::vector<EnvKind>& stages);

/// How the networked nodes keep time (net.clock).
enum class Clock {
  kLockstep,  ///< simulated time: every period waits for its exchanges
  kRealtime,  ///< each control period on the wall clock
};

/// "lockstep" or "realtime".
std::string_view to_string(Clock c);
/// Parses net.clock; throws core::InputError for an unknown name.
void from_string(std::string_view text, Clock& out);

/// The trial loop and its stop rule.
struct RunParams {
  EnvKind env = EnvKind::kSim;
  learning::LearnerKind learner = learning::LearnerKind::kActorCritic;  ///< which learner learns
  std::int64_t seed = 1;
  int max_trials = 30000;         ///< stop here if the stop rule was not met
  int success_steps = 30000;      ///< control steps held for a success (10 min at 20 ms)
  int successes_to_stop = 6;      ///< stop after this many consecutive successes ("more than five")
  double trace_seconds = 60.0;    ///< length of the per-step trace of the last trial (Fig. 7)
  int checkpoint_every = 100;     ///< save the model every this many trials (0: only at the end)
};

/// The networked nodes (vrl node, vrl up; docs/protocol.md): clock, addresses, timeouts and the
/// robot side's safety limits. Checked by net::validate, not by validate(Config).
struct NetParams {
  Clock clock = Clock::kLockstep;
  std::string bind_host = "127.0.0.1";  ///< where nodes listen; any other address requires CURVE
  int base_port = 47810;                ///< robot, device, virtual, tracker listen on base + 0, 1, 2, 3
  double heartbeat_s = 0.1;             ///< a quiet link sends a heartbeat this often
  double reply_timeout_s = 1.0;         ///< a node that does not answer this long is silent
  double resume_timeout_s = 10.0;       ///< how long a run waits for a silent node to return
  double watchdog_s = 0.5;              ///< robot: no set point for this long stops the arm
  double max_data_age_s = 0.1;          ///< realtime: no set point from a measurement older than this
  double x_min_m = -0.3;                ///< robot workspace along x
  double x_max_m = 0.3;
  double v_max_m_s = 2.0;               ///< robot: largest set-point velocity
  double a_max_m_s2 = 100.0;            ///< robot: largest set-point acceleration
  int max_overruns = 3;                 ///< realtime: this many late periods in a row stop the robot
  int max_message_bytes = 65536;        ///< larger messages are rejected and counted
};

/// The stand-in world a run gets by default: the one calibrated to the paper's Table 1
/// (docs/results.md, "The calibrated default world"). The hardware libraries' own defaults
/// (envs::HardwareParams{}) are the laggier world of configs/laggy.toml.
envs::HardwareParams calibrated_hardware();

/// One setting of a hardware plugin's own ([plugin] in the config), as the plugin declares it
/// (plugin/hardware_plugin.h, VRL_HARDWARE_PLUGIN_SETTINGS). Read back from a run's own
/// config.toml, where no plugin declares it, only `key` and `value` are known.
struct PluginSetting {
  std::string key;  ///< plugin.KEY: lower case letters, digits and '_'
  std::string unit;
  double value = 0.0;  ///< the default until the config or --set gives one
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::string doc;
};

struct Config {
  RunParams run;
  RewardParams reward;
  learning::LearnerParams learner;
  learning::LinearParams linear;  ///< the linear learner's (run.learner = "linear")
  learning::LqrParams lqr;        ///< the model-based learner's (run.learner = "lqr")
  envs::TaskParams task;
  envs::TimingParams timing;
  envs::HardwareParams hardware = calibrated_hardware();
  NetParams net;
  /// The hardware plugin's own settings, in the order it declares them; empty without one.
  std::vector<PluginSetting> plugin;
  /// The value of plugin.KEY; throws core::InputError when the plugin declared no such setting.
  double plugin_value(std::string_view key) const;
};

/// Lists every field once, for reading (C = Config) and for writing (C = const Config).
template <class V, class C>
void visit(V& v, C& c) {
  v("run.env", c.run.env, "sim | virtual | real");
  v("run.learner", c.run.learner, "actor_critic | linear | lqr (vrl learn --list-learners)");
  v("run.seed", c.run.seed);
  v("run.max_trials", c.run.max_trials);
  v("run.success_steps", c.run.success_steps, "control steps");
  v("run.successes_to_stop", c.run.successes_to_stop);
  v("run.trace_seconds", c.run.trace_seconds, "s");
  v("run.checkpoint_every", c.run.checkpoint_every, "trials");
  v("reward.alive", c.reward.alive);
  v("reward.failure", c.reward.failure);
  auto& l = c.learner;
  v("learner.mu_theta", l.mu[0], "1/rad");
  v("learner.mu_theta_dot", l.mu[1], "s/rad");
  v("learner.mu_x", l.mu[2], "1/m");
  v("learner.mu_x_dot", l.mu[3], "s/m");
  v("learner.a_min", l.a_min);
  v("learner.e_max", l.e_max);
  v("learner.max_units", l.max_units);
  v("learner.alpha", l.alpha);
  v("learner.beta", l.beta);
  v("learner.lambda", l.lambda);
  v("learner.gamma", l.gamma, "per decision");
  v("learner.trace_threshold", l.trace_threshold);
  v("learner.u_max_m", l.u_max_m, "m");
  v("learner.u_bias_m", l.u_bias_m, "m");
  v("learner.sigma_max", l.sigma_max);
  v("learner.sigmoid", l.sigmoid);
  v("learner.trace_timing", l.trace_timing);
  v("learner.actor_trace", l.actor_trace);
  v("learner.failure_value", l.failure_value);
  v("linear.sigma0", c.linear.sigma0, "normalised gain units");
  v("linear.sigma_min", c.linear.sigma_min, "normalised gain units");
  v("linear.sigma_max", c.linear.sigma_max, "normalised gain units");
  v("linear.grow", c.linear.grow);
  v("linear.shrink", c.linear.shrink);
  v("linear.forget", c.linear.forget, "best hold's factor per trial that misses it");
  v("lqr.min_transitions", c.lqr.min_transitions, "decisions before the first fit");
  v("lqr.ridge", c.lqr.ridge, "per transition, normalised units");
  v("lqr.r", c.lqr.r, "weight of (u / u_max)^2");
  v("lqr.explore", c.lqr.explore, "u_max");
  auto& t = c.task;
  v("pendulum.alpha1", t.pendulum.alpha1);
  v("pendulum.dt_s", t.pendulum.dt_s, "s");
  v("pendulum.g_m_s2", t.pendulum.g_m_s2, "m/s^2");
  v("pendulum.length_m", t.pendulum.length_m, "m");
  v("pendulum.integrator", t.pendulum.integrator);
  v("failure.x_max_m", t.failure.x_max_m, "m");
  v("failure.theta_max_deg", t.failure.theta_max_deg, "deg");
  v("planner.move_duration_s", t.planner.move_duration_s, "s");
  v("planner.setpoint_period_s", t.planner.setpoint_period_s, "s");
  v("task.theta0_std_deg", t.theta0_std_deg, "deg");
  v("task.accel_sampling", t.accel_sampling);
  v("timing.physics_dt_s", c.timing.physics_dt_s, "s");
  v("timing.control_dt_s", c.timing.control_dt_s, "s");
  v("timing.decision_dt_s", c.timing.decision_dt_s, "s");
  auto& hw = c.hardware;
  v("hardware.warmup_s", hw.warmup_s, "s");
  v("arm.model_path", hw.arm.model_path, "MJCF file; empty = the bundled model");
  v("arm.hand_height_m", hw.arm.hand_height_m, "m");
  v("servo.bandwidth_hz", hw.arm.servo.bandwidth_hz, "Hz");
  v("servo.damping_ratio", hw.arm.servo.damping_ratio);
  v("servo.command_delay_s", hw.arm.servo.command_delay_s, "s");
  v("servo.tracking_gain_error", hw.arm.servo.tracking_gain_error, "fraction");
  v("servo.feedforward_gain", hw.arm.servo.feedforward_gain);
  v("servo.extrapolate_max_s", hw.arm.servo.extrapolate_max_s, "s");
  v("pole.length_m", hw.arm.pole.length_m, "m, hinge to centre of mass");
  v("pole.mass_kg", hw.arm.pole.mass_kg, "kg");
  v("pole.rod_inertia_kgm2", hw.arm.pole.rod_inertia_kgm2, "kg m^2 about the centre of mass");
  v("pole.hinge_damping_Nms", hw.arm.pole.hinge_damping_Nms, "N m s");
  v("pole.hinge_friction_Nm", hw.arm.pole.hinge_friction_Nm, "N m");
  v("pole.friction_model", hw.arm.pole.friction_model, "constraint (MuJoCo frictionloss) | torque (explicit, regularised)");
  v("pole.friction_velocity_rad_s", hw.arm.pole.friction_velocity_rad_s, "rad/s, the torque model's linear zone");
  devices::visit(v, hw.device);
  devices::visit(v, hw.tracker);
  devices::visit(v, hw.hand_estimator);
  devices::visit(v, hw.pendulum_estimator);
  devices::visit(v, hw.hand_fit);
  v("hardware.hand_accel", hw.hand_accel, "virtual: fit | difference");
  v("safety.call_timeout_s", hw.safety.call_timeout_s, "s; a hardware call running longer is hung");
  v("safety.max_tracking_error_m", hw.safety.max_tracking_error_m, "m, measured hand against its set point");
  v("safety.max_measure_age_s", hw.safety.max_measure_age_s, "s, the arm's measurement");
  v("safety.workspace_x_m", hw.safety.workspace_x_m, "m, |measured hand| about x = 0");
  v("safety.max_overrun_s", hw.safety.max_overrun_s, "s, a control period's lateness (wall clock)");
  v("safety.max_late_periods", hw.safety.max_late_periods, "control periods in a row");
  auto& n = c.net;
  v("net.clock", n.clock, "lockstep | realtime");
  v("net.bind_host", n.bind_host, "address nodes listen on; non-loopback requires CURVE");
  v("net.base_port", n.base_port, "robot, device, virtual, tracker on base, +1, +2, +3; 0 = ephemeral");
  v("net.heartbeat_s", n.heartbeat_s, "s");
  v("net.reply_timeout_s", n.reply_timeout_s, "s");
  v("net.resume_timeout_s", n.resume_timeout_s, "s");
  v("net.watchdog_s", n.watchdog_s, "s");
  v("net.max_data_age_s", n.max_data_age_s, "s");
  v("net.x_min_m", n.x_min_m, "m");
  v("net.x_max_m", n.x_max_m, "m");
  v("net.v_max_m_s", n.v_max_m_s, "m/s");
  v("net.a_max_m_s2", n.a_max_m_s2, "m/s^2");
  v("net.max_overruns", n.max_overruns, "control periods in a row");
  v("net.max_message_bytes", n.max_message_bytes, "bytes");
  // last, so that a run without a plugin's settings writes the same text as before them
  for (auto& p : c.plugin) {
    const std::string key = "plugin." + p.key;
    v(key, p.value, p.unit);
  }
}

/// Throws core::InputError naming the first invalid value.
void validate(const Config& c);

/// Reads a config: defaults, then the file (if any), then each `key=value` override in order.
/// Rejects unknown keys, wrong types and out-of-range values with a message naming them.
/// `plugin`: the settings a hardware plugin declares, which [plugin] (and --set plugin.KEY=...)
/// may then give, each checked against its range; without it a [plugin] key is unknown.
Config load_config(const std::string& path, const std::vector<std::string>& overrides,
                   const std::vector<PluginSetting>& plugin = {});

/// A run's own config.toml, as vrl wrote it: as load_config, but the [plugin] settings it holds
/// are taken as recorded (no plugin is loaded to declare them).
Config load_run_config(const std::string& path);

/// The same for a config's TOML text (a run's config.toml, as a record stores it, its [plugin]
/// settings as recorded); `source` names it in messages.
Config config_from_text(const std::string& toml_text, const std::string& source);

/// The config as TOML text, every field written, so a run can be repeated from it.
std::string to_toml(const Config& c);

}  // namespace vrl::experiment
