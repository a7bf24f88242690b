// The per-frame posture of a Model: its scalar coordinates and the rotation matrices of its
// ball and free joints. Everything else (segment poses, coordinate rows) is derived.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "kinefit/math/pose.h"
#include "kinefit/model/model.h"

namespace kinefit {

struct State {
  Eigen::VectorXd q;                   // scalar coordinates, by Coordinate::q_index (rad or m)
  std::vector<Mat3> R_jointP_jointC;   // per joint: the rotation of ball and free joints (identity, unused, for others)
  Mat3 R_root = Mat3::Identity();      // the root joint's rotation when it is free

  // Every coordinate at its default value (ball rotations identity) — for the built-in
  // models the upright reference posture at the world origin.
  static State Reference(const Model& model);
};

// The rotation matrix of joint j (kRootJoint allowed) when it has one.
inline Mat3& JointRotation(State& s, int j) { return j == kRootJoint ? s.R_root : s.R_jointP_jointC[static_cast<std::size_t>(j)]; }
inline const Mat3& JointRotation(const State& s, int j) {
  return j == kRootJoint ? s.R_root : s.R_jointP_jointC[static_cast<std::size_t>(j)];
}

// Moves `state` along the tangent vector `dq` (size model.num_dof()): each joint's block,
// at Joint::velocity_offset: ball R ← R·exp(δ) (child joint frame, so no Bryant angle and
// no gimbal singularity); free: translation += δ[0..2] (parent joint frame), R ← R·exp(δ[3..5]);
// others: each independent coordinate += δ[k]. Dependent (coupled) coordinates are then
// recomputed from their couplers.
void Integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& dq, State& state);

// The tangent that Integrate would need to go from `from` to `to` (to ⊖ from).
void Difference(const Model& model, const State& from, const State& to, Eigen::Ref<Eigen::VectorXd> dq);

// Sets every coupled coordinate from its coupler's function. No allocation.
void EnforceCouplers(const Model& model, State& state);

// Joint angles (Bryant 1-2-3, radians) of ball joint `j` in `state`.
Vec3 JointAngles(const State& state, int joint);

// The value of coordinate `c` (derived ball angles included).
double CoordinateValue(const Model& model, const State& state, int c);

// A State as a row of coordinates, the columns of motion and joint-angle files: every
// model coordinate in model order (the root joint's first: for the default free root
// "<root>_tx/_ty/_tz" (m) and "<root>_1/_2/_3"; a ball joint's "<joint>_1/_2/_3", its
// Bryant 1-2-3 angles). Radians and metres here; degrees in files.
std::vector<std::string> CoordinateLabels(const Model& model);
Eigen::VectorXd CoordinateRow(const Model& model, const State& state);
State StateFromCoordinateRow(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& row);

// The root segment's pose in the world, and a state whose root segment has a given pose
// (exact for a free root joint; a least-squares fit of its coordinates otherwise).
Pose RootPose(const Model& model, const State& state);
void SetRootPose(const Model& model, const Pose& X_world_root, State& state);

// The transform of joint j (kRootJoint allowed) in `state`: its child frame in its parent frame.
Pose JointTransform(const Model& model, const State& state, int j);
// Sets joint j's coordinates (or rotation) so that its transform is as close as the joint
// allows to `X_jointP_jointC`: exact for ball (rotation) and free joints, a few Gauss–Newton
// steps on the joint's own coordinates otherwise. Locked coordinates stay; no allocation.
void FitJointTransform(const Model& model, int j, const Pose& X_jointP_jointC, State& state);

}  // namespace kinefit
