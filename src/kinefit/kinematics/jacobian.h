// Derivatives of world quantities with respect to the tangent vector dq of Integrate():
// columns 0..2 root translation (world), 3..5 root rotation (root frame), then each
// joint's DOF (its child joint frame).
#pragma once

#include <Eigen/Core>

#include "kinefit/kinematics/forward_kinematics.h"

namespace kinefit {

// Row-major 3×n blocks so that a solver can write rows of its Jacobian in place.
using Jacobian3 = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// J_v (3×num_dof): d p_world / d dq for a point fixed on `segment` at world position
// `p_world`. J_w (3×num_dof): the segment's world angular velocity per unit dq. Either
// may be null. Columns of joints not on the segment's path are set to zero.
// No allocation when the outputs are preallocated with num_dof columns.
void CalcSegmentJacobians(const Model& model, const State& state, const KinematicsData& data, int segment,
                          const Vec3& p_world, Eigen::Ref<Jacobian3> J_v, Eigen::Ref<Jacobian3> J_w);

}  // namespace kinefit
