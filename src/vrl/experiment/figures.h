#pragma once
// The study's figures: gnuplot scripts beside the data, rendered to PNG and SVG when gnuplot is
// installed. gnuplot is run directly, never through a shell, so any output path works.

#include <filesystem>
#include <string>
#include <vector>

#include "vrl/experiment/study.h"

namespace vrl::experiment {

/// `text` as a gnuplot single-quoted string: quotes doubled, so a path with an apostrophe works.
std::string gnuplot_quote(const std::string& text);

/// Writes root/figures/NAME.gp for the paper's Figs. 6-9 from the runs under root/runs and
/// returns the names. Learning curves have a linear trial axis and every seed its own colour
/// (Fig. 8: one panel per condition); hold times are autoscaled from 0.
std::vector<std::string> write_study_figures(const std::filesystem::path& root, const std::vector<Condition>& conds,
                                             int first_seed, int seeds);

/// Runs `program` (looked up on PATH) with `args`, without a shell, its stdout and stderr
/// into `log_path`, and waits for it. Returns its exit status, -1 when it cannot be started
/// (not installed), or 128 + N when signal N ended it.
int run_program(const std::string& program, const std::vector<std::string>& args, const std::string& log_path);

/// The `set output` of figure `name` in format `ext` ("png", "svg") in `fig_dir`, quoted for
/// gnuplot: the temporary NAME.EXT.tmp, which render_figures checks and renames into place.
std::string figure_output(const std::filesystem::path& fig_dir, const std::string& name, const std::string& ext);

/// What rendering the figures did.
struct FigureRender {
  bool gnuplot = true;              ///< false: gnuplot is not installed, nothing was rendered
  std::vector<std::string> failed;  ///< figures whose gnuplot run failed (see figures/NAME.log)
  /// Why, one line each, naming the file: gnuplot's exit status, or a figure file it left torn
  /// (gnuplot exits 0 when a write fails, as on a full disk).
  std::vector<std::string> problems;
};

/// Renders every figures/NAME.gp with gnuplot, its messages in figures/NAME.log. Each figure
/// file is written whole or not at all: gnuplot writes NAME.EXT.tmp (figure_output), which is
/// renamed to NAME.EXT only when it is a whole PNG (its IEND chunk last) or SVG (`</svg>` last);
/// a torn one is removed and named in `problems`, and an older figure is left as it was.
FigureRender render_figures(const std::filesystem::path& root, const std::vector<std::string>& names);

}  // namespace vrl::experiment
