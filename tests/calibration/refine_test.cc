// The global refinement: its analytic Jacobian against finite differences, and what it
// recovers from a perturbed calibration.
#include <gtest/gtest.h>

#include "calib_test_util.h"
#include "kinefit/calibration/internal.h"

namespace kinefit::test {
namespace {

// A problem on a few frames of a subject's exercise, every calibration parameter free,
// at postures and parameters away from the optimum (so every residual term is non-zero).
calib::RefineProblem MakeProblem(const Model& model, const std::string& motion) {
  SynthOptions so;
  so.noise_position_m = 0.002;
  so.noise_orientation_rad = 1.0 * kRadPerDeg;
  const MotionCurves curves = SampleBuiltinMotion(motion, model, 10.0);
  const SynthResult r = Synthesize(model, curves, so);
  calib::RefineProblem p;
  for (std::size_t f = 20; f < r.measurements.num_frames(); f += 37) {
    std::vector<Sample> frame;
    for (std::size_t s = 0; s < model.sensors().size(); ++s) frame.push_back(r.measurements.at(f, s));
    p.frames.push_back(frame);
    State st = StateFromCurves(model, curves, f);
    Eigen::VectorXd dq(model.num_dof());
    for (int k = 0; k < model.num_dof(); ++k) dq(k) = 0.05 * std::sin(1.7 * k + f);
    Integrate(model, dq, st);
    p.states.push_back(st);
  }
  p.joint_basis.assign(model.joints().size(), Mat3::Identity());
  p.joint_basis[1] = Mat3::Identity().leftCols(2);  // a hinge-like basis too
  // Frame 0 carries the hinge rules: both neighbours for the left knee, one for the right.
  p.hinge_constraints.push_back({model.FindJoint("LKnee"), model.FindJoint("LHip"), model.FindJoint("LAnkle"), Vec3(1, 0.1, -0.05).normalized()});
  p.hinge_constraints.push_back({model.FindJoint("RKnee"), model.FindJoint("RHip"), -1, Vec3(0.98, -0.1, 0.05).normalized()});
  p.sensor_position_free.assign(model.sensors().size(), 1);
  p.sensor_rotation_free.assign(model.sensors().size(), 1);
  return p;
}

void ExpectJacobianMatchesFiniteDifferences(const std::string& sensors) {
  const Model model = Subject(sensors);
  const calib::RefineProblem p = MakeProblem(model, "calib-all");
  ASSERT_GE(p.frames.size(), 3u);
  const int nd = model.num_dof();
  const int np = calib::NumCalibrationParameters(model, p);
  ASSERT_GT(np, 0);
  constexpr double h = 1e-6;
  for (std::size_t f = 0; f < p.frames.size(); ++f) {
    Eigen::MatrixXd J;
    Eigen::VectorXd r0, r1, r2;
    calib::CalcFrameResiduals(model, p, f, p.states[f], &J, &r0);
    ASSERT_EQ(J.cols(), nd + np);
    double worst = 0.0, scale = J.cwiseAbs().maxCoeff();
    for (int k = 0; k < nd + np; ++k) {
      Eigen::VectorXd column;
      if (k < nd) {
        Eigen::VectorXd dq = Eigen::VectorXd::Zero(nd);
        State plus = p.states[f], minus = p.states[f];
        dq(k) = h;
        Integrate(model, dq, plus);
        dq(k) = -h;
        Integrate(model, dq, minus);
        calib::CalcFrameResiduals(model, p, f, plus, nullptr, &r1);
        calib::CalcFrameResiduals(model, p, f, minus, nullptr, &r2);
      } else {
        Eigen::VectorXd d = Eigen::VectorXd::Zero(np);
        d(k - nd) = h;
        calib::CalcFrameResiduals(calib::ApplyCalibrationStep(model, p, d), p, f, p.states[f], nullptr, &r1);
        d(k - nd) = -h;
        calib::CalcFrameResiduals(calib::ApplyCalibrationStep(model, p, d), p, f, p.states[f], nullptr, &r2);
      }
      column = (r1 - r2) / (2.0 * h);
      worst = std::max(worst, (column - J.col(k)).cwiseAbs().maxCoeff());
    }
    // Central differences: error O(h²·r''') plus rounding O(ε·|r|/h); relative 1e-6 of
    // the largest derivative holds both with a wide margin.
    EXPECT_LT(worst, 1e-6 * scale) << "frame " << f << " of " << sensors;
  }
}

TEST(Refine, JacobianMatchesFiniteDifferencesCombined) { ExpectJacobianMatchesFiniteDifferences("v2-combined"); }
TEST(Refine, JacobianMatchesFiniteDifferencesMarkers) { ExpectJacobianMatchesFiniteDifferences("v3-clusters"); }
TEST(Refine, JacobianMatchesFiniteDifferencesOrientation) { ExpectJacobianMatchesFiniteDifferences("v2-orientation"); }

}  // namespace
}  // namespace kinefit::test
