// The O(n) tree step (ik/tree_step.h) against LmSolver's dense step: the same step to
// 1e-10 relative on random tree models of every joint type, with hard and soft locks,
// locked coordinates, active bounds, the prior and every damping; couplers fall back to the
// dense path. Whole solves reach the same posture, a 200-segment chain is recovered exactly
// from consistent data, and the tree path does not allocate.
#include <gtest/gtest.h>

#include <climits>
#include <random>

#include "general_model.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/observability.h"
#include "malloc_counter.h"
#include "random_tree_model.h"

namespace kinefit {
namespace {

// Every sensor's pose at `truth`, positions with `noise_m` (uniform, per axis).
std::vector<Sample> Targets(const Model& m, const State& truth, double noise_m, std::mt19937& rng) {
  KinematicsData kd(m);
  CalcForwardKinematics(m, truth, kd);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Sample> samples(m.sensors().size());
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const Pose X = SensorPose(m, kd, static_cast<int>(s));
    samples[s].p_world = X.p + noise_m * Vec3(u(rng), u(rng), u(rng));
    samples[s].R_world = X.R * ExpSO3(10.0 * noise_m * Vec3(u(rng), u(rng), u(rng)));
  }
  return samples;
}

State Perturbed(const Model& m, const State& s, double size, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-size, size);
  Eigen::VectorXd dq(m.num_dof());
  for (Eigen::Index i = 0; i < dq.size(); ++i) dq(i) = u(rng);
  State out = s;
  Integrate(m, dq, out);
  return out;
}

double MaxDifference(const Model& m, const State& a, const State& b) {
  Eigen::VectorXd d(m.num_dof());
  Difference(m, a, b, d);
  return d.cwiseAbs().maxCoeff();
}

LmOptions Mode(bool tree) {
  LmOptions o;
  o.tree_step_min_dof = tree ? 0 : INT_MAX;
  o.extrapolate = false;
  return o;
}

TEST(TreeStep, OneStepEqualsTheDenseStepOnRandomModels) {
  std::mt19937 rng(6);
  int moved = 0, cases = 0, num_observable = 0;
  for (int trial = 0; trial < 48; ++trial) {
    testing::RandomTreeOptions o;
    o.segments = 2 + trial % 14;
    o.min_sensors_per_segment = trial % 3 == 0 ? 0 : 2;
    o.max_sensors_per_segment = 2 + trial % 3;
    o.locks = trial % 2 == 0;
    o.couplers = trial % 8 == 3;  // the dense fallback must give the same answer
    o.ball_only = trial % 6 == 5;
    const Model m = testing::RandomTreeModel(rng, o);
    const State truth = testing::RandomState(m, rng);
    std::vector<Sample> samples = Targets(m, truth, trial % 3 == 0 ? 0.0 : 2e-3, rng);
    if (trial % 4 == 1) samples[rng() % samples.size()].quality = 0.0;  // the prior is on
    if (trial % 5 == 2) samples[rng() % samples.size()].quality = 0.4;
    std::vector<double> lock_values(m.locks().size(), 0.05);
    const State start = Perturbed(m, truth, 0.1, rng);
    std::vector<bool> present(samples.size());
    for (std::size_t k = 0; k < samples.size(); ++k) present[k] = samples[k].valid();
    const bool observable = CheckObservability(m, present).AllObservable();
    num_observable += observable ? 1 : 0;
    for (const double mu : {1e-6, 1e-2, 3.0}) {
      // With μ = 1e-6 an unobserved DOF's damping is 1e-15 of the largest curvature: at
      // that condition number no two solvers agree, so only observable models are held
      // to it; every model at the larger dampings.
      if (!observable && mu < 1e-3) continue;
      SCOPED_TRACE(::testing::Message() << "trial " << trial << " dof " << m.num_dof() << " mu " << mu << " observable " << observable);
      LmOptions od = Mode(false), ot = Mode(true);
      od.max_iterations = ot.max_iterations = 1 + trial % 2;
      od.initial_damping = ot.initial_damping = mu;
      LmSolver dense(m, od), tree(m, ot);
      State sd = start, st = start;
      std::vector<Pose> X(m.segments().size());
      const FrameTargets targets{0.0, samples, lock_values};
      const FrameReport rd = dense.Solve(targets, sd, X);
      const FrameReport rt = tree.Solve(targets, st, X);
      const double step = MaxDifference(m, start, sd);
      EXPECT_LE(MaxDifference(m, sd, st), 1e-10 * std::max(step, 1e-3));
      EXPECT_NEAR(rt.cost, rd.cost, 1e-10 * std::max(rd.cost, 1.0));
      EXPECT_NEAR(rt.final_f_norm, rd.final_f_norm, 1e-8 * std::max(rd.final_f_norm, 1.0));
      EXPECT_EQ(rt.iterations, rd.iterations);
      moved += step > 1e-6 ? 1 : 0;
      ++cases;
    }
  }
  EXPECT_GT(moved, cases * 3 / 4);  // the steps were taken, not rejected
  EXPECT_GT(num_observable, 16);
  EXPECT_LT(num_observable, 44);
}

TEST(TreeStep, NoisyTrackingReachesTheDensePosture) {
  std::mt19937 rng(61);
  int num_observable = 0;
  for (int trial = 0; trial < 8; ++trial) {
    testing::RandomTreeOptions o;
    o.segments = 6 + 3 * trial;
    o.min_sensors_per_segment = 2;
    o.max_sensors_per_segment = 3;
    o.locks = trial % 2 == 1;
    const Model m = testing::RandomTreeModel(rng, o);
    if (!CheckObservability(m).AllObservable()) continue;  // an unobserved DOF may end anywhere
    ++num_observable;
    State truth = testing::RandomState(m, rng);
    const LmOptions od = Mode(false), ot = Mode(true);
    LmSolver dense(m, od), tree(m, ot);
    State sd = Perturbed(m, truth, 0.05, rng), st = sd;
    std::vector<Pose> X(m.segments().size());
    for (int f = 0; f < 5; ++f) {
      SCOPED_TRACE(::testing::Message() << "trial " << trial << " frame " << f);
      truth = Perturbed(m, truth, 0.02, rng);
      const std::vector<Sample> samples = Targets(m, truth, 1e-3, rng);
      const FrameReport rd = dense.Solve({0.01 * f, samples}, sd, X);
      const FrameReport rt = tree.Solve({0.01 * f, samples}, st, X);
      // Both stop within the solver's own tolerance of the optimum (step_tolerance 1e-5,
      // linear convergence by ≈ 0.1 on noisy data: ≈ 1e-6), where the cost is flat.
      EXPECT_EQ(rt.termination, rd.termination);
      EXPECT_LE(MaxDifference(m, sd, st), 1e-6);
      EXPECT_NEAR(rt.cost, rd.cost, 1e-9 * rd.cost);
    }
  }
  EXPECT_GE(num_observable, 4);
}

// 200 segments, 603 DOF: the default options take the tree step (≥ tree_step_min_dof).
TEST(TreeStep, RecoversA200SegmentChainExactly) {
  const Model m = testing::ChainModel(200);
  ASSERT_GE(m.num_dof(), LmOptions{}.tree_step_min_dof);
  std::mt19937 rng(200);
  State truth = State::Reference(m);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (Mat3& R : truth.R_jointP_jointC) R = ExpSO3(Vec3(u(rng), u(rng), u(rng)));
  SetRootPose(m, {ExpSO3(Vec3(0.1, 0.2, -0.3)), Vec3(0.2, -0.1, 1.6)}, truth);
  const std::vector<Sample> samples = Targets(m, truth, 0.0, rng);
  LmSolver solver(m, LmOptions{});
  State state = Perturbed(m, truth, 0.005, rng);
  std::vector<Pose> X(m.segments().size());
  const FrameReport r = solver.Solve({0.0, samples}, state, X);
  EXPECT_EQ(r.termination, Termination::kConverged);
  EXPECT_LT(r.max_position_error_m, 1e-9);
  EXPECT_LT(MaxDifference(m, truth, state), 1e-7);
}

TEST(TreeStep, DoesNotAllocate) {
#if !KINEFIT_COUNT_MALLOC
  GTEST_SKIP() << "malloc cannot be counted under AddressSanitizer";
#endif
  std::mt19937 rng(7);
  testing::RandomTreeOptions o;
  o.segments = 12;
  o.max_sensors_per_segment = 3;
  o.locks = true;
  const Model m = testing::RandomTreeModel(rng, o);
  State truth = testing::RandomState(m, rng);
  LmSolver solver(m, Mode(true));
  State state = Perturbed(m, truth, 0.05, rng);
  std::vector<Pose> X(m.segments().size());
  long allocations = 0;
  int iterations = 0;
  for (int f = 0; f < 10; ++f) {
    truth = Perturbed(m, truth, 0.02, rng);
    std::vector<Sample> samples = Targets(m, truth, 1e-3, rng);
    if (f % 3 == 1) samples[0].quality = 0.0;
    allocations += CountAllocations([&] { iterations += solver.Solve({0.01 * f, samples}, state, X).iterations; });
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(iterations, 10);
}

}  // namespace
}  // namespace kinefit
