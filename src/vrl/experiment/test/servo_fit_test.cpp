// vrl fit-servo's library: the stand-in's own servo recovered from the files of a learning run
// on it, and every bad input refused with a message naming the file and the problem.

#include "vrl/experiment/servo_fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <ostream>
#include <string>

#include "vrl/core/check.h"
#include "vrl/experiment/learn.h"
#include "vrl/test_util/files.h"

namespace vrl::experiment {
namespace {

using vrl::test_util::fresh_dir;

namespace fs = std::filesystem;
using ::testing::HasSubstr;


void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  ASSERT_TRUE(f.good()) << p;
}

struct Servo {
  double bandwidth_hz, damping, delay_s;
};

// One trial of a learning run on the stand-in, long and lively enough to fit: a pendulum too
// long to fall soon and a failure angle near 90 degrees keep the trial going until the hand
// leaves +-15 cm; a negative reward for staying makes the learner explore from the start; moves
// of up to 5 cm (the default is 2) shape the stiff servo's response well above the device's
// noise. The hand stays within 15 cm of home, where the servo is as specified.
fs::path record(const std::string& name, const std::string& env, const Servo& s, std::int64_t seed = 1) {
  Config c;
  from_string(env, c.run.env);
  c.run.seed = seed;
  c.run.max_trials = 1;
  c.run.trace_seconds = 60.0;
  c.run.success_steps = 3000;
  c.reward.alive = -0.1;
  c.learner.u_max_m = 0.05;
  c.task.pendulum.length_m = 100.0;
  c.task.failure.theta_max_deg = 89.0;
  c.hardware.arm.servo.bandwidth_hz = s.bandwidth_hz;
  c.hardware.arm.servo.damping_ratio = s.damping;
  c.hardware.arm.servo.command_delay_s = s.delay_s;
  validate(c);
  const auto dir = fresh_dir(name);
  auto e = make_env(c);
  RunOptions o;
  o.out_dir = dir.string();
  run_learning(c, *e, o);
  return dir;
}

// the run's config.toml with other servo values: the fit must not read them
void plant_decoy_servo(const fs::path& dir, const Servo& decoy) {
  Config c = load_config((dir / "config.toml").string(), {});
  c.hardware.arm.servo.bandwidth_hz = decoy.bandwidth_hz;
  c.hardware.arm.servo.damping_ratio = decoy.damping;
  c.hardware.arm.servo.command_delay_s = decoy.delay_s;
  write(dir / "config.toml", to_toml(c));
}

struct FitCase {
  const char* name;
  const char* env;
  Servo truth;
};

void PrintTo(const FitCase& c, std::ostream* os) { *os << c.name; }

class FitServo : public ::testing::TestWithParam<FitCase> {};

TEST_P(FitServo, RecoversTheStandInsServo) {
  const FitCase c = GetParam();
  const auto dir = record(c.name, c.env, c.truth);
  // far from every truth here and from both built-in worlds (30 Hz, 0.8, 0 and 6 Hz, 0.8, 16 ms)
  const Servo decoy{4.0, 0.3, 0.05};
  plant_decoy_servo(dir, decoy);

  const auto trace = read_servo_trace(dir, {});
  const auto fit = fit_servo(trace);
  physics::ServoParams truth = trace.config.hardware.arm.servo;
  truth.bandwidth_hz = c.truth.bandwidth_hz;
  truth.damping_ratio = c.truth.damping;
  truth.command_delay_s = c.truth.delay_s;
  const double rms_truth = servo_residual_m(trace, truth);
  std::printf("%s: true %.1f Hz, %.2f, %.0f ms; fitted %.3f Hz (+- %.1f %%), %.4f (+- %.1f %%), %d steps; "
              "RMS %.4f mm over %d samples (%.4f mm with the truth), %d simulations\n",
              c.name, c.truth.bandwidth_hz, c.truth.damping, c.truth.delay_s * 1e3, fit.servo.bandwidth_hz,
              100 * fit.bandwidth_rel_sd, fit.servo.damping_ratio, 100 * fit.damping_rel_sd, fit.delay_steps,
              fit.rms_residual_m * 1e3, fit.samples, rms_truth * 1e3, fit.simulations);

  EXPECT_NEAR(fit.servo.bandwidth_hz, c.truth.bandwidth_hz, 0.1 * c.truth.bandwidth_hz);
  EXPECT_NEAR(fit.servo.damping_ratio, c.truth.damping, 0.1 * c.truth.damping);
  const double h = trace.config.timing.physics_dt_s;
  EXPECT_NEAR(fit.servo.command_delay_s, c.truth.delay_s, std::max(0.1 * c.truth.delay_s, h * 1.0001));
  EXPECT_EQ(fit.servo.command_delay_s, fit.delay_steps * h);
  // the decoy is > 10 % away in all three, so the above cannot pass by reading config.toml
  EXPECT_GT(std::abs(decoy.bandwidth_hz - c.truth.bandwidth_hz), 0.2 * c.truth.bandwidth_hz);
  EXPECT_GT(std::abs(decoy.damping - c.truth.damping), 0.2 * c.truth.damping);
  EXPECT_GT(std::abs(decoy.delay_s - c.truth.delay_s), 0.01);
  // the search found the minimum, at least as low as the truth's, and says how sure it is
  EXPECT_LE(fit.rms_residual_m, rms_truth * (1.0 + 1e-9));
  EXPECT_EQ(fit.samples, static_cast<int>(trace.commands.size()));
  EXPECT_GT(fit.samples, 80);
  EXPECT_LT(fit.bandwidth_rel_sd, 0.1);
  EXPECT_TRUE(fit.at_bounds.empty());
  // what is held fixed comes from the run
  EXPECT_EQ(fit.servo.feedforward_gain, trace.config.hardware.arm.servo.feedforward_gain);
  EXPECT_EQ(fit.servo.extrapolate_max_s, trace.config.hardware.arm.servo.extrapolate_max_s);

  // the fragment loads through the one config reader, alone and under --set, and gives the fit
  const fs::path toml = dir / "servo.toml";
  write(toml, servo_fit_toml(fit, trace, dir.string()));
  const Config loaded = load_config(toml.string(), {"run.env=\"virtual\""});
  const auto& s = loaded.hardware.arm.servo;
  EXPECT_NEAR(s.bandwidth_hz, fit.servo.bandwidth_hz, 1e-4 * fit.servo.bandwidth_hz);
  EXPECT_NEAR(s.damping_ratio, fit.servo.damping_ratio, 1e-3 * fit.servo.damping_ratio);
  EXPECT_EQ(s.command_delay_s, fit.delay_steps * h);
  EXPECT_EQ(s.feedforward_gain, fit.servo.feedforward_gain);
  const Config defaults;
  EXPECT_EQ(loaded.task.pendulum.length_m, defaults.task.pendulum.length_m) << "only [servo] is written";
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    StandIn, FitServo,
    ::testing::Values(FitCase{"stiff", "virtual", {30.0, 0.8, 0.0}},
                      FitCase{"soft_late", "virtual", {12.0, 0.6, 0.008}},
                      // the arm carrying the real pole, seen through the motion tracker
                      FitCase{"soft_late_real", "real", {12.0, 0.6, 0.008}}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

// ---------------------------------------------------------------------------------------
// bad input
// ---------------------------------------------------------------------------------------

// a run folder with the given config and trace.csv text
fs::path run_folder(const std::string& name, const std::string& trace, const std::string& env = "virtual") {
  const auto dir = fresh_dir(name);
  fs::create_directories(dir);
  Config c;
  from_string(env, c.run.env);
  write(dir / "config.toml", to_toml(c));
  write(dir / "trace.csv", trace);
  return dir;
}

// `rows` control periods of a hand moving 1 cm back and forth, measured where commanded
std::string trace_text(int rows, double amplitude_m = 0.01) {
  std::string t = "t_s,x_command_m,x_measured_m,theta_deg\n";
  for (int i = 0; i < rows; ++i) {
    const double x = amplitude_m * std::sin(0.1 * i);
    char line[100];
    std::snprintf(line, sizeof line, "%.2f,%.6f,%.6f,0.00000\n", 0.02 * (i + 1), x, x);
    t += line;
  }
  return t;
}

std::string error_of(const fs::path& dir, const ServoFitOptions& o = {}) {
  try {
    fit_servo(read_servo_trace(dir, o), o);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FitServoInput, AWellFormedTraceIsRead) {
  const auto dir = run_folder("good", trace_text(200));
  const auto t = read_servo_trace(dir, {});
  // the last row only ends the commands: its successor is not recorded
  ASSERT_EQ(t.commands.size(), 199U);
  EXPECT_EQ(t.measured_m.size(), 199U);
  EXPECT_EQ(t.x0_m, 0.0);
  // each set point with the velocity that reaches the next, as the environments send them
  EXPECT_EQ(t.commands[1].xdot_m_s, (t.commands[2].x_m - t.commands[1].x_m) / 0.02);
  EXPECT_EQ(t.commands[1].xddot_m_s2, 0.0);
  fs::remove_all(dir);
}

TEST(FitServoInput, MissingFolderOrFiles) {
  EXPECT_THAT(error_of("/nonexistent/run"), HasSubstr("run folder '/nonexistent/run' not found"));
  const auto dir = run_folder("missing", trace_text(200));
  fs::remove(dir / "trace.csv");
  EXPECT_THAT(error_of(dir), HasSubstr("trace.csv' not found: fit-servo needs the folder of a vrl learn run"));
  fs::remove(dir / "config.toml");
  EXPECT_THAT(error_of(dir), HasSubstr("config.toml' not found"));
  fs::remove_all(dir);
}

TEST(FitServoInput, GarbledTrace) {
  const auto header = run_folder("header", "time,x\n" + trace_text(200).substr(39));
  EXPECT_THAT(error_of(header), HasSubstr("trace.csv': line 1 must be the header 't_s,x_command_m,x_measured_m,theta_deg'"));
  std::string text = trace_text(200);
  text.insert(text.find("0.06,"), "0.04,0.1,oops,0\n");
  const auto row = run_folder("row", text);
  EXPECT_THAT(error_of(row), HasSubstr("trace.csv': line 4: expected 4 comma-separated finite numbers"));
  const auto nan = run_folder("nan", "t_s,x_command_m,x_measured_m,theta_deg\n0.02,nan,0,0\n");
  EXPECT_THAT(error_of(nan), HasSubstr("line 2: expected 4 comma-separated finite numbers"));
  const auto columns = run_folder("columns", "t_s,x_command_m,x_measured_m,theta_deg\n0.02,0,0,0,7\n");
  EXPECT_THAT(error_of(columns), HasSubstr("line 2: expected 4"));
  for (const auto& d : {header, row, nan, columns}) fs::remove_all(d);
}

// a number is not enough: a hand 1e300 m from home is no measurement, and no fit is made of it
TEST(FitServoInput, ImplausiblePositions) {
  std::string text = trace_text(200);
  const auto at = text.find("0.10,");
  const auto eol = text.find('\n', at);
  text.replace(at, eol - at, "0.10,0.001,1e300,0.00000");
  const auto dir = run_folder("far", text);
  EXPECT_THAT(error_of(dir), HasSubstr("trace.csv': line 6: x_measured_m = 1e+300 m is not a hand position (at most "
                                       "10 m from home)"));
  // a trace made in memory is checked by the fit itself
  const auto good = run_folder("far-good", trace_text(200));
  auto t = read_servo_trace(good, {});
  t.measured_m[7] = 1e300;
  EXPECT_THAT([&] { fit_servo(t, {}); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("fit-servo: sample 8 of the trace is not a hand's")));
  t.measured_m[7] = std::numeric_limits<double>::infinity();
  EXPECT_THAT([&] { fit_servo(t, {}); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("sample 8 of the trace is not a hand's")));
  for (const auto& d : {dir, good}) fs::remove_all(d);
}

TEST(FitServoInput, TimesNotOneTrialsPeriods) {
  std::string text = trace_text(200);
  text.replace(text.find("0.10,"), 5, "0.02,");  // a second trial starting in the middle
  const auto dir = run_folder("times", text);
  EXPECT_THAT(error_of(dir), HasSubstr("line 6: t_s = 0.02 where the trial's next control period ends at 0.100 s "
                                       "(control period 0.02 s): not one trial's consecutive periods"));
  fs::remove_all(dir);
}

TEST(FitServoInput, TooShort) {
  const auto empty = run_folder("empty", "t_s,x_command_m,x_measured_m,theta_deg\n");
  EXPECT_THAT(error_of(empty), HasSubstr("0 control periods, too short to fit: the fit needs at least 51 (1.02 s)"));
  const auto short_ = run_folder("short", trace_text(50));
  EXPECT_THAT(error_of(short_), HasSubstr("50 control periods, too short to fit"));
  const auto blank = run_folder("blank", "");
  EXPECT_THAT(error_of(blank), HasSubstr("line 1 must be the header"));
  for (const auto& d : {empty, short_, blank}) fs::remove_all(d);
}

TEST(FitServoInput, NoMotion) {
  const auto dir = run_folder("still", trace_text(200, 0.0005));
  EXPECT_THAT(error_of(dir), HasSubstr("trace.csv': no motion to fit: the commanded hand moves over 1.000 mm, less than 2.000 mm"));
  fs::remove_all(dir);
}

TEST(FitServoInput, TheIdealArmHasNoServo) {
  const auto dir = run_folder("sim", trace_text(200), "sim");
  EXPECT_THAT(error_of(dir), HasSubstr("config.toml': run.env is \"sim\", the ideal arm, which has no servo to fit"));
  fs::remove_all(dir);
}

TEST(FitServoInput, BadConfigOrOptions) {
  const auto dir = run_folder("config", trace_text(200));
  write(dir / "config.toml", "[servo]\nbandwith_hz = 3\n");
  EXPECT_THAT(error_of(dir), HasSubstr("unknown key(s): servo.bandwith_hz"));
  ServoFitOptions o;
  o.delay_max_s = 2.0;
  EXPECT_THAT(error_of(dir, o), HasSubstr("fit.delay_max_s must be in [0, 1] (got 2)"));
  Config c;
  c.run.env = EnvKind::kVirtual;
  write(dir / "config.toml", to_toml(c));
  o = {};
  o.bandwidth_max_hz = 80.0;
  EXPECT_THAT(error_of(dir, o), HasSubstr("fit.bandwidth_max_hz must be <= 0.05 / timing.physics_dt_s = 50 (got 80)"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vrl::experiment
