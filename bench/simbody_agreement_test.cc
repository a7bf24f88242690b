// Simbody's Assembler and kinefit's LmSolver must find the same postures (issue 8), or the
// benchmark's ratios compare different problems. Compared in one convention: segment
// poses in the world (R_world_segment, origin), never raw coordinates (Simbody's Assembler
// works in Euler angles, kinefit on SO(3)).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "bench_scenarios.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/model/model_spec.h"
#include "simbody_baseline.h"

namespace kinefit::bench {
namespace {

// The agreement runs use the benchmark's matched accuracy (simbody_baseline.h): there the
// Assembler is within 1e-5 rad of the optimum, so the tolerances below have a margin.
constexpr double kAccuracy = kMatchedAccuracy;

struct Agreement {
  double max_angle_rad = 0.0;  // max over frames and segments of angle(R_lmᵀ R_simbody)
  double max_position_m = 0.0;  // max over frames and segments of |p_lm − p_simbody|
  double lm_rms_m = 0.0, simbody_rms_m = 0.0;  // marker RMS over the trial
};

Agreement Compare(const Scenario& sc, double accuracy) {
  LmSolver lm(sc.model, {});
  SimbodyBaselineOptions so;
  so.accuracy = accuracy;
  SimbodyBaseline simbody(sc.model, so);
  State state = sc.initial;
  lm.Reset(state);
  simbody.Reset(sc.initial);
  const std::size_t n = sc.model.segments().size();
  std::vector<Pose> X_lm(n), X_sb(n);
  Agreement a;
  Residuals r_lm, r_sb;
  for (std::size_t f = 0; f < sc.frames.size(); ++f) {
    const double t = sc.data.measurements.time_s[f];
    lm.Solve({t, sc.frames[f]}, state, X_lm);
    simbody.Solve(t, sc.frames[f], X_sb);
    for (std::size_t s = 0; s < n; ++s) {
      a.max_angle_rad = std::max(a.max_angle_rad, LogSO3(X_lm[s].R.transpose() * X_sb[s].R).norm());
      a.max_position_m = std::max(a.max_position_m, (X_lm[s].p - X_sb[s].p).norm());
    }
    r_lm.Add(FrameResiduals(sc.model, sc.frames[f], X_lm));
    r_sb.Add(FrameResiduals(sc.model, sc.frames[f], X_sb));
  }
  a.lm_rms_m = r_lm.position_rms_m();
  a.simbody_rms_m = r_sb.position_rms_m();
  return a;
}

void Report(const Agreement& a) {
  std::printf("max segment angle difference %.3g rad, max origin difference %.3g m, marker RMS lm %.3g m, simbody %.3g m\n",
              a.max_angle_rad, a.max_position_m, a.lm_rms_m, a.simbody_rms_m);
  ::testing::Test::RecordProperty("max_angle_rad", std::to_string(a.max_angle_rad));
  ::testing::Test::RecordProperty("max_position_m", std::to_string(a.max_position_m));
}

// Tolerances. Both solvers minimise the same cost, so they differ by their remaining
// convergence errors only: kinefit's LM leaves ≈ 1e-9 rad (quadratic convergence past its
// 1e-5 step tolerance), the Assembler at the matched accuracy ≤ 1e-5 rad by construction
// of kMatchedAccuracy (≈ 1e-6 measured). 1e-4 rad (0.006°) is 10× that bound, and 1e-4 m
// is 1e-5 rad over a 1 m lever, times 10. A wrong frame or sensor convention, or a wrong
// orientation/position weight ratio, moves postures by 1e-2 rad and millimetres to
// centimetres (checked by hand by breaking each), so these tests can fail.
constexpr double kAngleTol = 1e-4, kPositionTol = 1e-4;

TEST(SimbodyAgreement, Variant1MarkersSitDown) {
  const Agreement a = Compare(MakeScenario("lower-limb", "v1-markers", 0.0, 0.0), kAccuracy);
  Report(a);
  EXPECT_LT(a.max_angle_rad, kAngleTol);
  EXPECT_LT(a.max_position_m, kPositionTol);
  EXPECT_LT(a.simbody_rms_m, 1e-6);  // both reach (near) zero residual
  EXPECT_LT(a.lm_rms_m, 1e-6);
}

TEST(SimbodyAgreement, Variant2CombinedSitDown) {
  const Agreement a = Compare(MakeScenario("lower-limb", "v2-combined", 0.0, 0.0), kAccuracy);
  Report(a);
  EXPECT_LT(a.max_angle_rad, kAngleTol);
  EXPECT_LT(a.max_position_m, kPositionTol);
  EXPECT_LT(a.simbody_rms_m, 1e-6);
  EXPECT_LT(a.lm_rms_m, 1e-6);
}

// Non-identity joint frames on both sides (the built-in models have identity child
// frames, which would hide a swapped X_child_jointC / its inverse) and rotated sensors.
TEST(SimbodyAgreement, RotatedJointFrames) {
  ModelSpec spec = ToSpec(LoadModel("lower-limb", "v2-combined"));
  for (std::size_t k = 0; k < spec.joints.size(); ++k) {
    JointSpec& j = spec.joints[k];
    const double a = 0.2 + 0.1 * static_cast<double>(k);
    j.X_parent_jointP.R = ExpSO3(Vec3(a, -0.5 * a, 0.3));
    j.X_child_jointC.R = ExpSO3(Vec3(-0.4, a, 0.2 * a));
    j.X_child_jointC.p = Vec3(0.01, -0.02, 0.03);
  }
  const Agreement a = Compare(MakeScenario(BuildModel(spec), 0.0, 0.0), kAccuracy);
  Report(a);
  EXPECT_LT(a.max_angle_rad, kAngleTol);
  EXPECT_LT(a.max_position_m, kPositionTol);
}

// Noisy variant 2: the optimum now has a residual and depends on how orientation is
// weighed against position, so agreement here checks that the Assembler's goal weights
// reproduce kinefit's cost (σp = 1 mm, σo = 1°): twice the orientation weight already
// moves segments by ≈ 0.01 rad.
TEST(SimbodyAgreement, Variant2NoisyWeightsMatch) {
  const Agreement a = Compare(MakeScenario("lower-limb", "v2-combined", 1e-3, 0.5 * M_PI / 180.0), kAccuracy);
  Report(a);
  EXPECT_LT(a.max_angle_rad, kAngleTol);
  EXPECT_LT(a.max_position_m, kPositionTol);
  EXPECT_LT(a.simbody_rms_m, a.lm_rms_m * 1.01);  // same optimum, same residual
}

}  // namespace
}  // namespace kinefit::bench
