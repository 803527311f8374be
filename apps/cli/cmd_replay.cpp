// vrl replay: a recorded run's learner run again on its record (--record-io), with no world.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "progress.h"
#include "vrl/core/check.h"
#include "vrl/experiment/learn.h"
#include "vrl/experiment/replay.h"

namespace vrl::cli {
namespace {

namespace fs = std::filesystem;

struct ReplayArgs {
  std::string run;
  std::string out;
  bool force = false;
  bool quiet = false;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

int run_replay(const ReplayArgs& a) {
  std::error_code ec;
  const fs::path run = a.run;
  const fs::path record = fs::is_directory(run, ec) ? run / experiment::kIoRecordFile : run;
  if (fs::is_directory(run, ec) && !fs::exists(record, ec)) {
    throw core::InputError(
        fmt::format("'{}' holds no {}: record a run with vrl learn --record-io (or vrl up "
                    "--record-io)",
                    run.string(), experiment::kIoRecordFile));
  }
  if (fs::exists(a.out, ec) && fs::exists(record, ec) &&
      fs::equivalent(record.parent_path(), a.out, ec)) {
    throw core::InputError(
        fmt::format("--out '{}' is the recorded run's own folder; choose another", a.out));
  }
  const auto out_lock = experiment::claim_run_dir(a.out, a.force);  // held for the replay
  ProgressLine progress("[replay] ", 0, a.quiet);
  experiment::RunOptions opt;
  opt.out_dir = a.out;
  opt.observer = &progress;
  opt.command_line = g_command_line;
  const auto r = experiment::replay_run(record, opt, &g_stop, &g_stop_now);
  progress.finish();
  for (const auto& w : r.warnings) std::fprintf(stderr, "vrl: warning: %s\n", w.c_str());
  if (!r.torn.empty())
    std::fprintf(stderr, "vrl: warning: %s; replayed the %d whole trials\n", r.torn.c_str(),
                 r.recorded_trials);
  std::printf("replayed %d trials of %s; results in %s\n", r.summary.trials,
              record.string().c_str(), a.out.c_str());
  // the audit: the replay's files against the recorded run's, where they are beside the record
  const fs::path rec_dir = record.parent_path().empty() ? fs::path(".") : record.parent_path();
  if (g_stop.load()) return 130;
  if (!fs::exists(rec_dir / "summary.json", ec)) {
    // a run that crashed: its trials.csv holds at least the record's whole trials
    const std::string ours = slurp(fs::path(a.out) / "trials.csv"),
                      theirs = slurp(rec_dir / "trials.csv");
    const bool prefix =
        fs::exists(rec_dir / "trials.csv", ec) && theirs.compare(0, ours.size(), ours) == 0;
    std::printf("  the recorded run did not finish (no summary.json); its trials.csv %s\n",
                prefix ? "begins with the replay's, row for row" : "DIFFERS from the replay's");
    return prefix ? 0 : 4;
  }
  // a finished run holds all three: one that is missing is not passed over
  int differ = 0;
  std::vector<std::string> compared, missing;
  for (const char* f : {"trials.csv", "model.vrlm", "trace.csv"}) {
    if (!fs::is_regular_file(rec_dir / f, ec)) {
      std::printf("  %-11s MISSING from the recorded run: not compared\n", f);
      missing.emplace_back(f);
      continue;
    }
    const bool same = slurp(rec_dir / f) == slurp(fs::path(a.out) / f);
    std::printf("  %-11s %s\n", f,
                same ? "byte for byte the recorded run's" : "DIFFERS from the recorded run's");
    differ += same ? 0 : 1;
    compared.emplace_back(f);
  }
  std::printf("compared %s with the recorded run's\n",
              compared.empty() ? "nothing" : fmt::format("{}", fmt::join(compared, ", ")).c_str());
  if (differ > 0) return 4;
  if (!missing.empty()) {
    throw core::InputError(fmt::format(
        "the recorded run '{}' has a summary.json but no {}: a finished run holds trials.csv, model.vrlm and "
        "trace.csv, so the replay could not be checked against {}",
        rec_dir.string(), fmt::join(missing, " or "), missing.size() == 1 ? "it" : "them"));
  }
  return 0;
}

}  // namespace

void add_replay_command(CLI::App& app, std::vector<Command>& out) {
  auto args = std::make_shared<ReplayArgs>();
  auto* cmd = app.add_subcommand(
      "replay",
      "run a recorded run's learner again on its record (--record-io), with no world, and "
      "compare its files with the recorded run's");
  cmd->add_option("run", args->run, "the recorded run's folder (or its io.vrlrec)")->required();
  cmd->add_option("--out", args->out, "output folder")->required();
  cmd->add_flag("--force", args->force,
                "replace the run in a non-empty --out (as vrl learn --force)");
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  cmd->footer(
      "Exit codes: 0 the replay's trials.csv, model.vrlm and trace.csv are the recorded run's byte "
      "for "
      "byte (for a run that crashed: its trials.csv begins with the replay's); 4 they differ; 130 "
      "interrupted.");
  out.push_back({cmd, [args] { return run_replay(*args); }});
}

}  // namespace vrl::cli
