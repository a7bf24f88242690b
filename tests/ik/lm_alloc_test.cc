// LmSolver::Solve must not allocate (FrameSolver's contract; issue 11): every buffer is
// sized in the constructor, on the thesis's model and on one with every joint type,
// couplers, a locked coordinate, hard and soft locks, bounds and the prior.
#include <gtest/gtest.h>

#include "general_model.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"
#include "malloc_counter.h"

namespace kinefit {
namespace {

#if !KINEFIT_COUNT_MALLOC
#define SKIP_UNLESS_COUNTING() GTEST_SKIP() << "malloc cannot be counted under AddressSanitizer"
#else
#define SKIP_UNLESS_COUNTING() (void)0
#endif

TEST(LmSolverAllocation, ThesisModelWithNoiseLocksAndDropouts) {
  SKIP_UNLESS_COUNTING();
  ASSERT_GT(CountAllocations([] { Eigen::VectorXd v(100); v.setZero(); }), 0);  // the counter sees Eigen
  LockSpec lock;
  lock.joint = "LKnee";
  lock.axis = 3;
  lock.mode = "hard";
  const Model model = WithLocks(LoadModel("lower-limb", "v1-markers"), {lock});
  SynthOptions so;
  so.noise_position_m = 1e-3;
  so.dropouts.push_back({"LThigh1", 0.2, 0.6});
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), so);
  LmOptions o;
  o.robust_loss = RobustLoss::kHuber;
  LmSolver solver(model, o);
  State state = StateFromCurves(model, data.truth, 0);
  std::vector<Pose> X(model.segments().size());
  std::vector<Sample> samples(model.sensors().size());
  long allocations = 0;
  int iterations = 0;
  for (std::size_t f = 0; f < 60; ++f) {
    for (std::size_t s = 0; s < samples.size(); ++s) samples[s] = data.measurements.at(f, s);
    allocations += CountAllocations([&] { iterations += solver.Solve({data.measurements.time_s[f], samples}, state, X).iterations; });
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(iterations, 60);  // the loop really ran
}

TEST(LmSolverAllocation, GeneralModelWithCouplerLocksAndBounds) {
  SKIP_UNLESS_COUNTING();
  ModelSpec spec = ParseModelYaml(testing::WithMarkers(testing::kAllJoints), "all-joints.yaml");
  LockSpec soft, hard;
  soft.coordinate = "uni_1";
  hard.coordinate = "slide_1";
  hard.mode = "hard";
  spec.locks = {soft, hard};
  for (JointSpec& j : spec.joints) {
    if (j.name == "pin") j.coordinates[0].clamped = true, j.coordinates[0].range_max = 0.05;
  }
  const Model m = BuildModel(spec);
  LmOptions o;
  o.prior_always = true;
  LmSolver solver(m, o);
  std::mt19937 rng(1);
  State state = testing::RandomState(m, rng);
  std::vector<Pose> X(m.segments().size());
  KinematicsData d(m);
  std::vector<Sample> samples(m.sensors().size());
  long allocations = 0;
  int iterations = 0;
  for (int f = 0; f < 20; ++f) {
    const State truth = testing::RandomState(m, rng);
    CalcForwardKinematics(m, truth, d);
    for (std::size_t i = 0; i < samples.size(); ++i) samples[i].p_world = SensorPose(m, d, static_cast<int>(i)).p;
    samples[3].quality = f % 2 ? 0.0 : 1.0;  // dropouts switch the prior's path on and off
    allocations += CountAllocations([&] { iterations += solver.Solve({0.01 * f, samples}, state, X).iterations; });
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(iterations, 20);
}

}  // namespace
}  // namespace kinefit
