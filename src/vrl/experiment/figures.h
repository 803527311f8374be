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

/// What rendering the figures did.
struct FigureRender {
  bool gnuplot = true;              ///< false: gnuplot is not installed, nothing was rendered
  std::vector<std::string> failed;  ///< figures whose gnuplot run failed (see figures/NAME.log)
};

/// Renders every figures/NAME.gp with gnuplot, its messages in figures/NAME.log.
FigureRender render_figures(const std::filesystem::path& root, const std::vector<std::string>& names);

}  // namespace vrl::experiment
