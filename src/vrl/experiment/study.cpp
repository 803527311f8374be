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
#include "vrl/experiment/provenance.h"
#include "vrl/learning/model_file.h"

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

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
    if (is_folder) return one_of(base, {"runs", "figures", "slurm"});
    return one_of(base, {"config.toml", "table1.json", "table1.csv", "table1.md", "index.md"});
  }
  if (p[0] == "figures") {
    const auto ext = fs::path(base).extension();
    return p.size() == 2 && !is_folder && base.starts_with("fig") &&
           (ext == ".gp" || ext == ".png" || ext == ".svg" || ext == ".log");
  }
  return is_runner_file(rel, is_folder, {"real_only", "sim_then_real", "virtual_then_real"});
}

}  // namespace

std::vector<Condition> table1_conditions() {
  return {{"real_only", {EnvKind::kReal}, 1021},
          {"sim_then_real", {EnvKind::kSim, EnvKind::kReal}, 401},
          {"virtual_then_real", {EnvKind::kVirtual, EnvKind::kReal}, 11}};
}

nlohmann::json make_table1(const std::vector<StageResult>& results, const Config& base, int seeds) {
  nlohmann::json conds = nlohmann::json::array();
  for (const auto& c : table1_conditions()) {
    std::vector<double> trials, prior;
    nlohmann::json per_seed = nlohmann::json::array(), reached = nlohmann::json::array(),
                   pre = nlohmann::json::array(), aborted = nlohmann::json::array();
    for (const auto& r : results) {
      if (r.condition != c.name) continue;
      // an aborted stage ends its chain, and counts in no median
      if (!r.summary.aborted.empty()) {
        aborted.push_back({{"seed", r.seed}, {"stage", std::string(to_string(r.stage))}, {"trials", r.summary.trials},
                           {"reason", r.summary.aborted}});
        continue;
      }
      if (r.stage == EnvKind::kReal) {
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
                          {"stages", stage_names(c.stages)},
                          {"aborted", aborted}};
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
  // held for the whole study, --resume too: a second study into the folder is refused meanwhile
  const auto out_lock = opt.resume ? hold_out_dir(root)
                                   : claim_out_dir(root, opt.force, is_study_file,
                                                   "pass --resume to continue the study in it (its finished "
                                                   "stages are reused), or --force to replace it");
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec) throw core::InputError(fmt::format("output folder '{}': cannot create it: {}", root.string(), ec.message()));
  write_file_atomically(root / "config.toml", to_toml(base));

  // one chain of stages per (condition, seed)
  std::vector<Chain> chains;
  for (int seed = opt.first_seed; seed < opt.first_seed + opt.seeds; ++seed) {
    for (const auto& c : table1_conditions()) chains.push_back({c.name, base, c.stages, seed});
  }
  RunnerOptions ro;
  ro.out_dir = root.string();
  ro.engine = opt.engine;
  ro.jobs = opt.jobs;
  ro.slurm = opt.slurm;
  ro.stop = opt.stop;
  ro.stop_now = opt.stop_now;
  ro.resume = opt.resume;
  ro.command_line = opt.command_line;
  ro.observer_for = opt.observer_for;
  ro.control_observer_for = opt.control_observer_for;
  ro.on_stage_end = opt.on_stage_end;
  ro.on_plan = opt.on_plan;
  ro.on_message = opt.on_message;
  ro.make_env = opt.make_env;
  const auto t_start = std::chrono::steady_clock::now();
  RunnerResult ran;
  try {
    ran = run_chains(chains, ro);
  } catch (const core::InputError& e) {
    throw core::InputError(std::string("study: ") + e.what());
  }
  const auto& results = ran.results;
  const int workers = ran.workers;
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
    stage_times.push_back({{"condition", r.condition}, {"seed", r.seed}, {"stage", std::string(to_string(r.stage))},
                           {"trials", r.summary.trials}, {"steps", r.summary.steps},
                           {"wall_s", r.summary.wall_s}, {"resumed", r.resumed}});
  }
  table["provenance"] = provenance_json(opt.command_line);
  table["engine"] = ran.engine;
  if (!opt.hardware_plugin.is_null()) table["hardware_plugin"] = opt.hardware_plugin;
  table["time"] = {{"wall_s", study_wall_s}, {"jobs", workers}, {"stage_wall_s_sum", stage_sum_s},
                   {"stages_resumed", resumed}, {"stages", stage_times}};
  write_file_atomically(root / "table1.json", table.dump(2) + "\n");

  // csv and markdown renderings of the same table
  std::string csv = "condition,seed,trials_real,reached,first_stage_trials\n";
  for (const auto& r : results) {
    if (r.stage != EnvKind::kReal) continue;
    std::string pre;
    for (const auto& q : results) {
      if (q.condition == r.condition && q.seed == r.seed && q.stage != EnvKind::kReal) pre = std::to_string(q.summary.trials);
    }
    csv += fmt::format("{},{},{},{},{}\n", r.condition, r.seed, r.summary.trials, r.summary.reached ? 1 : 0, pre);
  }
  write_file_atomically(root / "table1.csv", csv);
  // a statistic of no seed (every one aborted) is a dash, not JSON's null
  const auto cell = [](const nlohmann::json& v) { return v.is_null() ? std::string("—") : count_text(v); };
  std::string md = "| condition | trials on the real task, per seed | median | range | paper |\n|---|---|---|---|---|\n";
  for (const auto& row : table["conditions"]) {
    std::string per;
    for (std::size_t i = 0; i < row["trials"].size(); ++i) {
      per += (i ? ", " : "") + std::to_string(row["trials"][i].get<int>()) + (row["reached"][i].get<bool>() ? "" : " (cap)");
    }
    for (const auto& a : row["aborted"]) {
      per += fmt::format("{}seed {} aborted in the {} stage ({})", per.empty() ? "" : ", ", a["seed"].get<int>(),
                         a["stage"].get<std::string>(), a["reason"].get<std::string>());
    }
    const std::string range = row["min"].is_null() ? "—" : count_text(row["min"]) + "–" + count_text(row["max"]);
    md += fmt::format("| {} | {} | {} | {} | {} |\n", row["name"].get<std::string>(), per, cell(row["median"]), range,
                      cell(row["paper"]));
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
  page += fmt::format("## Time\n\nThis run of the study took {:.0f} s of wall time on {} {}{}. "
                      "The stages' own wall times sum to {:.0f} s. Per stage, in trials, control steps "
                      "(20 ms each) and seconds:\n\n| condition | seed | stage | trials | steps | wall [s] |\n|---|---|---|---|---|---|\n",
                      study_wall_s, workers, ran.engine == "slurm" ? "Slurm tasks" : "worker threads",
                      resumed > 0 ? fmt::format(" ({} stages were taken from an earlier run)", resumed) : "",
                      stage_sum_s);
  for (const auto& r : results) {
    page += fmt::format("| {} | {} | {} | {} | {} | {:.1f}{} |\n", r.condition, r.seed, to_string(r.stage), r.summary.trials,
                        r.summary.steps, r.summary.wall_s, r.resumed ? " (earlier run)" : "");
  }
  page += "\n";
  for (const auto& f : figs) page += fmt::format("![{}](figures/{}.png)\n\n", f, f);
  if (!opt.hardware_plugin.is_null()) {
    const auto& h = opt.hardware_plugin;
    page += fmt::format("The virtual and real stages ran on the hardware plugin '{}' ({}, {} bytes, FNV-1a {}).\n\n",
                        h.value("name", ""), h.value("path", ""), h.value("bytes", std::int64_t{0}),
                        h.value("fnv1a64", ""));
  }
  page += provenance_markdown(table["provenance"], base);
  write_file_atomically(root / "index.md", page);
  if (!rendered.failed.empty()) {
    // everything else is written; the command still fails, so a missing figure is not missed
    std::string why;
    for (const auto& p : rendered.problems) why += (why.empty() ? "" : "; ") + p;
    throw core::InputError(fmt::format("study: a figure failed: {}; the table and runs are in {}", why,
                                       root.string()));
  }
  return table;
}

}  // namespace vrl::experiment
