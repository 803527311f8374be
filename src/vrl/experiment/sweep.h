#pragma once
// A sweep: a grid of settings x seeds x a chain of stages, run by the same runner as the
// paper's study, with a table of trials per cell (CSV, JSON, Markdown) and a figure.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vrl/experiment/runner.h"

namespace vrl::experiment {

/// One swept setting and its values, as --set takes them (TOML values as text).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

/// One cell: a name (its folder under runs/) and its settings, key=value.
struct SweepCell {
  std::string name;
  std::vector<std::string> sets;
};

struct SweepSpec {
  std::vector<std::string> sets;  ///< key=value for every cell, before the cell's own
  std::vector<SweepAxis> axes;    ///< the grid: every combination is a cell, the first axis slowest
  std::vector<SweepCell> cells;   ///< cells named one by one, after the grid's
};

/// Adds one --set argument: "key=v1,v2,..." with two or more values is an axis of the grid,
/// "key=v" a setting of every cell. Throws core::InputError for text without '=' or an
/// empty value.
void add_sweep_set(SweepSpec& spec, const std::string& argument);

/// Reads a sweep file (TOML): `set = ["key=value", ...]`, a `[grid]` table of key = [values]
/// (its keys in file order), and `[[cell]]` tables with `name` and `set`. Throws
/// core::InputError naming the file and the problem.
void read_sweep_file(const std::string& path, SweepSpec& spec);

/// The cells to run: every combination of the axes, then the named cells; one cell "base"
/// when there are neither. A grid cell's name is its settings, "key=value_key=value", with
/// characters other than letters, digits and ._+-= replaced by '_'.
/// Refuses (core::InputError) a sweep that sets run.seed anywhere (seeds are the runner's:
/// --seeds, --first-seed), a swept key that is also set for every cell, and a grid past
/// kMaxSweepCells.
std::vector<SweepCell> sweep_cells(const SweepSpec& spec);

/// The most cells one sweep runs, --yes or not.
inline constexpr std::uint64_t kMaxSweepCells = 10'000'000;

/// The number of cells sweep_cells makes, computed without making them (saturating).
std::uint64_t sweep_size(const SweepSpec& spec);

/// Throws core::InputError, saying how large the grid is, when it has more than `max_cells`
/// cells (0: no limit but kMaxSweepCells).
void check_sweep_size(const SweepSpec& spec, std::uint64_t max_cells);

/// The chain of stages "sim,real": names separated by commas. Throws core::InputError naming a
/// stage that is not sim, virtual or real.
std::vector<EnvKind> parse_chain(const std::string& text);

struct SweepOptions {
  std::string out_dir = "runs/sweep";
  std::string config_path;                    ///< a TOML file, or empty for the defaults
  std::vector<EnvKind> stages = {EnvKind::kSim};  ///< the chain each cell runs for each seed
  int seeds = 5;
  int first_seed = 1;
  bool resume = false;
  bool force = false;
  std::uint64_t max_cells = 0;  ///< refuse a larger grid (check_sweep_size); 0: no limit
  RunnerOptions runner;  ///< engine, jobs, stop, hooks; its out_dir and resume are set from here
};

/// Runs every cell for every seed and writes sweep.{json,csv,md}, figures/sweep.{gp,png,svg}
/// (when the grid has an axis) and index.md. Every cell's config is read and validated before
/// anything runs. Returns sweep.json's content. Throws core::InputError.
nlohmann::json run_sweep(const SweepSpec& spec, const SweepOptions& options);

}  // namespace vrl::experiment
