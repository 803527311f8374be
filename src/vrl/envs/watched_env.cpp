#include "vrl/envs/watched_env.h"

#include <fmt/format.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/safety/supervisor.h"

namespace vrl::envs {

namespace {
// control samples of one decision, forwarded once it returns
class SampleBuffer final : public ControlObserver {
 public:
  explicit SampleBuffer(std::size_t capacity) { samples.reserve(capacity); }
  void on_control_step(const ControlSample& s) override { samples.push_back(s); }
  std::vector<ControlSample> samples;
};

constexpr auto kPoll = std::chrono::milliseconds(10);
// how long a stop waits for a call in progress before it gives the driver up
constexpr double kStopGrace_s = 2.0;
// how long the watching thread waits for the e-stop of the hardware when a call hangs
constexpr double kEstopWait_s = 1.0;
}  // namespace

struct WatchedEnv::Shared {
  explicit Shared(std::shared_ptr<Env> e, std::size_t samples) : inner(std::move(e)), buffer(samples) {}
  std::shared_ptr<Env> inner;
  safety::CallMonitor* monitor = nullptr;
  std::mutex mu;
  std::condition_variable cv;
  bool has_job = false;
  bool done = true;
  bool quit = false;
  Job job = Job::kReset;
  double u_m = 0.0;
  core::Rng rng;
  Observation obs;
  StepResult result;
  std::exception_ptr error;
  std::string reason;  // kEstop's
  SampleBuffer buffer;
  std::thread thread;
};

WatchedEnv::WatchedEnv(std::shared_ptr<Env> inner, double call_timeout_s, const std::atomic<bool>* stop_now)
    : name_(inner->name()),
      who_(inner->origin().empty() ? name_ : fmt::format("{} ({})", name_, inner->origin())),
      steps_per_decision_(inner->control_steps_per_decision()),
      control_dt_s_(inner->control_dt_s()),
      paced_(inner->paced()),
      call_timeout_s_(call_timeout_s),
      stop_now_(stop_now) {
  sh_ = std::make_shared<Shared>(std::move(inner), static_cast<std::size_t>(steps_per_decision_));
  sh_->monitor = sh_->inner->call_monitor();
  if (sh_->monitor != nullptr) sh_->monitor->enable();
  sh_->inner->set_observer(&sh_->buffer);
  sh_->thread = std::thread([sh = sh_] { drive(sh); });
}

WatchedEnv::~WatchedEnv() {
  if (abandoned_) return;  // the driver was detached; it owns what it still uses
  {
    std::lock_guard<std::mutex> lock(sh_->mu);
    sh_->quit = true;
  }
  sh_->cv.notify_all();
  sh_->thread.join();
  sh_->inner->set_observer(nullptr);
}

// the driver: runs each job on the inner environment, always on this one thread
void WatchedEnv::drive(const std::shared_ptr<Shared>& sh) {
  std::unique_lock<std::mutex> lock(sh->mu);
  while (true) {
    sh->cv.wait(lock, [&] { return sh->has_job || sh->quit; });
    if (sh->quit) return;
    sh->has_job = false;
    const Job job = sh->job;
    lock.unlock();
    std::exception_ptr error;
    try {
      switch (job) {
        case Job::kReset: sh->obs = sh->inner->reset(sh->rng); break;
        case Job::kStep: sh->result = sh->inner->step(sh->u_m, sh->rng); break;
        case Job::kShutdown: sh->inner->shutdown(); break;
        case Job::kEstop: sh->inner->estop(sh->reason); break;
      }
    } catch (const safety::Abandoned&) {
      // given up while it hung: touch nothing more
      return;
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    sh->error = error;
    sh->done = true;
    sh->cv.notify_all();
  }
}

bool WatchedEnv::run(Job job, double u_m, core::Rng& rng) {
  std::unique_lock<std::mutex> lock(sh_->mu);
  VRL_CHECK(sh_->done);
  sh_->job = job;
  sh_->u_m = u_m;
  sh_->rng = rng;
  sh_->error = nullptr;
  sh_->buffer.samples.clear();
  sh_->done = false;
  sh_->has_job = true;
  sh_->cv.notify_all();
  const double started = safety::steady_now_s();
  // an environment that marks no calls is timed whole: a decision at the wall clock's pace
  const double whole_s = call_timeout_s_ + 2.0 * control_dt_s_ * steps_per_decision_ + (job == Job::kReset ? 1.0 : 0.0);
  double stop_seen = -1.0;
  while (!sh_->done) {
    sh_->cv.wait_for(lock, kPoll);
    if (sh_->done) break;
    const double now = safety::steady_now_s();
    std::string why;
    if (sh_->monitor != nullptr) {
      const auto c = sh_->monitor->current();
      if (c.piece >= 0 && now - c.started_s > call_timeout_s_) {
        why = fmt::format("{}: the {}'s {}() call has not returned after {:.1f} s (safety.call_timeout_s = {} s)",
                          who_, sh_->monitor->piece_name(c.piece), c.what, now - c.started_s, call_timeout_s_);
      }
    } else if (now - started > whole_s) {
      why = fmt::format("{}: its {}() has not returned after {:.1f} s (safety.call_timeout_s = {} s and {:.1f} s "
                        "for the decision)", who_, job == Job::kReset ? "reset" : "step", now - started,
                        call_timeout_s_, whole_s - call_timeout_s_);
    }
    if (why.empty() && stop_now_ != nullptr && stop_now_->load()) {
      if (stop_seen < 0.0) stop_seen = now;
      if (now - stop_seen > kStopGrace_s) {
        const auto c = sh_->monitor != nullptr ? sh_->monitor->current() : safety::CallMonitor::Call{};
        why = c.piece >= 0 ? fmt::format("{}: stopped by the user while the {}'s {}() call had not returned",
                                         who_, sh_->monitor->piece_name(c.piece), c.what)
                           : fmt::format("{}: stopped by the user while a call had not returned", who_);
      }
    }
    if (!why.empty()) {
      lock.unlock();
      give_up(why);
      return false;
    }
  }
  rng = sh_->rng;
  if (sh_->error) std::rethrow_exception(sh_->error);
  if (observer_ != nullptr) {
    for (const auto& s : sh_->buffer.samples) observer_->on_control_step(s);
  }
  return true;
}

void WatchedEnv::give_up(const std::string& why) {
  abandoned_ = true;
  stop_reason_ = why;
  if (sh_->monitor != nullptr) sh_->monitor->abandon();
  // the other pieces first, the hung one last, from a thread of its own: a hung driver's own
  // e-stop may hang as well
  struct Done {
    std::mutex mu;
    std::condition_variable cv;
    bool done = false;
  };
  auto done = std::make_shared<Done>();
  try {
    std::thread([sh = sh_, why, done] {
      sh->inner->estop(why);
      std::lock_guard<std::mutex> lock(done->mu);
      done->done = true;
      done->cv.notify_all();
    }).detach();
    std::unique_lock<std::mutex> lock(done->mu);
    done->cv.wait_for(lock, std::chrono::duration<double>(kEstopWait_s), [&] { return done->done; });
  } catch (const std::system_error&) {
    // no thread to be had: the e-stop runs here, the last thing this environment does
    sh_->inner->estop(why);
  }
  sh_->thread.detach();
  safety::count_abandoned_thread();
}

Observation WatchedEnv::reset(core::Rng& rng) {
  if (abandoned_) throw core::InputError(name_ + " environment: given up after a hung call (" + stop_reason_ + ")");
  if (!run(Job::kReset, 0.0, rng)) throw core::InputError(stop_reason_);
  last_obs_ = sh_->obs;
  return last_obs_;
}

StepResult WatchedEnv::step(double u_m, core::Rng& rng) {
  if (!abandoned_ && run(Job::kStep, u_m, rng)) {
    last_obs_ = sh_->result.obs;
    return sh_->result;
  }
  StepResult r;
  r.status = StepStatus::kFault;
  r.obs = last_obs_;
  return r;
}

std::string_view WatchedEnv::fault() const { return abandoned_ ? std::string_view(stop_reason_) : sh_->inner->fault(); }

std::string_view WatchedEnv::safety_stop() const {
  return abandoned_ ? std::string_view(stop_reason_) : sh_->inner->safety_stop();
}

std::int64_t WatchedEnv::late_periods() const { return abandoned_ ? 0 : sh_->inner->late_periods(); }

void WatchedEnv::shutdown() {
  if (abandoned_) return;
  core::Rng unused;
  run(Job::kShutdown, 0.0, unused);
}

void WatchedEnv::estop(std::string_view reason) {
  // the driver is idle between calls: the pieces' own thread e-stops them; a given-up driver's
  // pieces were e-stopped when it was given up
  if (abandoned_) return;
  {
    std::lock_guard<std::mutex> lock(sh_->mu);
    sh_->reason = std::string(reason);
  }
  core::Rng unused;
  run(Job::kEstop, 0.0, unused);
}

}  // namespace vrl::envs
