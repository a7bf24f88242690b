#include "kinefit/ik/lm_solver.h"

#include <algorithm>
#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/ik/small_cholesky.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"

namespace kinefit {

namespace {

double WrapAngle(double a) { return std::remainder(a, 2.0 * kPi); }

// A sensor's world position after forward kinematics (SensorPose without the rotation product).
Vec3 SensorPosition(const Model& model, const KinematicsData& data, int s) {
  const Sensor& sensor = model.sensors()[static_cast<std::size_t>(s)];
  const Pose& X = data.X_world_segment[static_cast<std::size_t>(sensor.segment)];
  return X.R * sensor.X_segment_sensor.p + X.p;
}

// d(Bryant angles)/dδ for R ← R exp(δ) (δ in the child joint frame): with
// E = [e1, R1(a1) e2, R1(a1) R2(a2) e3] the parent-frame angular velocity is E ȧ and
// also R δ, so ȧ = E⁻¹ R δ. E is singular only at gimbal lock (a2 = ±90°), where the
// rows are clamped to stay finite.
Mat3 BryantRatesPerTangent(const Mat3& R, const Vec3& a) {
  Mat3 E;
  const Mat3 R1 = AxisRotation(0, a.x());
  E.col(0) = Vec3::UnitX();
  E.col(1) = R1.col(1);
  E.col(2) = R1 * AxisRotation(1, a.y()).col(2);
  const double det = E.determinant();  // = cos a2
  if (std::abs(det) < 1e-6) {
    E.col(2) += Vec3::UnitX() * (det >= 0 ? 1e-6 : -1e-6);
  }
  return E.inverse() * R;
}

// Robust loss on s = squared weighted residual norm (units of σ²), scale c (σ²):
// returns ρ(s) and ρ'(s) (the IRLS weight).
std::pair<double, double> Robust(RobustLoss loss, double s, double c) {
  switch (loss) {
    case RobustLoss::kNone: return {s, 1.0};
    case RobustLoss::kHuber:
      if (s <= c) return {s, 1.0};
      return {2.0 * std::sqrt(c * s) - c, std::sqrt(c / s)};
    case RobustLoss::kCauchy: return {c * std::log1p(s / c), 1.0 / (1.0 + s / c)};
  }
  return {s, 1.0};
}

}  // namespace

void LmOptions::Validate(int num_sensors) const {
  auto check_sigmas = [&](const std::vector<double>& v, const char* what) {
    if (!v.empty() && static_cast<int>(v.size()) != num_sensors) {
      throw InputError(std::string(what) + ": expected one value per sensor (" + std::to_string(num_sensors) + "), got " +
                       std::to_string(v.size()));
    }
    for (double x : v) {
      if (!(x > 0.0) || !std::isfinite(x)) throw InputError(std::string(what) + ": every σ must be positive and finite");
    }
  };
  check_sigmas(position_sigma_m, "position σ");
  check_sigmas(orientation_sigma_rad, "orientation σ");
  if (!(default_position_sigma_m > 0.0) || !(default_orientation_sigma_rad > 0.0)) {
    throw InputError("the default σ for positions and orientations must be positive");
  }
  if (!(robust_scale_sigmas > 0.0)) throw InputError("the robust loss scale must be positive");
  if (!robust_sensors.empty() && static_cast<int>(robust_sensors.size()) != num_sensors) {
    throw InputError("robust_sensors: expected one flag per sensor");
  }
  if (max_iterations < 1) throw InputError("max_iterations must be at least 1");
  if (tree_step_min_dof < 0) throw InputError("tree_step_min_dof must be >= 0");
  if (!(step_tolerance > 0.0)) throw InputError("step_tolerance must be positive");
  if (!(predicted_tolerance >= 0.0)) throw InputError("predicted_tolerance must be >= 0");
  if (!(prior_sigma > 0.0)) throw InputError("prior σ must be positive");
  if (!(lock_reference_stiffness > 0.0)) throw InputError("lock reference stiffness must be positive");
  for (const JointLimit& l : limits) {
    if (!(l.lower_rad <= l.upper_rad)) throw InputError("a joint limit has lower > upper");
    if (l.axis < 0 || l.axis > 2) throw InputError("a joint limit's axis must be 1, 2 or 3");
  }
}

LmSolver::LmSolver(const Model& model, const LmOptions& options)
    : model_(model), options_(options), n_(model.num_dof()), kd_(model) {
  const int ns = static_cast<int>(model.sensors().size());
  options_.Validate(ns);
  for (const JointLimit& l : options_.limits) {
    if (l.joint < 0 || l.joint >= static_cast<int>(model.joints().size())) throw InputError("a joint limit names no joint");
    if (model.joints()[static_cast<std::size_t>(l.joint)].type != JointType::kBall) {
      throw InputError("joint limits in solver options are for ball joints; give other joints' ranges in the model");
    }
  }
  w_pos_.resize(ns);
  w_rot_.resize(ns);
  for (int s = 0; s < ns; ++s) {
    w_pos_[s] = 1.0 / (options_.position_sigma_m.empty() ? options_.default_position_sigma_m : options_.position_sigma_m[s]);
    w_rot_[s] = 1.0 / (options_.orientation_sigma_rad.empty() ? options_.default_orientation_sigma_rad
                                                             : options_.orientation_sigma_rad[s]);
  }
  robust_weight_.assign(ns, 1.0);
  trial_ = prev_ = prev2_ = pred_ = State::Reference(model);
  active_locks_.reserve(model.locks().size());
  Jv_.resize(3, n_);
  Jw_.resize(3, n_);
  // Tangent columns as a tree: each column's parent is the previous DOF of its joint or
  // the last DOF of the parent joint (the root joint's DOF form a chain). JᵀJ is nonzero
  // only between a column and its ancestors, and factorises without fill in that order.
  col_twist_.resize(n_);
  col_segment_.assign(n_, 0);
  col_parent_.assign(n_, -1);
  const Joint& root = model.root_joint();
  for (int k = 0; k < root.num_velocities; ++k) col_parent_[k] = k - 1;
  std::vector<int> last_col_of_segment(model.segments().size(), root.num_velocities - 1);
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    int parent = last_col_of_segment[joint.parent];
    for (int k = 0; k < joint.num_velocities; ++k) {
      const int c = joint.velocity_offset + k;
      col_segment_[c] = joint.child;
      col_parent_[c] = parent;
      parent = c;
    }
    last_col_of_segment[joint.child] = parent;
  }
  coordinate_col_.assign(model.coordinates().size(), -1);
  auto map_columns = [&](const Joint& joint) {
    if (joint.type == JointType::kBall) return;
    for (std::size_t k = 0; k < joint.velocity_coordinates.size(); ++k) {
      coordinate_col_[static_cast<std::size_t>(joint.velocity_coordinates[k])] = joint.velocity_offset + static_cast<int>(k);
    }
  };
  map_columns(root);
  for (const Joint& joint : model.joints()) map_columns(joint);
  limits_ = options_.limits;
  for (const Coordinate& c : model.coordinates()) {
    has_constraints_ = has_constraints_ || c.locked || c.coupler >= 0 || (c.clamped && !c.derived);
    if (c.clamped && !c.derived && c.coupler < 0) bounded_.push_back(static_cast<int>(&c - model.coordinates().data()));
    if (c.clamped && c.derived && c.joint >= 0 && model.joint(c.joint).type == JointType::kBall) {
      limits_.push_back({c.joint, c.index_in_joint, c.range_min, c.range_max});
    }
  }
  // What BuildReducedColumns needs every iteration but depends on the model only.
  col_held_.assign(n_, 0);
  col_couplers_.resize(n_);
  for (std::size_t ci = 0; ci < model.coordinates().size(); ++ci) {
    const Coordinate& c = model.coordinates()[ci];
    if (coordinate_col_[ci] >= 0 && (c.locked || c.coupler >= 0)) col_held_[static_cast<std::size_t>(coordinate_col_[ci])] = 1;
  }
  for (std::size_t k = 0; k < model.couplers().size(); ++k) {
    const Coupler& cp = model.couplers()[k];
    for (std::size_t a = 0; a < cp.independent.size(); ++a) {
      const int col = coordinate_col_[static_cast<std::size_t>(cp.independent[a])];
      if (col < 0) continue;
      col_couplers_[static_cast<std::size_t>(col)].push_back(
          {static_cast<int>(k), static_cast<int>(a), coordinate_col_[static_cast<std::size_t>(cp.dependent)]});
    }
  }
  rcols_.resize(n_);
  rparent_.assign(n_, -1);
  col_dropped_.assign(n_, 0);
  col_to_rlast_.assign(n_, -1);
  prior_e_.resize(n_);
  M_seg_.resize(model.segments().size());
  f_seg_.resize(model.segments().size());
  H_.resize(n_, n_);
  Ht_.resize(n_, n_);
  Hr_.resize(n_, n_);
  g_.resize(n_);
  gt_.resize(n_);
  gr_.resize(n_);
  delta_.resize(n_);
  xi_.resize(n_);
  Hdelta_.resize(n_);
  // Couplers move two joints per column, which the tree step does not handle: dense path.
  if (n_ >= options_.tree_step_min_dof && model.couplers().empty()) {
    tree_.emplace(model);
    H_.setZero();
    Ht_.setZero();
  }
}

void LmSolver::Reset(const State& state) {
  prev_ = state;
  prev2_ = state;
  solved_frames_ = 0;
}

void LmSolver::SetUpFrame(const FrameTargets& targets) {
  if (targets.samples.size() != model_.sensors().size()) {
    throw InputError("the frame has " + std::to_string(targets.samples.size()) + " samples but the model has " +
                     std::to_string(model_.sensors().size()) + " sensors");
  }
  active_locks_.clear();
  has_hard_locks_ = false;
  for (std::size_t i = 0; i < model_.locks().size(); ++i) {
    const JointLock& l = model_.locks()[i];
    if (targets.time_s < l.t_begin_s || targets.time_s > l.t_end_s) continue;
    const double w = std::sqrt(l.stiffness / options_.lock_reference_stiffness) / options_.default_position_sigma_m;
    const bool hard = l.mode == LockMode::kHard;
    const bool ball = model_.coordinates()[static_cast<std::size_t>(l.coordinate)].derived;
    const double target = i < targets.lock_targets.size() && std::isfinite(targets.lock_targets[i]) ? targets.lock_targets[i] : l.angle_rad;
    active_locks_.push_back({l.joint, l.axis, l.coordinate, target, w, hard, ball});
    has_hard_locks_ = has_hard_locks_ || hard;
  }
  bool missing = false;
  for (std::size_t s = 0; s < targets.samples.size(); ++s) missing = missing || !targets.samples[s].valid();
  prior_active_ = options_.prior_always || missing;
}

void LmSolver::Predict() {
  if (solved_frames_ == 0) return;  // pred_ was set to the warm start by Solve
  if (solved_frames_ == 1) {
    pred_ = prev_;
    return;
  }
  // Constant velocity: q_pred = q1 ⊕ (q1 ⊖ q2), per block. The product R1·R2ᵀ·R1 triples
  // any orthonormality error, and the warm start feeds it back frame after frame, so
  // it is re-orthonormalised each time (without, the error grows ~2.6× per frame).
  pred_.q = 2.0 * prev_.q - prev2_.q;
  pred_.R_root = ReOrthonormalize(prev_.R_root * (prev2_.R_root.transpose() * prev_.R_root));
  for (std::size_t j = 0; j < pred_.R_jointP_jointC.size(); ++j) {
    const Mat3& R1 = prev_.R_jointP_jointC[j];
    pred_.R_jointP_jointC[j] = ReOrthonormalize(R1 * (prev2_.R_jointP_jointC[j].transpose() * R1));
  }
  ClampAndHold(pred_);
}

void LmSolver::ClampAndHold(State& state) const {
  if (!has_constraints_) return;
  for (const Coordinate& c : model_.coordinates()) {
    if (c.derived) continue;
    double& q = state.q[c.q_index];
    if (c.locked) q = c.default_value;
    else if (c.clamped) q = std::clamp(q, c.range_min, c.range_max);
  }
  EnforceCouplers(model_, state);
}

void LmSolver::ProjectHardLocks(State& state) const {
  ClampAndHold(state);
  if (!has_hard_locks_) return;
  for (const ActiveLock& l : active_locks_) {
    if (!l.hard) continue;
    if (!l.ball) {
      state.q[model_.coordinates()[static_cast<std::size_t>(l.coordinate)].q_index] = l.target_rad;
      continue;
    }
    Mat3& R = JointRotation(state, l.joint);
    Vec3 a = Bryant123FromMatrix(R);
    a[l.axis] = l.target_rad;
    R = MatrixFromBryant123(a);
  }
  EnforceCouplers(model_, state);
}

void LmSolver::AddRotationColumns(const State& state, int joint, int block, int first) {
  Eigen::Matrix3d rows;
  int nlocked = 0;
  for (const ActiveLock& l : active_locks_) {
    if (!l.hard || !l.ball || l.joint != joint) continue;
    const Mat3& R = JointRotation(state, joint);
    rows.row(nlocked++) = BryantRatesPerTangent(R, Bryant123FromMatrix(R)).row(l.axis);
    if (nlocked == 3) break;
  }
  if (nlocked == 0) {
    for (int k = 0; k < 3; ++k) {
      ReducedColumn& rc = rcols_[static_cast<std::size_t>(num_rcols_++)];
      rc.n = 1;
      rc.block = block;
      rc.index[0] = first + k;
      rc.coef[0] = 1.0;
    }
    return;
  }
  // 1–3 rows: a fixed-capacity dynamic-row matrix (no heap), not a Matrix3d, whose
  // construction from fewer rows would leave rows uninitialised.
  using LockRows = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, 3, 3>;
  Eigen::JacobiSVD<LockRows> svd(LockRows(rows.topRows(nlocked)), Eigen::ComputeFullV);
  for (int k = 0; k < 3 - nlocked; ++k) {
    ReducedColumn& rc = rcols_[static_cast<std::size_t>(num_rcols_++)];
    rc.n = 3;
    rc.block = block;
    for (int i = 0; i < 3; ++i) {
      rc.index[static_cast<std::size_t>(i)] = first + i;
      rc.coef[static_cast<std::size_t>(i)] = svd.matrixV()(i, nlocked + k);
    }
  }
}

bool LmSolver::BuildReducedColumns(const State& state) {
  if (!has_constraints_ && !has_hard_locks_) return false;
  std::copy(col_held_.begin(), col_held_.end(), col_dropped_.begin());
  for (const ActiveLock& l : active_locks_) {
    if (l.hard && !l.ball) col_dropped_[static_cast<std::size_t>(coordinate_col_[static_cast<std::size_t>(l.coordinate)])] = 1;
  }
  // Active bounds: at the bound with the descent direction −g pointing out of the range.
  for (int ci : bounded_) {
    const Coordinate& c = model_.coordinates()[static_cast<std::size_t>(ci)];
    const int col = coordinate_col_[static_cast<std::size_t>(ci)];
    const double q = state.q[c.q_index];
    if ((q <= c.range_min && g_(col) > 0.0) || (q >= c.range_max && g_(col) < 0.0)) col_dropped_[static_cast<std::size_t>(col)] = 1;
  }
  num_rcols_ = 0;
  auto add_joint = [&](const Joint& joint, int j) {
    if (joint.type == JointType::kBall) {
      AddRotationColumns(state, j, joint.velocity_offset, joint.velocity_offset);
      return;
    }
    const int num_scalar = joint.type == JointType::kFree ? 3 : joint.num_velocities;
    for (int k = 0; k < num_scalar; ++k) {
      const int col = joint.velocity_offset + k;
      if (col_dropped_[static_cast<std::size_t>(col)]) continue;
      ReducedColumn& rc = rcols_[static_cast<std::size_t>(num_rcols_++)];
      rc = {1, joint.velocity_offset, {col}, {1.0}};
      // Couplers whose argument this coordinate is: the dependent moves along (chain rule).
      for (const CouplerSlope& cs : col_couplers_[static_cast<std::size_t>(col)]) {
        if (rc.n >= kMaxEntries) break;
        const Coupler& cp = model_.couplers()[static_cast<std::size_t>(cs.coupler)];
        std::array<double, kMaxAxisArguments> x{}, dfdx{};
        for (std::size_t i = 0; i < cp.independent.size(); ++i) {
          x[i] = state.q[model_.coordinates()[static_cast<std::size_t>(cp.independent[i])].q_index];
        }
        cp.function.Evaluate(x.data(), dfdx.data());
        rc.index[static_cast<std::size_t>(rc.n)] = cs.dependent_col;
        rc.coef[static_cast<std::size_t>(rc.n)] = dfdx[static_cast<std::size_t>(cs.argument)];
        ++rc.n;
      }
    }
    if (joint.type == JointType::kFree) AddRotationColumns(state, j, joint.velocity_offset, joint.velocity_offset + 3);
  };
  add_joint(model_.root_joint(), kRootJoint);
  for (std::size_t j = 0; j < model_.joints().size(); ++j) add_joint(model_.joints()[j], static_cast<int>(j));
  // Elimination tree of the reduced system: within a joint a chain; across joints the
  // nearest kept ancestor column. Couplers join branches, so then the system is dense.
  reduced_is_tree_ = model_.couplers().empty();
  std::fill(rparent_.begin(), rparent_.end(), -1);
  std::vector<int>& last = col_to_rlast_;
  std::fill(last.begin(), last.end(), -1);
  for (int a = 0; a < num_rcols_; ++a) {
    const ReducedColumn& rc = rcols_[static_cast<std::size_t>(a)];
    if (a > 0 && rcols_[static_cast<std::size_t>(a - 1)].block == rc.block) {
      rparent_[static_cast<std::size_t>(a)] = a - 1;
    } else {
      for (int v = col_parent_[rc.block]; v >= 0; v = col_parent_[v]) {
        if (last[static_cast<std::size_t>(v)] >= 0) {
          rparent_[static_cast<std::size_t>(a)] = last[static_cast<std::size_t>(v)];
          break;
        }
      }
    }
    for (int e = 0; e < rc.n; ++e) last[static_cast<std::size_t>(rc.index[static_cast<std::size_t>(e)])] = a;
  }
  return true;
}

// Hr = Cᵀ H C and gr = Cᵀ g over the reduced columns; rows and columns past them are an
// identity block (so the buffers keep their size and nothing allocates).
void LmSolver::ReducedSystem() {
  Hr_.setZero();
  gr_.setZero();
  for (int a = 0; a < num_rcols_; ++a) {
    const ReducedColumn& ra = rcols_[static_cast<std::size_t>(a)];
    for (int e = 0; e < ra.n; ++e) gr_(a) += ra.coef[static_cast<std::size_t>(e)] * g_(ra.index[static_cast<std::size_t>(e)]);
    for (int b = 0; b <= a; ++b) {
      const ReducedColumn& rb = rcols_[static_cast<std::size_t>(b)];
      double h = 0.0;
      for (int e = 0; e < ra.n; ++e) {
        for (int f = 0; f < rb.n; ++f) {
          h += ra.coef[static_cast<std::size_t>(e)] * rb.coef[static_cast<std::size_t>(f)] *
               H_(ra.index[static_cast<std::size_t>(e)], rb.index[static_cast<std::size_t>(f)]);
        }
      }
      Hr_(a, b) = h;
    }
  }
  for (int a = num_rcols_; a < n_; ++a) Hr_(a, a) = 1.0;
}

bool LmSolver::SolveReduced(double mu, double dmax) {
  ReducedSystem();
  for (int i = 0; i < num_rcols_; ++i) Hr_(i, i) += mu * std::max(Hr_(i, i), 1e-9 * dmax) + 1e-300;
  xi_ = -gr_;
  if (reduced_is_tree_) {
    if (!TreeCholeskyInPlace(Hr_, rparent_)) return false;
    TreeCholeskySolveInPlace(Hr_, rparent_, xi_);
  } else {
    if (!CholeskyInPlace(Hr_)) return false;
    CholeskySolveInPlace(Hr_, xi_);
  }
  delta_.setZero();
  for (int a = 0; a < num_rcols_; ++a) {
    const ReducedColumn& ra = rcols_[static_cast<std::size_t>(a)];
    for (int e = 0; e < ra.n; ++e) delta_(ra.index[static_cast<std::size_t>(e)]) += ra.coef[static_cast<std::size_t>(e)] * xi_(a);
  }
  return true;
}

bool LmSolver::TreeSolve(bool reduced, double mu, double dmax) {
  if (!reduced) {
    tree_->UseFullBasis();
  } else {
    tree_->ClearBasis();
    for (int a = 0; a < num_rcols_; ++a) {
      const ReducedColumn& rc = rcols_[static_cast<std::size_t>(a)];
      if (!tree_->AddColumn(rc.index.data(), rc.coef.data(), rc.n)) return false;  // not reached without couplers
    }
  }
  return tree_->Solve(H_, g_, mu, dmax, delta_);
}

void LmSolver::PrepareColumns(const State& state) {
  CalcMotionSubspace(model_, state, kd_);
  // Twists about a reference point near the model (the root origin) rather than the world
  // origin, so that products of positions do not cancel digits: (velocity of the body point
  // at p_ref_, ω).
  p_ref_ = kd_.X_world_segment[0].p;
  for (int c = 0; c < n_; ++c) {
    const Vec3& w = kd_.col_w[static_cast<std::size_t>(c)];
    const Vec3& centre = JointFrame(kd_, kd_.col_joint[static_cast<std::size_t>(c)]).p;
    col_twist_[c] << kd_.col_v[static_cast<std::size_t>(c)] + (centre - p_ref_).cross(w), w;
  }
  for (auto& M : M_seg_) M.setZero();
  for (auto& f : f_seg_) f.setZero();
}

double LmSolver::Evaluate(const FrameTargets& targets, const State& state, bool jacobian, Eigen::MatrixXd& H,
                          Eigen::VectorXd& g) {
  CalcForwardKinematics(model_, state, kd_);
  double cost = 0.0;
  if (jacobian) {
    if (tree_) tree_->ZeroJointBlocks(H);
    else H.triangularView<Eigen::Lower>().setZero();  // the upper triangle is mirrored at the end
    g.setZero();
    PrepareColumns(state);
  }
  const double c_robust = options_.robust_scale_sigmas * options_.robust_scale_sigmas;
  const int ns = static_cast<int>(model_.sensors().size());
  Eigen::Matrix<double, 6, 1> r;
  for (int s = 0; s < ns; ++s) {
    const Sample& sample = targets.samples[s];
    if (!sample.valid()) {
      robust_weight_[s] = 1.0;
      continue;
    }
    const Sensor& sensor = model_.sensors()[s];
    const bool pos = MeasuresPosition(sensor.kind), rot = MeasuresOrientation(sensor.kind);
    Pose X;
    if (rot) X = SensorPose(model_, kd_, s);
    else X.p = SensorPosition(model_, kd_, s);
    const double sq = std::sqrt(sample.quality);
    int rows = 0;
    Vec3 e_rot = Vec3::Zero();
    if (pos) {
      r.segment<3>(0) = (w_pos_[s] * sq) * (X.p - sample.p_world);
      rows = 3;
    }
    if (rot) {
      e_rot = LogSO3(sample.R_world.transpose() * X.R);
      r.segment<3>(rows) = (w_rot_[s] * sq) * e_rot;
      rows += 3;
    }
    const double s2 = r.head(rows).squaredNorm();
    const bool robust = options_.robust_loss != RobustLoss::kNone &&
                        (options_.robust_sensors.empty() || options_.robust_sensors[s]);
    const auto [rho, drho] = robust ? Robust(options_.robust_loss, s2, c_robust) : std::pair<double, double>{s2, 1.0};
    robust_weight_[s] = drho;
    cost += rho;
    if (!jacobian) continue;
    // Each sensor adds to its segment's 6×6 "composite" matrix: a tangent column with
    // spatial twist S = (v, ω) (v = velocity of the point at the reference origin) moves
    // the sensor point by A S with A = [I, −[p]×], and turns its frame by ω; so the
    // sensor's part of JᵀJ between columns c1, c2 is S_c1ᵀ (AᵀA) S_c2. Summing AᵀA over a
    // subtree (below) turns JᵀJ into one 6-vector product per ancestor pair of columns,
    // whatever the number of sensors: the composite-rigid-body idea applied to markers.
    const double root_w = std::sqrt(drho);
    Mat6& Mseg = M_seg_[sensor.segment];
    Vec6& fseg = f_seg_[sensor.segment];
    if (pos) {
      const double wp = w_pos_[s] * sq * root_w;
      const double w2 = wp * wp;
      const Vec3 p = X.p - p_ref_;
      const Vec3 rp = root_w * wp * r.segment<3>(0);  // wp·A ᵀ applied to the weighted residual
      // w²·AᵀA = w²·[I, −[p]×; [p]×, −[p]×²] with −[p]×² = |p|² I − p pᵀ, written out
      // (Eigen leaves the 3×3 products as calls at -O2).
      const Vec3 q = w2 * p;
      const double qp = q.dot(p);
      for (int i = 0; i < 3; ++i) {
        Mseg(i, i) += w2;
        Mseg(3 + i, 3 + i) += qp;
        for (int j = 0; j < 3; ++j) Mseg(3 + i, 3 + j) -= q[i] * p[j];
      }
      Mseg(0, 4) += q.z(), Mseg(0, 5) -= q.y(), Mseg(1, 3) -= q.z(), Mseg(1, 5) += q.x(), Mseg(2, 3) += q.y(), Mseg(2, 4) -= q.x();
      Mseg(4, 0) += q.z(), Mseg(5, 0) -= q.y(), Mseg(3, 1) -= q.z(), Mseg(5, 1) += q.x(), Mseg(3, 2) += q.y(), Mseg(4, 2) -= q.x();
      fseg.head<3>() += rp;
      fseg.tail<3>() += p.cross(rp);
    }
    if (rot) {
      // d log(R_measᵀ R_pred) = Jr⁻¹(e) R_predᵀ ω_world.
      const Mat3 Mr = (w_rot_[s] * sq * root_w) * RightJacobianInverseSO3(e_rot) * X.R.transpose();
      Mseg.bottomRightCorner<3, 3>() += Mr.transpose() * Mr;
      fseg.tail<3>() += Mr.transpose() * (root_w * r.segment<3>(rows - 3));
    }
  }
  if (jacobian) {
    // Composites: children are stored after parents, so one backward sweep sums subtrees.
    for (std::size_t k = model_.segments().size() - 1; k >= 1; --k) {
      const int parent = model_.joints()[model_.segments()[k].parent_joint].parent;
      M_seg_[parent] += M_seg_[k];
      f_seg_[parent] += f_seg_[k];
    }
    // H(c1, c2) = S_c1ᵀ M_sub(c1) S_c2 for c2 = c1 and its ancestor columns; zero elsewhere.
    for (int c1 = 0; c1 < n_; ++c1) {
      const int seg = col_segment_[c1];
      const Vec6 T = M_seg_[seg] * col_twist_[c1];
      g(c1) += col_twist_[c1].dot(f_seg_[seg]);
      // The tree step needs only the joint's own block (same segment).
      for (int c2 = c1; c2 >= 0 && (!tree_ || col_segment_[c2] == seg); c2 = col_parent_[c2]) H(c1, c2) += col_twist_[c2].dot(T);
    }
  }
  // Soft locks and range limits: residuals on Bryant angles of ball rotations, or on
  // scalar coordinates (one tangent column each).
  auto angle_term = [&](int joint, int axis, double residual_rad, double w) {
    cost += w * w * residual_rad * residual_rad;
    if (!jacobian) return;
    const Mat3& R = JointRotation(state, joint);
    const Vec3 row = w * BryantRatesPerTangent(R, Bryant123FromMatrix(R)).row(axis).transpose();
    const int o = model_.joint(joint).velocity_offset + (model_.joint(joint).type == JointType::kFree ? 3 : 0);
    for (int i = 0; i < 3; ++i) {
      g(o + i) += row(i) * w * residual_rad;
      for (int j = 0; j <= i; ++j) H(o + i, o + j) += row(i) * row(j);
    }
  };
  for (const ActiveLock& l : active_locks_) {
    if (l.hard) continue;
    if (!l.ball) {
      const double e = state.q[model_.coordinates()[static_cast<std::size_t>(l.coordinate)].q_index] - l.target_rad;
      cost += l.weight * l.weight * e * e;
      if (jacobian) {
        const int col = coordinate_col_[static_cast<std::size_t>(l.coordinate)];
        g(col) += l.weight * l.weight * e;
        H(col, col) += l.weight * l.weight;
      }
      continue;
    }
    const Vec3 a = JointAngles(state, l.joint);
    angle_term(l.joint, l.axis, WrapAngle(a[l.axis] - l.target_rad), l.weight);
  }
  for (const JointLimit& lim : limits_) {
    const double a = JointAngles(state, lim.joint)[lim.axis];
    const double w = 1.0 / options_.limit_sigma_rad;
    if (a > lim.upper_rad) angle_term(lim.joint, lim.axis, a - lim.upper_rad, w);
    else if (a < lim.lower_rad) angle_term(lim.joint, lim.axis, a - lim.lower_rad, w);
  }
  if (prior_active_) {
    // w_prior² ‖state ⊖ pred‖², per joint block: rotations through the right Jacobian of
    // their log, scalars directly.
    const double w = 1.0 / options_.prior_sigma;
    const double w2 = w * w;
    Difference(model_, pred_, state, prior_e_);
    cost += w2 * prior_e_.squaredNorm();
    if (jacobian) {
      auto rot_block = [&](int o) {
        const Vec3 e = prior_e_.segment<3>(o);
        const Mat3 J = RightJacobianInverseSO3(e);
        const Mat3 JtJ = w2 * J.transpose() * J;
        const Vec3 Jte = w2 * J.transpose() * e;
        for (int i = 0; i < 3; ++i) {
          g(o + i) += Jte(i);
          for (int j = 0; j <= i; ++j) H(o + i, o + j) += JtJ(i, j);
        }
      };
      auto prior_joint = [&](const Joint& joint) {
        const int o = joint.velocity_offset;
        const int first_rot = joint.type == JointType::kBall ? 0 : joint.type == JointType::kFree ? 3 : joint.num_velocities;
        for (int k = 0; k < first_rot; ++k) {
          g(o + k) += w2 * prior_e_(o + k);
          H(o + k, o + k) += w2;
        }
        if (joint.has_rotation_matrix) rot_block(o + first_rot);
      };
      prior_joint(model_.root_joint());
      for (const Joint& joint : model_.joints()) prior_joint(joint);
    }
  }
  if (jacobian && tree_) {
    tree_->MirrorJointBlocks(H);
    tree_->Capture(col_twist_, M_seg_, &H == &Ht_);
  } else if (jacobian) {
    H.triangularView<Eigen::StrictlyUpper>() = H.transpose().triangularView<Eigen::StrictlyUpper>();
  }
  return cost;
}

FrameReport LmSolver::Solve(const FrameTargets& targets, State& state, std::span<Pose> X_world_segment) {
  const auto t_start = std::chrono::steady_clock::now();
  FrameReport report;
  SetUpFrame(targets);
  if (solved_frames_ == 0) pred_ = state;
  Predict();
  // Warm start from the constant-velocity prediction: its error is O(a·dt²) where the
  // previous posture's is O(v·dt), which saves about one iteration per frame.
  if (options_.extrapolate && solved_frames_ >= 2) state = pred_;
  ProjectHardLocks(state);

  double cost = Evaluate(targets, state, true, H_, g_);
  double mu = options_.initial_damping;  // relative: damping = μ·diag(JᵀJ)
  double nu = 2.0;
  report.termination = Termination::kMaxIterations;
  report.smallest_damping = mu;
  bool gradient_stale = false;  // g_ is from before the accepted step
  bool kinematics_at_state = true;  // kd_ holds the forward kinematics of `state`
  int it = 0;
  for (; it < options_.max_iterations; ++it) {
    if (!std::isfinite(cost)) {
      report.termination = Termination::kFailed;
      break;
    }
    // Marquardt scaling: damp each DOF by its own curvature; DOF no sensor sees keep a
    // floor so the system stays positive definite and they simply do not move.
    const double dmax = std::max(H_.diagonal().maxCoeff(), 1e-12);
    const bool reduced = BuildReducedColumns(state);
    bool solved = false;
    while (!solved) {
      if (tree_) {
        solved = TreeSolve(reduced, mu, dmax);
      } else if (reduced) {
        solved = SolveReduced(mu, dmax);
      } else {
        Hr_ = H_;
        for (int i = 0; i < n_; ++i) Hr_(i, i) += mu * std::max(H_(i, i), 1e-9 * dmax) + 1e-300;
        if (TreeCholeskyInPlace(Hr_, col_parent_)) {
          delta_ = -g_;
          TreeCholeskySolveInPlace(Hr_, col_parent_, delta_);
          solved = true;
        }
      }
      if (!solved) {
        mu = std::max(mu * 10.0, 1e-12);
        if (mu > 1e20) break;
      }
    }
    if (!solved || !delta_.allFinite()) {
      report.termination = Termination::kFailed;
      break;
    }
    const double step = delta_.cwiseAbs().maxCoeff();
    // A step below tolerance is the last one: its trial point needs the cost only.
    if (tree_) tree_->Multiply(H_, delta_, Hdelta_);
    else Hdelta_.noalias() = H_ * delta_;
    const double predicted = -(delta_.dot(g_) + 0.5 * delta_.dot(Hdelta_));
    const bool last = step < options_.step_tolerance ||
                      (predicted < options_.predicted_tolerance && predicted < 1e-3 * cost);
    trial_ = state;
    Integrate(model_, delta_, trial_);
    ProjectHardLocks(trial_);
    // Evaluating the Jacobian at the trial point right away saves a pass per iteration;
    // it is wasted only when the step is rejected.
    const double trial_cost = Evaluate(targets, trial_, !last, Ht_, gt_);
    const double actual = cost - trial_cost;
    kinematics_at_state = std::isfinite(trial_cost) && actual >= 0.0;
    if (kinematics_at_state) {
      state = trial_;
      cost = trial_cost;
      if (!last) {
        H_.swap(Ht_);
        g_.swap(gt_);
        if (tree_) tree_->AcceptTrial();
      }
      gradient_stale = last;
      const double rho = predicted > 0.0 ? actual / predicted : 1.0;
      const double t = 2.0 * rho - 1.0;  // Nielsen's update; t³ written out (std::pow is a call)
      mu *= std::max(1.0 / 3.0, 1.0 - t * t * t);
      nu = 2.0;
      if (last || actual <= options_.cost_tolerance * cost) {
        report.termination = Termination::kConverged;
        ++it;
        break;
      }
    } else {
      // No better point nearby (or only rounding in the way): at the minimum.
      if (last || std::abs(actual) <= 1e-14 * std::max(cost, 1e-300)) {
        report.termination = Termination::kConverged;
        ++it;
        break;
      }
      mu *= nu;
      nu *= 2.0;
      report.smallest_damping = std::max(report.smallest_damping, mu);
      if (mu > 1e16) {
        report.termination = Termination::kStepTooSmall;
        ++it;
        break;
      }
    }
    if (options_.time_budget_us > 0.0) {
      const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t_start).count();
      if (us > options_.time_budget_us) {
        report.termination = Termination::kBudgetExceeded;
        ++it;
        break;
      }
    }
  }
  report.iterations = it;
  report.cost = cost;
  // After a cost-only last step g_ belongs to the point before it: report the gradient of
  // the quadratic model at the solution instead, g + Hδ (exact for a quadratic cost).
  report.final_f_norm = gradient_stale ? (g_ + Hdelta_).norm() : g_.norm();

  // Final kinematics (unless the last evaluation was at `state`) and unweighted errors.
  if (!kinematics_at_state) CalcForwardKinematics(model_, state, kd_);
  double sum_sq = 0.0;
  int n_pos = 0;
  for (std::size_t s = 0; s < model_.sensors().size(); ++s) {
    const Sample& sample = targets.samples[s];
    if (!sample.valid()) continue;
    const Sensor& sensor = model_.sensors()[s];
    if (MeasuresPosition(sensor.kind)) {
      const double e = (SensorPosition(model_, kd_, static_cast<int>(s)) - sample.p_world).norm();
      sum_sq += e * e;
      ++n_pos;
      report.max_position_error_m = std::max(report.max_position_error_m, e);
    }
    if (MeasuresOrientation(sensor.kind)) {
      report.max_orientation_error_rad =
          std::max(report.max_orientation_error_rad, LogSO3(sample.R_world.transpose() * SensorPose(model_, kd_, static_cast<int>(s)).R).norm());
    }
    if (robust_weight_[s] < 0.5) ++report.num_downweighted;
  }
  report.residual_rms_m = n_pos > 0 ? std::sqrt(sum_sq / n_pos) : 0.0;
  for (std::size_t k = 0; k < X_world_segment.size() && k < kd_.X_world_segment.size(); ++k) {
    X_world_segment[k] = kd_.X_world_segment[k];
  }
  prev2_ = prev_;
  prev_ = state;
  ++solved_frames_;
  return report;
}

void LmSolver::StepSystem(const FrameTargets& targets, const State& state, Eigen::MatrixXd& C, Eigen::MatrixXd& H,
                          Eigen::VectorXd& g) {
  SetUpFrame(targets);
  // The dense system, whatever the step mode (the tree mode fills joint blocks only).
  std::optional<TreeStep> tree;
  tree.swap(tree_);
  Evaluate(targets, state, true, H_, g_);
  tree.swap(tree_);
  if (!BuildReducedColumns(state)) {
    C = Eigen::MatrixXd::Identity(n_, n_);
    H = H_;
    g = g_;
    return;
  }
  ReducedSystem();
  C = Eigen::MatrixXd::Zero(n_, num_rcols_);
  for (int a = 0; a < num_rcols_; ++a) {
    const ReducedColumn& ra = rcols_[static_cast<std::size_t>(a)];
    for (int e = 0; e < ra.n; ++e) C(ra.index[static_cast<std::size_t>(e)], a) += ra.coef[static_cast<std::size_t>(e)];
  }
  H = Hr_.topLeftCorner(num_rcols_, num_rcols_).selfadjointView<Eigen::Lower>();
  g = gr_.head(num_rcols_);
}

double LmSolver::Cost(const FrameTargets& targets, const State& state) {
  SetUpFrame(targets);
  return Evaluate(targets, state, false, Ht_, gt_);
}

void LmSolver::ResidualAndJacobian(const FrameTargets& targets, const State& state, Eigen::VectorXd& r,
                                   Eigen::MatrixXd& J) {
  // Only the data terms (no robust loss, locks or prior): enough to check the analytic
  // sensor Jacobians, which every other term reuses in form.
  CalcForwardKinematics(model_, state, kd_);
  CalcMotionSubspace(model_, state, kd_);
  std::vector<double> rv;
  std::vector<Eigen::RowVectorXd> rows;
  for (std::size_t s = 0; s < model_.sensors().size(); ++s) {
    const Sample& sample = targets.samples[s];
    if (!sample.valid()) continue;
    const Sensor& sensor = model_.sensors()[s];
    const Pose X = SensorPose(model_, kd_, static_cast<int>(s));
    CalcSegmentJacobians(model_, kd_, sensor.segment, X.p, Jv_, Jw_);
    const double sq = std::sqrt(sample.quality);
    if (MeasuresPosition(sensor.kind)) {
      const Vec3 e = w_pos_[s] * sq * (X.p - sample.p_world);
      for (int i = 0; i < 3; ++i) {
        rv.push_back(e(i));
        rows.push_back(w_pos_[s] * sq * Jv_.row(i));
      }
    }
    if (MeasuresOrientation(sensor.kind)) {
      const Vec3 e = LogSO3(sample.R_world.transpose() * X.R);
      const Eigen::MatrixXd M = (w_rot_[s] * sq) * RightJacobianInverseSO3(e) * X.R.transpose() * Jw_;
      for (int i = 0; i < 3; ++i) {
        rv.push_back(w_rot_[s] * sq * e(i));
        rows.push_back(M.row(i));
      }
    }
  }
  r = Eigen::Map<Eigen::VectorXd>(rv.data(), static_cast<Eigen::Index>(rv.size()));
  J.resize(static_cast<Eigen::Index>(rows.size()), n_);
  for (std::size_t i = 0; i < rows.size(); ++i) J.row(static_cast<Eigen::Index>(i)) = rows[i];
}

}  // namespace kinefit
