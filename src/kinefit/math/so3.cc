#include "kinefit/math/so3.h"

#include <Eigen/SVD>
#include <cmath>

namespace kinefit {

Mat3 Hat(const Vec3& a) {
  Mat3 m;
  m << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return m;
}

Mat3 ExpSO3(const Vec3& r) {
  const double theta2 = r.squaredNorm();
  const double theta = std::sqrt(theta2);
  double a, b;  // R = I + a·K + b·K², K = Hat(r)
  if (theta < 1e-4) {
    a = 1.0 - theta2 / 6.0 + theta2 * theta2 / 120.0;
    b = 0.5 - theta2 / 24.0 + theta2 * theta2 / 720.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const Mat3 K = Hat(r);
  return Mat3::Identity() + a * K + b * K * K;
}

Vec3 LogSO3(const Mat3& R) {
  const Vec3 w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin θ · axis
  const double cos_theta = std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0);
  const double sin_theta = 0.5 * w.norm();
  const double theta = std::atan2(sin_theta, cos_theta);
  if (theta < 1e-4) {
    // θ/sinθ ≈ 1 + θ²/6; the skew part is accurate here.
    return 0.5 * (1.0 + theta * theta / 6.0) * w;
  }
  if (theta < M_PI - 1e-3) {
    return (theta / (2.0 * sin_theta)) * w;
  }
  // Near π the skew part vanishes: take the axis from R + Rᵀ = 2 cosθ I + 2(1−cosθ) n nᵀ.
  const Mat3 S = 0.5 * (R + R.transpose()) - cos_theta * Mat3::Identity();  // (1−cosθ) n nᵀ
  int k = 0;
  S.diagonal().maxCoeff(&k);
  Vec3 n = S.col(k) / std::sqrt(std::max(S(k, k), 1e-300));
  n.normalize();
  if (n.dot(w) < 0.0) n = -n;  // sign from the (small but meaningful) skew part
  return theta * n;
}

Mat3 RightJacobianSO3(const Vec3& r) {
  const double theta2 = r.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 K = Hat(r);
  double a, b;
  if (theta < 1e-4) {
    a = 0.5 - theta2 / 24.0;
    b = 1.0 / 6.0 - theta2 / 120.0;
  } else {
    a = (1.0 - std::cos(theta)) / theta2;
    b = (theta - std::sin(theta)) / (theta2 * theta);
  }
  return Mat3::Identity() - a * K + b * K * K;
}

Mat3 RightJacobianInverseSO3(const Vec3& r) {
  const double theta2 = r.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 K = Hat(r);
  double c;
  if (theta < 1e-4) {
    c = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    c = 1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  }
  return Mat3::Identity() + 0.5 * K + c * K * K;
}

Mat3 Orthonormalize(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU();
  const Mat3 V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  return U * V.transpose();
}

Mat3 ReOrthonormalize(const Mat3& R) { return 0.5 * R * (3.0 * Mat3::Identity() - R.transpose() * R); }

bool IsRotation(const Mat3& R, double tolerance) {
  if (!R.allFinite()) return false;
  const double err = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  return err <= tolerance && R.determinant() > 0.0;
}

Quat QuatFromMatrix(const Mat3& R) {
  Quat q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

Mat3 MatrixFromQuat(const Quat& q) { return q.normalized().toRotationMatrix(); }

Mat3 Slerp(const Mat3& R0, const Mat3& R1, double t) {
  return R0 * ExpSO3(t * LogSO3(R0.transpose() * R1));
}

Mat3 AxisRotation(int axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Mat3 R = Mat3::Identity();
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  R(i, i) = c;
  R(i, j) = -s;
  R(j, i) = s;
  R(j, j) = c;
  return R;
}

Mat3 MatrixFromBryant123(const Vec3& a) {
  return AxisRotation(0, a.x()) * AxisRotation(1, a.y()) * AxisRotation(2, a.z());
}

Vec3 Bryant123FromMatrix(const Mat3& R) {
  // R = R1(a)R2(b)R3(c):
  //   R(0,2) = sin b,  R(1,2) = −sin a cos b,  R(2,2) = cos a cos b,
  //   R(0,1) = −cos b sin c,  R(0,0) = cos b cos c.
  const double sb = std::clamp(R(0, 2), -1.0, 1.0);
  const double cb = std::hypot(R(0, 0), R(0, 1));
  const double b = std::atan2(sb, cb);
  if (cb > 1e-12) {
    const double a = std::atan2(-R(1, 2), R(2, 2));
    const double c = std::atan2(-R(0, 1), R(0, 0));
    return {a, b, c};
  }
  // Gimbal lock: with c = 0, R(1,0) = sin a sin b and R(1,1) = cos a.
  const double a = std::atan2(R(1, 0) * (sb > 0.0 ? 1.0 : -1.0), R(1, 1));
  return {a, b, 0.0};
}

}  // namespace kinefit
