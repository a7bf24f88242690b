// Verdicts never say "ok" to a bad result (issue 13, defect 4): each plausible mistake
// below gave "ok" before; now the joint's verdict names it and the result carries a
// problem (kinefit calibrate exits non-zero).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "calib_test_util.h"

namespace kinefit::test {
namespace {

bool HasProblemAbout(const CalibrationResult& r, const std::string& text) {
  for (const std::string& p : r.problems) {
    if (p.find(text) != std::string::npos) return true;
  }
  return false;
}

CalibrationOptions Options(const std::vector<std::string>& names) {
  CalibrationOptions o;
  o.exercise_names = names;
  o.unmoved_joint = UnmovedJointPolicy::kKeepGeneric;  // only the joints under test moved
  o.refine = false;  // the checks judge the refined result the same way; this keeps the tests fast
  return o;
}

SynthOptions Noise(double m = 1e-3) {
  SynthOptions so;
  so.noise_position_m = m;
  return so;
}

TEST(Checks, FewInformativeFramesAreNotOk) {
  const Model truth = Subject("v3-clusters");
  const Measurements hips = Record(truth, std::vector<std::string>{"calib-hips"}, Noise()).exercises[0];
  // A still start (the reference posture), then 15 frames of the motion, 1 s apart.
  const Measurements few = KeepFrames(hips, [](std::size_t f) { return f < 25 || (f > 50 && f % 50 == 0 && f < 50 * 16 + 1); });
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), {few}, Options({"few"}));
  SCOPED_TRACE(FormatCalibrationTable(r));
  for (const char* hip : {"LHip", "RHip"}) {
    const JointCalibration& c = r.joints[r.model.FindJoint(hip)];
    EXPECT_LT(c.frames_used, 30) << hip;
    EXPECT_EQ(c.verdict, JointVerdict::kFewFrames) << hip << ": " << c.message;
    EXPECT_TRUE(HasProblemAbout(r, std::string(hip) + ": too few informative frames")) << hip;
  }
}

TEST(Checks, BarelyMovedHipIsNotOk) {
  const Model truth = Subject("v3-clusters");
  // The hip exercise at a fifth of its amplitude: ≈ 15° of flexion, 6° abduction.
  const VirtualSession v = Record(truth, ScaledJoint("calib-hips", truth, "LHip", 0.2), Noise());
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, Options(v.names));
  SCOPED_TRACE(FormatCalibrationTable(r));
  // Measured: 16° at most, 25 informative frames, predicted uncertainty ±11.5 mm; the
  // first failed check names the verdict (here: too few informative frames).
  const JointCalibration& small = r.joints[r.model.FindJoint("LHip")];
  EXPECT_FALSE(IsTrusted(small.verdict)) << small.message;
  EXPECT_LT(small.range_of_motion_deg.maxCoeff(), 30.0);
  EXPECT_GT(small.centre_uncertainty_m, 0.005);
  EXPECT_TRUE(HasProblemAbout(r, "LHip: "));
  const JointCalibration& full = r.joints[r.model.FindJoint("RHip")];
  EXPECT_EQ(full.verdict, JointVerdict::kOk) << full.message;
  EXPECT_GT(full.centre_uncertainty_m, 0.0);
  EXPECT_LT(full.centre_uncertainty_m, 0.002);  // measured 0.3 mm with 1 mm markers
}

TEST(Checks, LabelSwapMidTrialIsFound) {
  const Model truth = Subject("v3-clusters");
  VirtualSession v = Record(truth, ThreeExercises(), Noise());
  // Halfway through the knee exercise two markers of the left leg exchange their labels.
  v.exercises[1] = SwapLabelsFrom(v.exercises[1], "LThigh1", "LLowerLeg1", 3.0);
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, Options(v.names));
  SCOPED_TRACE(FormatCalibrationTable(r));
  for (const char* j : {"LHip", "LKnee", "LAnkle"}) {
    const JointCalibration& c = r.joints[r.model.FindJoint(j)];
    EXPECT_EQ(c.verdict, JointVerdict::kMarkersInconsistent) << j << ": " << c.message;
    EXPECT_NE(c.message.find("calib-knees"), std::string::npos) << c.message;
  }
  for (const char* j : {"RHip", "RKnee", "RAnkle"}) EXPECT_TRUE(IsTrusted(r.joints[r.model.FindJoint(j)].verdict)) << j;
  EXPECT_TRUE(HasProblemAbout(r, "LThigh1–"));
}

TEST(Checks, LeftClusterOnTheRightThighIsImplausible) {
  const Model truth = Subject("v3-clusters");
  VirtualSession v = Record(truth, ThreeExercises(), Noise());
  for (Measurements& m : v.exercises) {
    for (std::string& name : m.sensor_names) {
      if (name.rfind("LThigh", 0) == 0) name[0] = 'R';
      else if (name.rfind("RThigh", 0) == 0) name[0] = 'L';
    }
  }
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, Options(v.names));
  SCOPED_TRACE(FormatCalibrationTable(r));
  for (const char* j : {"LHip", "RHip"}) {
    const JointCalibration& c = r.joints[r.model.FindJoint(j)];
    EXPECT_EQ(c.verdict, JointVerdict::kImplausible) << j << ": " << c.message;
    EXPECT_NE(c.message.find("implausible sides"), std::string::npos) << c.message;
  }
  EXPECT_FALSE(r.problems.empty());
}

TEST(Checks, KneeWithoutPelvisGivesNoCalibratedThigh) {
  const Model truth = Subject("v3-clusters");
  SynthOptions so = Noise();
  so.without = {"Pelvis1", "Pelvis2", "Pelvis3"};
  const VirtualSession v = Record(truth, ThreeExercises(), so);
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, Options(v.names));
  SCOPED_TRACE(FormatCalibrationTable(r));
  for (const char* thigh : {"LThigh", "RThigh"}) {
    const SegmentCalibration& s = r.segments[r.model.FindSegment(thigh)];
    EXPECT_FALSE(s.length_calibrated) << thigh;
    EXPECT_NE(s.length_note.find("partly generic"), std::string::npos) << thigh << ": " << s.length_note;
    // Either plausible (within the bounds), or the knee is not trusted.
    const double ratio = s.length_m / Generic("v3-clusters").segments()[r.model.FindSegment(thigh)].length_m;
    const JointVerdict knee = r.joints[r.model.FindJoint(std::string(1, thigh[0]) + "Knee")].verdict;
    EXPECT_TRUE((ratio > 0.6 && ratio < 1.6) || knee == JointVerdict::kImplausible) << thigh << " " << s.length_m;
  }
  EXPECT_NE(r.segments[0].length_note, "");  // the pelvis: both hips generic
}

TEST(Checks, PelvisWithOneGenericHipIsPartlyGeneric) {
  const Model truth = Subject("v3-clusters");
  SynthOptions so = Noise();
  so.without = {"RThigh1", "RThigh2", "RThigh3"};  // the right hip cannot be located
  const VirtualSession v = Record(truth, ThreeExercises(), so);
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, Options(v.names));
  SCOPED_TRACE(FormatCalibrationTable(r));
  EXPECT_EQ(r.joints[r.model.FindJoint("RHip")].verdict, JointVerdict::kNotLocated);
  EXPECT_EQ(r.segments[0].length_note, "partly generic: RHip not located");
  EXPECT_NE(FormatCalibrationTable(r).find("(partly generic: RHip not located)"), std::string::npos);
  EXPECT_EQ(r.segments[r.model.FindSegment("LThigh")].length_note, "");
}

TEST(Checks, NothingLocatedIsAProblemUnlessGenericCentresAreAccepted) {
  const Model truth = Subject("v2-orientation");
  const VirtualSession v = Record(truth, ThreeExercises(), {});
  CalibrationOptions o;
  o.exercise_names = v.names;
  const CalibrationResult r = Calibrate(Generic("v2-orientation"), v.exercises, o);
  EXPECT_TRUE(HasProblemAbout(r, "no joint centre was located")) << FormatCalibrationTable(r);
  o.unmoved_joint = UnmovedJointPolicy::kKeepGeneric;
  EXPECT_TRUE(Calibrate(Generic("v2-orientation"), v.exercises, o).problems.empty());
}

TEST(Checks, RefinementThatDidNotConvergeIsAProblem) {
  const Model truth = Subject("v3-clusters");
  const VirtualSession v = Record(truth, ThreeExercises(), Noise());
  CalibrationOptions o;
  o.exercise_names = v.names;
  o.refine_max_frames = 100;
  o.refine_max_iterations = 1;
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, o);
  EXPECT_FALSE(r.refinement.converged);
  EXPECT_TRUE(HasProblemAbout(r, "did not converge")) << FormatCalibrationTable(r);
  EXPECT_NE(FormatCalibrationTable(r).find("NOT CONVERGED"), std::string::npos);
  EXPECT_FALSE(nlohmann::json::parse(FormatCalibrationJson(r))["refinement"]["converged"].get<bool>());
}

TEST(Checks, RefinementReportsItsProgress) {
  const Model truth = Subject("v3-clusters");
  const VirtualSession v = Record(truth, ThreeExercises(), Noise());
  CalibrationOptions o;
  o.exercise_names = v.names;
  o.refine_max_frames = 100;
  o.refine_max_iterations = 4;
  std::vector<std::pair<int, int>> calls;
  o.refine_progress = [&](int iteration, int max_iterations) { calls.emplace_back(iteration, max_iterations); };
  const CalibrationResult r = Calibrate(Generic("v3-clusters"), v.exercises, o);
  // Once per accepted iteration (a rejected step is not one), counting up to the cap.
  ASSERT_FALSE(calls.empty());
  EXPECT_EQ(calls.back().first, r.refinement.iterations);
  for (std::size_t k = 0; k < calls.size(); ++k) {
    EXPECT_GT(calls[k].first, k == 0 ? 0 : calls[k - 1].first);
    EXPECT_LE(calls[k].first, 4);
    EXPECT_EQ(calls[k].second, 4);
  }
}

}  // namespace
}  // namespace kinefit::test
