// Fixed-size linear algebra types used everywhere in kinefit.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace kinefit {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

}  // namespace kinefit
