#include "kinefit/ik/penalty_solver.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <utility>

#include "kinefit/common/error.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/so3.h"

namespace kinefit {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Eigen::VectorXd;

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0.0; }
bool NonNegativeFinite(double v) { return std::isfinite(v) && v >= 0.0; }

void Require(bool ok, const std::string& field, const std::string& rule, double got) {
  if (!ok) throw InputError(fmt::format("PenaltyOptions.{} must be {}, got {}", field, rule, got));
}

// A ball joint (7.1): a spring between the origins of its two joint frames.
struct JointSpring {
  int parent = -1, child = -1;
  Vec3 a_parent = Vec3::Zero();  // the parent's joint-frame origin, parent segment frame
  Vec3 a_child = Vec3::Zero();   // the child's joint-frame origin, child segment frame
  Mat3 R_parent_jointP = Mat3::Identity();
  Mat3 R_child_jointC = Mat3::Identity();
  double stiffness = 0.0;  // cG
};

// A tracking component (7.2, 7.3): the body sensor on `body` and its motion sensor.
struct SensorSpring {
  int body = -1;
  Vec3 a = Vec3::Zero();  // body-sensor position, segment frame
  Mat3 R_segment_sensor = Mat3::Identity();
  double c_position = 0.0;     // cT of the position; 0 when the sensor measures none
  double c_orientation = 0.0;  // cT of the orientation; 0 when the sensor measures none
};

// A joint restriction (7.4) locking `axis` of the parent joint frame: e_u¹ · e_w² = 0 with
// (u, w) the cyclic successors of the axis (axis 3: e₁¹ · e₂² as in the thesis).
struct LockSpring {
  int joint = -1, parent = -1, child = -1;
  int axis_u = 0, axis_w = 0;
  Mat3 R_parent_lock = Mat3::Identity();  // the parent joint frame turned by the prescribed angle
  Mat3 R_child_jointC = Mat3::Identity();
  double stiffness = 0.0;  // cGE
  double t_begin_s = 0.0, t_end_s = 0.0;
};

// One tracking component's pull this frame (stiffness 0: absent).
struct SensorTarget {
  Vec3 p_world = Vec3::Zero();
  Mat3 R_world = Mat3::Identity();
  double c_position = 0.0;
  double c_orientation = 0.0;
  bool measured = false;  // a valid sample this frame: counts in the error statistics
};

// ∂f/∂δ in 6×6 blocks. Rows: (F, M) of one body; columns: (d, ω) of one body, d the
// displacement of its pivot, ω a world-frame rotation (R ← exp(ω) R).
struct TreeBlocks {
  std::vector<Mat6> diag;          // per body
  std::vector<Mat6> child_parent;  // per joint: ∂f_child / ∂δ_parent
  std::vector<Mat6> parent_child;  // per joint: ∂f_parent / ∂δ_child
  void Resize(std::size_t bodies, std::size_t joints) {
    diag.assign(bodies, Mat6::Zero());
    child_parent.assign(joints, Mat6::Zero());
    parent_child.assign(joints, Mat6::Zero());
  }
  void SetZero() {
    for (Mat6& m : diag) m.setZero();
    for (Mat6& m : child_parent) m.setZero();
    for (Mat6& m : parent_child) m.setZero();
  }
};

// Point spring on body b, F = c (q − p) at p = x + r (7.2; each side of 7.1), moved to the
// pivot with M = r × F (7.5, 7.6). With dp = d − r̂ ω:
//   ∂F/∂d = −c I,  ∂F/∂ω = c r̂,  ∂M/∂d = −c r̂,  ∂M/∂ω = F̂ r̂ + c r̂ r̂.
void AddPointSpringSelf(double c, const Vec3& r, const Vec3& F, Mat6& D) {
  const Mat3 r_hat = Hat(r);
  D.block<3, 3>(0, 0).diagonal().array() -= c;
  D.block<3, 3>(0, 3) += c * r_hat;
  D.block<3, 3>(3, 0) -= c * r_hat;
  D.block<3, 3>(3, 3) += Hat(F) * r_hat + c * r_hat * r_hat;
}

// The same spring's dependence on the other end q = x_o + r_o on body o.
void AddPointSpringCross(double c, const Vec3& r, const Vec3& r_other, Mat6& C) {
  const Mat3 r_hat = Hat(r), ro_hat = Hat(r_other);
  C.block<3, 3>(0, 0).diagonal().array() += c;
  C.block<3, 3>(0, 3) -= c * ro_hat;
  C.block<3, 3>(3, 0) += c * r_hat;
  C.block<3, 3>(3, 3) -= c * r_hat * ro_hat;
}

// Solves A x = b for a block matrix whose off-diagonal blocks couple only a child and its
// parent (thesis 7.8: entries off the diagonal only for two bodies joined by a joint).
// Gaussian elimination leaves first: eliminating a body changes only its parent's
// diagonal block, so there is no fill-in and the cost is O(N) 6×6 operations. Bodies are
// stored parents first, so descending index order visits children before parents.
// `diag` and `b` are overwritten (Schur complements, then x). False: a pivot block failed.
template <typename Factor, typename IsGood>
bool SolveBlockTree(const std::vector<int>& parent_of, const std::vector<int>& parent_joint, std::vector<Mat6>& diag,
                    const std::vector<Mat6>& child_parent, const std::vector<Mat6>& parent_child,
                    std::vector<Factor>& factors, VectorXd& b, IsGood is_good) {
  const int n = static_cast<int>(diag.size());
  for (int c = n - 1; c >= 1; --c) {
    const int p = parent_of[c], j = parent_joint[c];
    factors[c].compute(diag[c]);
    if (!is_good(factors[c])) return false;
    const Mat6 X = factors[c].solve(child_parent[j]);
    diag[p].noalias() -= parent_child[j] * X;
    const Vec6 y = factors[c].solve(b.segment<6>(6 * c));
    b.segment<6>(6 * p).noalias() -= parent_child[j] * y;
  }
  factors[0].compute(diag[0]);
  if (!is_good(factors[0])) return false;
  Vec6 x = factors[0].solve(b.segment<6>(0));
  b.segment<6>(0) = x;
  for (int c = 1; c < n; ++c) {
    const Vec6 r = b.segment<6>(6 * c) - child_parent[parent_joint[c]] * b.segment<6>(6 * parent_of[c]);
    x = factors[c].solve(r);
    b.segment<6>(6 * c) = x;
  }
  return true;
}

// LU pivots with a reciprocal condition below this are singular (the thesis's J must be
// regular, 7.8: a body with too few springs makes it singular).
constexpr double kSingularRcond = 1e-14;
// Marquardt's diagonal is floored at this fraction of its largest entry, so a direction
// nothing resists (an unobserved DOF) is still damped.
constexpr double kDiagonalFloor = 1e-6;
// Robust mode: a step is accepted when it achieves this fraction of the predicted
// decrease of U (the usual trust-region threshold).
constexpr double kMinGainRatio = 1e-4;
// Robust mode: a predicted decrease of U below this fraction of U is rounding noise
// (U sums O(10–100) terms, each rounded to ~1e-16 relative).
constexpr double kEnergyResolution = 1e-13;
// Robust mode: a step with μ below this is (nearly) a Newton step: it may declare convergence.
constexpr double kNewtonLikeDamping = 1e-3;
// Robust mode: the smallest μ (keeps the damping update away from 0).
constexpr double kMinLmDamping = 1e-15;
// The characteristic size of a body (for the step norm) is at least this: a segment of a
// human is not smaller.
constexpr double kMinBodySize_m = 0.1;

}  // namespace

void PenaltyOptions::Validate() const {
  Require(PositiveFinite(joint_stiffness), "joint_stiffness", "a positive finite joint stiffness (N/m)", joint_stiffness);
  Require(PositiveFinite(position_stiffness), "position_stiffness", "a positive finite position-sensor stiffness (N/m)",
          position_stiffness);
  Require(PositiveFinite(orientation_stiffness), "orientation_stiffness", "a positive finite orientation-sensor stiffness (N·m/rad)",
          orientation_stiffness);
  if (lock_stiffness) {
    Require(PositiveFinite(*lock_stiffness), "lock_stiffness", "a positive finite lock stiffness (N·m) when set",
            *lock_stiffness);
  }
  Require(PositiveFinite(hard_lock_stiffness), "hard_lock_stiffness", "a positive finite stiffness (N·m)",
          hard_lock_stiffness);
  for (std::size_t i = 0; i < joint_overrides.size(); ++i) {
    const auto& o = joint_overrides[i];
    if (o.joint.empty()) throw InputError(fmt::format("PenaltyOptions.joint_overrides[{}] must name a joint", i));
    Require(PositiveFinite(o.stiffness), fmt::format("joint_overrides[{}] ('{}').stiffness", i, o.joint),
            "a positive finite joint stiffness (N/m)", o.stiffness);
    for (std::size_t k = 0; k < i; ++k) {
      if (joint_overrides[k].joint == o.joint) {
        throw InputError(fmt::format("PenaltyOptions.joint_overrides must name each joint once; '{}' is at [{}] and [{}]",
                                     o.joint, k, i));
      }
    }
  }
  for (std::size_t i = 0; i < sensor_overrides.size(); ++i) {
    const auto& o = sensor_overrides[i];
    if (o.sensor.empty()) throw InputError(fmt::format("PenaltyOptions.sensor_overrides[{}] must name a sensor", i));
    if (o.position) {
      Require(NonNegativeFinite(*o.position), fmt::format("sensor_overrides[{}] ('{}').position", i, o.sensor),
              "a finite stiffness ≥ 0 (N/m)", *o.position);
    }
    if (o.orientation) {
      Require(NonNegativeFinite(*o.orientation), fmt::format("sensor_overrides[{}] ('{}').orientation", i, o.sensor),
              "a finite stiffness ≥ 0 (N·m/rad)", *o.orientation);
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (sensor_overrides[k].sensor == o.sensor) {
        throw InputError(fmt::format(
            "PenaltyOptions.sensor_overrides must name each sensor once; '{}' is at [{}] and [{}]", o.sensor, k, i));
      }
    }
  }
  Require(PositiveFinite(step_tolerance), "step_tolerance", "a positive finite step length (the solve stops below it)", step_tolerance);
  Require(std::isfinite(min_damping) && min_damping > 0.0 && min_damping < 1.0, "min_damping", "a smallest step fraction in (0, 1)",
          min_damping);
  Require(max_newton_steps >= 1, "max_newton_steps", "at least 1", max_newton_steps);
  Require(PositiveFinite(lm_initial_damping), "lm_initial_damping", "a positive finite damping", lm_initial_damping);
  Require(std::isfinite(lm_max_damping) && lm_max_damping > lm_initial_damping, "lm_max_damping",
          fmt::format("finite and larger than lm_initial_damping ({})", lm_initial_damping), lm_max_damping);
}

struct PenaltySolver::Impl {
  Impl(const Model& m, const PenaltyOptions& o);

  // --- set-up, fixed after construction ---
  Model model;
  PenaltyOptions options;
  std::size_t num_bodies = 0;
  std::vector<int> parent_of;     // per body: the parent body, −1 for the root
  std::vector<int> parent_joint;  // per body: the joint to the parent, −1 for the root
  std::vector<JointSpring> joints;
  std::vector<SensorSpring> sensors;
  std::vector<LockSpring> locks;
  std::vector<Vec3> pivot;         // per body, segment frame: the point it turns about (robust mode)
  std::vector<Vec3> origin;        // per body: zeros, the thesis's segment origins
  std::vector<double> body_size_m;  // per body: the radius its attachments lie within (step norm)

  // --- per-frame working data, allocated here once ---
  std::vector<SensorTarget> targets;
  std::vector<char> lock_active;
  std::vector<Pose> bodies, trial;  // per body: (pivot position, R_world_segment)
  VectorXd phi, phi_trial;          // faithful: the rotation vectors φ of y
  VectorXd f, f_trial, step, lm_diag;
  TreeBlocks J;                     // ∂f/∂δ (faithful: then ∂f/∂y)
  std::vector<Mat6> sym_diag, sym_child_parent, sym_parent_child;  // robust: −sym(J)
  std::vector<Mat6> work_diag;
  std::vector<Eigen::PartialPivLU<Mat6>> lu;
  std::vector<Eigen::LLT<Mat6>> llt;
  KinematicsData kinematics;
  State last_state;
  bool seeded = false;

  // Fills per-sensor pulls and lock activity for `t`. A sample with quality 0 is absent
  // (holding it at its last value, thesis 8.3, is the tracker's DropoutPolicy::kHold).
  void FillTargets(const FrameTargets& t, std::vector<SensorTarget>& out, std::vector<char>& lock_on) const;
  // Sums every spring's force and moment on each body about its pivot (7.1–7.6) into `out`
  // (size 6N) and returns the potential energy U; adds ∂f/∂δ into `blocks` when given.
  double Evaluate(const std::vector<Pose>& X, const std::vector<Vec3>& piv, const std::vector<SensorTarget>& tg,
                  const std::vector<char>& lock_on, VectorXd& out, TreeBlocks* blocks) const;
  // Columns for φ instead of ω: ω = J_l(φ) φ̇ with the left Jacobian J_l(φ) = J_r(−φ).
  void ToRotationVectorColumns(const VectorXd& rotation_vectors, TreeBlocks& blocks) const;

  void Seed(const State& state);
  FrameReport SolveFaithful();
  FrameReport SolveRobust();
  // Robust mode's step: each body turns about its pivot; a child's pivot follows its
  // parent's joint point exactly, plus the linearised change of the joint gap.
  void Retract(const std::vector<Pose>& from, const VectorXd& delta, std::vector<Pose>& to) const;
  double StepSize_m(const VectorXd& delta) const;
  void BuildSymmetric();
  void Finish(FrameReport& report, State& state, std::span<Pose> X_world_segment);
};

PenaltySolver::Impl::Impl(const Model& m, const PenaltyOptions& o)
    : model(m), options(o), kinematics(m), last_state(State::Reference(m)) {
  if (!model.IsBallModel()) {
    throw InputError("the penalty solver (--solver penalty) handles the thesis's models only: ball joints and a free "
                     "root, without couplers, locked or clamped coordinates; use the default solver (--solver lm) for '" +
                     model.name() + "'");
  }
  num_bodies = model.segments().size();
  const std::size_t nj = model.joints().size();
  parent_of.assign(num_bodies, -1);
  parent_joint.assign(num_bodies, -1);
  for (std::size_t b = 0; b < num_bodies; ++b) {
    const int j = model.segments()[b].parent_joint;
    parent_joint[b] = j;
    if (j >= 0) {
      parent_of[b] = model.joints()[j].parent;
      assert(parent_of[b] < static_cast<int>(b) && "segments are stored parents first");
    }
  }

  auto unknown = [](const std::string& what, const std::string& name, const std::string& field, auto&& items) {
    std::string known;
    for (const auto& x : items) known += (known.empty() ? "" : ", ") + x.name;
    return InputError(fmt::format("PenaltyOptions.{}: the model has no {} '{}' (it has: {})", field, what, name, known));
  };

  joints.resize(nj);
  for (std::size_t j = 0; j < nj; ++j) {
    const Joint& joint = model.joints()[j];
    JointSpring& s = joints[j];
    s.parent = joint.parent;
    s.child = joint.child;
    s.a_parent = joint.X_parent_jointP.p;
    s.a_child = joint.X_child_jointC.p;
    s.R_parent_jointP = joint.X_parent_jointP.R;
    s.R_child_jointC = joint.X_child_jointC.R;
    s.stiffness = options.joint_stiffness;
  }
  for (const PenaltyJointStiffness& jo : options.joint_overrides) {
    const int j = model.FindJoint(jo.joint);
    if (j < 0) throw unknown("joint", jo.joint, "joint_overrides", model.joints());
    joints[j].stiffness = jo.stiffness;
  }

  sensors.resize(model.sensors().size());
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const Sensor& sensor = model.sensors()[i];
    SensorSpring& s = sensors[i];
    s.body = sensor.segment;
    s.a = sensor.X_segment_sensor.p;
    s.R_segment_sensor = sensor.X_segment_sensor.R;
    s.c_position = MeasuresPosition(sensor.kind) ? options.position_stiffness : 0.0;
    s.c_orientation = MeasuresOrientation(sensor.kind) ? options.orientation_stiffness : 0.0;
  }
  for (const PenaltySensorStiffness& so : options.sensor_overrides) {
    const int i = model.FindSensor(so.sensor);
    if (i < 0) throw unknown("sensor", so.sensor, "sensor_overrides", model.sensors());
    const SensorKind kind = model.sensors()[i].kind;
    if (so.position && MeasuresPosition(kind)) sensors[i].c_position = *so.position;
    if (so.orientation && MeasuresOrientation(kind)) sensors[i].c_orientation = *so.orientation;
  }

  for (const JointLock& l : model.locks()) {
    LockSpring s;
    const Joint& joint = model.joints()[l.joint];
    s.joint = l.joint;
    s.parent = joint.parent;
    s.child = joint.child;
    s.axis_u = (l.axis + 1) % 3;
    s.axis_w = (l.axis + 2) % 3;
    // A prescribed angle α turns the parent's reference axes about the locked axis, so
    // e_u · e_w = 0 holds at rotation α instead of 0 (the thesis locks at 0).
    s.R_parent_lock = joint.X_parent_jointP.R * AxisRotation(l.axis, l.angle_rad);
    s.R_child_jointC = joint.X_child_jointC.R;
    s.stiffness = l.mode == LockMode::kHard ? options.hard_lock_stiffness : options.lock_stiffness.value_or(l.stiffness);
    s.t_begin_s = l.t_begin_s;
    s.t_end_s = l.t_end_s;
    locks.push_back(s);
  }

  // Pivots (robust mode): a child body turns about its proximal joint, so a rotation step
  // never opens that joint (thesis, end of example 7.2). The root turns about its centre
  // of stiffness, the stiffness-weighted mean of its attachment points, which decouples
  // its translation from its rotation as far as a point can.
  origin.assign(num_bodies, Vec3::Zero());
  pivot.assign(num_bodies, Vec3::Zero());
  for (std::size_t b = 1; b < num_bodies; ++b) pivot[b] = joints[parent_joint[b]].a_child;
  {
    Vec3 sum = Vec3::Zero();
    double weight = 0.0;
    for (const JointSpring& s : joints) {
      if (s.parent == 0) {
        sum += s.stiffness * s.a_parent;
        weight += s.stiffness;
      }
    }
    for (const SensorSpring& s : sensors) {
      if (s.body == 0 && s.c_position > 0.0) {
        sum += s.c_position * s.a;
        weight += s.c_position;
      }
    }
    if (weight > 0.0) pivot[0] = sum / weight;
  }
  body_size_m.assign(num_bodies, kMinBodySize_m);
  auto grow = [&](int b, const Vec3& a) { body_size_m[b] = std::max(body_size_m[b], (a - pivot[b]).norm()); };
  for (const JointSpring& s : joints) {
    grow(s.parent, s.a_parent);
    grow(s.child, s.a_child);
  }
  for (const SensorSpring& s : sensors) grow(s.body, s.a);

  const std::size_t n = 6 * num_bodies;
  targets.resize(sensors.size());
  lock_active.assign(locks.size(), 0);
  bodies.resize(num_bodies);
  trial.resize(num_bodies);
  phi = VectorXd::Zero(3 * num_bodies);
  phi_trial = VectorXd::Zero(3 * num_bodies);
  f = VectorXd::Zero(n);
  f_trial = VectorXd::Zero(n);
  step = VectorXd::Zero(n);
  lm_diag = VectorXd::Zero(n);
  J.Resize(num_bodies, nj);
  sym_diag.assign(num_bodies, Mat6::Zero());
  sym_child_parent.assign(nj, Mat6::Zero());
  sym_parent_child.assign(nj, Mat6::Zero());
  work_diag.assign(num_bodies, Mat6::Zero());
  lu.resize(num_bodies);
  llt.resize(num_bodies);
}

void PenaltySolver::Impl::FillTargets(const FrameTargets& t, std::vector<SensorTarget>& out,
                                      std::vector<char>& lock_on) const {
  if (t.samples.size() != sensors.size()) {
    throw InputError(fmt::format("PenaltySolver: FrameTargets at t = {} s holds {} samples; the model has {} sensors",
                                 t.time_s, t.samples.size(), sensors.size()));
  }
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const Sample& sample = t.samples[i];
    SensorTarget& target = out[i];
    // Quality in (0, 1] scales the stiffness; 0 removes the tracking component.
    const double factor = sample.valid() ? std::min(sample.quality, 1.0) : 0.0;
    target.measured = sample.valid();
    target.c_position = factor * sensors[i].c_position;
    target.c_orientation = factor * sensors[i].c_orientation;
    target.p_world = sample.p_world;
    target.R_world = sample.R_world;
  }
  for (std::size_t k = 0; k < locks.size(); ++k) {
    lock_on[k] = t.time_s >= locks[k].t_begin_s && t.time_s <= locks[k].t_end_s;
  }
}

double PenaltySolver::Impl::Evaluate(const std::vector<Pose>& X, const std::vector<Vec3>& piv,
                                     const std::vector<SensorTarget>& tg, const std::vector<char>& lock_on,
                                     VectorXd& out, TreeBlocks* blocks) const {
  out.setZero();
  double energy = 0.0;
  // Ball joints (7.1): F_C = cG (p_P − p_C) on the child at its joint point, −F_C on the parent.
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const JointSpring& s = joints[j];
    const int P = s.parent, C = s.child;
    const Vec3 r_P = X[P].R * (s.a_parent - piv[P]);
    const Vec3 r_C = X[C].R * (s.a_child - piv[C]);
    const Vec3 gap = (X[P].p + r_P) - (X[C].p + r_C);
    const Vec3 F_C = s.stiffness * gap;
    out.segment<3>(6 * C) += F_C;
    out.segment<3>(6 * C + 3) += r_C.cross(F_C);
    out.segment<3>(6 * P) -= F_C;
    out.segment<3>(6 * P + 3) -= r_P.cross(F_C);
    energy += 0.5 * s.stiffness * gap.squaredNorm();
    if (blocks) {
      AddPointSpringSelf(s.stiffness, r_C, F_C, blocks->diag[C]);
      AddPointSpringSelf(s.stiffness, r_P, -F_C, blocks->diag[P]);
      AddPointSpringCross(s.stiffness, r_C, r_P, blocks->child_parent[j]);
      AddPointSpringCross(s.stiffness, r_P, r_C, blocks->parent_child[j]);
    }
  }
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const SensorSpring& s = sensors[i];
    const SensorTarget& t = tg[i];
    const int b = s.body;
    // Position tracking (7.2): F = cT (z − x) at the body sensor, no moment of its own.
    if (t.c_position > 0.0) {
      const Vec3 r = X[b].R * (s.a - piv[b]);
      const Vec3 e = t.p_world - (X[b].p + r);
      const Vec3 F = t.c_position * e;
      out.segment<3>(6 * b) += F;
      out.segment<3>(6 * b + 3) += r.cross(F);
      energy += 0.5 * t.c_position * e.squaredNorm();
      if (blocks) AddPointSpringSelf(t.c_position, r, F, blocks->diag[b]);
    }
    // Orientation tracking (7.3): M = cT φ v, (v, φ) the axis-angle turning the body
    // sensor onto the motion sensor, world frame: θ = log(R_motion R_bodysensorᵀ).
    // Turning the body by ω gives exp(θ') = exp(θ) exp(−ω), so ∂θ/∂ω = −J_r⁻¹(θ).
    if (t.c_orientation > 0.0) {
      const Vec3 theta = LogSO3(t.R_world * (X[b].R * s.R_segment_sensor).transpose());
      out.segment<3>(6 * b + 3) += t.c_orientation * theta;
      energy += 0.5 * t.c_orientation * theta.squaredNorm();
      if (blocks) blocks->diag[b].block<3, 3>(3, 3) -= t.c_orientation * RightJacobianInverseSO3(theta);
    }
  }
  // Joint restrictions (7.4): M_C = cGE (u·w)(u × w) on the child, −M_C on the parent;
  // U = ½ cGE (u·w)². With du = −û ω_P, dw = −ŵ ω_C: d(u·w) = nᵀ(ω_P − ω_C) and
  // dn = ŵ û ω_P − û ŵ ω_C, n = u × w.
  for (std::size_t k = 0; k < locks.size(); ++k) {
    if (!lock_on[k]) continue;
    const LockSpring& l = locks[k];
    const Vec3 u = X[l.parent].R * l.R_parent_lock.col(l.axis_u);
    const Vec3 w = X[l.child].R * l.R_child_jointC.col(l.axis_w);
    const double s = u.dot(w);
    const Vec3 n = u.cross(w);
    const Vec3 M_C = l.stiffness * s * n;
    out.segment<3>(6 * l.child + 3) += M_C;
    out.segment<3>(6 * l.parent + 3) -= M_C;
    energy += 0.5 * l.stiffness * s * s;
    if (blocks) {
      const Mat3 nn = n * n.transpose();
      const Mat3 K_P = l.stiffness * (nn + s * Hat(w) * Hat(u));  // ∂M_C/∂ω_P
      const Mat3 K_C = l.stiffness * (nn + s * Hat(u) * Hat(w));  // −∂M_C/∂ω_C
      blocks->diag[l.child].block<3, 3>(3, 3) -= K_C;
      blocks->diag[l.parent].block<3, 3>(3, 3) -= K_P;
      blocks->child_parent[l.joint].block<3, 3>(3, 3) += K_P;
      blocks->parent_child[l.joint].block<3, 3>(3, 3) += K_C;
    }
  }
  return energy;
}

void PenaltySolver::Impl::ToRotationVectorColumns(const VectorXd& rotation_vectors, TreeBlocks& blocks) const {
  auto left_jacobian = [&](std::size_t b) { return RightJacobianSO3(-rotation_vectors.segment<3>(3 * b)); };
  auto scale_rotation_columns = [](Mat6& block, const Mat3& J_left) {
    const Eigen::Matrix<double, 6, 3> cols = block.rightCols<3>() * J_left;
    block.rightCols<3>() = cols;
  };
  for (std::size_t b = 0; b < num_bodies; ++b) scale_rotation_columns(blocks.diag[b], left_jacobian(b));
  for (std::size_t j = 0; j < joints.size(); ++j) {
    scale_rotation_columns(blocks.child_parent[j], left_jacobian(joints[j].parent));
    scale_rotation_columns(blocks.parent_child[j], left_jacobian(joints[j].child));
  }
}

void PenaltySolver::Impl::Seed(const State& state) {
  CalcForwardKinematics(model, state, kinematics);
  const std::vector<Vec3>& piv = options.faithful ? origin : pivot;
  for (std::size_t b = 0; b < num_bodies; ++b) {
    const Pose& X = kinematics.X_world_segment[b];
    bodies[b] = {X.R, X.p + X.R * piv[b]};
  }
  seeded = true;
}

void PenaltySolver::Impl::Retract(const std::vector<Pose>& from, const VectorXd& delta, std::vector<Pose>& to) const {
  for (std::size_t b = 0; b < num_bodies; ++b) {
    const Vec3 d = delta.segment<3>(6 * b);
    const Vec3 w = delta.segment<3>(6 * b + 3);
    to[b].R = ExpSO3(w) * from[b].R;
    if (b == 0) {
      to[b].p = from[b].p + d;
      continue;
    }
    // The child's pivot is its joint point: keep it at the parent's (moved) joint point
    // plus the old gap plus the gap's linearised change d − (d_P + ω_P × r_P).
    const int P = parent_of[b];
    const Vec3 a = joints[parent_joint[b]].a_parent - pivot[P];
    const Vec3 r_old = from[P].R * a;
    const Vec3 joint_old = from[P].p + r_old;
    const Vec3 joint_new = to[P].p + to[P].R * a;
    const Vec3 joint_move = delta.segment<3>(6 * P) + delta.segment<3>(6 * P + 3).cross(r_old);
    to[b].p = joint_new + (from[b].p - joint_old) + (d - joint_move);
  }
}

double PenaltySolver::Impl::StepSize_m(const VectorXd& delta) const {
  double largest = 0.0;
  for (std::size_t b = 0; b < num_bodies; ++b) {
    largest = std::max(largest, delta.segment<3>(6 * b).norm() + body_size_m[b] * delta.segment<3>(6 * b + 3).norm());
  }
  return largest;
}

void PenaltySolver::Impl::BuildSymmetric() {
  // f = −∇U, so −J is U's Hessian up to an antisymmetric part −½ M̂ per body that
  // vanishes at equilibrium; its symmetric part is the Newton matrix.
  double largest = 0.0;
  for (std::size_t b = 0; b < num_bodies; ++b) {
    sym_diag[b] = -0.5 * (J.diag[b] + J.diag[b].transpose());
    largest = std::max(largest, sym_diag[b].diagonal().maxCoeff());
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    sym_child_parent[j] = -0.5 * (J.child_parent[j] + J.parent_child[j].transpose());
    sym_parent_child[j] = sym_child_parent[j].transpose();
  }
  // Marquardt's scaling: damping μ·diag(H) makes the step independent of the units of
  // the unknowns (m, rad) and of the equations (N, N·m) — the scaling cG ≫ cT needs.
  const double floor = std::max(kDiagonalFloor * largest, std::numeric_limits<double>::min());
  for (std::size_t b = 0; b < num_bodies; ++b) {
    for (int k = 0; k < 6; ++k) lm_diag[6 * b + k] = std::max(sym_diag[b](k, k), floor);
  }
}

FrameReport PenaltySolver::Impl::SolveFaithful() {
  FrameReport report;
  report.smallest_damping = 1.0;
  for (std::size_t b = 0; b < num_bodies; ++b) {
    phi.segment<3>(3 * b) = LogSO3(bodies[b].R);
    bodies[b].R = ExpSO3(phi.segment<3>(3 * b));
  }
  J.SetZero();
  Evaluate(bodies, origin, targets, lock_active, f, &J);
  ToRotationVectorColumns(phi, J);
  double f_norm = f.norm();
  if (!std::isfinite(f_norm)) {
    report.termination = Termination::kFailed;
    return report;
  }
  auto is_regular = [](const Eigen::PartialPivLU<Mat6>& factor) { return factor.rcond() > kSingularRcond; };
  while (true) {
    if (report.iterations >= options.max_newton_steps) {
      report.termination = Termination::kMaxIterations;
      break;
    }
    // (7.16) J Δy = f.
    for (std::size_t b = 0; b < num_bodies; ++b) work_diag[b] = J.diag[b];
    step = f;
    if (!SolveBlockTree(parent_of, parent_joint, work_diag, J.child_parent, J.parent_child, lu, step, is_regular) ||
        !step.allFinite()) {
      report.termination = Termination::kFailed;
      break;
    }
    ++report.iterations;
    // (7.18): a step below εI is the last one; y^{k+1} is the solution.
    const bool last = step.norm() < options.step_tolerance;
    double lambda = 1.0;
    bool accepted = false;
    while (true) {
      // (7.15) y^{k+1} = y^k − λ Δy.
      for (std::size_t b = 0; b < num_bodies; ++b) {
        trial[b].p = bodies[b].p - lambda * step.segment<3>(6 * b);
        phi_trial.segment<3>(3 * b) = phi.segment<3>(3 * b) - lambda * step.segment<3>(6 * b + 3);
        trial[b].R = ExpSO3(phi_trial.segment<3>(3 * b));
      }
      if (last) {
        accepted = true;
        break;
      }
      Evaluate(trial, origin, targets, lock_active, f_trial, nullptr);
      const double trial_norm = f_trial.norm();
      // (7.17) rejects ‖f(y^{k+1})‖ > ‖f(y^k)‖; the heuristic of 9.2 adds
      // g = f(y^{k+1})ᵀ f(y^k) to the right side when ‖f(y^k)‖² < f(y^{k+1})ᵀ f(y^k).
      double g = 0.0;
      if (options.acceptance_heuristic) {
        const double dot = f_trial.dot(f);
        if (f_norm * f_norm < dot) g = dot;
      }
      if (std::isfinite(trial_norm) && !(trial_norm > f_norm + g)) {
        accepted = true;
        break;
      }
      lambda *= 0.5;
      if (lambda < options.min_damping) break;
    }
    report.smallest_damping = std::min(report.smallest_damping, lambda);
    if (!accepted) {
      report.termination = Termination::kStepTooSmall;
      break;
    }
    std::swap(bodies, trial);
    std::swap(phi, phi_trial);
    if (last) {
      report.termination = Termination::kConverged;
      break;
    }
    J.SetZero();
    Evaluate(bodies, origin, targets, lock_active, f, &J);
    ToRotationVectorColumns(phi, J);
    f_norm = f.norm();
  }
  return report;
}

FrameReport PenaltySolver::Impl::SolveRobust() {
  FrameReport report;
  report.smallest_damping = 1.0;
  J.SetZero();
  double energy = Evaluate(bodies, pivot, targets, lock_active, f, &J);
  if (!std::isfinite(energy) || !f.allFinite()) {
    report.termination = Termination::kFailed;
    return report;
  }
  BuildSymmetric();
  double mu = options.lm_initial_damping, nu = 2.0;
  auto is_positive_definite = [](const Eigen::LLT<Mat6>& factor) { return factor.info() == Eigen::Success; };
  auto raise_damping = [&] {
    mu *= nu;
    nu *= 2.0;
    return mu <= options.lm_max_damping;
  };
  while (true) {
    if (report.iterations >= options.max_newton_steps) {
      report.termination = Termination::kMaxIterations;
      break;
    }
    // (H + μ diag H) δ = f with H = −sym(J): a Newton step for μ → 0, a short step along f
    // (steepest descent of U) for large μ. Not positive definite: damp more.
    for (std::size_t b = 0; b < num_bodies; ++b) {
      work_diag[b] = sym_diag[b];
      work_diag[b].diagonal() += mu * lm_diag.segment<6>(6 * b);
    }
    step = f;
    if (!SolveBlockTree(parent_of, parent_joint, work_diag, sym_child_parent, sym_parent_child, llt, step,
                        is_positive_definite) ||
        !step.allFinite()) {
      if (!raise_damping()) {
        report.termination = Termination::kStepTooSmall;
        break;
      }
      continue;
    }
    ++report.iterations;
    Retract(bodies, step, trial);
    const double trial_energy = Evaluate(trial, pivot, targets, lock_active, f_trial, nullptr);
    // Gain ratio: actual over predicted decrease of U, the model U − fᵀδ + ½ δᵀHδ with
    // δᵀHδ = fᵀδ − μ δᵀ diag(H) δ.
    const double predicted = 0.5 * (f.dot(step) + mu * (lm_diag.array() * step.array().square()).sum());
    // Converged (7.18) when the step is below εI, or when the model predicts a decrease
    // of U below U's rounding level, where U can no longer judge a step. Either says so
    // only for a (nearly) undamped Newton step: a heavily damped step is short anywhere.
    const bool tiny = StepSize_m(step) < options.step_tolerance ||
                      (predicted >= 0.0 && predicted < kEnergyResolution * energy);
    if (tiny && std::isfinite(trial_energy)) {
      if (mu < kNewtonLikeDamping) {
        std::swap(bodies, trial);
        report.termination = Termination::kConverged;
        break;
      }
      mu = options.lm_initial_damping;  // look again with the Newton step
      nu = 2.0;
      continue;
    }
    const double rho = (energy - trial_energy) / predicted;
    if (std::isfinite(trial_energy) && predicted > 0.0 && rho > kMinGainRatio) {
      std::swap(bodies, trial);
      energy = trial_energy;
      report.smallest_damping = std::min(report.smallest_damping, 1.0 / (1.0 + mu));
      const double t = 2.0 * rho - 1.0;
      mu = std::max(kMinLmDamping, mu * std::max(1.0 / 3.0, 1.0 - t * t * t));  // Nielsen's update
      nu = 2.0;
      J.SetZero();
      Evaluate(bodies, pivot, targets, lock_active, f, &J);
      BuildSymmetric();
    } else if (!raise_damping()) {
      report.termination = Termination::kStepTooSmall;
      break;
    }
  }
  return report;
}

void PenaltySolver::Impl::Finish(FrameReport& report, State& state, std::span<Pose> X_world_segment) {
  const std::vector<Vec3>& piv = options.faithful ? origin : pivot;
  for (std::size_t b = 0; b < num_bodies; ++b) {
    X_world_segment[b] = {bodies[b].R, bodies[b].p - bodies[b].R * piv[b]};
  }
  // Reports use the thesis's f, moments about the segment origins:
  // M_origin = M_pivot + (pivot − origin) × F.
  report.cost = Evaluate(bodies, piv, targets, lock_active, f, nullptr);
  double f_squared = 0.0;
  for (std::size_t b = 0; b < num_bodies; ++b) {
    const Vec3 F = f.segment<3>(6 * b);
    const Vec3 M = f.segment<3>(6 * b + 3) + (bodies[b].R * piv[b]).cross(F);
    f_squared += F.squaredNorm() + M.squaredNorm();
  }
  report.final_f_norm = std::sqrt(f_squared);
  report.max_joint_gap_m = 0.0;
  for (const JointSpring& s : joints) {
    const Vec3 gap = X_world_segment[s.parent] * s.a_parent - X_world_segment[s.child] * s.a_child;
    report.max_joint_gap_m = std::max(report.max_joint_gap_m, gap.norm());
  }
  double sum_squared = 0.0;
  int count = 0;
  report.max_position_error_m = 0.0;
  report.max_orientation_error_rad = 0.0;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const SensorTarget& t = targets[i];
    if (!t.measured) continue;
    const SensorSpring& s = sensors[i];
    const Pose& X = X_world_segment[s.body];
    if (s.c_position > 0.0) {
      const double e = (t.p_world - X * s.a).norm();
      sum_squared += e * e;
      ++count;
      report.max_position_error_m = std::max(report.max_position_error_m, e);
    }
    if (s.c_orientation > 0.0) {
      const double e = LogSO3(t.R_world * (X.R * s.R_segment_sensor).transpose()).norm();
      report.max_orientation_error_rad = std::max(report.max_orientation_error_rad, e);
    }
  }
  report.residual_rms_m = count > 0 ? std::sqrt(sum_squared / count) : 0.0;

  // The State a joint-coordinate solver would report: the root's pose and each joint's
  // rotation between its two joint frames (the joints may gap; the angles do not care).
  SetRootPose(model, X_world_segment[0], state);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const JointSpring& s = joints[j];
    state.R_jointP_jointC[j] = (X_world_segment[s.parent].R * s.R_parent_jointP).transpose() *
                               (X_world_segment[s.child].R * s.R_child_jointC);
  }
  last_state.q = state.q;
  last_state.R_root = state.R_root;
  for (std::size_t j = 0; j < joints.size(); ++j) last_state.R_jointP_jointC[j] = state.R_jointP_jointC[j];
}

namespace {

bool SameState(const State& a, const State& b) {
  if (a.R_jointP_jointC.size() != b.R_jointP_jointC.size()) return false;
  if (a.q != b.q || a.R_root != b.R_root) return false;
  for (std::size_t j = 0; j < a.R_jointP_jointC.size(); ++j) {
    if (a.R_jointP_jointC[j] != b.R_jointP_jointC[j]) return false;
  }
  return true;
}

}  // namespace

PenaltySolver::PenaltySolver(const Model& model, const PenaltyOptions& options) {
  options.Validate();
  impl_ = std::make_unique<Impl>(model, options);
}

PenaltySolver::~PenaltySolver() = default;
PenaltySolver::PenaltySolver(PenaltySolver&&) noexcept = default;
PenaltySolver& PenaltySolver::operator=(PenaltySolver&&) noexcept = default;

std::string_view PenaltySolver::name() const { return impl_->options.faithful ? "penalty-faithful" : "penalty"; }

const PenaltyOptions& PenaltySolver::options() const { return impl_->options; }

FrameReport PenaltySolver::Solve(const FrameTargets& targets, State& state, std::span<Pose> X_world_segment) {
  Impl& m = *impl_;
  assert(X_world_segment.size() == m.num_bodies);
  assert(state.R_jointP_jointC.size() == m.joints.size());
  // 7.7, steps 1–6: update the motion sensors, then find the equilibrium from the last one.
  m.FillTargets(targets, m.targets, m.lock_active);
  if (!m.seeded || !SameState(state, m.last_state)) m.Seed(state);
  FrameReport report = m.options.faithful ? m.SolveFaithful() : m.SolveRobust();
  m.Finish(report, state, X_world_segment);
  return report;
}

void PenaltySolver::Reset(const State& state) {
  impl_->Seed(state);
}

Eigen::VectorXd PenaltySolver::CalcForces(const FrameTargets& targets, std::span<const Pose> X_world_segment) const {
  Impl& m = *impl_;
  std::vector<SensorTarget> tg(m.sensors.size());
  std::vector<char> lock_on(m.locks.size());
  m.FillTargets(targets, tg, lock_on);
  const std::vector<Pose> X(X_world_segment.begin(), X_world_segment.end());
  VectorXd out(6 * m.num_bodies);
  m.Evaluate(X, m.origin, tg, lock_on, out, nullptr);
  return out;
}

Eigen::MatrixXd PenaltySolver::CalcForceJacobian(const FrameTargets& targets,
                                                 std::span<const Pose> X_world_segment) const {
  Impl& m = *impl_;
  std::vector<SensorTarget> tg(m.sensors.size());
  std::vector<char> lock_on(m.locks.size());
  m.FillTargets(targets, tg, lock_on);
  const std::vector<Pose> X(X_world_segment.begin(), X_world_segment.end());
  VectorXd out(6 * m.num_bodies);
  TreeBlocks blocks;
  blocks.Resize(m.num_bodies, m.joints.size());
  m.Evaluate(X, m.origin, tg, lock_on, out, &blocks);
  const VectorXd y = CoordinatesFromPoses(X_world_segment);
  VectorXd rotation_vectors(3 * m.num_bodies);
  for (std::size_t b = 0; b < m.num_bodies; ++b) rotation_vectors.segment<3>(3 * b) = y.segment<3>(6 * b + 3);
  m.ToRotationVectorColumns(rotation_vectors, blocks);
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(6 * m.num_bodies, 6 * m.num_bodies);
  for (std::size_t b = 0; b < m.num_bodies; ++b) dense.block<6, 6>(6 * b, 6 * b) = blocks.diag[b];
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const int P = m.joints[j].parent, C = m.joints[j].child;
    dense.block<6, 6>(6 * C, 6 * P) = blocks.child_parent[j];
    dense.block<6, 6>(6 * P, 6 * C) = blocks.parent_child[j];
  }
  return dense;
}

double PenaltySolver::CalcPotentialEnergy(const FrameTargets& targets, std::span<const Pose> X_world_segment) const {
  Impl& m = *impl_;
  std::vector<SensorTarget> tg(m.sensors.size());
  std::vector<char> lock_on(m.locks.size());
  m.FillTargets(targets, tg, lock_on);
  const std::vector<Pose> X(X_world_segment.begin(), X_world_segment.end());
  VectorXd out(6 * m.num_bodies);
  return m.Evaluate(X, m.origin, tg, lock_on, out, nullptr);
}

Eigen::VectorXd PenaltySolver::CoordinatesFromPoses(std::span<const Pose> X_world_segment) {
  VectorXd y(6 * X_world_segment.size());
  for (std::size_t b = 0; b < X_world_segment.size(); ++b) {
    y.segment<3>(6 * b) = X_world_segment[b].p;
    y.segment<3>(6 * b + 3) = LogSO3(X_world_segment[b].R);
  }
  return y;
}

void PenaltySolver::PosesFromCoordinates(const Eigen::Ref<const Eigen::VectorXd>& y, std::span<Pose> X_world_segment) {
  assert(y.size() == static_cast<Eigen::Index>(6 * X_world_segment.size()));
  for (std::size_t b = 0; b < X_world_segment.size(); ++b) {
    X_world_segment[b].p = y.segment<3>(6 * b);
    X_world_segment[b].R = ExpSO3(y.segment<3>(6 * b + 3));
  }
}

}  // namespace kinefit
