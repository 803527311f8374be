#pragma once
// The engine's flags, spelled the same on `vrl study` and `vrl sweep`.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "vrl/experiment/runner.h"

namespace vrl::cli {

struct EngineFlags {
  std::string engine = "local";
  std::vector<std::string> sbatch_args;
  double poll_s = 2.0;
};

inline void add_engine_flags(CLI::App* cmd, EngineFlags& f) {
  cmd->add_option(
         "--engine", f.engine,
         "local (default: worker threads, one per CPU this process may use) or slurm (one Slurm "
         "job array, a task per chain, into the same --out on a shared file system; waits for it)")
      ->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_option("--sbatch-arg", f.sbatch_args,
                  "with --engine slurm: one argument for sbatch, as it is (repeatable), e.g. "
                  "--sbatch-arg=--partition=long --sbatch-arg=--time=02:00:00");
  cmd->add_option("--slurm-poll", f.poll_s,
                  "with --engine slurm: seconds between looks at the job (default 2)")
      ->check(CLI::Range(0.05, 3600.0));
}

inline void apply_engine_flags(const EngineFlags& f, experiment::Engine& engine,
                               experiment::SlurmOptions& slurm) {
  engine = experiment::parse_engine(f.engine);
  slurm.sbatch_args = f.sbatch_args;
  slurm.poll_s = f.poll_s;
}

}  // namespace vrl::cli
