#include "vrl/viewer/live_view.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <iterator>
#include <mutex>
#include <thread>
#include <vector>

#include "vrl/viewer/http_server.h"
#include "vrl/viewer/observers.h"
#include "vrl/viewer/seqlock.h"

namespace vrl::viewer {
namespace {

using Clock = std::chrono::steady_clock;

struct SampleRec {
  std::int64_t trial;
  double t_s, x_command_m, x_measured_m, theta_rad;
};
struct DecisionRec {
  std::int64_t trial;
  double t_s, sigma, td_error, value;
};
struct TrialRow {
  std::int64_t trial, steps;
  double hold_s;
  std::int64_t units_critic, units_actor, success;
  double mean_sigma, mean_abs_td, mean_value;
};
struct Progress {
  std::int64_t trials, first_success, reached, units, steps;
  double best_hold_s;
};

// non-finite numbers become null, so every frame is valid JSON
void num(std::string& out, double v, int digits) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  fmt::format_to(std::back_inserter(out), "{:.{}g}", v, digits);
}

void append_rows(std::string& out, const std::vector<TrialRow>& rows) {
  out += '[';
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    if (i) out += ',';
    fmt::format_to(std::back_inserter(out), "[{},{},", r.trial, r.steps);
    num(out, r.hold_s, 6);
    fmt::format_to(std::back_inserter(out), ",{},{},{},", r.units_critic, r.units_actor, r.success);
    num(out, r.mean_sigma, 4);
    out += ',';
    num(out, r.mean_abs_td, 4);
    out += ',';
    num(out, r.mean_value, 4);
    out += ']';
  }
  out += ']';
}

// one panel: written by the learner's thread only, read by the sampler and the clients
class Panel final : public experiment::RunObserver, public envs::ControlObserver {
 public:
  Panel(std::string panel_name, std::size_t max_trials)
      : name(std::move(panel_name)), samples(1024), decisions(256), log(max_trials) {}

  void on_control_step(const envs::ControlSample& s) override {
    samples.push({trial_, s.t_s, s.x_command_m, s.x_measured_m, s.theta_rad});
    last_t_ = s.t_s;
  }

  void on_decision(int trial, const envs::Observation& /*obs*/, const learning::Decision& d) override {
    if (trial != trial_) {
      trial_ = trial;
      last_t_ = 0.0;
      means_.reset();
    }
    means_.add(d);
    decisions.push({trial, last_t_, d.sigma, d.td_error, d.value});
  }

  void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) override {
    // trial numbers starting again mean a new run in this panel
    if (r.trial <= last_logged_) log.reset();
    last_logged_ = r.trial;
    log.append({r.trial, r.steps, r.hold_s, r.units_critic, r.units_actor, r.success ? 1 : 0,
                means_.sigma(), means_.abs_td_error(), means_.value()});
    progress.write({s.trials, s.first_success, s.reached ? 1 : 0, s.units_critic, s.steps, s.best_hold_s});
  }

  const std::string name;
  Ring<SampleRec> samples;
  Ring<DecisionRec> decisions;
  AppendLog<TrialRow> log;
  SeqSlot<Progress> progress;
  std::atomic<bool> done{false};
  std::string note;  // written once before done is set, read only after done is seen

  // the sampler's place in the buffers (sampler thread only)
  std::uint64_t next_sample = 0, next_decision = 0, progress_version = 0;
  std::uint64_t trials_next = 0, trials_gen = ~0ULL;
  bool done_sent = false;

 private:
  // learner thread only
  std::int64_t trial_ = 0;
  double last_t_ = 0.0;
  DecisionMeans means_;
  std::int64_t last_logged_ = 0;
};

// new trial rows for one panel, shared by every client that is up to date
struct TrialChunk {
  const Panel* panel = nullptr;
  std::uint64_t gen = 0, from = 0, to = 0;
  std::string event;  // empty when there is nothing new
};

struct Frame {
  std::uint64_t seq = 0;
  bool ends = false;  // the first frame in which every panel had ended
  std::string event;
  std::vector<TrialChunk> chunks;  // one per panel, in panel order
};

struct ClientState {
  std::uint64_t last_seq = 0;
  bool sent_end = false;  // has written a frame in which every panel had ended
  struct PanelPos {
    std::uint64_t gen = ~0ULL, next = 0;
  };
  std::vector<PanelPos> pos;
};

// a frame carries the newest second of control steps at most (a 50x sped-up run at 50 Hz)
// and the newest few decisions (the page shows the latest): small frames for many clients
constexpr std::size_t kSamplesPerFrame = 50;
constexpr std::size_t kDecisionsPerFrame = 4;
constexpr std::size_t kRowsPerEvent = 2000;

std::string trials_event(std::size_t index, const Panel& p, std::uint64_t gen, std::uint64_t from,
                         const std::vector<TrialRow>& rows) {
  std::string e = "event: trials\ndata: ";
  fmt::format_to(std::back_inserter(e), "{{\"panel\":{},\"name\":\"{}\",\"gen\":{},\"from\":{},\"rows\":", index,
                 detail::json_escape(p.name), gen, from);
  append_rows(e, rows);
  e += "}\n\n";
  return e;
}

}  // namespace

Scene scene_of(const experiment::Config& c) {
  return {c.task.failure.x_max_m, c.task.failure.theta_max_deg, c.task.pendulum.length_m};
}

struct LiveView::Impl {
  explicit Impl(ViewOptions o)
      : opt(std::move(o)), server(detail::locate_web_dir(), detail::HttpLimits{.workers = opt.max_clients + 16}) {}

  ViewOptions opt;
  detail::HttpServer server;

  std::mutex panels_mu;
  std::deque<std::unique_ptr<Panel>> panels;
  std::atomic<std::size_t> panel_count{0};

  std::mutex frame_mu;
  std::condition_variable frame_cv;
  std::shared_ptr<const Frame> latest;
  bool stopping = false;

  std::atomic<int> clients{0};
  // the first frame in which every panel had ended, and the clients that have written it
  std::atomic<std::uint64_t> end_seq{0};
  std::atomic<int> clients_ended{0};
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<bool> sampler_stop{false};
  std::thread sampler;

  Panel& panel(const std::string& name, int max_trials) {
    std::lock_guard lk(panels_mu);
    for (auto& p : panels) {
      if (p->name == name) return *p;
    }
    const auto cap = static_cast<std::size_t>(max_trials > 0 ? max_trials : 100000);
    panels.push_back(std::make_unique<Panel>(name, cap));
    panel_count.store(panels.size());
    return *panels.back();
  }

  // one frame from every panel's newest values; null when nothing changed
  std::shared_ptr<Frame> sample(std::uint64_t seq) {
    std::vector<Panel*> ps;
    {
      std::lock_guard lk(panels_mu);
      for (auto& p : panels) ps.push_back(p.get());
    }
    auto f = std::make_shared<Frame>();
    f->seq = seq;
    bool changed = false;
    std::string& e = f->event;
    e = "event: frame\ndata: ";
    fmt::format_to(std::back_inserter(e), "{{\"seq\":{},\"panels\":[", seq);
    std::vector<SampleRec> samples;
    std::vector<DecisionRec> decisions;
    std::vector<TrialRow> rows;
    bool all_done = !ps.empty();
    for (std::size_t i = 0; i < ps.size(); ++i) {
      Panel& p = *ps[i];
      // done before the buffers: finish() comes after the stage's last trial, so a frame that
      // says done carries that trial's progress, samples and row (read the other way round, a
      // frame could say "finished" beside the trial count before the last)
      const bool done = p.done.load(std::memory_order_acquire);
      samples.clear();
      decisions.clear();
      std::uint64_t skipped = 0;
      const auto s_before = p.next_sample, d_before = p.next_decision;
      p.next_sample = p.samples.read_since(p.next_sample, kSamplesPerFrame, samples, &skipped);
      p.next_decision = p.decisions.read_since(p.next_decision, kDecisionsPerFrame, decisions);
      Progress pr{};
      // a slot never written reads as zeros: a panel whose run has not started has no progress
      const bool have_progress = p.progress.version() != 0 && p.progress.read(pr);
      const auto version = p.progress.version();
      all_done = all_done && done;
      changed = changed || p.next_sample != s_before || p.next_decision != d_before ||
                version != p.progress_version || (done && !p.done_sent);
      // a read that lost its race to the writer is tried again next frame
      if (have_progress || version == 0) p.progress_version = version;
      p.done_sent = done;

      if (i) e += ',';
      fmt::format_to(std::back_inserter(e), "{{\"name\":\"{}\",\"done\":{},\"skipped\":{},", detail::json_escape(p.name),
                     done, skipped);
      if (done && !p.note.empty()) fmt::format_to(std::back_inserter(e), "\"note\":\"{}\",", detail::json_escape(p.note));
      if (have_progress) {
        fmt::format_to(std::back_inserter(e),
                       "\"progress\":{{\"trials\":{},\"first_success\":{},\"reached\":{},\"units\":{},\"steps\":{},\"best_hold_s\":",
                       pr.trials, pr.first_success, pr.reached != 0, pr.units, pr.steps);
        num(e, pr.best_hold_s, 6);
        e += "},";
      }
      e += "\"samples\":[";
      for (std::size_t k = 0; k < samples.size(); ++k) {
        const auto& s = samples[k];
        if (k) e += ',';
        fmt::format_to(std::back_inserter(e), "[{},", s.trial);
        num(e, s.t_s, 6);
        e += ',';
        num(e, s.x_command_m, 5);
        e += ',';
        num(e, s.x_measured_m, 5);
        e += ',';
        num(e, s.theta_rad, 5);
        e += ']';
      }
      e += "],\"decisions\":[";
      for (std::size_t k = 0; k < decisions.size(); ++k) {
        const auto& d = decisions[k];
        if (k) e += ',';
        fmt::format_to(std::back_inserter(e), "[{},", d.trial);
        num(e, d.t_s, 6);
        e += ',';
        num(e, d.sigma, 4);
        e += ',';
        num(e, d.td_error, 4);
        e += ',';
        num(e, d.value, 4);
        e += ']';
      }
      e += "]}";

      // new trial rows since the last frame, formatted once for every client
      TrialChunk c;
      c.panel = &p;
      rows.clear();
      std::uint64_t gen = 0;
      const std::uint64_t gen_now = p.log.generation();
      const std::uint64_t from = gen_now == p.trials_gen ? p.trials_next : 0;
      if (p.log.read(static_cast<std::size_t>(from), kRowsPerEvent, rows, gen)) {
        c.gen = gen;
        c.from = from;
        c.to = from + rows.size();
        if (gen != p.trials_gen || !rows.empty()) {
          c.event = trials_event(i, p, gen, from, rows);
          changed = true;
        }
        p.trials_gen = gen;
        p.trials_next = c.to;
      } else {
        c.gen = p.trials_gen;
        c.from = c.to = p.trials_next;
      }
      f->chunks.push_back(std::move(c));
    }
    e += "]}\n\n";
    if (!changed) return nullptr;
    if (all_done && end_seq.load() == 0) f->ends = true;
    return f;
  }

  void run_sampler() {
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / std::max(1.0, opt.frame_hz)));
    auto next = Clock::now();
    std::uint64_t seq = 0;
    while (!sampler_stop.load()) {
      if (auto f = sample(seq + 1)) {
        seq = f->seq;
        const bool ends = f->ends;
        {
          std::lock_guard lk(frame_mu);
          latest = std::move(f);
          if (ends) end_seq.store(seq);
        }
        frame_cv.notify_all();
      }
      next += period;
      const auto now = Clock::now();
      // a late tick is skipped, not caught up
      if (next < now) next = now;
      std::this_thread::sleep_until(next);
    }
  }

  // one call per frame for one client; false ends its stream
  bool serve_client(ClientState& st, httplib::DataSink& sink) {
    std::shared_ptr<const Frame> f;
    {
      std::unique_lock lk(frame_mu);
      // a frame sampled while panels were being made (a study makes its panels in a row) is
      // not sent: the sampler's next one has them all, so a page never starts with a few
      const auto fresh = [&] { return latest && latest->seq != st.last_seq && latest->chunks.size() >= panel_count.load(); };
      frame_cv.wait_for(lk, std::chrono::seconds(1), [&] { return stopping || fresh(); });
      if (stopping) return false;
      if (fresh()) f = latest;
    }
    // nothing new for a second: a comment line keeps the stream open and finds closed tabs
    if (!f) return sink.write(": idle\n\n", 8);
    st.last_seq = f->seq;
    if (!sink.write(f->event.data(), f->event.size())) return false;
    if (st.pos.size() < f->chunks.size()) st.pos.resize(f->chunks.size());
    std::vector<TrialRow> rows;
    for (std::size_t i = 0; i < f->chunks.size(); ++i) {
      const TrialChunk& c = f->chunks[i];
      auto& pos = st.pos[i];
      if (pos.gen == c.gen && pos.next == c.from) {
        if (!c.event.empty() && !sink.write(c.event.data(), c.event.size())) return false;
        pos.next = c.to;
        continue;
      }
      // behind (new, or missed frames): catch up from the panel's history, a piece a frame
      const std::uint64_t from = pos.gen == c.panel->log.generation() ? pos.next : 0;
      rows.clear();
      std::uint64_t gen = 0;
      if (!c.panel->log.read(static_cast<std::size_t>(from), kRowsPerEvent, rows, gen)) continue;
      if (gen == pos.gen && rows.empty()) continue;
      const std::string ev = trials_event(i, *c.panel, gen, from, rows);
      if (!sink.write(ev.data(), ev.size())) return false;
      pos.gen = gen;
      pos.next = from + rows.size();
    }
    frames_sent.fetch_add(1, std::memory_order_relaxed);
    const auto end = end_seq.load();
    if (!st.sent_end && end != 0 && f->seq >= end) {
      st.sent_end = true;
      clients_ended.fetch_add(1);
      // every panel has ended and this page has been told: end the response properly. A
      // stream cut off mid-response is a network error to the browser; on a loaded machine
      // the page was seen to lose the end frame then and say "disconnected" (2 runs in 20)
      sink.done();
    }
    return true;
  }

  void add_routes() {
    auto& r = server.routes();
    r.Get("/api/info", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
      res.set_content(fmt::format("{{\"mode\":\"live\",\"title\":\"{}\",\"frame_hz\":{},\"scene\":{}}}",
                                  detail::json_escape(opt.title), opt.frame_hz, detail::scene_json(opt.scene)),
                      "application/json");
    });
    r.Get("/api/stream", [this](const httplib::Request&, httplib::Response& res) {
      if (clients.fetch_add(1) >= opt.max_clients) {
        clients.fetch_sub(1);
        res.status = 503;
        res.set_header("Connection", "close");
        res.set_content("too many viewers\n", "text/plain");
        return;
      }
      auto st = std::make_shared<ClientState>();
      res.set_header("Cache-Control", "no-cache");
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, st](std::size_t, httplib::DataSink& sink) { return serve_client(*st, sink); },
          [this, st](bool) {
            if (st->sent_end) clients_ended.fetch_sub(1);
            clients.fetch_sub(1);
          });
    });
  }
};

LiveView::LiveView(ViewOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  // a write to a closed tab must fail, not end the process
  std::signal(SIGPIPE, SIG_IGN);
  impl_->add_routes();
  impl_->server.start(impl_->opt.host, impl_->opt.port);
  impl_->sampler = std::thread([this] { impl_->run_sampler(); });
}

LiveView::~LiveView() {
  {
    std::lock_guard lk(impl_->panels_mu);
    for (auto& p : impl_->panels) p->done.store(true, std::memory_order_release);
  }
  // give the open streams up to a second to carry the end of the run to their pages
  const auto until = Clock::now() + std::chrono::seconds(1);
  while (impl_->clients.load() > 0 && Clock::now() < until &&
         (impl_->end_seq.load() == 0 || impl_->clients_ended.load() < impl_->clients.load())) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  {
    std::lock_guard lk(impl_->frame_mu);
    impl_->stopping = true;
  }
  impl_->frame_cv.notify_all();
  impl_->server.stop();
  impl_->sampler_stop.store(true);
  impl_->sampler.join();
}

std::string LiveView::url() const { return impl_->server.url(); }
int LiveView::port() const { return impl_->server.port(); }

experiment::RunObserver& LiveView::observer_for(const std::string& panel, int max_trials) {
  return impl_->panel(panel, max_trials);
}
envs::ControlObserver& LiveView::control_observer_for(const std::string& panel, int max_trials) {
  return impl_->panel(panel, max_trials);
}

void LiveView::finish(const std::string& panel, const std::string& note) {
  std::lock_guard lk(impl_->panels_mu);
  for (auto& p : impl_->panels) {
    // the lock orders finish() calls; the sampler reads the note only once it sees done
    if (p->name != panel || p->done.load(std::memory_order_acquire)) continue;
    p->note = note;
    p->done.store(true, std::memory_order_release);
  }
}

int LiveView::clients() const { return impl_->clients.load(); }
std::uint64_t LiveView::frames_sent() const { return impl_->frames_sent.load(); }

}  // namespace vrl::viewer
