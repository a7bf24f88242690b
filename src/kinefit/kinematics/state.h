// The per-frame posture of a Model: the root's pose and one rotation per joint.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "kinefit/math/pose.h"
#include "kinefit/model/model.h"

namespace kinefit {

struct State {
  Pose X_world_root;                 // the root segment's frame in the world
  std::vector<Mat3> R_jointP_jointC;  // per joint: child joint frame seen from the parent's

  // The model's reference posture (all joint rotations identity) at the world origin.
  static State Reference(const Model& model);
};

// Moves `state` along the tangent vector `dq` (size model.num_dof()): the root position
// by dq[0..2] (world), the root rotation by R ← R·exp(dq[3..5]) and each ball joint by
// R ← R·exp(dq[offset..offset+2]) (local, child joint frame). Bryant angles never appear,
// so no gimbal singularity can stop a solver stepping this way.
void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& dq, State& state);

// Joint angles (Bryant 1-2-3, radians) of joint `j` in `state`.
Vec3 JointAngles(const State& state, int joint);

// A State as a row of generalised coordinates, the columns of motion and joint-angle
// files: "<root>_tx/_ty/_tz" (m), "<root>_1/_2/_3", then "<joint>_1/_2/_3" (Bryant
// 1-2-3 angles; radians here, degrees in files).
std::vector<std::string> CoordinateLabels(const Model& model);
Eigen::VectorXd CoordinateRow(const Model& model, const State& state);
State StateFromCoordinateRow(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& row);

}  // namespace kinefit
