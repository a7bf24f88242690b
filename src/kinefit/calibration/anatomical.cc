// Anatomical segment frames of the ISB convention (Wu et al. 2002) from landmarks
// (steps.h). Axes as ISB names them: 1 (X) anterior, 2 (Y) superior / along the bone,
// 3 (Z) to the subject's right. The model's segment frames stay method.md §2's; these
// frames ride on them (Segment::R_segment_anatomical) for the clinical angles.
#include <fmt/format.h>

#include <array>

#include "kinefit/calibration/steps.h"
#include "kinefit/common/error.h"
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

Pose FootFrame(const Vec3& heel, const Vec3& toe, const Vec3& lateral, const Vec3& medial, bool right) {
  const Vec3 e1 = (toe - heel).normalized();
  const Vec3 across = right ? Vec3(lateral - medial) : Vec3(medial - lateral);
  const Vec3 e3 = (across - across.dot(e1) * e1).normalized();
  Pose X;
  X.p = heel;
  X.R.col(0) = e1;
  X.R.col(1) = e3.cross(e1);
  X.R.col(2) = e3;
  return X;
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
  for (const FootLandmarks& fl : o.foot_landmarks) {
    const int g = m.FindSegment(fl.segment);
    if (g < 0) {
      std::vector<std::string> segments;
      for (const Segment& seg : m.segments()) segments.push_back(seg.name);
      const auto close = CloseMatches(fl.segment, segments);
      throw InputError("foot landmarks: unknown segment '" + fl.segment + "'" +
                       (close.empty() ? "; segments: " + Join(segments) : "; did you mean " + Join(close, " or ") + "?"));
    }
    std::array<Vec3, 4> p;
    const std::array<const std::string*, 4> names = {&fl.heel, &fl.toe, &fl.lateral, &fl.medial};
    for (std::size_t k = 0; k < 4; ++k) {
      const auto x = on(*names[k], g);
      if (!x) throw InputError("foot landmarks of " + fl.segment + ": '" + *names[k] + "' is not a marker on " + fl.segment);
      p[k] = *x;
    }
    // The side from the landmarks themselves: lateral lies to the right on a right foot.
    const bool right = (p[2] - p[3]).x() >= 0.0;
    out.emplace_back(g, FootFrame(p[0], p[1], p[2], p[3], right).R);
    descriptions->push_back(fmt::format("{}: {}, {}, {}, {}", fl.segment, fl.heel, fl.toe, fl.lateral, fl.medial));
  }
  return out;
}

}  // namespace kinefit::calib
