// Simbody's Assembler and kinefit's LmSolver must find the same postures (issue 8), or the
// benchmark's ratios compare different problems. Compared in one convention: segment
// poses in the world (R_world_segment, origin), never raw coordinates (Simbody's Assembler
// works in Euler angles, kinefit on SO(3)).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>

#include "bench_scenarios.h"
#include "general_model.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/model/model_spec.h"
#include "kinefit/math/units.h"
#include "simbody_baseline.h"

namespace kinefit::bench {
namespace {

// The agreement runs use the benchmark's matched accuracy (simbody_baseline.h): there the
// Assembler is within 1e-5 rad of the optimum, so the tolerances below have a margin.
constexpr double kAccuracy = kMatchedAccuracy;

struct Agreement {
  double max_angle_rad = 0.0;  // max over frames and segments of angle(R_lmᵀ R_simbody)
  double max_position_m = 0.0;  // max over frames and segments of |p_lm − p_simbody|
  double max_coordinate = 0.0;  // max over frames and independent coordinates of |q_lm − q_simbody| (rad or m)
  double lm_rms_m = 0.0, simbody_rms_m = 0.0;  // marker RMS over the trial
};

Agreement Compare(const Scenario& sc, double accuracy, const LmOptions& lm_options = {}) {
  LmSolver lm(sc.model, lm_options);
  SimbodyBaselineOptions so;
  so.accuracy = accuracy;
  SimbodyBaseline simbody(sc.model, so);
  State state = sc.initial;
  lm.Reset(state);
  simbody.Reset(sc.initial);
  const std::size_t n = sc.model.segments().size();
  std::vector<Pose> X_lm(n), X_sb(n);
  State q_sb = sc.initial;
  Agreement a;
  Residuals r_lm, r_sb;
  for (std::size_t f = 0; f < sc.frames.size(); ++f) {
    const double t = sc.data.measurements.time_s[f];
    lm.Solve({t, sc.frames[f]}, state, X_lm);
    simbody.Solve(t, sc.frames[f], X_sb);
    simbody.SolvedState(q_sb);
    for (const Coordinate& c : sc.model.coordinates()) {
      if (!c.derived) a.max_coordinate = std::max(a.max_coordinate, std::abs(state.q[c.q_index] - q_sb.q[c.q_index]));
    }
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
  std::printf(
      "max segment angle difference %.3g rad, max origin difference %.3g m, max coordinate difference %.3g, marker RMS "
      "lm %.3g m, simbody %.3g m\n",
      a.max_angle_rad, a.max_position_m, a.max_coordinate, a.lm_rms_m, a.simbody_rms_m);
  ::testing::Test::RecordProperty("max_angle_rad", std::to_string(a.max_angle_rad));
  ::testing::Test::RecordProperty("max_position_m", std::to_string(a.max_position_m));
  ::testing::Test::RecordProperty("max_coordinate", std::to_string(a.max_coordinate));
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
  const Agreement a = Compare(MakeScenario("lower-limb", "v2-combined", 1e-3, 0.5 * kRadPerDeg), kAccuracy);
  Report(a);
  EXPECT_LT(a.max_angle_rad, kAngleTol);
  EXPECT_LT(a.max_position_m, kPositionTol);
  EXPECT_LT(a.simbody_rms_m, a.lm_rms_m * 1.01);  // same optimum, same residual
}


// --- Every joint type (issue 11) -------------------------------------------------------
// Here the Assembler runs at 1e-12, so that its remaining error is far below the 1e-6
// rad/m these tests ask for (at kMatchedAccuracy it is ≈ 1e-6 by construction); kinefit's
// LM converges quadratically past its step tolerance and leaves ≈ 1e-9.
constexpr double kTightAccuracy = 1e-12;
constexpr double kOptimumTol = 1e-6;
// kinefit's LM run to its optimum too: its default stopping rules end noisy frames ≈ 1e-5
// rad short of it (statistically nothing, lm_solver.h, but more than kOptimumTol).
LmOptions ToOptimum() {
  LmOptions o;
  o.step_tolerance = 1e-10;
  o.cost_tolerance = 0.0;
  o.predicted_tolerance = 0.0;
  return o;
}

// A free base and one child through `joint` (YAML flow-map fields after the type), both
// joint frames off identity so that a wrong X_FM turn shows; three markers per segment.
// `root`, when given, replaces the free root joint.
Model OneJointModel(const std::string& joint, const std::string& root = "") {
  std::string yaml = "kinefit_model: 1\nname: one-joint\nsegments:\n  - {name: base}\n  - {name: child}\njoints:\n";
  if (!root.empty()) yaml += "  - {name: root, parent: world, child: base, " + root + "}\n";
  yaml += "  - {name: j, parent: base, child: child, parent_frame: {position: [0.1, 0.05, -0.3], bryant_deg: [10, -20, 30]},"
          " child_frame: {position: [0.01, -0.02, 0.05], bryant_deg: [-5, 15, 8]}, " + joint + "}\n";
  yaml += "sensors:\n";
  for (const char* seg : {"base", "child"}) {
    yaml += std::string("  - {name: ") + seg + "_a, type: position, segment: " + seg + ", position: [0.08, 0.01, -0.02]}\n";
    yaml += std::string("  - {name: ") + seg + "_b, type: position, segment: " + seg + ", position: [-0.03, 0.07, 0.01]}\n";
    yaml += std::string("  - {name: ") + seg + "_c, type: position, segment: " + seg + ", position: [0.02, -0.04, -0.15]}\n";
  }
  return BuildModel(ParseModelYaml(yaml, "one-joint.yaml"));
}

// Consistent and 1 mm noisy data from `make(noise_m)`: the same optimum from both solvers.
void ExpectSameOptimum(const std::function<Scenario(double)>& make) {
  for (const double noise_m : {0.0, 1e-3}) {
    SCOPED_TRACE(noise_m == 0 ? "consistent" : "1 mm noise");
    const Agreement a = Compare(make(noise_m), kTightAccuracy, ToOptimum());
    Report(a);
    EXPECT_LT(a.max_angle_rad, kOptimumTol);
    EXPECT_LT(a.max_position_m, kOptimumTol);
    EXPECT_LT(a.max_coordinate, kOptimumTol);
    if (noise_m == 0) EXPECT_LT(a.lm_rms_m, 1e-9);  // consistent data: the truth is the optimum
  }
}
// GenericMotion on `model`.
void ExpectSameOptimum(const Model& model) {
  ExpectSameOptimum([&](double noise_m) { return MakeScenario(model, noise_m, 0.0, false); });
}

struct JointCase {
  const char* name;
  const char* joint;
};
// gtest prints a parameter it cannot format as its raw bytes.
void PrintTo(const JointCase& c, std::ostream* os) { *os << c.name; }
class SimbodyJointAgreement : public ::testing::TestWithParam<JointCase> {};

TEST_P(SimbodyJointAgreement, SameOptimum) { ExpectSameOptimum(OneJointModel(GetParam().joint)); }

// The axes are off Simbody's defaults (z for Pin, x for Slider, x-y(-z) for Universal and
// Gimbal), so the X_FM turn is exercised; a revolute with an identity drive maps onto Pin,
// planar and custom onto FunctionBased.
INSTANTIATE_TEST_SUITE_P(
    Types, SimbodyJointAgreement,
    ::testing::Values(JointCase{"weld", "type: weld"}, JointCase{"revolute", "type: revolute, axes: [[0, 0.6, 0.8]]"},
                      JointCase{"prismatic", "type: prismatic, axes: [[0.6, 0, 0.8]]"},
                      JointCase{"universal", "type: universal, axes: [[0, 1, 0], [0, 0, 1]]"},
                      JointCase{"gimbal", "type: gimbal, axes: [[0, 0, 1], [1, 0, 0], [0, 1, 0]]"},
                      JointCase{"ball", "type: ball"}, JointCase{"planar", "type: planar"},
                      JointCase{"custom_knee",
                                "type: custom, coordinates: [{name: knee_angle}], transform: ["
                                "{axis: [1, 0, 0], coordinates: [knee_angle]}, {axis: [0, 1, 0]},"
                                "{axis: [0, 0, 1], coordinates: [knee_angle], function: {type: polynomial, coefficients: [0.1, 0.0]}},"
                                "{axis: [0, 1, 0], coordinates: [knee_angle], function: {type: natural_cubic_spline, "
                                "x: [-2.09, -1.2, -0.5, 0, 0.17], y: [-0.003, 0.004, 0.004, -0.001, -0.003]}},"
                                "{axis: [0, 0, 1], coordinates: [knee_angle], function: {type: natural_cubic_spline, "
                                "x: [-2.09, -1.2, -0.5, 0, 0.17], y: [-0.42, -0.41, -0.40, -0.396, -0.395]}},"
                                "{axis: [1, 0, 0]}]"}),
    [](const ::testing::TestParamInfo<JointCase>& info) { return std::string(info.param.name); });

// Roots other than free: a weld (the base fixed in the world) and a planar (custom) root.
TEST(SimbodyAgreement, WeldRoot) {
  ExpectSameOptimum(OneJointModel("type: gimbal", "type: weld, parent_frame: {position: [0, 0, 1]}"));
}
TEST(SimbodyAgreement, PlanarRoot) {
  ExpectSameOptimum(OneJointModel("type: revolute", "type: planar, parent_frame: {bryant_deg: [90, 0, 0]}"));
}

// The test model with every joint type, spline knee and a locked coordinate, without its
// coupler (which the baseline refuses): the locked coordinate is held by both, and the
// motion holds it too, so that consistent data stay consistent.
TEST(SimbodyAgreement, AllJointsLocked) {
  std::string yaml = kinefit::testing::kAllJoints;
  yaml.erase(yaml.find("couplers:"));
  const Model model = BuildModel(ParseModelYaml(kinefit::testing::WithMarkers(yaml), "all-joints.yaml"));
  MotionCurves motion = GenericMotion(model, 50.0, 6.0);
  HoldLocked(model, motion);
  ExpectSameOptimum([&](double noise_m) { return MakeScenario(model, motion, 50.0, noise_m, 0.0); });
}

TEST(SimbodyAgreement, CouplersRefused) {
  const Model model = kinefit::testing::AllJoints();
  EXPECT_THROW(SimbodyBaseline{model}, std::runtime_error);
}

// The benchmark's gait2354-like model built in code (bench_scenarios.h).
TEST(SimbodyAgreement, GaitLike) {
  const Scenario sc = GaitLikeScenario(0.0);
  ASSERT_EQ(sc.model.sensors().size(), 31u);
  ASSERT_EQ(sc.model.num_dof(), 23);
  ExpectSameOptimum(GaitLikeScenario);
}

// The imported gait2354 subject on OpenSim's own walk (bench_scenarios.h).
TEST(SimbodyAgreement, Gait2354) {
  if (!HaveGait2354()) GTEST_SKIP() << "../shared not found: " << Gait2354Dir().string();
  ExpectSameOptimum(Gait2354Scenario);
}

}  // namespace
}  // namespace kinefit::bench
