#include "kinefit/kinematics/observability.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/math/so3.h"

namespace kinefit {

namespace {
constexpr int kJacobiMaxDof = 200;  // real models: 10-40 bodies, up to ~130 DOF
}  // namespace

namespace {

// A fixed, generic posture: bent joints so that no accidental symmetry (straight knee,
// sensors aligned with an axis) hides or fakes a rank deficiency. Scalar coordinates move
// off their defaults by a small irregular amount, kept inside their ranges.
State GenericPosture(const Model& model) {
  State s = State::Reference(model);
  for (std::size_t j = 0; j < s.R_jointP_jointC.size(); ++j) {
    const double k = static_cast<double>(j);
    s.R_jointP_jointC[j] = MatrixFromBryant123(Vec3(0.31 + 0.05 * k, -0.17 + 0.03 * k, 0.23 - 0.04 * k));
  }
  for (std::size_t c = 0; c < model.coordinates().size(); ++c) {
    const Coordinate& coord = model.coordinates()[c];
    if (coord.derived || coord.locked || coord.coupler >= 0) continue;
    const double step = (coord.unit == CoordinateUnit::kMetre ? 0.01 : 0.2) * (1.0 + 0.13 * static_cast<double>(c % 7));
    s.q[coord.q_index] = std::clamp(coord.default_value + step, coord.range_min, coord.range_max);
  }
  EnforceCouplers(model, s);
  if (model.root_joint().type == JointType::kFree) {
    SetRootPose(model, {MatrixFromBryant123(Vec3(0.1, -0.2, 0.3)), Vec3(0.1, 0.2, 0.9)}, s);
  }
  return s;
}

// Share of a null vector's norm below which a block counts as not involved.
constexpr double kInvolved = 1e-6;

}  // namespace

ObservabilityReport CheckObservability(const Model& model, const std::vector<bool>& sensor_present, double time_s) {
  const int n = model.num_dof();
  const State state = GenericPosture(model);
  KinematicsData data(model);
  CalcForwardKinematics(model, state, data);
  CalcMotionSubspace(model, state, data);

  std::vector<Eigen::RowVectorXd> rows;
  Jacobian3 Jv(3, n), Jw(3, n);
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    if (!sensor_present.empty() && !sensor_present[s]) continue;
    const Sensor& sensor = model.sensors()[s];
    const Pose X = SensorPose(model, data, static_cast<int>(s));
    CalcSegmentJacobians(model, data, sensor.segment, X.p, Jv, Jw);
    if (MeasuresPosition(sensor.kind)) for (int r = 0; r < 3; ++r) rows.push_back(Jv.row(r));
    // Rotations are scaled by a typical lever arm so that they weigh like positions.
    if (MeasuresOrientation(sensor.kind)) for (int r = 0; r < 3; ++r) rows.push_back(0.1 * Jw.row(r));
  }
  // A held coordinate is a constraint row on its tangent column (a ball angle: rotation
  // about parent-frame axis k per unit of the joint's local tangent, row k of R).
  auto hold = [&](int coordinate) {
    const Coordinate& c = model.coordinates()[static_cast<std::size_t>(coordinate)];
    const Joint& joint = model.joint(c.joint);
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
    if (c.derived) {
      const int axis = joint.type == JointType::kFree ? c.index_in_joint - 3 : c.index_in_joint;
      row.segment<3>(joint.velocity_offset + (joint.type == JointType::kFree ? 3 : 0)) = 0.1 * JointRotation(state, c.joint).row(axis);
    } else {
      for (int k = 0; k < joint.num_velocities; ++k) {
        if (joint.velocity_coordinates[static_cast<std::size_t>(k)] == coordinate) row[joint.velocity_offset + k] = 0.1;
      }
    }
    rows.push_back(row);
  };
  for (const JointLock& lock : model.locks()) {
    if (time_s >= lock.t_begin_s && time_s <= lock.t_end_s) hold(lock.coordinate);
  }
  for (std::size_t c = 0; c < model.coordinates().size(); ++c) {
    if (model.coordinates()[c].locked || model.coordinates()[c].coupler >= 0) hold(static_cast<int>(c));
  }

  Eigen::MatrixXd J(static_cast<Eigen::Index>(rows.size()), n);
  for (std::size_t r = 0; r < rows.size(); ++r) J.row(static_cast<Eigen::Index>(r)) = rows[r];

  ObservabilityReport report;
  report.num_dof = n;
  report.segment_observable.assign(model.segments().size(), true);

  Eigen::MatrixXd null_basis;
  if (J.rows() == 0) {
    null_basis = Eigen::MatrixXd::Identity(n, n);
    report.rank = 0;
  } else {
    // One-sided Jacobi is the most accurate SVD but its cost grows steeply with the DOF
    // (a 400-segment chain, 1203 DOF: 28 s); beyond real models' size the divide-and-
    // conquer SVD (bidiagonalisation, then Jacobi on small blocks) takes over.
    Eigen::VectorXd sv;
    if (n <= kJacobiMaxDof) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
      sv = svd.singularValues();
      null_basis = svd.matrixV();
    } else {
      Eigen::BDCSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
      sv = svd.singularValues();
      null_basis = svd.matrixV();
    }
    const double tol = 1e-9 * std::max(1.0, sv.size() > 0 ? sv(0) : 1.0);
    int rank = 0;
    for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv(i) > tol ? 1 : 0;
    report.rank = rank;
    null_basis = null_basis.rightCols(n - rank).eval();
  }
  if (null_basis.cols() == 0) return report;

  // Per DOF block (root translation, root rotation, each joint), the part of the null
  // space it carries: the block of the projector N Nᵀ.
  const Eigen::MatrixXd P = null_basis * null_basis.transpose();
  auto add = [&](int segment, int joint, const Eigen::Matrix3d& block, const Mat3& R_to_report, bool translation) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(R_to_report * block * R_to_report.transpose());
    for (int k = 2; k >= 0; --k) {
      if (es.eigenvalues()(k) < kInvolved) continue;
      const Vec3 dir = es.eigenvectors().col(k);
      int axis = 0;
      dir.cwiseAbs().maxCoeff(&axis);
      UnobservedDof u;
      u.segment = segment;
      u.joint = joint;
      const std::string& seg = model.segments()[segment].name;
      if (joint < 0) {
        u.axis = translation ? axis : 3 + axis;
        u.message = fmt::format("{}: {} along world axis {} (direction [{:.2f}, {:.2f}, {:.2f}]) is not observed; "
                                "add a position or combined sensor",
                                seg, translation ? "translation" : "rotation", axis + 1, dir.x(), dir.y(), dir.z());
      } else {
        u.axis = axis;
        const std::string& jn = model.joints()[joint].name;
        u.message = fmt::format("{}: rotation about axis {} of joint {} (direction [{:.2f}, {:.2f}, {:.2f}] in its "
                                "parent frame) is not observed; lock it (--lock {}:{}) or add a sensor on {}",
                                seg, axis + 1, jn, dir.x(), dir.y(), dir.z(), jn, axis + 1, seg);
      }
      report.unobserved.push_back(u);
      report.segment_observable[segment] = false;
    }
  };
  // Scalar coordinates: one column each.
  auto add_scalar = [&](int segment, int joint, const Joint& jt, int k) {
    const int col = jt.velocity_offset + k;
    if (P(col, col) < kInvolved) return;
    const Coordinate& c = model.coordinates()[static_cast<std::size_t>(jt.velocity_coordinates[static_cast<std::size_t>(k)])];
    UnobservedDof u;
    u.segment = segment;
    u.joint = joint < 0 ? -1 : joint;
    u.axis = c.index_in_joint;
    u.message = fmt::format("{}: coordinate {} of joint {} is not observed; lock it (--lock {}) or add a sensor on {}",
                            model.segments()[segment].name, c.name, jt.name, c.name, model.segments()[segment].name);
    report.unobserved.push_back(u);
    report.segment_observable[segment] = false;
  };
  auto add_joint = [&](const Joint& jt, int j) {
    const int o = jt.velocity_offset;
    const int report_joint = j == kRootJoint ? -1 : j;
    if (jt.type == JointType::kBall) {
      add(jt.child, report_joint, P.block<3, 3>(o, o), JointRotation(state, j), false);
    } else if (jt.type == JointType::kFree && j == kRootJoint) {
      add(jt.child, -1, P.block<3, 3>(o, o), Mat3::Identity(), true);
      add(jt.child, -1, P.block<3, 3>(o + 3, o + 3), RootPose(model, state).R, false);
    } else if (jt.type == JointType::kFree) {
      add(jt.child, report_joint, P.block<3, 3>(o + 3, o + 3), JointRotation(state, j), false);
      for (int k = 0; k < 3; ++k) add_scalar(jt.child, report_joint, jt, k);
    } else {
      for (int k = 0; k < jt.num_velocities; ++k) add_scalar(jt.child, report_joint, jt, k);
    }
  };
  add_joint(model.root_joint(), kRootJoint);
  for (std::size_t j = 0; j < model.joints().size(); ++j) add_joint(model.joints()[j], static_cast<int>(j));
  return report;
}

}  // namespace kinefit
