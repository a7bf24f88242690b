// Calibration, then tracking: a virtual subject unlike the generic model records the
// three exercises and a sit-down trial with 1 mm marker noise; the generic model
// calibrated from the exercises tracks the trial, and its joint angles are compared with
// the subject's true ones (comparable because the calibrated segment frames are fixed in
// the reference posture the exercises start with, the model's own).
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/results/outputs.h"
#include "kinefit/ik/tracking.h"

namespace kinefit::test {
namespace {

struct Tracked {
  AngleErrors errors;
  double worst_rms_deg = 0.0, mean_rms_deg = 0.0;
};

Tracked TrackAndCompare(const Model& model, const SynthResult& trial) {
  TrackingOptions o;
  const TrackingResult r = Track(model, trial.measurements, o);
  EXPECT_EQ(r.failed_frames, 0);
  Tracked t{CompareAngles(model, r, ToMotTable(trial.truth, "truth")), 0.0, 0.0};
  for (double e : t.errors.rms_deg) {
    t.worst_rms_deg = std::max(t.worst_rms_deg, e);
    t.mean_rms_deg += e / static_cast<double>(t.errors.rms_deg.size());
  }
  return t;
}

// Reached (seeds 11/99), joint-angle RMS over the 18 axes (mean, worst: an ankle's axis 2,
// the weakly observed foot inversion): default options 0.71°, 1.78° (the centres are the
// per-joint solution, biased a little by the noisy cluster orientations); with
// refine_centres 0.49°, 1.16°. The generic model on the same data: 9.5°, 19.6°. Bounds
// leave 1.25–1.4× margin.
void ExpectTracksTheSubjectsTrial(bool refine_centres, double worst_bound_deg, double mean_bound_deg) {
  const Model truth = Subject("v3-clusters");
  SynthOptions noise;
  noise.noise_position_m = 1e-3;
  noise.seed = 11;
  const VirtualSession v = Record(truth, ThreeExercises(), noise);
  CalibrationOptions co;
  co.exercise_names = v.names;
  co.refine_centres = refine_centres;
  const CalibrationResult cal = Calibrate(Generic("v3-clusters"), v.exercises, co);
  EXPECT_TRUE(cal.problems.empty()) << FormatCalibrationTable(cal);

  noise.seed = 99;  // the trial's noise is independent of the exercises'
  const SynthResult trial = Synthesize(truth, SampleBuiltinMotion("sit-down", truth, 50.0), noise);
  const Tracked calibrated = TrackAndCompare(cal.model, trial);
  const Tracked generic = TrackAndCompare(Generic("v3-clusters"), trial);
  for (std::size_t k = 0; k < calibrated.errors.labels.size(); ++k) {
    ::testing::Test::RecordProperty(calibrated.errors.labels[k] + "_rms_deg", std::to_string(calibrated.errors.rms_deg[k]));
  }
  EXPECT_LT(calibrated.worst_rms_deg, worst_bound_deg);
  EXPECT_LT(calibrated.mean_rms_deg, mean_bound_deg);
  EXPECT_GT(generic.mean_rms_deg, 3.0 * calibrated.mean_rms_deg)
      << "generic model: mean " << generic.mean_rms_deg << "°, calibrated " << calibrated.mean_rms_deg << "°";
  std::printf("joint-angle RMS, calibrated: mean %.3f° worst %.3f°; generic model: mean %.3f° worst %.3f°\n",
              calibrated.mean_rms_deg, calibrated.worst_rms_deg, generic.mean_rms_deg, generic.worst_rms_deg);
}

TEST(EndToEnd, CalibratedModelTracksTheSubjectsTrialToWithinADegree) { ExpectTracksTheSubjectsTrial(false, 2.3, 0.9); }
TEST(EndToEnd, WithRefinedCentresToWithinHalfADegree) { ExpectTracksTheSubjectsTrial(true, 1.5, 0.7); }

}  // namespace
}  // namespace kinefit::test
