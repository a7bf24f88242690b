// Rigid transforms. A Pose X_A_B is frame B seen from frame A: p_A = X_A_B * p_B =
// R_A_B p_B + p_A_B (the origin of B in A). Names follow Drake's monogram notation.
#pragma once

#include "kinefit/math/types.h"

namespace kinefit {

struct Pose {
  Mat3 R = Mat3::Identity();  // R_A_B: columns = B's axes in A
  Vec3 p = Vec3::Zero();      // p_A_B: B's origin in A

  static Pose Identity() { return {}; }
  Vec3 operator*(const Vec3& v) const { return R * v + p; }
  Pose operator*(const Pose& other) const { return {R * other.R, R * other.p + p}; }
  Pose Inverse() const { return {R.transpose(), -(R.transpose() * p)}; }
};

}  // namespace kinefit
