#include "kinefit/kinematics/forward_kinematics.h"

#include <gtest/gtest.h>

#include <random>

#include "kinefit/kinematics/jacobian.h"
#include "kinefit/math/so3.h"
#include "kinefit/model/model_file.h"

namespace kinefit {
namespace {

constexpr double kExact = 1e-15 * 16;  // a few ulps of metre-scale sums
// Central differences with h = 1e-6 on functions with O(1) second derivatives.
constexpr double kFiniteDiff = 1e-8;

TEST(ForwardKinematics, ReferencePostureIsUprightStanding) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  const State s = State::Reference(m);
  KinematicsData d(m);
  CalcForwardKinematics(m, s, d);
  EXPECT_LT((JointCentre(d, m.FindJoint("LHip")) - Vec3(-0.06965, 0, 0)).norm(), kExact);
  EXPECT_LT((JointCentre(d, m.FindJoint("LKnee")) - Vec3(-0.06965, 0, -0.4097)).norm(), kExact);
  EXPECT_LT((JointCentre(d, m.FindJoint("RAnkle")) - Vec3(0.06965, 0, -0.7527)).norm(), kExact);
  const Pose toe = SensorPose(m, d, m.FindSensor("RFoot2"));
  EXPECT_LT((toe.p - Vec3(0.06965 + 0.02, 0.14, -0.7527 - 0.05)).norm(), kExact);
}

TEST(ForwardKinematics, HandComputedBentKnee) {
  // Pelvis at (1, 2, 1) turned 90° about the vertical; left knee flexed 90° (about axis 1).
  const Model m = LoadModel("lower-limb", "v1-markers");
  State s = State::Reference(m);
  SetRootPose(m, {AxisRotation(2, M_PI / 2), Vec3(1, 2, 1)}, s);  // pelvis 1-axis → world 2-axis
  s.R_jointP_jointC[m.FindJoint("LKnee")] = AxisRotation(0, -M_PI / 2);  // shank points backwards
  KinematicsData d(m);
  CalcForwardKinematics(m, s, d);
  // Hip: pelvis-local (-0.06965, 0, 0) → world (1, 2 - 0.06965, 1).
  const Vec3 hip(1, 2 - 0.06965, 1);
  EXPECT_LT((JointCentre(d, m.FindJoint("LHip")) - hip).norm(), kExact);
  const Vec3 knee = hip + Vec3(0, 0, -0.4097);
  EXPECT_LT((JointCentre(d, m.FindJoint("LKnee")) - knee).norm(), kExact);
  // Rx(−90°) maps the shank's −3-axis (down) onto the thigh's −2-axis (backwards);
  // the pelvis 2-axis is world −1, so backwards = world +1.
  const Vec3 ankle = knee + Vec3(0.3430, 0, 0);
  EXPECT_LT((JointCentre(d, m.FindJoint("LAnkle")) - ankle).norm(), kExact);
  const Mat3 R_shank = d.X_world_segment[m.FindSegment("LLowerLeg")].R;
  EXPECT_LT((R_shank.col(2) - Vec3(-1, 0, 0)).norm(), kExact);  // its 3-axis (ankle → knee) points forward: world −1
}

State RandomState(const Model& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State s = State::Reference(m);
  {
    const Vec3 p(u(rng), u(rng), 1.0 + u(rng));
    const Vec3 r(u(rng), u(rng), u(rng));
    SetRootPose(m, {ExpSO3(r), p}, s);
  }
  for (auto& R : s.R_jointP_jointC) R = ExpSO3(Vec3(u(rng), u(rng), u(rng)));
  return s;
}

TEST(ForwardKinematics, JointsHoldInEveryPosture) {
  const Model m = LoadModel("lower-limb", "v1-markers");
  std::mt19937 rng(1);
  KinematicsData d(m);
  for (int trial = 0; trial < 100; ++trial) {
    const State s = RandomState(m, rng);
    CalcForwardKinematics(m, s, d);
    CalcMotionSubspace(m, s, d);
    for (std::size_t j = 0; j < m.joints().size(); ++j) {
      const Joint& joint = m.joints()[j];
      const Vec3 from_parent = d.X_world_segment[joint.parent] * joint.X_parent_jointP.p;
      const Vec3 from_child = d.X_world_segment[joint.child] * joint.X_child_jointC.p;
      EXPECT_LT((from_parent - from_child).norm(), 1e-14);
      // The joint rotation is the relative rotation of the two joint frames.
      const Mat3 R_rel = (d.X_world_segment[joint.parent].R * joint.X_parent_jointP.R).transpose() *
                         d.X_world_segment[joint.child].R * joint.X_child_jointC.R;
      EXPECT_LT((R_rel - s.R_jointP_jointC[j]).cwiseAbs().maxCoeff(), 1e-14);
    }
    for (std::size_t k = 0; k < m.segments().size(); ++k) EXPECT_TRUE(IsRotation(d.X_world_segment[k].R, 1e-13));
  }
}

TEST(Jacobian, MatchesFiniteDifferences) {
  const Model m = LoadModel("lower-limb", "v2-combined");
  std::mt19937 rng(2);
  const int n = m.num_dof();
  KinematicsData d(m), dp(m), dm(m);
  Jacobian3 Jv(3, n), Jw(3, n);
  for (int trial = 0; trial < 20; ++trial) {
    const State s = RandomState(m, rng);
    CalcForwardKinematics(m, s, d);
    CalcMotionSubspace(m, s, d);
    for (std::size_t i = 0; i < m.sensors().size(); ++i) {
      const Pose X = SensorPose(m, d, static_cast<int>(i));
      CalcSegmentJacobians(m, d, m.sensors()[i].segment, X.p, Jv, Jw);
      for (int k = 0; k < n; ++k) {
        const double h = 1e-6;
        Eigen::VectorXd dq = Eigen::VectorXd::Zero(n);
        dq[k] = h;
        State sp = s, sm = s;
        Integrate(m, dq, sp);
        Integrate(m, -dq, sm);
        CalcForwardKinematics(m, sp, dp);
        CalcForwardKinematics(m, sm, dm);
        const Pose Xp = SensorPose(m, dp, static_cast<int>(i)), Xm = SensorPose(m, dm, static_cast<int>(i));
        const Vec3 v = (Xp.p - Xm.p) / (2 * h);
        EXPECT_LT((v - Jv.col(k)).norm(), kFiniteDiff) << "sensor " << i << " dof " << k;
        // World angular velocity: log(R₊ R₋ᵀ) / 2h.
        const Vec3 w = LogSO3(Xp.R * Xm.R.transpose()) / (2 * h);
        EXPECT_LT((w - Jw.col(k)).norm(), kFiniteDiff) << "sensor " << i << " dof " << k;
      }
    }
  }
}

}  // namespace
}  // namespace kinefit
