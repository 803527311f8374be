#include "vrl/physics/arm_world.h"
#include "vrl/physics/arm_world_mujoco.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/data_dir.h"
#include "vrl/core/portable_math.h"
#include "vrl/core/units.h"


namespace vrl::physics {

using core::InputError;
using core::kPi;

namespace {

void require(bool ok, std::string_view field, std::string_view what, double value) {
  if (!ok) throw InputError(fmt::format("physics: {} must be {} (got {})", field, what, value));
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// elbow range that keeps the arm away from its singularities
constexpr double kElbowMinRad = 20.0 * kPi / 180.0;
constexpr double kElbowMaxRad = 160.0 * kPi / 180.0;

// closed-form kinematics of the two-link planar arm; angles turn +z toward +x
struct Planar {
  double base_x = 0.0;
  double base_z = 0.0;
  double l1 = 0.0;
  double l2 = 0.0;

  struct Jac {
    double xx1, xx2, zz1, zz2;  // d(x,z)/d(q1,q2)
  };

  // sines and cosines of q1 and q1 + q2, taken once for the Jacobian and its derivative
  struct Trig {
    double c1, s1, c12, s12;
  };

  static Trig trig(double q1, double q2) {
    const auto c = core::portable_cos2(q1, q1 + q2);
    const auto s = core::portable_sin2(q1, q1 + q2);
    return {c[0], s[0], c[1], s[1]};
  }

  Jac jac(const Trig& t) const {
    return {l1 * t.c1 + l2 * t.c12, l2 * t.c12, -l1 * t.s1 - l2 * t.s12, -l2 * t.s12};
  }
  Jac jac(double q1, double q2) const { return jac(trig(q1, q2)); }

  // velocity-product terms Jdot * qdot of the hand (x, z)
  std::array<double, 2> jdot_qdot(const Trig& t, double v1, double v2) const {
    const double w = v1 + v2;
    return {-l1 * t.s1 * v1 * v1 - l2 * t.s12 * w * w, -l1 * t.c1 * v1 * v1 - l2 * t.c12 * w * w};
  }

  // elbow-up solution (q2 > 0); false when out of reach
  bool ik(double x, double z, double& q1, double& q2) const {
    const double dx = x - base_x, dz = z - base_z;
    const double c2 = (dx * dx + dz * dz - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
    if (!(c2 >= -1.0 && c2 <= 1.0)) return false;
    q2 = core::portable_acos(c2);
    const auto a = core::portable_atan2_2(dz, dx, l2 * core::portable_sin(q2), l1 + l2 * core::portable_cos(q2));
    const double a1 = a[0] + a[1];
    q1 = 0.5 * kPi - a1;
    return true;
  }

  // hand x reached at height dz above the shoulder with elbow angle q2, arm reaching forward
  double x_at_elbow(double q2, double dz) const {
    const double r2 = l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * core::portable_cos(q2);
    return base_x + std::sqrt(std::max(0.0, r2 - dz * dz));
  }
};

// solves the 2x2 system J v = (bx, bz)
std::array<double, 2> solve(const Planar::Jac& j, double bx, double bz) {
  const double det = j.xx1 * j.zz2 - j.xx2 * j.zz1;
  return {(bx * j.zz2 - j.xx2 * bz) / det, (j.xx1 * bz - j.zz1 * bx) / det};
}

// True when no geom can touch anything or be read by the simulation: contacts are off (by the
// flag or by every geom's contype and conaffinity), and there is no sensor, tendon or fluid
// that would look at geom poses. Then the geoms only draw the model.
bool geoms_are_inert(const mjModel& m) {
  bool no_contact = (m.opt.disableflags & mjDSBL_CONTACT) != 0;
  if (!no_contact) {
    no_contact = true;
    for (int g = 0; g < m.ngeom; ++g) {
      no_contact = no_contact && m.geom_contype[g] == 0 && m.geom_conaffinity[g] == 0;
    }
  }
  return no_contact && m.nsensor == 0 && m.ntendon == 0 && m.opt.density == 0.0 &&
         m.opt.viscosity == 0.0;
}

struct Command {
  double x = 0.0;
  double xd = 0.0;
  double xdd = 0.0;
  std::int64_t issued_step = 0;
};

}  // namespace

namespace {
constexpr std::array<std::string_view, 2> kFrictionNames = {"constraint", "torque"};
}  // namespace

std::string_view to_string(FrictionModel f) { return kFrictionNames[static_cast<std::size_t>(f)]; }
void from_string(std::string_view text, FrictionModel& out) {
  core::parse_choice("pole.friction_model", text, kFrictionNames, out);
}

void validate(const ArmParams& p) {
  const auto finite = [](double v) { return std::isfinite(v); };
  require(p.timestep_s > 0.0 && finite(p.timestep_s), "timestep_s", "> 0", p.timestep_s);
  require(p.timestep_s <= 0.01, "timestep_s", "<= 0.01", p.timestep_s);
  require(finite(p.home_x_m), "home_x_m", "finite", p.home_x_m);
  require(finite(p.hand_height_m), "hand_height_m", "finite", p.hand_height_m);
  // the arm's links are about a metre long; beyond this the hand cannot be placed at all
  require(std::abs(p.hand_height_m) <= 10.0, "arm.hand_height_m", "in [-10, 10]", p.hand_height_m);

  const ServoParams& s = p.servo;
  require(s.bandwidth_hz > 0.0 && finite(s.bandwidth_hz), "servo.bandwidth_hz", "> 0",
          s.bandwidth_hz);
  // explicit integration of the servo loop stays accurate while h * omega_n < ~0.3
  if (s.bandwidth_hz * p.timestep_s > 0.05) {
    throw InputError(
        fmt::format("physics: servo.bandwidth_hz must be <= 0.05 / timestep_s = {} (got {})",
                    0.05 / p.timestep_s, s.bandwidth_hz));
  }
  require(s.damping_ratio > 0.0 && finite(s.damping_ratio), "servo.damping_ratio", "> 0",
          s.damping_ratio);
  require(s.damping_ratio <= 10.0, "servo.damping_ratio", "in (0, 10]", s.damping_ratio);
  require(s.command_delay_s >= 0.0 && s.command_delay_s <= 1.0, "servo.command_delay_s",
          "in [0, 1]", s.command_delay_s);
  if (s.command_delay_s > 0.0 && !core::divides_exactly(p.timestep_s, s.command_delay_s)) {
    throw InputError(fmt::format(
        "physics: servo.command_delay_s must be a whole number of timesteps of {} s (got {})",
        p.timestep_s, s.command_delay_s));
  }
  require(std::abs(s.tracking_gain_error) < 0.5, "servo.tracking_gain_error", "in (-0.5, 0.5)",
          s.tracking_gain_error);
  require(s.feedforward_gain >= 0.0 && s.feedforward_gain <= 1.5, "servo.feedforward_gain",
          "in [0, 1.5]", s.feedforward_gain);
  require(s.extrapolate_max_s >= 0.0 && s.extrapolate_max_s <= 1.0, "servo.extrapolate_max_s",
          "in [0, 1]", s.extrapolate_max_s);

  const PoleParams& q = p.pole;
  require(q.length_m > 0.0 && finite(q.length_m), "pole.length_m", "> 0", q.length_m);
  require(q.mass_kg > 0.0 && finite(q.mass_kg), "pole.mass_kg", "> 0", q.mass_kg);
  require(q.rod_inertia_kgm2 >= 0.0 && finite(q.rod_inertia_kgm2), "pole.rod_inertia_kgm2", ">= 0",
          q.rod_inertia_kgm2);
  require(q.hinge_damping_Nms >= 0.0 && finite(q.hinge_damping_Nms), "pole.hinge_damping_Nms",
          ">= 0", q.hinge_damping_Nms);
  require(q.hinge_friction_Nm >= 0.0 && finite(q.hinge_friction_Nm), "pole.hinge_friction_Nm",
          ">= 0", q.hinge_friction_Nm);
  // a pole the arm could carry: beyond these the servo model is meaningless
  require(q.length_m <= 10.0, "pole.length_m", "in (0, 10]", q.length_m);
  require(q.mass_kg <= 100.0, "pole.mass_kg", "in (0, 100]", q.mass_kg);
  require(q.rod_inertia_kgm2 <= 100.0, "pole.rod_inertia_kgm2", "in [0, 100]", q.rod_inertia_kgm2);
  require(q.hinge_damping_Nms <= 100.0, "pole.hinge_damping_Nms", "in [0, 100]", q.hinge_damping_Nms);
  require(q.hinge_friction_Nm <= 100.0, "pole.hinge_friction_Nm", "in [0, 100]", q.hinge_friction_Nm);
  require(q.friction_velocity_rad_s > 0.0 && q.friction_velocity_rad_s <= 1.0, "pole.friction_velocity_rad_s",
          "in (0, 1]", q.friction_velocity_rad_s);
  if (q.friction_model == FrictionModel::kTorque) {
    // the torque's slope F / v acts as an explicit damper, stable while (F / v) h / I < 2 with
    // I the pole's inertia about the hinge; required below 1/2, a margin of four
    const double inertia = q.mass_kg * q.length_m * q.length_m + q.rod_inertia_kgm2;
    const double v_min = 2.0 * q.hinge_friction_Nm * p.timestep_s / inertia;
    if (q.friction_velocity_rad_s < v_min) {
      throw InputError(fmt::format(
          "physics: pole.friction_velocity_rad_s must be >= 2 hinge_friction_Nm timestep_s / inertia = {} "
          "with pole.friction_model = \"torque\" (got {}): a steeper friction torque is unstable in explicit steps",
          v_min, q.friction_velocity_rad_s));
    }
  }

  if (p.model_path.empty()) throw InputError("physics: model_path is empty");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p.model_path, ec)) {
    // a folder, a FIFO or a device is named as such (issue 22 item 12), not as missing
    const bool there = std::filesystem::exists(p.model_path, ec);
    throw InputError(fmt::format("physics: model file '{}' {}", p.model_path,
                                 !there ? "not found"
                                 : std::filesystem::is_directory(p.model_path, ec) ? "is a folder, not a model file"
                                                                                   : "is not a regular file"));
  }
}

std::string bundled_model_path(bool with_pole) {
  return core::data_path(with_pole ? "models/arm_pole.xml" : "models/arm.xml");
}

struct ArmWorld::Impl {
  ArmParams p;
  std::unique_ptr<mjModel, ModelDeleter> m;
  std::unique_ptr<mjData, DataDeleter> d;
  int nv = 0;
  int ngeom_loaded = 0;  // the model's geoms before inert ones were hidden (ngeom = 0)
  // the torque friction model's F and F / v (zero with the constraint model)
  double friction_torque_Nm = 0.0;
  double friction_slope = 0.0;

  // indices into qpos (qadr) and qvel (dof) of shoulder, elbow, wrist
  std::array<int, 3> qadr{};
  std::array<int, 3> dof{};
  int pole_qadr = -1;
  int pole_dof = -1;
  int pole_body = -1;
  int hand_site = -1;
  int tip_site = -1;

  Planar arm;
  double x_min = 0.0;
  double x_max = 0.0;

  // servo: joint-space PD scaled by the home inertia, tau = M0 (wn^2 e + 2 zeta wn edot)
  double wn = 0.0;
  double zeta = 0.0;
  std::array<double, 9> m0{};
  std::vector<double> jac;  // 3 x nv scratch for the gravity Jacobians
  std::vector<int> gravity_bodies;
  double payload_kg = 0.0;

  // command transport delay: one slot per timestep
  std::vector<Command> ring;
  std::size_t ring_pos = 0;
  int delay_steps = 0;
  int extrapolate_steps = 0;
  Command latest;

  std::int64_t step_count = 0;
  double hand_xdot = 0.0;
  double hand_xddot = 0.0;
  // hand_xdot_now() of the current state, so that a substep computes it once, not twice
  double xdot_now = 0.0;
  // mj_step1 has run on the current state (see substep())
  bool step1_done = false;
  // the last dt passed to step() and its number of substeps, checked once per new dt
  double last_dt = 0.0;
  int last_n = 0;

  explicit Impl(const ArmParams& params);
  void fail_layout(std::string_view what) const {
    throw InputError(fmt::format("physics: model '{}' does not fit the planar arm layout: {}",
                                 p.model_path, what));
  }
  int find(int type, const char* name, bool required) const {
    const int id = mj_name2id(m.get(), type, name);
    if (id < 0 && required) fail_layout(fmt::format("no element named '{}'", name));
    return id;
  }
  void check_x(double x, std::string_view what) const {
    if (!(x >= x_min && x <= x_max)) {
      throw InputError(
          fmt::format("physics: {} must be in [{:.4f}, {:.4f}] m (got {})", what, x_min, x_max, x));
    }
  }
  void read_geometry();
  void compute_servo_inertia(double home_x);
  void set_arm_pose(double hand_x, mjData* data);
  void reset(double hand_x, double theta);
  void apply_control();
  double hand_xdot_now() const;
  // what makes mj_checkPos or mj_checkVel reset the data (mju_isBad: NaN or beyond mjMAXVAL)
  bool state_is_bad() const {
    const auto bad = [](double v) { return !(v >= -mjMAXVAL && v <= mjMAXVAL); };
    for (int i = 0; i < m->nq; ++i) {
      if (bad(d->qpos[i])) return true;
    }
    for (int i = 0; i < nv; ++i) {
      if (bad(d->qvel[i])) return true;
    }
    return false;
  }
  void substep();
};

ArmWorld::Impl::Impl(const ArmParams& params) : p(params) {
  validate(p);

  char error[1000] = "";
  m.reset(mj_loadXML(p.model_path.c_str(), nullptr, error, sizeof(error)));
  if (!m) {
    // MuJoCo's text spans lines (and may quote the file): one line, as every vrl error is
    std::string why;
    for (const char* c = error; *c != '\0'; ++c) {
      const bool space = *c == '\n' || *c == '\r' || *c == '\t' || *c == ' ';
      if (space) {
        if (!why.empty() && why.back() != ' ') why += ' ';
      } else if (static_cast<unsigned char>(*c) >= 0x20) {
        why += *c;
      }
    }
    while (!why.empty() && why.back() == ' ') why.pop_back();
    throw InputError(fmt::format("physics: cannot load model '{}': {}", p.model_path, why));
  }
  d.reset(mj_makeData(m.get()));
  VRL_CHECK(d != nullptr);
  nv = m->nv;
  m->opt.timestep = p.timestep_s;

  const char* joints[3] = {"shoulder", "elbow", "wrist"};
  for (int i = 0; i < 3; ++i) {
    const int j = find(mjOBJ_JOINT, joints[i], true);
    if (m->jnt_type[j] != mjJNT_HINGE) fail_layout(fmt::format("'{}' is not a hinge", joints[i]));
    qadr[static_cast<std::size_t>(i)] = m->jnt_qposadr[j];
    dof[static_cast<std::size_t>(i)] = m->jnt_dofadr[j];
  }
  hand_site = find(mjOBJ_SITE, "hand", true);
  const int pole_joint = find(mjOBJ_JOINT, "pole", false);
  if (p.pole.enabled && pole_joint < 0) {
    throw InputError(fmt::format(
        "physics: pole.enabled is true but model '{}' has no joint 'pole' (use arm_pole.xml)",
        p.model_path));
  }
  if (!p.pole.enabled && pole_joint >= 0) {
    throw InputError(fmt::format(
        "physics: pole.enabled is false but model '{}' has a joint 'pole' (use arm.xml)",
        p.model_path));
  }
  if (nv != (p.pole.enabled ? 4 : 3) || m->nq != nv) {
    fail_layout(fmt::format("expected {} hinge joints, found nv = {}", p.pole.enabled ? 4 : 3, nv));
  }

  // pole parameters go straight into the loaded model, so one file serves all values
  if (p.pole.enabled) {
    if (m->jnt_type[pole_joint] != mjJNT_HINGE) fail_layout("'pole' is not a hinge");
    pole_qadr = m->jnt_qposadr[pole_joint];
    pole_dof = m->jnt_dofadr[pole_joint];
    pole_body = m->jnt_bodyid[pole_joint];
    tip_site = find(mjOBJ_SITE, "pole_tip", true);
    if (m->site_bodyid[tip_site] != pole_body) fail_layout("site 'pole_tip' is not on the pole");
    const double l = p.pole.length_m;
    const double inertia = p.pole.rod_inertia_kgm2;
    m->body_mass[pole_body] = p.pole.mass_kg;
    const double ipos[3] = {0.0, 0.0, l};
    const double iquat[4] = {1.0, 0.0, 0.0, 0.0};
    const double inert[3] = {inertia, inertia, inertia};
    for (int k = 0; k < 3; ++k) {
      m->body_ipos[3 * pole_body + k] = ipos[k];
      m->body_inertia[3 * pole_body + k] = inert[k];
      m->site_pos[3 * tip_site + k] = ipos[k];
    }
    for (int k = 0; k < 4; ++k) m->body_iquat[4 * pole_body + k] = iquat[k];
    m->dof_damping[pole_dof] = p.pole.hinge_damping_Nms;
    m->dof_frictionloss[pole_dof] = p.pole.friction_model == FrictionModel::kConstraint ? p.pole.hinge_friction_Nm : 0.0;
    if (p.pole.friction_model == FrictionModel::kTorque) {
      friction_torque_Nm = p.pole.hinge_friction_Nm;
      friction_slope = p.pole.hinge_friction_Nm / p.pole.friction_velocity_rad_s;
    }
    m->dof_armature[pole_dof] = 0.0;
    // the frictionloss constraint is soft; keep its time constant short but resolvable
    m->dof_solref[mjNREF * pole_dof] = std::max(0.005, 2.0 * p.timestep_s);
    payload_kg = p.pole.mass_kg;
  }
  mj_setConst(m.get(), d.get());

  // a body welded to the world (the base) has a zero Jacobian: its weight adds exactly 0
  for (int b = 1; b < m->nbody; ++b) {
    if (b != pole_body && m->body_mass[b] > 0.0 && m->body_weldid[b] != 0) {
      gravity_bodies.push_back(b);
    }
  }
  jac.assign(static_cast<std::size_t>(3 * nv), 0.0);

  read_geometry();
  const double dz = p.hand_height_m - arm.base_z;
  if (arm.l1 * arm.l1 + arm.l2 * arm.l2 + 2.0 * arm.l1 * arm.l2 * core::portable_cos(kElbowMinRad) <=
      dz * dz) {
    throw InputError(
        fmt::format("physics: hand_height_m {} is out of the arm's reach", p.hand_height_m));
  }
  x_min = arm.x_at_elbow(kElbowMaxRad, dz);
  x_max = arm.x_at_elbow(kElbowMinRad, dz);
  check_x(p.home_x_m, "home_x_m");

  wn = 2.0 * kPi * p.servo.bandwidth_hz;
  zeta = p.servo.damping_ratio;
  compute_servo_inertia(p.home_x_m);
  // mj_kinematics places every geom at every step (about 7 % of a bare mj_step here) although
  // inert geoms are never read; hiding them from the loaded model, after mj_setConst has taken
  // their inertia, skips that work and changes no result (trials.csv, model.vrlm, trace.csv
  // byte-identical). d's geom arrays keep their size and go unused. The last write into the
  // model: after loading it stays constant (it is also copied above, which needs it whole).
  ngeom_loaded = m->ngeom;
  if (geoms_are_inert(*m)) m->ngeom = 0;

  delay_steps =
      p.servo.command_delay_s > 0.0 ? core::steps_per(p.timestep_s, p.servo.command_delay_s) : 0;
  extrapolate_steps = static_cast<int>(std::floor(p.servo.extrapolate_max_s / p.timestep_s + 1e-9));
  ring.assign(static_cast<std::size_t>(delay_steps + 1), Command{});

  reset(p.home_x_m, 0.0);
}

// link lengths and shoulder position come from the file, so IK and MuJoCo always agree
void ArmWorld::Impl::read_geometry() {
  mj_resetData(m.get(), d.get());
  mj_kinematics(m.get(), d.get());
  const int jid[3] = {m->dof_jntid[dof[0]], m->dof_jntid[dof[1]], m->dof_jntid[dof[2]]};
  for (int j : jid) {
    const double* axis = d->xaxis + 3 * j;
    if (std::abs(axis[0]) > 1e-9 || std::abs(axis[1] - 1.0) > 1e-9 || std::abs(axis[2]) > 1e-9) {
      fail_layout("arm joint axes must be +y");
    }
  }
  const double* a0 = d->xanchor + 3 * jid[0];
  const double* a1 = d->xanchor + 3 * jid[1];
  const double* a2 = d->xanchor + 3 * jid[2];
  const double* hs = d->site_xpos + 3 * hand_site;
  if (std::abs(a0[1]) > 1e-9 || std::abs(a1[0] - a0[0]) > 1e-9 || std::abs(a2[0] - a1[0]) > 1e-9 ||
      std::abs(a1[1] - a0[1]) > 1e-9 || std::abs(a2[1] - a0[1]) > 1e-9) {
    fail_layout("at q = 0 the links must point straight up from a shoulder at y = 0");
  }
  if (std::abs(hs[0] - a2[0]) + std::abs(hs[1] - a2[1]) + std::abs(hs[2] - a2[2]) > 1e-9) {
    fail_layout("site 'hand' must lie on the wrist axis");
  }
  if (pole_body >= 0) {
    const double* ap = d->xanchor + 3 * m->body_jntadr[pole_body];
    if (std::abs(ap[0] - a2[0]) + std::abs(ap[1] - a2[1]) + std::abs(ap[2] - a2[2]) > 1e-9) {
      fail_layout("the pole hinge must lie on the hand site");
    }
  }
  arm.base_x = a0[0];
  arm.base_z = a0[2];
  arm.l1 = a1[2] - a0[2];
  arm.l2 = a2[2] - a1[2];
  if (!(arm.l1 > 0.0 && arm.l2 > 0.0)) fail_layout("link lengths must be positive");
}

// the servo's inertia model: the bare arm at home plus the pole's mass as a point load at the
// hand, because a free hinge passes only force to the hand (the pole's own swing is load). It is
// computed on a copy of the model without the pole's mass: the model itself stays as loaded.
void ArmWorld::Impl::compute_servo_inertia(double home_x) {
  std::unique_ptr<mjModel, ModelDeleter> bare(mj_copyModel(nullptr, m.get()));
  VRL_CHECK(bare != nullptr);
  if (pole_body >= 0) {
    bare->body_mass[pole_body] = 0.0;
    for (int k = 0; k < 3; ++k) bare->body_inertia[3 * pole_body + k] = 0.0;
  }
  std::unique_ptr<mjData, DataDeleter> bd(mj_makeData(bare.get()));
  VRL_CHECK(bd != nullptr);
  set_arm_pose(home_x, bd.get());
  mj_kinematics(bare.get(), bd.get());
  mj_comPos(bare.get(), bd.get());
  mj_crb(bare.get(), bd.get());
  std::vector<double> full(static_cast<std::size_t>(nv * nv));
  mj_fullM(bare.get(), full.data(), bd->qM);
  mj_jacSite(bare.get(), bd.get(), jac.data(), nullptr, hand_site);
  for (std::size_t i = 0; i < 3; ++i) {
    for (std::size_t j = 0; j < 3; ++j) {
      const int di = dof[i], dj = dof[j];
      double load = 0.0;
      for (int r = 0; r < 3; ++r)
        load +=
            jac[static_cast<std::size_t>(r * nv + di)] * jac[static_cast<std::size_t>(r * nv + dj)];
      m0[3 * i + j] = full[static_cast<std::size_t>(di * nv + dj)] + payload_kg * load;
    }
  }
}

void ArmWorld::Impl::set_arm_pose(double hand_x, mjData* data) {
  double q1 = 0.0, q2 = 0.0;
  VRL_CHECK(arm.ik(hand_x, p.hand_height_m, q1, q2));
  data->qpos[qadr[0]] = q1;
  data->qpos[qadr[1]] = q2;
  data->qpos[qadr[2]] = -(q1 + q2);
}

void ArmWorld::Impl::reset(double hand_x, double theta) {
  check_x(hand_x, "reset hand_x_m");
  if (!std::isfinite(theta)) throw InputError("physics: reset pole_theta_rad must be finite");
  mj_resetData(m.get(), d.get());
  set_arm_pose(hand_x, d.get());
  // the hand is level, so the pole's joint angle is its world angle: theta = -q
  if (pole_qadr >= 0) d->qpos[pole_qadr] = -theta;
  step_count = 0;
  latest = Command{hand_x, 0.0, 0.0, 0};
  std::fill(ring.begin(), ring.end(), latest);
  ring_pos = 0;
  hand_xdot = 0.0;
  hand_xddot = 0.0;
  // the first half of the first step; its kinematics also serve the readings
  mj_step1(m.get(), d.get());
  step1_done = true;
  xdot_now = hand_xdot_now();
}

double ArmWorld::Impl::hand_xdot_now() const {
  const Planar::Jac j = arm.jac(d->qpos[qadr[0]], d->qpos[qadr[1]]);
  return j.xx1 * d->qvel[dof[0]] + j.xx2 * d->qvel[dof[1]];
}

// runs after mj_step1, so kinematics and Jacobians are those of the current state
void ArmWorld::Impl::apply_control() {
  // the delay line: the servo sees the set point that was latest delay_steps ago
  ring[ring_pos] = latest;
  ring_pos = (ring_pos + 1) % ring.size();
  const Command& c = ring[ring_pos];

  // extrapolate the set point with its own derivatives, then hold it
  const std::int64_t age = step_count - delay_steps - c.issued_step;
  const double tau =
      static_cast<double>(std::clamp<std::int64_t>(age, 0, extrapolate_steps)) * p.timestep_s;
  double x = c.x + c.xd * tau + 0.5 * c.xdd * tau * tau;
  double xd = c.xd + c.xdd * tau;
  double xdd = c.xdd;
  if (age > extrapolate_steps) xd = xdd = 0.0;

  // static gain error about home, then the controller's soft workspace limits
  const double gain = 1.0 + p.servo.tracking_gain_error;
  x = p.home_x_m + gain * (x - p.home_x_m);
  xd *= gain;
  xdd *= gain;
  if (x < x_min || x > x_max) {
    x = std::clamp(x, x_min, x_max);
    xd = xdd = 0.0;
  }

  // joint reference by closed-form IK; the wrist keeps the hand level
  double q1 = 0.0, q2 = 0.0;
  VRL_CHECK(arm.ik(x, p.hand_height_m, q1, q2));
  const Planar::Trig t = Planar::trig(q1, q2);
  const Planar::Jac j = arm.jac(t);
  const double ff = p.servo.feedforward_gain;
  const auto v = solve(j, ff * xd, 0.0);
  const auto h = arm.jdot_qdot(t, v[0], v[1]);
  const auto a = solve(j, ff * xdd - h[0], -h[1]);
  const double q_ref[3] = {q1, q2, -(q1 + q2)};
  const double v_ref[3] = {v[0], v[1], -(v[0] + v[1])};
  const double a_ref[3] = {a[0], a[1], -(a[0] + a[1])};

  double acc[3];
  for (std::size_t i = 0; i < 3; ++i) {
    const double e = q_ref[i] - d->qpos[qadr[i]];
    const double ed = v_ref[i] - d->qvel[dof[i]];
    acc[i] = wn * wn * e + 2.0 * zeta * wn * ed + a_ref[i];
  }

  // gravity compensation: arm links plus the pole's weight at the hand
  double grav[3] = {0.0, 0.0, 0.0};
  const double* g = m->opt.gravity;
  const auto add_load = [&](double mass) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::size_t col = static_cast<std::size_t>(dof[i]);
      const std::size_t n = static_cast<std::size_t>(nv);
      grav[i] -= mass * (jac[col] * g[0] + jac[n + col] * g[1] + jac[2 * n + col] * g[2]);
    }
  };
  for (int b : gravity_bodies) {
    mj_jacBodyCom(m.get(), d.get(), jac.data(), nullptr, b);
    add_load(m->body_mass[b]);
  }
  if (payload_kg > 0.0) {
    mj_jacSite(m.get(), d.get(), jac.data(), nullptr, hand_site);
    add_load(payload_kg);
  }

  for (std::size_t i = 0; i < 3; ++i) {
    double tau_i = grav[i];
    for (std::size_t k = 0; k < 3; ++k) tau_i += m0[3 * i + k] * acc[k];
    d->qfrc_applied[dof[i]] = tau_i;
  }

  // the hinge's regularised Coulomb friction, when it is a torque rather than MuJoCo's constraint
  if (friction_torque_Nm > 0.0) {
    const double w = d->qvel[pole_dof];
    d->qfrc_applied[pole_dof] = -std::clamp(friction_slope * w, -friction_torque_Nm, friction_torque_Nm);
  }
}

// mj_step1 (positions and velocities: kinematics, inertia, bias forces) depends only on the
// state, never on the applied forces, so it runs at the end of a substep for the new state:
// its kinematics serve the readings (site positions) and it is the first half of the next
// substep. A separate mj_kinematics for the readings cost a fifth of a substep.
// A diverged state is the exception: mj_step1 would reset it (mj_checkPos, mj_checkVel) before
// the readings saw it, so there the readings get plain kinematics of the diverged state and the
// reset waits for the next substep, as it did when mj_step1 ran first.
void ArmWorld::Impl::substep() {
  if (!step1_done) mj_step1(m.get(), d.get());
  const double xdot_before = xdot_now;
  apply_control();
  mj_step2(m.get(), d.get());
  ++step_count;
  if (state_is_bad()) {
    mj_kinematics(m.get(), d.get());
    step1_done = false;
  } else {
    mj_step1(m.get(), d.get());
    step1_done = true;
  }
  xdot_now = hand_xdot_now();
  hand_xdot = xdot_now;
  hand_xddot = (xdot_now - xdot_before) / p.timestep_s;
}

ArmWorld::ArmWorld(const ArmParams& params) : impl_(std::make_unique<Impl>(params)) {}
ArmWorld::~ArmWorld() = default;
ArmWorld::ArmWorld(ArmWorld&&) noexcept = default;
ArmWorld& ArmWorld::operator=(ArmWorld&&) noexcept = default;

void ArmWorld::reset(double hand_x_m, double pole_theta_rad) {
  impl_->reset(hand_x_m, pole_theta_rad);
}

void ArmWorld::command_hand(double x_m, double xdot_m_s, double xddot_m_s2) {
  Impl& s = *impl_;
  if (!std::isfinite(xdot_m_s) || !std::isfinite(xddot_m_s2)) {
    throw InputError(
        fmt::format("physics: command_hand velocity and acceleration must be "
                    "finite (got {}, {})",
                    xdot_m_s, xddot_m_s2));
  }
  s.check_x(x_m, "command_hand x_m");
  s.latest = Command{x_m, xdot_m_s, xddot_m_s2, s.step_count};
}

void ArmWorld::step(double dt_s) {
  Impl& s = *impl_;
  // callers step by one dt over and over: check and divide it once
  if (dt_s != s.last_dt || s.last_n == 0) {
    VRL_CHECK(core::divides_exactly(s.p.timestep_s, dt_s));
    s.last_n = core::steps_per(s.p.timestep_s, dt_s);
    s.last_dt = dt_s;
  }
  for (int i = 0; i < s.last_n; ++i) s.substep();
}

double ArmWorld::time_s() const {
  return static_cast<double>(impl_->step_count) * impl_->p.timestep_s;
}
double ArmWorld::timestep_s() const { return impl_->p.timestep_s; }

double ArmWorld::hand_x_m() const { return impl_->d->site_xpos[3 * impl_->hand_site]; }
double ArmWorld::hand_xdot_m_s() const { return impl_->hand_xdot; }
double ArmWorld::hand_xddot_m_s2() const { return impl_->hand_xddot; }
double ArmWorld::hand_z_m() const { return impl_->d->site_xpos[3 * impl_->hand_site + 2]; }

bool ArmWorld::has_pole() const { return impl_->pole_qadr >= 0; }

// all hinges are parallel to y, so the pole's world angle is the sum of the joint angles
double ArmWorld::pole_theta_rad() const {
  const Impl& s = *impl_;
  if (s.pole_qadr < 0) return 0.0;
  const double* q = s.d->qpos;
  return -(q[s.qadr[0]] + q[s.qadr[1]] + q[s.qadr[2]] + q[s.pole_qadr]);
}

double ArmWorld::pole_theta_dot_rad_s() const {
  const Impl& s = *impl_;
  if (s.pole_dof < 0) return 0.0;
  const double* v = s.d->qvel;
  return -(v[s.dof[0]] + v[s.dof[1]] + v[s.dof[2]] + v[s.pole_dof]);
}

std::array<double, 3> ArmWorld::marker_position(Marker marker) const {
  const Impl& s = *impl_;
  const int site = marker == Marker::kHand ? s.hand_site : s.tip_site;
  VRL_CHECK(site >= 0);
  const double* x = s.d->site_xpos + 3 * site;
  return {x[0], x[1], x[2]};
}

double ArmWorld::hand_x_min_m() const { return impl_->x_min; }
double ArmWorld::hand_x_max_m() const { return impl_->x_max; }
double ArmWorld::gravity_m_s2() const { return -impl_->m->opt.gravity[2]; }

mjModel* copy_mujoco_model(const ArmWorld& world) {
  // mj_copyModel lays the copy out by the sizes, so it needs the model whole: copy from a
  // shallow copy of the struct that shows the hidden geoms (the world's model is not touched),
  // then hide them in the copy as the world does
  mjModel whole = *world.impl_->m;
  whole.ngeom = world.impl_->ngeom_loaded;
  mjModel* copy = mj_copyModel(nullptr, &whole);
  VRL_CHECK(copy != nullptr);
  copy->ngeom = world.impl_->m->ngeom;
  return copy;
}

}  // namespace vrl::physics
