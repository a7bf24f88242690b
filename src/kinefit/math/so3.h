// Rotations: SO(3) exponential and logarithm, quaternions, re-orthonormalisation,
// interpolation and Bryant (Cardan 1-2-3) angles.
//
// Convention (docs/notation.md): a rotation matrix R_A_B has the axes of frame B, written
// in frame A, as its columns, so v_A = R_A_B v_B. A rotation vector r = θ·axis.
#pragma once

#include "kinefit/math/types.h"

namespace kinefit {

// Skew-symmetric matrix: Hat(a) b = a × b.
Mat3 Hat(const Vec3& a);

// Exponential map so(3) → SO(3) (Rodrigues). Accurate to machine precision for all θ,
// using series expansions for θ < 1e-4.
Mat3 ExpSO3(const Vec3& rotation_vector);

// Logarithm SO(3) → so(3), returns a rotation vector with |r| ∈ [0, π]. Robust near 0
// (series) and near π (axis from the symmetric part, sign from the skew part).
Vec3 LogSO3(const Mat3& R);

// Right Jacobian of SO(3): ExpSO3(r + δ) ≈ ExpSO3(r) ExpSO3(Jr(r) δ).
Mat3 RightJacobianSO3(const Vec3& r);
// Inverse of the right Jacobian: LogSO3(ExpSO3(r) ExpSO3(δ)) ≈ r + JrInv(r) δ.
Mat3 RightJacobianInverseSO3(const Vec3& r);

// The nearest rotation matrix (Frobenius norm) to M, via SVD, with det = +1.
Mat3 Orthonormalize(const Mat3& M);

// One Newton–Schulz step towards the nearest rotation, R·(3I − RᵀR)/2: for a matrix
// within ε of orthonormal it leaves an error of about 1.5ε². Cheap (two 3×3 products),
// for keeping long chains of rotation products orthonormal.
Mat3 ReOrthonormalize(const Mat3& R_nearly);

// True when R is orthonormal with det +1 within `tolerance` (max abs element of RᵀR − I).
bool IsRotation(const Mat3& R, double tolerance = 1e-6);

Quat QuatFromMatrix(const Mat3& R);   // unit quaternion with w ≥ 0
Mat3 MatrixFromQuat(const Quat& q);   // q is normalised first

// Interpolates along the shortest geodesic: R0·exp(t·log(R0ᵀR1)), t ∈ [0, 1]. This is
// both slerp and the thesis's axis-angle interpolation (11.1); they are the same curve.
Mat3 Slerp(const Mat3& R0, const Mat3& R1, double t);

// Rotation about one coordinate axis (axis 0, 1, 2 = the 1-, 2-, 3-axis).
Mat3 AxisRotation(int axis, double angle_rad);

// Bryant angles, sequence 1-2-3 (rotate about 1, then the new 2, then the new 3):
// R = R1(a1)·R2(a2)·R3(a3), with a1, a3 ∈ (−π, π], a2 ∈ [−π/2, π/2].
Mat3 MatrixFromBryant123(const Vec3& angles_rad);

// The inverse of MatrixFromBryant123. At gimbal lock (|cos a2| < 1e-12, a2 = ±π/2) only
// a1 ± a3 is defined; kinefit then returns a3 = 0 and puts the whole rotation about the
// first axis into a1 — never NaN.
Vec3 Bryant123FromMatrix(const Mat3& R);

}  // namespace kinefit
