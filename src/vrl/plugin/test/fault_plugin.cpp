// The fault-injection kit's plugin: a lab's plugin (docs/hardware.md, section 3b) whose arm,
// device and tracker forward to the stand-ins until a fault fires. docs/safety.md lists the
// faults and the tests that inject them.
//
// VRL_FAULTS: a comma-separated list of PIECE.CALL:KIND[=VALUE][@AFTER], fired on every call
// after the first AFTER calls (default 0) of PIECE.CALL:
//   PIECE.CALL  arm.command, arm.measure, arm.activate, arm.deactivate, arm.estop,
//               device.latest, tracker.poll
//   KIND        throw        the call throws std::runtime_error
//               stall=S      the first faulty call sleeps S seconds, then goes on
//               hang         the call never returns
//               fault        the piece faults (the arm gets a non-finite set point: kError)
//               nan          the value returned is NaN (measure, latest, poll)
//               offset=M     the position returned is off by M metres (a lie)
//               drift=S      the stamp returned lags by S seconds more each call (a clock drift)
// VRL_FAULT_PACED=1: the plant keeps the wall clock's pace (envs::WallClockPlant) while the
// stand-ins simulate the world, as a lab's real plant would.
// VRL_FAULT_LOG=FILE: each lifecycle call, the first firing of each fault and every set point
// after a fault fired, one line each, flushed at once (a test reads what the hardware saw).

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "vrl/envs/arm_envs.h"
#include "vrl/envs/wall_clock_plant.h"
#include "vrl/plugin/hardware_plugin.h"
#include "vrl/test_util/forwarding_arm.h"

namespace {

using namespace vrl;

struct Fault {
  std::string where;  // "arm.command"
  std::string kind;
  double value = 0.0;
  long after = 0;
  long calls = 0;
  bool logged = false;
};

class Log {
 public:
  Log() {
    if (const char* p = std::getenv("VRL_FAULT_LOG"); p != nullptr && *p != '\0') file_ = std::fopen(p, "a");
  }
  ~Log() {
    if (file_ != nullptr) std::fclose(file_);
  }
  void line(const std::string& s) {
    if (file_ == nullptr) return;
    std::lock_guard<std::mutex> lock(mu_);
    std::fprintf(file_, "%s\n", s.c_str());
    std::fflush(file_);
  }

 private:
  std::mutex mu_;
  std::FILE* file_ = nullptr;
};

// the plan of faults, read once from VRL_FAULTS; calls may come from a watchdog's thread too
class Faults {
 public:
  Faults() {
    const char* spec = std::getenv("VRL_FAULTS");
    std::string s = spec != nullptr ? spec : "";
    std::size_t start = 0;
    while (start < s.size()) {
      const auto end = std::min(s.find(',', start), s.size());
      parse(s.substr(start, end - start));
      start = end + 1;
    }
  }
  // the fault of this call, or null; counts the call
  Fault* hit(const char* where) {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& f : faults_) {
      if (f.where != where) continue;
      if (++f.calls <= f.after) return nullptr;
      if (!f.logged) {
        f.logged = true;
        fired_ = true;
        log.line("fired " + f.where + " " + f.kind);
      }
      return &f;
    }
    return nullptr;
  }
  bool fired() const { return fired_.load(); }
  Log log;

 private:
  void parse(const std::string& item) {
    Fault f;
    const auto colon = item.find(':');
    if (colon == std::string::npos) throw core::InputError("VRL_FAULTS: '" + item + "' is not PIECE.CALL:KIND");
    f.where = item.substr(0, colon);
    std::string kind = item.substr(colon + 1);
    if (const auto at = kind.find('@'); at != std::string::npos) {
      f.after = std::stol(kind.substr(at + 1));
      kind.resize(at);
    }
    if (const auto eq = kind.find('='); eq != std::string::npos) {
      f.value = std::stod(kind.substr(eq + 1));
      kind.resize(eq);
    }
    f.kind = kind;
    static const char* kKinds[] = {"throw", "stall", "hang", "fault", "nan", "offset", "drift"};
    bool known = false;
    for (const char* k : kKinds) known = known || kind == k;
    if (!known) throw core::InputError("VRL_FAULTS: unknown fault kind '" + kind + "' in '" + item + "'");
    faults_.push_back(f);
  }

  std::mutex mu_;
  std::vector<Fault> faults_;
  std::atomic<bool> fired_{false};
};

Faults& faults() {
  static Faults f;
  return f;
}

// what every faulty call does first: throw, stall or hang; the value faults are the caller's
void act(const Fault* f, const char* where) {
  if (f == nullptr) return;
  if (f->kind == "throw") throw std::runtime_error(std::string("injected fault: ") + where + " threw");
  // a stall is one late call, not a slow piece
  if (f->kind == "stall" && f->calls == f->after + 1) std::this_thread::sleep_for(std::chrono::duration<double>(f->value));
  if (f->kind == "hang") {
    faults().log.line(std::string("hang ") + where);
    while (true) std::this_thread::sleep_for(std::chrono::hours(1));
  }
}

const Fault* value_fault(const Fault* f) {
  return f != nullptr && (f->kind == "nan" || f->kind == "offset" || f->kind == "drift") ? f : nullptr;
}

class FaultyArm final : public test_util::ForwardingArm {
 public:
  FaultyArm(robot::Arm& inner, double command_delay_s) : ForwardingArm(inner), command_delay_s_(command_delay_s) {}
  void configure() override {
    faults().log.line("arm configure");
    act(faults().hit("arm.configure"), "arm.configure");
    ForwardingArm::configure();
  }
  void activate(double home_x_m) override {
    faults().log.line("arm activate");
    act(faults().hit("arm.activate"), "arm.activate");
    ForwardingArm::activate(home_x_m);
  }
  void deactivate() override {
    faults().log.line("arm deactivate");
    act(faults().hit("arm.deactivate"), "arm.deactivate");
    ForwardingArm::deactivate();
  }
  void estop(std::string_view reason) override {
    faults().log.line("arm estop: " + std::string(reason));
    act(faults().hit("arm.estop"), "arm.estop");
    ForwardingArm::estop(reason);
  }
  void command(const robot::SetPoint& sp) override {
    if (faults().fired()) faults().log.line("arm command " + std::to_string(sp.seq));
    if (command_delay_s_ > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(command_delay_s_));
    const Fault* f = faults().hit("arm.command");
    act(f, "arm.command");
    if (f != nullptr && f->kind == "fault") {
      robot::SetPoint bad = sp;
      bad.target.x_m = std::numeric_limits<double>::quiet_NaN();
      ForwardingArm::command(bad);
      return;
    }
    ForwardingArm::command(sp);
  }
  robot::HandMeasurement measure() const override {
    const Fault* f = faults().hit("arm.measure");
    act(f, "arm.measure");
    auto m = ForwardingArm::measure();
    if (const Fault* v = value_fault(f); v != nullptr) {
      if (v->kind == "nan") m.hand.x_m = std::numeric_limits<double>::quiet_NaN();
      if (v->kind == "offset") m.hand.x_m += v->value;
      if (v->kind == "drift") m.t_s -= v->value * static_cast<double>(v->calls - v->after);
    }
    return m;
  }

 private:
  double command_delay_s_;
};

class FaultyDevice final : public devices::InputDevice {
 public:
  explicit FaultyDevice(devices::InputDevice& inner) : inner_(inner) {}
  void configure() override { inner_.configure(); }
  void activate() override { inner_.activate(); }
  void deactivate() override {
    faults().log.line("device deactivate");
    inner_.deactivate();
  }
  void estop(std::string_view reason) override {
    faults().log.line("device estop: " + std::string(reason));
    inner_.estop(reason);
  }
  core::Lifecycle state() const override { return inner_.state(); }
  std::string_view error() const override { return inner_.error(); }
  devices::DeviceReading latest(double now_s) const override {
    const Fault* f = faults().hit("device.latest");
    act(f, "device.latest");
    if (f != nullptr && f->kind == "fault") {
      inner_.estop("injected fault: the device faulted");
    }
    auto r = inner_.latest(now_s);
    if (const Fault* v = value_fault(f); v != nullptr && r.valid) {
      if (v->kind == "nan") r.x_m = std::numeric_limits<double>::quiet_NaN();
      if (v->kind == "offset") r.x_m += v->value;
      if (v->kind == "drift") r.t_s -= v->value * static_cast<double>(v->calls - v->after);
    }
    return r;
  }
  void send_force(double fx_N, double fy_N, double fz_N) override { inner_.send_force(fx_N, fy_N, fz_N); }

 private:
  devices::InputDevice& inner_;
};

class FaultyTracker final : public devices::MotionTracker {
 public:
  explicit FaultyTracker(devices::MotionTracker& inner) : inner_(inner) {}
  void configure() override { inner_.configure(); }
  void activate() override { inner_.activate(); }
  void deactivate() override {
    faults().log.line("tracker deactivate");
    inner_.deactivate();
  }
  void estop(std::string_view reason) override {
    faults().log.line("tracker estop: " + std::string(reason));
    inner_.estop(reason);
  }
  core::Lifecycle state() const override { return inner_.state(); }
  std::string_view error() const override { return inner_.error(); }
  bool poll(double now_s, devices::TrackerFrame& out) override {
    const Fault* f = faults().hit("tracker.poll");
    act(f, "tracker.poll");
    if (f != nullptr && f->kind == "fault") inner_.estop("injected fault: the tracker faulted");
    if (!inner_.poll(now_s, out)) return false;
    if (const Fault* v = value_fault(f); v != nullptr) {
      auto& tip = out.markers[devices::kTipMarker];
      if (v->kind == "nan") tip.x_m = std::numeric_limits<double>::quiet_NaN();
      if (v->kind == "offset") tip.x_m += v->value;
      if (v->kind == "drift") out.t_s -= v->value * static_cast<double>(v->calls - v->after);
    }
    return true;
  }

 private:
  devices::MotionTracker& inner_;
};

// the stand-ins' world, paced by the wall clock when VRL_FAULT_PACED=1: a lab's plant keeps the
// hardware's pace, so overruns are real ones
class MaybePaced final : public envs::Plant {
 public:
  MaybePaced(envs::Plant& inner, double physics_dt_s) : inner_(inner) {
    const char* p = std::getenv("VRL_FAULT_PACED");
    if (p != nullptr && std::string(p) == "1") clock_ = std::make_unique<envs::WallClockPlant>(physics_dt_s);
  }
  void begin_trial(double theta0_rad) override {
    if (clock_) clock_->begin_trial(theta0_rad);
    inner_.begin_trial(theta0_rad);
  }
  void begin_period(std::int64_t index, double t_start_s, double t_end_s, bool hold) override {
    if (clock_) clock_->begin_period(index, t_start_s, t_end_s, hold);
    inner_.begin_period(index, t_start_s, t_end_s, hold);
  }
  void physics_step(double t_s, bool hold, core::Rng& rng) override {
    if (clock_) clock_->physics_step(t_s, hold, rng);
    inner_.physics_step(t_s, hold, rng);
  }
  double period_lateness_s() const override { return clock_ ? clock_->period_lateness_s() : 0.0; }
  bool paced() const override { return clock_ != nullptr; }

 private:
  envs::Plant& inner_;
  std::unique_ptr<envs::WallClockPlant> clock_;
};

std::uint64_t seed(const experiment::Config& c) { return static_cast<std::uint64_t>(c.run.seed); }

struct VirtualPieces {
  explicit VirtualPieces(const experiment::Config& c)
      : sim(c.task, c.timing, c.hardware),
        arm(sim.arm, 1e-3 * c.plugin_value("command_delay_ms")),
        device(sim.device), plant(sim.plant, c.timing.physics_dt_s) {}
  envs::VirtualStandIns sim;
  FaultyArm arm;
  FaultyDevice device;
  MaybePaced plant;
};

class FaultyVirtual final : private VirtualPieces, public envs::VirtualComposition {
 public:
  explicit FaultyVirtual(const experiment::Config& c)
      : VirtualPieces(c), VirtualComposition(c.task, c.timing, c.hardware, seed(c), arm, device, plant) {}
};

struct RealPieces {
  explicit RealPieces(const experiment::Config& c)
      : sim(c.task, c.timing, c.hardware),
        arm(sim.arm, 1e-3 * c.plugin_value("command_delay_ms")),
        tracker(sim.tracker), plant(sim.plant, c.timing.physics_dt_s) {}
  envs::RealStandIns sim;
  FaultyArm arm;
  FaultyTracker tracker;
  MaybePaced plant;
};

class FaultyReal final : private RealPieces, public envs::RealComposition {
 public:
  explicit FaultyReal(const experiment::Config& c)
      : RealPieces(c), RealComposition(c.task, c.timing, c.hardware, seed(c), arm, tracker, plant) {}
};

std::unique_ptr<envs::Env> make_faulty_env(const experiment::Config& c) {
  faults();  // a malformed VRL_FAULTS is refused before any hardware moves
  switch (c.run.env) {
    case experiment::EnvKind::kVirtual:
      return std::make_unique<FaultyVirtual>(c);
    case experiment::EnvKind::kReal:
      return std::make_unique<FaultyReal>(c);
    case experiment::EnvKind::kSim:
      break;
  }
  return nullptr;
}

}  // namespace

VRL_HARDWARE_PLUGIN("vrl fault injection", make_faulty_env)
// a lab's own setting, as a plugin declares one ([plugin] in the config)
VRL_HARDWARE_PLUGIN_SETTINGS({"command_delay_ms", "ms", 0.0, 0.0, 1000.0,
                              "the arm waits this long in each command() (a slow drive)"})
