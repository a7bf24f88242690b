#include <Eigen/Geometry>
#include <cmath>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/math/so3.h"

namespace kinefit {

namespace {

using TransformAxes = KinematicsData::TransformAxes;

// s = f(q of the axis's coordinates); dfdq (when not null) per argument.
double AxisValue(const Model& model, const State& state, const TransformAxis& t, double* dfdq) {
  if (t.coordinates.empty()) return t.function.Evaluate(nullptr, nullptr);
  std::array<double, kMaxAxisArguments> x{};
  const std::size_t n = t.coordinates.size();
  for (std::size_t k = 0; k < n; ++k) x[k] = state.q[model.coordinates()[static_cast<std::size_t>(t.coordinates[k])].q_index];
  return t.function.Evaluate(x.data(), dfdq);
}

Mat3 AxisAngle(const Vec3& axis, double angle) { return Eigen::AngleAxisd(angle, axis).toRotationMatrix(); }

bool IsIdentity(const Mat3& R) {
  return R(0, 0) == 1.0 && R(1, 1) == 1.0 && R(2, 2) == 1.0 && R(1, 0) == 0.0 && R(2, 0) == 0.0 && R(0, 1) == 0.0 &&
         R(2, 1) == 0.0 && R(0, 2) == 0.0 && R(1, 2) == 0.0;
}

// A · B where B is a model's fixed joint frame: most of these (OpenSim's especially) do
// not rotate, and skipping the 3×3 product is a large part of forward kinematics' cost.
Pose ComposeFixed(const Pose& A, const Pose& B) {
  if (IsIdentity(B.R)) return {A.R, A.R * B.p + A.p};
  return A * B;
}

// R ← R · rotation(axis, angle). About ±x, ±y or ±z (the axes of most models' custom
// joints) only two columns change; other axes take the general product.
void RotateAbout(Mat3& R, const Vec3& axis, double angle) {
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    if (std::abs(axis[k]) != 1.0 || axis[i] != 0.0 || axis[j] != 0.0) continue;
    const double c = std::cos(angle), s = axis[k] * std::sin(angle);
    const Vec3 ci = R.col(i), cj = R.col(j);
    R.col(i) = c * ci + s * cj;
    R.col(j) = c * cj - s * ci;
    return;
  }
  R = R * AxisAngle(axis, angle);
}

Vec3 FreeTranslation(const Model& model, const State& state, const Joint& joint) {
  Vec3 p;
  for (int k = 0; k < 3; ++k) p[k] = state.q[model.coordinates()[static_cast<std::size_t>(joint.coordinates[k])].q_index];
  return p;
}

// The spatial transform: rotations in order (each about its axis as rotated by the ones
// before), then translations along the parent joint frame's axes (Simbody FunctionBased).
// With `axes`, also what the motion subspace needs (JointColumns).
Pose SpatialTransform(const Model& model, const State& state, const Joint& joint, TransformAxes* axes) {
  Pose X;
  for (int i = 0; i < 6; ++i) {
    const TransformAxis& t = joint.transform[static_cast<std::size_t>(i)];
    if (axes && i < 3) axes->R_jointP_before[static_cast<std::size_t>(i)] = X.R;
    const double s = AxisValue(model, state, t, axes ? axes->dfdq[static_cast<std::size_t>(i)].data() : nullptr);
    if (s == 0.0) continue;
    if (i < 3) RotateAbout(X.R, t.axis, s);
    else X.p += s * t.axis;
  }
  return X;
}

// Motion subspace of one joint: for each of its tangent columns, the angular velocity and
// the linear velocity of the child frame's origin, expressed in the frame whose rotation
// is R_out_jointP (world for solvers, the parent joint frame for FitJointTransform).
// Spatial-transform joints read `axes` from SpatialTransform at the same posture.
void JointColumns(const Joint& joint, const TransformAxes& axes, const Mat3& R_out_jointP, const Mat3& R_out_jointC,
                  Vec3* w, Vec3* v) {
  switch (joint.type) {
    case JointType::kBall:
      for (int k = 0; k < 3; ++k) {
        w[k] = R_out_jointC.col(k);  // R ← R exp(δ): ω = R_out_jointC δ, about the joint centre
        v[k].setZero();
      }
      return;
    case JointType::kFree:
      for (int k = 0; k < 3; ++k) {
        w[k].setZero();
        v[k] = R_out_jointP.col(k);
        w[3 + k] = R_out_jointC.col(k);
        v[3 + k].setZero();
      }
      return;
    default: break;
  }
  const std::size_t nv = joint.velocity_coordinates.size();
  for (std::size_t k = 0; k < nv; ++k) w[k].setZero(), v[k].setZero();
  for (int i = 0; i < 6; ++i) {
    const TransformAxis& t = joint.transform[static_cast<std::size_t>(i)];
    if (t.coordinates.empty()) continue;
    const auto ai = static_cast<std::size_t>(i);
    const Vec3 dir = i < 3 ? Vec3(R_out_jointP * (axes.R_jointP_before[ai] * t.axis)) : Vec3(R_out_jointP * t.axis);
    for (std::size_t a = 0; a < t.coordinates.size(); ++a) {
      for (std::size_t k = 0; k < nv; ++k) {
        if (joint.velocity_coordinates[k] != t.coordinates[a]) continue;
        (i < 3 ? w[k] : v[k]) += axes.dfdq[ai][a] * dir;
      }
    }
  }
}

void IntegrateJoint(const Model& model, const Joint& joint, int j, const double* dq, State& state) {
  switch (joint.type) {
    case JointType::kBall: {
      Mat3& R = JointRotation(state, j);
      R = R * ExpSO3(Vec3(dq[0], dq[1], dq[2]));
      return;
    }
    case JointType::kFree: {
      for (int k = 0; k < 3; ++k) state.q[model.coordinates()[static_cast<std::size_t>(joint.coordinates[k])].q_index] += dq[k];
      Mat3& R = JointRotation(state, j);
      R = R * ExpSO3(Vec3(dq[3], dq[4], dq[5]));
      return;
    }
    default:
      for (std::size_t k = 0; k < joint.velocity_coordinates.size(); ++k) {
        state.q[model.coordinates()[static_cast<std::size_t>(joint.velocity_coordinates[k])].q_index] += dq[k];
      }
  }
}

void DifferenceJoint(const Model& model, const Joint& joint, int j, const State& from, const State& to, double* dq) {
  auto rot = [&](double* out) {
    const Vec3 e = LogSO3(JointRotation(from, j).transpose() * JointRotation(to, j));
    for (int k = 0; k < 3; ++k) out[k] = e[k];
  };
  switch (joint.type) {
    case JointType::kBall: rot(dq); return;
    case JointType::kFree: {
      for (int k = 0; k < 3; ++k) {
        const int qi = model.coordinates()[static_cast<std::size_t>(joint.coordinates[k])].q_index;
        dq[k] = to.q[qi] - from.q[qi];
      }
      rot(dq + 3);
      return;
    }
    default:
      for (std::size_t k = 0; k < joint.velocity_coordinates.size(); ++k) {
        const int qi = model.coordinates()[static_cast<std::size_t>(joint.velocity_coordinates[k])].q_index;
        dq[k] = to.q[qi] - from.q[qi];
      }
  }
}

template <typename F>
void ForEachJoint(const Model& model, F&& f) {
  f(model.root_joint(), kRootJoint);
  for (std::size_t j = 0; j < model.joints().size(); ++j) f(model.joints()[j], static_cast<int>(j));
}

}  // namespace

State State::Reference(const Model& model) {
  State s;
  s.q.resize(model.num_q());
  for (const Coordinate& c : model.coordinates()) {
    if (c.q_index >= 0) s.q[c.q_index] = c.default_value;
  }
  s.R_jointP_jointC.assign(model.joints().size(), Mat3::Identity());
  // Ball angles' defaults (OpenSim files give them) become the rotation.
  ForEachJoint(model, [&](const Joint& joint, int j) {
    if (!joint.has_rotation_matrix) return;
    Vec3 a = Vec3::Zero();
    const int first = joint.type == JointType::kFree ? 3 : 0;
    for (int k = 0; k < 3; ++k) a[k] = model.coordinates()[static_cast<std::size_t>(joint.coordinates[first + k])].default_value;
    JointRotation(s, j) = MatrixFromBryant123(a);
  });
  EnforceCouplers(model, s);
  return s;
}

void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& dq, State& state) {
  ForEachJoint(model, [&](const Joint& joint, int j) { IntegrateJoint(model, joint, j, dq.data() + joint.velocity_offset, state); });
  EnforceCouplers(model, state);
}

void Difference(const Model& model, const State& from, const State& to, Eigen::Ref<Eigen::VectorXd> dq) {
  ForEachJoint(model, [&](const Joint& joint, int j) { DifferenceJoint(model, joint, j, from, to, dq.data() + joint.velocity_offset); });
}

void EnforceCouplers(const Model& model, State& state) {
  for (const Coupler& k : model.couplers()) {
    std::array<double, kMaxAxisArguments> x{};
    const std::size_t n = k.independent.size();
    for (std::size_t i = 0; i < n; ++i) x[i] = state.q[model.coordinates()[static_cast<std::size_t>(k.independent[i])].q_index];
    state.q[model.coordinates()[static_cast<std::size_t>(k.dependent)].q_index] =
        k.function.Evaluate(x.data(), nullptr);
  }
}

Vec3 JointAngles(const State& state, int joint) { return Bryant123FromMatrix(JointRotation(state, joint)); }

double CoordinateValue(const Model& model, const State& state, int c) {
  const Coordinate& coord = model.coordinates()[static_cast<std::size_t>(c)];
  if (!coord.derived) return state.q[coord.q_index];
  const int axis = model.joint(coord.joint).type == JointType::kFree ? coord.index_in_joint - 3 : coord.index_in_joint;
  return JointAngles(state, coord.joint)[axis];
}

std::vector<std::string> CoordinateLabels(const Model& model) {
  std::vector<std::string> labels;
  for (const Coordinate& c : model.coordinates()) labels.push_back(c.name);
  return labels;
}

Eigen::VectorXd CoordinateRow(const Model& model, const State& state) {
  const auto n = static_cast<Eigen::Index>(model.coordinates().size());
  Eigen::VectorXd row(n);
  // Derived angles come in threes per joint: convert each rotation once.
  for (Eigen::Index c = 0; c < n;) {
    const Coordinate& coord = model.coordinates()[static_cast<std::size_t>(c)];
    if (!coord.derived) {
      row[c++] = state.q[coord.q_index];
      continue;
    }
    const Vec3 a = JointAngles(state, coord.joint);
    for (int k = 0; k < 3; ++k) row[c++] = a[k];
  }
  return row;
}

State StateFromCoordinateRow(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& row) {
  State s = State::Reference(model);
  const auto n = static_cast<Eigen::Index>(model.coordinates().size());
  for (Eigen::Index c = 0; c < n;) {
    const Coordinate& coord = model.coordinates()[static_cast<std::size_t>(c)];
    if (!coord.derived) {
      s.q[coord.q_index] = row[c++];
      continue;
    }
    JointRotation(s, coord.joint) = MatrixFromBryant123(row.segment<3>(c));
    c += 3;
  }
  EnforceCouplers(model, s);
  return s;
}

namespace {

Pose JointTransform(const Model& model, const State& state, int j, TransformAxes* axes) {
  const Joint& joint = model.joint(j);
  switch (joint.type) {
    case JointType::kBall: return {JointRotation(state, j), Vec3::Zero()};
    case JointType::kFree: return {JointRotation(state, j), FreeTranslation(model, state, joint)};
    default: return SpatialTransform(model, state, joint, axes);
  }
}

}  // namespace

Pose JointTransform(const Model& model, const State& state, int j) { return JointTransform(model, state, j, nullptr); }

Pose RootPose(const Model& model, const State& state) {
  const Joint& r = model.root_joint();
  return r.X_parent_jointP * JointTransform(model, state, kRootJoint) * r.X_jointC_child;
}

void SetRootPose(const Model& model, const Pose& X_world_root, State& state) {
  const Joint& r = model.root_joint();
  FitJointTransform(model, kRootJoint, r.X_parent_jointP.Inverse() * X_world_root * r.X_child_jointC, state);
}

void FitJointTransform(const Model& model, int j, const Pose& X_jointP_jointC, State& state) {
  const Joint& joint = model.joint(j);
  auto locked = [&](int c) { return model.coordinates()[static_cast<std::size_t>(c)].locked; };
  if (joint.type == JointType::kBall || joint.type == JointType::kFree) {
    JointRotation(state, j) = X_jointP_jointC.R;
    if (joint.type == JointType::kFree) {
      for (int k = 0; k < 3; ++k) {
        const int c = joint.coordinates[k];
        if (!locked(c)) state.q[model.coordinates()[static_cast<std::size_t>(c)].q_index] = X_jointP_jointC.p[k];
      }
    }
    return;
  }
  const int nv = static_cast<int>(joint.velocity_coordinates.size());
  if (nv == 0) return;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  std::array<Vec3, 6> w, v;
  TransformAxes axes;
  for (int it = 0; it < 30; ++it) {
    const Pose X = SpatialTransform(model, state, joint, &axes);
    Vec6 r;
    r.head<3>() = LogSO3(X_jointP_jointC.R.transpose() * X.R);
    r.tail<3>() = X.p - X_jointP_jointC.p;
    JointColumns(joint, axes, Mat3::Identity(), X.R, w.data(), v.data());
    // d log(R_targetᵀ R) ≈ Jr⁻¹ Rᵀ ω (ω in the parent joint frame); translations in that frame.
    const Mat3 M = RightJacobianInverseSO3(r.head<3>()) * X.R.transpose();
    Mat6 H = Mat6::Zero();
    Vec6 g = Vec6::Zero();
    std::array<Vec6, 6> cols;
    for (int k = 0; k < nv; ++k) {
      cols[k].head<3>() = locked(joint.velocity_coordinates[k]) ? Vec3::Zero() : Vec3(M * w[k]);
      cols[k].tail<3>() = locked(joint.velocity_coordinates[k]) ? Vec3::Zero() : v[k];
    }
    for (int a = 0; a < nv; ++a) {
      g[a] = cols[a].dot(r);
      for (int b = 0; b < nv; ++b) H(a, b) = cols[a].dot(cols[b]);
      H(a, a) += 1e-9 + 1e-6 * H(a, a);
    }
    // nv ≤ 6 entries: a fixed-capacity dynamic vector (no heap), sized to the joint.
    using Step = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
    const Step step = -H.topLeftCorner(nv, nv).ldlt().solve(g.head(nv));
    if (!step.allFinite()) return;
    Vec6 dq = Vec6::Zero();
    dq.head(nv) = step;
    IntegrateJoint(model, joint, j, dq.data(), state);
    if (step.cwiseAbs().maxCoeff() < 1e-12) break;
  }
}

KinematicsData::KinematicsData(const Model& model)
    : X_world_segment(model.segments().size()),
      X_world_jointC(model.joints().size()),
      col_w(static_cast<std::size_t>(model.num_dof())),
      col_v(static_cast<std::size_t>(model.num_dof())),
      col_joint(static_cast<std::size_t>(model.num_dof())),
      axes(model.joints().size() + 1) {
  ForEachJoint(model, [&](const Joint& joint, int j) {
    for (int k = 0; k < joint.num_velocities; ++k) col_joint[static_cast<std::size_t>(joint.velocity_offset + k)] = j;
  });
}

void CalcForwardKinematics(const Model& model, const State& state, KinematicsData& data) {
  const Joint& root = model.root_joint();
  data.X_world_rootJointC = root.X_parent_jointP * JointTransform(model, state, kRootJoint, &data.axes[0]);
  data.X_world_segment[0] = ComposeFixed(data.X_world_rootJointC, root.X_jointC_child);
  // Segments are stored parents first and joint j's child is segment j+1.
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    const Pose X_world_jointP = ComposeFixed(data.X_world_segment[joint.parent], joint.X_parent_jointP);
    const Pose X_world_jointC = X_world_jointP * JointTransform(model, state, static_cast<int>(j), &data.axes[j + 1]);
    data.X_world_jointC[j] = X_world_jointC;
    data.X_world_segment[joint.child] = ComposeFixed(X_world_jointC, joint.X_jointC_child);
  }
}

void CalcMotionSubspace(const Model& model, const State& /*state*/, KinematicsData& data) {
  ForEachJoint(model, [&](const Joint& joint, int j) {
    Mat3 R_world_jointP = joint.X_parent_jointP.R;
    if (j != kRootJoint) {
      const Mat3& R_world_parent = data.X_world_segment[joint.parent].R;
      R_world_jointP = IsIdentity(R_world_jointP) ? R_world_parent : Mat3(R_world_parent * R_world_jointP);
    }
    const auto o = static_cast<std::size_t>(joint.velocity_offset);
    const TransformAxes& axes = data.axes[j == kRootJoint ? 0 : static_cast<std::size_t>(j) + 1];
    JointColumns(joint, axes, R_world_jointP, JointFrame(data, j).R, &data.col_w[o], &data.col_v[o]);
  });
}

void CalcSegmentJacobians(const Model& model, const KinematicsData& data, int segment, const Vec3& p_world,
                          Eigen::Ref<Jacobian3> J_v, Eigen::Ref<Jacobian3> J_w) {
  const bool want_v = J_v.cols() > 0, want_w = J_w.cols() > 0;
  if (want_v) J_v.setZero();
  if (want_w) J_w.setZero();
  auto columns = [&](const Joint& joint, int j) {
    const Vec3 r = p_world - JointFrame(data, j).p;
    for (int k = 0; k < joint.num_velocities; ++k) {
      const auto c = static_cast<std::size_t>(joint.velocity_offset + k);
      if (want_v) J_v.col(static_cast<Eigen::Index>(c)) = data.col_v[c] + data.col_w[c].cross(r);
      if (want_w) J_w.col(static_cast<Eigen::Index>(c)) = data.col_w[c];
    }
  };
  columns(model.root_joint(), kRootJoint);
  for (int j : model.JointPath(segment)) columns(model.joints()[static_cast<std::size_t>(j)], j);
}

}  // namespace kinefit
