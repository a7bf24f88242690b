// Anatomical (ISB) frames of the calibrated model from landmarks (steps.h, step 12).
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "test_util.h"
#include "kinefit/calibration/settings.h"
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

// The feet: X from the heel to the toe, Z to the right across the lateral and medial
// markers (their mirror image on the left foot), Y = Z × X.
TEST(AnatomicalFrames, FeetFromHeelToeAndTheMetatarsalHeads) {
  const Model base = WithLandmarks(LoadModel("lower-limb", "v1-markers"));
  std::vector<SensorSpec> sensors = ToSpec(base).sensors;
  for (const auto& [foot, side] : {std::pair{"RFoot", 1.0}, std::pair{"LFoot", -1.0}}) {
    const std::string s = foot[0] == 'R' ? "R" : "L";
    // The toe marker 10 mm below the heel's height over 200 mm: X turned 2.86° toe-down;
    // the lateral marker 10 mm further forward than the medial one (the fifth metatarsal
    // head is behind the first on a real foot; here the other way round, to see the sign).
    sensors.push_back(Marker(s + "HEE", foot, {0.0, -0.05, -0.06}));
    sensors.push_back(Marker(s + "TOE", foot, {0.0, 0.15, -0.07}));
    sensors.push_back(Marker(s + "MT5", foot, {side * 0.04, 0.13, -0.07}));
    sensors.push_back(Marker(s + "MT1", foot, {-side * 0.04, 0.12, -0.07}));
  }
  const Model m = WithSensors(base, sensors);
  CalibrationOptions o;
  o.foot_landmarks = {{"RFoot", "RHEE", "RTOE", "RMT5", "RMT1"}, {"LFoot", "LHEE", "LTOE", "LMT5", "LMT1"}};
  std::vector<std::string> what;
  const auto frames = calib::AnatomicalFramesFromLandmarks(m, o, &what);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(what[0], "RFoot: RHEE, RTOE, RMT5, RMT1");
  const Vec3 x = Vec3(0.0, 0.20, -0.01).normalized();
  for (const auto& [foot, side] : {std::pair{"RFoot", 1.0}, std::pair{"LFoot", -1.0}}) {
    const Mat3 R = FrameOf(frames, m.FindSegment(foot));
    EXPECT_LT((R.col(0) - x).norm(), 1e-12) << foot;
    // Z: lateral − medial (right foot) or medial − lateral (left), made orthogonal to X.
    const Vec3 across = side * Vec3(side * 0.08, 0.01, 0.0);
    const Vec3 z = (across - across.dot(x) * x).normalized();
    EXPECT_LT((R.col(2) - z).norm(), 1e-12) << foot;
    EXPECT_GT(R.col(2).x(), 0.99) << foot << ": to the subject's right on both feet";
    EXPECT_LT((R.col(1) - z.cross(x)).norm(), 1e-12) << foot;
    EXPECT_GT(R.col(1).z(), 0.99) << foot << ": up";
    EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0.0, 1e-12);
  }
  // Markers that are not on that foot, an unknown foot, a wrong form: errors naming them.
  o.foot_landmarks = {{"RFoot", "RHEE", "LTOE", "RMT5", "RMT1"}};
  EXPECT_TRUE(kinefit::testing::ThrowsInputError([&] { calib::AnatomicalFramesFromLandmarks(m, o, &what); }, {"'LTOE' is not a marker on RFoot"}));
  o.foot_landmarks = {{"RFot", "RHEE", "RTOE", "RMT5", "RMT1"}};
  EXPECT_TRUE(kinefit::testing::ThrowsInputError([&] { calib::AnatomicalFramesFromLandmarks(m, o, &what); }, {"unknown segment 'RFot'; did you mean RFoot"}));
  CalibrationSettings settings;
  settings.foot_landmarks = {"RFoot=RHEE,RTOE,RMT5"};
  EXPECT_TRUE(kinefit::testing::ThrowsInputError([&] { MakeCalibrationOptions(settings, {"static"}); }, {"expected SEGMENT=HEEL,TOE,LATERAL,MEDIAL"}));
  settings.foot_landmarks = {"RFoot=RHEE,RTOE,RMT5,RMT1"};
  const CalibrationOptions parsed = MakeCalibrationOptions(settings, {"static"});
  ASSERT_EQ(parsed.foot_landmarks.size(), 1u);
  EXPECT_EQ(parsed.foot_landmarks[0].medial, "RMT1");
}

}  // namespace
}  // namespace kinefit::test
