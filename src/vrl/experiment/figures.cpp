#include "vrl/experiment/figures.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include "vrl/core/check.h"

extern char** environ;

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

// distinct on white and for the common colour blindnesses (Okabe-Ito, then Tableau)
constexpr const char* kSeedColours[] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00",
                                        "#56b4e9", "#000000", "#8c564b", "#7f7f7f", "#bcbd22"};
constexpr int kColours = sizeof(kSeedColours) / sizeof(kSeedColours[0]);

fs::path stage_csv(const fs::path& root, const std::string& cond, int seed, const std::string& stage,
                   const char* file) {
  return root / "runs" / cond / fmt::format("seed{}", seed) / stage / file;
}

// one line per seed, each its own colour, over a linear trial axis as in the paper
std::string seed_curves(const fs::path& root, const std::string& cond, const std::string& stage, int first_seed,
                        int seeds) {
  std::string plots;
  for (int s = first_seed; s < first_seed + seeds; ++s) {
    // a stage that never ran (its chain aborted before it) has no curve
    if (!fs::exists(stage_csv(root, cond, s, stage, "trials.csv"))) continue;
    plots += fmt::format("{}{} every ::1 using 1:3 with lines lw 1.2 lc rgb '{}' title 'seed {}'",
                         plots.empty() ? "" : ", ", gnuplot_quote(stage_csv(root, cond, s, stage, "trials.csv").string()),
                         kSeedColours[(s - first_seed) % kColours], s);
  }
  return plots;
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::string dirs = path != nullptr ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const auto colon = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = colon > start ? dirs.substr(start, colon - start) : ".";
    if (access((dir + "/" + program).c_str(), X_OK) == 0) return true;
    start = colon + 1;
  }
  return false;
}

}  // namespace

std::string gnuplot_quote(const std::string& text) {
  std::string out = "'";
  for (char ch : text) {
    if (ch == '\'') out += '\'';  // gnuplot reads '' inside '...' as one quote
    out += ch;
  }
  return out + "'";
}

std::vector<std::string> write_study_figures(const fs::path& root, const std::vector<Condition>& conds,
                                             int first_seed, int seeds) {
  const fs::path fig = root / "figures";
  std::error_code ec;
  fs::create_directories(fig, ec);
  if (ec) throw core::InputError(fmt::format("cannot create '{}': {}", fig.string(), ec.message()));
  std::vector<std::string> made;
  const auto script = [&](const std::string& name, const std::string& body, int height) {
    std::string gp = "set datafile separator ','\n";
    for (const char* term : {"pngcairo", "svg"}) {
      const std::string ext = std::string(term) == "pngcairo" ? "png" : "svg";
      // noenhanced: condition names hold underscores, which gnuplot would read as subscripts
      gp += fmt::format("set terminal {} size 1000,{} font 'sans,11' noenhanced\nset output {}\n{}\nunset output\n",
                        term, height, figure_output(fig, name, ext), body);
    }
    write_file_atomically(fig / (name + ".gp"), gp);
    made.push_back(name);
  };
  // hold times from 0 up to the longest one held: a short run is not squashed under 600 s
  const std::string axes = "set grid\nset xrange [1:*]\nset autoscale xfixmax\nset yrange [0:*]\nset ylabel 'hold time [s]'\n";
  for (const auto& c : conds) {
    if (std::find(c.stages.begin(), c.stages.end(), EnvKind::kVirtual) == c.stages.end()) continue;
    script("fig6_virtual_learning",
           "set title 'Learning in virtual space (Fig. 6): " + c.name + ", every seed'\nset xlabel 'trial'\n" + axes +
               "set key top left\nplot " + seed_curves(root, c.name, "virtual", first_seed, seeds),
           620);
    break;
  }
  // Fig. 8: one panel per condition, each with its own trial axis, since their lengths differ
  // by three orders of magnitude (thousands of trials on the real task alone, a few after
  // virtual space)
  std::string fig8 = fmt::format("set multiplot layout {},1 title 'Learning on the real task (Fig. 8): every seed'\n",
                                 conds.size());
  for (std::size_t i = 0; i < conds.size(); ++i) {
    const auto& c = conds[i];
    // the key beside each panel, not in it: after virtual space the curves rise at once, and a
    // key in the top left corner covered them
    fig8 += fmt::format("set title '{} (paper: {} trials)'\n{}set key outside right top vertical\n", c.name,
                        c.paper_trials, axes);
    if (i + 1 == conds.size()) fig8 += "set xlabel 'trial on the real task'\n";
    const auto curves = seed_curves(root, c.name, "real", first_seed, seeds);
    if (curves.empty()) {
      // every chain aborted before this stage: the panel says so (gnuplot refuses an empty plot)
      fig8 += "set label 1 'no run: every chain aborted before this stage' at graph 0.5,0.5 center\n"
              "set yrange [0:1]\nset xrange [1:2]\nplot 1/0 notitle\nunset label 1\nset yrange [0:*]\nset xrange [1:*]\n";
      continue;
    }
    fig8 += "plot " + curves + "\n";
  }
  fig8 += "unset multiplot";
  script("fig8_real_learning", fig8, 300 * static_cast<int>(conds.size()) + 40);
  const auto trace = [&](const std::string& name, const std::string& title, const fs::path& csv) {
    if (!fs::exists(csv)) return;  // the stage never ran: no figure of it
    const auto q = gnuplot_quote(csv.string());
    script(name,
           fmt::format("set multiplot layout 2,1 title '{}'\nset grid\nset xrange [0:*]\n"
                       "set ylabel 'hand position [mm]'\nplot {} every ::1 using 1:($3*1000) with lines lc rgb '#0072b2' title 'measured', "
                       "{} every ::1 using 1:($2*1000) with lines lc rgb '#999999' dt 2 title 'commanded'\n"
                       "set xlabel 'time [s]'\nset ylabel 'pendulum angle [deg]'\n"
                       "plot {} every ::1 using 1:4 with lines lc rgb '#d55e00' notitle\nunset multiplot",
                       title, q, q, q),
           620);
  };
  trace("fig7_virtual_trace", "First minute of the last trial in virtual space (Fig. 7)",
        stage_csv(root, "virtual_then_real", first_seed, "virtual", "trace.csv"));
  trace("fig9_real_trace", "First minute of the last trial on the real task after virtual space (Fig. 9)",
        stage_csv(root, "virtual_then_real", first_seed, "real", "trace.csv"));
  return made;
}

int run_program(const std::string& program, const std::vector<std::string>& args, const std::string& log_path) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;  // a Ctrl-C while a figure renders must not lose the child
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::string figure_output(const fs::path& fig_dir, const std::string& name, const std::string& ext) {
  return gnuplot_quote((fig_dir / (name + "." + ext + ".tmp")).string());
}

namespace {
// why `text`, a figure file in format `ext`, is not a whole one ("" when it is)
std::string torn_figure(const std::string& text, const std::string& ext) {
  if (text.empty()) return "it is empty";
  if (ext == "png") {
    static const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
    static const std::string kEnd("\0\0\0\0IEND\xae\x42\x60\x82", 12);
    if (text.compare(0, kSignature.size(), kSignature) != 0) return "it is not a PNG";
    if (text.size() < kSignature.size() + kEnd.size() || text.compare(text.size() - kEnd.size(), kEnd.size(), kEnd) != 0) {
      return fmt::format("it is a PNG cut off after {} bytes", text.size());
    }
    return "";
  }
  const auto last = text.find_last_not_of(" \t\r\n");
  if (last == std::string::npos || last < 5 || text.compare(last - 5, 6, "</svg>") != 0) {
    return fmt::format("it is an SVG cut off after {} bytes", text.size());
  }
  return "";
}
}  // namespace

FigureRender render_figures(const fs::path& root, const std::vector<std::string>& names) {
  FigureRender out;
  out.gnuplot = on_path("gnuplot");
  if (!out.gnuplot) return out;
  const auto dir = root / "figures";
  for (const auto& f : names) {
    const int rc = run_program("gnuplot", {(dir / (f + ".gp")).string()}, (dir / (f + ".log")).string());
    bool ok = rc == 0;
    if (!ok) out.problems.push_back(fmt::format("gnuplot failed on {} (exit status {}; see '{}')", f, rc,
                                                (dir / (f + ".log")).string()));
    // gnuplot exits 0 on a write that failed (a full disk): each file is checked itself
    for (const char* ext : {"png", "svg"}) {
      const fs::path final_path = dir / (f + "." + ext), tmp = final_path.string() + ".tmp";
      std::error_code ec;
      std::string why;
      if (!fs::is_regular_file(tmp, ec)) {
        why = "gnuplot did not write it";
      } else {
        std::ifstream in(tmp, std::ios::binary);
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        why = in.bad() ? "it cannot be read back" : torn_figure(text, ext);
      }
      if (why.empty() && rc == 0) {
        fs::rename(tmp, final_path, ec);
        if (!ec) continue;
        why = "cannot rename it into place: " + ec.message();
      }
      fs::remove(tmp, ec);
      if (rc == 0) out.problems.push_back(fmt::format("writing '{}' failed: {} (a full disk?)", final_path.string(), why));
      ok = false;
    }
    if (!ok) out.failed.push_back(f);
  }
  return out;
}

}  // namespace vrl::experiment
