// Forward kinematics: segment poses, joint frames and body-sensor poses as plain functions
// of (model, state). Per-frame buffers live in KinematicsData, allocated once.
#pragma once

#include <array>
#include <vector>

#include "kinefit/kinematics/state.h"

namespace kinefit {

struct KinematicsData {
  explicit KinematicsData(const Model& model);
  std::vector<Pose> X_world_segment;  // per segment
  std::vector<Pose> X_world_jointC;   // per joint: the child's joint frame (origin = joint centre)
  Pose X_world_rootJointC;            // the root joint's child frame
  // The motion subspace, after CalcMotionSubspace: per tangent column, the world angular
  // velocity `w` and the linear velocity `v` of the moving body's point at the column's
  // joint centre (X_world_jointC of its joint) per unit of that tangent entry.
  std::vector<Vec3> col_w, col_v;
  std::vector<int> col_joint;         // per column: its joint (kRootJoint for the root's)
  // What forward kinematics computes for CalcMotionSubspace, so that no spatial-transform
  // axis is evaluated twice per posture: per joint (index j + 1; 0 = the root), each
  // axis' function derivatives per argument and the rotation before each rotation axis.
  struct TransformAxes {
    std::array<std::array<double, kMaxAxisArguments>, 6> dfdq{};
    std::array<Mat3, 3> R_jointP_before{};  // the product of the rotations before axis i
  };
  std::vector<TransformAxes> axes;
};

// Fills data.X_world_segment and the joint frames. No allocation.
void CalcForwardKinematics(const Model& model, const State& state, KinematicsData& data);

// After CalcForwardKinematics: every tangent column's twist (data.col_w, data.col_v). The
// one implementation of the motion subspace: Jacobians, solvers and the observability check
// all read it. No allocation.
void CalcMotionSubspace(const Model& model, const State& state, KinematicsData& data);

// The world frame of joint j's child joint frame (kRootJoint allowed), after forward kinematics.
inline const Pose& JointFrame(const KinematicsData& data, int j) {
  return j == kRootJoint ? data.X_world_rootJointC : data.X_world_jointC[static_cast<std::size_t>(j)];
}

// The world pose of sensor `s` (its body sensor), after CalcForwardKinematics.
inline Pose SensorPose(const Model& model, const KinematicsData& data, int s) {
  const Sensor& sensor = model.sensors()[s];
  return data.X_world_segment[sensor.segment] * sensor.X_segment_sensor;
}

// The world position of joint `j`'s centre, after CalcForwardKinematics.
inline const Vec3& JointCentre(const KinematicsData& data, int j) { return data.X_world_jointC[j].p; }

}  // namespace kinefit
