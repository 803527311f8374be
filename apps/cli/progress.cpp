#include "progress.h"

#include <fmt/format.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "stop.h"
#include "vrl/learning/model_file.h"

namespace vrl::cli {

int terminal_columns(int fd) {
  winsize ws{};
  if (ioctl(fd, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) return ws.ws_col;
  if (const char* env = std::getenv("COLUMNS")) {
    const int n = std::atoi(env);
    if (n > 0) return n;
  }
  return 80;
}

std::string fit_line(const std::vector<std::string>& parts, int width) {
  const std::size_t room = static_cast<std::size_t>(std::max(width - 1, 10));
  std::size_t keep = parts.size();
  std::string line;
  while (true) {
    line.clear();
    for (std::size_t i = 0; i < keep; ++i) line += (i ? " | " : "") + parts[i];
    if (line.size() <= room || keep <= 1) break;
    --keep;
  }
  if (line.size() > room) line = line.substr(0, room - 3) + "...";
  return line;
}

namespace {

std::string duration_text(double s) {
  if (s < 60) return fmt::format("{:.0f} s", s);
  if (s < 3600) return fmt::format("{:.0f} min", s / 60);
  return fmt::format("{:.0f} h {:02.0f} min", std::floor(s / 3600), std::fmod(s, 3600) / 60);
}

}  // namespace

// ---------------------------------------------------------------------------------------

ProgressLine::ProgressLine(std::string label, int max_trials, bool quiet)
    : label_(std::move(label)), max_trials_(max_trials), quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  // a terminal redraws at 10 Hz; a log gets a line every 10 s, and on every success
  const auto gap = tty_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(10000);
  if (now - last_ < gap && !r.success && !s.reached) return;
  last_ = now;
  // the most useful first: a narrow terminal drops the tail, it never wraps
  const std::vector<std::string> parts = {
      fmt::format("{}trial {:>5}/{}", label_, r.trial, max_trials_),
      fmt::format("hold {:>5.1f} s", r.hold_s),
      fmt::format("best {:>5.1f} s", s.best_hold_s),
      s.first_success ? fmt::format("successes since {}", s.first_success) : std::string("no success yet"),
      fmt::format("units {}", r.units_critic)};
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", fit_line(parts, terminal_columns(STDERR_FILENO)).c_str());
    open_ = true;
  } else {
    std::string text;
    for (const auto& p : parts) text += (text.empty() ? "" : " | ") + p;
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::on_stop_pending(int, double wall_s_left) {
  finish();
  std::fprintf(stderr, "vrl: %s\n", stop_pending_message("", wall_s_left, g_stop_signal.load()).c_str());
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
}

// ---------------------------------------------------------------------------------------

StudyProgress::StudyProgress(int total_stages, bool quiet, std::string label)
    : total_(total_stages), quiet_(quiet), label_(std::move(label)), tty_(isatty(STDERR_FILENO) != 0) {}

double StudyProgress::since_start_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void StudyProgress::plan(const std::vector<experiment::Chain>& chains, int workers) {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::vector<experiment::EnvKind>> stages;
  chain_index_.clear();
  chain_sizes_.clear();
  for (const auto& c : chains) {
    chain_index_[{c.name, c.seed}] = stages.size();
    chain_sizes_.push_back(c.stages.size());
    stages.push_back(c.stages);
  }
  clock_.emplace(std::move(stages), std::max(workers, 1));
}

std::size_t StudyProgress::chain_of(const std::string& cond, int seed) const {
  const auto it = chain_index_.find({cond, seed});
  return it == chain_index_.end() ? chain_sizes_.size() : it->second;
}

experiment::RunObserver* StudyProgress::observer_for(const std::string& cond, int seed, experiment::EnvKind stage) {
  std::lock_guard<std::mutex> lock(mu_);
  if (clock_) {
    const std::size_t c = chain_of(cond, seed);
    if (c < chain_sizes_.size()) {
      const std::size_t i = clock_->stage_of(c, stage);
      if (i < chain_sizes_[c]) clock_->started(c, i, since_start_s());
    }
  }
  observers_.emplace_back(this, fmt::format("{}/s{}/{}", cond, seed, experiment::to_string(stage)));
  return &observers_.back();
}

void StudyProgress::stage_end(const experiment::StageResult& r) {
  std::lock_guard<std::mutex> lock(mu_);
  ++done_;
  const std::string key = fmt::format("{}/s{}/{}", r.condition, r.seed, experiment::to_string(r.stage));
  running_.erase(key);
  if (clock_) {
    const std::size_t c = chain_of(r.condition, r.seed);
    if (c < chain_sizes_.size()) {
      const std::size_t i = clock_->stage_of(c, r.stage);
      if (i < chain_sizes_[c]) clock_->finished(c, i, r.summary.wall_s, r.resumed);
    }
  }
  if (r.resumed) {
    ++resumed_;
    if (!quiet_ && !tty_) std::fprintf(stderr, "[study] %s: finished in an earlier run, reused\n", key.c_str());
  }
  draw(true);
}

void StudyProgress::update(const std::string& key, int trial, double best) {
  std::lock_guard<std::mutex> lock(mu_);
  running_[key] = {trial, best};
  draw(false);
}

void StudyProgress::stop_pending(const std::string& key, double wall_s_left) {
  std::lock_guard<std::mutex> lock(mu_);
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
  std::fprintf(stderr, "vrl: %s\n", stop_pending_message(key, wall_s_left, g_stop_signal.load()).c_str());
  std::fflush(stderr);
}

void StudyProgress::draw(bool force) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(tty_ ? 200 : 15000) && !force) return;
  last_ = now;
  // the ETA from the plan and the stages seen (StudyClock); without a plan (slurm), from the
  // stages run here, rough, as stages differ in length
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const int ran = done_ - resumed_;
  const std::string eta = done_ >= total_ ? "done"
                          : clock_        ? "ETA ~" + duration_text(clock_->eta_s(elapsed))
                          : ran > 0       ? "ETA ~" + duration_text(elapsed / ran * (total_ - done_))
                                          : "ETA --";
  std::vector<std::string> parts = {fmt::format("[{}] {} of {} stages done, {}", label_, done_, total_, eta)};
  for (const auto& [k, v] : running_) parts.push_back(fmt::format("{} t{} best {:.0f}s", k, v.first, v.second));
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", fit_line(parts, terminal_columns(STDERR_FILENO)).c_str());
    open_ = true;
  } else {
    std::string line;
    for (const auto& p : parts) line += (line.empty() ? "" : " | ") + p;
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

void StudyProgress::message(const std::string& text) {
  std::lock_guard<std::mutex> lock(mu_);
  if (open_) std::fprintf(stderr, "\r\033[K");
  open_ = false;
  std::fprintf(stderr, "%s\n", text.c_str());
  std::fflush(stderr);
}

void StudyProgress::finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
}

// ---------------------------------------------------------------------------------------

std::string table_row_text(const nlohmann::json& row) {
  const auto& trials = row.at("trials");
  const auto& reached = row.at("reached");
  const auto value = [](double v) { return v == std::floor(v) ? fmt::format("{:.0f}", v) : fmt::format("{:.1f}", v); };
  const auto capped = [&](double v) { return fmt::format(">= {} (cap)", value(v)); };
  std::vector<std::pair<double, bool>> seeds;  // (trials, capped)
  std::string per;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const double t = trials[i].get<double>();
    const bool cap = !reached[i].get<bool>();
    seeds.emplace_back(t, cap);
    per += (i ? ", " : "") + (cap ? capped(t) : value(t));
  }
  std::string text = fmt::format("  {:<18} [{}]", row.at("name").get<std::string>(), per);
  if (!seeds.empty()) {
    // a capped run would have needed more trials: it sorts last, and a median or maximum that
    // rests on one is a lower bound
    std::sort(seeds.begin(), seeds.end());
    const std::size_t n = seeds.size();
    const bool median_capped = seeds[n / 2].second || (n % 2 == 0 && seeds[n / 2 - 1].second);
    const double median = row.at("median").get<double>();
    text += fmt::format("  median {}", median_capped ? ">= " + value(median) : value(median));
    text += fmt::format("  range {} to {}", seeds.front().second ? capped(seeds.front().first) : value(seeds.front().first),
                        seeds.back().second ? capped(seeds.back().first) : value(seeds.back().first));
  }
  text += fmt::format("  (paper {})", value(row.at("paper").get<double>()));
  if (row.contains("aborted")) {
    for (const auto& a : row.at("aborted")) {
      text += fmt::format("\n    seed {}: aborted in the {} stage after {} trials ({})", a.at("seed").get<int>(),
                          a.at("stage").get<std::string>(), a.at("trials").get<int>(), a.at("reason").get<std::string>());
    }
  }
  return text;
}

std::string init_model_warning(const std::string& path) {
  nlohmann::json prov;
  try {
    prov = learning::load_model(path).header.value("provenance", nlohmann::json::object());
  } catch (const std::exception&) {
    return {};  // the run reports a bad model file itself
  }
  bool reached = true;
  int trials = 0;
  if (prov.is_object() && prov.contains("reached") && prov["reached"].is_boolean()) {
    reached = prov["reached"].get<bool>();
    trials = prov.value("trials", 0);
  } else {
    // an older model file: the run folder it came from may say
    const auto summary = std::filesystem::path(path).parent_path() / "summary.json";
    std::ifstream f(summary);
    if (!f) return {};
    try {
      const auto j = nlohmann::json::parse(f);
      reached = j.at("reached").get<bool>();
      trials = j.value("trials", 0);
    } catch (const std::exception&) {
      return {};
    }
  }
  if (reached) return {};
  return fmt::format("--init {}: that model's run never met the stop rule (it ended after {} trials); "
                     "learning continues from a model that did not converge",
                     path, trials);
}

}  // namespace vrl::cli
