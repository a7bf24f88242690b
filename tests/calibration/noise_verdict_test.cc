// Verdicts scaled to the marker noise the clusters show (noise.cc, checks.cc): at 0.5 mm
// every centre is ok and right; at 3 mm the per-joint solution's hips are ≈ 5 mm too wide
// per side (noisy orientations taken as exact, a bias PredictedCentreBias predicts), which
// the verdict must not call ok, while the refinement with refine_centres removes that
// bias and is ok. Whenever a verdict is ok, the centre lies within the error the check
// vouches for (VouchedCentreError: predicted bias + 2 standard uncertainties).
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/calibration/steps.h"

namespace kinefit::test {
namespace {

struct NoisyRun {
  VirtualSession session;
  CalibrationResult result;
  CalibrationOptions options;
};

NoisyRun CalibrateWithNoise(double noise_m, bool refine_centres, bool static_first = false) {
  const Model truth = Subject("v3-clusters");
  SynthOptions so;
  so.noise_position_m = noise_m;
  so.seed = 5;
  NoisyRun run{Record(truth, ThreeExercises(), so), {}, {}};
  if (static_first) {
    run.session.exercises.insert(run.session.exercises.begin(), StaticTrial(truth, 4.0, so));
    run.session.names.insert(run.session.names.begin(), "static");
  }
  run.options.exercise_names = run.session.names;
  run.options.refine_centres = refine_centres;
  run.options.refine_max_frames = 200;  // as docs/calibration.md measured it
  run.result = Calibrate(Generic("v3-clusters"), run.session.exercises, run.options);
  return run;
}

// Every ok centre lies within what the check vouches for.
void ExpectOkMeansWithinVouchedError(const NoisyRun& run) {
  const std::vector<double> e = CentreErrors(run.result, run.session);
  for (std::size_t j = 0; j < e.size(); ++j) {
    const JointCalibration& jc = run.result.joints[j];
    ::testing::Test::RecordProperty(jc.name + "_error_mm", std::to_string(e[j] * 1e3));
    ::testing::Test::RecordProperty(jc.name + "_bias_mm", std::to_string(jc.centre_bias_m * 1e3));
    ::testing::Test::RecordProperty(jc.name + "_uncertainty_mm", std::to_string(jc.centre_uncertainty_m * 1e3));
    ::testing::Test::RecordProperty(jc.name + "_verdict", std::string(ToString(jc.verdict)));
    if (jc.verdict != JointVerdict::kOk) continue;
    const double vouched = calib::VouchedCentreError(jc);
    EXPECT_LT(e[j], vouched) << jc.name << ": " << e[j] * 1e3 << " mm off, vouched for " << vouched * 1e3 << " mm";
  }
}

TEST(NoiseScaledChecks, HalfAMillimetreIsOkAndRight) {
  const NoisyRun run = CalibrateWithNoise(0.5e-3, false);
  SCOPED_TRACE(FormatCalibrationTable(run.result));
  const std::vector<double> e = CentreErrors(run.result, run.session);
  for (std::size_t j = 0; j < e.size(); ++j) {
    const JointCalibration& jc = run.result.joints[j];
    EXPECT_EQ(jc.verdict, JointVerdict::kOk) << jc.name;
    EXPECT_LT(e[j], jc.name.find("Knee") != std::string::npos ? 3e-3 : 1e-3) << jc.name;
    // σ per coordinate from the rigid-fit residuals: the synthesised 0.5 mm, ±10 %.
    EXPECT_NEAR(jc.marker_noise_m, 0.5e-3, 0.05e-3) << jc.name;
  }
  ExpectOkMeansWithinVouchedError(run);
  EXPECT_TRUE(run.result.problems.empty());
}

TEST(NoiseScaledChecks, ThreeMillimetresPerJointHipsAreNotOk) {
  const NoisyRun run = CalibrateWithNoise(3e-3, false);
  SCOPED_TRACE(FormatCalibrationTable(run.result));
  const std::vector<double> e = CentreErrors(run.result, run.session);
  for (std::size_t j = 0; j < e.size(); ++j) {
    const JointCalibration& jc = run.result.joints[j];
    EXPECT_NEAR(jc.marker_noise_m, 3e-3, 0.3e-3) << jc.name;
    if (e[j] > run.options.max_centre_uncertainty_m) EXPECT_FALSE(IsTrusted(jc.verdict)) << jc.name << " " << e[j] * 1e3 << " mm off";
    if (jc.name.find("Hip") == std::string::npos) continue;
    // The hips' error is mostly the bias the noise predicts (errors in variables), which
    // exceeds the random error: the check cannot vouch for 5 mm.
    EXPECT_EQ(jc.verdict, JointVerdict::kNoiseBias) << jc.name;
    EXPECT_GT(calib::VouchedCentreError(jc), run.options.max_centre_uncertainty_m) << jc.name;
    EXPECT_GT(jc.centre_bias_m, 0.5 * e[j]) << jc.name;
    EXPECT_LT(jc.centre_bias_m, 2.0 * e[j]) << jc.name;
    EXPECT_NE(jc.message.find("--refine-centres"), std::string::npos) << jc.message;
  }
  ExpectOkMeansWithinVouchedError(run);
  EXPECT_FALSE(run.result.problems.empty());
}

TEST(NoiseScaledChecks, ThreeMillimetresRefinedCentresAreOkAndRight) {
  const NoisyRun run = CalibrateWithNoise(3e-3, true);
  SCOPED_TRACE(FormatCalibrationTable(run.result));
  const std::vector<double> e = CentreErrors(run.result, run.session);
  for (std::size_t j = 0; j < e.size(); ++j) {
    const JointCalibration& jc = run.result.joints[j];
    if (jc.name.find("Hip") == std::string::npos) continue;
    EXPECT_EQ(jc.verdict, JointVerdict::kOk) << jc.name;
    EXPECT_LT(e[j], run.options.max_centre_uncertainty_m) << jc.name;
  }
  ExpectOkMeansWithinVouchedError(run);
}

TEST(NoiseScaledChecks, StandingStillAtThreeMillimetresIsNotInformative) {
  // 4 s of standing (201 frames) before the exercises: with the fixed 2° threshold nearly
  // every one of them counted, as 3 mm noise turns a 3-marker plate by more than that.
  const NoisyRun run = CalibrateWithNoise(3e-3, true, true);
  for (const JointCalibration& jc : run.result.joints) {
    ASSERT_FALSE(jc.frames_used_per_exercise.empty());
    EXPECT_LT(jc.frames_used_per_exercise[0], 20) << jc.name << " kept " << jc.frames_used_per_exercise[0] << " standing frames";
    EXPECT_GE(jc.frames_used, run.options.min_informative_frames) << jc.name;
  }
}

}  // namespace
}  // namespace kinefit::test
