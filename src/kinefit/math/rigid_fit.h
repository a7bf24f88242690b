// Least-squares rigid fit of corresponding points (thesis appendix 11.3, Arun/Kabsch):
// centroids, H = Σ wᵢ qᵢ q'ᵢᵀ, SVD, reflection fixed so det R = +1.
#pragma once

#include <span>

#include "kinefit/math/pose.h"

namespace kinefit {

struct RigidFitResult {
  Pose X_world_local;   // maps the local points onto the world points
  double rms_m = 0.0;   // weighted RMS of the residuals |X·local − world|
  double max_m = 0.0;   // largest residual
};

// Finds X minimising Σ wᵢ |X·p_localᵢ − p_worldᵢ|². Points with weight 0 are ignored.
// Throws InputError when fewer than 3 points have positive weight or when they are
// (nearly) collinear: their spread orthogonal to the best line is below
// `collinear_tolerance_m`, so the rotation about that line is undetermined.
RigidFitResult FitRigid(std::span<const Vec3> p_local, std::span<const Vec3> p_world,
                        std::span<const double> weights = {}, double collinear_tolerance_m = 1e-6);

}  // namespace kinefit
