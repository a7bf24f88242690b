#include "kinefit/math/so3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace kinefit {
namespace {

// Round trips are exact up to a few ulps of the operations involved.
constexpr double kRoundTrip = 1e-12;
// Finite-difference Jacobians with central differences, h = 1e-6: error O(h²) + O(eps/h).
constexpr double kFiniteDiff = 1e-8;

double MaxAbs(const Mat3& M) { return M.cwiseAbs().maxCoeff(); }

std::vector<Mat3> RandomRotations(int n, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<Mat3> out;
  for (int i = 0; i < n; ++i) {
    Quat q(g(rng), g(rng), g(rng), g(rng));
    out.push_back(q.normalized().toRotationMatrix());
  }
  return out;
}

// Rotation vectors at the edges: zero, tiny, near π, exactly π about axes and diagonals.
std::vector<Vec3> EdgeRotationVectors() {
  std::vector<Vec3> v{Vec3::Zero(), Vec3(1e-12, 0, 0), Vec3(1e-9, -2e-9, 3e-9), Vec3(5e-5, 5e-5, 0),
                      Vec3(1e-4, 0, 0),  Vec3(0, 0, 1e-3)};
  const Vec3 axes[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), Vec3(1, 1, 1).normalized(),
                       Vec3(1, -2, 0.5).normalized()};
  for (const Vec3& a : axes) {
    for (double d : {0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3, 2e-3}) v.push_back((M_PI - d) * a);
  }
  return v;
}

TEST(SO3, ExpIsARotation) {
  for (const Vec3& r : EdgeRotationVectors()) EXPECT_TRUE(IsRotation(ExpSO3(r), 1e-14)) << r.transpose();
}

TEST(SO3, ExpMatchesEigenAngleAxis) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 r(u(rng), u(rng), u(rng));
    if (r.norm() > M_PI) continue;
    const Mat3 expected = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix();
    EXPECT_LT(MaxAbs(ExpSO3(r) - expected), kRoundTrip);
  }
}

TEST(SO3, LogExpRoundTripRandom) {
  for (const Mat3& R : RandomRotations(5000)) {
    const Vec3 r = LogSO3(R);
    EXPECT_LE(r.norm(), M_PI + 1e-15);
    EXPECT_LT(MaxAbs(ExpSO3(r) - R), kRoundTrip);
  }
}

TEST(SO3, LogExpRoundTripEdges) {
  for (const Vec3& r : EdgeRotationVectors()) {
    const Mat3 R = ExpSO3(r);
    const Vec3 back = LogSO3(R);
    EXPECT_LT(MaxAbs(ExpSO3(back) - R), kRoundTrip) << r.transpose();
    // Away from exactly π the vector itself comes back (at π, ±axis are the same rotation).
    if (r.norm() < M_PI - 1e-9) EXPECT_LT((back - r).norm(), kRoundTrip) << r.transpose();
    EXPECT_TRUE(back.allFinite());
  }
}

TEST(SO3, LogOfIdentityIsZero) { EXPECT_EQ(LogSO3(Mat3::Identity()), Vec3::Zero()); }

TEST(SO3, RightJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    Vec3 r(u(rng), u(rng), u(rng));
    if (trial == 0) r = Vec3(1e-6, 0, 0);
    const Mat3 Jr = RightJacobianSO3(r);
    const Mat3 JrInv = RightJacobianInverseSO3(r);
    EXPECT_LT(MaxAbs(Jr * JrInv - Mat3::Identity()), 1e-12);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Vec3 dk = Vec3::Unit(k) * h;
      // Jr: ExpSO3(r + δ) = ExpSO3(r) ExpSO3(Jr δ)  ⇒ Jr e_k ≈ log(Exp(r)ᵀ Exp(r+h e_k)) / h
      const Vec3 col = (LogSO3(ExpSO3(r).transpose() * ExpSO3(r + dk)) -
                        LogSO3(ExpSO3(r).transpose() * ExpSO3(r - dk))) / (2 * h);
      EXPECT_LT((col - Jr.col(k)).norm(), kFiniteDiff);
      const Vec3 col_inv = (LogSO3(ExpSO3(r) * ExpSO3(dk)) - LogSO3(ExpSO3(r) * ExpSO3(-dk))) / (2 * h);
      EXPECT_LT((col_inv - JrInv.col(k)).norm(), kFiniteDiff);
    }
  }
}

TEST(SO3, QuaternionRoundTrip) {
  for (const Mat3& R : RandomRotations(2000)) {
    const Quat q = QuatFromMatrix(R);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT(MaxAbs(MatrixFromQuat(q) - R), kRoundTrip);
  }
  for (const Vec3& r : EdgeRotationVectors()) {
    const Mat3 R = ExpSO3(r);
    EXPECT_LT(MaxAbs(MatrixFromQuat(QuatFromMatrix(R)) - R), kRoundTrip);
  }
}

TEST(SO3, OrthonormalizeRecoversRotation) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1e-3);
  for (const Mat3& R : RandomRotations(200)) {
    Mat3 noisy = R;
    for (int i = 0; i < 9; ++i) noisy(i / 3, i % 3) += g(rng);
    const Mat3 Q = Orthonormalize(noisy);
    EXPECT_TRUE(IsRotation(Q, 1e-13));
    EXPECT_LT(MaxAbs(Q - R), 1e-2);
    EXPECT_LT(MaxAbs(Orthonormalize(R) - R), kRoundTrip);
  }
  // A reflection becomes the nearest proper rotation.
  EXPECT_GT(Orthonormalize(-Mat3::Identity() + 1e-3 * Mat3::Ones()).determinant(), 0.0);
}

TEST(SO3, IsRotationRejects) {
  EXPECT_FALSE(IsRotation(-Mat3::Identity()));
  EXPECT_FALSE(IsRotation(2.0 * Mat3::Identity()));
  Mat3 nan = Mat3::Identity();
  nan(0, 0) = NAN;
  EXPECT_FALSE(IsRotation(nan));
}

TEST(SO3, SlerpEndpointsMidpointAndConstantSpeed) {
  const auto Rs = RandomRotations(200, 19);
  for (std::size_t i = 0; i + 1 < Rs.size(); i += 2) {
    const Mat3& A = Rs[i];
    const Mat3& B = Rs[i + 1];
    EXPECT_LT(MaxAbs(Slerp(A, B, 0.0) - A), kRoundTrip);
    EXPECT_LT(MaxAbs(Slerp(A, B, 1.0) - B), 1e-11);
    const double total = LogSO3(A.transpose() * B).norm();
    const Mat3 M = Slerp(A, B, 0.25);
    EXPECT_NEAR(LogSO3(A.transpose() * M).norm(), 0.25 * total, 1e-12);
    EXPECT_NEAR(LogSO3(M.transpose() * B).norm(), 0.75 * total, 1e-11);
  }
  // Agrees with quaternion slerp.
  const Mat3 A = Rs[0], B = Rs[1];
  const Quat qa = QuatFromMatrix(A);
  Quat qb = QuatFromMatrix(B);
  EXPECT_LT(MaxAbs(Slerp(A, B, 0.3) - qa.slerp(0.3, qb).toRotationMatrix()), 1e-12);
}

TEST(SO3, AxisRotationIsRightHanded) {
  // Rotating the 1-axis by +90° about the 3-axis gives the 2-axis.
  EXPECT_LT((AxisRotation(2, M_PI / 2) * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-15);
  EXPECT_LT((AxisRotation(0, M_PI / 2) * Vec3::UnitY() - Vec3::UnitZ()).norm(), 1e-15);
  EXPECT_LT((AxisRotation(1, M_PI / 2) * Vec3::UnitZ() - Vec3::UnitX()).norm(), 1e-15);
}

TEST(Bryant, MatchesHandComputedMatrix) {
  // a2 = 90° only: R = R2(90°), mapping the 3-axis to the 1-axis.
  const Mat3 R = MatrixFromBryant123(Vec3(0, M_PI / 2, 0));
  EXPECT_LT((R * Vec3::UnitZ() - Vec3::UnitX()).norm(), 1e-15);
  // The sequence is intrinsic: R1(a)·R2(b)·R3(c).
  const Vec3 a(0.3, -0.4, 1.1);
  EXPECT_LT(MaxAbs(MatrixFromBryant123(a) - AxisRotation(0, 0.3) * AxisRotation(1, -0.4) * AxisRotation(2, 1.1)),
            1e-15);
  // Element formulas.
  const Mat3 M = MatrixFromBryant123(a);
  EXPECT_NEAR(M(0, 2), std::sin(-0.4), 1e-15);
  EXPECT_NEAR(M(1, 2), -std::sin(0.3) * std::cos(-0.4), 1e-15);
}

TEST(Bryant, RoundTripRandom) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u1(-M_PI + 1e-9, M_PI);
  std::uniform_real_distribution<double> u2(-M_PI / 2 + 1e-6, M_PI / 2 - 1e-6);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 a(u1(rng), u2(rng), u1(rng));
    const Vec3 back = Bryant123FromMatrix(MatrixFromBryant123(a));
    EXPECT_LT((back - a).norm(), 1e-9) << a.transpose();  // angles near the lock lose digits: 1e-9 at 1e-6 rad away
    EXPECT_LT(MaxAbs(MatrixFromBryant123(back) - MatrixFromBryant123(a)), kRoundTrip);
  }
  for (const Mat3& R : RandomRotations(5000, 29)) {
    EXPECT_LT(MaxAbs(MatrixFromBryant123(Bryant123FromMatrix(R)) - R), kRoundTrip);
  }
}

TEST(Bryant, GimbalLockIsHandledWithoutNaN) {
  for (double sign : {1.0, -1.0}) {
    for (double a1 : {-2.5, -0.3, 0.0, 0.7, 3.0}) {
      for (double a3 : {-1.0, 0.0, 0.4}) {
        const Vec3 a(a1, sign * M_PI / 2, a3);
        const Mat3 R = MatrixFromBryant123(a);
        const Vec3 back = Bryant123FromMatrix(R);
        ASSERT_TRUE(back.allFinite());
        EXPECT_EQ(back.z(), 0.0);  // the documented choice: all of the rotation in a1
        EXPECT_NEAR(back.y(), sign * M_PI / 2, 1e-7);
        EXPECT_LT(MaxAbs(MatrixFromBryant123(back) - R), kRoundTrip) << a.transpose();
      }
    }
  }
}

TEST(Bryant, IdentityAndPiRotations) {
  EXPECT_LT(Bryant123FromMatrix(Mat3::Identity()).norm(), 1e-15);
  for (int k = 0; k < 3; ++k) {
    const Mat3 R = AxisRotation(k, M_PI);
    const Vec3 back = Bryant123FromMatrix(R);
    EXPECT_TRUE(back.allFinite());
    EXPECT_LT(MaxAbs(MatrixFromBryant123(back) - R), kRoundTrip);
  }
}

}  // namespace
}  // namespace kinefit

namespace kinefit {
namespace {
TEST(SO3, ReOrthonormalizeSquaresTheError) {
  const Mat3 R = ExpSO3(Vec3(0.3, -1.2, 2.0));
  Mat3 E;
  E << 1, 2, -1, 0.5, -3, 2, 1, 1, 1;
  const Mat3 noisy = R + 1e-5 * E;
  const double before = (noisy.transpose() * noisy - Mat3::Identity()).cwiseAbs().maxCoeff();
  const Mat3 fixed = ReOrthonormalize(noisy);
  const double after = (fixed.transpose() * fixed - Mat3::Identity()).cwiseAbs().maxCoeff();
  EXPECT_GT(before, 1e-5);
  EXPECT_LT(after, 10.0 * before * before);
  EXPECT_LT((fixed - Orthonormalize(noisy)).cwiseAbs().maxCoeff(), 1e-9);
}
}  // namespace
}  // namespace kinefit
