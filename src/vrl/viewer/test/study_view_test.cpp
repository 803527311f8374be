#include "vrl/viewer/study_view.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "vrl/core/check.h"
#include "vrl/test_util/files.h"

// after the vrl headers: its <resolv.h> breaks Eigen
#include <httplib.h>

namespace vrl::viewer {
namespace {

using vrl::test_util::wait_for;

namespace fs = std::filesystem;
using ::testing::HasSubstr;


// what a stand-in progress line receives, one per stage. At the stage's third control step it
// waits (bounded) until the client has had a frame with this stage's samples: a stage of three
// trials lasts a few frames, which a client kept from running (a loaded machine) could miss
// entirely, and it would then wait for them for ever
struct Counts final : experiment::RunObserver, envs::ControlObserver {
  void on_trial(const experiment::TrialRecord&, const experiment::RunSummary&) override { ++trials; }
  void on_decision(int, const envs::Observation&, const learning::Decision&) override { ++decisions; }
  void on_control_step(const envs::ControlSample&) override {
    if (++steps == 3 && sampled != nullptr) wait_for([&] { return sampled->load(); }, 10.0);
  }
  int trials = 0, decisions = 0, steps = 0;
  const std::atomic<bool>* sampled = nullptr;
};

const std::vector<std::string> kPanels = {"real_only/seed1/real", "sim_then_real/seed1/sim", "sim_then_real/seed1/real",
                                          "virtual_then_real/seed1/virtual", "virtual_then_real/seed1/real"};

// the event stream as a client sees it: every panel in the first frame, the panels that sent
// control samples, and how each finished one ended
struct Seen {
  std::vector<std::string> first_frame;
  std::set<std::string> sampled, with_trials;
  std::map<std::string, std::string> finished;
  int frames = 0;
};

TEST(StudyView, EveryStageHasAPanelThatReceivesFramesOverHttp) {
  const auto dir = fs::temp_directory_path() / ("vrl_viewer_study_" + std::to_string(getpid()));
  fs::remove_all(dir);
  experiment::Config c;
  c.run.max_trials = 3;  // a few trials per stage: this checks the wiring, not learning
  c.run.trace_seconds = 1.0;
  experiment::StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.jobs = 2;
  // hooks already in place, as the progress line's: they must still get every event
  std::map<std::string, Counts> counts;
  std::map<std::string, std::atomic<bool>> sampled;  // by the client, read by the stages
  for (const auto& p : kPanels) counts[p].sampled = &sampled[p];
  std::mutex mu;
  std::vector<experiment::StageResult> ended;
  o.observer_for = [&](const std::string& cond, int s, experiment::EnvKind st) -> experiment::RunObserver* {
    return &counts.at(study_panel(cond, s, st));
  };
  o.control_observer_for = [&](const std::string& cond, int s, experiment::EnvKind st) -> envs::ControlObserver* {
    return &counts.at(study_panel(cond, s, st));
  };
  o.on_stage_end = [&](const experiment::StageResult& r) {
    std::lock_guard lock(mu);
    ended.push_back(r);
  };

  // paced at 20x real time: a stage lasts a few frames, so the client sees it run
  ViewFlags f;
  f.view = true;
  f.speed = 20.0;
  StudyView view(f, c, o);
  ASSERT_NE(view.live(), nullptr);

  Seen seen;
  std::string buf;
  std::atomic<bool> got_all{false};
  httplib::Client http("127.0.0.1", view.live()->port());
  http.set_read_timeout(20, 0);
  std::thread client([&] {
    http.Get("/api/stream", [&](const char* data, std::size_t n) {
      buf.append(data, n);
      for (auto end = buf.find("\n\n"); end != std::string::npos; end = buf.find("\n\n")) {
        const std::string ev = buf.substr(0, end);
        buf.erase(0, end + 2);
        const auto at = ev.find("data: ");
        if (ev.rfind("event: trials", 0) == 0 && at != std::string::npos) {
          const auto j = nlohmann::json::parse(ev.substr(at + 6));
          if (!j["rows"].empty()) seen.with_trials.insert(j["name"].get<std::string>());
        }
        if (ev.rfind("event: frame", 0) != 0 || at == std::string::npos) continue;
        const auto j = nlohmann::json::parse(ev.substr(at + 6));
        for (const auto& p : j["panels"]) {
          const auto name = p["name"].get<std::string>();
          if (seen.frames == 0) seen.first_frame.push_back(name);
          if (!p["samples"].empty()) {
            seen.sampled.insert(name);
            if (sampled.contains(name)) sampled.at(name).store(true);
          }
          if (p["done"].get<bool>() && p.contains("note")) seen.finished[name] = p["note"].get<std::string>();
        }
        ++seen.frames;
      }
      got_all.store(seen.finished.size() == kPanels.size() && seen.sampled.size() == kPanels.size() &&
                    seen.with_trials.size() == kPanels.size());
      return !got_all.load();
    });
  });
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (view.live()->clients() < 1 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(view.live()->clients(), 1);

  experiment::run_table1(c, o);
  // a stream that has not brought everything within 10 s is ended; the checks say what is missing
  if (!wait_for([&] { return got_all.load(); }, 10.0)) http.stop();
  client.join();

  // panels made up front: all five are in the first frame, in the table's order
  EXPECT_EQ(seen.first_frame, kPanels);
  EXPECT_EQ(seen.sampled.size(), kPanels.size()) << "panels with control samples";
  EXPECT_EQ(seen.with_trials.size(), kPanels.size()) << "panels with trial rows";
  ASSERT_EQ(seen.finished.size(), kPanels.size()) << "panels marked finished";
  for (const auto& [name, note] : seen.finished) EXPECT_THAT(note, HasSubstr("trial cap: 3 trials")) << name;
  // the hooks that were there before the view got every event too
  for (const auto& [name, n] : counts) {
    EXPECT_EQ(n.trials, 3) << name;
    EXPECT_GT(n.decisions, 3) << name;
    EXPECT_GT(n.steps, n.decisions) << name;
  }
  ASSERT_EQ(ended.size(), 5u);
  for (const auto& r : ended) {
    const double simulated_s = static_cast<double>(r.summary.steps) * c.timing.control_dt_s;
    EXPECT_GE(r.summary.wall_s, 0.9 * simulated_s / f.speed) << r.condition << " " << experiment::to_string(r.stage) << ": paced";
  }
  fs::remove_all(dir);
}

TEST(StudyView, WithoutViewItBuildsNothing) {
  experiment::StudyOptions o;
  const experiment::Config c;
  StudyView view(ViewFlags{}, c, o);
  EXPECT_EQ(view.live(), nullptr);
  EXPECT_FALSE(o.observer_for);
  EXPECT_FALSE(o.control_observer_for);
  EXPECT_FALSE(o.on_stage_end);
}

TEST(StudyView, ANegativeSpeedIsAnInputError) {
  experiment::StudyOptions o;
  const experiment::Config c;
  ViewFlags f;
  f.view = true;
  f.speed = -2;
  EXPECT_THAT([&] { StudyView view(f, c, o); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("--view-speed must be >= 0 (got -2)")));
}

}  // namespace
}  // namespace vrl::viewer
