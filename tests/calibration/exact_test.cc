// Calibration on exact virtual data of a subject unlike the generic model: every
// parameter must come out as the truth to rounding (1e-6 m, 1e-6°).
#include <gtest/gtest.h>

#include "calib_test_util.h"

namespace kinefit::test {
namespace {

constexpr double kExact_m = 1e-6;
constexpr double kExact_deg = 1e-6;

void ExpectExact(const std::string& sensors, bool refine) {
  const Model truth = Subject(sensors);
  const VirtualSession v = Record(truth, ThreeExercises(), {});
  CalibrationOptions o;
  o.refine = refine;
  o.exercise_names = v.names;
  const CalibrationResult r = Calibrate(Generic(sensors), v.exercises, o);
  SCOPED_TRACE(FormatCalibrationTable(r));
  for (std::size_t j = 0; j < r.joints.size(); ++j) {
    EXPECT_EQ(r.joints[j].verdict, JointVerdict::kOk) << r.joints[j].name;
    EXPECT_LT((r.joints[j].c_world_reference - v.centres_reference[j]).norm(), kExact_m) << r.joints[j].name;
    EXPECT_LT(r.joints[j].delta_max_m, kExact_m) << r.joints[j].name;
    EXPECT_GT(r.joints[j].frames_used, 50) << r.joints[j].name;
  }
  const ModelErrors e = Compare(r.model, truth);
  EXPECT_LT(e.joint_position_m, kExact_m);
  EXPECT_LT(e.joint_rotation_deg, kExact_deg);
  EXPECT_LT(e.length_m, kExact_m);
  EXPECT_LT(e.sensor_position_m, kExact_m);
  EXPECT_LT(e.sensor_rotation_deg, kExact_deg);
  EXPECT_NEAR(r.model.segments()[r.model.FindSegment("LThigh")].length_m, 0.45, kExact_m);
}

TEST(CalibrateExact, CombinedSensorsGiveTheTruth) { ExpectExact("v2-combined", false); }
TEST(CalibrateExact, CombinedSensorsWithRefinementGiveTheTruth) { ExpectExact("v2-combined", true); }
TEST(CalibrateExact, MarkerClustersGiveTheTruth) { ExpectExact("v3-clusters", false); }
TEST(CalibrateExact, MarkerClustersWithRefinementGiveTheTruth) { ExpectExact("v3-clusters", true); }

TEST(CalibrateExact, InitialPostureIsTheTruthsFirstFrame) {
  const Model truth = Subject("v2-combined");
  const VirtualSession v = Record(truth, ThreeExercises(), {});
  const CalibrationResult r = Calibrate(Generic("v2-combined"), v.exercises);
  // Frame 0 of every exercise is the reference posture at the standing height (6.8).
  for (const ExerciseSummary& e : r.exercises) {
    KinematicsData a(r.model), b(truth);
    CalcForwardKinematics(r.model, e.initial_state, a);
    CalcForwardKinematics(truth, State::Reference(truth), b);
    for (std::size_t j = 0; j < truth.joints().size(); ++j) {
      EXPECT_LT(AngleDeg(e.initial_state.R_jointP_jointC[j], Mat3::Identity()), kExact_deg) << e.name;
    }
    EXPECT_NEAR(RootPose(r.model, e.initial_state).p.z(), 0.4097 + 0.3430 + 0.08, kExact_m);
  }
}

}  // namespace
}  // namespace kinefit::test
