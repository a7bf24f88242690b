// Every joint type, custom joints with spline translations, couplers and locked
// coordinates: the motion subspace against finite differences of forward kinematics, the
// tangent round trip, and the YAML round trip.
#include <gtest/gtest.h>

#include <random>

#include "kinefit/kinematics/forward_kinematics.h"
#include "kinefit/kinematics/jacobian.h"
#include "kinefit/kinematics/observability.h"
#include "kinefit/math/so3.h"
#include "kinefit/math/units.h"
#include "kinefit/model/model_file.h"
#include "kinefit/model/model_spec.h"
#include "general_model.h"
#include "test_util.h"

namespace kinefit {
namespace {
using testing::AllJoints;
using testing::RandomState;
using testing::WithMarkers;
using testing::kAllJoints;

TEST(GeneralJoints, ModelHasEveryTypeWithItsCoordinates) {
  const Model m = AllJoints();
  EXPECT_EQ(m.joints().size(), 9u);
  EXPECT_FALSE(m.IsBallModel());
  // Root free 6 (3 derived) + 1 + 1 + 2 + 3 + 3 + 1 + 0 + 3 (derived) + 2.
  EXPECT_EQ(m.coordinates().size(), 22u);
  EXPECT_EQ(m.num_dof(), 6 + 1 + 1 + 2 + 3 + 3 + 1 + 0 + 3 + 2);
  const Coordinate& knee = m.coordinates()[static_cast<std::size_t>(m.FindCoordinate("knee_angle"))];
  EXPECT_EQ(knee.unit, CoordinateUnit::kRadian);
  EXPECT_NEAR(knee.range_min, -120 * kRadPerDeg, 1e-15);
  EXPECT_EQ(m.coordinates()[static_cast<std::size_t>(m.FindCoordinate("slide_1"))].unit, CoordinateUnit::kMetre);
  EXPECT_EQ(m.coordinates()[static_cast<std::size_t>(m.FindCoordinate("pla_2"))].unit, CoordinateUnit::kMetre);
  EXPECT_GE(m.coordinates()[static_cast<std::size_t>(m.FindCoordinate("pat_angle"))].coupler, 0);
  EXPECT_TRUE(m.coordinates()[static_cast<std::size_t>(m.FindCoordinate("pat_lock"))].locked);
  EXPECT_EQ(m.couplers().size(), 1u);
}

TEST(GeneralJoints, ReferenceHoldsDefaultsAndCouplers) {
  const Model m = AllJoints();
  const State s = State::Reference(m);
  EXPECT_NEAR(CoordinateValue(m, s, m.FindCoordinate("pat_lock")), 7 * kRadPerDeg, 1e-15);
  // Coupler: knee 0 → pat 0.1 (piecewise linear through (0, 0.1)).
  EXPECT_NEAR(CoordinateValue(m, s, m.FindCoordinate("pat_angle")), 0.1, 1e-15);
}

// The motion subspace (every column) against central differences of FK along Integrate.
TEST(GeneralJoints, JacobianColumnsMatchFiniteDifferences) {
  const Model m = AllJoints();
  std::mt19937 rng(3);
  const int n = m.num_dof();
  KinematicsData d(m), dp(m), dm(m);
  Jacobian3 Jv(3, n), Jw(3, n);
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const State s = RandomState(m, rng);
    CalcForwardKinematics(m, s, d);
    CalcMotionSubspace(m, s, d);
    for (std::size_t i = 0; i < m.sensors().size(); ++i) {
      const int seg = m.sensors()[i].segment;
      const Pose X = SensorPose(m, d, static_cast<int>(i));
      CalcSegmentJacobians(m, d, seg, X.p, Jv, Jw);
      for (int k = 0; k < n; ++k) {
        // Integrate enforces couplers: differentiate the raw tangent step, as the solver's
        // columns are per tangent entry (the coupler's chain rule is the solver's part).
        State sp = s, sm = s;
        Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
        e[k] = h;
        const Model* mm = &m;
        auto step = [&](State& st, const Eigen::VectorXd& dq) {
          // Integrate without the coupler: set the dependent back afterwards.
          const double pat = st.q[mm->coordinates()[static_cast<std::size_t>(mm->FindCoordinate("pat_angle"))].q_index];
          Integrate(*mm, dq, st);
          const int qi = mm->coordinates()[static_cast<std::size_t>(mm->FindCoordinate("pat_angle"))].q_index;
          const bool pat_column = mm->joints()[static_cast<std::size_t>(mm->FindJoint("patfem"))].velocity_offset == k;
          st.q[qi] = pat + (pat_column ? dq[k] : 0.0);
        };
        step(sp, e);
        step(sm, -e);
        CalcForwardKinematics(m, sp, dp);
        CalcForwardKinematics(m, sm, dm);
        const Pose Xp = SensorPose(m, dp, static_cast<int>(i)), Xm = SensorPose(m, dm, static_cast<int>(i));
        const Vec3 v_num = (Xp.p - Xm.p) / (2 * h);
        const Vec3 w_num = LogSO3(Xm.R.transpose() * Xp.R) / (2 * h);
        EXPECT_LT((Jv.col(k) - v_num).norm(), 1e-8) << "sensor " << m.sensors()[i].name << " column " << k;
        EXPECT_LT((Jw.col(k) - X.R * w_num).norm(), 1e-8) << "sensor " << m.sensors()[i].name << " column " << k;
      }
    }
  }
}

TEST(GeneralJoints, DifferenceInvertsIntegrate) {
  const Model m = AllJoints();
  std::mt19937 rng(5);
  const int n = m.num_dof();
  for (int trial = 0; trial < 10; ++trial) {
    const State a = RandomState(m, rng);
    Eigen::VectorXd dq = Eigen::VectorXd::Random(n) * 0.3;
    // Coupled and locked columns are not free directions of Integrate.
    for (const Coordinate& c : m.coordinates()) {
      if (c.coupler < 0) continue;
      for (const Joint& j : m.joints()) {
        for (std::size_t k = 0; k < j.velocity_coordinates.size(); ++k) {
          if (j.velocity_coordinates[k] == m.FindCoordinate(c.name)) dq[j.velocity_offset + static_cast<int>(k)] = 0.0;
        }
      }
    }
    State b = a;
    Integrate(m, dq, b);
    Eigen::VectorXd back(n);
    Difference(m, a, b, back);
    const int pat_col = m.joints()[static_cast<std::size_t>(m.FindJoint("patfem"))].velocity_offset;
    for (int k = 0; k < n; ++k) {
      if (k == pat_col) continue;  // moved by the coupler, not by dq
      EXPECT_NEAR(back[k], dq[k], 1e-12) << k;
    }
  }
}

TEST(GeneralJoints, CoordinateRowRoundTrip) {
  const Model m = AllJoints();
  std::mt19937 rng(7);
  const State s = RandomState(m, rng);
  const State t = StateFromCoordinateRow(m, CoordinateRow(m, s));
  KinematicsData a(m), b(m);
  CalcForwardKinematics(m, s, a);
  CalcForwardKinematics(m, t, b);
  for (std::size_t k = 0; k < m.segments().size(); ++k) {
    EXPECT_LT((a.X_world_segment[k].p - b.X_world_segment[k].p).norm(), 1e-12);
    EXPECT_LT(LogSO3(a.X_world_segment[k].R.transpose() * b.X_world_segment[k].R).norm(), 1e-12);
  }
}

TEST(GeneralJoints, YamlRoundTripKeepsTheKinematics) {
  const Model m = AllJoints();
  const Model r = BuildModel(ParseModelYaml(ModelToYaml(m, ""), "round-trip.yaml"));
  ASSERT_EQ(r.coordinates().size(), m.coordinates().size());
  ASSERT_EQ(r.num_dof(), m.num_dof());
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const State s = RandomState(m, rng);
    const State t = StateFromCoordinateRow(r, CoordinateRow(m, s));
    KinematicsData a(m), b(r);
    CalcForwardKinematics(m, s, a);
    CalcForwardKinematics(r, t, b);
    for (std::size_t i = 0; i < m.sensors().size(); ++i) {
      EXPECT_LT((SensorPose(m, a, static_cast<int>(i)).p - SensorPose(r, b, static_cast<int>(i)).p).norm(), 1e-12);
    }
  }
}

TEST(GeneralJoints, FitJointTransformRecoversCustomCoordinates) {
  const Model m = AllJoints();
  const int knee = m.FindJoint("knee");
  State s = State::Reference(m);
  const int qi = m.coordinates()[static_cast<std::size_t>(m.FindCoordinate("knee_angle"))].q_index;
  s.q[qi] = -1.1;
  const Pose target = JointTransform(m, s, knee);
  State t = State::Reference(m);
  FitJointTransform(m, knee, target, t);
  EXPECT_NEAR(t.q[qi], -1.1, 1e-10);
}

TEST(GeneralJoints, ObservabilityNamesAnUnobservedCoordinate) {
  ModelSpec spec = ParseModelYaml(WithMarkers(kAllJoints), "all-joints.yaml");
  // Without s8's markers, the ball joint above it is free.
  std::erase_if(spec.sensors, [](const SensorSpec& s) { return s.segment == "s8"; });
  const ObservabilityReport r = CheckObservability(BuildModel(spec));
  ASSERT_FALSE(r.AllObservable());
  EXPECT_NE(r.unobserved.front().message.find("ball"), std::string::npos) << r.unobserved.front().message;
  EXPECT_TRUE(CheckObservability(AllJoints()).AllObservable());
}

TEST(GeneralJoints, BadJointsNameTheProblem) {
  auto build = [](const std::string& joints) {
    const std::string text = "kinefit_model: 1\nsegments:\n  - {name: a}\n  - {name: b}\njoints:\n" + joints;
    return BuildModel(ParseModelYaml(text, "bad.yaml"));
  };
  EXPECT_TRUE(testing::ThrowsInputError([&] { build("  - {name: j, type: hinge, parent: a, child: b}\n"); }, {"unknown joint type 'hinge'"}));
  EXPECT_TRUE(testing::ThrowsInputError([&] { build("  - {name: j, type: revolute, parent: a, child: b, axes: [[0, 0, 0]]}\n"); },
                                        {"nonzero"}));
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { build("  - {name: j, type: universal, parent: a, child: b, coordinates: [{name: x}]}\n"); }, {"has 2 coordinates"}));
  EXPECT_TRUE(testing::ThrowsInputError([&] { build("  - {name: j, type: custom, parent: a, child: b}\n"); }, {"needs 6 transform axes"}));
}

}  // namespace
}  // namespace kinefit
