// The OpenSense walking trial: IMU orientations on the lower-limb model. Each IMU's
// rotation on its segment comes from the standing frame (OpenSense's IMU placer), then
// orientation-only IK on the walk.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "kinefit/calibration/calibration.h"
#include "kinefit/math/units.h"
#include "realdata_util.h"

namespace kinefit {
namespace {

using testing::SharedData;

constexpr const char* kPlacement = "imu/opensense/placement_orientations.sto";
constexpr const char* kWalk = "imu/opensense/walking_orientations.sto";

TEST(RealOpenSense, ImusPlacedFromStandingThenOrientationOnlyIk) {
  KINEFIT_REQUIRE_SHARED(SharedData(kWalk));
  // The map gives the pelvis IMU's rotation on the pelvis (approximate): it sets the
  // heading, as OpenSense's base IMU does. The other IMUs: placement calibrate.
  const SensorMap map = LoadSensorMap("opensense");
  const Measurements placement = testing::Mapped(kPlacement, map);
  CalibrationOptions o;
  o.exercise_names = {"placement_orientations.sto"};
  const CalibrationResult cal = Calibrate(testing::LowerLimbWithMap(map, placement), {placement}, o);
  SCOPED_TRACE(FormatCalibrationTable(cal));
  // Orientations cannot locate a centre (thesis 6.3): the generic geometry is kept and
  // every IMU gets its rotation on its segment from the standing frame.
  for (const JointCalibration& c : cal.joints) EXPECT_EQ(c.verdict, JointVerdict::kNotLocated) << c.name;
  ASSERT_EQ(cal.sensors.size(), 7u);
  for (const SensorCalibration& c : cal.sensors) EXPECT_TRUE(c.orientation_calibrated) << c.name;
  // Standing is the reference posture: there, every joint angle is zero.
  for (const Mat3& R : cal.exercises[0].initial_state.R_jointP_jointC) EXPECT_LT(LogSO3(R).norm(), 1e-9);

  // OpenSense's IK window (imuInverseKinematics_Setup.xml), 10.5–17 s, every 2nd frame (50 Hz).
  const Measurements all = testing::Mapped(kWalk, map);
  std::vector<std::size_t> frames;
  for (std::size_t f = 0; f < all.num_frames(); f += 2) {
    if (all.time_s[f] >= 10.5 - 1e-9 && all.time_s[f] <= 17.0 + 1e-9) frames.push_back(f);
  }
  const Measurements walk = SelectFrames(all, frames);
  // Orientations never fix the root's position (thesis 5.3): the observability check
  // refuses the trial, and allow_underdetermined (`kinefit ik --allow-underdetermined`)
  // runs it with the 3 translation DOF unobserved. Nothing moves them, so the root stays
  // where the initial posture put it; joint angles do not depend on it.
  TrackingOptions t;
  EXPECT_TRUE(testing::ThrowsInputError([&] { Track(cal.model, walk, t); }, {"3 DOF", "undetermined", "--allow-underdetermined"}));
  t.allow_underdetermined = true;
  const TrackingResult r = Track(cal.model, walk, t);
  testing::MaybeWriteOutputs("opensense-walk", cal.model, r);
  ASSERT_EQ(r.time_s.size(), 326u);
  EXPECT_EQ(r.failed_frames, 0);
  EXPECT_EQ(r.reinitialised_frames, 0);
  EXPECT_EQ(r.underdetermined_frames, 326);
  EXPECT_LT((r.states.front().q.head<3>() - r.states.back().q.head<3>()).norm(), 1e-9);
  // 7 IMUs, 7 segments with 3 rotational DOF each: every orientation is met exactly.
  for (Eigen::Index f = 0; f < r.orientation_error_rad.rows(); ++f) {
    for (Eigen::Index s = 0; s < r.orientation_error_rad.cols(); ++s) ASSERT_LT(r.orientation_error_rad(f, s), 1e-4 * kRadPerDeg);
  }
  // Walking (Bryant 1-angle: knee flexion −, hip flexion +). Measured: knees flex to
  // 70° (left) and 63° (right) and extend 6–8° beyond standing (the subject's knees were
  // slightly bent in the placement frame, which defines zero), so their ranges are 76° /
  // 70°; hips flex to 30° / 27° and extend to 12° / 11°.
  struct Range {
    const char* joint;
    double peak_lo, peak_hi, range_lo, range_hi;  // peak: −min for knees, max for hips
  };
  for (const Range& x : {Range{"LKnee", 50, 75, 55, 80}, Range{"RKnee", 50, 75, 55, 80}, Range{"LHip", 20, 40, 30, 50},
                         Range{"RHip", 20, 40, 30, 50}}) {
    const std::vector<double> a = testing::JointAngleDeg(cal.model, r, x.joint, 0);
    const double lo = *std::min_element(a.begin(), a.end()), hi = *std::max_element(a.begin(), a.end());
    const double peak = std::string(x.joint).find("Knee") != std::string::npos ? -lo : hi;
    SCOPED_TRACE(fmt::format("{}: {:.1f}° to {:.1f}°", x.joint, lo, hi));
    EXPECT_GT(peak, x.peak_lo);
    EXPECT_LT(peak, x.peak_hi);
    EXPECT_GT(hi - lo, x.range_lo);
    EXPECT_LT(hi - lo, x.range_hi);
  }
}

}  // namespace
}  // namespace kinefit
