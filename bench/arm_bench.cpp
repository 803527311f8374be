// Where an arm control period (20 ms of simulated time) goes. Every figure is per control
// period of the default config (timing.physics_dt_s physics steps), so the parts add up; compare
// ratios within one run, the machine is shared.
//   BM_MjStep/arm|arm_pole        bare mj_step on the bundled model, no vrl code
//   BM_ArmWorld/arm|arm_pole      command_hand + ArmWorld::step per physics step (servo, IK,
//                                 gravity compensation, the readings' kinematics)
//   BM_ArmOverMjStep/arm|arm_pole BM_ArmWorld's period over bare mj_step of the model as the
//                                 world runs it, timed in alternation (ratio; goal <= 1.3)
//   BM_HapticDevice               SimHapticDevice::sample + latest per physics step
//   BM_VirtualSpace               the virtual estimators: on_reading per reading, measure + eq. (1)
//   BM_Tracker                    SimTracker::sample + poll per physics step
//   BM_RealSpace                  the PendulumEstimator: on_frame per frame, measure
//   BM_LearnerDecision/K          one decision (5 control periods) at K units
//   BM_Env/virtual|real           whole env.step (all of the above but the learner)
// per_period is the CPU time per control period. VRL_BENCH_SET="timing.physics_dt_s=0.002"
// (';'-separated KEY=VALUE, as vrl's --set) changes the config of every benchmark here.

#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/rng.h"
#include "vrl/core/units.h"
#include "vrl/devices/input_device.h"
#include "vrl/devices/tracker.h"
#include "vrl/envs/arm_envs.h"
#include "vrl/envs/spaces.h"
#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"
#include "vrl/learning/actor_critic.h"
#include "vrl/physics/arm_world.h"
#include "vrl/physics/arm_world_mujoco.h"

namespace {

using namespace vrl;

const experiment::Config& config() {
  static const experiment::Config c = [] {
    std::vector<std::string> sets;
    if (const char* env = std::getenv("VRL_BENCH_SET")) {
      std::string s = env;
      for (std::size_t pos = 0; pos <= s.size();) {
        const std::size_t end = std::min(s.find(';', pos), s.size());
        if (end > pos) sets.push_back(s.substr(pos, end - pos));
        pos = end + 1;
      }
    }
    return experiment::load_config("", sets);
  }();
  return c;
}

int physics_per_control() {
  return core::steps_per(config().timing.physics_dt_s, config().timing.control_dt_s);
}

void per_period(benchmark::State& st, std::int64_t periods) {
  st.counters["per_period"] = benchmark::Counter(static_cast<double>(periods),
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// bare MuJoCo: the model as shipped, the configured timestep, no applied forces; the state is
// put back every second so that the free-swinging arm stays near its working pose
void BM_MjStep(benchmark::State& st, bool with_pole) {
  char err[1000] = "";
  mjModel* m = mj_loadXML(physics::bundled_model_path(with_pole).c_str(), nullptr, err, sizeof err);
  VRL_CHECK(m != nullptr);
  mjData* d = mj_makeData(m);
  m->opt.timestep = config().timing.physics_dt_s;
  d->qpos[0] = 0.4;
  d->qpos[1] = 1.2;
  d->qpos[2] = -1.6;
  mj_forward(m, d);
  std::vector<mjtNum> q0(d->qpos, d->qpos + m->nq);
  const int n = physics_per_control();
  std::int64_t periods = 0;
  for (auto _ : st) {
    for (int k = 0; k < n; ++k) mj_step(m, d);
    if (++periods % 50 == 0) {
      mju_copy(d->qpos, q0.data(), m->nq);
      mju_zero(d->qvel, m->nv);
    }
    benchmark::DoNotOptimize(d->qpos[0]);
  }
  per_period(st, periods);
  mj_deleteData(d);
  mj_deleteModel(m);
}
BENCHMARK_CAPTURE(BM_MjStep, arm, false);
BENCHMARK_CAPTURE(BM_MjStep, arm_pole, true);

// one control period as an environment drives the arm: one set point, then one
// ArmWorld::step per physics step, with the readings the sensors take; returns their sum
double arm_period(physics::ArmWorld& w, double h, int n, bool with_pole) {
  // a slow 4 cm sine keeps the servo busy without leaving the workspace
  const double t = w.time_s();
  w.command_hand(0.04 * std::sin(2.0 * t), 0.08 * std::cos(2.0 * t), 0.0);
  double sink = 0.0;
  for (int k = 0; k < n; ++k) {
    w.step(h);
    sink += w.hand_x_m() + w.hand_z_m();
    if (with_pole) sink += w.marker_position(physics::Marker::kPoleTip)[0];
  }
  return sink;
}

void BM_ArmWorld(benchmark::State& st, bool with_pole) {
  const auto& c = config();
  physics::ArmWorld w(envs::arm_params(c.hardware, c.timing, with_pole));
  w.reset(0.0, 0.01);
  const double h = c.timing.physics_dt_s;
  const int n = physics_per_control();
  std::int64_t periods = 0;
  double sink = 0.0;
  for (auto _ : st) {
    sink += arm_period(w, h, n, with_pole);
    if (++periods % 50 == 0 && with_pole) {
      st.PauseTiming();
      w.reset(0.0, 0.01);  // the pole falls within a second or two
      st.ResumeTiming();
    }
  }
  benchmark::DoNotOptimize(sink);
  per_period(st, periods);
}
BENCHMARK_CAPTURE(BM_ArmWorld, arm, false);
BENCHMARK_CAPTURE(BM_ArmWorld, arm_pole, true);

// issue 26's goal, as one ratio measured in one run: a control period of ArmWorld (as
// BM_ArmWorld) over bare mj_step on the same model as the world runs it (its parameters
// applied, physics::copy_mujoco_model), the two timed in alternation, 25 periods each, so
// that the machine's load falls on both alike. goal: ratio <= 1.3
void BM_ArmOverMjStep(benchmark::State& st, bool with_pole) {
  using Clock = std::chrono::steady_clock;
  const auto& c = config();
  physics::ArmWorld w(envs::arm_params(c.hardware, c.timing, with_pole));
  w.reset(0.0, 0.01);
  mjModel* m = physics::copy_mujoco_model(w);
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  std::vector<mjtNum> q0(d->qpos, d->qpos + m->nq);
  const double h = c.timing.physics_dt_s;
  const int n = physics_per_control();
  constexpr int kPeriods = 25;
  double arm_s = 0.0, mj_s = 0.0, sink = 0.0;
  for (auto _ : st) {
    const auto t0 = Clock::now();
    for (int p = 0; p < kPeriods; ++p) sink += arm_period(w, h, n, with_pole);
    const auto t1 = Clock::now();
    for (int p = 0; p < kPeriods * n; ++p) mj_step(m, d);
    const auto t2 = Clock::now();
    arm_s += std::chrono::duration<double>(t1 - t0).count();
    mj_s += std::chrono::duration<double>(t2 - t1).count();
    // both start over from their first state: the pole falls within a second or two
    w.reset(0.0, 0.01);
    mju_copy(d->qpos, q0.data(), m->nq);
    mju_zero(d->qvel, m->nv);
    mj_forward(m, d);
  }
  benchmark::DoNotOptimize(sink);
  const double periods = static_cast<double>(st.iterations()) * kPeriods;
  st.counters["arm_us"] = arm_s / periods * 1e6;
  st.counters["mj_step_us"] = mj_s / periods * 1e6;
  st.counters["ratio"] = arm_s / mj_s;
  mj_deleteData(d);
  mj_deleteModel(m);
}
BENCHMARK_CAPTURE(BM_ArmOverMjStep, arm, false);
BENCHMARK_CAPTURE(BM_ArmOverMjStep, arm_pole, true);

double hand_truth(double t) { return 0.04 * std::sin(2.0 * t); }

void BM_HapticDevice(benchmark::State& st) {
  const auto& c = config();
  devices::SimHapticDevice dev(c.hardware.device);
  dev.configure();
  dev.activate();
  core::Rng rng(5);
  const double h = c.timing.physics_dt_s;
  const int n = physics_per_control();
  std::int64_t step = 0, periods = 0;
  double sink = 0.0;
  for (auto _ : st) {
    for (int k = 0; k < n; ++k) {
      const double t = static_cast<double>(++step) * h;
      dev.sample(t, hand_truth(t), 0.0, 0.7, rng);
      sink += dev.latest(t).x_m;
    }
    ++periods;
  }
  benchmark::DoNotOptimize(sink);
  per_period(st, periods);
}
BENCHMARK(BM_HapticDevice);

// readings recorded from the device beforehand, replayed into the estimators
void BM_VirtualSpace(benchmark::State& st) {
  const auto& c = config();
  devices::SimHapticDevice dev(c.hardware.device);
  dev.configure();
  dev.activate();
  core::Rng rng(5);
  const double h = c.timing.physics_dt_s;
  const int n = physics_per_control();
  const int kPeriods = 1000;
  std::vector<devices::DeviceReading> readings;
  for (int s = 1; s <= kPeriods * n; ++s) {
    const double t = s * h;
    dev.sample(t, hand_truth(t), 0.0, 0.7, rng);
    readings.push_back(dev.latest(t));
  }
  envs::VirtualSpace space(c.task, c.timing, c.hardware);
  space.begin(0.0);
  envs::Observation obs;
  double x = 0.0;
  std::int64_t periods = 0;
  int p = 0;
  for (auto _ : st) {
    for (int k = 0; k < n; ++k) space.on_reading(readings[static_cast<std::size_t>(p * n + k)]);
    const auto& last = readings[static_cast<std::size_t>(p * n + n - 1)];
    benchmark::DoNotOptimize(space.measure((p + 1) * c.timing.control_dt_s, last, obs, x));
    ++periods;
    if (++p == kPeriods) {
      st.PauseTiming();
      p = 0;
      space.begin(0.0);
      st.ResumeTiming();
    }
  }
  per_period(st, periods);
}
BENCHMARK(BM_VirtualSpace);

void BM_Tracker(benchmark::State& st) {
  const auto& c = config();
  devices::SimTracker tr(c.hardware.tracker);
  tr.configure();
  tr.activate();
  core::Rng rng(6);
  const double h = c.timing.physics_dt_s;
  const int n = physics_per_control();
  std::int64_t step = 0, periods = 0;
  devices::TrackerFrame f;
  double sink = 0.0;
  for (auto _ : st) {
    for (int k = 0; k < n; ++k) {
      const double t = static_cast<double>(++step) * h;
      const double x = hand_truth(t);
      tr.sample(t, {{{x, 0.0, 0.7}, {x - 0.01, 0.0, 1.6}}}, rng);
      while (tr.poll(t, f)) sink += f.markers[0].x_m;
    }
    ++periods;
  }
  benchmark::DoNotOptimize(sink);
  per_period(st, periods);
}
BENCHMARK(BM_Tracker);

// frames recorded from the tracker beforehand, each with the period it was delivered in
void BM_RealSpace(benchmark::State& st) {
  const auto& c = config();
  devices::SimTracker tr(c.hardware.tracker);
  tr.configure();
  tr.activate();
  core::Rng rng(6);
  const double h = c.timing.physics_dt_s;
  const int n = physics_per_control();
  const int kPeriods = 1000;
  std::vector<devices::TrackerFrame> frames;
  std::vector<std::size_t> period_end;  // frames delivered up to the end of each period
  devices::TrackerFrame f;
  for (int s = 1; s <= kPeriods * n; ++s) {
    const double t = s * h;
    const double x = hand_truth(t);
    tr.sample(t, {{{x, 0.0, 0.7}, {x - 0.01, 0.0, 1.6}}}, rng);
    while (tr.poll(t, f)) frames.push_back(f);
    if (s % n == 0) period_end.push_back(frames.size());
  }
  envs::RealSpace space(c.hardware.pendulum_estimator);
  space.begin();
  envs::Observation obs;
  double x = 0.0;
  std::int64_t periods = 0;
  std::size_t p = 0, next = 0;
  for (auto _ : st) {
    for (; next < period_end[p]; ++next) space.on_frame(frames[next]);
    benchmark::DoNotOptimize(space.measure(static_cast<double>(p + 1) * c.timing.control_dt_s, obs, x));
    ++periods;
    if (++p == period_end.size()) {
      st.PauseTiming();
      p = next = 0;
      space.begin();
      st.ResumeTiming();
    }
  }
  per_period(st, periods);
}
BENCHMARK(BM_RealSpace);

// one decision of the configured learner at K units (a decision spans 5 control periods)
void BM_LearnerDecision(benchmark::State& st) {
  const int K = static_cast<int>(st.range(0));
  learning::LearnerParams p = config().learner;
  p.e_max = 1e9;  // hold K fixed
  const learning::State mu{50, 10, 50, 20};
  core::Rng rng(1);
  const auto random_state = [&] {
    return learning::State{0.1 * rng.normal(), 0.5 * rng.normal(), 0.05 * rng.normal(), 0.1 * rng.normal()};
  };
  learning::Model m;
  m.basis = learning::GaussianBasis(mu);
  for (int k = 0; k < K; ++k) m.basis.add(random_state());
  m.v.assign(K, -0.1);
  m.w.assign(K, 0.01);
  learning::ActorCritic ac(p, std::move(m));
  ac.begin_trial();
  const learning::State s = random_state();
  for (auto _ : st) benchmark::DoNotOptimize(ac.decide(s, 0.0, rng));
}
BENCHMARK(BM_LearnerDecision)->Arg(100)->Arg(250)->Arg(1000);

// whole decisions of an environment with small random moves; a trial that ends is restarted
// outside the timing (a reset is 5 warm-up periods, about one trial's 1 % to 10 %)
void BM_Env(benchmark::State& st, const char* env_name) {
  experiment::Config c = config();
  experiment::from_string(env_name, c.run.env);
  const auto env = experiment::make_env(c);
  core::Rng rng(7);
  env->reset(rng);
  std::int64_t periods = 0;
  for (auto _ : st) {
    const auto r = env->step(0.005 * rng.normal(), rng);
    periods += r.control_steps;
    if (r.status != envs::StepStatus::kRunning) {
      st.PauseTiming();
      env->reset(rng);
      st.ResumeTiming();
    }
  }
  per_period(st, periods);
}
BENCHMARK_CAPTURE(BM_Env, virtual, "virtual");
BENCHMARK_CAPTURE(BM_Env, real, "real");

}  // namespace
