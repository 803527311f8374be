#include "vrl/viewer/replay.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "vrl/core/check.h"
#include "vrl/viewer/http_server.h"

namespace vrl::viewer {
namespace fs = std::filesystem;
namespace {

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw core::InputError(fmt::format("cannot read '{}'", p.string()));
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// a CSV with a known header, numbers only; calls row(fields) for each line after it
template <class F>
void read_csv(const fs::path& p, const std::string& header, std::size_t min_fields, F&& row) {
  std::ifstream f(p);
  if (!f) throw core::InputError(fmt::format("cannot read '{}'", p.string()));
  std::string line;
  if (!std::getline(f, line) || line.rfind(header, 0) != 0) {
    throw core::InputError(fmt::format("'{}': not a vrl file (expected the header '{}')", p.string(), header));
  }
  std::vector<double> v;
  int n = 1;
  while (std::getline(f, line)) {
    ++n;
    if (line.empty()) continue;
    v.clear();
    const char* b = line.data();
    const char* e = b + line.size();
    // the leading columns are numbers; later ones (text such as trials.csv's end) are skipped
    while (v.size() < min_fields) {
      const char* comma = std::find(b, e, ',');
      double x = 0.0;
      const auto r = std::from_chars(b, comma, x);
      if (r.ec != std::errc() || r.ptr != comma) {
        throw core::InputError(fmt::format("'{}' line {}: '{}' is not a number", p.string(), n, std::string(b, comma)));
      }
      v.push_back(x);
      if (comma == e) break;
      b = comma + 1;
    }
    if (v.size() < min_fields) {
      throw core::InputError(fmt::format("'{}' line {}: {} fields, expected {}", p.string(), n, v.size(), min_fields));
    }
    row(v);
  }
}

std::vector<ReplaySample>& motion_of(RunFolder& r, int trial) { return r.motion[trial]; }

void append_motion_json(std::string& out, const std::vector<ReplaySample>& m) {
  out += '[';
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (i) out += ',';
    fmt::format_to(std::back_inserter(out), "[{:.3f},{:.5f},{:.5f},{:.4f}]", m[i].t_s, m[i].x_command_m,
                   m[i].x_measured_m, m[i].theta_deg);
  }
  out += ']';
}

}  // namespace

RunFolder load_run(const std::string& dir) {
  const fs::path d(dir);
  if (!fs::is_directory(d)) throw core::InputError(fmt::format("run folder '{}': no such folder", dir));
  if (!fs::is_regular_file(d / "trials.csv")) {
    throw core::InputError(fmt::format("'{}' is not a vrl run folder: it has no trials.csv", dir));
  }
  RunFolder r;
  r.dir = dir;
  read_csv(d / "trials.csv", "trial,steps,hold_s", 6, [&](const std::vector<double>& v) {
    ReplayTrial t;
    t.trial = static_cast<int>(v[0]);
    t.steps = static_cast<int>(v[1]);
    t.hold_s = v[2];
    t.units_critic = static_cast<int>(v[3]);
    t.units_actor = static_cast<int>(v[4]);
    t.success = v[5] != 0.0;
    r.trials.push_back(t);
  });
  if (fs::is_regular_file(d / "replay_trials.csv")) {
    std::map<int, std::size_t> index;
    for (std::size_t i = 0; i < r.trials.size(); ++i) index[r.trials[i].trial] = i;
    read_csv(d / "replay_trials.csv", "trial,decisions,mean_sigma", 5, [&](const std::vector<double>& v) {
      const auto it = index.find(static_cast<int>(v[0]));
      if (it == index.end()) return;
      auto& t = r.trials[it->second];
      t.has_stats = true;
      t.mean_sigma = v[2];
      t.mean_abs_td = v[3];
      t.mean_value = v[4];
    });
  }
  if (fs::is_regular_file(d / "replay.csv")) {
    read_csv(d / "replay.csv", "trial,t_s,x_command_m", 5, [&](const std::vector<double>& v) {
      motion_of(r, static_cast<int>(v[0])).push_back({v[1], v[2], v[3], v[4]});
    });
  }
  // trace.csv is the last trial's first minute: longer than any recording of it
  if (fs::is_regular_file(d / "trace.csv") && !r.trials.empty()) {
    std::vector<ReplaySample> trace;
    read_csv(d / "trace.csv", "t_s,x_command_m", 4, [&](const std::vector<double>& v) {
      trace.push_back({v[0], v[1], v[2], v[3]});
    });
    if (!trace.empty()) r.motion[r.trials.back().trial] = std::move(trace);
  }
  if (fs::is_regular_file(d / "summary.json")) {
    try {
      r.summary = nlohmann::json::parse(slurp(d / "summary.json"));
    } catch (const nlohmann::json::exception& e) {
      throw core::InputError(fmt::format("'{}': malformed JSON: {}", (d / "summary.json").string(), e.what()));
    }
  }
  if (fs::is_regular_file(d / "config.toml")) r.config_toml = slurp(d / "config.toml");
  return r;
}

struct ReplayView::Impl {
  Impl(RunFolder r, ViewOptions o)
      : run(std::move(r)), opt(std::move(o)), server(detail::locate_web_dir(), detail::HttpLimits{}) {}
  RunFolder run;
  ViewOptions opt;
  detail::HttpServer server;
  std::string run_json;

  void build() {
    nlohmann::json info = {{"mode", "replay"},
                           {"title", opt.title},
                           {"dir", run.dir},
                           {"summary", run.summary},
                           {"config", run.config_toml}};
    std::string& o = run_json;
    o = info.dump();
    o.pop_back();
    o += ",\"scene\":" + detail::scene_json(opt.scene);
    o += ",\"trials\":[";
    for (std::size_t i = 0; i < run.trials.size(); ++i) {
      const auto& t = run.trials[i];
      if (i) o += ',';
      fmt::format_to(std::back_inserter(o), "[{},{},{:.2f},{},{},{}", t.trial, t.steps, t.hold_s, t.units_critic,
                     t.units_actor, t.success ? 1 : 0);
      if (t.has_stats) {
        fmt::format_to(std::back_inserter(o), ",{:.5g},{:.5g},{:.5g}]", t.mean_sigma, t.mean_abs_td, t.mean_value);
      } else {
        o += ",null,null,null]";
      }
    }
    o += "],\"recorded\":[";
    bool first = true;
    for (const auto& [trial, m] : run.motion) {
      if (!first) o += ',';
      first = false;
      fmt::format_to(std::back_inserter(o), "{}", trial);
    }
    o += "]}";
  }

  void add_routes() {
    auto& r = server.routes();
    r.Get("/api/info", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(run_json, "application/json");
    });
    r.Get(R"(/api/motion/(\d+))", [this](const httplib::Request& req, httplib::Response& res) {
      int trial = 0;
      const std::string s = req.matches[1];
      std::from_chars(s.data(), s.data() + s.size(), trial);
      const auto it = run.motion.find(trial);
      if (it == run.motion.end()) {
        res.status = 404;
        res.set_content(fmt::format("trial {} was not recorded\n", trial), "text/plain");
        return;
      }
      std::string out = fmt::format("{{\"trial\":{},\"samples\":", trial);
      append_motion_json(out, it->second);
      out += '}';
      res.set_content(out, "application/json");
    });
  }
};

ReplayView::ReplayView(RunFolder run, ViewOptions options)
    : impl_(std::make_unique<Impl>(std::move(run), std::move(options))) {
  impl_->build();
  impl_->add_routes();
  impl_->server.start(impl_->opt.host, impl_->opt.port);
}

ReplayView::~ReplayView() { impl_->server.stop(); }

std::string ReplayView::url() const { return impl_->server.url(); }
int ReplayView::port() const { return impl_->server.port(); }

}  // namespace vrl::viewer
