// A knee moved about one axis only (thesis 6.3, 9.5): the axis is returned and the centre
// placed on it nearest the hip–ankle line.
#include <gtest/gtest.h>

#include "calib_test_util.h"

namespace kinefit::test {
namespace {

constexpr double kAxis_deg = 1.0;

// Hips and ankles from their exercises, knees from pure flexion.
VirtualSession HingeSession(const Model& truth, const SynthOptions& so) {
  VirtualSession v = Record(truth, std::vector<std::string>{"calib-hips", "calib-ankles"}, so);
  SynthOptions knees = so;
  knees.seed = so.seed + 101;
  v.exercises.push_back(Synthesize(truth, HingeKnees(truth), knees).measurements);
  v.names.push_back("knee flexion only");
  return v;
}

// Distance of the centre from the hip–ankle rule: the centre's offset along the axis from
// the point of the hip–ankle line nearest it.
double OffHipAnkleRule(const CalibrationResult& r, const std::string& side) {
  const auto centre = [&](const std::string& j) {
    for (const JointCalibration& c : r.joints) {
      if (c.name == side + j) return c.c_world_reference;
    }
    return Vec3(Vec3::Constant(NAN));
  };
  const JointCalibration* knee = nullptr;
  for (const JointCalibration& c : r.joints) {
    if (c.name == side + "Knee") knee = &c;
  }
  const Vec3 hip = centre("Hip"), ankle = centre("Ankle");
  const Vec3 u = (ankle - hip).normalized();
  const Vec3 d = knee->c_world_reference - hip;
  return std::abs(knee->axis->direction_world.dot(d - u.dot(d) * u));
}

void ExpectHinge(const CalibrationResult& r, const VirtualSession& v, double centre_bound_m, double rule_bound_m) {
  for (const std::string side : {"L", "R"}) {
    const int j = r.model.FindJoint(side + "Knee");
    const JointCalibration& knee = r.joints[j];
    EXPECT_EQ(knee.verdict, JointVerdict::kHingeAxisUsed) << knee.name;
    ASSERT_TRUE(knee.axis.has_value()) << knee.name;
    // The true flexion axis is the thigh's 1-axis, lateral in the reference posture.
    EXPECT_LT(std::acos(std::min(1.0, knee.axis->direction_world.dot(Vec3::UnitX()))) * kDegPerRad, kAxis_deg) << knee.name;
    EXPECT_NEAR(knee.axis->direction_world.norm(), 1.0, 1e-12);
    EXPECT_LT((knee.axis->point_world - knee.c_world_reference).norm(), 1e-12);
    EXPECT_LT(OffHipAnkleRule(r, side), rule_bound_m) << knee.name;
    EXPECT_LT((knee.c_world_reference - v.centres_reference[j]).norm(), centre_bound_m) << knee.name;
    EXPECT_NE(knee.message.find("nearest the line " + side + "Hip–" + side + "Ankle"), std::string::npos) << knee.message;
  }
  bool warned = false;
  for (const std::string& w : r.warnings) warned = warned || w.find("second axis") != std::string::npos;
  EXPECT_TRUE(warned) << "a warning should ask for rotation about a second axis";
}

TEST(Hinge, ExactDataPutTheKneeOnItsAxisAndTheHipAnkleLine) {
  const Model truth = Subject("v2-combined");
  const VirtualSession v = HingeSession(truth, {});
  CalibrationOptions o;
  o.exercise_names = v.names;
  const CalibrationResult r = Calibrate(Generic("v2-combined"), v.exercises, o);
  SCOPED_TRACE(FormatCalibrationTable(r));
  // The true knee lies on the hip–ankle line in the reference posture: the rule is exact.
  ExpectHinge(r, v, 1e-6, 1e-9);
}

TEST(Hinge, NoisyDataStillGiveTheAxisWithinADegree) {
  const Model truth = Subject("v2-combined");
  SynthOptions so;
  so.noise_position_m = 1e-3;
  so.noise_orientation_rad = 0.5 * kRadPerDeg;
  so.seed = 5;
  const VirtualSession v = HingeSession(truth, so);
  CalibrationOptions o;
  o.exercise_names = v.names;
  for (const bool refine : {false, true}) {
    o.refine = refine;
    const CalibrationResult r = Calibrate(Generic("v2-combined"), v.exercises, o);
    SCOPED_TRACE(FormatCalibrationTable(r));
    // The refinement holds the rule to its constraint's σ (0.1 mm).
    ExpectHinge(r, v, 5e-3, refine ? 1e-4 : 1e-9);
  }
}

}  // namespace
}  // namespace kinefit::test
