#include "vrl/learning/actor_critic.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/portable_math.h"
#include "vrl/core/units.h"

namespace vrl::learning {
namespace {

// "config: learner.x must be one of "a", "b" (got "c")", the message tests and users know
template <class E, std::size_t N>
void parse_choice(std::string_view key, std::string_view text, const std::array<std::string_view, N>& names,
                  E& out) {
  if (const auto e = core::find_choice<E>(text, names)) {
    out = *e;
    return;
  }
  std::string list;
  for (const auto name : names) list += (list.empty() ? "\"" : ", \"") + std::string(name) + "\"";
  throw core::InputError(fmt::format("config: {} must be one of {} (got \"{}\")", key, list, text));
}

constexpr std::array<std::string_view, 2> kTimingNames = {"previous", "printed"};
constexpr std::array<std::string_view, 2> kActorTraceNames = {"noise", "printed"};
constexpr std::array<std::string_view, 2> kFailureValueNames = {"zero", "bootstrap"};
constexpr std::array<std::string_view, 3> kSigmoidNames = {"tanh", "logistic", "atan"};

VRL_MULTIVERSION double dot(const AlignedVector& w, const double* b, int k) { return core::portable_dot(w.data(), b, k); }

}  // namespace

std::string_view to_string(TraceTiming t) { return kTimingNames[static_cast<std::size_t>(t)]; }
std::string_view to_string(ActorTrace t) { return kActorTraceNames[static_cast<std::size_t>(t)]; }
std::string_view to_string(FailureValue f) { return kFailureValueNames[static_cast<std::size_t>(f)]; }
std::string_view to_string(Sigmoid g) { return kSigmoidNames[static_cast<std::size_t>(g)]; }
void from_string(std::string_view text, TraceTiming& out) { parse_choice("learner.trace_timing", text, kTimingNames, out); }
void from_string(std::string_view text, ActorTrace& out) { parse_choice("learner.actor_trace", text, kActorTraceNames, out); }
void from_string(std::string_view text, FailureValue& out) {
  parse_choice("learner.failure_value", text, kFailureValueNames, out);
}
void from_string(std::string_view text, Sigmoid& out) { parse_choice("learner.sigmoid", text, kSigmoidNames, out); }

void validate(const LearnerParams& p) {
  // Upper bounds keep the basis arithmetic finite: mu * (centre - state) is squared, so a
  // width of 1e-6 state units (mu 1e6) is the finest that cannot overflow for any state.
  constexpr const char* kMuKeys[kStateDim] = {"learner.mu_theta", "learner.mu_theta_dot", "learner.mu_x",
                                              "learner.mu_x_dot"};
  for (int j = 0; j < kStateDim; ++j) {
    core::require(p.mu[j] > 0.0 && p.mu[j] <= 1e6, kMuKeys[j], "in (0, 1e6]", p.mu[j]);
  }
  core::require(p.a_min > 0.0 && p.a_min <= 1.0, "learner.a_min", "in (0, 1]", p.a_min);
  core::require(p.e_max >= 0.0, "learner.e_max", ">= 0", p.e_max);
  core::require(p.e_max <= 100.0, "learner.e_max", "in [0, 100]", p.e_max);
  core::require(p.max_units >= 1 && p.max_units <= 1000000, "learner.max_units", "in [1, 1e6]",
                p.max_units);
  core::require(p.alpha >= 0.0, "learner.alpha", ">= 0", p.alpha);
  core::require(p.alpha <= 100.0, "learner.alpha", "in [0, 100]", p.alpha);
  core::require(p.beta >= 0.0, "learner.beta", ">= 0", p.beta);
  core::require(p.beta <= 100.0, "learner.beta", "in [0, 100]", p.beta);
  core::require(p.lambda >= 0.0 && p.lambda <= 1.0, "learner.lambda", "in [0, 1]", p.lambda);
  core::require(p.gamma >= 0.0 && p.gamma <= 1.0, "learner.gamma", "in [0, 1]", p.gamma);
  core::require(p.trace_threshold > 0.0, "learner.trace_threshold", "> 0", p.trace_threshold);
  // an activation is at most 1, so a threshold above 1 only means "never replace"
  core::require(p.trace_threshold <= 10.0, "learner.trace_threshold", "in (0, 10]", p.trace_threshold);
  core::require(p.u_max_m > 0.0, "learner.u_max_m", "> 0", p.u_max_m);
  core::require(p.u_max_m <= 1.0, "learner.u_max_m", "in (0, 1]", p.u_max_m);
  core::require(std::abs(p.u_bias_m) <= 1.0, "learner.u_bias_m", "in [-1, 1]", p.u_bias_m);
  core::require(p.sigma_max >= 0.0, "learner.sigma_max", ">= 0", p.sigma_max);
  core::require(p.sigma_max <= 100.0, "learner.sigma_max", "in [0, 100]", p.sigma_max);
}

double value(const Model& m, const State& s, double* scratch) {
  if (m.size() == 0) return 0.0;
  m.basis.evaluate(s, scratch);
  return dot(m.v, scratch, m.size());
}

double actor_drive(const Model& m, const State& s, double* scratch) {
  if (m.size() == 0) return 0.0;
  m.basis.evaluate(s, scratch);
  return dot(m.w, scratch, m.size());
}

double squash(Sigmoid g, double z) {
  switch (g) {
    case Sigmoid::kTanh: return core::portable_tanh(z);
    case Sigmoid::kLogistic: return 2.0 / (1.0 + core::portable_exp(-z)) - 1.0;
    case Sigmoid::kAtan: return 2.0 / core::kPi * core::portable_atan(core::kPi / 2.0 * z);
  }
  VRL_CHECK(false);
}

ActorCritic::ActorCritic(const LearnerParams& params, Model model)
    : params_(params),
      timing_(params.trace_timing),
      actor_trace_(params.actor_trace),
      failure_value_(params.failure_value),
      sigmoid_(params.sigmoid),
      model_(std::move(model)) {
  if (model_.size() == 0 && model_.basis.mu() == State{}) model_.basis = GaussianBasis(params.mu);
  if (model_.basis.mu() != params.mu) {
    const auto& m = model_.basis.mu();
    throw core::InputError(fmt::format(
        "initial model: its basis metric mu = ({}, {}, {}, {}) differs from learner.mu = ({}, {}, {}, {})",
        m[0], m[1], m[2], m[3], params.mu[0], params.mu[1], params.mu[2], params.mu[3]));
  }
  if (model_.size() > params.max_units) {
    throw core::InputError(fmt::format("initial model: it holds {} units, more than learner.max_units = {}",
                                       model_.size(), params.max_units));
  }
  VRL_CHECK(static_cast<int>(model_.v.size()) == model_.size());
  VRL_CHECK(static_cast<int>(model_.w.size()) == model_.size());
  // size everything once: the decision loop must not allocate
  const auto cap = static_cast<std::size_t>(params.max_units);
  model_.basis.reserve(params.max_units);
  model_.v.reserve(cap);
  model_.w.reserve(cap);
  b_.assign(cap, 0.0);
  e_c_.assign(cap, 0.0);
  e_a_.assign(cap, 0.0);
  cap_reached_ = model_.size() >= params.max_units;
}

void ActorCritic::begin_trial() {
  // the units beyond size() hold zero traces already: try_add_unit zeroes a unit's on adding it
  std::fill_n(e_c_.begin(), model_.size(), 0.0);
  std::fill_n(e_a_.begin(), model_.size(), 0.0);
  has_prev_ = false;
  noise_prev_ = 0.0;
}

namespace {
// eqs. (7), (10): a unit that dominates the state has its trace replaced
// (a select by mask, which vectorises where GCC would branch on the comparison)
inline double trace_rule(double trace, double b, double scale, double threshold, double lambda) {
  return core::portable_select(b >= threshold, scale, lambda * trace + scale * b);
}
}  // namespace

double ActorCritic::apply_rule(double trace, double b, double scale) const {
  return trace_rule(trace, b, scale, params_.trace_threshold, params_.lambda);
}

namespace {
// the per-unit loops, compiled for each instruction set (internal functions: clang's clones of
// an external one are not reachable from other files)
VRL_MULTIVERSION void trace_units(double* e_c, double* e_a, const double* b, int begin, int K, double threshold,
                                  double lambda, double actor_scale) {
  for (int k = begin; k < K; ++k) {
    e_c[k] = trace_rule(e_c[k], b[k], 1.0, threshold, lambda);
    e_a[k] = trace_rule(e_a[k], b[k], actor_scale, threshold, lambda);
  }
}

VRL_MULTIVERSION void learn_units(double* v, double* w, const double* e_c, const double* e_a, int K, double step_c,
                                  double step_a) {
  for (int k = 0; k < K; ++k) v[k] += step_c * e_c[k];
  for (int k = 0; k < K; ++k) w[k] += step_a * e_a[k];
}
}  // namespace

void ActorCritic::accumulate_traces(const double* b, double actor_scale, int begin) {
  trace_units(e_c_.data(), e_a_.data(), b, begin, model_.size(), params_.trace_threshold, params_.lambda, actor_scale);
}

void ActorCritic::learn(double delta) {
  learn_units(model_.v.data(), model_.w.data(), e_c_.data(), e_a_.data(), model_.size(), params_.beta * delta,
              params_.alpha * delta);
}

bool ActorCritic::try_add_unit(const State& centre) {
  if (model_.size() >= params_.max_units) {
    cap_reached_ = true;
    return false;
  }
  const int k = model_.size();
  model_.basis.add(centre);
  model_.v.push_back(0.0);
  model_.w.push_back(0.0);
  e_c_[k] = 0.0;
  e_a_[k] = 0.0;
  return true;
}

bool ActorCritic::allocate_at_previous(double delta, double actor_scale_prev) {
  if (std::abs(delta) <= params_.e_max || max_a_prev_ >= params_.a_min || !try_add_unit(s_prev_)) {
    return false;
  }
  // the new unit's normalized activation at s_{n-1}: a = 1 against the others' sum
  const int k = model_.size() - 1;
  const double bk = 1.0 / (1.0 + a_sum_prev_);
  e_c_[k] = apply_rule(0.0, bk, 1.0);
  e_a_[k] = apply_rule(0.0, bk, actor_scale_prev);
  return true;
}

Decision ActorCritic::decide(const State& s, double reward, core::Rng& rng) {
  for (double x : s) VRL_CHECK(std::isfinite(x));
  Decision d;
  double* b = b_.data();
  auto eval = model_.basis.evaluate(s, b);
  double v_now = dot(model_.v, b, model_.size());
  const double actor_scale_prev = actor_trace_ == ActorTrace::kNoise ? noise_prev_ : 1.0;

  if (has_prev_) {
    const double delta = reward + params_.gamma * v_now - v_prev_;
    d.td_error = delta;
    if (timing_ == TraceTiming::kPrevious) {
      // the error corrects s_{n-1}: a new unit goes there, credited like a trace at s_{n-1}
      if (allocate_at_previous(delta, actor_scale_prev)) {
        eval = model_.basis.evaluate(s, b);
        d.added_unit = true;
      }
      learn(delta);
    } else {
      if (std::abs(delta) > params_.e_max && eval.max_activation < params_.a_min && try_add_unit(s)) {
        eval = model_.basis.evaluate(s, b);
        d.added_unit = true;
      }
      accumulate_traces(b, actor_scale_prev, 0);
      learn(delta);
    }
    v_now = dot(model_.v, b, model_.size());
  } else if (timing_ == TraceTiming::kPrinted) {
    accumulate_traces(b, 0.0, 0);
  }

  // the action: eq. (8) with the exploration magnitude of eq. (11)
  const double sigma = std::min(params_.sigma_max, std::max(0.0, -v_now));
  const double noise = sigma * rng.normal();
  const double drive = dot(model_.w, b, model_.size());
  d.u_m = params_.u_max_m * squash(sigmoid_, drive + noise) + params_.u_bias_m;
  d.value = v_now;
  d.sigma = sigma;

  if (timing_ == TraceTiming::kPrevious) {
    accumulate_traces(b, actor_trace_ == ActorTrace::kNoise ? noise : 1.0, 0);
  }
  has_prev_ = true;
  s_prev_ = s;
  v_prev_ = v_now;
  max_a_prev_ = eval.max_activation;
  a_sum_prev_ = eval.activation_sum;
  noise_prev_ = noise;
  return d;
}

void ActorCritic::end_failure(double reward, const State& failing_state) {
  if (!has_prev_) return;
  double target = reward;
  double* b = b_.data();
  if (failure_value_ == FailureValue::kBootstrap && model_.size() > 0) {
    for (double x : failing_state) VRL_CHECK(std::isfinite(x));
    target += params_.gamma * value(model_, failing_state, b);
  }
  const double delta = target - v_prev_;
  const double actor_scale_prev = actor_trace_ == ActorTrace::kNoise ? noise_prev_ : 1.0;
  if (timing_ == TraceTiming::kPrevious) {
    allocate_at_previous(delta, actor_scale_prev);
  } else {
    // as printed: the error of t_n allocates at s(t_n), the failing state, which then enters
    // the traces before the error is applied
    for (double x : failing_state) VRL_CHECK(std::isfinite(x));
    auto eval = model_.basis.evaluate(failing_state, b);
    if (std::abs(delta) > params_.e_max && eval.max_activation < params_.a_min &&
        try_add_unit(failing_state)) {
      model_.basis.evaluate(failing_state, b);
    }
    accumulate_traces(b, actor_scale_prev, 0);
  }
  learn(delta);
  has_prev_ = false;
}

}  // namespace vrl::learning
