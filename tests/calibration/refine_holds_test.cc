// The refinement keeps what the method determined: centres from landmarks stay on the
// landmarks' midpoint, functional centres stay on the per-joint solution when the data
// are consistent, and a long static trial does not pull them (issue 13, defect 1).
#include <gtest/gtest.h>

#include "calib_test_util.h"

namespace kinefit::test {
namespace {

CalibrationResult CalibrateSession(const Model& generic, const VirtualSession& v, CalibrationOptions o, bool refine) {
  o.refine = refine;
  o.exercise_names = v.names;
  return Calibrate(generic, v.exercises, o);
}

TEST(RefineHolds, LandmarkCentresStayOnTheLandmarks) {
  const Model truth = WithLandmarks(Subject("v3-clusters"));
  SynthOptions so;
  so.noise_position_m = 1e-3;
  const VirtualSession v = Record(truth, ThreeExercises(), so);
  CalibrationOptions o;
  o.landmark_centres = KneeAndAnkleLandmarks();
  const Model generic = WithLandmarks(Generic("v3-clusters"));
  const CalibrationResult fixed = CalibrateSession(generic, v, o, false), refined = CalibrateSession(generic, v, o, true);
  SCOPED_TRACE(FormatCalibrationTable(refined));
  for (const LandmarkCentre& l : o.landmark_centres) {
    const int j = refined.model.FindJoint(l.joint);
    const JointCalibration& c = refined.joints[j];
    EXPECT_EQ(c.verdict, JointVerdict::kFromLandmarks) << c.name;
    // Without refinement the centre is the landmarks' midpoint by construction.
    EXPECT_LT((c.c_world_reference - fixed.joints[j].c_world_reference).norm(), 1e-4) << c.name;
    EXPECT_LT(c.refinement_shift_m, 1e-4) << c.name;
    // And the model keeps it between its landmark markers: the segment frame did not
    // slide against them (measured ≤ 0.6 mm: the markers' placements carry the noise
    // of their fit over all frames, the centre that of the reference posture's mean).
    const Model& m = refined.model;
    const Vec3 lat = m.sensors()[m.FindSensor(l.sensors[0])].X_segment_sensor.p;
    const Vec3 med = m.sensors()[m.FindSensor(l.sensors[1])].X_segment_sensor.p;
    EXPECT_LT((0.5 * (lat + med) - m.joints()[j].X_parent_jointP.p).norm(), 1e-3) << c.name;
  }
}

TEST(RefineHolds, FunctionalCentresStayOnThePerJointSolution) {
  const Model truth = Subject("v3-clusters");
  SynthOptions so;
  so.noise_position_m = 0.2e-3;  // consistent data: little noise, no soft tissue
  const VirtualSession v = Record(truth, ThreeExercises(), so);
  const CalibrationResult per_joint = CalibrateSession(Generic("v3-clusters"), v, {}, false);
  // By default the refinement holds them; with refine_centres it may move them, but on
  // consistent data not by more than 1 mm (measured ≤ 0.3 mm).
  for (const bool free : {false, true}) {
    CalibrationOptions o;
    o.refine_centres = free;
    const CalibrationResult refined = CalibrateSession(Generic("v3-clusters"), v, o, true);
    SCOPED_TRACE(FormatCalibrationTable(refined));
    for (std::size_t j = 0; j < refined.joints.size(); ++j) {
      const double d = (refined.joints[j].c_world_reference - per_joint.joints[j].c_world_reference).norm();
      EXPECT_LT(d, free ? 1e-3 : 1e-6) << refined.joints[j].name;
      EXPECT_NEAR(refined.joints[j].refinement_shift_m, d, 1e-9) << refined.joints[j].name;
    }
  }
}

TEST(RefineHolds, LongStaticTrialDoesNotPullFunctionalCentres) {
  // The static trial's thigh markers sit 4 mm off where the exercises see them (skin
  // differs between recordings): were its frames a large share of the refinement's
  // sample, they would pull the hip centres with their length.
  const Model truth = Subject("v3-clusters");
  SynthOptions so;
  so.noise_position_m = 0.5e-3;
  SynthOptions shifted = so;
  for (const char* s : {"LThigh1", "LThigh2", "RThigh3"}) shifted.misplacements.push_back({s, Vec3(0.004, 0.0, 0.002), Vec3::Zero()});
  std::vector<Vec3> hips;
  for (const double seconds : {2.0, 40.0}) {
    VirtualSession v = Record(truth, ThreeExercises(), so);
    v.exercises.insert(v.exercises.begin(), StaticTrial(truth, seconds, shifted));
    v.names.insert(v.names.begin(), "static");
    CalibrationOptions o;
    o.refine_centres = true;  // held by default anyway
    const CalibrationResult r = CalibrateSession(Generic("v3-clusters"), v, o, true);
    SCOPED_TRACE(FormatCalibrationTable(r));
    EXPECT_TRUE(r.refinement.converged) << r.refinement.note;
    for (const char* hip : {"LHip", "RHip"}) hips.push_back(r.joints[r.model.FindJoint(hip)].c_world_reference);
  }
  // 2 s (101 frames) and 40 s (2001 frames) of standing give the same centres.
  EXPECT_LT((hips[0] - hips[2]).norm(), 2e-4);
  EXPECT_LT((hips[1] - hips[3]).norm(), 2e-4);
}

// Issue 13's hip-width question: on the public functional recordings the hips come out
// 0.208 m apart with the centre held relative to the pelvis markers (the rule since issue
// 13) and 0.195 m with the midpoint of the pelvis-side and thigh-side predictions in the
// static posture, whose thigh markers sit 13 mm off where the exercises see them. Here the
// same situation with a known answer: the static trial's thigh clusters 13 mm lateral of
// the exercises' (skin and plates re-applied), every exercise exact. The pelvis-side
// prediction does not see the thigh markers, so the hip width stays the truth's; a
// midpoint would be 6.5 mm off per side (13 mm in all, as on the real recordings).
TEST(RefineHolds, HipWidthIsThePelvisSidePredictionWhenTheStaticThighMarkersDiffer) {
  const Model truth = Subject("v3-clusters");
  SynthOptions shifted;
  for (const char* s : {"LThigh1", "LThigh2", "LThigh3"}) shifted.misplacements.push_back({s, Vec3(-0.013, 0.0, 0.0), Vec3::Zero()});
  for (const char* s : {"RThigh1", "RThigh2", "RThigh3"}) shifted.misplacements.push_back({s, Vec3(0.013, 0.0, 0.0), Vec3::Zero()});
  VirtualSession v = Record(truth, ThreeExercises(), SynthOptions{});
  v.exercises.insert(v.exercises.begin(), StaticTrial(truth, 2.0, shifted));
  v.names.insert(v.names.begin(), "static");
  const double width = truth.segments()[static_cast<std::size_t>(truth.FindSegment("Pelvis"))].length_m;
  for (const bool refine : {false, true}) {
    const CalibrationResult r = CalibrateSession(Generic("v3-clusters"), v, CalibrationOptions{}, refine);
    SCOPED_TRACE(FormatCalibrationTable(r));
    const double got = r.model.segments()[static_cast<std::size_t>(r.model.FindSegment("Pelvis"))].length_m;
    EXPECT_NEAR(got, width, 1e-4) << (refine ? "refined" : "per-joint solution");
    // The thighs: the knee centre is held on the thigh's (shifted) markers, which moves it
    // across the bone, hardly along it (measured 0.24 / 0.26 mm).
    for (const char* thigh : {"LThigh", "RThigh"}) {
      EXPECT_NEAR(r.model.segments()[static_cast<std::size_t>(r.model.FindSegment(thigh))].length_m,
                  truth.segments()[static_cast<std::size_t>(truth.FindSegment(thigh))].length_m, 1e-3)
          << thigh;
    }
  }
}

}  // namespace
}  // namespace kinefit::test
