// Cholesky factorisation for the small dense systems of the per-frame solve (n ≈ 20–60).
// Eigen's LLT is blocked for large matrices; at this size its bookkeeping costs several
// times the arithmetic, so kinefit uses this unblocked, allocation-free version.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace kinefit {

// Factors the symmetric positive definite A (lower triangle read) in place into L (lower
// triangle of A). Returns false if A is not positive definite.
inline bool CholeskyInPlace(Eigen::MatrixXd& A) {
  const Eigen::Index n = A.rows();
  double* a = A.data();  // column-major: a[i + j*n] = A(i, j)
  for (Eigen::Index j = 0; j < n; ++j) {
    double* cj = a + j * n;
    // A(j:n, j) -= Σ_k<j L(j:n, k) L(j, k)
    for (Eigen::Index k = 0; k < j; ++k) {
      const double* ck = a + k * n;
      const double ljk = ck[j];
      if (ljk == 0.0) continue;  // tree-structured systems have many zeros
      for (Eigen::Index i = j; i < n; ++i) cj[i] -= ck[i] * ljk;
    }
    const double d = cj[j];
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double s = std::sqrt(d);
    cj[j] = s;
    const double inv = 1.0 / s;
    for (Eigen::Index i = j + 1; i < n; ++i) cj[i] *= inv;
  }
  return true;
}

// Solves L Lᵀ x = b in place, with L from CholeskyInPlace.
inline void CholeskySolveInPlace(const Eigen::MatrixXd& L, Eigen::VectorXd& b) {
  const Eigen::Index n = L.rows();
  const double* l = L.data();
  double* x = b.data();
  for (Eigen::Index j = 0; j < n; ++j) {  // forward: L y = b
    x[j] /= l[j + j * n];
    const double xj = x[j];
    for (Eigen::Index i = j + 1; i < n; ++i) x[i] -= l[i + j * n] * xj;
  }
  for (Eigen::Index j = n - 1; j >= 0; --j) {  // backward: Lᵀ x = y
    double sum = x[j];
    for (Eigen::Index i = j + 1; i < n; ++i) sum -= l[i + j * n] * x[i];
    x[j] = sum / l[j + j * n];
  }
}

// Tree-structured factorisation H = LᵀL (Featherstone, RBDA §6.5): when H(i, j) ≠ 0 only
// if j is i or one of its ancestors in `parent` (parent[k] < k, -1 at the root), processing
// from the leaves creates no fill, so only ancestor entries are touched. Reads and writes
// the lower triangle of H. Returns false if H is not positive definite.
inline bool TreeCholeskyInPlace(Eigen::MatrixXd& H, const std::vector<int>& parent) {
  const int n = static_cast<int>(H.rows());
  for (int k = n - 1; k >= 0; --k) {
    const double d = H(k, k);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double s = std::sqrt(d);
    H(k, k) = s;
    for (int i = parent[k]; i >= 0; i = parent[i]) H(k, i) /= s;
    for (int i = parent[k]; i >= 0; i = parent[i]) {
      const double hki = H(k, i);
      for (int j = i; j >= 0; j = parent[j]) H(i, j) -= hki * H(k, j);
    }
  }
  return true;
}

// Solves LᵀL x = b in place with L from TreeCholeskyInPlace.
inline void TreeCholeskySolveInPlace(const Eigen::MatrixXd& L, const std::vector<int>& parent, Eigen::VectorXd& b) {
  const int n = static_cast<int>(L.rows());
  for (int k = n - 1; k >= 0; --k) {  // Lᵀ y = b, leaves first
    b(k) /= L(k, k);
    for (int i = parent[k]; i >= 0; i = parent[i]) b(i) -= L(k, i) * b(k);
  }
  for (int k = 0; k < n; ++k) {  // L x = y, root first
    for (int i = parent[k]; i >= 0; i = parent[i]) b(k) -= L(k, i) * b(i);
    b(k) /= L(k, k);
  }
}

}  // namespace kinefit
