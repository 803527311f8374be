#include "vrl/experiment/schedule.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "vrl/core/check.h"

namespace vrl::experiment {

std::vector<StageKind> stage_kinds(const std::vector<EnvKind>& stages) {
  std::vector<StageKind> out;
  for (std::size_t i = 0; i < stages.size(); ++i) {
    out.push_back({stages[i], i == 0 ? std::nullopt : std::optional<EnvKind>(stages[i - 1])});
  }
  return out;
}

namespace {
// the main job's stages over seeds 1-5, two chains at once on two cores, in s: the mean (what
// the ETA adds up) and the median (what a typical stage takes; the first to finish are typical)
// (docs/performance.md, "The study's order and its ETA")
struct Prior {
  double mean_s, median_s;
};
Prior prior(const StageKind& k) {
  if (!k.after) {
    switch (k.stage) {
      case EnvKind::kSim: return {0.5, 0.4};
      case EnvKind::kVirtual: return {52.7, 51.1};
      case EnvKind::kReal: return {63.1, 60.1};
    }
  }
  if (k.stage == EnvKind::kReal) return *k.after == EnvKind::kVirtual ? Prior{79.3, 46.1} : Prior{44.3, 40.6};
  // a later stage that is not the real one: as long as a first stage of its kind, at most
  return prior({k.stage, std::nullopt});
}
}  // namespace

double prior_stage_s(const StageKind& k) { return prior(k).mean_s; }

namespace {
double chain_prior_s(const std::vector<EnvKind>& stages) {
  double s = 0;
  for (const auto& k : stage_kinds(stages)) s += prior_stage_s(k);
  return s;
}
}  // namespace

std::vector<std::size_t> longest_first(const std::vector<std::vector<EnvKind>>& chains) {
  std::vector<double> length;
  for (const auto& c : chains) length.push_back(chain_prior_s(c));
  std::vector<std::size_t> order(chains.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return length[a] > length[b]; });
  return order;
}

StudyClock::StudyClock(std::vector<std::vector<EnvKind>> chains, int workers)
    : workers_(workers),
      next_(chains.size(), 0),
      started_at_(chains.size(), std::numeric_limits<double>::quiet_NaN()) {
  VRL_CHECK(workers >= 1);
  for (const auto& c : chains) chains_.push_back(stage_kinds(c));
}

void StudyClock::started(std::size_t chain, std::size_t stage, double t_s) {
  VRL_CHECK(chain < chains_.size() && stage < chains_[chain].size());
  next_[chain] = stage;
  started_at_[chain] = t_s;
}

void StudyClock::finished(std::size_t chain, std::size_t stage, double wall_s, bool /*reused*/) {
  VRL_CHECK(chain < chains_.size() && stage < chains_[chain].size());
  next_[chain] = stage + 1;
  started_at_[chain] = std::numeric_limits<double>::quiet_NaN();
  if (!(std::isfinite(wall_s) && wall_s >= 0)) return;
  const StageKind& kind = chains_[chain][stage];
  auto it = std::find_if(kinds_.begin(), kinds_.end(), [&](const KindTotal& t) { return t.kind == kind; });
  if (it == kinds_.end()) it = kinds_.insert(kinds_.end(), KindTotal{kind, 0.0, 0});
  it->wall_s += wall_s;
  ++it->stages;
  // stages under a second say nothing of the machine
  if (prior(kind).median_s >= 1.0) ratios_.push_back(wall_s / prior(kind).median_s);
}

std::size_t StudyClock::stage_of(std::size_t chain, EnvKind stage) const {
  VRL_CHECK(chain < chains_.size());
  const auto& stages = chains_[chain];
  for (std::size_t i = next_[chain]; i < stages.size(); ++i) {
    if (stages[i].stage == stage) return i;
  }
  return stages.size();
}

double StudyClock::scale() const {
  // this machine and this config against the main job's: the median of the finished stages'
  // times over their kind's median, once there are enough to say
  if (ratios_.size() < kStagesToScale) return 1.0;
  std::vector<double> r = ratios_;
  std::sort(r.begin(), r.end());
  const std::size_t n = r.size();
  return n % 2 == 1 ? r[n / 2] : 0.5 * (r[n / 2 - 1] + r[n / 2]);
}

double StudyClock::expected_s(const StageKind& kind) const { return expected_s(kind, scale()); }

double StudyClock::expected_s(const StageKind& kind, double scale) const {
  const auto it = std::find_if(kinds_.begin(), kinds_.end(), [&](const KindTotal& t) { return t.kind == kind; });
  const double same = it == kinds_.end() ? 0.0 : it->wall_s;
  const int n = it == kinds_.end() ? 0 : it->stages;
  // the kind's own mean, drawn towards its scaled prior while it rests on few stages
  constexpr double kPriorWeight = 2.0;
  return (same + kPriorWeight * prior(kind).mean_s * scale) / (n + kPriorWeight);
}

double StudyClock::eta_s(double now_s) const {
  const double sc = scale();
  // when each busy worker is free again, from now
  std::vector<double> free_at;
  std::vector<std::size_t> waiting;
  for (std::size_t c = 0; c < chains_.size(); ++c) {
    const auto& stages = chains_[c];
    if (next_[c] >= stages.size()) continue;
    if (next_[c] == 0 && !std::isfinite(started_at_[c])) {
      waiting.push_back(c);
      continue;
    }
    double left = 0;
    for (std::size_t i = next_[c]; i < stages.size(); ++i) {
      const double e = expected_s(stages[i], sc);
      if (i == next_[c] && std::isfinite(started_at_[c])) {
        // a stage past its expected length is a long one: it is taken to run half as long again
        const double elapsed = now_s - started_at_[c];
        left += std::max(e - elapsed, 0.5 * elapsed);
      } else {
        left += e;
      }
    }
    free_at.push_back(left);
  }
  while (free_at.size() < static_cast<std::size_t>(workers_)) free_at.push_back(0.0);
  // the chains not started, in the runner's order, each on the first worker free
  for (const std::size_t c : waiting) {
    double total = 0;
    for (const auto& k : chains_[c]) total += expected_s(k, sc);
    *std::min_element(free_at.begin(), free_at.end()) += total;
  }
  return *std::max_element(free_at.begin(), free_at.end());
}

}  // namespace vrl::experiment
