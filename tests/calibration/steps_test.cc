// The steps of Calibrate (steps.h), each on its own.
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/calibration/steps.h"
#include "kinefit/common/error.h"

namespace kinefit::test {
namespace {

struct Prepared {
  Model generic = Generic("v3-clusters");
  VirtualSession v;
  CalibrationResult res;
  std::vector<calib::ExerciseSamples> ex;
  calib::ReferencePosture ref;
};

Prepared Prepare(const SynthOptions& so = {}) {
  Prepared p;
  p.v = Record(Subject("v3-clusters"), ThreeExercises(), so);
  CalibrationOptions o;
  o.exercise_names = p.v.names;
  p.ex = calib::MapExercises(p.generic, p.v.exercises, o, &p.res);
  p.ref = calib::AverageReferencePosture(p.generic, p.ex[0], o, &p.res);
  return p;
}

TEST(Steps, MapExercisesNamesUnknownColumns) {
  Prepared p;
  VirtualSession v = Record(Subject("v3-clusters"), std::vector<std::string>{"calib-hips"}, {});
  v.exercises[0].sensor_names[0] = "Extra";  // a column the model does not have
  CalibrationOptions o;
  const auto ex = calib::MapExercises(p.generic, v.exercises, o, &p.res);
  ASSERT_EQ(ex.size(), 1u);
  EXPECT_EQ(p.res.exercises[0].unknown_sensors, std::vector<std::string>{"Extra"});
  EXPECT_EQ(p.res.exercises[0].sensors_matched, 20);
  bool never_seen = false;
  for (const std::string& w : p.res.warnings) never_seen = never_seen || w.find("sensor Pelvis1 is in the model but has no valid sample") == 0;
  EXPECT_TRUE(never_seen);
}

TEST(Steps, ReferencePostureIsTheStillMeanAndSaysWhenItMoved) {
  const Prepared p = Prepare();
  EXPECT_TRUE(p.ref.still);
  EXPECT_EQ(p.ref.frames.size(), 26u);  // 0–0.5 s at 50 Hz
  const int s = p.generic.FindSensor("LThigh2");
  EXPECT_LT((p.ref.samples[s].p_world - p.v.exercises[0].at(0, s).p_world).norm(), 1e-12);  // exact data, standing
  CalibrationOptions o;
  o.reference_begin_s = 3.0;  // in the middle of the hip star
  CalibrationResult r;
  r.exercises = p.res.exercises;
  EXPECT_FALSE(calib::AverageReferencePosture(p.generic, p.ex[0], o, &r).still);
}

TEST(Steps, ClusterLayoutsComeFromTheReferencePostureForEveryFile) {
  const Prepared p = Prepare();
  std::vector<std::string> warnings;
  const auto src = calib::ChoosePoseSources(p.generic, p.ref.samples, &warnings);
  const int g = p.generic.FindSegment("LThigh");
  ASSERT_EQ(src[g].kind, calib::SourceKind::kCluster);
  Vec3 centroid = Vec3::Zero();
  for (int s : src[g].markers) centroid += p.ref.samples[s].p_world / 3.0;
  for (std::size_t k = 0; k < src[g].markers.size(); ++k) {
    EXPECT_LT((src[g].p_cluster[k] - (p.ref.samples[src[g].markers[k]].p_world - centroid)).norm(), 1e-15);
  }
  // In another file (the knee exercise) the source pose is the rigid motion of that same
  // layout: every marker where the pose puts the layout.
  const calib::SourcePoses poses = calib::CalcAllSourcePoses(src, p.ex, p.ref, 0);
  const std::size_t f = 150;
  ASSERT_GT(poses.quality(1, f, g), 0.0);
  for (std::size_t k = 0; k < src[g].markers.size(); ++k) {
    EXPECT_LT((poses.pose(1, f, g) * src[g].p_cluster[k] - p.ex[1].frame(f)[src[g].markers[k]].p_world).norm(), 1e-9);
  }
}

TEST(Steps, InformativeFramesAreTheUnionOverJoints) {
  std::vector<calib::JointWork> jw(2);
  jw[0].kept = {{0, 5, 9}, {}};
  jw[1].kept = {{5, 7}, {2}};
  calib::ExerciseSamples a, b;
  a.time_s.assign(10, 0.0);
  b.time_s.assign(3, 0.0);
  const auto picks = calib::InformativeFrames(jw, {a, b});
  const std::vector<std::pair<std::size_t, std::size_t>> expected{{0, 0}, {0, 5}, {0, 7}, {0, 9}, {1, 2}};
  EXPECT_EQ(picks, expected);
}

TEST(Steps, HeldInRefinement) {
  CalibrationOptions o;
  calib::JointWork ball, hinge, given, unlocated;
  ball.located = hinge.located = given.located = true;
  hinge.hinge = true;
  given.given = true;
  EXPECT_TRUE(calib::HeldInRefinement(ball, o));
  EXPECT_FALSE(calib::HeldInRefinement(hinge, o));  // free along the axis, held by the hinge rule
  EXPECT_TRUE(calib::HeldInRefinement(given, o));
  EXPECT_FALSE(calib::HeldInRefinement(unlocated, o));
  o.refine_centres = true;
  EXPECT_FALSE(calib::HeldInRefinement(ball, o));
  EXPECT_TRUE(calib::HeldInRefinement(given, o));
}

TEST(Steps, CropToTimeRange) {
  Prepared p = Prepare();
  calib::ExerciseSamples e = p.ex[0];
  calib::CropToTimeRange({1.0, 2.0}, &e);
  EXPECT_EQ(e.num_frames(), 51u);
  EXPECT_DOUBLE_EQ(e.time_s.front(), 1.0);
  EXPECT_EQ(e.samples.size(), 51u * e.num_sensors);
  EXPECT_THROW(calib::CropToTimeRange({100.0, 101.0}, &e), InputError);
}

TEST(Steps, DeformedClusterFramesAreFoundAndDropped) {
  Prepared p = Prepare();
  std::vector<std::string> warnings;
  const auto src = calib::ChoosePoseSources(p.generic, p.ref.samples, &warnings);
  // Frames 100–109 of the hip exercise: one thigh marker 6 cm off.
  const int s = p.generic.FindSensor("RThigh2");
  for (std::size_t f = 100; f < 110; ++f) p.ex[0].samples[f * p.ex[0].num_sensors + s].p_world.z() += 0.06;
  calib::SourcePoses poses = calib::CalcAllSourcePoses(src, p.ex, p.ref, 0);
  const auto found = calib::DropDeformedClusterFrames(p.generic, src, p.ex, 0.05, &poses);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(p.generic.segments()[found[0].segment].name, "RThigh");
  EXPECT_EQ(found[0].frames, 10);
  EXPECT_DOUBLE_EQ(found[0].first_s, 2.0);
  EXPECT_NE(found[0].pair.find("RThigh2"), std::string::npos);
  EXPECT_EQ(poses.quality(0, 105, found[0].segment), 0.0);
  EXPECT_GT(poses.quality(0, 110, found[0].segment), 0.0);
}

}  // namespace
}  // namespace kinefit::test
