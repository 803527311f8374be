// Learner and pendulum figures. Compare ratios within one run: the machine is shared.
//   BM_Basis/K            the normalized basis at K units (what the learner runs)
//   BM_BasisScalarExp/K   the same maths, one std::exp per unit in a plain loop
//   BM_DataMovement/K     the bytes the basis must touch (4 reads, 1 write per unit), no maths
//   BM_Decision/K         one whole learner decision (evaluate, TD update, traces, action)
//   BM_LearningRun        pendulum control steps per second of a whole learning run

#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "vrl/core/rng.h"
#include "vrl/experiment/learn.h"
#include "vrl/learning/actor_critic.h"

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

}  // namespace
