#include "vrl/experiment/sweep.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <cstdint>
#include <limits>

#include "vrl/core/check.h"
#include "vrl/core/files.h"
#include "vrl/experiment/figures.h"
#include "vrl/experiment/provenance.h"

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

std::string safe_name(const std::string& s) {
  std::string out;
  for (char ch : s) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '.' || ch == '_' || ch == '+' || ch == '-' ||
                    ch == '=';
    out += ok ? ch : '_';
  }
  return out;
}

// a TOML value as the text --set reads back into the same value
std::string value_text(const toml::node& n, const std::string& where) {
  if (const auto* v = n.as_floating_point()) return fmt::format("{}", v->get());
  if (const auto* v = n.as_integer()) return fmt::format("{}", v->get());
  if (const auto* v = n.as_boolean()) return v->get() ? "true" : "false";
  if (const auto* v = n.as_string()) {
    // a TOML basic string, so that --set reads it as a string whatever it holds
    std::string q = "\"";
    for (char ch : v->get()) {
      if (ch == '"' || ch == '\\') {
        q += '\\';
        q += ch;
      } else if (static_cast<unsigned char>(ch) < 0x20) {
        q += fmt::format("\\u{:04x}", static_cast<int>(ch));
      } else {
        q += ch;
      }
    }
    return q + "\"";
  }
  throw core::InputError(fmt::format("{}: values must be numbers, booleans or strings", where));
}

bool is_number(const std::string& s, double* out) {
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) return false;
    *out = v;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string cell_value(const SweepCell& cell, const std::string& key) {
  for (auto it = cell.sets.rbegin(); it != cell.sets.rend(); ++it) {
    if (it->rfind(key + "=", 0) == 0) return it->substr(key.size() + 1);
  }
  return "";
}

// figures/sweep.gp: the last stage's median trials (range as error bars) against the first
// axis, one curve per combination of the other axes
std::vector<std::string> write_sweep_figure(const fs::path& root, const SweepSpec& spec,
                                            const std::vector<SweepCell>& cells,
                                            const nlohmann::json& table, const std::string& stage) {
  if (spec.axes.empty()) return {};
  const fs::path fig = root / "figures";
  std::error_code ec;
  fs::create_directories(fig, ec);
  if (ec) throw core::InputError(fmt::format("cannot create '{}': {}", fig.string(), ec.message()));
  const auto& x_axis = spec.axes.front();
  bool numeric = true, positive = true;
  double lo = 0, hi = 0;
  for (std::size_t i = 0; i < x_axis.values.size(); ++i) {
    double v = 0;
    if (!is_number(x_axis.values[i], &v)) numeric = false;
    positive = positive && v > 0;
    lo = i == 0 ? v : std::min(lo, v);
    hi = i == 0 ? v : std::max(hi, v);
  }
  // one data block per curve: x, median, min, max
  std::map<std::string, std::string> blocks;
  std::vector<std::string> order;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& cell = cells[i];
    const auto& jc = table["cells"][i];
    if (!jc.contains("grid") || !jc["grid"].get<bool>()) continue;
    std::string curve;
    for (std::size_t a = 1; a < spec.axes.size(); ++a) {
      curve += fmt::format("{}{}={}", curve.empty() ? "" : ", ", spec.axes[a].key,
                           cell_value(cell, spec.axes[a].key));
    }
    if (!blocks.count(curve)) order.push_back(curve);
    const auto& st = jc["stages"].back();
    if (st["median"].is_null()) continue;
    const std::string xv = cell_value(cell, x_axis.key);
    const auto pos =
        std::find(x_axis.values.begin(), x_axis.values.end(), xv) - x_axis.values.begin();
    blocks[curve] += fmt::format("{},{},{},{},{}\n", numeric ? xv : std::to_string(pos),
                                 st["median"].get<double>(), st["min"].get<double>(),
                                 st["max"].get<double>(), xv);
  }
  std::string dat;
  for (const auto& c : order) dat += blocks[c] + "\n\n";
  write_file_atomically(fig / "sweep.csv", dat);
  std::string body = fmt::format(
      "set datafile separator ','\nset grid\nset key top right\nset xlabel '{}'\n"
      "set ylabel 'trials in {} (median, range over seeds)'\nset yrange [0:*]\n",
      x_axis.key, stage);
  if (numeric && positive && hi >= 10 * lo) body += "set logscale x\n";
  if (!numeric) body += fmt::format("set xrange [-0.5:{}.5]\n", x_axis.values.size() - 1);
  std::string plots;
  for (std::size_t i = 0; i < order.size(); ++i) {
    plots += fmt::format("{}{} index {} using 1:2:3:4{} with yerrorlines lw 1.5 title '{}'",
                         plots.empty() ? "" : ", ", gnuplot_quote((fig / "sweep.csv").string()), i,
                         numeric ? "" : ":xtic(5)", order[i].empty() ? "median" : order[i]);
  }
  std::string gp;
  for (const char* term : {"pngcairo", "svg"}) {
    const std::string ext = std::string(term) == "pngcairo" ? "png" : "svg";
    gp += fmt::format(
        "set terminal {} size 900,560 font 'sans,11' noenhanced\nset output {}\n{}plot {}\nunset "
        "output\n",
        term, figure_output(fig, "sweep", ext), body, plots);
  }
  write_file_atomically(fig / "sweep.gp", gp);
  return {"sweep"};
}

}  // namespace

void add_sweep_set(SweepSpec& spec, const std::string& argument) {
  const auto eq = argument.find('=');
  if (eq == std::string::npos || eq == 0)
    throw core::InputError(fmt::format("--set '{}': expected key=value", argument));
  const std::string key = argument.substr(0, eq), text = argument.substr(eq + 1);
  // a quoted string or an array is one value, commas and all
  std::vector<std::string> values;
  if (!text.empty() && (text[0] == '"' || text[0] == '\'' || text[0] == '[')) {
    values.push_back(text);
  } else {
    std::size_t start = 0;
    while (true) {
      const auto comma = text.find(',', start);
      values.push_back(
          text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  for (const auto& v : values) {
    if (v.empty()) throw core::InputError(fmt::format("--set '{}': an empty value", argument));
  }
  if (values.size() == 1) {
    spec.sets.push_back(argument);
    return;
  }
  for (const auto& a : spec.axes) {
    if (a.key == key)
      throw core::InputError(fmt::format("--set '{}': {} is swept twice", argument, key));
  }
  spec.axes.push_back({key, values});
}

void read_sweep_file(const std::string& path, SweepSpec& spec) {
  toml::table t;
  try {
    // read whole first: a FIFO, a device or a folder is refused, not read as an empty grid
    t = toml::parse(core::read_input_file(path, "sweep file"), path);
  } catch (const toml::parse_error& e) {
    throw core::InputError(
        fmt::format("sweep file '{}': {} (line {})", path, e.description(), e.source().begin.line));
  }
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (key != "set" && key != "grid" && key != "cell") {
      throw core::InputError(fmt::format(
          "sweep file '{}': unknown key '{}' (expected set, [grid], [[cell]])", path, key));
    }
  }
  const auto strings = [&](const toml::node* n, const std::string& where) {
    std::vector<std::string> out;
    if (n == nullptr) return out;
    const auto* arr = n->as_array();
    if (arr == nullptr)
      throw core::InputError(
          fmt::format("sweep file '{}': {} must be an array of \"key=value\"", path, where));
    for (const auto& e : *arr) {
      const auto* s = e.as_string();
      if (s == nullptr || s->get().find('=') == std::string::npos) {
        throw core::InputError(
            fmt::format("sweep file '{}': {} must hold \"key=value\" strings", path, where));
      }
      out.push_back(s->get());
    }
    return out;
  };
  for (auto& s : strings(t.get("set"), "set")) spec.sets.push_back(s);
  if (const auto* g = t.get("grid")) {
    const auto* grid = g->as_table();
    if (grid == nullptr)
      throw core::InputError(fmt::format("sweep file '{}': grid must be a table", path));
    // toml++ keeps a table's keys sorted; the file's order is the keys' source positions
    std::vector<std::pair<std::size_t, std::string>> keys;
    for (const auto& [k, v] : *grid)
      keys.emplace_back(
          static_cast<std::size_t>(k.source().begin.line) * 100000 + k.source().begin.column,
          std::string(k.str()));
    std::sort(keys.begin(), keys.end());
    for (const auto& [pos, key] : keys) {
      const auto* arr = grid->get(key)->as_array();
      const std::string where = fmt::format("grid.\"{}\"", key);
      if (arr == nullptr || arr->empty())
        throw core::InputError(
            fmt::format("sweep file '{}': {} must be a non-empty array", path, where));
      SweepAxis axis{key, {}};
      for (const auto& e : *arr)
        axis.values.push_back(value_text(e, fmt::format("sweep file '{}': {}", path, where)));
      for (const auto& a : spec.axes) {
        if (a.key == key)
          throw core::InputError(fmt::format("sweep file '{}': {} is swept twice", path, key));
      }
      spec.axes.push_back(std::move(axis));
    }
  }
  if (const auto* c = t.get("cell")) {
    const auto* arr = c->as_array();
    if (arr == nullptr)
      throw core::InputError(fmt::format("sweep file '{}': cell must be [[cell]] tables", path));
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const auto* ct = (*arr)[i].as_table();
      if (ct == nullptr)
        throw core::InputError(fmt::format("sweep file '{}': cell must be [[cell]] tables", path));
      const auto* name = ct->get_as<std::string>("name");
      if (name == nullptr || name->get().empty()) {
        throw core::InputError(fmt::format("sweep file '{}': cell {} has no name", path, i + 1));
      }
      if (safe_name(name->get()) != name->get() || name->get() == "." || name->get() == "..") {
        throw core::InputError(fmt::format(
            "sweep file '{}': cell name '{}' may hold only letters, digits and ._+-=", path,
            name->get()));
      }
      spec.cells.push_back(
          {name->get(), strings(ct->get("set"), fmt::format("cell '{}' set", name->get()))});
    }
  }
}

namespace {
// the key of "key=value", without the spaces around it
std::string key_of(const std::string& kv) {
  std::string k = kv.substr(0, kv.find('='));
  const auto b = k.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return k.substr(b, k.find_last_not_of(" \t") - b + 1);
}
}  // namespace

std::uint64_t sweep_size(const SweepSpec& spec) {
  std::uint64_t n = spec.axes.empty() ? 0 : 1;
  for (const auto& a : spec.axes) {
    const std::uint64_t k = a.values.size();
    n = (k != 0 && n > std::numeric_limits<std::uint64_t>::max() / k) ? std::numeric_limits<std::uint64_t>::max()
                                                                      : n * k;
  }
  const std::uint64_t named = spec.cells.size();
  n = n > std::numeric_limits<std::uint64_t>::max() - named ? std::numeric_limits<std::uint64_t>::max() : n + named;
  return n == 0 ? 1 : n;
}

void check_sweep_size(const SweepSpec& spec, std::uint64_t max_cells) {
  const auto n = sweep_size(spec);
  if (n > kMaxSweepCells) {
    throw core::InputError(fmt::format("sweep: the grid has {} cells, more than one sweep runs ({}); split it",
                                       n == std::numeric_limits<std::uint64_t>::max() ? std::string("over 1.8e19")
                                                                                      : std::to_string(n),
                                       kMaxSweepCells));
  }
  if (max_cells > 0 && n > max_cells) {
    throw core::InputError(fmt::format("sweep: the grid has {} cells, more than --max-cells {}: pass --yes to run "
                                       "them all, or --max-cells {}",
                                       n, max_cells, n));
  }
}

std::vector<SweepCell> sweep_cells(const SweepSpec& spec) {
  check_sweep_size(spec, 0);
  // the seed is the runner's (--seeds, --first-seed): a cell's own run.seed would be replaced
  // by it, and the cell mislabelled
  const auto refuse_seed = [](const std::string& key, const std::string& where) {
    if (key == "run.seed") {
      throw core::InputError(fmt::format("sweep: {} sets run.seed, which every cell runs over: seeds are "
                                         "--seeds and --first-seed", where));
    }
  };
  for (const auto& a : spec.axes) refuse_seed(key_of(a.key + "="), "the grid");
  for (const auto& s : spec.sets) refuse_seed(key_of(s), fmt::format("the setting '{}'", s));
  for (const auto& c : spec.cells) {
    for (const auto& s : c.sets) refuse_seed(key_of(s), fmt::format("cell '{}'", c.name));
  }
  // a swept key set for every cell too would be one value or the other, silently
  for (const auto& a : spec.axes) {
    for (const auto& s : spec.sets) {
      if (key_of(s) == key_of(a.key + "=")) {
        throw core::InputError(fmt::format("sweep: {} is swept and also set for every cell ('{}'): keep one of "
                                           "them (--max-trials sets run.max_trials)",
                                           key_of(s), s));
      }
    }
  }
  std::vector<SweepCell> cells;
  if (!spec.axes.empty()) {
    std::vector<std::size_t> idx(spec.axes.size(), 0);
    while (true) {
      SweepCell cell;
      for (std::size_t a = 0; a < spec.axes.size(); ++a) {
        const std::string kv = spec.axes[a].key + "=" + spec.axes[a].values[idx[a]];
        cell.sets.push_back(kv);
        cell.name += fmt::format("{}{}", cell.name.empty() ? "" : "_", safe_name(kv));
      }
      cells.push_back(std::move(cell));
      // the last axis fastest, as an odometer turns
      bool carry = true;
      for (std::size_t a = spec.axes.size(); carry && a > 0;) {
        --a;
        if (++idx[a] < spec.axes[a].values.size()) {
          carry = false;
        } else {
          idx[a] = 0;
        }
      }
      if (carry) break;
    }
  }
  for (const auto& c : spec.cells) cells.push_back(c);
  if (cells.empty()) cells.push_back({"base", {}});
  std::set<std::string> seen;
  for (const auto& c : cells) {
    if (!seen.insert(c.name).second)
      throw core::InputError(fmt::format("sweep: two cells are named '{}'", c.name));
  }
  return cells;
}

std::vector<EnvKind> parse_chain(const std::string& text) {
  std::vector<EnvKind> out;
  std::stringstream ss(text);
  std::string s;
  while (std::getline(ss, s, ',')) {
    const auto stage = find_env_kind(s);
    if (!stage)
      throw core::InputError(fmt::format("sweep: stage '{}' is not one of sim, virtual, real", s));
    out.push_back(*stage);
  }
  return out;
}

nlohmann::json run_sweep(const SweepSpec& spec, const SweepOptions& opt) {
  if (opt.seeds < 1)
    throw core::InputError(fmt::format("sweep: --seeds must be >= 1 (got {})", opt.seeds));
  if (opt.first_seed < 0 || opt.first_seed > std::numeric_limits<int>::max() - opt.seeds) {
    throw core::InputError(fmt::format("sweep: --first-seed must be in [0, {}] (got {})",
                                       std::numeric_limits<int>::max() - opt.seeds,
                                       opt.first_seed));
  }
  if (opt.stages.empty()) throw core::InputError("sweep: the chain has no stage");
  if (opt.resume && opt.force)
    throw core::InputError("sweep: --resume and --force exclude each other");
  check_sweep_size(spec, opt.max_cells);
  const auto cells = sweep_cells(spec);
  // every cell's settings are read and checked before anything runs or is written
  std::vector<Config> configs;
  for (const auto& cell : cells) {
    std::vector<std::string> sets = spec.sets;
    sets.insert(sets.end(), cell.sets.begin(), cell.sets.end());
    try {
      configs.push_back(load_config(opt.config_path, sets));
    } catch (const core::InputError& e) {
      throw core::InputError(fmt::format("sweep: cell '{}': {}", cell.name, e.what()));
    }
  }
  const Config base = load_config(opt.config_path, spec.sets);
  const fs::path root = opt.out_dir;
  std::vector<std::string> names;
  for (const auto& c : cells) names.push_back(c.name);
  const auto ours = [&names](const fs::path& rel, bool is_folder) {
    std::vector<std::string> p;
    for (const auto& part : rel) p.push_back(part.string());
    std::string b = p.back();
    if (!is_folder && b.ends_with(".tmp")) b.resize(b.size() - 4);
    if (p.size() == 1) {
      if (is_folder) return b == "runs" || b == "figures" || b == "slurm";
      return b == "config.toml" || b == "sweep.json" || b == "sweep.csv" || b == "sweep.md" ||
             b == "index.md";
    }
    if (p[0] == "figures") return p.size() == 2 && !is_folder && b.starts_with("sweep.");
    return is_runner_file(rel, is_folder, names);
  };
  // held for the whole sweep, --resume too: a second sweep into the folder is refused meanwhile
  const auto out_lock = opt.resume ? hold_out_dir(root)
                                   : claim_out_dir(root, opt.force, ours,
                                                   "pass --resume to continue the sweep in it (its finished "
                                                   "runs are reused), or --force to replace it");
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec)
    throw core::InputError(
        fmt::format("output folder '{}': cannot create it: {}", root.string(), ec.message()));
  write_file_atomically(root / "config.toml", to_toml(base));

  std::vector<Chain> chains;
  for (int seed = opt.first_seed; seed < opt.first_seed + opt.seeds; ++seed) {
    for (std::size_t i = 0; i < cells.size(); ++i)
      chains.push_back({cells[i].name, configs[i], opt.stages, seed});
  }
  RunnerOptions ro = opt.runner;
  ro.out_dir = root.string();
  ro.resume = opt.resume;
  const auto t0 = std::chrono::steady_clock::now();
  RunnerResult ran;
  try {
    ran = run_chains(chains, ro);
  } catch (const core::InputError& e) {
    throw core::InputError(std::string("sweep: ") + e.what());
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // the table: per cell and stage, the seeds' trials
  std::map<std::pair<std::string, EnvKind>, std::vector<const StageResult*>> by;
  for (const auto& r : ran.results) by[{r.condition, r.stage}].push_back(&r);
  nlohmann::json jcells = nlohmann::json::array();
  std::string csv = "cell";
  for (const auto& a : spec.axes) csv += "," + a.key;
  csv += ",seed,stage,trials,reached\n";
  std::string md = "| cell | stage | trials per seed | median | range |\n|---|---|---|---|---|\n";
  const std::size_t n_grid = cells.size() - spec.cells.size();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& cell = cells[i];
    nlohmann::json settings = nlohmann::json::object();
    for (const auto& kv : cell.sets)
      settings[kv.substr(0, kv.find('='))] = kv.substr(kv.find('=') + 1);
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& stage : opt.stages) {
      std::vector<double> t;
      nlohmann::json per = nlohmann::json::array(), reached = nlohmann::json::array();
      std::string per_text;
      for (const auto* r : by[{cell.name, stage}]) {
        t.push_back(r->summary.trials);
        per.push_back(r->summary.trials);
        reached.push_back(r->summary.reached);
        per_text += fmt::format("{}{}{}", per_text.empty() ? "" : ", ", r->summary.trials,
                                r->summary.reached ? "" : " (cap)");
        csv += cell.name;
        for (const auto& a : spec.axes) csv += fmt::format(",{}", cell_value(cell, a.key));
        csv += fmt::format(",{},{},{},{}\n", r->seed, to_string(stage), r->summary.trials,
                           r->summary.reached ? 1 : 0);
      }
      const auto n_reached = std::count_if(reached.begin(), reached.end(),
                                           [](const nlohmann::json& b) { return b.get<bool>(); });
      nlohmann::json st = {
          {"stage", std::string(to_string(stage))},
          {"trials", per},
          {"reached", reached},
          {"n_reached", n_reached},
          {"median", t.empty() ? nlohmann::json(nullptr) : nlohmann::json(median(t))},
          {"min", t.empty() ? nlohmann::json(nullptr)
                            : nlohmann::json(*std::min_element(t.begin(), t.end()))},
          {"max", t.empty() ? nlohmann::json(nullptr)
                            : nlohmann::json(*std::max_element(t.begin(), t.end()))}};
      md += fmt::format("| {} | {} | {} | {} | {}–{} |\n", cell.name, to_string(stage), per_text,
                        count_text(st["median"]), count_text(st["min"]), count_text(st["max"]));
      stages.push_back(std::move(st));
    }
    jcells.push_back({{"name", cell.name},
                      {"set", cell.sets},
                      {"settings", settings},
                      {"grid", i < n_grid},
                      {"stages", std::move(stages)}});
  }
  nlohmann::json axes = nlohmann::json::array();
  for (const auto& a : spec.axes) axes.push_back({{"key", a.key}, {"values", a.values}});
  nlohmann::json table = {
      {"format", "vrl-sweep/1"},
      {"cells", jcells},
      {"axes", axes},
      {"set", spec.sets},
      {"chain", stage_names(opt.stages)},
      {"seeds", opt.seeds},
      {"first_seed", opt.first_seed},
      {"trial_cap", base.run.max_trials},
      {"stop_rule", fmt::format("{} consecutive successes of {} steps", base.run.successes_to_stop,
                                base.run.success_steps)},
      {"note", "a run that did not meet the stop rule counts at its trial count (the cap)"},
      {"engine", ran.engine},
      {"provenance", provenance_json(opt.runner.command_line)},
      {"time", {{"wall_s", wall_s}, {"workers", ran.workers}}}};
  write_file_atomically(root / "sweep.json", table.dump(2) + "\n");
  write_file_atomically(root / "sweep.csv", csv);
  write_file_atomically(root / "sweep.md", md);
  const auto figs =
      write_sweep_figure(root, spec, cells, table, std::string(to_string(opt.stages.back())));
  const auto rendered = render_figures(root, figs);

  std::string chain_text;
  for (const auto& s : opt.stages)
    chain_text += fmt::format("{}{}", chain_text.empty() ? "" : " -> ", to_string(s));
  std::string page = "# vrl sweep\n\n";
  page += fmt::format(
      "{} cells x {} seeds ({}–{}), chain {}; stop rule: {}; trial cap {} per stage. This run took "
      "{:.0f} s "
      "on {} {}.\n\n",
      cells.size(), opt.seeds, opt.first_seed, opt.first_seed + opt.seeds - 1, chain_text,
      table["stop_rule"].get<std::string>(), base.run.max_trials, wall_s, ran.workers,
      ran.engine == "slurm" ? "Slurm tasks" : "worker threads");
  page += md + "\n";
  if (!figs.empty()) {
    page += rendered.gnuplot
                ? "![sweep](figures/sweep.png)\n\n"
                : "gnuplot is not installed: the figure's script is figures/sweep.gp.\n\n";
  }
  page += provenance_markdown(table["provenance"], base);
  write_file_atomically(root / "index.md", page);
  if (!rendered.failed.empty()) {
    throw core::InputError(fmt::format("sweep: the figure failed: {}; the table is in {}",
                                       fmt::join(rendered.problems, "; "), root.string()));
  }
  return table;
}

}  // namespace vrl::experiment
