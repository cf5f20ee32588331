#include "src/mechanics/friction.h"

#include <cmath>
#include <numeric>

#include "geometry/types.h"

namespace tv::mech {

namespace {
int find_root(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}
}  // namespace

void FrictionOperator::build(const Compiled& c, double eta_c) {
  nv_ = c.num_vertices;
  nc_ = c.num_cells;
  eta_c_ = eta_c;
  count_ = c.vertex_cell_count;
  cellv_ptr_ = c.cellv_ptr;
  cellv_idx_ = c.cellv_idx;
  for (int i = 0; i < nv_; ++i)
    if (count_[i] <= 0)
      throw InvalidInput("mechanics: vertex " + std::to_string(i) +
                         " belongs to no cell, so it has no friction (eta_i = N_i eta_c = 0)");
  std::vector<int> parent(nv_);
  std::iota(parent.begin(), parent.end(), 0);
  for (int j = 0; j < nc_; ++j) {
    const int r0 = find_root(parent, cellv_idx_[cellv_ptr_[j]]);
    for (int p = cellv_ptr_[j] + 1; p < cellv_ptr_[j + 1]; ++p) {
      const int r = find_root(parent, cellv_idx_[p]);
      if (r != r0) parent[r] = r0;
    }
  }
  comp_.assign(nv_, -1);
  std::vector<int> root_comp(nv_, -1);
  ncomp_ = 0;
  for (int i = 0; i < nv_; ++i) {
    const int r = find_root(parent, i);
    if (root_comp[r] < 0) root_comp[r] = ncomp_++;
    comp_[i] = root_comp[r];
  }
  comp_size_.assign(ncomp_, 0);
  comp_weight_.assign(ncomp_, 0.0);
  for (int i = 0; i < nv_; ++i) {
    ++comp_size_[comp_[i]];
    comp_weight_[comp_[i]] += count_[i];
  }
  cell_mean_.resize(3, nc_);
}

void FrictionOperator::neighbour_velocity(const Eigen::Matrix3Xd& V, Eigen::Matrix3Xd& Vf) const {
  for (int j = 0; j < nc_; ++j) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int p = cellv_ptr_[j]; p < cellv_ptr_[j + 1]; ++p) m += V.col(cellv_idx_[p]);
    cell_mean_.col(j) = m / (cellv_ptr_[j + 1] - cellv_ptr_[j]);
  }
  Vf.setZero(3, nv_);
  for (int j = 0; j < nc_; ++j)
    for (int p = cellv_ptr_[j]; p < cellv_ptr_[j + 1]; ++p) Vf.col(cellv_idx_[p]) += cell_mean_.col(j);
  for (int i = 0; i < nv_; ++i) Vf.col(i) /= count_[i];
}

void FrictionOperator::apply(const Eigen::Matrix3Xd& V, Eigen::Matrix3Xd& Y) const {
  neighbour_velocity(V, Y);  // Y = V_f
  for (int i = 0; i < nv_; ++i) Y.col(i) = (eta_c_ * count_[i]) * (V.col(i) - Y.col(i));
}

void FrictionOperator::fix_gauge(Eigen::Matrix3Xd& V) const {
  std::vector<Eigen::Vector3d> s(ncomp_, Eigen::Vector3d::Zero());
  for (int i = 0; i < nv_; ++i) s[comp_[i]] += count_[i] * V.col(i);
  for (int k = 0; k < ncomp_; ++k) s[k] /= comp_weight_[k];
  for (int i = 0; i < nv_; ++i) V.col(i) -= s[comp_[i]];
}

void FrictionOperator::project_force(Eigen::Matrix3Xd& F) const {
  std::vector<Eigen::Vector3d> s(ncomp_, Eigen::Vector3d::Zero());
  for (int i = 0; i < nv_; ++i) s[comp_[i]] += F.col(i);
  for (int k = 0; k < ncomp_; ++k) s[k] /= comp_size_[k];
  for (int i = 0; i < nv_; ++i) F.col(i) -= s[comp_[i]];
}

Eigen::SparseMatrix<double> FrictionOperator::assemble() const {
  std::vector<Eigen::Triplet<double>> trip;
  std::size_t nnz = 0;
  for (int j = 0; j < nc_; ++j) {
    const std::size_t n = cellv_ptr_[j + 1] - cellv_ptr_[j];
    nnz += n * n;
  }
  trip.reserve(nnz);
  for (int j = 0; j < nc_; ++j) {
    const int b = cellv_ptr_[j], e = cellv_ptr_[j + 1];
    const double w = eta_c_ / (e - b);
    for (int p = b; p < e; ++p)
      for (int q = b; q < e; ++q)
        trip.emplace_back(cellv_idx_[p], cellv_idx_[q], (p == q ? eta_c_ : 0.0) - w);
  }
  Eigen::SparseMatrix<double> M(nv_, nv_);
  M.setFromTriplets(trip.begin(), trip.end());
  return M;
}

void DirectFrictionSolver::topology_changed(const FrictionOperator& op) {
  Eigen::SparseMatrix<double> M = op.assemble();
  // Pin the first vertex of each connected tissue: its row and column become eta_c * identity.
  pinned_.assign(op.num_components(), -1);
  std::vector<char> is_pinned(op.num_vertices(), 0);
  for (int i = 0; i < op.num_vertices(); ++i)
    if (pinned_[op.component()[i]] < 0) {
      pinned_[op.component()[i]] = i;
      is_pinned[i] = 1;
    }
  for (int k = 0; k < M.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(M, k); it; ++it)
      if (is_pinned[it.row()] || is_pinned[it.col()]) it.valueRef() = it.row() == it.col() ? op.eta_c() : 0.0;
  M.prune([](Eigen::Index, Eigen::Index, double v) { return v != 0.0; });
  ldlt_.compute(M);
  if (ldlt_.info() != Eigen::Success)
    throw SimulationError("mechanics: the factorisation of the friction matrix failed (" +
                          std::to_string(op.num_vertices()) + " vertices)");
}

long DirectFrictionSolver::factor_nonzeros() const {
  return static_cast<long>(ldlt_.matrixL().nestedExpression().nonZeros());
}

int DirectFrictionSolver::solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) {
  Eigen::Matrix3Xd Fp = F;
  op.project_force(Fp);
  rhs_ = Fp.transpose();
  for (int p : pinned_) rhs_.row(p).setZero();
  sol_ = ldlt_.solve(rhs_);
  V = sol_.transpose();
  op.fix_gauge(V);
  return 1;
}

int IterativeFrictionSolver::solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) {
  const int nv = op.num_vertices();
  if (V.cols() != nv) V.setZero(3, nv);
  Eigen::VectorXd inv_eta(nv);
  for (int i = 0; i < nv; ++i) inv_eta[i] = 1.0 / (op.eta_c() * op.vertex_cell_count()[i]);
  int it = 0;
  double res = 0;
  for (; it < max_iter_; ++it) {
    op.neighbour_velocity(V, Vf_);
    res = 0;
    for (int i = 0; i < nv; ++i) {
      const Eigen::Vector3d vn = Vf_.col(i) + inv_eta[i] * F.col(i);
      res += (vn - V.col(i)).norm();
      V.col(i) = vn;
    }
    res /= nv;
    if (!(res >= tol_)) break;  // also stops on NaN, which the caller detects
  }
  last_residual_ = res;
  if (it == max_iter_)
    throw SimulationError("mechanics: the iterative friction solve did not reach the mean residual " +
                          std::to_string(tol_) + " in " + std::to_string(max_iter_) +
                          " iterations (last residual " + std::to_string(res) + "); use solver = \"direct\"");
  op.fix_gauge(V);
  return it + 1;
}

}  // namespace tv::mech
