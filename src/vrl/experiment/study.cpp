#include "vrl/experiment/study.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>

#include "vrl/core/check.h"
#include "vrl/experiment/figures.h"
#include "vrl/learning/model_file.h"

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

double median(std::vector<double> v) {
  VRL_CHECK(!v.empty());
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

fs::path stage_dir(const fs::path& root, const std::string& cond, int seed, const std::string& stage) {
  return root / "runs" / cond / fmt::format("seed{}", seed) / stage;
}

// the recorded initial model is the expected one: the same file, or the same stage's model of a
// study folder that has been moved or copied (paths are recorded as given)
bool same_init(const std::string& recorded, const std::string& expected, const fs::path& root) {
  if (recorded.empty() || expected.empty()) return recorded == expected;
  std::error_code ea, eb;
  if (fs::weakly_canonical(recorded, ea) == fs::weakly_canonical(expected, eb) && !ea && !eb) return true;
  const auto rel = fs::path(expected).lexically_relative(root);
  const fs::path rec(recorded);
  auto r = rec.end(), e = rel.end();
  while (e != rel.begin()) {
    if (r == rec.begin() || *--r != *--e) return false;
  }
  return !rel.empty();
}

// the number of complete rows after the header, or -1 when the header is not trials.csv's
int trial_rows(const fs::path& csv) {
  std::ifstream f(csv, std::ios::binary);
  std::string line;
  if (!std::getline(f, line) || line != "trial,steps,hold_s,units_critic,units_actor,success,end") return -1;
  int rows = 0;
  while (std::getline(f, line)) {
    if (f.eof()) return -1;  // a last row without its newline was cut off
    ++rows;
  }
  return rows;
}

// the stage's earlier run, when its folder holds a finished one of this config and initial
// model whose files prove they belong together: the summary names its config.toml's hash and a
// trial count that trials.csv and the model's provenance repeat (a run that crashed after an
// earlier one had finished in the same folder must never pass for that earlier one)
std::optional<RunSummary> finished_run(const fs::path& dir, const Config& c, const std::string& init,
                                       const fs::path& root) {
  std::error_code ec;
  for (const char* f : {"summary.json", "config.toml", "model.vrlm", "trials.csv"}) {
    if (!fs::is_regular_file(dir / f, ec)) return std::nullopt;
  }
  nlohmann::json j;
  try {
    std::ifstream f(dir / "summary.json");
    j = nlohmann::json::parse(f);
    std::ifstream t(dir / "config.toml", std::ios::binary);
    const std::string toml((std::istreambuf_iterator<char>(t)), std::istreambuf_iterator<char>());
    if (!j.contains("config_hash") || j.at("config_hash").get<std::string>() != config_hash(toml)) return std::nullopt;
    // compared as resolved, so that a setting added since keeps its default on both sides
    if (to_toml(load_config((dir / "config.toml").string(), {})) != to_toml(c)) return std::nullopt;
    const auto s = RunSummary::from_json(j);
    if (s.interrupted) return std::nullopt;
    if (trial_rows(dir / "trials.csv") != s.trials) return std::nullopt;
    const auto model = learning::load_model((dir / "model.vrlm").string());
    const auto& prov = model.header.at("provenance");
    if (prov.at("trials").get<int>() != s.trials || prov.at("seed").get<std::int64_t>() != c.run.seed ||
        prov.at("env").get<std::string>() != c.run.env) {
      return std::nullopt;
    }
    const auto& im = j.at("init_model");
    if (!same_init(im.is_object() ? im.at("path").get<std::string>() : "", init, root)) return std::nullopt;
    return s;
  } catch (const std::exception&) {
    // an unreadable or foreign folder is not reused: the stage runs again and replaces it
    return std::nullopt;
  }
}

// what a study writes under its folder, for --force: its own files and its stages' run folders
bool is_study_file(const fs::path& rel, bool is_folder) {
  std::vector<std::string> p;
  for (const auto& part : rel) p.push_back(part.string());
  std::string base = p.back();
  if (!is_folder && base.size() > 4 && base.ends_with(".tmp")) base.resize(base.size() - 4);
  const auto one_of = [](const std::string& x, std::initializer_list<const char*> names) {
    return std::any_of(names.begin(), names.end(), [&](const char* n) { return x == n; });
  };
  if (p.size() == 1) {
    if (is_folder) return one_of(base, {"runs", "figures"});
    return one_of(base, {"config.toml", "table1.json", "table1.csv", "table1.md", "index.md"});
  }
  if (p[0] == "figures") {
    const auto ext = fs::path(base).extension();
    return p.size() == 2 && !is_folder && base.starts_with("fig") &&
           (ext == ".gp" || ext == ".png" || ext == ".svg" || ext == ".log");
  }
  if (p[0] != "runs") return false;
  if (!one_of(p[1], {"real_only", "sim_then_real", "virtual_then_real"})) return false;
  if (p.size() == 2) return is_folder;
  if (p[2].size() < 5 || !p[2].starts_with("seed") ||
      !std::all_of(p[2].begin() + 4, p[2].end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
    return false;
  }
  if (p.size() == 3) return is_folder;
  if (!one_of(p[3], {"sim", "virtual", "real"})) return false;
  if (p.size() == 4) return is_folder;
  fs::path in_run;
  for (std::size_t i = 4; i < p.size(); ++i) in_run /= p[i];
  return is_run_file(in_run, is_folder);
}

}  // namespace

std::vector<Condition> table1_conditions() {
  return {{"real_only", {"real"}, 1021},
          {"sim_then_real", {"sim", "real"}, 401},
          {"virtual_then_real", {"virtual", "real"}, 11}};
}

nlohmann::json make_table1(const std::vector<StageResult>& results, const Config& base, int seeds) {
  nlohmann::json conds = nlohmann::json::array();
  for (const auto& c : table1_conditions()) {
    std::vector<double> trials, prior;
    nlohmann::json per_seed = nlohmann::json::array(), reached = nlohmann::json::array(),
                   pre = nlohmann::json::array();
    for (const auto& r : results) {
      if (r.condition != c.name) continue;
      if (r.stage == "real") {
        trials.push_back(r.summary.trials);
        per_seed.push_back(r.summary.trials);
        reached.push_back(r.summary.reached);
      } else {
        prior.push_back(r.summary.trials);
        pre.push_back(r.summary.trials);
      }
    }
    nlohmann::json row = {{"name", c.name},
                          {"trials", per_seed},
                          {"reached", reached},
                          {"median", trials.empty() ? nlohmann::json(nullptr) : nlohmann::json(median(trials))},
                          {"min", trials.empty() ? nlohmann::json(nullptr) : nlohmann::json(*std::min_element(trials.begin(), trials.end()))},
                          {"max", trials.empty() ? nlohmann::json(nullptr) : nlohmann::json(*std::max_element(trials.begin(), trials.end()))},
                          {"paper", c.paper_trials},
                          {"stages", c.stages}};
    if (!pre.empty()) {
      row["first_stage_trials"] = pre;
      row["first_stage_median"] = median(prior);
    }
    conds.push_back(row);
  }
  return {{"conditions", conds},
          {"seeds", seeds},
          {"stop_rule", fmt::format("{} consecutive successes of {} steps", base.run.successes_to_stop,
                                    base.run.success_steps)},
          {"trial_cap", base.run.max_trials},
          {"note", "trials are counted on the real task only; a run that did not meet the stop rule counts at the cap"}};
}

nlohmann::json run_table1(const Config& base, const StudyOptions& opt) {
  if (opt.seeds < 1) throw core::InputError(fmt::format("study: --seeds must be >= 1 (got {})", opt.seeds));
  // every stage's config must be one that load_config reads back (run.seed >= 0)
  if (opt.first_seed < 0 || opt.first_seed > std::numeric_limits<int>::max() - opt.seeds) {
    throw core::InputError(fmt::format("study: --first-seed must be in [0, {}] (got {})",
                                       std::numeric_limits<int>::max() - opt.seeds, opt.first_seed));
  }
  if (opt.jobs < 0) throw core::InputError(fmt::format("study: --jobs must be >= 0 (got {})", opt.jobs));
  if (opt.resume && opt.force) throw core::InputError("study: --resume and --force exclude each other");
  const fs::path root = opt.out_dir;
  if (!opt.resume) {
    claim_out_dir(root, opt.force, is_study_file,
                  "pass --resume to continue the study in it (its finished stages are reused), or "
                  "--force to replace it");
  }
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec) throw core::InputError(fmt::format("output folder '{}': cannot create it: {}", root.string(), ec.message()));
  write_file_atomically(root / "config.toml", to_toml(base));

  // one chain of stages per (condition, seed); chains run in parallel
  struct Chain {
    Condition cond;
    int seed;
  };
  std::vector<Chain> chains;
  for (int s = opt.first_seed; s < opt.first_seed + opt.seeds; ++s) {
    for (const auto& c : table1_conditions()) chains.push_back({c, s});
  }
  // the longest chains first, so the workers finish together
  std::stable_sort(chains.begin(), chains.end(), [](const Chain& a, const Chain& b) {
    return a.cond.stages.size() > b.cond.stages.size();
  });
  std::vector<StageResult> results;
  std::mutex mu;
  std::size_t next = 0;
  std::string first_error;
  const auto worker = [&] {
    while (true) {
      Chain chain;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (next >= chains.size() || !first_error.empty()) return;
        chain = chains[next++];
      }
      try {
        std::string init;
        bool ran = false;  // a stage that ran makes every later stage of its chain run too
        for (const auto& stage : chain.cond.stages) {
          if (opt.stop != nullptr && opt.stop->load()) return;
          Config c = base;
          c.run.env = stage;
          c.run.seed = chain.seed;
          const auto dir = stage_dir(root, chain.cond.name, chain.seed, stage);
          if (opt.resume && !ran) {
            if (auto done = finished_run(dir, c, init, root)) {
              StageResult result{chain.cond.name, stage, dir.string(), chain.seed, *done, true};
              init = (dir / "model.vrlm").string();
              if (opt.on_stage_end) opt.on_stage_end(result);
              std::lock_guard<std::mutex> lock(mu);
              results.push_back(std::move(result));
              continue;
            }
          }
          ran = true;
          auto env = make_env(c);
          RunOptions ro;
          ro.out_dir = dir.string();
          ro.init_model = init;
          ro.stop = opt.stop;
          ro.stop_now = opt.stop_now;
          ro.observer = opt.observer_for ? opt.observer_for(chain.cond.name, chain.seed, stage) : nullptr;
          ro.control_observer =
              opt.control_observer_for ? opt.control_observer_for(chain.cond.name, chain.seed, stage) : nullptr;
          StageResult result{chain.cond.name, stage, dir.string(), chain.seed, run_learning(c, *env, ro)};
          init = (dir / "model.vrlm").string();
          if (opt.on_stage_end) opt.on_stage_end(result);
          std::lock_guard<std::mutex> lock(mu);
          results.push_back(std::move(result));
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (first_error.empty()) first_error = fmt::format("{} seed {}: {}", chain.cond.name, chain.seed, e.what());
      }
    }
  };
  const auto t_start = std::chrono::steady_clock::now();
  // more workers than chains would only wait
  const int jobs = static_cast<int>(std::min<std::size_t>(
      opt.jobs > 0 ? static_cast<std::size_t>(opt.jobs) : std::max(1u, std::thread::hardware_concurrency()),
      chains.size()));
  std::vector<std::thread> pool;
  std::string no_thread;
  for (int i = 0; i < jobs; ++i) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error& e) {
      // the system gives no more threads: the ones started share the chains
      no_thread = e.what();
      break;
    }
  }
  for (auto& t : pool) t.join();
  if (pool.empty()) throw core::InputError("study: cannot start a worker thread: " + no_thread);
  const int workers = static_cast<int>(pool.size());
  if (!first_error.empty()) throw core::InputError("study: " + first_error);
  if (opt.stop != nullptr && opt.stop->load()) throw core::InputError("study: interrupted; finished runs are kept under " + (root / "runs").string() +
                           "; the same command with --resume continues from them");

  std::sort(results.begin(), results.end(), [](const StageResult& a, const StageResult& b) {
    return std::tie(a.condition, a.seed, a.stage) < std::tie(b.condition, b.seed, b.stage);
  });
  auto table = make_table1(results, base, opt.seeds);
  // where the time went: this invocation's wall time and every stage's own (resumed ones
  // keep the wall time of the run that made them)
  const double study_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  double stage_sum_s = 0.0;
  int resumed = 0;
  nlohmann::json stage_times = nlohmann::json::array();
  for (const auto& r : results) {
    stage_sum_s += r.summary.wall_s;
    resumed += r.resumed ? 1 : 0;
    stage_times.push_back({{"condition", r.condition}, {"seed", r.seed}, {"stage", r.stage},
                           {"trials", r.summary.trials}, {"steps", r.summary.steps},
                           {"wall_s", r.summary.wall_s}, {"resumed", r.resumed}});
  }
  table["time"] = {{"wall_s", study_wall_s}, {"jobs", workers}, {"stage_wall_s_sum", stage_sum_s},
                   {"stages_resumed", resumed}, {"stages", stage_times}};
  write_file_atomically(root / "table1.json", table.dump(2) + "\n");

  // csv and markdown renderings of the same table
  std::string csv = "condition,seed,trials_real,reached,first_stage_trials\n";
  for (const auto& r : results) {
    if (r.stage != "real") continue;
    std::string pre;
    for (const auto& q : results) {
      if (q.condition == r.condition && q.seed == r.seed && q.stage != "real") pre = std::to_string(q.summary.trials);
    }
    csv += fmt::format("{},{},{},{},{}\n", r.condition, r.seed, r.summary.trials, r.summary.reached ? 1 : 0, pre);
  }
  write_file_atomically(root / "table1.csv", csv);
  std::string md = "| condition | trials on the real task, per seed | median | range | paper |\n|---|---|---|---|---|\n";
  for (const auto& row : table["conditions"]) {
    std::string per;
    for (std::size_t i = 0; i < row["trials"].size(); ++i) {
      per += (i ? ", " : "") + std::to_string(row["trials"][i].get<int>()) + (row["reached"][i].get<bool>() ? "" : " (cap)");
    }
    md += fmt::format("| {} | {} | {} | {}–{} | {} |\n", row["name"].get<std::string>(), per,
                      row["median"].dump(), row["min"].dump(), row["max"].dump(), row["paper"].dump());
  }
  write_file_atomically(root / "table1.md", md);

  const auto figs = write_study_figures(root, table1_conditions(), opt.first_seed, opt.seeds);
  const auto rendered = render_figures(root, figs);
  std::string plot_note;
  for (const auto& f : rendered.failed) plot_note += fmt::format("gnuplot failed on {} (see figures/{}.log). ", f, f);
  if (!rendered.gnuplot) {
    plot_note = "gnuplot is not installed: the figures' scripts are in figures/*.gp, the data in runs/. ";
  }

  // the summary page
  std::string page = "# vrl study: the paper's Table 1\n\n";
  page += fmt::format("{} seeds ({}–{}); stop rule: {}; trial cap {} per stage. Trials counted on the real task.\n\n",
                      opt.seeds, opt.first_seed, opt.first_seed + opt.seeds - 1, table["stop_rule"].get<std::string>(),
                      base.run.max_trials);
  page += md + "\nFirst-stage trials (simulation or virtual space) per seed:\n\n";
  for (const auto& row : table["conditions"]) {
    if (row.contains("first_stage_trials")) page += fmt::format("- {}: {}\n", row["name"].get<std::string>(), row["first_stage_trials"].dump());
  }
  page += "\n" + plot_note + "\n\n";
  page += fmt::format("## Time\n\nThis run of the study took {:.0f} s of wall time on {} worker threads{}. "
                      "The stages' own wall times sum to {:.0f} s. Per stage, in trials, control steps "
                      "(20 ms each) and seconds:\n\n| condition | seed | stage | trials | steps | wall [s] |\n|---|---|---|---|---|---|\n",
                      study_wall_s, workers,
                      resumed > 0 ? fmt::format(" ({} stages were taken from an earlier run)", resumed) : "",
                      stage_sum_s);
  for (const auto& r : results) {
    page += fmt::format("| {} | {} | {} | {} | {} | {:.1f}{} |\n", r.condition, r.seed, r.stage, r.summary.trials,
                        r.summary.steps, r.summary.wall_s, r.resumed ? " (earlier run)" : "");
  }
  page += "\n";
  for (const auto& f : figs) page += fmt::format("![{}](figures/{}.png)\n\n", f, f);
  page += "## Settings\n\n```toml\n" + to_toml(base) + "```\n";
  write_file_atomically(root / "index.md", page);
  if (!rendered.failed.empty()) {
    // everything else is written; the command still fails, so a missing figure is not missed
    std::string names;
    for (const auto& f : rendered.failed) names += (names.empty() ? "" : ", ") + f;
    throw core::InputError(fmt::format("study: gnuplot failed on {} (see {}/NAME.log); the table and runs are in {}",
                                       names, (root / "figures").string(), root.string()));
  }
  return table;
}

}  // namespace vrl::experiment
