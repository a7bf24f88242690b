// The default solver on a model with every joint type, a spline-translating custom knee,
// a coupler and a locked coordinate: consistent virtual data are met exactly, locks and
// bounds hold, and the analytic normal equations match the dense Jacobian.
#include <gtest/gtest.h>

#include <cmath>

#include "general_model.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/math/units.h"

namespace kinefit {
namespace {

using testing::AllJoints;

// A smooth motion of every free coordinate and ball rotation, inside the ranges.
State MotionAt(const Model& m, double t) {
  State s = State::Reference(m);
  int k = 0;
  for (const Coordinate& c : m.coordinates()) {
    ++k;
    if (c.derived || c.locked || c.coupler >= 0) continue;
    const double amp = c.unit == CoordinateUnit::kMetre ? 0.05 : 0.5;
    const double v = c.default_value + amp * std::sin(1.3 * t + 0.7 * k) + (c.name == "knee_angle" ? -0.8 : 0.0);
    s.q[c.q_index] = std::clamp(v, c.range_min + 1e-3, c.range_max - 1e-3);
  }
  for (std::size_t j = 0; j < s.R_jointP_jointC.size(); ++j) {
    s.R_jointP_jointC[j] = MatrixFromBryant123(Vec3(0.4 * std::sin(t + static_cast<double>(j)), 0.3 * std::cos(0.8 * t), 0.2 * t));
  }
  SetRootPose(m, {MatrixFromBryant123(Vec3(0.1 * t, 0.2, -0.1 * t)), Vec3(0.3 * t, 0.1, 1.0)}, s);
  EnforceCouplers(m, s);
  return s;
}

std::vector<Sample> MarkersOf(const Model& m, const State& s) {
  KinematicsData d(m);
  CalcForwardKinematics(m, s, d);
  std::vector<Sample> out(m.sensors().size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i].p_world = SensorPose(m, d, static_cast<int>(i)).p;
  return out;
}

double MaxCoordinateError(const Model& m, const State& a, const State& b, bool angles) {
  const Eigen::VectorXd ra = CoordinateRow(m, a), rb = CoordinateRow(m, b);
  double worst = 0.0;
  for (std::size_t c = 0; c < m.coordinates().size(); ++c) {
    if ((m.coordinates()[c].unit == CoordinateUnit::kRadian) != angles) continue;
    worst = std::max(worst, std::abs(std::remainder(ra[static_cast<Eigen::Index>(c)] - rb[static_cast<Eigen::Index>(c)], 2 * M_PI)));
  }
  return worst;
}

TEST(GeneralModelTracking, ConsistentDataAreMetExactly) {
  const Model m = AllJoints();
  LmOptions o;
  o.step_tolerance = 1e-12;  // run to the optimum: the test is about exactness
  o.predicted_tolerance = 0.0;
  LmSolver solver(m, o);
  State state = MotionAt(m, 0.0);
  std::vector<Pose> X(m.segments().size());
  double worst_rad = 0.0, worst_m = 0.0;
  for (int f = 0; f < 50; ++f) {
    const double t = f * 0.02;
    const State truth = MotionAt(m, t);
    const std::vector<Sample> samples = MarkersOf(m, truth);
    const FrameReport rep = solver.Solve({t, samples}, state, X);
    EXPECT_EQ(rep.termination, Termination::kConverged) << f;
    worst_rad = std::max(worst_rad, MaxCoordinateError(m, state, truth, true));
    worst_m = std::max(worst_m, MaxCoordinateError(m, state, truth, false));
  }
  EXPECT_LT(worst_rad * kDegPerRad, 1e-6);  // issue 11: within 1e-6°
  EXPECT_LT(worst_m, 1e-9);                 // and 1e-9 m
  // The coupled and locked coordinates hold exactly, not approximately.
  const int pat = m.FindCoordinate("pat_angle"), knee = m.FindCoordinate("knee_angle");
  const double knee_q = CoordinateValue(m, state, knee);
  EXPECT_EQ(CoordinateValue(m, state, pat), m.couplers()[0].function.Evaluate(knee_q));
  EXPECT_EQ(CoordinateValue(m, state, m.FindCoordinate("pat_lock")), 7 * kRadPerDeg);
}

TEST(GeneralModelTracking, StartsFarAwayAndStillConverges) {
  const Model m = AllJoints();
  LmOptions o;
  o.step_tolerance = 1e-12;
  o.predicted_tolerance = 0.0;
  LmSolver solver(m, o);
  const State truth = MotionAt(m, 0.3);
  State state = MotionAt(m, 0.0);  // 0.3 s of motion away
  std::vector<Pose> X(m.segments().size());
  solver.Solve({0.3, MarkersOf(m, truth)}, state, X);
  EXPECT_LT(MaxCoordinateError(m, state, truth, true), 1e-8);
}

TEST(GeneralModelTracking, HardLockAndClampedRangeHold) {
  ModelSpec spec = ParseModelYaml(testing::WithMarkers(testing::kAllJoints), "all-joints.yaml");
  LockSpec lock;
  lock.coordinate = "slide_1";
  lock.mode = "hard";
  lock.angle_rad = 0.0125;  // m
  spec.locks.push_back(lock);
  for (JointSpec& j : spec.joints) {
    if (j.name == "pin") j.coordinates[0].clamped = true, j.coordinates[0].range_max = 0.1;
  }
  const Model m = BuildModel(spec);
  State truth = MotionAt(m, 0.2);
  const int pin = m.FindCoordinate("pin_angle");
  truth.q[m.coordinates()[static_cast<std::size_t>(pin)].q_index] = 0.4;  // beyond the clamped range
  LmSolver solver(m, LmOptions{});
  State state = MotionAt(m, 0.2);
  std::vector<Pose> X(m.segments().size());
  const std::vector<Sample> samples = MarkersOf(m, truth);
  solver.Solve({0.2, samples}, state, X);
  EXPECT_EQ(CoordinateValue(m, state, m.FindCoordinate("slide_1")), 0.0125);
  EXPECT_EQ(CoordinateValue(m, state, pin), 0.1);  // on its bound, not past it
}

TEST(GeneralModelTracking, NormalEquationsMatchTheDenseJacobian) {
  const Model m = AllJoints();
  LmSolver solver(m, LmOptions{});
  const State truth = MotionAt(m, 0.4);
  State s = MotionAt(m, 0.45);
  const std::vector<Sample> samples = MarkersOf(m, truth);
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  const FrameTargets targets{0.4, samples};
  solver.ResidualAndJacobian(targets, s, r, J);
  // Cost = |r|² (no locks or prior active on complete data), so its gradient is 2 Jᵀr:
  // check the analytic J against central differences of the cost along each column.
  const double h = 1e-6;
  for (int k = 0; k < m.num_dof(); ++k) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(m.num_dof());
    e[k] = h;
    State sp = s, sm = s;
    Integrate(m, e, sp);
    Integrate(m, -e, sm);
    const double numeric = (solver.Cost(targets, sp) - solver.Cost(targets, sm)) / (2 * h);
    const double analytic = 2.0 * J.col(k).dot(r);
    // Integrate re-applies the coupler, so along the knee's and the patella's columns the
    // cost also moves through the coupler's chain rule, which the solver adds in its
    // reduced basis (tested by the exactness tests above), not in J.
    const int pat_col = m.joints()[static_cast<std::size_t>(m.FindJoint("patfem"))].velocity_offset;
    const int knee_col = m.joints()[static_cast<std::size_t>(m.FindJoint("knee"))].velocity_offset;
    if (k == pat_col || k == pat_col + 1 || k == knee_col) continue;
    EXPECT_NEAR(analytic, numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "column " << k;
  }
}

}  // namespace
}  // namespace kinefit
