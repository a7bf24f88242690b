// Anatomical segment frames of the ISB convention (Wu et al. 2002) from landmarks
// (steps.h). Axes as ISB names them: 1 (X) anterior, 2 (Y) superior / along the bone,
// 3 (Z) to the subject's right. Not yet used for the model's segment frames (method.md
// §2 still defines those); the conventions issue will.
#include "kinefit/calibration/steps.h"

namespace kinefit::calib {

namespace {

// Origin `origin`, 2-axis along `y`, 3-axis in the plane of `y` and `z_hint` (towards
// z_hint), 1 = 2 × 3.
Pose FrameFromLongAxis(const Vec3& origin, const Vec3& y, const Vec3& z_hint) {
  const Vec3 e2 = y.normalized();
  const Vec3 e3 = (z_hint - z_hint.dot(e2) * e2).normalized();
  Pose X;
  X.p = origin;
  X.R.col(0) = e2.cross(e3);
  X.R.col(1) = e2;
  X.R.col(2) = e3;
  return X;
}

}  // namespace

Pose FemurFrameIsb(const Vec3& hip_centre, const Vec3& lateral_epicondyle, const Vec3& medial_epicondyle, bool right) {
  const Vec3 knee = 0.5 * (lateral_epicondyle + medial_epicondyle);
  const Vec3 to_right = right ? Vec3(lateral_epicondyle - medial_epicondyle) : Vec3(medial_epicondyle - lateral_epicondyle);
  return FrameFromLongAxis(hip_centre, hip_centre - knee, to_right);
}

Pose TibiaFrameIsb(const Vec3& knee_centre, const Vec3& lateral_malleolus, const Vec3& medial_malleolus, bool right) {
  const Vec3 im = 0.5 * (lateral_malleolus + medial_malleolus);
  const Vec3 to_right = right ? Vec3(lateral_malleolus - medial_malleolus) : Vec3(medial_malleolus - lateral_malleolus);
  return FrameFromLongAxis(im, knee_centre - im, to_right);
}

}  // namespace kinefit::calib
