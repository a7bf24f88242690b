#include "kinefit/math/rigid_fit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "kinefit/common/error.h"

namespace kinefit {

namespace {
// Spread of points orthogonal to their principal line: sqrt of the middle eigenvalue of
// the weighted covariance (zero for collinear points).
double OffLineSpread(std::span<const Vec3> p, std::span<const double> w, const Vec3& centroid, double wsum) {
  Mat3 C = Mat3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 d = p[i] - centroid;
    C += w[i] * d * d.transpose();
  }
  C /= wsum;
  Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  return std::sqrt(std::max(es.eigenvalues()(1), 0.0));
}
}  // namespace

RigidFitResult FitRigid(std::span<const Vec3> p_local, std::span<const Vec3> p_world,
                        std::span<const double> weights, double collinear_tolerance_m) {
  const std::size_t n = p_local.size();
  if (p_world.size() != n || (!weights.empty() && weights.size() != n)) {
    throw InputError("rigid fit: point lists differ in length (" + std::to_string(n) + " local, " +
                     std::to_string(p_world.size()) + " world, " + std::to_string(weights.size()) + " weights)");
  }
  std::vector<double> w(n, 1.0);
  if (!weights.empty()) w.assign(weights.begin(), weights.end());
  double wsum = 0.0;
  int used = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(w[i] >= 0.0) || !std::isfinite(w[i])) throw InputError("rigid fit: weights must be finite and >= 0");
    if (w[i] > 0.0) {
      if (!p_local[i].allFinite() || !p_world[i].allFinite()) {
        throw InputError("rigid fit: point " + std::to_string(i) + " is not finite");
      }
      wsum += w[i];
      ++used;
    }
  }
  if (used < 3) {
    throw InputError("rigid fit: needs at least 3 points with positive weight, got " + std::to_string(used));
  }
  Vec3 c_local = Vec3::Zero(), c_world = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    c_local += w[i] * p_local[i];
    c_world += w[i] * p_world[i];
  }
  c_local /= wsum;
  c_world /= wsum;
  const double spread = std::min(OffLineSpread(p_local, w, c_local, wsum), OffLineSpread(p_world, w, c_world, wsum));
  if (spread < collinear_tolerance_m) {
    throw InputError("rigid fit: the points are collinear (spread off their common line " + std::to_string(spread) +
                     " m < " + std::to_string(collinear_tolerance_m) +
                     " m), so the rotation about that line is undetermined; use 3 points not on one line");
  }
  Mat3 H = Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) H += w[i] * (p_local[i] - c_local) * (p_world[i] - c_world).transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3 U = svd.matrixU();
  Mat3 V = svd.matrixV();
  // Reflection case (det = −1): flip the axis of the smallest singular value.
  if ((V * U.transpose()).determinant() < 0.0) V.col(2) = -V.col(2);
  RigidFitResult result;
  result.X_world_local.R = V * U.transpose();
  result.X_world_local.p = c_world - result.X_world_local.R * c_local;
  double sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (w[i] <= 0.0) continue;
    const double e = (result.X_world_local * p_local[i] - p_world[i]).norm();
    sq += w[i] * e * e;
    result.max_m = std::max(result.max_m, e);
  }
  result.rms_m = std::sqrt(sq / wsum);
  return result;
}

}  // namespace kinefit
