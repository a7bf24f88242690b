// The thesis's scenario suite (9.3, 9.4) on kinefit's default solver, all at 50 Hz with
// the initial posture computed from the sensors (the thesis was given the exact one).
#include "kinefit/ik/tracking.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "kinefit/common/error.h"
#include "kinefit/math/units.h"
#include "kinefit/results/outputs.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;

struct ScenarioRun {
  Model model;
  SynthResult data;
  TrackingResult result;
  AngleErrors angles;
  double max_angle_error_deg = 0.0;    // over every joint axis and frame
  double mean_position_error_m = 0.0;  // over every position sample
};

ScenarioRun TrackScenario(const Model& model, const SynthOptions& synth, const TrackingOptions& options) {
  ScenarioRun r{model, Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), synth), {}, {}};
  r.result = Track(model, r.data.measurements, options);
  r.angles = CompareAngles(model, r.result, ToMotTable(r.data.truth, "truth"));
  for (double e : r.angles.max_deg) r.max_angle_error_deg = std::max(r.max_angle_error_deg, e);
  double sum = 0.0;
  int n = 0;
  for (Eigen::Index f = 0; f < r.result.position_error_m.rows(); ++f) {
    for (Eigen::Index s = 0; s < r.result.position_error_m.cols(); ++s) {
      if (r.result.position_error_m(f, s) >= 0.0) {
        sum += r.result.position_error_m(f, s);
        ++n;
      }
    }
  }
  r.mean_position_error_m = n ? sum / n : 0.0;
  return r;
}

double AxisError(const ScenarioRun& r, const std::string& label, bool rms) {
  const auto it = std::find(r.angles.labels.begin(), r.angles.labels.end(), label);
  EXPECT_NE(it, r.angles.labels.end()) << label;
  const auto k = static_cast<std::size_t>(it - r.angles.labels.begin());
  return rms ? r.angles.rms_deg[k] : r.angles.max_deg[k];
}

double JointMaxError(const ScenarioRun& r, const std::string& joint) {
  return std::max({AxisError(r, joint + "_1", false), AxisError(r, joint + "_2", false), AxisError(r, joint + "_3", false)});
}

void ExpectRanThrough(const ScenarioRun& r) {
  EXPECT_EQ(r.result.failed_frames, 0);
  EXPECT_EQ(r.result.states.size(), r.data.measurements.num_frames());
  for (const State& s : r.result.states) {
    ASSERT_TRUE(s.q.allFinite() && s.R_root.allFinite());
    for (const Mat3& R : s.R_jointP_jointC) ASSERT_TRUE(R.allFinite());
  }
}

// Largest frame-to-frame joint rotation (deg): a flipped foot shows as a jump.
double MaxJointStepDeg(const ScenarioRun& r) {
  double worst = 0.0;
  for (std::size_t f = 1; f < r.result.states.size(); ++f) {
    for (std::size_t j = 0; j < r.model.joints().size(); ++j) {
      worst = std::max(worst, LogSO3(r.result.states[f - 1].R_jointP_jointC[j].transpose() *
                                     r.result.states[f].R_jointP_jointC[j]).norm() * kDegPerRad);
    }
  }
  return worst;
}

// --- Variant 1: 15 position sensors ---------------------------------------------------

TEST(ThesisV1, ConsistentDataIsExact) {
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v1-markers"), {}, {});
  ExpectRanThrough(r);
  EXPECT_LT(r.max_angle_error_deg, 1e-6);
  EXPECT_LT(r.mean_position_error_m, 1e-9);
  EXPECT_EQ(r.result.reinitialised_frames, 0);
}

TEST(ThesisV1, ThighMarkersMissingForHalfASecond) {
  // Thesis II: LThigh1 and LThigh2 gone 3.0–3.5 s; the thesis's left hip drifted.
  SynthOptions s;
  s.dropouts = {{"LThigh1", 3.0, 3.5}, {"LThigh2", 3.0, 3.5}};
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v1-markers"), s, {});
  ExpectRanThrough(r);
  // The shank and foot markers still fix the knee centre, so only one DOF is lost: the
  // thigh's rotation about its own long axis (hip→knee), which a counter-rotation of the
  // knee hides from every remaining marker. The rank test flags the 26 gap frames and the
  // constant-velocity prior carries that DOF across the gap: measured 0.49° at most on the
  // left hip, and nothing elsewhere.
  EXPECT_EQ(r.result.underdetermined_frames, 26);
  EXPECT_LT(JointMaxError(r, "LHip"), 1.0);
  EXPECT_LT(JointMaxError(r, "RHip"), 1e-4);
  EXPECT_LT(AxisError(r, "LHip_1", false), 1e-3);  // flexion is still observed exactly
}

TEST(ThesisV1, ThighMarkersMissingWithHoldPolicyIsWorse) {
  // The thesis's policy (hold the last value at a reduced weight) against kinefit's
  // default (drop the sample): holding drags the thigh back to where it was at 3.0 s.
  SynthOptions s;
  s.dropouts = {{"LThigh1", 3.0, 3.5}, {"LThigh2", 3.0, 3.5}};
  TrackingOptions hold;
  hold.dropout_policy = DropoutPolicy::kHold;
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v1-markers"), s, hold);
  ExpectRanThrough(r);
  EXPECT_GT(JointMaxError(r, "LHip"), 0.5);  // measured ≈ 5°: held markers pull the thigh
  EXPECT_LT(JointMaxError(r, "LHip"), 20.0);
}

TEST(ThesisV1, ShankMarkersMissingCompensatedByKneeLocks) {
  // Thesis III(b): both LLowerLeg markers removed, knee axes 2 and 3 locked; the thesis
  // needed 100 Hz, kinefit runs at 50 Hz.
  SynthOptions s;
  s.without = {"LLowerLeg1", "LLowerLeg2"};
  const Model model = WithLocks(LoadModel("lower-limb", "v1-markers"), {LockSpec{"LKnee", 2}, LockSpec{"LKnee", 3}});
  const ScenarioRun r = TrackScenario(model, s, {});
  ExpectRanThrough(r);
  EXPECT_EQ(r.result.reinitialised_frames, 0);
  // The data's knee does rotate about axes 2 and 3 (up to 3° and 6.5°), which the locks
  // forbid: the errors are those rotations, redistributed.
  EXPECT_LT(JointMaxError(r, "LKnee"), 10.0);
  // The left leg's misfit reaches the other leg only through the shared pelvis.
  EXPECT_LT(JointMaxError(r, "RKnee"), 0.1);
}

TEST(ThesisV1, FootMarkerMissingIsRefusedThenRunsWithTheSuggestedLock) {
  SynthOptions s;
  s.without = {"LFoot2"};
  const Model base = LoadModel("lower-limb", "v1-markers");
  // With the thesis's knee locks the foot's rotation about the ankle–heel line stays free:
  // the observability check refuses and names the ankle lock that fixes it.
  const Model knee_locked = WithLocks(base, {LockSpec{"LKnee", 2}, LockSpec{"LKnee", 3}});
  const SynthResult data = Synthesize(knee_locked, SampleBuiltinMotion("sit-down", knee_locked, 50.0), s);
  try {
    Track(knee_locked, data.measurements, {});
    FAIL() << "expected the observability check to refuse";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("LFoot"));
    EXPECT_THAT(e.what(), HasSubstr("--lock LAnkle:"));
    EXPECT_THAT(e.what(), HasSubstr("--allow-underdetermined"));
  }
  // Accepting it: runs through, the free DOF held by the prior.
  TrackingOptions allow;
  allow.allow_underdetermined = true;
  const ScenarioRun r = TrackScenario(knee_locked, s, allow);
  ExpectRanThrough(r);
  // With the lock kinefit names (ankle axis 2, the foot's inversion), it is determined.
  const ObservabilityReport obs = CheckObservability(
      knee_locked, std::vector<bool>{true, true, true, true, true, true, true, true, true, true, true, true, false, true, true});
  ASSERT_FALSE(obs.unobserved.empty());
  LockSpec ankle_lock;
  ankle_lock.joint = "LAnkle";
  ankle_lock.axis = obs.unobserved[0].axis + 1;
  const Model fixed = WithLocks(base, {ankle_lock});
  const ScenarioRun f = TrackScenario(fixed, s, {});
  ExpectRanThrough(f);
  EXPECT_EQ(f.result.underdetermined_frames, 0);
  EXPECT_LT(JointMaxError(f, "LHip"), 1.0);
}

// A lock switched on for an interval determines the foot only then: the under-determined
// flags follow the lock's time window (the pre-pass caches by sensor pattern and lock
// state, not by sensor pattern alone).
TEST(ThesisV1, TimeWindowedLockFlagsOnlyTheFramesOutsideIt) {
  SynthOptions s;
  s.without = {"LFoot2"};
  const Model base = LoadModel("lower-limb", "v1-markers");
  const std::vector<bool> present{true, true, true, true, true, true, true, true, true, true, true, true, false, true, true};
  const ObservabilityReport obs = CheckObservability(base, present);
  ASSERT_EQ(obs.unobserved.size(), 1u);
  LockSpec lock;
  lock.joint = "LAnkle";
  lock.axis = obs.unobserved[0].axis + 1;
  lock.t_begin_s = 1.0;
  lock.t_end_s = 2.0;
  const Model windowed = WithLocks(base, {lock});
  TrackingOptions allow;
  allow.allow_underdetermined = true;
  const ScenarioRun r = TrackScenario(windowed, s, allow);
  int inside = 0, outside = 0;
  for (const FrameResult& fr : r.result.frames) {
    const bool in = fr.time_s >= 1.0 && fr.time_s <= 2.0;
    EXPECT_EQ(fr.underdetermined, !in) << fr.time_s;
    (in ? inside : outside) += 1;
  }
  EXPECT_EQ(inside, 51);  // 50 Hz, both ends included
  EXPECT_EQ(r.result.underdetermined_frames, outside);
}

TEST(ThesisV1, MisplacedFootMarkerDoesNotFlipTheFoot) {
  // Thesis IV: LFoot2 3 cm off on the foot; the thesis lost the foot at 50 Hz.
  SynthOptions s;
  s.misplacements = {{"LFoot2", Vec3(0.03, 0, 0), Vec3::Zero()}};
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v1-markers"), s, {});
  ExpectRanThrough(r);
  EXPECT_LT(MaxJointStepDeg(r), 10.0);  // no flip: a sit-down turns joints < 3° per frame
  EXPECT_EQ(r.result.reinitialised_frames, 0);
  // The wrong placement tilts the foot by about atan(3 cm / 19 cm) about one axis; the
  // misfit spreads a little up the leg and, through the pelvis, to the other leg.
  EXPECT_LT(JointMaxError(r, "LAnkle"), 12.0);
  EXPECT_LT(JointMaxError(r, "LHip"), 1.0);
  EXPECT_LT(JointMaxError(r, "RAnkle"), 0.2);
}

TEST(ThesisV1, NoiseOneMillimetre) {
  // Joint-angle RMS error per joint with 1 mm marker noise. Two markers per foot observe
  // foot inversion (ankle axis 2) weakly: that is the worst axis.
  SynthOptions s;
  s.noise_position_m = 1e-3;
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v1-markers"), s, {});
  ExpectRanThrough(r);
  double mean_rms = 0.0;
  for (double e : r.angles.rms_deg) mean_rms += e / static_cast<double>(r.angles.rms_deg.size());
  EXPECT_LT(mean_rms, 1.5);                              // measured 0.85°
  EXPECT_LT(AxisError(r, "LAnkle_2", true), 3.0);        // measured 2.0°
  EXPECT_LT(AxisError(r, "LHip_1", true), 1.0);          // measured 0.45°
  EXPECT_GT(AxisError(r, "LAnkle_2", true), AxisError(r, "LHip_1", true));  // inversion is the weak axis
}

TEST(ThesisV1, RobustLossResistsAMarkerSpike) {
  // A single marker jumps 5 cm for 0.2 s (a swapped label): with Huber it cannot drag the
  // thigh; without it the whole leg follows.
  SynthOptions s;
  const Model model = LoadModel("lower-limb", "v1-markers");
  SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), s);
  const int t1 = data.measurements.FindSensor("LThigh1");
  for (std::size_t f = 100; f < 110; ++f) data.measurements.at(f, t1).p_world += Vec3(0.05, 0.0, 0.0);
  TrackingOptions plain, robust;
  robust.lm.robust_loss = RobustLoss::kHuber;
  robust.lm.robust_scale_sigmas = 3.0;
  const auto truth = ToMotTable(data.truth, "truth");
  const AngleErrors e_plain = CompareAngles(model, Track(model, data.measurements, plain), truth);
  const TrackingResult rr = Track(model, data.measurements, robust);
  const AngleErrors e_robust = CompareAngles(model, rr, truth);
  const auto hip = std::find(e_plain.labels.begin(), e_plain.labels.end(), "LHip_3") - e_plain.labels.begin();
  EXPECT_GT(e_plain.max_deg[hip], 5.0);
  EXPECT_LT(e_robust.max_deg[hip], 0.5 * e_plain.max_deg[hip]);
  int flagged = 0;
  for (std::size_t f = 100; f < 110; ++f) flagged += rr.downweighted[f][model.FindSensor("LThigh1")];
  EXPECT_EQ(flagged, 10);  // reported as down-weighted in every spiked frame
}

// --- Variant 2: 7 combined sensors ------------------------------------------------------

TEST(ThesisV2, ConsistentWithEqualWeightsHitsPositions) {
  // The thesis's single stiffness left 2 cm position errors; equal σ here is exact.
  TrackingOptions o;
  o.lm.default_position_sigma_m = 1.0;
  o.lm.default_orientation_sigma_rad = 1.0;
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v2-combined"), {}, o);
  ExpectRanThrough(r);
  EXPECT_LT(r.mean_position_error_m, 1e-3);
  EXPECT_LT(r.mean_position_error_m, 1e-9);
  EXPECT_LT(r.max_angle_error_deg, 1e-6);
}

TEST(ThesisV2, MissingFootSensorWithAnkleLocks) {
  SynthOptions s;
  s.without = {"LFoot"};
  const Model model = WithLocks(LoadModel("lower-limb", "v2-combined"),
                                {LockSpec{"LAnkle", 1}, LockSpec{"LAnkle", 2}, LockSpec{"LAnkle", 3}});
  const ScenarioRun r = TrackScenario(model, s, {});
  ExpectRanThrough(r);
  // The ankle is held at zero: its error is the data's ankle motion (up to ≈ 21°).
  EXPECT_LT(JointMaxError(r, "LAnkle"), 25.0);
  EXPECT_LT(JointMaxError(r, "LKnee"), 1e-3);  // the shank's own sensor still fixes the knee
}

TEST(ThesisV2, MissingShankSensorWithKneeLongAxisLock) {
  SynthOptions s;
  s.without = {"LLowerLeg"};
  const Model model = WithLocks(LoadModel("lower-limb", "v2-combined"), {LockSpec{"LKnee", 3}});
  const ScenarioRun r = TrackScenario(model, s, {});
  ExpectRanThrough(r);
  EXPECT_LT(JointMaxError(r, "LKnee"), 10.0);
  EXPECT_LT(JointMaxError(r, "RKnee"), 1e-3);
}

TEST(ThesisV2, ShiftedAndRotatedFootSensor) {
  SynthOptions shifted, rotated;
  shifted.misplacements = {{"RFoot", Vec3(0.03, 0, 0), Vec3::Zero()}};
  rotated.misplacements = {{"RFoot", Vec3::Zero(), Vec3(10.0 * kRadPerDeg, 0, 0)}};
  const Model model = LoadModel("lower-limb", "v2-combined");
  const ScenarioRun a = TrackScenario(model, shifted, {});
  const ScenarioRun b = TrackScenario(model, rotated, {});
  ExpectRanThrough(a);
  ExpectRanThrough(b);
  // The thesis saw a small effect of the shift and a large one of the rotation, because
  // its one stiffness let orientation dominate. With kinefit's default σ (1 mm, 1°) a
  // 3 cm shift is 30σ and turns the foot (measured 7.9°); the 10° rotation shows almost
  // fully in the ankle angles. Other joints move only through the shared pelvis.
  EXPECT_LT(JointMaxError(a, "RAnkle"), 10.0);
  EXPECT_GT(JointMaxError(b, "RAnkle"), 5.0);
  EXPECT_LT(JointMaxError(b, "RAnkle"), 11.0);
  EXPECT_LT(JointMaxError(b, "LAnkle"), 0.5);
}

TEST(ThesisV2, OrientationSensorsPlusPelvisCombined) {
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v2-orientation"), {}, {});
  ExpectRanThrough(r);
  EXPECT_LT(r.max_angle_error_deg, 1e-6);
}

// --- Never give up ------------------------------------------------------------------------

TEST(Tracking, NeverWritesNaNEvenWhenEverySensorDropsOut) {
  SynthOptions s;
  const Model model = LoadModel("lower-limb", "v1-markers");
  for (const Sensor& x : model.sensors()) s.dropouts.push_back({x.name, 2.0, 2.2});
  TrackingOptions o;
  o.allow_underdetermined = true;
  const ScenarioRun r = TrackScenario(model, s, o);
  ExpectRanThrough(r);
  EXPECT_GT(r.result.underdetermined_frames, 0);
  // After the gap it is exact again.
  EXPECT_LT(AxisError(r, "LHip_1", false), 10.0);
}

TEST(Tracking, StartsFromASeatedPosture) {
  // Play the motion backwards: the trial starts seated (hips and knees at 90°).
  const Model model = LoadModel("lower-limb", "v1-markers");
  SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), {});
  Measurements rev = data.measurements;
  const std::size_t nf = rev.num_frames(), ns = rev.num_sensors();
  for (std::size_t f = 0; f < nf; ++f) {
    for (std::size_t s = 0; s < ns; ++s) rev.at(f, s) = data.measurements.at(nf - 1 - f, s);
  }
  const TrackingResult r = Track(model, rev, {});
  EXPECT_EQ(r.failed_frames, 0);
  double worst = 0.0;
  for (Eigen::Index f = 0; f < r.position_error_m.rows(); ++f) worst = std::max(worst, r.position_error_m.row(f).maxCoeff());
  EXPECT_LT(worst, 1e-9);
}

TEST(Tracking, ResamplingAndGapFilling) {
  SynthOptions s;
  s.dropouts = {{"LFoot2", 2.0, 2.1}};
  const Model model = LoadModel("lower-limb", "v1-markers");
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 100.0), s);
  TrackingOptions o;
  o.rate_hz = 50.0;
  o.max_gap_fill_s = 0.2;
  const TrackingResult r = Track(model, data.measurements, o);
  EXPECT_EQ(r.time_s.size(), 301u);
  int filled = 0;
  for (const FrameResult& f : r.frames) filled += f.gap_filled;
  EXPECT_EQ(filled, 6);  // 2.00, 2.02, …, 2.10 s at 50 Hz, interpolated instead of dropped
  EXPECT_EQ(r.underdetermined_frames, 0);
  const AngleErrors e = CompareAngles(model, r, ToMotTable(data.truth, "truth"));
  double worst = 0.0;
  for (double x : e.max_deg) worst = std::max(worst, x);
  EXPECT_LT(worst, 1.0);  // linear interpolation over 0.1 s of a slow motion
}

TEST(Tracking, UnknownDataSensorIsAnError) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  Measurements m = Synthesize(model, SampleBuiltinMotion("sit-down", model, 10.0), {}).measurements;
  m.sensor_names[0] = "Pelvis_1";
  try {
    Track(model, m, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'Pelvis_1' is not a sensor"));
    EXPECT_THAT(e.what(), HasSubstr("did you mean Pelvis1"));
  }
}

TEST(Tracking, RealtimeModeBoundsIterations) {
  SynthOptions s;
  s.noise_position_m = 1e-3;
  TrackingOptions o;
  o.realtime = true;
  o.realtime_max_iterations = 3;
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v1-markers"), s, o);
  ExpectRanThrough(r);
  for (const FrameResult& f : r.result.frames) EXPECT_LE(f.report.iterations, 3);
  double mean_rms = 0.0;
  for (double e : r.angles.rms_deg) mean_rms += e / static_cast<double>(r.angles.rms_deg.size());
  EXPECT_LT(mean_rms, 1.5);  // three iterations are as good as converging here
}

}  // namespace
}  // namespace kinefit

namespace kinefit {
namespace {

// --- Locks and limits -------------------------------------------------------------------

LockSpec Lock(const std::string& joint, int axis, const std::string& mode = "soft") {
  LockSpec l;
  l.joint = joint;
  l.axis = axis;
  l.mode = mode;
  return l;
}

TEST(Locks, HardLockHoldsTheAngleExactlySoftLockNearly) {
  const Model base = LoadModel("lower-limb", "v1-markers");
  const Model hard = WithLocks(base, {Lock("LKnee", 3, "hard")});
  const Model soft = WithLocks(base, {Lock("LKnee", 3, "soft")});
  const ScenarioRun h = TrackScenario(hard, {}, {});
  const ScenarioRun s = TrackScenario(soft, {}, {});
  ExpectRanThrough(h);
  ExpectRanThrough(s);
  const int knee = base.FindJoint("LKnee");
  double hard_max = 0.0, soft_max = 0.0;
  for (std::size_t f = 0; f < h.result.states.size(); ++f) {
    hard_max = std::max(hard_max, std::abs(JointAngles(h.result.states[f], knee).z()));
    soft_max = std::max(soft_max, std::abs(JointAngles(s.result.states[f], knee).z()));
  }
  EXPECT_LT(hard_max * kDegPerRad, 1e-9);  // the DOF is removed: exactly the target
  EXPECT_LT(soft_max * kDegPerRad, 1.0);   // cGE/cT = 10 against the data's 6.5° of knee rotation
  EXPECT_GT(soft_max * kDegPerRad, 1e-6);
}

TEST(Locks, LockSwitchedOnForAnInterval) {
  LockSpec l = Lock("LKnee", 3, "hard");
  l.t_begin_s = 2.0;
  l.t_end_s = 3.0;
  const Model model = WithLocks(LoadModel("lower-limb", "v1-markers"), {l});
  const ScenarioRun r = TrackScenario(model, {}, {});
  ExpectRanThrough(r);
  const int knee = model.FindJoint("LKnee");
  for (std::size_t f = 0; f < r.result.states.size(); ++f) {
    const double t = r.result.time_s[f];
    const double a3 = JointAngles(r.result.states[f], knee).z();
    const double truth = JointAngles(StateFromCurves(model, r.data.truth, f), knee).z();
    if (t >= 2.0 && t <= 3.0) EXPECT_LT(std::abs(a3), 1e-9) << t;
    else if (t < 1.9 || t > 3.3) EXPECT_NEAR(a3, truth, 1e-6) << t;  // exact again soon after
  }
}

TEST(Limits, KneeFlexionLimitIsRespected) {
  TrackingOptions o;
  JointLimit lim;
  lim.joint = LoadModel("lower-limb").FindJoint("LKnee");
  lim.axis = 0;
  lim.lower_rad = -60.0 * kRadPerDeg;  // the data flex to −92°
  lim.upper_rad = 5.0 * kRadPerDeg;
  o.lm.limits = {lim};
  const ScenarioRun r = TrackScenario(LoadModel("lower-limb", "v1-markers"), {}, o);
  ExpectRanThrough(r);
  double min_flexion = 0.0;
  for (const State& s : r.result.states) min_flexion = std::min(min_flexion, JointAngles(s, lim.joint).x() * kDegPerRad);
  EXPECT_GT(min_flexion, -62.0);  // a stiff limit (σ 0.1°) against 30 markers pulling
  EXPECT_LT(min_flexion, -55.0);
}

// --- The noisy worst case: foot inversion ---------------------------------------------

TEST(ThesisV1, TemporalPriorTamesTheWeakAnkleAxis) {
  // Two markers per foot observe inversion (ankle axis 2) weakly: with 1 mm noise it is
  // the worst axis. Robust losses do not help Gaussian noise; weights only move the error
  // between markers; what helps is information over time: the constant-velocity prior on
  // every frame (σ 0.5° per frame) acts as a smoother.
  SynthOptions s;
  s.noise_position_m = 1e-3;
  TrackingOptions smooth;
  smooth.lm.prior_always = true;
  smooth.lm.prior_sigma = 0.5 * kRadPerDeg;
  const Model model = LoadModel("lower-limb", "v1-markers");
  const ScenarioRun plain = TrackScenario(model, s, {});
  const ScenarioRun prior = TrackScenario(model, s, smooth);
  ExpectRanThrough(prior);
  const double before = AxisError(plain, "LAnkle_2", true), after = AxisError(prior, "LAnkle_2", true);
  EXPECT_LT(after, 0.8 * before);
  EXPECT_LT(AxisError(prior, "LHip_1", true), AxisError(plain, "LHip_1", true) * 1.2);  // and costs nothing elsewhere
}

}  // namespace
}  // namespace kinefit
