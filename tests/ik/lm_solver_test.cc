#include "kinefit/ik/lm_solver.h"

#include <gtest/gtest.h>

#include <random>

#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/synth/synth.h"

namespace kinefit {
namespace {

// Central differences with h = 1e-7 on residuals scaled by 1/σ = 1e3: O(h²·1e3) + O(eps·1e3/h).
constexpr double kFiniteDiff = 1e-4;

std::vector<Sample> FrameSamples(const Model& model, const Measurements& m, std::size_t f) {
  std::vector<Sample> out(model.sensors().size());
  for (std::size_t s = 0; s < m.num_sensors(); ++s) out[model.FindSensor(m.sensor_names[s])] = m.at(f, s);
  return out;
}

double MaxAngleErrorDeg(const Model& model, const State& a, const State& b) {
  double worst = 0.0;
  for (std::size_t j = 0; j < model.joints().size(); ++j) {
    const Vec3 d = Bryant123FromMatrix(a.R_jointP_jointC[j]) - Bryant123FromMatrix(b.R_jointP_jointC[j]);
    worst = std::max(worst, d.cwiseAbs().maxCoeff() * kDegPerRad);
  }
  return worst;
}

TEST(LmSolver, AnalyticJacobianMatchesFiniteDifferences) {
  for (const char* set : {"v1-markers", "v2-combined"}) {
    const Model model = LoadModel("lower-limb", set);
    SynthOptions o;
    o.noise_position_m = 5e-3;
    o.noise_orientation_rad = 0.05;
    const SynthResult r = Synthesize(model, SampleBuiltinMotion("sit-down", model, 10.0), o);
    LmSolver solver(model, {});
    const std::size_t f = 30;
    const auto samples = FrameSamples(model, r.measurements, f);
    const FrameTargets targets{r.measurements.time_s[f], samples};
    State s = StateFromCurves(model, r.truth, f);
    Eigen::VectorXd res, rp, rm;
    Eigen::MatrixXd J, Jp, Jm;
    solver.ResidualAndJacobian(targets, s, res, J);
    const double h = 1e-7;
    for (int k = 0; k < model.num_dof(); ++k) {
      Eigen::VectorXd dq = Eigen::VectorXd::Zero(model.num_dof());
      dq[k] = h;
      State sp = s, sm = s;
      Integrate(model, dq, sp);
      Integrate(model, -dq, sm);
      solver.ResidualAndJacobian(targets, sp, rp, Jp);
      solver.ResidualAndJacobian(targets, sm, rm, Jm);
      const Eigen::VectorXd fd = (rp - rm) / (2 * h);
      EXPECT_LT((fd - J.col(k)).cwiseAbs().maxCoeff(), kFiniteDiff) << set << " dof " << k;
    }
  }
}

TEST(LmSolver, ConsistentDataFromExactStartIsExact) {
  const Model model = LoadModel("lower-limb", "v1-markers");
  const SynthResult r = Synthesize(model, SampleBuiltinMotion("sit-down", model, 50.0), {});
  LmSolver solver(model, {});
  State state = StateFromCurves(model, r.truth, 0);
  std::vector<Pose> X(model.segments().size());
  double worst_deg = 0.0, worst_m = 0.0;
  int max_it = 0;
  for (std::size_t f = 0; f < r.measurements.num_frames(); ++f) {
    const auto samples = FrameSamples(model, r.measurements, f);
    const FrameReport rep = solver.Solve({r.measurements.time_s[f], samples}, state, X);
    EXPECT_EQ(rep.termination, Termination::kConverged) << f;
    worst_deg = std::max(worst_deg, MaxAngleErrorDeg(model, state, StateFromCurves(model, r.truth, f)));
    worst_m = std::max(worst_m, rep.max_position_error_m);
    max_it = std::max(max_it, rep.iterations);
  }
  EXPECT_LT(worst_deg, 1e-6);
  EXPECT_LT(worst_m, 1e-9);
  EXPECT_LE(max_it, 5);  // measured: 3–4 (one big step, one quadratic refinement, one check)
}

}  // namespace
}  // namespace kinefit
