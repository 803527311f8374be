#include "vrl/experiment/runner.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>
#include <thread>
#include <tuple>

#include "vrl/core/check.h"
#include "vrl/core/cpus.h"
#include "vrl/core/files.h"
#include "vrl/experiment/figures.h"
#include "vrl/experiment/provenance.h"
#include "vrl/experiment/schedule.h"
#include "vrl/learning/model_file.h"

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

// the recorded initial model is the expected one: the same file, or the same stage's model of a
// folder that has been moved or copied (paths are recorded as given)
bool same_init(const std::string& recorded, const std::string& expected, const fs::path& root) {
  if (recorded.empty() || expected.empty()) return recorded == expected;
  std::error_code ea, eb;
  if (fs::weakly_canonical(recorded, ea) == fs::weakly_canonical(expected, eb) && !ea && !eb)
    return true;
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
  if (!std::getline(f, line) || line != "trial,steps,hold_s,units_critic,units_actor,success,end")
    return -1;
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
std::optional<RunSummary> finished_run(const fs::path& dir, const Config& c,
                                       const std::string& init, const fs::path& root) {
  std::error_code ec;
  for (const char* f : {"summary.json", "config.toml", "model.vrlm", "trials.csv"}) {
    if (!fs::is_regular_file(dir / f, ec)) return std::nullopt;
  }
  try {
    std::ifstream f(dir / "summary.json");
    const auto j = nlohmann::json::parse(f);
    std::ifstream t(dir / "config.toml", std::ios::binary);
    const std::string toml((std::istreambuf_iterator<char>(t)), std::istreambuf_iterator<char>());
    if (!j.contains("config_hash") || j.at("config_hash").get<std::string>() != config_hash(toml))
      return std::nullopt;
    // compared as resolved, so that a setting added since keeps its default on both sides
    if (to_toml(load_run_config((dir / "config.toml").string())) != to_toml(c)) return std::nullopt;
    const auto s = RunSummary::from_json(j);
    if (s.interrupted || !s.aborted.empty()) return std::nullopt;
    if (trial_rows(dir / "trials.csv") != s.trials) return std::nullopt;
    const auto model = learning::load_model((dir / "model.vrlm").string());
    const auto& prov = model.header.at("provenance");
    if (prov.at("trials").get<int>() != s.trials ||
        prov.at("seed").get<std::int64_t>() != c.run.seed ||
        prov.at("env").get<std::string>() != to_string(c.run.env)) {
      return std::nullopt;
    }
    const auto& im = j.at("init_model");
    if (!same_init(im.is_object() ? im.at("path").get<std::string>() : "", init, root))
      return std::nullopt;
    return s;
  } catch (const std::exception&) {
    // an unreadable or foreign folder is not reused: the stage runs again and replaces it
    return std::nullopt;
  }
}

Config stage_config(const Chain& chain, EnvKind stage) {
  Config c = chain.config;
  c.run.env = stage;
  c.run.seed = chain.seed;
  return c;
}

void sort_results(std::vector<StageResult>& results) {
  std::sort(results.begin(), results.end(), [](const StageResult& a, const StageResult& b) {
    // by the stage's name, the order the tables have always listed stages in
    return std::make_tuple(std::cref(a.condition), a.seed, to_string(a.stage)) <
           std::make_tuple(std::cref(b.condition), b.seed, to_string(b.stage));
  });
}

// the chain's stages that its folders hold finished, in order; stops at the first that is not
std::vector<StageResult> finished_stages(const Chain& chain, const fs::path& root) {
  std::vector<StageResult> out;
  std::string init;
  for (const auto& stage : chain.stages) {
    const auto dir = fs::path(stage_dir(root.string(), chain.name, chain.seed, stage));
    auto done = finished_run(dir, stage_config(chain, stage), init, root);
    if (!done) break;
    out.push_back({chain.name, stage, dir.string(), chain.seed, *done, true});
    init = (dir / "model.vrlm").string();
  }
  return out;
}

RunnerResult run_local(const std::vector<Chain>& chains_in, const RunnerOptions& opt) {
  const fs::path root = opt.out_dir;
  // the longest chains first, so that the workers finish together: the study's wall time is
  // bound by its longest chain (issue 26)
  std::vector<std::vector<EnvKind>> stages;
  for (const auto& c : chains_in) stages.push_back(c.stages);
  std::vector<Chain> chains;
  for (const std::size_t i : longest_first(stages)) chains.push_back(chains_in[i]);
  std::vector<StageResult> results;
  std::mutex mu;
  std::size_t next = 0;
  std::string first_error;
  const auto worker = [&] {
    while (true) {
      const Chain* chain = nullptr;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (next >= chains.size() || !first_error.empty()) return;
        chain = &chains[next++];
      }
      try {
        std::string init;
        bool ran = false;  // a stage that ran makes every later stage of its chain run too
        for (const auto& stage : chain->stages) {
          if (opt.stop != nullptr && opt.stop->load()) return;
          const Config c = stage_config(*chain, stage);
          const auto dir = fs::path(stage_dir(root.string(), chain->name, chain->seed, stage));
          if (opt.resume && !ran) {
            if (auto done = finished_run(dir, c, init, root)) {
              StageResult result{chain->name, stage, dir.string(), chain->seed, *done, true};
              init = (dir / "model.vrlm").string();
              if (opt.on_stage_end) opt.on_stage_end(result);
              std::lock_guard<std::mutex> lock(mu);
              results.push_back(std::move(result));
              continue;
            }
          }
          ran = true;
          RunOptions ro;
          std::shared_ptr<envs::Env> env = opt.make_env ? opt.make_env(c, ro.summary_extra) : nullptr;
          if (env == nullptr) env = make_env(c);
          ro.out_dir = dir.string();
          ro.init_model = init;
          ro.stop = opt.stop;
          ro.stop_now = opt.stop_now;
          ro.command_line = opt.command_line;
          ro.observer =
              opt.observer_for ? opt.observer_for(chain->name, chain->seed, stage) : nullptr;
          ro.control_observer = opt.control_observer_for
                                    ? opt.control_observer_for(chain->name, chain->seed, stage)
                                    : nullptr;
          StageResult result{chain->name, stage, dir.string(), chain->seed,
                             run_learning(c, std::move(env), ro)};
          init = (dir / "model.vrlm").string();
          const bool aborted = !result.summary.aborted.empty();
          if (opt.on_stage_end) opt.on_stage_end(result);
          {
            std::lock_guard<std::mutex> lock(mu);
            results.push_back(std::move(result));
          }
          // an aborted stage's model is no stage's start
          if (aborted) break;
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (first_error.empty())
          first_error = fmt::format("{} seed {}: {}", chain->name, chain->seed, e.what());
      }
    }
  };
  // more workers than chains would only wait
  const int jobs = static_cast<int>(
      std::min<std::size_t>(static_cast<std::size_t>(opt.jobs > 0 ? opt.jobs : core::usable_cpus()),
                            std::max<std::size_t>(1, chains.size())));
  if (opt.on_plan) opt.on_plan(chains, jobs);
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
  if (pool.empty()) throw core::InputError("cannot start a worker thread: " + no_thread);
  if (!first_error.empty()) throw core::InputError(first_error);
  if (opt.stop != nullptr && opt.stop->load()) {
    throw core::InputError("interrupted; finished runs are kept under " + (root / "runs").string() +
                           "; the same command with --resume continues from them");
  }
  sort_results(results);
  return {std::move(results), static_cast<int>(pool.size()), "local"};
}

// --- the Slurm engine ------------------------------------------------------------------

std::string read_all(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// the last n lines of a file, or a note that it is absent or empty
std::string last_lines(const fs::path& p, int n) {
  std::vector<std::string> lines;
  std::istringstream in(read_all(p));
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  if (lines.empty()) return "(empty or absent)";
  std::string out;
  for (std::size_t i = lines.size() > static_cast<std::size_t>(n) ? lines.size() - n : 0;
       i < lines.size(); ++i) {
    out += (out.empty() ? "" : "\n    ") + lines[i];
  }
  return out;
}

std::string self_program() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  if (ec)
    throw core::InputError("slurm: cannot find this program's path (/proc/self/exe): " +
                           ec.message());
  return p.string();
}

// a program's output and exit status (run without a shell, through run_program's log file)
std::pair<int, std::string> capture(const std::string& program,
                                    const std::vector<std::string>& args, const fs::path& log) {
  const int rc = run_program(program, args, log.string());
  return {rc, read_all(log)};
}

RunnerResult run_slurm(const std::vector<Chain>& chains, const RunnerOptions& opt) {
  const fs::path root = fs::absolute(opt.out_dir);
  const auto say = [&](const std::string& m) {
    if (opt.on_message) opt.on_message(m);
  };
  // chains whose every stage is finished are not submitted again
  std::vector<StageResult> done;
  std::vector<const Chain*> pending;
  for (const auto& ch : chains) {
    auto f = opt.resume ? finished_stages(ch, root) : std::vector<StageResult>{};
    if (f.size() == ch.stages.size()) {
      for (auto& r : f) {
        if (opt.on_stage_end) opt.on_stage_end(r);
        done.push_back(std::move(r));
      }
    } else {
      pending.push_back(&ch);
    }
  }
  int submitted = 0;
  if (!pending.empty()) {
    // one folder per submission, so a resubmission never overwrites what a running array reads
    std::error_code ec;
    fs::create_directories(root / "slurm", ec);
    int k = 1;
    while (fs::exists(root / "slurm" / std::to_string(k), ec)) ++k;
    const fs::path sub = root / "slurm" / std::to_string(k);
    fs::create_directories(sub / "logs", ec);
    fs::create_directories(sub / "status", ec);
    if (ec)
      throw core::InputError(
          fmt::format("slurm: cannot create '{}': {}", sub.string(), ec.message()));
    nlohmann::json plan = {
        {"format", "vrl-plan/1"}, {"root", root.string()}, {"chains", nlohmann::json::array()}};
    for (const Chain* ch : pending) {
      plan["chains"].push_back({{"name", ch->name},
                                {"seed", ch->seed},
                                {"stages", stage_names(ch->stages)},
                                {"config", to_toml(ch->config)}});
    }
    write_file_atomically(sub / "plan.json", plan.dump(1) + "\n");
    const std::string vrl = opt.slurm.vrl_program.empty() ? self_program() : opt.slurm.vrl_program;
    const std::string script = fmt::format(
        "#!/bin/sh\n"
        "# one task per chain of {}/plan.json, written by vrl --engine slurm\n"
        "#SBATCH --job-name=vrl\n"
        "#SBATCH --array=0-{}\n"
        "#SBATCH --cpus-per-task=1\n"
        "#SBATCH --output={}/logs/task-%a.log\n"
        "exec {} task --plan {} --index \"$SLURM_ARRAY_TASK_ID\"\n",
        sub.string(), pending.size() - 1, sub.string(), shell_quote(vrl),
        shell_quote((sub / "plan.json").string()));
    write_file_atomically(sub / "job.sh", script);
    std::vector<std::string> args = {"--parsable"};
    args.insert(args.end(), opt.slurm.sbatch_args.begin(), opt.slurm.sbatch_args.end());
    args.push_back((sub / "job.sh").string());
    const auto [rc, out] = capture(opt.slurm.sbatch, args, sub / "sbatch.log");
    if (rc != 0) {
      throw core::InputError(
          fmt::format("slurm: '{}' failed{}: {}", opt.slurm.sbatch,
                      rc < 0 ? " to start (is Slurm installed?)" : fmt::format(" (exit {})", rc),
                      last_lines(sub / "sbatch.log", 5)));
    }
    const std::string job = out.substr(0, out.find_first_of(";\n"));
    if (job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
      throw core::InputError(fmt::format("slurm: sbatch printed no job id: '{}'", out));
    }
    submitted = static_cast<int>(pending.size());
    say(fmt::format("slurm: job {} submitted, {} tasks (one per chain); logs in {}/logs", job,
                    submitted, sub.string()));

    // wait: a task is over when its status file is there, or when squeue no longer lists it
    std::set<int> reported;
    std::map<int, int> status;
    std::map<int, std::string> seen_progress;
    int squeue_errors = 0;
    while (true) {
      if (opt.stop != nullptr && opt.stop->load()) {
        run_program(opt.slurm.scancel, {job}, (sub / "scancel.log").string());
        throw core::InputError(
            fmt::format("interrupted; job {} cancelled; finished runs are kept under {}; the same "
                        "command with --resume "
                        "continues from them",
                        job, (root / "runs").string()));
      }
      for (int i = 0; i < submitted; ++i) {
        if (status.count(i)) continue;
        const auto f = sub / "status" / std::to_string(i);
        if (!fs::exists(f, ec)) continue;
        std::istringstream in(read_all(f));
        int code = -1;
        if (in >> code) status[i] = code;
      }
      // the running tasks' trials, from the progress files they keep (run_task)
      if (opt.observer_for) {
        for (int i = 0; i < submitted; ++i) {
          if (status.count(i)) continue;
          std::istringstream in(read_all(sub / "status" / (std::to_string(i) + ".progress")));
          std::string name;
          TrialRecord rec;
          RunSummary so_far;
          if (!(in >> name >> rec.trial >> so_far.best_hold_s) || seen_progress[i] == in.str()) continue;
          const auto stage = find_env_kind(name);
          if (!stage) continue;
          seen_progress[i] = in.str();
          const Chain& ch = *pending[static_cast<std::size_t>(i)];
          so_far.trials = rec.trial;
          if (RunObserver* o = opt.observer_for(ch.name, ch.seed, *stage)) o->on_trial(rec, so_far);
        }
      }
      for (const auto& [i, code] : status) {
        if (reported.count(i)) continue;
        reported.insert(i);
        // stages its task ran (or took from an earlier run: the task's log says which)
        for (auto& r : finished_stages(*pending[static_cast<std::size_t>(i)], root)) {
          r.resumed = false;
          if (opt.on_stage_end) opt.on_stage_end(r);
        }
      }
      if (static_cast<int>(status.size()) == submitted) break;
      const auto [qrc, q] =
          capture(opt.slurm.squeue, {"-h", "-j", job, "-o", "%i %T"}, sub / "squeue.log");
      if (qrc == 0 && q.find_first_not_of(" \n") == std::string::npos) {
        // nothing queued or running: a task without a status file was killed or never ran
        break;
      }
      // squeue forgets a job some time after it ends ("Invalid job id"): that also means over
      if (qrc != 0 && ++squeue_errors >= 3 && q.find("Invalid job id") != std::string::npos) break;
      if (qrc != 0 && squeue_errors >= 30) {
        throw core::InputError(fmt::format("slurm: squeue keeps failing for job {}: {}", job,
                                           last_lines(sub / "squeue.log", 3)));
      }
      if (qrc == 0) squeue_errors = 0;
      std::this_thread::sleep_for(std::chrono::duration<double>(opt.slurm.poll_s));
    }
    // one last look: a task may have written its status as squeue dropped it
    for (int i = 0; i < submitted; ++i) {
      if (status.count(i)) continue;
      std::istringstream in(read_all(sub / "status" / std::to_string(i)));
      int code = -1;
      if (in >> code) status[i] = code;
    }
    std::string failed;
    int n_failed = 0;
    for (int i = 0; i < submitted; ++i) {
      const Chain& ch = *pending[static_cast<std::size_t>(i)];
      const auto it = status.find(i);
      if (it != status.end() && it->second == 0) continue;
      ++n_failed;
      const auto log = sub / "logs" / fmt::format("task-{}.log", i);
      failed +=
          fmt::format("\n  task {} ({} seed {}): {}; log {}:\n    {}", i, ch.name, ch.seed,
                      it == status.end() ? "no exit status (killed, timed out or never started)"
                                         : fmt::format("exit {}", it->second),
                      log.string(), last_lines(log, 3));
    }
    if (n_failed > 0) {
      throw core::InputError(
          fmt::format("slurm: {} of {} tasks of job {} failed; finished runs are kept, and the "
                      "same command with --resume runs only what is missing:{}",
                      n_failed, submitted, job, failed));
    }
    for (const Chain* ch : pending) {
      auto f = finished_stages(*ch, root);
      if (f.size() != ch->stages.size()) {
        throw core::InputError(
            fmt::format("slurm: {} seed {} ended without its finished runs in {}", ch->name,
                        ch->seed, (root / "runs" / ch->name).string()));
      }
      for (auto& r : f) {
        r.resumed = false;
        done.push_back(std::move(r));
      }
    }
  }
  sort_results(done);
  return {std::move(done), submitted, "slurm"};
}

}  // namespace

double median(std::vector<double> v) {
  VRL_CHECK(!v.empty());
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Engine parse_engine(const std::string& name) {
  if (name == "local") return Engine::local;
  if (name == "slurm") return Engine::slurm;
  throw core::InputError(fmt::format("--engine must be local or slurm (got '{}')", name));
}

std::string count_text(const nlohmann::json& value) {
  if (value.is_null()) return "-";
  if (value.is_number_integer()) return value.dump();
  if (value.is_number_float()) {
    const double v = value.get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9e15) return fmt::format("{}", static_cast<std::int64_t>(v));
    return fmt::format("{}", v);
  }
  return value.dump();
}

std::string stage_dir(const std::string& root, const std::string& chain, int seed, EnvKind stage) {
  return (fs::path(root) / "runs" / chain / fmt::format("seed{}", seed) / to_string(stage))
      .string();
}

bool is_runner_file(const fs::path& rel, bool is_folder, const std::vector<std::string>& names) {
  std::vector<std::string> p;
  for (const auto& part : rel) p.push_back(part.string());
  if (p.empty()) return false;
  const auto digits = [](const std::string& s, std::size_t from) {
    return s.size() > from && std::all_of(s.begin() + static_cast<std::ptrdiff_t>(from), s.end(),
                                          [](char ch) { return ch >= '0' && ch <= '9'; });
  };
  if (p[0] == "slurm") {
    if (p.size() == 1) return is_folder;
    if (!digits(p[1], 0)) return false;
    if (p.size() == 2) return is_folder;
    if (p.size() == 3) {
      if (is_folder) return p[2] == "logs" || p[2] == "status";
      std::string base = p[2];
      if (base.ends_with(".tmp")) base.resize(base.size() - 4);
      return base == "plan.json" || base == "job.sh" || base == "sbatch.log" ||
             base == "squeue.log" || base == "scancel.log";
    }
    if (p.size() == 4 && !is_folder) {
      std::string base = p[3];
      if (base.ends_with(".tmp")) base.resize(base.size() - 4);
      if (p[2] == "logs") return base.starts_with("task-") && base.ends_with(".log");
      if (p[2] == "status") {
        if (base.ends_with(".progress")) base.resize(base.size() - 9);
        return digits(base, 0);
      }
    }
    return false;
  }
  if (p[0] != "runs") return false;
  if (p.size() == 1) return is_folder;
  if (std::find(names.begin(), names.end(), p[1]) == names.end()) return false;
  if (p.size() == 2) return is_folder;
  if (!p[2].starts_with("seed") || !digits(p[2], 4)) return false;
  if (p.size() == 3) return is_folder;
  if (p[3] != "sim" && p[3] != "virtual" && p[3] != "real") return false;
  if (p.size() == 4) return is_folder;
  fs::path in_run;
  for (std::size_t i = 4; i < p.size(); ++i) in_run /= p[i];
  return is_run_file(in_run, is_folder);
}

RunnerResult run_chains(const std::vector<Chain>& chains, const RunnerOptions& opt) {
  if (opt.jobs < 0) throw core::InputError(fmt::format("--jobs must be >= 0 (got {})", opt.jobs));
  if (opt.slurm.poll_s <= 0) throw core::InputError("slurm: the poll period must be > 0");
  if (opt.make_env && opt.engine == Engine::slurm) {
    // the cluster's tasks are other processes, built from the plan alone
    throw core::InputError("--hardware-plugin runs with --engine local only");
  }
  return opt.engine == Engine::slurm ? run_slurm(chains, opt) : run_local(chains, opt);
}

namespace {
// a chain's name as the runner makes them (a condition's, or a sweep cell's): one folder name
bool is_chain_name(const std::string& s) {
  if (s.empty() || s == "." || s == ".." || s.size() > 200) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
           ch == '_' || ch == '+' || ch == '-' || ch == '=';
  });
}
}  // namespace

int run_plan_task(const std::string& plan_path, int index, const std::atomic<bool>* stop,
                  const std::atomic<bool>* stop_now, const std::string& command_line) {
  nlohmann::json plan;
  try {
    // read whole first: a FIFO or a device is refused, never waited on
    plan = nlohmann::json::parse(core::read_input_file(plan_path, "plan file"));
  } catch (const core::InputError& e) {
    throw core::InputError(std::string("task: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw core::InputError(
        fmt::format("task: the plan '{}' is not a vrl plan: {}", plan_path, e.what()));
  }
  if (plan.value("format", "") != "vrl-plan/1" || !plan.contains("chains") ||
      !plan["chains"].is_array()) {
    throw core::InputError(
        fmt::format("task: '{}' is not a vrl plan (format vrl-plan/1)", plan_path));
  }
  if (index < 0 || index >= static_cast<int>(plan["chains"].size())) {
    throw core::InputError(fmt::format("task: --index {} is not in the plan's 0..{}", index,
                                       plan["chains"].size() - 1));
  }
  const auto& jc = plan["chains"][static_cast<std::size_t>(index)];
  Chain chain;
  try {
    // read as any input: the plan names the folders the task writes
    chain.name = jc.at("name").get<std::string>();
    if (!is_chain_name(chain.name)) {
      throw core::InputError(fmt::format("task: chain {} of '{}' has the name '{}': a chain's name is one folder "
                                         "name of letters, digits and ._+-=",
                                         index, plan_path, chain.name));
    }
    const auto& js = jc.at("seed");
    const bool seed_ok = (js.is_number_unsigned() && js.get<std::uint64_t>() <= std::numeric_limits<int>::max()) ||
                         (js.is_number_integer() && !js.is_number_unsigned() && js.get<std::int64_t>() >= 0 &&
                          js.get<std::int64_t>() <= std::numeric_limits<int>::max());
    if (!seed_ok) {
      throw core::InputError(fmt::format("task: chain {} of '{}' has the seed {}: a seed is a whole number in [0, {}]",
                                         index, plan_path, js.dump(), std::numeric_limits<int>::max()));
    }
    chain.seed = js.get<int>();
    for (const auto& name : jc.at("stages").get<std::vector<std::string>>()) {
      const auto stage = find_env_kind(name);
      if (!stage) {
        throw core::InputError(
            fmt::format("task: chain {} of '{}' names the stage '{}', which is not "
                        "one of sim, virtual, real",
                        index, plan_path, name));
      }
      chain.stages.push_back(*stage);
    }
    if (chain.stages.empty()) {
      throw core::InputError(fmt::format("task: chain {} of '{}' has no stages", index, plan_path));
    }
    // the config travels as TOML, read back as a config file is
    chain.config = config_from_text(jc.at("config").get<std::string>(),
                                    fmt::format("{} (chain {}'s config)", plan_path, index));
  } catch (const nlohmann::json::exception& e) {
    throw core::InputError(
        fmt::format("task: chain {} of '{}' is malformed: {}", index, plan_path, e.what()));
  }
  RunnerOptions opt;
  if (plan.contains("root") && (!plan["root"].is_string() || plan["root"].get<std::string>().empty())) {
    throw core::InputError(fmt::format("task: the plan '{}' has the root {}: expected a folder's path",
                                       plan_path, plan["root"].dump()));
  }
  opt.out_dir =
      plan.value("root", fs::path(plan_path).parent_path().parent_path().parent_path().string());
  opt.jobs = 1;
  opt.resume = true;
  opt.stop = stop;
  opt.stop_now = stop_now;
  opt.command_line = command_line;
  opt.on_stage_end = [](const StageResult& r) {
    std::printf("vrl task: %s seed %d %s: %d trials%s%s\n", r.condition.c_str(), r.seed,
                std::string(to_string(r.stage)).c_str(), r.summary.trials,
                r.summary.reached ? "" : " (stop rule not met)", r.resumed ? " (earlier run)" : "");
    std::fflush(stdout);
  };
  // the trial in progress, for the engine's progress line: at most once a second, whole
  struct ProgressFile final : RunObserver {
    fs::path path;
    EnvKind stage = EnvKind::kSim;
    std::chrono::steady_clock::time_point last{};
    void on_trial(const TrialRecord& r, const RunSummary& s) override {
      const auto now = std::chrono::steady_clock::now();
      if (now - last < std::chrono::seconds(1) && !s.reached) return;
      last = now;
      write_file_atomically(
          path, fmt::format("{} {} {:.2f}\n", to_string(stage), r.trial, s.best_hold_s));
    }
  } progress;
  progress.path = fs::path(plan_path).parent_path() / "status" / (std::to_string(index) + ".progress");
  opt.observer_for = [&progress](const std::string&, int, EnvKind stage) -> RunObserver* {
    progress.stage = stage;
    progress.last = {};
    return &progress;
  };
  int rc = 0;
  std::string error;
  try {
    run_chains({chain}, opt);
  } catch (const std::exception& e) {
    rc = 2;
    error = e.what();
  }
  const fs::path status = fs::path(plan_path).parent_path() / "status" / std::to_string(index);
  write_file_atomically(status, std::to_string(rc) + "\n");
  if (!error.empty())
    throw core::InputError(fmt::format("task: {} seed {}: {}", chain.name, chain.seed, error));
  return rc;
}

}  // namespace vrl::experiment
