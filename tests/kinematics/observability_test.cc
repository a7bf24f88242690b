#include "kinefit/kinematics/observability.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "general_model.h"
#include "random_tree_model.h"
#include "kinefit/model/model_file.h"

namespace kinefit {
namespace {

using ::testing::HasSubstr;

TEST(Observability, BuiltinSetsAreObservable) {
  for (const char* set : {"v1-markers", "v2-combined", "v2-orientation"}) {
    const Model m = LoadModel("lower-limb", set);
    const ObservabilityReport r = CheckObservability(m);
    EXPECT_TRUE(r.AllObservable()) << set << ": " << (r.unobserved.empty() ? "" : r.unobserved[0].message);
    EXPECT_EQ(r.rank, 24) << set;
  }
}

std::vector<bool> Without(const Model& m, std::initializer_list<const char*> names) {
  std::vector<bool> present(m.sensors().size(), true);
  for (const char* n : names) present[m.FindSensor(n)] = false;
  return present;
}

TEST(Observability, MissingFootMarkerNamesTheFootAndALock) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const ObservabilityReport r = CheckObservability(m, Without(m, {"LFoot2"}));
  ASSERT_EQ(r.unobserved.size(), 1u);
  EXPECT_EQ(r.unobserved[0].segment, m.FindSegment("LFoot"));
  EXPECT_EQ(r.unobserved[0].joint, m.FindJoint("LAnkle"));
  EXPECT_THAT(r.unobserved[0].message, HasSubstr("--lock LAnkle:"));
  EXPECT_FALSE(r.segment_observable[m.FindSegment("LFoot")]);
  EXPECT_TRUE(r.segment_observable[m.FindSegment("RFoot")]);
  EXPECT_EQ(r.rank, 23);
}

TEST(Observability, MissingShankMarkersAreFixedByKneeLocks) {
  // Both LLowerLeg markers gone: the shank's long-axis rotation and the knee's other
  // axes are only seen through the foot; the thesis locked knee axes 2 and 3.
  const Model m = LoadModel("lower-limb", "v1-markers");
  const auto present = Without(m, {"LLowerLeg1", "LLowerLeg2"});
  EXPECT_FALSE(CheckObservability(m, present).AllObservable());
  const Model locked = WithLocks(m, {LockSpec{"LKnee", 2}, LockSpec{"LKnee", 3}});
  const ObservabilityReport r = CheckObservability(locked, present);
  EXPECT_TRUE(r.AllObservable()) << (r.unobserved.empty() ? "" : r.unobserved[0].message);
}

TEST(Observability, OrientationSensorsAloneLeaveTheRootPositionFree) {
  const Model base = LoadModel("lower-limb", "v2-orientation");
  std::vector<SensorSpec> sensors = ToSpec(base).sensors;
  for (auto& s : sensors) s.kind = "orientation";
  const Model m = WithSensors(base, sensors);
  const ObservabilityReport r = CheckObservability(m);
  ASSERT_EQ(r.unobserved.size(), 3u);
  for (const auto& u : r.unobserved) {
    EXPECT_EQ(u.joint, -1);
    EXPECT_THAT(u.message, HasSubstr("translation"));
  }
}

TEST(Observability, ThighWithoutMarkersIsReported) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const ObservabilityReport r = CheckObservability(m, Without(m, {"LThigh1", "LThigh2"}));
  EXPECT_FALSE(r.AllObservable());
  EXPECT_FALSE(r.segment_observable[m.FindSegment("LThigh")]);
}


// The small chain and the 400-segment one (1203 DOF) give the same answer: all
// observable; without the last segment's markers, exactly that segment's three rotations
// are free.
TEST(Observability, LongChainsAreJudgedAsShortOnes) {
  for (const int n : {6, 400}) {
    SCOPED_TRACE(n);
    const Model m = testing::ChainModel(n);
    ObservabilityReport r = CheckObservability(m);
    EXPECT_EQ(r.num_dof, 6 + 3 * (n - 1));
    EXPECT_EQ(r.rank, r.num_dof);
    EXPECT_TRUE(r.AllObservable());
    const std::string tip = std::to_string(n - 1);
    const std::string a = "a" + tip, b = "b" + tip;
    r = CheckObservability(m, Without(m, {a.c_str(), b.c_str()}));
    EXPECT_EQ(r.rank, r.num_dof - 3);
    ASSERT_FALSE(r.unobserved.empty());
    for (const UnobservedDof& u : r.unobserved) EXPECT_EQ(u.segment, n - 1) << u.message;
    for (int s = 0; s < n; ++s) EXPECT_EQ(r.segment_observable[static_cast<std::size_t>(s)], s != n - 1) << s;
  }
}

// The tree form against the dense rank test it replaced: the same rank, the same segments,
// the same unobserved (segment, joint, axis) entries in the same order, on random trees of
// every joint type with every sensor mix, with locks, locked coordinates and couplers, and
// with random sensors missing (which makes many of them unobservable).
void ExpectSameAsDense(const Model& m, const std::vector<bool>& present, int* unobservable) {
  const ObservabilityReport tree = CheckObservability(m, present);
  const ObservabilityReport dense = CheckObservabilityDense(m, present);
  EXPECT_EQ(tree.num_dof, dense.num_dof);
  ASSERT_EQ(tree.rank, dense.rank);
  EXPECT_EQ(tree.segment_observable, dense.segment_observable);
  ASSERT_EQ(tree.unobserved.size(), dense.unobserved.size());
  for (std::size_t i = 0; i < tree.unobserved.size(); ++i) {
    EXPECT_EQ(tree.unobserved[i].segment, dense.unobserved[i].segment) << dense.unobserved[i].message;
    EXPECT_EQ(tree.unobserved[i].joint, dense.unobserved[i].joint) << dense.unobserved[i].message;
    EXPECT_EQ(tree.unobserved[i].axis, dense.unobserved[i].axis) << dense.unobserved[i].message;
  }
  *unobservable += dense.AllObservable() ? 0 : 1;
}

TEST(Observability, TreeFormEqualsDenseRankTestOnRandomModels) {
  std::mt19937 rng(20);
  int cases = 0, unobservable = 0;
  for (const testing::SensorMix mix : {testing::SensorMix::kMarkers, testing::SensorMix::kOrientations, testing::SensorMix::kMixed}) {
    for (int trial = 0; trial < 40; ++trial) {
      testing::RandomTreeOptions o;
      o.segments = 2 + trial % 12;
      o.sensors = mix;
      o.min_sensors_per_segment = trial % 2 == 0 ? 2 : 0;
      o.max_sensors_per_segment = 1 + trial % 4;
      o.locks = trial % 3 != 0;
      o.couplers = trial % 4 == 1;
      o.ball_only = trial % 5 == 4;
      const Model m = testing::RandomTreeModel(rng, o);
      SCOPED_TRACE(::testing::Message() << "mix " << static_cast<int>(mix) << " trial " << trial);
      ExpectSameAsDense(m, {}, &unobservable);
      std::vector<bool> present(m.sensors().size());
      for (std::size_t s = 0; s < present.size(); ++s) present[s] = rng() % 3 != 0;
      ExpectSameAsDense(m, present, &unobservable);
      cases += 2;
    }
  }
  // Both outcomes are exercised, not just one.
  EXPECT_GT(unobservable, cases / 5);
  EXPECT_LT(unobservable, cases - cases / 10);
}

TEST(Observability, TreeFormEqualsDenseOnTheBuiltinAndAllJointModels) {
  int unobservable = 0;
  const Model all = testing::AllJoints();
  ExpectSameAsDense(all, {}, &unobservable);
  std::vector<bool> present(all.sensors().size(), true);
  for (const char* s : {"s8_m0", "s8_m1", "s8_m2"}) present[static_cast<std::size_t>(all.FindSensor(s))] = false;
  ExpectSameAsDense(all, present, &unobservable);
  const Model m = LoadModel("lower-limb", "v1-markers");
  ExpectSameAsDense(m, Without(m, {"LLowerLeg1", "LLowerLeg2"}), &unobservable);
  ExpectSameAsDense(m, Without(m, {"LFoot2"}), &unobservable);
  EXPECT_EQ(unobservable, 3);
}

}  // namespace
}  // namespace kinefit
