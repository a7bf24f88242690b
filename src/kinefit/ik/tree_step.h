// The Gauss–Newton/LM step of LmSolver in O(n) for tree models (issue 20, defect 6).
//
// H = Σ Jᵢᵀ Wᵢ Jᵢ over the sensors has the structure of a joint-space inertia matrix: each
// segment carries a 6×6 "inertia" M (the sum of its sensors' AᵀA, LmSolver::Evaluate) and
// H(c1, c2) = S_c1ᵀ M_subtree S_c2 between a column and its ancestors. So (H + μD) δ = −g is
// the articulated-body recursion (Featherstone, RBDA ch. 7) with the LM damping and every
// per-joint term (locks, limits, prior) as joint "armature": a backward pass of articulated
// 6×6 matrices and a forward pass of twists, never forming H. Per joint it works on the
// joint's own block of H only, so LmSolver fills just those blocks in this mode.
//
// It handles any allowed directions that stay within one joint (hard locks, locked
// coordinates, active bounds); couplers, whose directions span two joints, make LmSolver
// keep its dense path. C++17 (no std::span): bench code may include this header.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kinefit/model/model.h"

namespace kinefit {

class TreeStep {
 public:
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;

  explicit TreeStep(const Model& model);

  // Keeps the twists of the tangent columns (6-vectors about one reference point, any
  // fixed component order) and the per-segment subtree sums of M at the point LmSolver
  // just evaluated: `trial` for its trial point, else for its current point.
  void Capture(const std::vector<Vec6>& col_twist, const std::vector<Mat6>& M_subtree, bool trial);
  void AcceptTrial();  // the trial point becomes the current one

  // The allowed step directions: every tangent column, or (after ClearBasis) the
  // columns added, each a combination of one joint's tangent columns. AddColumn returns
  // false when the entries span joints (then the tree step does not apply).
  void UseFullBasis() { full_basis_ = true; }
  void ClearBasis();
  bool AddColumn(const int* index, const double* coef, int n);

  // δ = C ξ with (CᵀHC + diag(μ·max(CᵀHC_aa, 1e-9·dmax))) ξ = −Cᵀg at the current point;
  // reads only the lower triangle of each joint's own block of H. False when the damped
  // system is not positive definite. No allocation.
  bool Solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, double mu, double dmax, Eigen::VectorXd& delta);
  // H δ at the current point, from the same data. No allocation.
  void Multiply(const Eigen::MatrixXd& H, const Eigen::VectorXd& delta, Eigen::VectorXd& H_delta);
  // Zeroes, or mirrors into the upper triangle, each joint's block of H (all this mode fills).
  void ZeroJointBlocks(Eigen::MatrixXd& H) const;
  void MirrorJointBlocks(Eigen::MatrixXd& H) const;

 private:
  using Mat6X = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6>;
  using MatX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  using VecX = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
  struct JointData {
    int offset = 0, dof = 0;          // tangent columns
    int child = 0, parent = -1;       // segments (-1: the world)
    int num_basis = 0;                // allowed directions this iteration
    MatX C;                           // dof × num_basis: their coefficients
    Mat6X S;                          // 6 × num_basis: their twists
    Mat6X U;                          // articulated matrix × S
    MatX L;                           // Cholesky factor of the joint's articulated block
    VecX u;                           // its articulated gradient
  };
  std::vector<JointData> joints_;     // the root joint first, then Model::joints() order
  std::vector<int> joint_of_column_;  // index into joints_
  bool full_basis_ = true;
  std::vector<Vec6> twist_[2];        // [current, trial]
  std::vector<Mat6> M_[2];
  int current_ = 0;
  std::vector<Mat6> Delta_;           // per segment: M_subtree − articulated matrix
  std::vector<Vec6> beta_, V_;        // per segment: gradient correction; twist of the step
};

}  // namespace kinefit
