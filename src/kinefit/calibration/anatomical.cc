// Anatomical segment frames of the ISB convention (Wu et al. 2002) from landmarks
// (steps.h). Axes as ISB names them: 1 (X) anterior, 2 (Y) superior / along the bone,
// 3 (Z) to the subject's right. The model's segment frames stay method.md §2's; these
// frames ride on them (Segment::R_segment_anatomical) for the clinical angles.
#include <fmt/format.h>

#include "kinefit/calibration/steps.h"
#include "kinefit/common/text.h"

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

std::vector<std::pair<int, Mat3>> AnatomicalFramesFromLandmarks(const Model& m, const CalibrationOptions& o,
                                                                std::vector<std::string>* descriptions) {
  std::vector<std::pair<int, Mat3>> out;
  // A marker's position on `segment`, when it is there.
  const auto on = [&](const std::string& name, int segment) -> std::optional<Vec3> {
    const int s = m.FindSensor(name);
    if (s < 0 || m.sensors()[static_cast<std::size_t>(s)].segment != segment) return std::nullopt;
    return m.sensors()[static_cast<std::size_t>(s)].X_segment_sensor.p;
  };
  for (const RegressionCentre& rc : o.regression_centres) {
    if (!out.empty() && out.front().first == m.root()) break;  // both hips name the same markers
    const auto l = on(rc.left_asis, m.root()), r = on(rc.right_asis, m.root());
    Vec3 back = Vec3::Zero();
    bool all = l && r && !rc.psis.empty();
    for (const std::string& p : rc.psis) {
      const auto x = on(p, m.root());
      all = all && x;
      if (x) back += *x / static_cast<double>(rc.psis.size());
    }
    if (!all) continue;
    out.emplace_back(m.root(), PelvisFrameIsb(*l, *r, back).R);
    descriptions->push_back(fmt::format("{}: {}, {}, {}", m.segments()[0].name, rc.left_asis, rc.right_asis, Join(rc.psis)));
  }
  for (const LandmarkCentre& lc : o.landmark_centres) {
    const int j = m.FindJoint(lc.joint);
    if (j < 0 || lc.sensors.size() != 2) continue;
    const Joint& joint = m.joints()[static_cast<std::size_t>(j)];
    const int g = joint.parent;
    const auto a = on(lc.sensors[0], g), b = on(lc.sensors[1], g);
    const Segment& seg = m.segments()[static_cast<std::size_t>(g)];
    if (!a || !b || seg.parent_joint < 0) continue;
    // The landmarks' direction towards the subject's right: the segment 1-axis's side.
    const Vec3 across = (*b - *a).x() >= 0.0 ? Vec3(*b - *a) : Vec3(*a - *b);
    const Vec3 proximal = m.joints()[static_cast<std::size_t>(seg.parent_joint)].X_child_jointC.p;
    const Vec3 distal = joint.X_parent_jointP.p;
    out.emplace_back(g, FrameFromLongAxis(distal, proximal - distal, across).R);
    descriptions->push_back(fmt::format("{}: {} centre, {}, {}", seg.name, m.joints()[static_cast<std::size_t>(seg.parent_joint)].name,
                                        lc.sensors[0], lc.sensors[1]));
  }
  return out;
}

}  // namespace kinefit::calib
