// Forward kinematics: segment poses, joint centres and body-sensor poses as plain
// functions of (model, state). Per-frame buffers live in KinematicsData, allocated once.
#pragma once

#include <vector>

#include "kinefit/kinematics/state.h"

namespace kinefit {

struct KinematicsData {
  explicit KinematicsData(const Model& model);
  std::vector<Pose> X_world_segment;  // per segment
  std::vector<Pose> X_world_jointC;   // per joint: the child's joint frame (origin = joint centre)
};

// Fills data.X_world_segment and data.X_world_jointC. No allocation.
void CalcForwardKinematics(const Model& model, const State& state, KinematicsData& data);

// The world pose of sensor `s` (its body sensor), after CalcForwardKinematics.
inline Pose SensorPose(const Model& model, const KinematicsData& data, int s) {
  const Sensor& sensor = model.sensors()[s];
  return data.X_world_segment[sensor.segment] * sensor.X_segment_sensor;
}

// The world position of joint `j`'s centre, after CalcForwardKinematics.
inline const Vec3& JointCentre(const KinematicsData& data, int j) { return data.X_world_jointC[j].p; }

}  // namespace kinefit
