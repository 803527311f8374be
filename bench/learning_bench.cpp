// Learner and pendulum figures. Compare ratios within one run: the machine is shared.
//   BM_Basis/K            the normalized basis at K units (what the learner runs)
//   BM_BasisScalarExp/K   the same maths, one std::exp per unit in a plain loop
//   BM_DataMovement/K     the bytes the basis must touch (4 reads, 1 write per unit), no maths
//   BM_Decision/K         one whole learner decision (evaluate, TD update, traces, action)
//   BM_LearningRun        pendulum control steps per second of a whole learning run
//   BM_LearnerLoop<L>     the same loop without files, vrl's learner and a plain one

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "vrl/core/rng.h"
#include "vrl/experiment/learn.h"
#include "vrl/learning/actor_critic.h"
#include "vrl/envs/sim_env.h"
#include "plain_learner.h"

namespace {

using vrl::learning::GaussianBasis;
using vrl::learning::State;

const State kMu{50, 10, 50, 20};

State random_state(vrl::core::Rng& rng) {
  return {0.1 * rng.normal(), 0.5 * rng.normal(), 0.05 * rng.normal(), 0.1 * rng.normal()};
}

GaussianBasis make_basis(int K) {
  vrl::core::Rng rng(1);
  GaussianBasis g(kMu);
  for (int k = 0; k < K; ++k) g.add(random_state(rng));
  return g;
}

void BM_Basis(benchmark::State& st) {
  const int K = static_cast<int>(st.range(0));
  const auto g = make_basis(K);
  vrl::learning::AlignedVector b(K);
  vrl::core::Rng rng(2);
  const State s = random_state(rng);
  for (auto _ : st) {
    benchmark::DoNotOptimize(g.evaluate(s, b.data()));
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * K);
}
BENCHMARK(BM_Basis)->Arg(100)->Arg(1000)->Arg(5000);

void BM_BasisScalarExp(benchmark::State& st) {
  const int K = static_cast<int>(st.range(0));
  vrl::core::Rng rng(1);
  std::vector<double> c[4];
  for (int k = 0; k < K; ++k) {
    const auto x = random_state(rng);
    for (int j = 0; j < 4; ++j) c[j].push_back(kMu[j] * x[j]);
  }
  std::vector<double> b(K);
  const State s = random_state(rng);
  for (auto _ : st) {
    double top = -1e300;
    for (int k = 0; k < K; ++k) {
      double d2 = 0;
      for (int j = 0; j < 4; ++j) d2 += (c[j][k] - kMu[j] * s[j]) * (c[j][k] - kMu[j] * s[j]);
      b[k] = -0.5 * d2;
      top = std::max(top, b[k]);
    }
    double sum = 0;
    for (int k = 0; k < K; ++k) sum += (b[k] = std::exp(b[k] - top));
    for (int k = 0; k < K; ++k) b[k] /= sum;
    benchmark::DoNotOptimize(b.data());
    benchmark::ClobberMemory();
  }
  st.SetItemsProcessed(st.iterations() * K);
}
BENCHMARK(BM_BasisScalarExp)->Arg(1000);

void BM_DataMovement(benchmark::State& st) {
  const int K = static_cast<int>(st.range(0));
  std::vector<double> c[4];
  for (auto& v : c) v.assign(K, 0.5);
  std::vector<double> b(K);
  for (auto _ : st) {
    for (int k = 0; k < K; ++k) b[k] = c[0][k] + c[1][k] + c[2][k] + c[3][k];
    benchmark::DoNotOptimize(b.data());
    benchmark::ClobberMemory();
  }
  st.SetBytesProcessed(st.iterations() * K * 5 * 8);
}
BENCHMARK(BM_DataMovement)->Arg(1000);

void BM_Decision(benchmark::State& st) {
  const int K = static_cast<int>(st.range(0));
  vrl::learning::LearnerParams p;
  p.e_max = 1e9;  // hold K fixed
  vrl::learning::Model m;
  m.basis = make_basis(K);
  m.v.assign(K, -0.1);
  m.w.assign(K, 0.01);
  vrl::learning::ActorCritic ac(p, std::move(m));
  vrl::core::Rng rng(3);
  ac.begin_trial();
  const State s = random_state(rng);
  for (auto _ : st) benchmark::DoNotOptimize(ac.decide(s, 0.0, rng));
}
BENCHMARK(BM_Decision)->Arg(250)->Arg(1000);

void BM_LearningRun(benchmark::State& st) {
  vrl::experiment::Config c;
  c.run.max_trials = 1500;
  c.run.checkpoint_every = 0;
  const auto dir = std::filesystem::temp_directory_path() / "vrl_bench_run";
  std::int64_t steps = 0;
  for (auto _ : st) {
    auto env = vrl::experiment::make_env(c);
    vrl::experiment::RunOptions o;
    o.out_dir = dir.string();
    steps += vrl::experiment::run_learning(c, *env, o).steps;
  }
  std::filesystem::remove_all(dir);
  st.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LearningRun)->Unit(benchmark::kMillisecond)->Iterations(1);

// vrl's learner against the same learner written plainly (plain_learner.h), each driving
// vrl's sim environment through run_learning's loop without its files: pendulum control steps
// per second over 1500 trials or the stop rule (issue 26's goal: vrl at least 3x the plain one)
struct VrlLearner {
  explicit VrlLearner(const vrl::learning::LearnerParams& p) : ac(p, vrl::learning::Model{}) {}
  void begin_trial() { ac.begin_trial(); }
  double decide(const State& s, double reward, vrl::core::Rng& rng) { return ac.decide(s, reward, rng).u_m; }
  void end_failure(double reward, const State& s) { ac.end_failure(reward, s); }
  std::size_t units() const { return static_cast<std::size_t>(ac.model().size()); }
  vrl::learning::ActorCritic ac;
};
struct PlainLearner {
  explicit PlainLearner(const vrl::learning::LearnerParams& p) : l(p) {}
  void begin_trial() { l.begin_trial(); }
  double decide(const State& s, double reward, vrl::core::Rng& rng) { return l.decide(s, reward, rng); }
  void end_failure(double reward, const State&) { l.end_failure(reward); }
  std::size_t units() const { return l.units(); }
  vrl::bench::PlainLearner l;
};

template <class L>
void BM_LearnerLoop(benchmark::State& st) {
  const vrl::experiment::Config c;
  std::int64_t steps = 0;
  double trials = 0, units = 0;
  for (auto _ : st) {
    vrl::envs::SimEnv env(c.task, c.timing);
    vrl::core::Rng master(static_cast<std::uint64_t>(c.run.seed));
    auto env_rng = master.split();
    auto rng = master.split();
    L learner(c.learner);
    int streak = 0, trial = 0;
    for (; trial < 1500 && streak < c.run.successes_to_stop; ++trial) {
      learner.begin_trial();
      auto obs = env.reset(env_rng);
      double reward = c.reward.alive;
      int n = 0;
      bool failed = false;
      while (n < c.run.success_steps) {
        const double u = learner.decide({obs.theta_rad, obs.theta_dot_rad_s, obs.x_m, obs.x_dot_m_s}, reward, rng);
        const auto r = env.step(u, env_rng);
        n += r.control_steps;
        obs = r.obs;
        if (r.status == vrl::envs::StepStatus::kFailed) {
          learner.end_failure(c.reward.failure, {obs.theta_rad, obs.theta_dot_rad_s, obs.x_m, obs.x_dot_m_s});
          failed = true;
          break;
        }
        reward = c.reward.alive;
      }
      streak = failed ? 0 : streak + 1;
      steps += n;
    }
    trials += trial;
    units += static_cast<double>(learner.units());
  }
  st.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  st.counters["trials"] = benchmark::Counter(trials, benchmark::Counter::kAvgIterations);
  st.counters["units"] = benchmark::Counter(units, benchmark::Counter::kAvgIterations);
}
BENCHMARK_TEMPLATE(BM_LearnerLoop, VrlLearner)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_TEMPLATE(BM_LearnerLoop, PlainLearner)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
