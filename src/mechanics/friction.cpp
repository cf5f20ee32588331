#include "src/mechanics/friction.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "geometry/types.h"
#include "src/mechanics/parallel.h"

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

std::vector<int> FrictionOperator::pinned_vertices() const {
  std::vector<int> pinned(ncomp_, -1);
  for (int i = 0; i < nv_; ++i)
    if (pinned[comp_[i]] < 0) pinned[comp_[i]] = i;
  return pinned;
}

namespace {

using Perm = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;

// The cell matrix S (lower triangle) with one cell per connected tissue pinned (its row and
// column replaced by 1 on the diagonal); `pinned` gets those cells.
Eigen::SparseMatrix<double> pinned_cell_matrix(const FrictionOperator& op, std::vector<int>& pinned) {
  const int nc = op.num_cells(), nv = op.num_vertices();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  const auto& N = op.vertex_cell_count();
  // Vertex -> cells.
  std::vector<int> vptr(nv + 1, 0), vcell(idx.size());
  for (int i : idx) ++vptr[i + 1];
  for (int i = 0; i < nv; ++i) vptr[i + 1] += vptr[i];
  std::vector<int> fill(vptr.begin(), vptr.end() - 1);
  for (int j = 0; j < nc; ++j)
    for (int p = ptr[j]; p < ptr[j + 1]; ++p) vcell[fill[idx[p]]++] = j;
  // One pinned cell per connected tissue.
  pinned.assign(op.num_components(), -1);
  std::vector<char> is_pinned(nc, 0);
  for (int j = 0; j < nc; ++j) {
    const int k = op.component()[idx[ptr[j]]];
    if (pinned[k] < 0) {
      pinned[k] = j;
      is_pinned[j] = 1;
    }
  }
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<std::size_t>(nc) + 5 * idx.size());
  for (int j = 0; j < nc; ++j) trip.emplace_back(j, j, is_pinned[j] ? 1.0 : double(ptr[j + 1] - ptr[j]));
  for (int i = 0; i < nv; ++i)
    for (int a = vptr[i]; a < vptr[i + 1]; ++a)
      for (int b = vptr[i]; b < vptr[i + 1]; ++b) {
        const int j = vcell[a], k = vcell[b];
        if (j >= k && !is_pinned[j] && !is_pinned[k]) trip.emplace_back(j, k, -1.0 / N[i]);  // lower triangle
      }
  Eigen::SparseMatrix<double> S(nc, nc);
  S.setFromTriplets(trip.begin(), trip.end());
  return S;
}

// The kept elimination order: each cell at its old position (pos_ids: ids in elimination
// order), else beside its mother, else last. False (pos untouched) when more than half of the
// cells are unknown.
bool kept_order(const std::vector<std::int64_t>& ids, const std::vector<std::int64_t>& parents,
                const std::vector<std::int64_t>& pos_ids, std::vector<int>& pos) {
  const int nc = static_cast<int>(ids.size());
  std::unordered_map<std::int64_t, int> old_pos;
  old_pos.reserve(pos_ids.size());
  for (int k = 0; k < static_cast<int>(pos_ids.size()); ++k) old_pos.emplace(pos_ids[k], k);
  // key: the cell's old position, else its mother's (daughters beside their mother), else last
  std::vector<std::pair<std::pair<long, std::int64_t>, int>> key(nc);
  int unknown = 0;
  for (int j = 0; j < nc; ++j) {
    long k = -1;
    if (auto it = old_pos.find(ids[j]); it != old_pos.end())
      k = it->second;
    else if (auto ip = old_pos.find(parents[j]); ip != old_pos.end())
      k = ip->second;
    else {
      k = static_cast<long>(pos_ids.size());
      ++unknown;
    }
    key[j] = {{k, ids[j]}, j};
  }
  if (2 * unknown > nc) return false;
  std::sort(key.begin(), key.end());
  for (int r = 0; r < nc; ++r) pos[key[r].second] = r;
  return true;
}

// A fresh AMD ordering of S (lower triangle), as Eigen's own AMD path takes it.
void amd_order(const Eigen::SparseMatrix<double>& S, std::vector<int>& pos) {
  Perm pinv;
  const Eigen::SparseMatrix<double> C = S.selfadjointView<Eigen::Lower>();  // full pattern, as Eigen does
  Eigen::AMDOrdering<int>()(C, pinv);
  const Perm P = pinv.inverse();
  for (int j = 0; j < static_cast<int>(pos.size()); ++j) pos[j] = P.indices()[j];
}

bool same_pattern(const Eigen::SparseMatrix<double>& a, const Eigen::SparseMatrix<double>& b) {
  const auto n = a.outerSize();
  return a.rows() == b.rows() && a.nonZeros() == b.nonZeros() &&
         std::equal(a.outerIndexPtr(), a.outerIndexPtr() + n + 1, b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr());
}

}  // namespace

void DirectFrictionSolver::topology_changed(const FrictionOperator& op) {
  const int nc = op.num_cells();
  const Eigen::SparseMatrix<double> S = pinned_cell_matrix(op, pinned_cells_);
  // The elimination order: kept (by cell id) when the ids allow, else a fresh AMD ordering.
  const bool have_ids = static_cast<int>(ids_.size()) == nc && static_cast<int>(parents_.size()) == nc;
  std::vector<int> pos(nc);
  bool fresh = !have_ids || pos_ids_.empty() || next_fresh_;
  if (!fresh) fresh = !kept_order(ids_, parents_, pos_ids_, pos);
  if (fresh) amd_order(S, pos);
  Perm P(nc);
  for (int j = 0; j < nc; ++j) P.indices()[j] = pos[j];
  Eigen::SparseMatrix<double> Sp(nc, nc);
  Sp.selfadjointView<Eigen::Upper>() = S.selfadjointView<Eigen::Lower>().twistedBy(P);
  Sp.makeCompressed();
  if (!fresh && pos == pos_ && same_pattern(Sp, Sp_)) {
    ++counts_.numeric_only;
  } else {
    ldlt_.analyzePattern(Sp);
    ++(fresh ? counts_.orderings : counts_.symbolic);
  }
  ldlt_.factorize(Sp);
  if (ldlt_.info() != Eigen::Success)
    throw SimulationError("mechanics: the factorisation of the cell friction matrix failed (" +
                          std::to_string(nc) + " cells)");
  const double fill_per_cell = static_cast<double>(factor_nonzeros()) / std::max(1, nc);
  if (fresh) fresh_fill_ = fill_per_cell;
  Sp_ = std::move(Sp);
  pos_ = std::move(pos);
  pos_ids_.clear();
  if (have_ids) {
    pos_ids_.resize(nc);
    for (int j = 0; j < nc; ++j) pos_ids_[pos_[j]] = ids_[j];
  }
  // too much fill with the kept order: the next change takes a fresh ordering
  next_fresh_ = !fresh && fill_per_cell > refresh_fill * fresh_fill_;
}

std::string DirectFrictionSolver::ordering_state() const {
  if (pos_ids_.empty()) return "";
  std::string s;
  char b[40];
  std::snprintf(b, sizeof b, "%a %d", fresh_fill_, next_fresh_ ? 1 : 0);
  s += b;
  for (std::int64_t id : pos_ids_) s += " " + std::to_string(id);
  return s;
}

void DirectFrictionSolver::restore_ordering(const std::string& text, const FrictionOperator& op) {
  const std::string key = "checkpoint state mechanics.friction_order";
  std::istringstream in(text);
  std::string ff;
  int nf = 0;
  if (!(in >> ff >> nf) || (nf != 0 && nf != 1)) throw InvalidInput(key + ": malformed header");
  char* end = nullptr;
  const double fill = std::strtod(ff.c_str(), &end);
  if (end == ff.c_str() || *end || !(fill >= 0)) throw InvalidInput(key + ": malformed fill '" + ff + "'");
  std::vector<std::int64_t> order;
  order.reserve(ids_.size());
  std::int64_t id = 0;
  while (in >> id) order.push_back(id);
  if (!in.eof()) throw InvalidInput(key + ": malformed cell id");
  std::vector<std::int64_t> a = order, b = ids_;
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  if (a != b || static_cast<int>(order.size()) != op.num_cells())
    throw InvalidInput(key + ": names " + std::to_string(order.size()) + " cells, not the tissue's " +
                       std::to_string(op.num_cells()));
  pos_ids_ = std::move(order);
  next_fresh_ = false;
  topology_changed(op);  // every cell known: exactly the saved order
  fresh_fill_ = fill;
  next_fresh_ = nf == 1;
}

void DirectFrictionSolver::set_cell_ids(const std::vector<std::int64_t>& id,
                                        const std::vector<std::int64_t>& parent) {
  ids_ = id;
  parents_ = parent;
}

long DirectFrictionSolver::factor_nonzeros() const {
  return static_cast<long>(ldlt_.matrixL().nestedExpression().nonZeros());
}

int DirectFrictionSolver::solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) {
  const int nc = op.num_cells(), nv = op.num_vertices();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  const auto& N = op.vertex_cell_count();
  const double inv_eta = 1.0 / op.eta_c();
  Fp_ = F;
  op.project_force(Fp_);
  for (int i = 0; i < nv; ++i) Fp_.col(i) *= inv_eta;  // F / eta_c
  rhs_.resize(nc, 3);
  parallel_range(nc, threads_, [&](int j0, int j1) {
    for (int j = j0; j < j1; ++j) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      for (int p = ptr[j]; p < ptr[j + 1]; ++p) s += Fp_.col(idx[p]) / N[idx[p]];
      rhs_.row(j) = s.transpose();
    }
  });
  for (int j : pinned_cells_) rhs_.row(j).setZero();
  // one column at a time (Eigen's sparse triangular solves treat columns independently anyway)
  sol_.resize(nc, 3);
  rhs_p_.resize(nc, 3);
  for (int j = 0; j < nc; ++j) rhs_p_.row(pos_[j]) = rhs_.row(j);
  sol_p_.resize(nc, 3);
  auto solve_column = [&](int k) { sol_p_.col(k) = ldlt_.solve(rhs_p_.col(k)); };
#ifdef TV_HAVE_TBB
  if (threads_ > 1) {
    tbb::parallel_for(0, 3, solve_column);
  } else
#endif
  {
    for (int k = 0; k < 3; ++k) solve_column(k);
  }
  for (int j = 0; j < nc; ++j) sol_.row(j) = sol_p_.row(pos_[j]);
  V = Fp_;
  for (int j = 0; j < nc; ++j) {
    const Eigen::Vector3d u = sol_.row(j).transpose();
    for (int p = ptr[j]; p < ptr[j + 1]; ++p) V.col(idx[p]) += u;
  }
  for (int i = 0; i < nv; ++i) V.col(i) /= N[i];
  op.fix_gauge(V);
  return 1;
}

void VertexLdltFrictionSolver::topology_changed(const FrictionOperator& op) {
  Eigen::SparseMatrix<double> M = op.assemble();
  std::vector<char> is_pinned(op.num_vertices(), 0);
  for (int i : op.pinned_vertices()) is_pinned[i] = 1;
  for (int k = 0; k < M.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(M, k); it; ++it)
      if (is_pinned[it.row()] || is_pinned[it.col()]) it.valueRef() = it.row() == it.col() ? op.eta_c() : 0.0;
  M.prune([](Eigen::Index, Eigen::Index, double v) { return v != 0.0; });
  ldlt_.compute(M);
  if (ldlt_.info() != Eigen::Success)
    throw SimulationError("mechanics: the factorisation of the friction matrix failed (" +
                          std::to_string(op.num_vertices()) + " vertices)");
}

long VertexLdltFrictionSolver::factor_nonzeros() const {
  return static_cast<long>(ldlt_.matrixL().nestedExpression().nonZeros());
}

int VertexLdltFrictionSolver::solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F,
                                    Eigen::Matrix3Xd& V) {
  Eigen::Matrix3Xd Fp = F;
  op.project_force(Fp);
  rhs_ = Fp.transpose();
  for (int p : op.pinned_vertices()) rhs_.row(p).setZero();
  sol_ = ldlt_.solve(rhs_);
  V = sol_.transpose();
  op.fix_gauge(V);
  return 1;
}

int IterativeFrictionSolver::solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F,
                                   Eigen::Matrix3Xd& V) {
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
