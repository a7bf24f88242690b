// The LM solver's step system itself — the composite H and g and their reduction to the
// allowed directions (couplers, locked coordinates, hard locks, active bounds) — against
// finite differences of the solver's own cost along those directions.
#include <gtest/gtest.h>

#include <random>

#include "general_model.h"
#include "kinefit/ik/lm_solver.h"
#include "kinefit/kinematics/forward_kinematics.h"

namespace kinefit {
namespace {

using testing::AllJoints;
using testing::RandomState;

std::vector<Sample> MarkersAt(const Model& m, const State& s) {
  KinematicsData kd(m);
  CalcForwardKinematics(m, s, kd);
  std::vector<Sample> out(m.sensors().size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    const Pose X = SensorPose(m, kd, static_cast<int>(k));
    out[k] = Sample{1.0, X.p, X.R};
  }
  return out;
}

double Value(const Model& m, const State& s, const char* coordinate) {
  return CoordinateValue(m, s, m.FindCoordinate(coordinate));
}

LockSpec Lock(const std::string& coordinate, const char* mode, double value) {
  LockSpec l;
  l.coordinate = coordinate;
  l.mode = mode;
  l.angle_rad = value;
  return l;
}

// The all-joints model (custom knee with splines, patella coupled to it, a locked
// coordinate) with, at posture `at`: hard locks on the slider, on a ball angle and on one
// of the free root's rotation angles; a soft lock on another ball angle; and the pin
// clamped at its current value with a soft lock pulling past it, so that its bound is
// active. Every lock's target is the posture's own value unless `offset` moves it.
Model ConstrainedModel(const State& at, double offset) {
  const Model plain = AllJoints();
  ModelSpec spec = ParseModelYaml(testing::WithMarkers(testing::kAllJoints), "all-joints.yaml");
  const std::string root_angle = plain.coordinates()[static_cast<std::size_t>(plain.root_joint().coordinates[4])].name;
  spec.locks.push_back(Lock("slide_1", "hard", Value(plain, at, "slide_1")));
  spec.locks.push_back(Lock("ball_2", "hard", Value(plain, at, "ball_2")));
  spec.locks.push_back(Lock(root_angle, "hard", Value(plain, at, root_angle.c_str())));
  spec.locks.push_back(Lock("ball_3", "soft", Value(plain, at, "ball_3") + offset));
  spec.locks.push_back(Lock("pin_angle", "soft", Value(plain, at, "pin_angle") + 0.2));
  for (JointSpec& j : spec.joints) {
    if (j.name == "pin") j.coordinates[0].clamped = true, j.coordinates[0].range_max = Value(plain, at, "pin_angle");
  }
  return BuildModel(spec);
}

// A posture of the all-joints model and the constrained model built at it (couplers held).
struct Constrained {
  Constrained(unsigned seed, double offset) : s(Start(seed)), m(ConstrainedModel(s, offset)) { EnforceCouplers(m, s); }
  static State Start(unsigned seed) {
    std::mt19937 rng(seed);
    return RandomState(AllJoints(), rng);
  }
  State s;
  Model m;
};

struct System {
  Eigen::MatrixXd C, H;
  Eigen::VectorXd g;
};

System StepSystemAt(LmSolver& solver, const FrameTargets& targets, const State& s) {
  System sys;
  solver.StepSystem(targets, s, sys.C, sys.H, sys.g);
  return sys;
}

// φ(ξ) = cost(s ⊕ C ξ): the cost along the allowed directions.
double CostAlong(LmSolver& solver, const Model& m, const FrameTargets& targets, const State& s,
                 const Eigen::MatrixXd& C, const Eigen::VectorXd& xi) {
  State t = s;
  Integrate(m, C * xi, t);
  return solver.Cost(targets, t);
}

// The tangent columns the step may not use: coupled, locked, hard-locked scalar and
// actively bounded coordinates.
std::vector<int> HeldColumns(const Model& m) {
  std::vector<int> cols;
  for (const char* name : {"pat_angle", "pat_lock", "slide_1", "pin_angle"}) {
    const Coordinate& c = m.coordinates()[static_cast<std::size_t>(m.FindCoordinate(name))];
    const Joint& joint = m.joint(c.joint);
    for (std::size_t k = 0; k < joint.velocity_coordinates.size(); ++k) {
      if (joint.velocity_coordinates[k] == m.FindCoordinate(name)) cols.push_back(joint.velocity_offset + static_cast<int>(k));
    }
  }
  return cols;
}

TEST(LmStepSystem, ReducedBasisHoldsEveryConstraint) {
  const Constrained c(11, 0.0);
  const Model& m = c.m;
  const State& s = c.s;
  LmSolver solver(m, LmOptions{});
  const std::vector<Sample> samples = MarkersAt(m, s);
  const System sys = StepSystemAt(solver, {0.0, samples}, s);
  const int n = m.num_dof();
  // Locked, hard-locked, bounded (pushed out) and coupled columns are not steps of their
  // own; the coupled one moves only with the knee, by the coupler's slope.
  ASSERT_EQ(sys.C.rows(), n);
  // 4 scalar columns held, the ball and the root each lose one rotation to a hard lock.
  EXPECT_EQ(sys.C.cols(), n - 4 - 2);
  for (int col : HeldColumns(m)) {
    if (col == HeldColumns(m)[0]) continue;  // the coupled patella angle, checked below
    EXPECT_EQ(sys.C.row(col).cwiseAbs().maxCoeff(), 0.0) << "column " << col;
  }
  // Along every allowed direction the hard-locked angles do not move (to first order),
  // and moving the knee moves the patella by the coupler's slope.
  const double h = 1e-6;
  for (Eigen::Index a = 0; a < sys.C.cols(); ++a) {
    State t = s;
    Integrate(m, h * sys.C.col(a), t);
    for (const char* name : {"ball_2", "slide_1", "pat_lock", "pin_angle"}) {
      EXPECT_NEAR(Value(m, t, name), Value(m, s, name), 1e-10) << name << " along column " << a;
    }
    const std::string root_angle = m.coordinates()[static_cast<std::size_t>(m.root_joint().coordinates[4])].name;
    EXPECT_NEAR(Value(m, t, root_angle.c_str()), Value(m, s, root_angle.c_str()), 1e-10) << "root along column " << a;
    // The patella's entry is the slope the coupler gives it (piecewise linear: exact).
    const int pat_col = HeldColumns(m)[0];
    const double pat_rate = (Value(m, t, "pat_angle") - Value(m, s, "pat_angle")) / h;
    EXPECT_NEAR(pat_rate, sys.C(pat_col, a), 1e-6) << "patella along column " << a;
  }
}

// g of the reduced system against central differences of the cost at a point where
// every term has a residual: inexact data, a soft lock off target, a ball angle past its
// range (clamped derived angles are one-sided penalties) and the prior (a missing marker).
TEST(LmStepSystem, ReducedGradientIsHalfTheCostGradient) {
  const Constrained c(12, 0.1);
  const Model& m = c.m;
  const State& s = c.s;
  LmOptions o;
  JointLimit lim;
  lim.joint = m.FindJoint("ball");
  lim.axis = 0;
  lim.lower_rad = Value(m, s, "ball_1") + 0.05;  // violated by 0.05 rad
  lim.upper_rad = lim.lower_rad + 1.0;
  o.limits.push_back(lim);
  LmSolver solver(m, o);
  State other = s;
  Eigen::VectorXd d = Eigen::VectorXd::Constant(m.num_dof(), 0.01);
  Integrate(m, d, other);
  std::vector<Sample> samples = MarkersAt(m, other);
  samples[5].quality = 0.0;  // missing: the prior is active
  const FrameTargets targets{0.0, samples};
  const System sys = StepSystemAt(solver, targets, s);
  const double h = 1e-6;
  double g_max = sys.g.cwiseAbs().maxCoeff();
  ASSERT_GT(g_max, 1.0);
  for (Eigen::Index a = 0; a < sys.C.cols(); ++a) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(sys.C.cols());
    e[a] = h;
    const double fd = (CostAlong(solver, m, targets, s, sys.C, e) - CostAlong(solver, m, targets, s, sys.C, -e)) / (2 * h);
    // g = Jᵀr is half the gradient of cost = |r|². Rounding: eps·cost/h ≈ 1e-4 here.
    EXPECT_NEAR(sys.g[a], 0.5 * fd, 1e-6 * g_max) << "reduced column " << a;
  }
}

// H of the reduced system against second differences of the cost. H = JᵀJ is the cost's
// half Hessian exactly where the residuals vanish or are linear in the step: consistent
// data, soft locks on target, and the pin's soft lock (a scalar coordinate: linear).
TEST(LmStepSystem, ReducedHessianIsHalfTheCostHessianAtZeroResidual) {
  const Constrained c(13, 0.0);
  const Model& m = c.m;
  const State& s = c.s;
  LmSolver solver(m, LmOptions{});
  const std::vector<Sample> samples = MarkersAt(m, s);
  const FrameTargets targets{0.0, samples};
  const System sys = StepSystemAt(solver, targets, s);
  const Eigen::Index nr = sys.C.cols();
  const double h = 1e-4;
  const double H_max = sys.H.cwiseAbs().maxCoeff();
  ASSERT_GT(H_max, 1e3);
  for (Eigen::Index a = 0; a < nr; ++a) {
    for (Eigen::Index b = 0; b <= a; ++b) {
      Eigen::VectorXd ea = Eigen::VectorXd::Zero(nr), eb = Eigen::VectorXd::Zero(nr);
      ea[a] = h;
      eb[b] = h;
      const double fpp = CostAlong(solver, m, targets, s, sys.C, ea + eb);
      const double fpm = CostAlong(solver, m, targets, s, sys.C, ea - eb);
      const double fmp = CostAlong(solver, m, targets, s, sys.C, -ea + eb);
      const double fmm = CostAlong(solver, m, targets, s, sys.C, -ea - eb);
      const double fd = (fpp - fpm - fmp + fmm) / (4 * h * h);
      // Truncation O(h²) of a cost whose fourth derivatives are ≈ H: 1e-6 relative.
      EXPECT_NEAR(sys.H(a, b), 0.5 * fd, 1e-6 * H_max) << "reduced entry " << a << ", " << b;
      EXPECT_EQ(sys.H(a, b), sys.H(b, a));
    }
  }
}

}  // namespace
}  // namespace kinefit
