#include "kinefit/calibration/joint_centre.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <string>

#include "kinefit/common/error.h"

namespace kinefit {

JointCentreFit FitJointCentre(std::span<const Pose> X_world_sensorK, std::span<const Pose> X_world_sensorL,
                              std::span<const double> weights, double singular_ratio_tolerance) {
  const std::size_t n = X_world_sensorK.size();
  if (X_world_sensorL.size() != n || (!weights.empty() && weights.size() != n)) {
    throw InputError("joint centre fit: pose lists differ in length (" + std::to_string(n) + ", " +
                     std::to_string(X_world_sensorL.size()) + ", " + std::to_string(weights.size()) + " weights)");
  }
  JointCentreFit fit;
  fit.frames = static_cast<int>(n);
  if (n < 3) return fit;  // kNone: fewer than 3 frames never determine 6 unknowns robustly

  // Stacked system (6.6), each frame's three rows scaled by √weight.
  Eigen::MatrixXd A(3 * n, 6);
  Eigen::VectorXd b(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : std::sqrt(std::max(weights[i], 0.0));
    const auto r = static_cast<Eigen::Index>(3 * i);
    A.block<3, 3>(r, 0) = w * X_world_sensorK[i].R;
    A.block<3, 3>(r, 3) = -w * X_world_sensorL[i].R;
    b.segment<3>(r) = w * (X_world_sensorL[i].p - X_world_sensorK[i].p);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  fit.singular_values = svd.singularValues();
  const double w_max = fit.singular_values(0);
  const double tol = singular_ratio_tolerance * w_max;
  int zeros = 0;
  for (int k = 0; k < 6; ++k) zeros += fit.singular_values(k) < tol ? 1 : 0;
  if (w_max <= 0.0 || zeros >= 2) {
    // Rank ≤ 4: the relative rotation hardly changed (three ≈ 0), or so little that
    // noise decides the rest. The thesis: "Weitere Informationen können nicht gewonnen werden."
    fit.rank = JointCentreRank::kNone;
    return fit;
  }
  fit.rank = zeros == 1 ? JointCentreRank::kAxis : JointCentreRank::kPoint;

  // c = V W' Uᵀ b (6.10), with 1/w6 replaced by 0 when w6 ≈ 0 (the point of the axis
  // with the smallest norm).
  const Eigen::VectorXd Utb = svd.matrixU().transpose() * b;
  Eigen::Matrix<double, 6, 1> c = Eigen::Matrix<double, 6, 1>::Zero();
  for (int k = 0; k < 6; ++k) {
    if (fit.singular_values(k) >= tol) c += svd.matrixV().col(k) * (Utb(k) / fit.singular_values(k));
  }
  fit.c_sensorK = c.head<3>();
  fit.c_sensorL = c.tail<3>();
  if (fit.rank == JointCentreRank::kAxis) {
    const Eigen::Matrix<double, 6, 1> v = svd.matrixV().col(5);
    fit.axis_sensorK = v.head<3>();
    fit.axis_sensorL = v.tail<3>();
  }
  const GapStats gap = CalcJointGap(X_world_sensorK, X_world_sensorL, fit.c_sensorK, fit.c_sensorL);
  fit.delta_max_m = gap.delta_max_m;
  fit.rms_m = gap.rms_m;
  return fit;
}

GapStats CalcJointGap(std::span<const Pose> X_world_sensorK, std::span<const Pose> X_world_sensorL,
                      const Vec3& c_sensorK, const Vec3& c_sensorL) {
  GapStats g;
  if (X_world_sensorK.empty()) return g;
  double sq = 0.0;
  for (std::size_t i = 0; i < X_world_sensorK.size(); ++i) {
    const double e = ((X_world_sensorK[i] * c_sensorK) - (X_world_sensorL[i] * c_sensorL)).norm();
    g.delta_max_m = std::max(g.delta_max_m, e);
    sq += e * e;
  }
  g.rms_m = std::sqrt(sq / static_cast<double>(X_world_sensorK.size()));
  return g;
}

double ClosestPointOnLine(const Vec3& p0, const Vec3& d, const Vec3& q0, const Vec3& u) {
  // Minimise |p0 + λd − q0 − μu|²: normal equations of the 2×2 problem.
  const double dd = d.dot(d), uu = u.dot(u), du = d.dot(u);
  const Vec3 w = p0 - q0;
  const double det = dd * uu - du * du;
  if (dd <= 0.0) return 0.0;
  if (uu <= 0.0 || det <= 1e-12 * dd * uu) return -d.dot(w) / dd;  // parallel: closest to q0
  return (du * u.dot(w) - uu * d.dot(w)) / det;
}

}  // namespace kinefit
