// Derivatives of world quantities with respect to the tangent vector dq of Integrate():
// one column per tangent entry (the root joint's first, then each joint's), from the motion
// subspace (KinematicsData::col_w/col_v).
#pragma once

#include <Eigen/Core>

#include "kinefit/kinematics/forward_kinematics.h"

namespace kinefit {

// Row-major 3×n blocks so that a solver can write rows of its Jacobian in place.
using Jacobian3 = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// J_v (3×num_dof): d p_world / d dq for a point fixed on `segment` at world position
// `p_world`. J_w (3×num_dof): the segment's world angular velocity per unit dq. Either
// may be empty. Columns that do not move the segment are zero. Needs CalcMotionSubspace.
// No allocation when the outputs are preallocated with num_dof columns.
void CalcSegmentJacobians(const Model& model, const KinematicsData& data, int segment, const Vec3& p_world,
                          Eigen::Ref<Jacobian3> J_v, Eigen::Ref<Jacobian3> J_w);

}  // namespace kinefit
