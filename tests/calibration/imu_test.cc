// Orientation sensors: they cannot locate a centre (thesis 6.3), so their placement comes
// from the reference posture (as OpenSense's IMU placer does) with the heading taken from
// the base sensor; and a subject turned in the world is calibrated the same.
#include <gtest/gtest.h>

#include "calib_test_util.h"

namespace kinefit::test {
namespace {

constexpr double kExact_deg = 1e-6;

TEST(Imu, OrientationSensorsArePlacedFromTheReferencePosture) {
  // The truth: the generic geometry (orientation data cannot tell another), IMUs turned
  // by up to 12° on their segments — all but the pelvis sensor, whose generic placement
  // gives the heading (the next test turns it too).
  Model truth = Subject("v2-orientation");
  std::vector<SensorSpec> sensors = ToSpec(truth).sensors;
  sensors[0].X_segment_sensor = Generic("v2-orientation").sensors()[0].X_segment_sensor;
  truth = WithSensors(Generic("v2-orientation"), sensors);
  const VirtualSession v = Record(truth, ThreeExercises(), {});
  CalibrationOptions o;
  o.exercise_names = v.names;
  const CalibrationResult r = Calibrate(Generic("v2-orientation"), v.exercises, o);
  SCOPED_TRACE(FormatCalibrationTable(r));
  EXPECT_LT(Compare(r.model, truth).sensor_rotation_deg, kExact_deg);
  for (const JointCalibration& c : r.joints) {
    EXPECT_EQ(c.verdict, JointVerdict::kNotLocated) << c.name;
    EXPECT_NE(c.message.find("has only orientation sensors"), std::string::npos) << c.message;
    EXPECT_NE(c.message.find("a combined sensor, >= 3 markers not on one line, or a marker beside an orientation sensor"),
              std::string::npos)
        << c.message;
  }
  EXPECT_NE(r.joints[r.model.FindJoint("LKnee")].message.find("LThigh has only orientation sensors (LThigh)"), std::string::npos)
      << r.joints[r.model.FindJoint("LKnee")].message;
  EXPECT_FALSE(r.refinement.ran);
  // Frame 0 is the reference posture: every joint rotation identity.
  for (const Mat3& R : r.exercises[0].initial_state.R_jointP_jointC) EXPECT_LT(AngleDeg(R, Mat3::Identity()), kExact_deg);
}

TEST(Imu, HeadingComesFromTheBaseSensor) {
  Model truth = Subject("v2-orientation");
  truth = WithSensors(Generic("v2-orientation"), ToSpec(truth).sensors);
  const VirtualSession v = Record(truth, ThreeExercises(), {});
  std::vector<Measurements> turned;
  for (const Measurements& m : v.exercises) turned.push_back(TurnWorld(m, 40.0 * kRadPerDeg, Vec3(1.0, -2.0, 0.0)));
  const CalibrationResult r = Calibrate(Generic("v2-orientation"), turned);
  // The pelvis sensor is turned on its segment in the truth, so the heading taken with
  // its generic placement is off by its yaw; the IMUs' placements inherit that yaw, and
  // only that: relative to the pelvis sensor every placement is exact.
  const int pelvis = truth.FindSensor("Pelvis");
  for (std::size_t s = 0; s < truth.sensors().size(); ++s) {
    const Mat3 cal = r.model.sensors()[pelvis].X_segment_sensor.R.transpose() * r.model.sensors()[s].X_segment_sensor.R;
    const Mat3 tru = truth.sensors()[pelvis].X_segment_sensor.R.transpose() * truth.sensors()[s].X_segment_sensor.R;
    EXPECT_LT(AngleDeg(cal, tru), kExact_deg) << truth.sensors()[s].name;
  }
  // The placements are upright: only a turn about the vertical separates them from the truth.
  const Mat3 D = r.model.sensors()[pelvis].X_segment_sensor.R * truth.sensors()[pelvis].X_segment_sensor.R.transpose();
  EXPECT_LT((D * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 1e-9);
}

TEST(Imu, MarkerSubjectTurnedInTheWorldGivesTheSameModel) {
  const Model truth = Subject("v3-clusters");
  const VirtualSession v = Record(truth, ThreeExercises(), {});
  std::vector<Measurements> turned;
  for (const Measurements& m : v.exercises) turned.push_back(TurnWorld(m, -75.0 * kRadPerDeg, Vec3(3.0, 0.5, 0.1)));
  CalibrationOptions o;
  o.refine = false;
  const ModelErrors e = Compare(Calibrate(Generic("v3-clusters"), turned, o).model, truth);
  EXPECT_LT(e.joint_position_m, 1e-6);
  EXPECT_LT(e.sensor_position_m, 1e-6);
}

}  // namespace
}  // namespace kinefit::test
