// Anatomical (ISB) frames of the calibrated model from landmarks (steps.h, step 12).
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/calibration/steps.h"
#include "kinefit/kinematics/clinical_angles.h"

namespace kinefit::test {
namespace {

SensorSpec Marker(const std::string& name, const std::string& segment, const Vec3& p) {
  SensorSpec s;
  s.name = name;
  s.kind = "position";
  s.segment = segment;
  s.X_segment_sensor.p = p;
  return s;
}

Mat3 FrameOf(const std::vector<std::pair<int, Mat3>>& frames, int segment) {
  for (const auto& [g, R] : frames) {
    if (g == segment) return R;
  }
  ADD_FAILURE() << "no frame for segment " << segment;
  return Mat3::Zero();
}

TEST(AnatomicalFrames, FromLandmarksInTheSegmentFrames) {
  const Model base = WithLandmarks(LoadModel("lower-limb", "v1-markers"));
  // The left knee's epicondyle axis turned in the horizontal plane: lateral 10 mm forward,
  // medial 10 mm back; pelvic landmarks with the ASIS 30 mm below the sacrum.
  std::vector<SensorSpec> sensors = ToSpec(base).sensors;
  for (SensorSpec& s : sensors) {
    if (s.name == "LKneeLat") s.X_segment_sensor.p.y() += 0.01;
    if (s.name == "LKneeMed") s.X_segment_sensor.p.y() -= 0.01;
  }
  sensors.push_back(Marker("RASIS", "Pelvis", {0.12, 0.05, 0.05}));
  sensors.push_back(Marker("LASIS", "Pelvis", {-0.12, 0.05, 0.05}));
  sensors.push_back(Marker("SACR", "Pelvis", {0.0, -0.10, 0.08}));
  const Model m = WithSensors(base, sensors);
  CalibrationOptions o;
  o.landmark_centres = KneeAndAnkleLandmarks();
  for (const char* hip : {"LHip", "RHip"}) o.regression_centres.push_back({hip, HipRegression::kHarrington2007, "LASIS", "RASIS", {"SACR"}});
  std::vector<std::string> what;
  const auto frames = calib::AnatomicalFramesFromLandmarks(m, o, &what);
  ASSERT_EQ(frames.size(), 5u) << "pelvis, both thighs, both shanks; the feet have no landmarks";
  EXPECT_EQ(what[0], "Pelvis: LASIS, RASIS, SACR");
  // Landmarks along the segment's 1-axis: the built-in axes exactly.
  for (const char* s : {"RThigh", "LLowerLeg", "RLowerLeg"}) {
    EXPECT_LT((FrameOf(frames, m.FindSegment(s)) - DefaultAnatomicalRotation()).norm(), 1e-12) << s;
  }
  // The left femur: Y from the knee to the hip (up), Z along medial − lateral (to the
  // right on the left side), X = Y × Z.
  const Vec3 z = Vec3(0.09, -0.02, 0.0).normalized();
  const Mat3 L = FrameOf(frames, m.FindSegment("LThigh"));
  EXPECT_LT((L.col(1) - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_LT((L.col(2) - z).norm(), 1e-12);
  EXPECT_LT((L.col(0) - Vec3::UnitZ().cross(z)).norm(), 1e-12);
  EXPECT_GT(L.col(0).y(), 0.95) << "anterior (turned by atan(20/90) = 12.5°)";
  // The pelvis: Z to the right ASIS, X from the sacrum to the ASIS midpoint (forward and
  // down here), Y = Z × X.
  const Mat3 P = FrameOf(frames, 0);
  const Vec3 x = Vec3(0.0, 0.15, -0.03).normalized();
  EXPECT_LT((P.col(2) - Vec3::UnitX()).norm(), 1e-12);
  EXPECT_LT((P.col(0) - x).norm(), 1e-12);
  EXPECT_LT((P.col(1) - Vec3::UnitX().cross(x)).norm(), 1e-12);
  // Without landmarks: nothing.
  what.clear();
  EXPECT_TRUE(calib::AnatomicalFramesFromLandmarks(m, CalibrationOptions{}, &what).empty());
}

}  // namespace
}  // namespace kinefit::test
