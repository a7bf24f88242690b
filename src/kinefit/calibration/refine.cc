// Global refinement of a calibration: Levenberg–Marquardt over the calibration
// parameters θ (joint positions, sensor placements) and the postures q_f of the
// calibration frames, minimising ½ Σ_f |r_f(θ, q_f)|² with whitened residuals
// (position / σ_p, orientation / σ_R).
//
// A weak prior pulls θ towards its start (σ of centimetres and degrees): it fixes those
// gauge directions and the near-null ones (a hinge along its axis), where the data say
// nothing and LM would otherwise creep for many iterations, and leaves every direction
// the data determine to millimetres practically unbiased.
//
// Each frame's residuals depend on its own posture and on θ only, so the normal
// equations have an arrow shape: blocks A_f = J_fᵀJ_f on the diagonal, B_f = J_fᵀJ_θ in
// the last block column, C = Σ J_θᵀJ_θ in the corner. Eliminating the postures leaves the
// small Schur complement S = C + μI − Σ B_fᵀ (A_f + μI)⁻¹ B_f (bundle adjustment's
// reduced camera system). The damping is μI, not μ·diag: the steps then stay orthogonal
// to the gauge directions (turning a segment's working frame and compensating its
// sensors and posture changes nothing), and the caller fixes the gauge afterwards by
// rebuilding the segment frames from the refined joint centres.
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "kinefit/calibration/internal.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_spec.h"

namespace kinefit::calib {

namespace {

// Where each calibration parameter block starts in θ (−1: not a parameter).
struct Layout {
  std::vector<int> joint_offset, sensor_position, sensor_rotation;
  int size = 0;
};

Layout MakeLayout(const Model& model, const RefineProblem& p) {
  Layout L;
  L.joint_offset.assign(model.joints().size(), -1);
  L.sensor_position.assign(model.sensors().size(), -1);
  L.sensor_rotation.assign(model.sensors().size(), -1);
  for (std::size_t j = 0; j < model.joints().size() && j < p.joint_basis.size(); ++j) {
    if (p.joint_basis[j].cols() == 0) continue;
    L.joint_offset[j] = L.size;
    L.size += static_cast<int>(p.joint_basis[j].cols());
  }
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    const SensorKind kind = model.sensors()[s].kind;
    if (s < p.sensor_position_free.size() && p.sensor_position_free[s] && MeasuresPosition(kind)) {
      L.sensor_position[s] = L.size;
      L.size += 3;
    }
    if (s < p.sensor_rotation_free.size() && p.sensor_rotation_free[s] && MeasuresOrientation(kind)) {
      L.sensor_rotation[s] = L.size;
      L.size += 3;
    }
  }
  return L;
}

// The model moved by the calibration step `delta`: joint positions by their basis,
// sensor positions additively, sensor rotations by R ← R exp(δ).
Model ApplyStep(const Model& model, const Layout& L, const RefineProblem& p, const Eigen::VectorXd& delta) {
  if (L.size == 0) return model;
  ModelSpec spec = ToSpec(model);
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    if (L.joint_offset[j] < 0) continue;
    const auto k = p.joint_basis[j].cols();
    spec.joints[j].X_parent_jointP.p += p.joint_basis[j] * delta.segment(L.joint_offset[j], k);
  }
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    if (L.sensor_position[s] >= 0) spec.sensors[s].X_segment_sensor.p += delta.segment<3>(L.sensor_position[s]);
    if (L.sensor_rotation[s] >= 0) {
      spec.sensors[s].X_segment_sensor.R = spec.sensors[s].X_segment_sensor.R * ExpSO3(delta.segment<3>(L.sensor_rotation[s]));
    }
  }
  // Lengths of segments with joints follow their joints (BuildModel derives them).
  for (std::size_t g = 0; g < model.segments().size(); ++g) {
    if (!model.segments()[g].child_joints.empty()) spec.segments[g].length_m.reset();
  }
  return BuildModel(spec);
}

struct Weights {
  double position, orientation;  // 1/σ
};

// 1/σ² of the prior on each calibration parameter (see RefineProblem::prior_sigma_*).
Eigen::VectorXd PriorPrecision(const Model& model, const Layout& L, const RefineProblem& p) {
  Eigen::VectorXd w(L.size);
  const double wp = 1.0 / (p.prior_sigma_position_m * p.prior_sigma_position_m);
  const double wr = 1.0 / (p.prior_sigma_rotation_rad * p.prior_sigma_rotation_rad);
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    if (L.joint_offset[j] >= 0) w.segment(L.joint_offset[j], p.joint_basis[j].cols()).setConstant(wp);
  }
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    if (L.sensor_position[s] >= 0) w.segment<3>(L.sensor_position[s]).setConstant(wp);
    if (L.sensor_rotation[s] >= 0) w.segment<3>(L.sensor_rotation[s]).setConstant(wr);
  }
  return w;
}

// ∂x/∂θ of the world position x of a point fixed on `segment`: the positions of the
// joints on its path translate it by R_world_parent·B (its own parent's frame), plus
// `own_joint`'s position when x is that joint's centre (a point on its parent segment).
void AddPointCalibrationJacobian(const Model& model, const Layout& L, const RefineProblem& p, const KinematicsData& data,
                                 int segment, int own_joint, const Eigen::RowVector3d& dr_dx, int nd, Eigen::MatrixXd& J,
                                 int row) {
  const auto add = [&](int j) {
    if (L.joint_offset[j] < 0) return;
    const Mat3& R_world_parent = data.X_world_segment[model.joints()[j].parent].R;
    J.block(row, nd + L.joint_offset[j], 1, p.joint_basis[j].cols()) += dr_dx * R_world_parent * p.joint_basis[j];
  };
  for (int j : model.JointPath(segment)) add(j);
  if (own_joint >= 0) add(own_joint);
}

// Adds g·∂x/∂(q, θ) to row `row` of J, x the centre of `joint`: a point on its parent
// segment (the child's origin).
void AddJointCentreJacobian(const Model& model, const Layout& L, const RefineProblem& p,
                            const KinematicsData& data, int joint, const Eigen::RowVector3d& g, int row, Eigen::MatrixXd& J,
                            Jacobian3& Jv) {
  const int nd = model.num_dof();
  Jacobian3 none(3, 0);
  const int seg = model.joints()[joint].parent;
  CalcSegmentJacobians(model, data, seg, JointCentre(data, joint), Jv, none);
  J.row(row).head(nd) += g * Jv;
  AddPointCalibrationJacobian(model, L, p, data, seg, joint, g, nd, J, row);
}

// The hinge rule as a residual on the reference frame: the centre's offset along the
// axis from the point of the neighbours' line nearest it (or from the one neighbour).
void HingeResiduals(const Model& model, const Layout& L, const RefineProblem& p,
                    KinematicsData& data, Eigen::MatrixXd* J, Eigen::VectorXd* r, int row) {
  Jacobian3 Jv(3, model.num_dof());
  for (const HingeConstraint& h : p.hinge_constraints) {
    const Vec3& a = h.axis_world;
    const Vec3 x = JointCentre(data, h.joint);
    const double k = 1.0 / p.hinge_sigma_m;
    Eigen::RowVector3d dr_dx, dr_dprox = Eigen::RowVector3d::Zero(), dr_ddist = Eigen::RowVector3d::Zero();
    double value = 0.0;
    const Vec3 xp = h.proximal >= 0 ? JointCentre(data, h.proximal) : Vec3::Zero();
    if (h.proximal >= 0 && h.distal >= 0) {
      // r = a·d − (a·u)(u·d), d = x − x_prox, u = (x_dist − x_prox)/|…|.
      const Vec3 e = JointCentre(data, h.distal) - xp;
      const double len = e.norm();
      const Vec3 u = e / len;
      const Vec3 d = x - xp;
      value = a.dot(d) - a.dot(u) * u.dot(d);
      dr_dx = (a - a.dot(u) * u).transpose();
      const Eigen::RowVector3d dr_du = (-u.dot(d) * a - a.dot(u) * d).transpose();
      dr_ddist = dr_du * (Mat3::Identity() - u * u.transpose()) / len;
      dr_dprox = -dr_dx - dr_ddist;
    } else {
      const int n = h.proximal >= 0 ? h.proximal : h.distal;
      value = a.dot(x - JointCentre(data, n));
      dr_dx = a.transpose();
      (h.proximal >= 0 ? dr_dprox : dr_ddist) = -a.transpose();
    }
    (*r)(row) = k * value;
    if (J) {
      AddJointCentreJacobian(model, L, p, data, h.joint, k * dr_dx, row, *J, Jv);
      if (h.proximal >= 0) AddJointCentreJacobian(model, L, p, data, h.proximal, k * dr_dprox, row, *J, Jv);
      if (h.distal >= 0) AddJointCentreJacobian(model, L, p, data, h.distal, k * dr_ddist, row, *J, Jv);
    }
    ++row;
  }
}

// Given centres as residuals on the reference frame: (centre − x_world) / σ, 3 rows each.
void PointResiduals(const Model& model, const Layout& L, const RefineProblem& p, KinematicsData& data,
                    Eigen::MatrixXd* J, Eigen::VectorXd* r, int row) {
  const double k = 1.0 / p.point_sigma_m;
  Jacobian3 Jv(3, model.num_dof());
  for (const PointConstraint& c : p.point_constraints) {
    r->segment<3>(row) = k * (JointCentre(data, c.joint) - c.x_world);
    if (J) {
      for (int a = 0; a < 3; ++a) {
        AddJointCentreJacobian(model, L, p, data, c.joint, k * Eigen::RowVector3d::Unit(a), row + a, *J, Jv);
      }
    }
    row += 3;
  }
}

// Residuals of one frame and, when J is given, their Jacobian [∂r/∂q | ∂r/∂θ]; frame 0
// (the reference posture) also carries the hinge rules. Returns ½|r|².
double FrameResiduals(const Model& model, const Layout& L, const RefineProblem& p, const Weights& w,
                      std::span<const Sample> frame, bool reference, const State& state, KinematicsData& data,
                      Eigen::MatrixXd* J, Eigen::VectorXd* r) {
  CalcForwardKinematics(model, state, data);
  if (J) CalcMotionSubspace(model, state, data);
  const int nd = model.num_dof();
  int rows = 0;
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    if (!frame[s].valid()) continue;
    rows += (MeasuresPosition(model.sensors()[s].kind) ? 3 : 0) + (MeasuresOrientation(model.sensors()[s].kind) ? 3 : 0);
  }
  const int hinge_rows = reference ? static_cast<int>(p.hinge_constraints.size()) : 0;
  const int point_rows = reference ? 3 * static_cast<int>(p.point_constraints.size()) : 0;
  rows += hinge_rows + point_rows;
  r->resize(rows);
  if (J) J->setZero(rows, nd + L.size);
  Jacobian3 Jv(3, nd), Jw(3, nd), none(3, 0);
  int row = 0;
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    const Sample& sample = frame[s];
    if (!sample.valid()) continue;
    const Sensor& sensor = model.sensors()[s];
    const Pose& X_world_seg = data.X_world_segment[sensor.segment];
    const Pose X_world_sensor = X_world_seg * sensor.X_segment_sensor;
    const double q = std::sqrt(sample.quality);
    if (MeasuresPosition(sensor.kind)) {
      const double k = q * w.position;
      r->segment<3>(row) = k * (X_world_sensor.p - sample.p_world);
      if (J) {
        CalcSegmentJacobians(model, data, sensor.segment, X_world_sensor.p, Jv, none);
        J->block(row, 0, 3, nd) = k * Jv;
        if (L.sensor_position[s] >= 0) J->block<3, 3>(row, nd + L.sensor_position[s]) = k * X_world_seg.R;
        // Moving joint j's position (parent frame) translates its whole subtree.
        for (int j : model.JointPath(sensor.segment)) {
          if (L.joint_offset[j] < 0) continue;
          const Mat3& R_world_parent = data.X_world_segment[model.joints()[j].parent].R;
          J->block(row, nd + L.joint_offset[j], 3, p.joint_basis[j].cols()) = k * R_world_parent * p.joint_basis[j];
        }
      }
      row += 3;
    }
    if (MeasuresOrientation(sensor.kind)) {
      const double k = q * w.orientation;
      const Vec3 e = LogSO3(sample.R_world.transpose() * X_world_sensor.R);  // rotation from measured to predicted
      r->segment<3>(row) = k * e;
      if (J) {
        // R_pred ← exp(ω) R_pred gives e ← e + Jr⁻¹(e) R_predᵀ ω; R_sensor ← R_sensor exp(δ) gives Jr⁻¹(e) δ.
        const Mat3 Jri = RightJacobianInverseSO3(e);
        CalcSegmentJacobians(model, data, sensor.segment, X_world_sensor.p, none, Jw);
        J->block(row, 0, 3, nd) = k * Jri * X_world_sensor.R.transpose() * Jw;
        if (L.sensor_rotation[s] >= 0) J->block<3, 3>(row, nd + L.sensor_rotation[s]) = k * Jri;
      }
      row += 3;
    }
  }
  if (hinge_rows > 0) HingeResiduals(model, L, p, data, J, r, row);
  if (point_rows > 0) PointResiduals(model, L, p, data, J, r, row + hinge_rows);
  return 0.5 * r->squaredNorm();
}

double TotalCost(const Model& model, const Layout& L, const RefineProblem& p, const Weights& w,
                 const std::vector<State>& states, KinematicsData& data, int* residuals) {
  double cost = 0.0;
  Eigen::VectorXd r;
  int n = 0;
  for (std::size_t f = 0; f < p.frames.size(); ++f) {
    cost += FrameResiduals(model, L, p, w, p.frames[f], f == 0, states[f], data, nullptr, &r);
    n += static_cast<int>(r.size());
  }
  if (residuals) *residuals = n;
  return cost;
}

RefineResult Solve(const Model& model0, const RefineProblem& p) {
  const Layout L = MakeLayout(model0, p);
  const Weights w{1.0 / p.sigma_position_m, 1.0 / p.sigma_orientation_rad};
  const std::size_t nf = p.frames.size();
  const int nd = model0.num_dof();
  const int np = L.size;
  RefineResult res;
  res.model = model0;
  res.states = p.states;
  res.parameters = np;
  KinematicsData data(model0);
  // θ moved so far from the start (rotations: the sum of their small steps), for the prior.
  const Eigen::VectorXd prior = PriorPrecision(model0, L, p);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(np);
  const auto prior_cost = [&](const Eigen::VectorXd& t) { return 0.5 * t.dot(prior.cwiseProduct(t)); };
  int residuals = 0;
  double cost = TotalCost(res.model, L, p, w, res.states, data, &residuals);
  res.cost_before = res.cost_after = cost;
  res.termination = "converged";
  if (nf == 0) return res;

  std::vector<Eigen::MatrixXd> A(nf), B(nf), X(nf);
  std::vector<Eigen::VectorXd> g(nf), y(nf), step_f(nf);
  Eigen::MatrixXd J;
  Eigen::VectorXd r;
  double mu = -1.0, nu = 2.0;
  for (int iter = 0; iter < p.max_iterations; ++iter) {
    // Whitened residuals at the 1e-6 σ level: the data are fitted exactly.
    if (cost <= 0.5e-12 * residuals) {
      res.termination = "converged (exact fit)";
      break;
    }
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(np, np);
    Eigen::VectorXd gc = Eigen::VectorXd::Zero(np);
    double max_diag = 0.0;
    for (std::size_t f = 0; f < nf; ++f) {
      FrameResiduals(res.model, L, p, w, p.frames[f], f == 0, res.states[f], data, &J, &r);
      const auto Js = J.leftCols(nd);
      const auto Jc = J.rightCols(np);
      A[f] = Js.transpose() * Js;
      B[f] = Js.transpose() * Jc;
      g[f] = Js.transpose() * r;
      C.noalias() += Jc.transpose() * Jc;
      gc.noalias() += Jc.transpose() * r;
      max_diag = std::max(max_diag, A[f].diagonal().maxCoeff());
    }
    if (np > 0) {
      C.diagonal() += prior;
      gc += prior.cwiseProduct(theta);
      max_diag = std::max(max_diag, C.diagonal().maxCoeff());
    }
    if (mu < 0.0) mu = 1e-6 * std::max(max_diag, 1.0);

    bool accepted = false;
    for (int attempt = 0; attempt < 30 && !accepted; ++attempt) {
      // Schur complement on the calibration block, then back-substitution per frame.
      Eigen::MatrixXd S = C + mu * Eigen::MatrixXd::Identity(np, np);
      Eigen::VectorXd rhs = gc;
      for (std::size_t f = 0; f < nf; ++f) {
        const Eigen::LLT<Eigen::MatrixXd> llt(A[f] + mu * Eigen::MatrixXd::Identity(nd, nd));
        y[f] = llt.solve(g[f]);
        if (np > 0) {  // (Eigen's solve of an empty right-hand side binds a null reference)
          X[f] = llt.solve(B[f]);
          S.noalias() -= B[f].transpose() * X[f];
          rhs.noalias() -= B[f].transpose() * y[f];
        }
      }
      const Eigen::VectorXd step_c = np > 0 ? Eigen::VectorXd(S.ldlt().solve(rhs)) : Eigen::VectorXd();
      double predicted = 0.0, step_sq = 0.0;  // ½ δᵀ(μδ + g): the decrease the linear model predicts
      for (std::size_t f = 0; f < nf; ++f) {
        step_f[f] = np > 0 ? Eigen::VectorXd(y[f] - X[f] * step_c) : y[f];
        predicted += 0.5 * step_f[f].dot(mu * step_f[f] + g[f]);
        step_sq += step_f[f].squaredNorm();
      }
      if (np > 0) {
        predicted += 0.5 * step_c.dot(mu * step_c + gc);
        step_sq += step_c.squaredNorm();
      }
      if (!std::isfinite(predicted)) {
        res.termination = "failed (non-finite step)";
        res.converged = false;
        res.cost_after = cost;
        return res;
      }
      Model trial_model = np > 0 ? ApplyStep(res.model, L, p, -step_c) : res.model;
      std::vector<State> trial_states = res.states;
      for (std::size_t f = 0; f < nf; ++f) Integrate(trial_model, -step_f[f], trial_states[f]);
      const Eigen::VectorXd trial_theta = np > 0 ? Eigen::VectorXd(theta - step_c) : theta;
      const double trial_cost = TotalCost(trial_model, L, p, w, trial_states, data, nullptr) + prior_cost(trial_theta);
      const double rho = predicted > 0.0 ? (cost - trial_cost) / predicted : -1.0;
      if (trial_cost < cost && rho > 0.0) {
        // Nielsen's update: shrink μ by up to 3 when the model predicted the decrease well.
        mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
        nu = 2.0;
        const double decrease = cost - trial_cost;
        res.model = std::move(trial_model);
        res.states = std::move(trial_states);
        theta = trial_theta;
        cost = trial_cost;
        accepted = true;
        res.iterations = iter + 1;
        // Whitened residuals make the cost ½χ²: a step that lowers χ² by less than 0.02
        // moves no parameter by a noticeable fraction of its standard deviation. (Along a
        // near-null direction, e.g. a hinge along its axis, Gauss–Newton creeps on for
        // many iterations otherwise.)
        // On real data (soft tissue) χ² is large and keeps falling slowly; the step of the
        // calibration parameters says when nothing moves any more: below 0.01 mm and
        // 0.0006° (1e-5 m or rad) per iteration.
        const double largest_step = np > 0 ? step_c.cwiseAbs().maxCoeff() : 0.0;
        if (p.progress) p.progress({iter + 1, p.max_iterations, cost});
        if (decrease < 0.01 || decrease < 1e-10 * trial_cost || std::sqrt(step_sq) < 1e-12 ||
            (np > 0 && largest_step < p.step_tolerance)) {
          res.cost_after = cost;
          return res;
        }
        res.last_step = largest_step;
      } else {
        mu *= nu;
        nu *= 2.0;
      }
    }
    if (!accepted) {
      res.termination = "converged (no further decrease)";
      break;
    }
    if (iter + 1 == p.max_iterations) {
      res.termination = "not converged";
      res.converged = false;
    }
  }
  res.cost_after = cost;
  return res;
}

}  // namespace

RefineResult Refine(const Model& model, const RefineProblem& problem) { return Solve(model, problem); }

int NumCalibrationParameters(const Model& model, const RefineProblem& problem) { return MakeLayout(model, problem).size; }

double CalcFrameResiduals(const Model& model, const RefineProblem& problem, std::size_t frame, const State& state,
                          Eigen::MatrixXd* J, Eigen::VectorXd* r) {
  const Layout L = MakeLayout(model, problem);
  KinematicsData data(model);
  return FrameResiduals(model, L, problem, {1.0 / problem.sigma_position_m, 1.0 / problem.sigma_orientation_rad},
                        problem.frames[frame], frame == 0, state, data, J, r);
}

Model ApplyCalibrationStep(const Model& model, const RefineProblem& problem, const Eigen::VectorXd& delta) {
  return ApplyStep(model, MakeLayout(model, problem), problem, delta);
}

std::vector<State> FitPostures(const Model& model, const std::vector<std::vector<Sample>>& frames,
                               std::vector<State> states, double sigma_position_m, double sigma_orientation_rad,
                               int max_iterations) {
  RefineProblem p;
  p.frames = frames;
  p.states = std::move(states);
  p.sigma_position_m = sigma_position_m;
  p.sigma_orientation_rad = sigma_orientation_rad;
  p.max_iterations = max_iterations;
  return Solve(model, p).states;
}

ResidualStats CalcResidualStats(const Model& model, const std::vector<std::vector<Sample>>& frames,
                                const std::vector<State>& states) {
  ResidualStats st;
  KinematicsData data(model);
  double sp = 0.0, sr = 0.0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    CalcForwardKinematics(model, states[f], data);
    for (std::size_t s = 0; s < model.sensors().size(); ++s) {
      const Sample& sample = frames[f][s];
      if (!sample.valid()) continue;
      const Pose X = SensorPose(model, data, static_cast<int>(s));
      if (MeasuresPosition(model.sensors()[s].kind)) {
        sp += (X.p - sample.p_world).squaredNorm();
        ++st.positions;
      }
      if (MeasuresOrientation(model.sensors()[s].kind)) {
        sr += LogSO3(sample.R_world.transpose() * X.R).squaredNorm();
        ++st.orientations;
      }
    }
  }
  if (st.positions > 0) st.rms_position_m = std::sqrt(sp / st.positions);
  if (st.orientations > 0) st.rms_orientation_rad = std::sqrt(sr / st.orientations);
  return st;
}

}  // namespace kinefit::calib
