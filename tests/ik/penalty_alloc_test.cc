// PenaltySolver::Solve must not allocate (FrameSolver's contract; issue 4): every
// buffer is sized in the constructor. Allocations are counted by malloc_counter.h.
#include <gtest/gtest.h>

#include "kinefit/ik/penalty_solver.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"

#include "malloc_counter.h"

namespace kinefit {
namespace {

TEST(PenaltySolverAllocation, CounterSeesEigenAndNewAllocations) {
#if !KINEFIT_COUNT_MALLOC
  GTEST_SKIP() << "malloc cannot be counted under AddressSanitizer";
#else
  g_allocations = 0;
  g_counting = true;
  Eigen::VectorXd v(100);
  auto* p = new std::vector<double>(100);
  g_counting = false;
  v.setZero();
  delete p;
  EXPECT_GE(g_allocations.load(), 3);  // Eigen's buffer, the vector object, its buffer
#endif
}

TEST(PenaltySolverAllocation, SolveDoesNotAllocate) {
#if !KINEFIT_COUNT_MALLOC
  GTEST_SKIP() << "malloc cannot be counted under AddressSanitizer";
#else
  // Both modes, noisy data, locks active, a misplaced sensor: every code path of a frame
  // (line search, rejected trust-region steps, re-seeding from a foreign State).
  LockSpec lock;
  lock.joint = "LKnee";
  lock.axis = 3;
  const Model model = WithLocks(LoadModel("lower-limb", "v2-combined"), {lock});
  SynthOptions so;
  so.noise_position_m = 1e-3;
  so.noise_orientation_rad = 0.01;
  so.misplacements.push_back({"LFoot", Vec3(0.0, 0.0, 0.03), Vec3::Zero()});
  const SynthResult data = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), so);
  const std::size_t ns = model.sensors().size();
  for (bool faithful : {true, false}) {
    PenaltyOptions o;
    o.faithful = faithful;
    PenaltySolver solver(model, o);
    State state = StateFromCurves(model, data.truth, 0);
    const State foreign = StateFromCurves(model, data.truth, 40);
    std::vector<Pose> X(model.segments().size());
    std::vector<Sample> samples(ns);
    long allocations = 0;
    int iterations = 0;
    for (std::size_t f = 0; f < 60; ++f) {
      for (std::size_t s = 0; s < ns; ++s) samples[s] = data.measurements.at(f, s);
      if (f == 30) state = foreign;  // forces a re-seed inside Solve
      g_allocations = 0;
      g_counting = true;
      const FrameReport r = solver.Solve({data.measurements.time_s[f], samples}, state, X);
      g_counting = false;
      allocations += g_allocations;
      iterations += r.iterations;
    }
    EXPECT_EQ(allocations, 0) << (faithful ? "faithful" : "robust");
    EXPECT_GT(iterations, 60);  // the loop really ran
  }
#endif
}

}  // namespace
}  // namespace kinefit
