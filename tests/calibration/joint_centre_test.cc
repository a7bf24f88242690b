// The per-joint functional fit (thesis 6.6–6.12) on poses made up from a known centre.
#include "kinefit/calibration/joint_centre.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kinefit/common/error.h"
#include "kinefit/math/so3.h"

namespace kinefit {
namespace {

constexpr double kTight_m = 1e-9;
constexpr double kTolerance = 0.02;  // the default singular_ratio_tolerance

struct Frames {
  std::vector<Pose> K, L;
};

// Sensor poses of two segments joined at a centre with coordinates cK, cL in the two
// sensor frames; the relative rotation of frame i is `relative(i)`.
template <typename Relative>
Frames MakeFrames(const Vec3& cK, const Vec3& cL, int n, Relative relative) {
  Frames f;
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    Pose K{ExpSO3(Vec3(0.3 * std::sin(0.2 * t), 0.5 * std::cos(0.13 * t), 0.2 * t * 0.01)), Vec3(0.1 * t * 0.01, 0.2, 0.9)};
    Pose L;
    L.R = K.R * relative(t);
    L.p = K * cK - L.R * cL;  // (6.3): S_K cK + t_K = S_L cL + t_L
    f.K.push_back(K);
    f.L.push_back(L);
  }
  return f;
}

const Vec3 kCentreK(0.02, -0.03, -0.25), kCentreL(-0.04, 0.01, 0.18);

TEST(FitJointCentre, RecoversTheCentreOfABallJoint) {
  const Frames f = MakeFrames(kCentreK, kCentreL, 60, [](double t) {
    return MatrixFromBryant123(Vec3(0.6 * std::sin(0.1 * t), 0.4 * std::sin(0.17 * t + 1.0), 0.3 * std::cos(0.23 * t)));
  });
  const JointCentreFit fit = FitJointCentre(f.K, f.L, {}, kTolerance);
  EXPECT_EQ(fit.rank, JointCentreRank::kPoint);
  EXPECT_LT((fit.c_sensorK - kCentreK).norm(), kTight_m);
  EXPECT_LT((fit.c_sensorL - kCentreL).norm(), kTight_m);
  EXPECT_LT(fit.delta_max_m, kTight_m);
  EXPECT_LT(fit.rms_m, kTight_m);
  EXPECT_EQ(fit.frames, 60);
  // Singular values come largest first.
  for (int k = 1; k < 6; ++k) EXPECT_LE(fit.singular_values(k), fit.singular_values(k - 1));
  // The world centre (6.11) is where both segments put it.
  EXPECT_LT((JointCentreWorld(f.K[7], f.L[7], fit.c_sensorK, fit.c_sensorL) - f.K[7] * kCentreK).norm(), kTight_m);
}

TEST(FitJointCentre, RotationAboutOneAxisGivesTheAxis) {
  const Vec3 axis_K = Vec3(1.0, 0.2, -0.1).normalized();
  const Frames f = MakeFrames(kCentreK, kCentreL, 60, [&](double t) { return ExpSO3(1.2 * std::sin(0.1 * t) * axis_K); });
  const JointCentreFit fit = FitJointCentre(f.K, f.L, {}, kTolerance);
  ASSERT_EQ(fit.rank, JointCentreRank::kAxis);
  EXPECT_NEAR(std::abs(fit.axis_sensorK.normalized().dot(axis_K)), 1.0, 1e-12);
  // Every point c + λv fits; the returned one lies on the true axis line.
  const Vec3 off_line = (fit.c_sensorK - kCentreK) - (fit.c_sensorK - kCentreK).dot(axis_K) * axis_K;
  EXPECT_LT(off_line.norm(), kTight_m);
  EXPECT_LT(fit.delta_max_m, kTight_m);
  EXPECT_LT(fit.singular_values(5) / fit.singular_values(0), 1e-12);
}

TEST(FitJointCentre, NoRotationLocatesNothing) {
  const Mat3 fixed = MatrixFromBryant123(Vec3(0.3, -0.2, 0.1));
  const Frames f = MakeFrames(kCentreK, kCentreL, 60, [&](double) { return fixed; });
  const JointCentreFit fit = FitJointCentre(f.K, f.L, {}, kTolerance);
  EXPECT_EQ(fit.rank, JointCentreRank::kNone);
  // Three singular values ≈ 0 (thesis: rank 3).
  EXPECT_LT(fit.singular_values(3) / fit.singular_values(0), 1e-12);
}

TEST(FitJointCentre, FewerThanThreeFramesLocateNothing) {
  const Frames f = MakeFrames(kCentreK, kCentreL, 2, [](double t) { return ExpSO3(Vec3(0.5 * t, 0.3, 0.0)); });
  EXPECT_EQ(FitJointCentre(f.K, f.L, {}, kTolerance).rank, JointCentreRank::kNone);
}

TEST(FitJointCentre, WeightsDropFrames) {
  Frames f = MakeFrames(kCentreK, kCentreL, 40, [](double t) {
    return MatrixFromBryant123(Vec3(0.6 * std::sin(0.1 * t), 0.4 * std::sin(0.17 * t + 1.0), 0.3 * std::cos(0.23 * t)));
  });
  std::vector<double> w(40, 1.0);
  f.L[5].p += Vec3(0.5, 0.0, 0.0);  // a gross outlier with weight 0
  w[5] = 0.0;
  const JointCentreFit fit = FitJointCentre(f.K, f.L, w, kTolerance);
  EXPECT_LT((fit.c_sensorK - kCentreK).norm(), kTight_m);
}

TEST(FitJointCentre, MismatchedListsAreAnInputError) {
  const std::vector<Pose> a(5), b(4);
  try {
    (void)FitJointCentre(a, b, {}, kTolerance);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("differ in length"), std::string::npos) << e.what();
  }
}

TEST(ClosestPointOnLine, CrossingAndParallelLines) {
  // Line x-axis through (0, 0, 1) and the z-axis through (0.3, 0, 0): closest at x = 0.3.
  EXPECT_NEAR(ClosestPointOnLine(Vec3(0, 0, 1), Vec3(2, 0, 0), Vec3(0.3, 0, 0), Vec3(0, 0, 1)), 0.15, 1e-15);
  // Parallel: the point nearest q0.
  EXPECT_NEAR(ClosestPointOnLine(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.7, 1, 0), Vec3(-3, 0, 0)), 0.7, 1e-15);
}

}  // namespace
}  // namespace kinefit
