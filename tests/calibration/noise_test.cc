// Calibration on noisy virtual data of a subject unlike the generic model, from the three
// built-in exercises (hips, knees, ankles: ≥ 30° in every joint), and what the global
// refinement adds: joint centres, and the tracking error on an independent trial.
//
// The bounds are the (hips and ankles 3 mm, knees 5 mm); over 20 noise seeds the
// default pipeline reaches (docs/calibration.md) with 1 mm markers: hips ≤ 0.9 mm, knees
// ≤ 2.9 mm, ankles ≤ 1.4 mm; with 1 mm / 0.5° combined sensors: hips ≤ 1.5 mm, knees
// ≤ 2.6 mm, ankles ≤ 1.9 mm.
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/calibration/internal.h"

namespace kinefit::test {
namespace {

constexpr double kHip_m = 3e-3, kKnee_m = 5e-3, kAnkle_m = 3e-3;

void ExpectCentresWithinBounds(const CalibrationResult& r, const VirtualSession& v) {
  const std::vector<double> e = CentreErrors(r, v);
  for (std::size_t j = 0; j < e.size(); ++j) {
    const std::string& name = r.joints[j].name;
    const double bound = name.find("Hip") != std::string::npos ? kHip_m : name.find("Knee") != std::string::npos ? kKnee_m : kAnkle_m;
    EXPECT_LT(e[j], bound) << name;
    EXPECT_EQ(r.joints[j].verdict, JointVerdict::kOk) << name;
  }
}

double Rms(const std::vector<double>& e) {
  double s = 0.0;
  for (double x : e) s += x * x;
  return std::sqrt(s / static_cast<double>(e.size()));
}

// Tracks `trial` (made with `truth`) with `model` by fitting every frame's posture, and
// returns the RMS distance of the model's joint centres from the true ones.
double TrackingCentreRms(const Model& model, const SynthResult& trial) {
  std::vector<std::vector<Sample>> frames;
  std::vector<State> states;
  const Measurements& m = trial.measurements;
  for (std::size_t f = 0; f < m.num_frames(); ++f) {
    frames.emplace_back(m.samples.begin() + static_cast<std::ptrdiff_t>(f * m.num_sensors()),
                        m.samples.begin() + static_cast<std::ptrdiff_t>((f + 1) * m.num_sensors()));
    states.push_back(EstimatePosture(model, m, f));
  }
  states = calib::FitPostures(model, frames, std::move(states), 1e-3, 0.5 * kRadPerDeg, 30);
  KinematicsData d(model);
  double sq = 0.0;
  int n = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    CalcForwardKinematics(model, states[f], d);
    for (std::size_t j = 0; j < model.joints().size(); ++j) {
      sq += (JointCentre(d, static_cast<int>(j)) - trial.joint_centres_world[f][j]).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sq / n);
}

struct Outcome {
  CalibrationResult per_joint, defaults, refined;
  VirtualSession session;
};

Outcome CalibrateBoth(const std::string& sensors, double noise_m, double noise_deg) {
  const Model truth = Subject(sensors);
  SynthOptions so;
  so.noise_position_m = noise_m;
  so.noise_orientation_rad = noise_deg * kRadPerDeg;
  so.seed = 3;
  Outcome out{{}, {}, {}, Record(truth, ThreeExercises(), so)};
  CalibrationOptions o;
  o.exercise_names = out.session.names;
  out.defaults = Calibrate(Generic(sensors), out.session.exercises, o);
  o.refine = false;
  out.per_joint = Calibrate(Generic(sensors), out.session.exercises, o);
  o.refine = true;
  o.refine_centres = true;
  out.refined = Calibrate(Generic(sensors), out.session.exercises, o);
  return out;
}

void ExpectRefinementHelps(const Outcome& out, const Model& truth, const SynthOptions& trial_noise) {
  const double before = Rms(CentreErrors(out.per_joint, out.session));
  const double after = Rms(CentreErrors(out.refined, out.session));
  EXPECT_LT(after, before) << "RMS centre error per-joint " << before * 1e3 << " mm, refined " << after * 1e3 << " mm";
  ASSERT_TRUE(out.refined.refinement.ran);
  EXPECT_LT(out.refined.refinement.rms_position_after_m, out.refined.refinement.rms_position_before_m);
  // Tracking an independent trial (sitting down) with either model.
  const SynthResult trial = Synthesize(truth, SampleBuiltinMotion("sit-down", truth, 25.0), trial_noise);
  const double track_before = TrackingCentreRms(out.per_joint.model, trial);
  const double track_after = TrackingCentreRms(out.refined.model, trial);
  EXPECT_LT(track_after, track_before) << "tracking: joint centres off by " << track_before * 1e3 << " mm (per-joint) vs "
                                       << track_after * 1e3 << " mm (refined)";
  ::testing::Test::RecordProperty("centre_rms_per_joint_mm", std::to_string(before * 1e3));
  ::testing::Test::RecordProperty("centre_rms_refined_mm", std::to_string(after * 1e3));
  ::testing::Test::RecordProperty("tracking_centre_rms_per_joint_mm", std::to_string(track_before * 1e3));
  ::testing::Test::RecordProperty("tracking_centre_rms_refined_mm", std::to_string(track_after * 1e3));
}

TEST(CalibrateNoise, MarkerClustersWithOneMillimetreNoise) {
  const Outcome out = CalibrateBoth("v3-clusters", 1e-3, 0.0);
  SCOPED_TRACE(FormatCalibrationTable(out.refined));
  ExpectCentresWithinBounds(out.refined, out.session);
  ExpectCentresWithinBounds(out.defaults, out.session);
  const Model truth = Subject("v3-clusters");
  const ModelErrors e = Compare(out.refined.model, truth);
  EXPECT_LT(e.length_m, 5e-3);
  EXPECT_LT(e.sensor_position_m, 5e-3);
  SynthOptions trial_noise;
  trial_noise.noise_position_m = 1e-3;
  ExpectRefinementHelps(out, truth, trial_noise);
}

TEST(CalibrateNoise, CombinedSensorsWithOneMillimetreAndHalfADegree) {
  const Outcome out = CalibrateBoth("v2-combined", 1e-3, 0.5);
  SCOPED_TRACE(FormatCalibrationTable(out.refined));
  ExpectCentresWithinBounds(out.refined, out.session);
  ExpectCentresWithinBounds(out.defaults, out.session);
  const Model truth = Subject("v2-combined");
  const ModelErrors e = Compare(out.refined.model, truth);
  EXPECT_LT(e.length_m, 5e-3);
  EXPECT_LT(e.sensor_position_m, 5e-3);
  EXPECT_LT(e.sensor_rotation_deg, 1.0);
  SynthOptions trial_noise;
  trial_noise.noise_position_m = 1e-3;
  trial_noise.noise_orientation_rad = 0.5 * kRadPerDeg;
  ExpectRefinementHelps(out, truth, trial_noise);
}

}  // namespace
}  // namespace kinefit::test
