#include "kinefit/kinematics/observability.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/math/so3.h"

namespace kinefit {

namespace {

// A fixed, generic posture: bent joints so that no accidental symmetry (straight knee,
// sensors aligned with an axis) hides or fakes a rank deficiency.
State GenericPosture(const Model& model) {
  State s = State::Reference(model);
  for (std::size_t j = 0; j < s.R_jointP_jointC.size(); ++j) {
    const double k = static_cast<double>(j);
    s.R_jointP_jointC[j] = MatrixFromBryant123(Vec3(0.31 + 0.05 * k, -0.17 + 0.03 * k, 0.23 - 0.04 * k));
  }
  s.X_world_root.R = MatrixFromBryant123(Vec3(0.1, -0.2, 0.3));
  s.X_world_root.p = Vec3(0.1, 0.2, 0.9);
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

  std::vector<Eigen::RowVectorXd> rows;
  Jacobian3 Jv(3, n), Jw(3, n);
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    if (!sensor_present.empty() && !sensor_present[s]) continue;
    const Sensor& sensor = model.sensors()[s];
    const Pose X = SensorPose(model, data, static_cast<int>(s));
    CalcSegmentJacobians(model, state, data, sensor.segment, X.p, Jv, Jw);
    if (MeasuresPosition(sensor.kind)) for (int r = 0; r < 3; ++r) rows.push_back(Jv.row(r));
    // Rotations are scaled by a typical lever arm so that they weigh like positions.
    if (MeasuresOrientation(sensor.kind)) for (int r = 0; r < 3; ++r) rows.push_back(0.1 * Jw.row(r));
  }
  for (const JointLock& lock : model.locks()) {
    if (time_s < lock.t_begin_s || time_s > lock.t_end_s) continue;
    const Joint& joint = model.joints()[lock.joint];
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
    // Rotation about parent-frame axis k, per unit of the joint's local tangent: row k of R.
    row.segment<3>(joint.velocity_offset) = 0.1 * state.R_jointP_jointC[lock.joint].row(lock.axis);
    rows.push_back(row);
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
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
    const auto& sv = svd.singularValues();
    const double tol = 1e-9 * std::max(1.0, sv.size() > 0 ? sv(0) : 1.0);
    int rank = 0;
    for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv(i) > tol ? 1 : 0;
    report.rank = rank;
    null_basis = svd.matrixV().rightCols(n - rank);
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
  add(0, -1, P.block<3, 3>(0, 0), Mat3::Identity(), true);
  add(0, -1, P.block<3, 3>(3, 3), state.X_world_root.R, false);
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    const int o = joint.velocity_offset;
    add(joint.child, static_cast<int>(j), P.block<3, 3>(o, o), state.R_jointP_jointC[j], false);
  }
  return report;
}

}  // namespace kinefit
