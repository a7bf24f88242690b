// The functional centre of a ball joint from the poses of one sensor on each of its two
// segments (thesis 6.3, method.md §4.1). The centre has constant coordinates c_sensorK and
// c_sensorL in the two sensor frames, so for every frame i
//   S_iK c_sensorK + t_iK = S_iL c_sensorL + t_iL                                   (6.3)
// and all frames stacked give [S_iK −S_iL][c_sensorK; c_sensorL] = t_iL − t_iK (6.6),
// solved in the least-squares sense by the SVD (6.8–6.10).
#pragma once

#include <Eigen/Core>
#include <span>

#include "kinefit/math/pose.h"

namespace kinefit {

// How many directions of (c_sensorK, c_sensorL) the motion determined.
enum class JointCentreRank {
  kPoint,  // six singular values clearly > 0: the centre is a point (a ball joint moved about ≥ 2 axes)
  kAxis,   // the smallest ≈ 0: rotation about one fixed axis; the solution is a line (typical knee)
  kNone,   // three (or two) ≈ 0: no rotation in the joint; nothing can be located
};

struct JointCentreFit {
  JointCentreRank rank = JointCentreRank::kNone;
  // The centre in both sensor frames (6.10); for kAxis the point of the axis with the
  // smallest |c| (1/w6 set to 0 in W', as the thesis proposes).
  Vec3 c_sensorK = Vec3::Zero();
  Vec3 c_sensorL = Vec3::Zero();
  // kAxis: the null vector v of the stacked matrix, split into its halves; every point
  // c + λ·(axis_sensorK, axis_sensorL) fits the data equally well. Unit 6-vector, so
  // each half has length ≈ 1/√2.
  Vec3 axis_sensorK = Vec3::Zero();
  Vec3 axis_sensorL = Vec3::Zero();
  // Singular values of the stacked matrix, largest first (the thesis sorts them the
  // other way, w1 ≤ … ≤ w6).
  Eigen::Matrix<double, 6, 1> singular_values = Eigen::Matrix<double, 6, 1>::Zero();
  double delta_max_m = 0.0;  // (6.12): the largest gap |x_iK − x_iL| over the frames used
  double rms_m = 0.0;        // RMS of that gap
  int frames = 0;
};

// Fits the centre to n ≥ 3 pairs of sensor poses (X_world_sensorK[i], X_world_sensorL[i])
// with optional per-frame weights (empty: all 1). `singular_ratio_tolerance`: a singular
// value counts as ≈ 0 when it is below this fraction of the largest one. The ratio does
// not depend on the number of frames; it is about half the RMS rotation (radians) the
// frames show about the weakest direction, so 0.02 means ≈ 2.3°.
JointCentreFit FitJointCentre(std::span<const Pose> X_world_sensorK, std::span<const Pose> X_world_sensorL,
                              std::span<const double> weights, double singular_ratio_tolerance);

// The gap statistics (6.12) of a given centre over a set of frames.
struct GapStats {
  double delta_max_m = 0.0;
  double rms_m = 0.0;
};
GapStats CalcJointGap(std::span<const Pose> X_world_sensorK, std::span<const Pose> X_world_sensorL,
                      const Vec3& c_sensorK, const Vec3& c_sensorL);

// World position of the centre in one frame: the mean of both predictions (6.11).
inline Vec3 JointCentreWorld(const Pose& X_world_sensorK, const Pose& X_world_sensorL, const Vec3& c_sensorK,
                             const Vec3& c_sensorL) {
  return 0.5 * ((X_world_sensorK * c_sensorK) + (X_world_sensorL * c_sensorL));
}

// The parameter λ of the point on the line p0 + λ·d closest to the line q0 + μ·u
// (d, u need not be unit). Falls back to the point closest to q0 when the lines are
// (nearly) parallel.
double ClosestPointOnLine(const Vec3& p0, const Vec3& d, const Vec3& q0, const Vec3& u);

}  // namespace kinefit
