#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/kinematics/state.h"
#include "kinefit/math/so3.h"

namespace kinefit {

State State::Reference(const Model& model) {
  State s;
  s.R_jointP_jointC.assign(model.joints().size(), Mat3::Identity());
  return s;
}

void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& dq, State& state) {
  state.X_world_root.p += dq.segment<3>(0);
  state.X_world_root.R = state.X_world_root.R * ExpSO3(dq.segment<3>(3));
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    switch (joint.type) {
      case JointType::kBall:
        state.R_jointP_jointC[j] = state.R_jointP_jointC[j] * ExpSO3(dq.segment<3>(joint.velocity_offset));
        break;
    }
  }
}

Vec3 JointAngles(const State& state, int joint) { return Bryant123FromMatrix(state.R_jointP_jointC[joint]); }

std::vector<std::string> CoordinateLabels(const Model& model) {
  const std::string& root = model.segments()[model.root()].name;
  std::vector<std::string> labels{root + "_tx", root + "_ty", root + "_tz", root + "_1", root + "_2", root + "_3"};
  for (const Joint& j : model.joints()) {
    for (const char* suffix : {"_1", "_2", "_3"}) labels.push_back(j.name + suffix);
  }
  return labels;
}

Eigen::VectorXd CoordinateRow(const Model& model, const State& state) {
  Eigen::VectorXd row(6 + 3 * static_cast<Eigen::Index>(model.joints().size()));
  row.segment<3>(0) = state.X_world_root.p;
  row.segment<3>(3) = Bryant123FromMatrix(state.X_world_root.R);
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    row.segment<3>(static_cast<Eigen::Index>(6 + 3 * j)) = Bryant123FromMatrix(state.R_jointP_jointC[j]);
  }
  return row;
}

State StateFromCoordinateRow(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& row) {
  State s = State::Reference(model);
  s.X_world_root.p = row.segment<3>(0);
  s.X_world_root.R = MatrixFromBryant123(row.segment<3>(3));
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    s.R_jointP_jointC[j] = MatrixFromBryant123(row.segment<3>(static_cast<Eigen::Index>(6 + 3 * j)));
  }
  return s;
}

KinematicsData::KinematicsData(const Model& model)
    : X_world_segment(model.segments().size()), X_world_jointC(model.joints().size()) {}

void CalcForwardKinematics(const Model& model, const State& state, KinematicsData& data) {
  data.X_world_segment[0] = state.X_world_root;
  // Segments are stored parents first and joint j's child is segment j+1.
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Joint& joint = model.joints()[j];
    Pose X_world_jointC = data.X_world_segment[joint.parent] * joint.X_parent_jointP;
    X_world_jointC.R = X_world_jointC.R * state.R_jointP_jointC[j];
    data.X_world_jointC[j] = X_world_jointC;
    data.X_world_segment[joint.child] = X_world_jointC * joint.X_jointC_child;
  }
}

void CalcSegmentJacobians(const Model& model, const State& state, const KinematicsData& data, int segment,
                          const Vec3& p_world, Eigen::Ref<Jacobian3> J_v, Eigen::Ref<Jacobian3> J_w) {
  (void)state;
  const bool want_v = J_v.cols() > 0, want_w = J_w.cols() > 0;
  if (want_v) J_v.setZero();
  if (want_w) J_w.setZero();
  const Pose& X_root = data.X_world_segment[0];
  // Root translation moves every point by itself; root rotation R ← R exp(δ) turns the
  // world by ω = R δ about the root origin.
  if (want_v) J_v.block<3, 3>(0, 0).setIdentity();
  const Mat3& R0 = X_root.R;
  const Vec3 r0 = p_world - X_root.p;
  for (int k = 0; k < 3; ++k) {
    const Vec3 w = R0.col(k);
    if (want_v) J_v.col(3 + k) = w.cross(r0);
    if (want_w) J_w.col(3 + k) = w;
  }
  for (int j : model.JointPath(segment)) {
    const Joint& joint = model.joints()[j];
    const Pose& X_jc = data.X_world_jointC[j];
    const Vec3 r = p_world - X_jc.p;
    switch (joint.type) {
      case JointType::kBall:
        for (int k = 0; k < 3; ++k) {
          const Vec3 w = X_jc.R.col(k);  // R ← R exp(δ) in the child joint frame: ω = R_world_jointC δ
          if (want_v) J_v.col(joint.velocity_offset + k) = w.cross(r);
          if (want_w) J_w.col(joint.velocity_offset + k) = w;
        }
        break;
    }
  }
}

}  // namespace kinefit
