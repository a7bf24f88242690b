#include "kinefit/kinematics/observability.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <fmt/format.h>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/math/so3.h"

namespace kinefit {

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;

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
// Singular values below this share of the largest (at least 1) count as zero.
constexpr double kRankTolerance = 1e-9;
// Rotations are scaled by a typical lever arm so that they weigh like positions.
constexpr double kLever = 0.1;

int NumericalRank(const Eigen::VectorXd& sv) {
  const double tol = kRankTolerance * std::max(1.0, sv.size() > 0 ? sv(0) : 1.0);
  int rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i) rank += sv(i) > tol ? 1 : 0;
  return rank;
}

// Everything both checks share: the posture, its kinematics and the constraint rows of
// held coordinates, per joint on the joint's own tangent columns.
struct Setup {
  State state;
  KinematicsData data;
  std::vector<Eigen::MatrixXd> holds;  // per joint (index j + 1; 0 = the root): rows × num_velocities
  Setup(const Model& model, double time_s) : state(GenericPosture(model)), data(model) {
    CalcForwardKinematics(model, state, data);
    CalcMotionSubspace(model, state, data);
    std::vector<std::vector<Eigen::RowVectorXd>> rows(model.joints().size() + 1);
    // A held coordinate is a constraint row on its tangent column (a ball angle: rotation
    // about parent-frame axis k per unit of the joint's local tangent, row k of R).
    auto hold = [&](int coordinate) {
      const Coordinate& c = model.coordinates()[static_cast<std::size_t>(coordinate)];
      const Joint& joint = model.joint(c.joint);
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(joint.num_velocities);
      if (c.derived) {
        const bool free = joint.type == JointType::kFree;
        row.segment<3>(free ? 3 : 0) = kLever * JointRotation(state, c.joint).row(free ? c.index_in_joint - 3 : c.index_in_joint);
      } else {
        for (int k = 0; k < joint.num_velocities; ++k) {
          if (joint.velocity_coordinates[static_cast<std::size_t>(k)] == coordinate) row[k] = kLever;
        }
      }
      rows[static_cast<std::size_t>(c.joint == kRootJoint ? 0 : c.joint + 1)].push_back(row);
    };
    for (const JointLock& lock : model.locks()) {
      if (time_s >= lock.t_begin_s && time_s <= lock.t_end_s) hold(lock.coordinate);
    }
    for (std::size_t c = 0; c < model.coordinates().size(); ++c) {
      if (model.coordinates()[c].locked || model.coordinates()[c].coupler >= 0) hold(static_cast<int>(c));
    }
    holds.resize(rows.size());
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const Joint& joint = model.joint(j == 0 ? kRootJoint : static_cast<int>(j) - 1);
      holds[j].resize(static_cast<Eigen::Index>(rows[j].size()), joint.num_velocities);
      for (std::size_t r = 0; r < rows[j].size(); ++r) holds[j].row(static_cast<Eigen::Index>(r)) = rows[j][r];
    }
  }
};

// Rows of the sensors on `segment` acting on its twist (ω, v at point o).
void SensorRows(const Model& model, const Setup& setup, const std::vector<bool>& present, int segment,
                const Vec3& o, std::vector<Eigen::Matrix<double, 1, 6>>& rows) {
  for (int s : model.SensorsOn(segment)) {
    if (!present.empty() && !present[static_cast<std::size_t>(s)]) continue;
    const Sensor& sensor = model.sensors()[static_cast<std::size_t>(s)];
    const Vec3 r = SensorPose(model, setup.data, s).p - o;
    if (MeasuresPosition(sensor.kind)) {
      // v_p = v + ω × r = v − [r]× ω.
      const Mat3 Rx = Hat(r);
      for (int i = 0; i < 3; ++i) {
        Eigen::Matrix<double, 1, 6> row;
        row << -Rx.row(i), Vec3::Unit(i).transpose();
        rows.push_back(row);
      }
    }
    if (MeasuresOrientation(sensor.kind)) {
      for (int i = 0; i < 3; ++i) {
        Eigen::Matrix<double, 1, 6> row = Eigen::Matrix<double, 1, 6>::Zero();
        row(i) = kLever;
        rows.push_back(row);
      }
    }
  }
}

// Joint j's motion subspace (ω; v at its centre), 6 × num_velocities.
Eigen::Matrix<double, 6, Eigen::Dynamic> JointSubspace(const KinematicsData& data, const Joint& joint) {
  Eigen::Matrix<double, 6, Eigen::Dynamic> S(6, joint.num_velocities);
  for (int k = 0; k < joint.num_velocities; ++k) {
    const auto c = static_cast<std::size_t>(joint.velocity_offset + k);
    S.col(k) << data.col_w[c], data.col_v[c];
  }
  return S;
}

// Moves a twist's reference point by d: ω stays, v' = v + ω × d.
Mat6 Shift(const Vec3& d) {
  Mat6 T = Mat6::Identity();
  T.bottomLeftCorner<3, 3>() = -Hat(d);
  return T;
}

// Orthonormal basis of the null space of `A` (rows × cols) and the rank.
Eigen::MatrixXd NullBasis(const Eigen::MatrixXd& A, int cols, int* rank_out = nullptr) {
  if (A.rows() == 0) {
    if (rank_out) *rank_out = 0;
    return Eigen::MatrixXd::Identity(cols, cols);
  }
  // The dense reference's big systems: divide and conquer (Jacobi's cost grows steeply).
  auto basis = [&](const auto& svd) -> Eigen::MatrixXd {
    const int rank = NumericalRank(svd.singularValues());
    if (rank_out) *rank_out = rank;
    return svd.matrixV().rightCols(cols - rank);
  };
  if (cols > 200) return basis(Eigen::BDCSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV));
  return basis(Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV));
}

// Reports, per DOF block (root translation, root rotation, each joint), the directions
// that the null space (orthonormal basis N, num_dof × k) moves: the blocks of N Nᵀ.
void ReportNullSpace(const Model& model, const State& state, const Eigen::MatrixXd& N, ObservabilityReport& report) {
  auto block = [&](int o, int size) -> Eigen::MatrixXd {
    const Eigen::MatrixXd Nj = N.middleRows(o, size);
    return Nj * Nj.transpose();
  };
  auto report_one = [&](int segment, int joint, const Vec3& dir, int axis, bool translation) {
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
  };
  auto add = [&](int segment, int joint, const Eigen::Matrix3d& b, const Mat3& R_to_report, bool translation) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(R_to_report * b * R_to_report.transpose());
    // Eigenvalues from the largest; equal ones (a free plane or all three axes: any basis
    // of it is an eigenbasis) are reported along the axes closest to them, so that the
    // answer depends on the null space only, not on how a solver happened to span it.
    for (int k = 2; k >= 0;) {
      int first = k;
      while (first > 0 && es.eigenvalues()(k) - es.eigenvalues()(first - 1) < kInvolved) --first;
      Mat3 P = es.eigenvectors().middleCols(first, k - first + 1) * es.eigenvectors().middleCols(first, k - first + 1).transpose();
      for (int m = k; m >= first; --m) {
        if (es.eigenvalues()(m) < kInvolved) continue;
        // The axis with the largest share; of equal ones (rounding apart) the first.
        int axis = 0;
        const double best = P.diagonal().maxCoeff();
        while (P(axis, axis) < best - 1e-9) ++axis;
        const Vec3 dir = P.col(axis).normalized();
        P -= dir * dir.transpose();
        report_one(segment, joint, dir, axis, translation);
      }
      k = first - 1;
    }
  };
  // Scalar coordinates: one column each.
  auto add_scalar = [&](int segment, int joint, const Joint& jt, int k) {
    const int col = jt.velocity_offset + k;
    if (N.row(col).squaredNorm() < kInvolved) return;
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
      add(jt.child, report_joint, block(o, 3), JointRotation(state, j), false);
    } else if (jt.type == JointType::kFree && j == kRootJoint) {
      add(jt.child, -1, block(o, 3), Mat3::Identity(), true);
      add(jt.child, -1, block(o + 3, 3), RootPose(model, state).R, false);
    } else if (jt.type == JointType::kFree) {
      add(jt.child, report_joint, block(o + 3, 3), JointRotation(state, j), false);
      for (int k = 0; k < 3; ++k) add_scalar(jt.child, report_joint, jt, k);
    } else {
      for (int k = 0; k < jt.num_velocities; ++k) add_scalar(jt.child, report_joint, jt, k);
    }
  };
  add_joint(model.root_joint(), kRootJoint);
  for (std::size_t j = 0; j < model.joints().size(); ++j) add_joint(model.joints()[j], static_cast<int>(j));
}

ObservabilityReport NewReport(const Model& model) {
  ObservabilityReport report;
  report.num_dof = model.num_dof();
  report.segment_observable.assign(model.segments().size(), true);
  return report;
}

}  // namespace

// The tree form of the rank test. Bottom-up, each segment's subtree (its sensors, its
// descendants' joints and holds) leaves a subspace A_s of the segment's twists (ω, v at its
// joint centre) that it can follow without moving a sensor; A_s is the null space of the
// segment's own sensor rows and, per child, of the twists that the child's A_c plus its
// joint's free directions cannot absorb. A joint's free directions with the parent at rest
// (holds satisfied, child twist in A_c) are the null-space dimensions it adds; so
// nullity = Σ_joints f_j, from 6-column SVDs only: O(n). The null basis that the report's
// per-axis directions need is then built top-down from each free direction (the subtree
// follows by least squares, the map L_j below), O(n) per unobserved DOF.
ObservabilityReport CheckObservability(const Model& model, const std::vector<bool>& sensor_present, double time_s) {
  const Setup setup(model, time_s);
  const KinematicsData& data = setup.data;
  const std::size_t nseg = model.segments().size();
  ObservabilityReport report = NewReport(model);

  // Per segment: reference point (its parent joint's centre), complement rows of A_s
  // (rows × 6, orthonormal), and the constraint rows its children pass up.
  std::vector<Vec3> origin(nseg);
  for (std::size_t s = 0; s < nseg; ++s) {
    const int pj = model.segments()[s].parent_joint;
    origin[s] = JointFrame(data, pj < 0 ? kRootJoint : pj).p;
  }
  std::vector<std::vector<Eigen::Matrix<double, 1, 6>>> rows(nseg);
  std::vector<Eigen::MatrixXd> complement(nseg);             // P_s: rows spanning A_s's orthogonal complement
  const std::size_t njoints = model.joints().size() + 1;     // index j + 1; 0 = the root joint
  std::vector<Eigen::MatrixXd> follow(njoints);              // L_j: dq_j = L_j V_parent (at the parent's origin)
  std::vector<Eigen::MatrixXd> free_dirs(njoints);           // the joint's free directions (num_velocities × f_j)
  int nullity = 0;

  auto joint_of = [&](std::size_t ji) -> const Joint& { return model.joint(ji == 0 ? kRootJoint : static_cast<int>(ji) - 1); };
  // Joint ji (child c) given A_c: its free directions, its follow map and the rows it
  // passes to its parent (empty for the root joint, whose parent is the world at rest).
  auto process_joint = [&](std::size_t ji) {
    const Joint& joint = joint_of(ji);
    const int c = joint.child;
    const Eigen::MatrixXd& Pc = complement[static_cast<std::size_t>(c)];
    const Eigen::MatrixXd Z = NullBasis(setup.holds[ji], joint.num_velocities);
    const Eigen::MatrixXd G = Pc * (JointSubspace(data, joint) * Z);
    int g = 0;
    Eigen::MatrixXd U, V;
    Eigen::VectorXd sv;
    if (G.rows() > 0 && G.cols() > 0) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(G, Eigen::ComputeFullU | Eigen::ComputeFullV);
      sv = svd.singularValues();
      g = NumericalRank(sv);
      U = svd.matrixU();
      V = svd.matrixV();
    } else {
      U = Eigen::MatrixXd::Identity(G.rows(), G.rows());
      V = Eigen::MatrixXd::Identity(G.cols(), G.cols());
    }
    const int z = static_cast<int>(Z.cols());
    free_dirs[ji] = Z * V.rightCols(z - g);
    nullity += z - g;
    if (joint.parent < 0) return;
    const Mat6 T = Shift(origin[static_cast<std::size_t>(c)] - origin[static_cast<std::size_t>(joint.parent)]);
    // dq = Z y with y = −G⁺ P_c T V_parent: the least-squares way to keep the child in A_c.
    Eigen::MatrixXd Gpinv = Eigen::MatrixXd::Zero(z, G.rows());
    for (int i = 0; i < g; ++i) Gpinv += V.col(i) * (U.col(i).transpose() / sv(i));
    follow[ji] = -Z * Gpinv * Pc * T;
    // Parent twists the child cannot absorb: outside T⁻¹(A_c + range(S Z)).
    const Eigen::MatrixXd up = U.rightCols(G.rows() - g).transpose() * Pc * T;
    for (Eigen::Index r = 0; r < up.rows(); ++r) rows[static_cast<std::size_t>(joint.parent)].push_back(up.row(r));
  };

  for (std::size_t k = nseg; k-- > 0;) {
    SensorRows(model, setup, sensor_present, static_cast<int>(k), origin[k], rows[k]);
    Eigen::MatrixXd A(static_cast<Eigen::Index>(rows[k].size()), 6);
    for (std::size_t r = 0; r < rows[k].size(); ++r) A.row(static_cast<Eigen::Index>(r)) = rows[k][r];
    rows[k].clear();
    if (A.rows() == 0) {
      complement[k].resize(0, 6);
    } else {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
      complement[k] = svd.matrixV().leftCols(NumericalRank(svd.singularValues())).transpose();
    }
    const int pj = model.segments()[k].parent_joint;
    process_joint(pj < 0 ? 0 : static_cast<std::size_t>(pj) + 1);
  }
  report.rank = report.num_dof - nullity;
  if (nullity == 0) return report;

  // Null basis: each free direction of joint j with the rest of the tree at rest above
  // it, its subtree following (children are stored after parents).
  const int n = model.num_dof();
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, nullity);
  std::vector<Eigen::Matrix<double, 6, 1>> twist(nseg);
  std::vector<char> moving(nseg, 0);
  int col = 0;
  for (std::size_t ji = 0; ji < njoints; ++ji) {
    const Joint& joint = joint_of(ji);
    for (Eigen::Index f = 0; f < free_dirs[ji].cols(); ++f, ++col) {
      std::fill(moving.begin(), moving.end(), 0);
      N.col(col).segment(joint.velocity_offset, joint.num_velocities) = free_dirs[ji].col(f);
      twist[static_cast<std::size_t>(joint.child)] = JointSubspace(data, joint) * free_dirs[ji].col(f);
      moving[static_cast<std::size_t>(joint.child)] = 1;
      for (std::size_t k = static_cast<std::size_t>(joint.child) + 1; k < nseg; ++k) {
        const int cj = model.segments()[k].parent_joint;
        const Joint& child_joint = model.joints()[static_cast<std::size_t>(cj)];
        const auto p = static_cast<std::size_t>(child_joint.parent);
        if (!moving[p]) continue;
        const Eigen::VectorXd dq = follow[static_cast<std::size_t>(cj) + 1] * twist[p];
        N.col(col).segment(child_joint.velocity_offset, child_joint.num_velocities) = dq;
        twist[k] = Shift(origin[k] - origin[p]) * twist[p] + JointSubspace(data, child_joint) * dq;
        moving[k] = 1;
      }
    }
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(N);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(n, nullity);
  ReportNullSpace(model, setup.state, Q, report);
  return report;
}

ObservabilityReport CheckObservabilityDense(const Model& model, const std::vector<bool>& sensor_present, double time_s) {
  const Setup setup(model, time_s);
  const int n = model.num_dof();
  std::vector<Eigen::RowVectorXd> rows;
  Jacobian3 Jv(3, n), Jw(3, n);
  for (std::size_t s = 0; s < model.sensors().size(); ++s) {
    if (!sensor_present.empty() && !sensor_present[s]) continue;
    const Sensor& sensor = model.sensors()[s];
    const Pose X = SensorPose(model, setup.data, static_cast<int>(s));
    CalcSegmentJacobians(model, setup.data, sensor.segment, X.p, Jv, Jw);
    if (MeasuresPosition(sensor.kind)) for (int r = 0; r < 3; ++r) rows.push_back(Jv.row(r));
    if (MeasuresOrientation(sensor.kind)) for (int r = 0; r < 3; ++r) rows.push_back(kLever * Jw.row(r));
  }
  for (std::size_t j = 0; j < setup.holds.size(); ++j) {
    const Joint& joint = model.joint(j == 0 ? kRootJoint : static_cast<int>(j) - 1);
    for (Eigen::Index r = 0; r < setup.holds[j].rows(); ++r) {
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
      row.segment(joint.velocity_offset, joint.num_velocities) = setup.holds[j].row(r);
      rows.push_back(row);
    }
  }
  Eigen::MatrixXd J(static_cast<Eigen::Index>(rows.size()), n);
  for (std::size_t r = 0; r < rows.size(); ++r) J.row(static_cast<Eigen::Index>(r)) = rows[r];

  ObservabilityReport report = NewReport(model);
  int rank = 0;
  const Eigen::MatrixXd N = NullBasis(J, n, &rank);
  report.rank = rank;
  if (N.cols() > 0) ReportNullSpace(model, setup.state, N, report);
  return report;
}

}  // namespace kinefit
