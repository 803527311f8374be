#include "vrl/learning/model_file.h"

#include <fmt/format.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/fnv1a.h"
#include "vrl/core/files.h"

namespace vrl::learning {
namespace {

static_assert(std::endian::native == std::endian::little, "the model format is little-endian");

constexpr char kMagic[8] = {'V', 'R', 'L', 'M', 'O', 'D', 'E', 'L'};
// 10^7 units of 6 doubles, the most parse_model accepts, and the header
constexpr std::uintmax_t kMaxFileBytes = 10'000'000ull * 6 * sizeof(double) + (64u << 20);

using core::fnv1a;

template <class T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <class T>
T get(const std::string& in, std::size_t& at) {
  T v;
  std::memcpy(&v, in.data() + at, sizeof(T));
  at += sizeof(T);
  return v;
}

}  // namespace

void save_model(const Model& model, const nlohmann::json& provenance, const std::string& path) {
  const int K = model.size();
  const auto& mu = model.basis.mu();
  nlohmann::json header = {
      {"format", "vrl-model"},
      {"version", kModelFormatVersion},
      {"state", {"theta_rad", "theta_dot_rad_s", "x_m", "x_dot_m_s"}},
      {"mu", {mu[0], mu[1], mu[2], mu[3]}},
      {"units", K},
      {"arrays", {"centres[units][4]", "critic_v[units]", "actor_w[units]"}},
      {"provenance", provenance},
  };
  const std::string text = header.dump();
  std::string out;
  out.reserve(24 + text.size() + static_cast<std::size_t>(K) * 6 * sizeof(double));
  out.append(kMagic, sizeof(kMagic));
  put(out, static_cast<std::uint32_t>(kModelFormatVersion));
  put(out, static_cast<std::uint32_t>(text.size()));
  out += text;
  for (int k = 0; k < K; ++k) {
    const auto c = model.basis.centre(k);
    for (double x : c) put(out, x);
  }
  for (double x : model.v) put(out, x);
  for (double x : model.w) put(out, x);
  put(out, fnv1a(out.data(), out.size()));

  core::write_file_atomically(path, out);
}

void save_model(const LearnedModel& model, const nlohmann::json& provenance, const std::string& path) {
  if (model.kind == LearnerKind::kActorCritic) {
    save_model(model.actor_critic, provenance, path);
    return;
  }
  nlohmann::json header = {
      {"format", "vrl-model"},
      {"version", kLearnerModelFormatVersion},
      {"learner", to_string(model.kind)},
      {"state", {"theta_rad", "theta_dot_rad_s", "x_m", "x_dot_m_s"}},
  };
  std::vector<double> data;
  if (model.kind == LearnerKind::kLinear) {
    const auto& p = model.linear;
    header["arrays"] = {"gains[4]", "sigma"};
    header["best_steps"] = p.best_steps;
    header["settled"] = p.settled;
    data.assign(p.gains.begin(), p.gains.end());
    data.push_back(p.sigma);
  } else {
    const auto& m = model.lqr;
    header["arrays"] = {"gains[4]", "gram[6][6]", "cross[6][4]"};
    header["transitions"] = m.transitions;
    header["fitted"] = m.fitted;
    header["settled"] = m.settled;
    data.assign(m.gains.begin(), m.gains.end());
    data.insert(data.end(), m.gram.begin(), m.gram.end());
    data.insert(data.end(), m.cross.begin(), m.cross.end());
  }
  header["provenance"] = provenance;
  const std::string text = header.dump();
  std::string out;
  out.append(kMagic, sizeof(kMagic));
  put(out, static_cast<std::uint32_t>(kLearnerModelFormatVersion));
  put(out, static_cast<std::uint32_t>(text.size()));
  out += text;
  for (double x : data) put(out, x);
  put(out, fnv1a(out.data(), out.size()));
  core::write_file_atomically(path, out);
}

LearnedModel LoadedModel::learned() const {
  LearnedModel m;
  m.kind = kind;
  m.actor_critic = model;
  m.linear = linear;
  m.lqr = lqr;
  return m;
}

namespace {

// Bounds a learner could have produced: the metric as learner.mu allows it, centres within
// 1e6 state units, weights within 1e6. A checksum only proves the bytes are the ones written,
// not that the writer was sane; a NaN or 1e300 centre would abort the first evaluation.
constexpr double kMaxMu = 1e6, kMaxCentre = 1e6, kMaxWeight = 1e6;

std::string implausible_values(const Model& m) {
  const char* dims[kStateDim] = {"theta", "theta_dot", "x", "x_dot"};
  const auto& mu = m.basis.mu();
  for (int j = 0; j < kStateDim; ++j) {
    if (!(mu[j] > 0.0 && mu[j] <= kMaxMu)) return fmt::format("mu[{}] ({}) is {}, outside (0, {}]", j, dims[j], mu[j], kMaxMu);
  }
  for (int k = 0; k < m.size(); ++k) {
    const auto c = m.basis.centre(k);
    for (int j = 0; j < kStateDim; ++j) {
      if (!(std::abs(c[j]) <= kMaxCentre)) {
        return fmt::format("unit {} has centre {} = {}, outside [-{}, {}]", k, dims[j], c[j], kMaxCentre, kMaxCentre);
      }
    }
  }
  for (std::size_t k = 0; k < m.v.size(); ++k) {
    if (!std::isfinite(m.v[k])) return fmt::format("critic weight is not finite (unit {}: {})", k, m.v[k]);
    if (!(std::abs(m.v[k]) <= kMaxWeight)) return fmt::format("unit {} has critic weight {}, outside [-{}, {}]", k, m.v[k], kMaxWeight, kMaxWeight);
  }
  for (std::size_t k = 0; k < m.w.size(); ++k) {
    if (!std::isfinite(m.w[k])) return fmt::format("actor weight is not finite (unit {}: {})", k, m.w[k]);
    if (!(std::abs(m.w[k]) <= kMaxWeight)) return fmt::format("unit {} has actor weight {}, outside [-{}, {}]", k, m.w[k], kMaxWeight, kMaxWeight);
  }
  return {};
}

// the header's length and its JSON, from `at` (after the version) on
template <class Fail>
nlohmann::json read_header(const std::string& in, std::size_t& at, const Fail& fail) {
  const auto hlen = get<std::uint32_t>(in, at);
  if (in.size() < at + hlen + 8) throw fail("truncated inside the header");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(in.substr(at, hlen));
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("corrupted header: ") + e.what());
  }
  at += hlen;
  return header;
}

// a version-2 file: the learner its header names
LoadedModel parse_learner_model(const std::string& in, const std::string& name) {
  const auto fail = [&](const std::string& why) -> core::InputError {
    return core::InputError(fmt::format("model file '{}': {}", name, why));
  };
  std::size_t at = 12;
  nlohmann::json header = read_header(in, at, fail);
  if (!header.is_object() || !header.contains("learner") || !header["learner"].is_string()) {
    throw fail("header lacks 'learner'");
  }
  LoadedModel out;
  out.header = header;
  try {
    from_string(header["learner"].get<std::string>(), out.kind);
  } catch (const core::InputError&) {
    throw fail(fmt::format("learner '{}' is not one this vrl knows (vrl learn --list-learners)",
                           header["learner"].get<std::string>()));
  }
  if (out.kind == LearnerKind::kActorCritic) throw fail("a version-2 file of the actor-critic (it writes version 1)");
  const auto need_int = [&](const char* key) {
    if (!header.contains(key) || !header[key].is_number_integer()) throw fail(fmt::format("header lacks '{}'", key));
    return header[key].get<long long>();
  };
  const auto need_bool = [&](const char* key) {
    if (!header.contains(key) || !header[key].is_boolean()) throw fail(fmt::format("header lacks '{}'", key));
    return header[key].get<bool>();
  };
  const bool linear = out.kind == LearnerKind::kLinear;
  const std::size_t n = linear ? 5 : kStateDim + LqrModel::kFeatures * (LqrModel::kFeatures + kStateDim);
  const std::size_t need = at + n * sizeof(double) + 8;
  if (in.size() < need) {
    throw fail(fmt::format("truncated: the {} learner's data need {} bytes, the file has {}", to_string(out.kind), need,
                           in.size()));
  }
  if (in.size() > need) throw fail(fmt::format("{} unexpected bytes after the data", in.size() - need));
  std::size_t sum_at = need - 8;
  if (get<std::uint64_t>(in, sum_at) != fnv1a(in.data(), need - 8)) throw fail("corrupted: checksum mismatch");
  std::vector<double> data(n);
  for (auto& x : data) x = get<double>(in, at);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(data[i])) throw fail(fmt::format("value {} of the data is not finite ({})", i, data[i]));
  }
  State gains;
  std::copy(data.begin(), data.begin() + kStateDim, gains.begin());
  for (int j = 0; j < kStateDim; ++j) {
    if (!(std::abs(gains[j]) <= kMaxWeight)) throw fail(fmt::format("gain {} is {}, outside [-{}, {}]", j, gains[j], kMaxWeight, kMaxWeight));
  }
  if (linear) {
    auto& p = out.linear;
    p.gains = gains;
    p.sigma = data[kStateDim];
    const auto best = need_int("best_steps");
    if (best < -1 || best > 1'000'000'000) throw fail(fmt::format("implausible best_steps {}", best));
    p.best_steps = static_cast<int>(best);
    p.settled = need_bool("settled");
    if (!(p.sigma >= 0.0 && p.sigma <= 100.0)) throw fail(fmt::format("sigma is {}, outside [0, 100]", p.sigma));
  } else {
    auto& m = out.lqr;
    m.gains = gains;
    auto it = data.begin() + kStateDim;
    std::copy(it, it + static_cast<std::ptrdiff_t>(m.gram.size()), m.gram.begin());
    it += static_cast<std::ptrdiff_t>(m.gram.size());
    std::copy(it, it + static_cast<std::ptrdiff_t>(m.cross.size()), m.cross.begin());
    m.transitions = need_int("transitions");
    if (m.transitions < 0) throw fail(fmt::format("implausible transitions {}", m.transitions));
    m.fitted = need_bool("fitted");
    m.settled = need_bool("settled");
  }
  return out;
}

}  // namespace

LoadedModel load_model(const std::string& path) {
  const auto fail = [&](const std::string& why) -> core::InputError {
    return core::InputError(fmt::format("model file '{}': {}", path, why));
  };
  // what the path is, before opening it: a FIFO would block the open, a device never ends
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (!fs::exists(st)) throw fail("cannot open");
  if (fs::is_directory(st)) throw fail("is a folder, not a model file");
  if (!fs::is_regular_file(st)) throw fail("not a regular file (a device, pipe or socket is no model file)");
  const std::uintmax_t size = fs::file_size(path, ec);
  std::ifstream f(path, std::ios::binary);
  if (ec || !f) throw fail("cannot open");
  // the magic first, so that a large file of another kind is not read whole
  std::string in(16, '\0');
  f.read(in.data(), 16);
  in.resize(static_cast<std::size_t>(f.gcount()));
  if (in.size() < 16 || std::memcmp(in.data(), kMagic, sizeof(kMagic)) != 0) {
    throw fail("not a vrl model file (bad magic)");
  }
  if (size > kMaxFileBytes) throw fail(fmt::format("implausibly large ({} bytes)", size));
  in.resize(static_cast<std::size_t>(size));
  f.read(in.data() + 16, static_cast<std::streamsize>(size - 16));
  in.resize(16 + static_cast<std::size_t>(f.gcount()));
  return parse_model(in, path);
}

LoadedModel parse_model(const std::string& in, const std::string& name) {
  const auto fail = [&](const std::string& why) -> core::InputError {
    return core::InputError(fmt::format("model file '{}': {}", name, why));
  };
  const std::size_t size = in.size();
  if (size < 16 || std::memcmp(in.data(), kMagic, sizeof(kMagic)) != 0) {
    throw fail("not a vrl model file (bad magic)");
  }
  std::size_t at = 8;
  const auto version = get<std::uint32_t>(in, at);
  if (version == kLearnerModelFormatVersion) return parse_learner_model(in, name);
  if (version != kModelFormatVersion) {
    throw fail(fmt::format("format version {} is not supported (this vrl reads versions {} and {})", version,
                           kModelFormatVersion, kLearnerModelFormatVersion));
  }
  nlohmann::json header = read_header(in, at, fail);
  if (!header.is_object() || !header.contains("units") || !header["units"].is_number_integer() ||
      !header.contains("mu") || !header["mu"].is_array() || header["mu"].size() != 4) {
    throw fail("header lacks 'units' or a 4-element 'mu'");
  }
  const long long K = header["units"].get<long long>();
  if (K < 0 || K > 10000000) throw fail(fmt::format("implausible unit count {}", K));
  const std::size_t need = at + static_cast<std::size_t>(K) * 6 * sizeof(double) + 8;
  if (size < need) {
    throw fail(fmt::format("truncated: {} units need {} bytes, the file has {}", K, need, size));
  }
  if (size > need) throw fail(fmt::format("{} unexpected bytes after the data", size - need));
  std::size_t sum_at = need - 8;
  if (get<std::uint64_t>(in, sum_at) != fnv1a(in.data(), need - 8)) {
    throw fail("corrupted: checksum mismatch");
  }
  State mu;
  for (int j = 0; j < kStateDim; ++j) {
    if (!header["mu"][j].is_number()) throw fail("mu is not numeric");
    mu[j] = header["mu"][j].get<double>();
  }
  LoadedModel out;
  out.header = header;
  out.model.basis = GaussianBasis(mu);
  out.model.basis.reserve(static_cast<int>(K));
  for (long long k = 0; k < K; ++k) {
    State c;
    for (auto& x : c) x = get<double>(in, at);
    out.model.basis.add(c);
  }
  out.model.v.resize(static_cast<std::size_t>(K));
  out.model.w.resize(static_cast<std::size_t>(K));
  for (auto& x : out.model.v) x = get<double>(in, at);
  for (auto& x : out.model.w) x = get<double>(in, at);
  if (const auto why = implausible_values(out.model); !why.empty()) throw fail(why);
  return out;
}

}  // namespace vrl::learning
