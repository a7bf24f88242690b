// biobuddy's lower-limb functional calibration set (one exercise per joint, skin markers
// of an extended Plug-in-Gait setup, z down): the lower-limb model calibrated from it,
// then IK on the reference posture and on a functional trial with the calibrated model.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include "kinefit/calibration/calibration.h"
#include "realdata_util.h"

namespace kinefit {
namespace {

using testing::SharedData;

const std::string kDir = "calibration/lower-limb-functional/";
// The reference posture first (its first 0.5 s: 7 frames at 12 Hz), then one exercise per joint.
const std::vector<std::string> kExercises = {"anatomical_posture.c3d", "Test_func_lhip.c3d",   "Test_func_rhip.c3d",
                                             "Test_func_lknee.c3d",    "Test_func_rknee.c3d",  "Test_func_lankle.c3d",
                                             "Test_func_rankle.c3d"};

struct Session {
  SensorMap map;
  CalibrationResult calibration;
};

const Session& Calibrated() {
  static const Session s = [] {
    Session out;
    out.map = LoadSensorMap("plugin-gait-z-down");
    std::vector<Measurements> exercises;
    for (const std::string& f : kExercises) exercises.push_back(testing::Mapped(kDir + f, out.map));
    CalibrationOptions o;
    o.exercise_names = kExercises;
    // 200 of the 2546 frames: the centres agree within 1.5 mm with 1000 frames, at a
    // fifth of the time.
    o.refine_max_frames = 200;
    out.calibration = Calibrate(testing::LowerLimbWithMap(out.map, exercises.front()), exercises, o);
    return out;
  }();
  return s;
}

double Length(const Model& m, const char* segment) { return m.segments()[static_cast<std::size_t>(m.FindSegment(segment))].length_m; }

TEST(RealFunctionalCalibration, JointCentresAndLengthsArePlausible) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir + kExercises[0]));
  const CalibrationResult& r = Calibrated().calibration;
  SCOPED_TRACE(FormatCalibrationTable(r));
  const Model& m = r.model;
  // Every segment has ≥ 3 markers, every exercise turns its joint about ≥ 2 axes
  // (the knees: ≈ 140° flexion with 20–60° about the other axes): every centre is a point.
  for (const JointCalibration& c : r.joints) {
    EXPECT_EQ(c.verdict, JointVerdict::kOk) << c.name << ": " << c.message;
    EXPECT_GT(c.frames_used, 500) << c.name;
    // The model carries the per-joint (SCoRE-type) solution: the refinement fits the
    // marker placements around it (with --refine-centres it moved hips 8-10 mm, knees
    // 31-37 mm).
    EXPECT_LT(c.refinement_shift_m, 1e-6) << c.name;
    EXPECT_LT(c.centre_uncertainty_m, 0.003) << c.name;  // measured 0.4-1.4 mm
  }
  EXPECT_TRUE(r.problems.empty());
  EXPECT_TRUE(r.refinement.converged) << r.refinement.note;
  // Adult segment lengths, and left and right within 2 cm.
  for (const char* thigh : {"LThigh", "RThigh"}) {
    EXPECT_GT(Length(m, thigh), 0.35) << thigh;
    EXPECT_LT(Length(m, thigh), 0.50) << thigh;
  }
  for (const char* shank : {"LLowerLeg", "RLowerLeg"}) {
    EXPECT_GT(Length(m, shank), 0.30) << shank;
    EXPECT_LT(Length(m, shank), 0.45) << shank;
  }
  EXPECT_NEAR(Length(m, "LThigh"), Length(m, "RThigh"), 0.02);
  EXPECT_NEAR(Length(m, "LLowerLeg"), Length(m, "RLowerLeg"), 0.02);
  const double hips = (r.joints[m.FindJoint("LHip")].c_world_reference - r.joints[m.FindJoint("RHip")].c_world_reference).norm();
  EXPECT_GT(hips, 0.12);
  EXPECT_LT(hips, 0.22);
  EXPECT_NEAR(Length(m, "Pelvis"), hips, 1e-9);  // the pelvis length is the hip-centre distance
  // Soft tissue moves the markers against the bone: the thesis saw δmax ≈ 4 cm (hip),
  // 3 cm (knee), 2 cm (ankle); allow half as much again.
  for (const JointCalibration& c : r.joints) {
    const double limit = c.name.find("Hip") != std::string::npos ? 0.06 : c.name.find("Knee") != std::string::npos ? 0.045 : 0.03;
    EXPECT_LT(c.delta_max_m, limit) << c.name;
  }
  // Measured δmax: hips 46 / 39 mm, knees 17 / 13 mm, ankles 8 / 6 mm.
  // The refinement fits the calibration frames better than the per-joint solution
  // (measured 4.3 → 3.5 mm RMS).
  EXPECT_TRUE(r.refinement.ran);
  EXPECT_LT(r.refinement.rms_position_after_m, r.refinement.rms_position_before_m);
  EXPECT_LT(r.refinement.rms_position_after_m, 0.005);
}

TEST(RealFunctionalCalibration, CalibratedModelTracksTheReferencePostureAndAKneeExercise) {
  KINEFIT_REQUIRE_SHARED(SharedData(kDir + kExercises[0]));
  const Session& s = Calibrated();
  struct Expected {
    const char* trial;
    std::size_t frames;
    double mean_rms_m, worst_rms_m, worst_max_m;
  };
  // Measured per-frame RMS (32 markers): posture 2.1 mm mean, 2.2 mm worst, largest
  // single error 4.4 mm; knee exercise (≈ 140° of flexion, soft tissue sliding over the
  // knee) 4.1 mm mean, 8.4 mm worst, largest 23 mm.
  for (const Expected& x : {Expected{"anatomical_posture.c3d", 122, 0.003, 0.003, 0.006},
                            Expected{"Test_func_lknee.c3d", 216, 0.005, 0.010, 0.030}}) {
    const TrackingResult r = Track(s.calibration.model, testing::Mapped(kDir + x.trial, s.map), {});
    testing::MaybeWriteOutputs(std::string("functional-") + x.trial, s.calibration.model, r);
    const testing::FrameErrors e = testing::PositionErrors(r);
    SCOPED_TRACE(fmt::format("{}: mean RMS {:.2f} mm, worst RMS {:.2f} mm, worst max {:.2f} mm", x.trial, e.MeanRms() * 1e3,
                             e.WorstRms() * 1e3, e.WorstMax() * 1e3));
    EXPECT_EQ(r.failed_frames, 0);
    EXPECT_EQ(e.rms_m.size(), x.frames);
    EXPECT_LT(e.MeanRms(), x.mean_rms_m);
    EXPECT_LT(e.WorstRms(), x.worst_rms_m);
    EXPECT_LT(e.WorstMax(), x.worst_max_m);
  }
}

}  // namespace
}  // namespace kinefit
