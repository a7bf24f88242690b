#include "kinefit/ik/tree_step.h"

#include <algorithm>
#include <cmath>

namespace kinefit {

TreeStep::TreeStep(const Model& model) {
  auto add = [&](const Joint& joint) {
    JointData d;
    d.offset = joint.velocity_offset;
    d.dof = joint.num_velocities;
    d.child = joint.child;
    d.parent = joint.parent;
    d.C = MatX::Identity(d.dof, d.dof);
    d.num_basis = d.dof;
    joints_.push_back(d);
  };
  add(model.root_joint());
  for (const Joint& joint : model.joints()) add(joint);
  joint_of_column_.assign(static_cast<std::size_t>(model.num_dof()), 0);
  for (std::size_t k = 0; k < joints_.size(); ++k) {
    for (int i = 0; i < joints_[k].dof; ++i) joint_of_column_[static_cast<std::size_t>(joints_[k].offset + i)] = static_cast<int>(k);
  }
  for (int s = 0; s < 2; ++s) {
    twist_[s].assign(static_cast<std::size_t>(model.num_dof()), Vec6::Zero());
    M_[s].assign(model.segments().size(), Mat6::Zero());
  }
  Delta_.assign(model.segments().size(), Mat6::Zero());
  beta_.assign(model.segments().size(), Vec6::Zero());
  V_.assign(model.segments().size(), Vec6::Zero());
}

void TreeStep::Capture(const std::vector<Vec6>& col_twist, const std::vector<Mat6>& M_subtree, bool trial) {
  const int slot = trial ? 1 - current_ : current_;
  std::copy(col_twist.begin(), col_twist.end(), twist_[slot].begin());
  std::copy(M_subtree.begin(), M_subtree.end(), M_[slot].begin());
}

void TreeStep::AcceptTrial() { current_ = 1 - current_; }

void TreeStep::ClearBasis() {
  full_basis_ = false;
  for (JointData& d : joints_) d.num_basis = 0;
}

bool TreeStep::AddColumn(const int* index, const double* coef, int n) {
  if (n <= 0) return true;
  JointData& d = joints_[static_cast<std::size_t>(joint_of_column_[static_cast<std::size_t>(index[0])])];
  if (d.num_basis >= d.dof) return false;
  const int b = d.num_basis++;
  d.C.col(b).setZero();
  for (int e = 0; e < n; ++e) {
    const int col = index[e];
    if (col < d.offset || col >= d.offset + d.dof) return false;
    d.C(col - d.offset, b) += coef[e];
  }
  return true;
}

bool TreeStep::Solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, double mu, double dmax, Eigen::VectorXd& delta) {
  const std::vector<Vec6>& twist = twist_[current_];
  const std::vector<Mat6>& M = M_[current_];
  for (Mat6& D : Delta_) D.setZero();
  for (Vec6& b : beta_) b.setZero();
  // Backward: per joint, its damped reduced block D = CᵀH_jjC + damping − Sᵀ Δ_child S,
  // where Δ_child = M_subtree − articulated matrix of the child (what the joints below
  // already absorb); the parent then absorbs U D⁻¹ Uᵀ with U = (M_subtree − Δ) S.
  for (std::size_t k = joints_.size(); k-- > 0;) {
    JointData& d = joints_[k];
    const int r = full_basis_ ? d.dof : d.num_basis;
    if (full_basis_) d.C = MatX::Identity(d.dof, d.dof);
    d.S.resize(6, r);
    d.S.setZero();
    for (int i = 0; i < d.dof; ++i) {
      for (int b = 0; b < r; ++b) d.S.col(b) += twist[static_cast<std::size_t>(d.offset + i)] * d.C(i, b);
    }
    MatX Hjj = H.block(d.offset, d.offset, d.dof, d.dof).selfadjointView<Eigen::Lower>();
    VecX gr = d.C.leftCols(r).transpose() * g.segment(d.offset, d.dof);
    MatX D = d.C.leftCols(r).transpose() * Hjj * d.C.leftCols(r);
    for (int a = 0; a < r; ++a) D(a, a) += mu * std::max(D(a, a), 1e-9 * dmax) + 1e-300;
    const auto c = static_cast<std::size_t>(d.child);
    D.noalias() -= d.S.transpose() * Delta_[c] * d.S;
    d.U.noalias() = (M[c] - Delta_[c]) * d.S;
    d.u = gr - d.S.transpose() * beta_[c];
    // Cholesky of the small block, in place (lower triangle).
    d.L = D;
    for (int j = 0; j < r; ++j) {
      for (int i = 0; i < j; ++i) d.L(j, j) -= d.L(j, i) * d.L(j, i);
      if (!(d.L(j, j) > 0.0) || !std::isfinite(d.L(j, j))) return false;
      d.L(j, j) = std::sqrt(d.L(j, j));
      for (int i = j + 1; i < r; ++i) {
        for (int m = 0; m < j; ++m) d.L(i, j) -= d.L(i, m) * d.L(j, m);
        d.L(i, j) /= d.L(j, j);
      }
    }
    if (d.parent < 0) continue;
    // W = L⁻¹ Uᵀ, w = L⁻¹ u: the parent absorbs Wᵀ W = U D⁻¹ Uᵀ and Wᵀ w = U D⁻¹ u.
    Eigen::Matrix<double, Eigen::Dynamic, 6, 0, 6, 6> W = d.U.transpose();
    d.L.topLeftCorner(r, r).triangularView<Eigen::Lower>().solveInPlace(W);
    VecX w = d.u;
    d.L.topLeftCorner(r, r).triangularView<Eigen::Lower>().solveInPlace(w);
    const auto p = static_cast<std::size_t>(d.parent);
    Delta_[p] += Delta_[c];
    Delta_[p].noalias() += W.transpose() * W;
    beta_[p] += beta_[c];
    beta_[p].noalias() += W.transpose() * w;
  }
  // Forward: ξ = −D⁻¹(Uᵀ V_parent + u), the child's twist V = V_parent + S ξ.
  for (JointData& d : joints_) {
    const int r = full_basis_ ? d.dof : d.num_basis;
    const Vec6 Vp = d.parent < 0 ? Vec6::Zero() : V_[static_cast<std::size_t>(d.parent)];
    VecX xi = -(d.U.transpose() * Vp + d.u);
    d.L.topLeftCorner(r, r).triangularView<Eigen::Lower>().solveInPlace(xi);
    d.L.topLeftCorner(r, r).triangularView<Eigen::Lower>().transpose().solveInPlace(xi);
    V_[static_cast<std::size_t>(d.child)] = Vp + d.S * xi;
    delta.segment(d.offset, d.dof) = d.C.leftCols(r) * xi;
  }
  return true;
}

void TreeStep::Multiply(const Eigen::MatrixXd& H, const Eigen::VectorXd& delta, Eigen::VectorXd& H_delta) {
  const std::vector<Vec6>& twist = twist_[current_];
  const std::vector<Mat6>& M = M_[current_];
  // V: each segment's twist under δ (forward); beta_ reused as Y, Σ over the joints below a
  // segment of M_subtree(child) S δ (backward). Then (Hδ)_j = H_jj δ_j + Sᵀ(M V_parent + Y).
  for (const JointData& d : joints_) {
    Vec6 v = d.parent < 0 ? Vec6::Zero() : V_[static_cast<std::size_t>(d.parent)];
    for (int i = 0; i < d.dof; ++i) v += twist[static_cast<std::size_t>(d.offset + i)] * delta(d.offset + i);
    V_[static_cast<std::size_t>(d.child)] = v;
  }
  for (Vec6& y : beta_) y.setZero();
  for (std::size_t k = joints_.size(); k-- > 0;) {
    const JointData& d = joints_[k];
    const auto c = static_cast<std::size_t>(d.child);
    const Vec6 Vp = d.parent < 0 ? Vec6::Zero() : V_[static_cast<std::size_t>(d.parent)];
    const Vec6 f = M[c] * Vp + beta_[c];
    H_delta.segment(d.offset, d.dof).noalias() =
        H.block(d.offset, d.offset, d.dof, d.dof).selfadjointView<Eigen::Lower>() * delta.segment(d.offset, d.dof);
    for (int i = 0; i < d.dof; ++i) H_delta(d.offset + i) += twist[static_cast<std::size_t>(d.offset + i)].dot(f);
    if (d.parent < 0) continue;
    const auto p = static_cast<std::size_t>(d.parent);
    beta_[p] += beta_[c];
    beta_[p].noalias() += M[c] * (V_[c] - Vp);
  }
}

void TreeStep::ZeroJointBlocks(Eigen::MatrixXd& H) const {
  for (const JointData& d : joints_) H.block(d.offset, d.offset, d.dof, d.dof).setZero();
}

void TreeStep::MirrorJointBlocks(Eigen::MatrixXd& H) const {
  for (const JointData& d : joints_) {
    auto B = H.block(d.offset, d.offset, d.dof, d.dof);
    B.triangularView<Eigen::StrictlyUpper>() = B.transpose();
  }
}

}  // namespace kinefit
