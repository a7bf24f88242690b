// The marker noise the data show, and what it does to the per-joint solution (steps.h).
#include <Eigen/Cholesky>
#include <cmath>

#include "kinefit/calibration/steps.h"

namespace kinefit::calib {

namespace {

// Small-angle covariance of a rigid fit's rotation (source frame) for isotropic marker
// noise sigma² per coordinate: sigma² (Σ_k |r_k|² I − r_k r_kᵀ)⁻¹, r_k the centred layout
// (the inverse of the fit's information matrix, as for a rigid body's inertia).
Mat3 RotationCovariance(const std::vector<Vec3>& p_cluster, double sigma2) {
  Mat3 info = Mat3::Zero();
  for (const Vec3& r : p_cluster) info += r.squaredNorm() * Mat3::Identity() - r * r.transpose();
  return sigma2 * info.inverse();
}

}  // namespace

std::vector<SourceNoise> EstimateSourceNoise(const std::vector<PoseSource>& sources, const std::vector<ExerciseSamples>& exercises,
                                             const SourcePoses& poses) {
  std::vector<SourceNoise> noise(sources.size());
  for (std::size_t g = 0; g < sources.size(); ++g) {
    const PoseSource& src = sources[g];
    if (src.kind != SourceKind::kCluster) continue;
    const std::size_t n = src.markers.size();
    // The residuals' change from one frame to the next, over pairs of consecutive frames
    // that see every marker: independent noise gives E|Δr|² = 2 σ² (3 n − 6) (6 pose
    // parameters fitted per frame), while soft tissue, which moves the markers against
    // each other slowly, hardly changes between frames. That jitter is what turns the
    // fitted rotation from frame to frame and biases the per-joint solution; the slow
    // deformation does neither in this way. Frames left out (quality 0) do not count.
    double sum_sq = 0.0, dof = 0.0;
    std::vector<Vec3> r(n), r_last(n);
    for (std::size_t e = 0; e < exercises.size(); ++e) {
      bool last_complete = false;
      for (std::size_t f = 0; f < poses.frames(e); ++f) {
        bool complete = poses.quality(e, f, static_cast<int>(g)) > 0.0;
        const auto frame = exercises[e].frame(f);
        for (std::size_t k = 0; k < n && complete; ++k) {
          const Sample& s = frame[src.markers[k]];
          complete = s.valid();
          if (complete) r[k] = poses.pose(e, f, static_cast<int>(g)) * src.p_cluster[k] - s.p_world;
        }
        if (complete && last_complete) {
          for (std::size_t k = 0; k < n; ++k) sum_sq += (r[k] - r_last[k]).squaredNorm();
          dof += 2.0 * (3.0 * static_cast<double>(n) - 6.0);
        }
        last_complete = complete;
        if (complete) std::swap(r, r_last);
      }
    }
    if (dof <= 0.0) continue;
    SourceNoise& out = noise[g];
    out.known = true;
    out.sigma_m = std::sqrt(sum_sq / dof);
    out.cov_rotation = RotationCovariance(src.p_cluster, out.sigma_m * out.sigma_m);
    out.var_position_m2 = out.sigma_m * out.sigma_m / static_cast<double>(n);
  }
  return noise;
}

double RelativeRotationNoise(const SourceNoise& K, const SourceNoise& L) {
  if (!K.known || !L.known) return 0.0;
  return std::sqrt(2.0 * (K.cov_rotation.trace() + L.cov_rotation.trace()));
}

Vec3 PredictedCentreBias(std::span<const Pose> XK, std::span<const Pose> XL, std::span<const double> weights, const Vec3& c_sensorK,
                         const Vec3& c_sensorL, const SourceNoise& nK, const SourceNoise& nL) {
  if (!nK.known || !nL.known || XK.empty()) return Vec3::Zero();
  // (6.6) with noisy rotations R̃ = R exp([δθ]×), E[δθ δθᵀ] = Σ (source frame): to second
  // order E[R̃] = R (I − C/2) and E[[δθ]×ᵀ[δθ]×] = C with C = tr(Σ) I − Σ. With M = Σ AᵢᵀAᵢ
  // the least-squares solution then moves by −M⁻¹ Σ (Aᵢᵀ E[δAᵢ] + E[δAᵢᵀ δAᵢ]) x, whose
  // frame term is ½ [[C_K, R_KᵀR_L C_L], [R_LᵀR_K C_K, C_L]] (errors in variables: the
  // centre shrinks towards the sensors). Position noise is independent and adds no bias.
  const Mat3 CK = nK.cov_rotation.trace() * Mat3::Identity() - nK.cov_rotation;
  const Mat3 CL = nL.cov_rotation.trace() * Mat3::Identity() - nL.cov_rotation;
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
  const Vec3 CKc = CK * c_sensorK, CLc = CL * c_sensorL;
  for (std::size_t i = 0; i < XK.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    const Mat3 R_KL = XK[i].R.transpose() * XL[i].R;
    M.block<3, 3>(0, 0) += w * Mat3::Identity();
    M.block<3, 3>(3, 3) += w * Mat3::Identity();
    M.block<3, 3>(0, 3) -= w * R_KL;
    M.block<3, 3>(3, 0) -= w * R_KL.transpose();
    d.head<3>() += 0.5 * w * (CKc + R_KL * CLc);
    d.tail<3>() += 0.5 * w * (R_KL.transpose() * CKc + CLc);
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(M);
  if (ldlt.info() != Eigen::Success) return Vec3::Zero();
  const Eigen::Matrix<double, 6, 1> bias = -ldlt.solve(d);
  return bias.allFinite() ? Vec3(bias.head<3>()) : Vec3::Zero();
}

}  // namespace kinefit::calib
