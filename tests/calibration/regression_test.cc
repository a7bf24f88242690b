// Regression hip centres (Harrington 2007, Davis 1991, Bell 1990) on pelvic landmarks.
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/calibration/steps.h"
#include "kinefit/common/error.h"

namespace kinefit::test {
namespace {

// Values worked out by hand from the published equations for PW 230 mm, PD 166 mm,
// LL 900 mm, a 7 mm marker radius (right hip; the left mirrors the 3rd coordinate).
TEST(Regression, PublishedEquationsInTheIsbPelvisFrame) {
  struct Case {
    HipRegression method;
    double leg_length_m;
    Vec3 expected_mm;
  };
  for (const Case& c : {Case{HipRegression::kHarrington2007, 0.0, {-49.74, -79.9, 83.2}},
                        Case{HipRegression::kHarrington2007, 0.9, {-49.74, -79.9, 91.18}},
                        Case{HipRegression::kBell1990, 0.0, {-43.7, -69.0, 82.8}},
                        Case{HipRegression::kDavis1991, 0.9, {-46.8172, -96.5855, 72.7147}}}) {
    const Vec3 right = calib::HipCentreInPelvisIsb(c.method, 1.0, 0.230, 0.166, c.leg_length_m, 0.007) * 1e3;
    const Vec3 left = calib::HipCentreInPelvisIsb(c.method, -1.0, 0.230, 0.166, c.leg_length_m, 0.007) * 1e3;
    EXPECT_LT((right - c.expected_mm).norm(), 1e-3) << ToString(c.method) << " " << right.transpose();
    EXPECT_LT((left - Vec3(c.expected_mm.x(), c.expected_mm.y(), -c.expected_mm.z())).norm(), 1e-3) << ToString(c.method);
  }
}

TEST(Regression, IsbPelvisFrame) {
  // ASIS 0.23 m apart along world x, the PSIS midpoint 0.16 m behind (−y).
  const Pose X = calib::PelvisFrameIsb(Vec3(-0.115, 0.0, 1.0), Vec3(0.115, 0.0, 1.0), Vec3(0.0, -0.16, 1.0));
  EXPECT_LT((X.p - Vec3(0, 0, 1.0)).norm(), 1e-15);
  EXPECT_LT((X.R.col(0) - Vec3(0, 1, 0)).norm(), 1e-15);  // anterior
  EXPECT_LT((X.R.col(1) - Vec3(0, 0, 1)).norm(), 1e-15);  // superior
  EXPECT_LT((X.R.col(2) - Vec3(1, 0, 0)).norm(), 1e-15);  // to the right
}

TEST(AnatomicalFrames, FemurAndTibiaIsb) {
  // A right leg standing upright facing +y (world x to the right): epicondyles and
  // malleoli lateral (+x) and medial (−x) of the knee and ankle centres.
  const Vec3 hip(0.08, 0.0, 0.9), knee(0.08, 0.0, 0.45), ankle(0.08, 0.0, 0.05);
  const Pose F = calib::FemurFrameIsb(hip, knee + Vec3(0.045, 0.0, 0.0), knee - Vec3(0.045, 0.0, 0.0), true);
  EXPECT_LT((F.p - hip).norm(), 1e-15);
  EXPECT_LT((F.R - Mat3((Mat3() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished())).norm(), 1e-12);  // columns: anterior, up, right
  const Pose T = calib::TibiaFrameIsb(knee, ankle + Vec3(0.035, 0.0, 0.0), ankle - Vec3(0.035, 0.0, 0.0), true);
  EXPECT_LT((T.p - ankle).norm(), 1e-15);
  EXPECT_LT((T.R - F.R).norm(), 1e-12);
  // The left leg: lateral is −x; its 3-axis still points to the subject's right.
  const Pose L = calib::FemurFrameIsb(Vec3(-0.08, 0, 0.9), Vec3(-0.125, 0, 0.45), Vec3(-0.035, 0, 0.45), false);
  EXPECT_LT((L.R - F.R).norm(), 1e-12);
  EXPECT_NEAR(L.R.determinant(), 1.0, 1e-12);
}

TEST(Regression, CentresComeFromThePelvicMarkersAndStayThroughTheRefinement) {
  const Model truth = Subject("v3-clusters");
  const VirtualSession v = Record(truth, ThreeExercises(), {});
  CalibrationOptions o;
  o.exercise_names = v.names;
  o.refine_max_frames = 200;
  // The method is chosen per joint, and the report names it per joint.
  o.regression_centres.push_back({"LHip", HipRegression::kHarrington2007, "Pelvis1", "Pelvis2", {"Pelvis3"}, 0.0, 0.007});
  o.regression_centres.push_back({"RHip", HipRegression::kBell1990, "Pelvis1", "Pelvis2", {"Pelvis3"}, 0.0, 0.007});
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, o);
  SCOPED_TRACE(FormatCalibrationTable(r));
  // By hand: the reference posture's pelvis markers (exact data) and the equations.
  const Measurements& m = v.exercises[0];
  const auto at0 = [&](const char* s) { return m.at(0, static_cast<std::size_t>(m.FindSensor(s))).p_world; };
  const Vec3 l = at0("Pelvis1"), rr = at0("Pelvis2"), psis = at0("Pelvis3");
  const Pose X = calib::PelvisFrameIsb(l, rr, psis);
  const double pw = (rr - l).norm(), pd = (X.p - psis).norm();
  for (const auto& [hip, side] : {std::pair{"LHip", -1.0}, std::pair{"RHip", 1.0}}) {
    const JointCalibration& c = r.joints[r.model.FindJoint(hip)];
    EXPECT_EQ(c.verdict, JointVerdict::kFromRegression) << c.message;
    const bool left = side < 0.0;
    EXPECT_NE(c.method.find(left ? "Harrington 2007" : "Bell 1990"), std::string::npos) << c.method;
    EXPECT_NE(FormatCalibrationTable(r).find(left ? "Harrington 2007" : "Bell 1990"), std::string::npos);
    const Vec3 expected = left ? X * Vec3(-0.24 * pd - 0.0099, -0.30 * pw - 0.0109, side * (0.33 * pw + 0.0073))
                               : X * Vec3(-0.19 * pw, -0.30 * pw, 0.36 * pw);
    EXPECT_LT((c.c_world_reference - expected).norm(), 1e-9) << hip;
    EXPECT_LT(c.refinement_shift_m, 1e-4) << hip;
  }
  EXPECT_TRUE(r.problems.empty());
}

TEST(Regression, BadSettingsAreClearErrors) {
  const Model truth = Subject("v3-clusters");
  const VirtualSession v = Record(truth, std::vector<std::string>{"calib-hips"}, {});
  const auto calibrate = [&](RegressionCentre rc) {
    CalibrationOptions o;
    o.unmoved_joint = UnmovedJointPolicy::kKeepGeneric;
    o.regression_centres = {rc};
    (void)Calibrate(Generic("v3-clusters"), v.exercises, o);
  };
  const auto expect_error = [&](RegressionCentre rc, const std::string& text) {
    try {
      calibrate(rc);
      ADD_FAILURE() << "expected an InputError with: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  expect_error({"LKnee", HipRegression::kBell1990, "Pelvis1", "Pelvis2", {"Pelvis3"}, 0.0, 0.007}, "'LKnee' is not a hip");
  expect_error({"LHip", HipRegression::kBell1990, "LASI", "Pelvis2", {"Pelvis3"}, 0.0, 0.007}, "'LASI' is not a position sensor");
  expect_error({"LHip", HipRegression::kDavis1991, "Pelvis1", "Pelvis2", {"Pelvis3"}, 0.0, 0.007}, "Davis 1991 needs the leg length");
  expect_error({"LHip", HipRegression::kBell1990, "Pelvis1", "Pelvis2", {}, 0.0, 0.007}, "one or two PSIS");
}

}  // namespace
}  // namespace kinefit::test
