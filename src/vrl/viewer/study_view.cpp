#include "vrl/viewer/study_view.h"

#include <fmt/format.h>

#include <cstdio>
#include <optional>

#include "vrl/core/check.h"
#include "vrl/viewer/observers.h"

namespace vrl::viewer {

std::string study_panel(const std::string& condition, int seed, experiment::EnvKind stage) {
  return fmt::format("{}/seed{}/{}", condition, seed, experiment::to_string(stage));
}

// one stage's panel and the observers chained in front of it; built up front, then touched
// only by the worker thread that runs the stage
struct StudyView::Stage {
  Stage(std::string p, experiment::RunObserver& r, envs::ControlObserver& c, double speed, double dt)
      : panel(std::move(p)), live_run(&r), live_control(&c), pacer(speed, dt) {}
  std::string panel;
  experiment::RunObserver* live_run;
  envs::ControlObserver* live_control;
  Pacer pacer;
  std::optional<RunFanout> run;
  std::optional<ControlFanout> control;
};

namespace {

std::string how_it_ended(const experiment::RunSummary& s) {
  if (s.reached) return fmt::format("stop rule met after {} trials", s.trials);
  if (s.interrupted) return fmt::format("interrupted after {} trials", s.trials);
  if (!s.aborted.empty()) return fmt::format("stopped after {} trials: {}", s.trials, s.aborted);
  return fmt::format("trial cap: {} trials without meeting the stop rule", s.trials);
}

}  // namespace

StudyView::StudyView(const ViewFlags& f, const experiment::Config& base, experiment::StudyOptions& options) {
  if (!f.view) return;
  if (!(f.speed >= 0.0)) throw core::InputError(fmt::format("--view-speed must be >= 0 (got {})", f.speed));
  ViewOptions o;
  o.host = f.host;
  o.port = f.port;
  o.title = fmt::format("vrl study table1: {} seed{} from {}  ({})", options.seeds, options.seeds == 1 ? "" : "s",
                        options.first_seed, options.out_dir);
  o.scene = scene_of(base);
  live_ = std::make_unique<LiveView>(o);
  for (int s = options.first_seed; s < options.first_seed + options.seeds; ++s) {
    for (const auto& c : experiment::table1_conditions()) {
      for (const auto& st : c.stages) {
        auto name = study_panel(c.name, s, st);
        auto& run = live_->observer_for(name, base.run.max_trials);
        auto& control = live_->control_observer_for(name);
        stages_.push_back(std::make_unique<Stage>(std::move(name), run, control, f.speed, base.timing.control_dt_s));
      }
    }
  }
  // read-only after this point, so the workers look stages up without a lock
  const auto find = [this](const std::string& c, int s, experiment::EnvKind st) -> Stage* {
    const auto name = study_panel(c, s, st);
    for (auto& p : stages_) {
      if (p->panel == name) return p.get();
    }
    return nullptr;
  };
  // the view comes after the hooks already there (the progress line), which still get every event
  options.observer_for = [find, prev = std::move(options.observer_for)](const std::string& c, int s,
                                                                         experiment::EnvKind st) {
    experiment::RunObserver* before = prev ? prev(c, s, st) : nullptr;
    Stage* p = find(c, s, st);
    if (p == nullptr) return before;
    p->run.emplace({before, p->live_run});
    return static_cast<experiment::RunObserver*>(&*p->run);
  };
  // the panel sees a step before the pacer waits, so the page shows it at once
  options.control_observer_for = [find, paced = f.speed > 0.0, prev = std::move(options.control_observer_for)](
                                     const std::string& c, int s, experiment::EnvKind st) {
    envs::ControlObserver* before = prev ? prev(c, s, st) : nullptr;
    Stage* p = find(c, s, st);
    if (p == nullptr) return before;
    envs::ControlObserver* pacer = paced ? &p->pacer : nullptr;
    p->control.emplace({before, p->live_control, pacer});
    return static_cast<envs::ControlObserver*>(&*p->control);
  };
  options.on_stage_end = [this, prev = std::move(options.on_stage_end)](const experiment::StageResult& r) {
    if (prev) prev(r);
    live_->finish(study_panel(r.condition, r.seed, r.stage), how_it_ended(r.summary));
  };
  std::printf("view: %s\n", live_->url().c_str());
  std::fflush(stdout);
}

StudyView::~StudyView() = default;

}  // namespace vrl::viewer
