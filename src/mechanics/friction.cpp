#include "src/mechanics/friction.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include <metis.h>

#include "geometry/types.h"
#include "src/mechanics/parallel.h"
#include "src/mechanics/supernodal_ldlt.h"

namespace tv::mech {

namespace {
int find_root(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

// Every cell reached from cell 0 through shared faces.
bool cells_joined_by_faces(const Compiled& c) {
  std::vector<int> parent(c.num_cells);
  std::iota(parent.begin(), parent.end(), 0);
  int sets = c.num_cells;
  for (int f = 0; f < c.num_faces; ++f) {
    const int b = c.face_cell1[f];
    if (b < 0) continue;
    const int ra = find_root(parent, c.face_cell0[f]), rb = find_root(parent, b);
    if (ra != rb) {
      parent[rb] = ra;
      if (--sets == 1) return true;
    }
  }
  return sets == 1;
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
  // The connected tissues. Cells that share a face are connected (through its vertices), so when
  // the faces alone join every cell (the usual case) there is one, and every vertex is in it (it
  // has a cell); that takes a union-find over the ~2.5 faces per cell instead of the ~24 vertex
  // incidences (~0.5 ms per topology change at 8000 cells). Else the full union-find over the
  // vertices, where cells touching only at an edge or a vertex are joined as well.
  if (nc_ > 0 && cells_joined_by_faces(c)) {
    comp_.assign(nv_, 0);
    ncomp_ = 1;
    comp_size_.assign(1, nv_);
    comp_weight_.assign(1, 0.0);
    for (int i = 0; i < nv_; ++i) comp_weight_[0] += count_[i];  // in vertex order, as below
    cell_mean_.resize(3, nc_);
    return;
  }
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

void FrictionOperator::fix_gauge(Eigen::Matrix3Xd& V, int threads) const {
  std::vector<Eigen::Vector3d> s(ncomp_, Eigen::Vector3d::Zero());
  for (int i = 0; i < nv_; ++i) s[comp_[i]] += count_[i] * V.col(i);
  for (int k = 0; k < ncomp_; ++k) s[k] /= comp_weight_[k];
  parallel_range(nv_, threads, [&](int i0, int i1) {
    for (int i = i0; i < i1; ++i) V.col(i) -= s[comp_[i]];
  });
}

void FrictionOperator::project_force(const Eigen::Matrix3Xd& F, double scale, Eigen::Matrix3Xd& out,
                                     int threads) const {
  std::vector<Eigen::Vector3d> s(ncomp_, Eigen::Vector3d::Zero());
  for (int i = 0; i < nv_; ++i) s[comp_[i]] += F.col(i);
  for (int k = 0; k < ncomp_; ++k) s[k] /= comp_size_[k];
  if (&out != &F) out.resize(3, nv_);
  parallel_range(nv_, threads, [&](int i0, int i1) {
    for (int i = i0; i < i1; ++i) out.col(i) = (F.col(i) - s[comp_[i]]) * scale;
  });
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

// Vertex -> cells (CSR, cells in increasing index).
void vertex_cells(const FrictionOperator& op, std::vector<int>& vptr, std::vector<int>& vcell) {
  const int nc = op.num_cells(), nv = op.num_vertices();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  vptr.assign(nv + 1, 0);
  vcell.resize(idx.size());
  for (int i : idx) ++vptr[i + 1];
  for (int i = 0; i < nv; ++i) vptr[i + 1] += vptr[i];
  std::vector<int> fill(vptr.begin(), vptr.end() - 1);
  for (int j = 0; j < nc; ++j)
    for (int p = ptr[j]; p < ptr[j + 1]; ++p) vcell[fill[idx[p]]++] = j;
}

// One pinned cell per connected tissue (the first).
std::vector<int> pinned_cells(const FrictionOperator& op) {
  std::vector<int> pinned(op.num_components(), -1);
  for (int j = 0; j < op.num_cells(); ++j) {
    const int k = op.component()[op.cellv_idx()[op.cellv_ptr()[j]]];
    if (pinned[k] < 0) pinned[k] = j;
  }
  return pinned;
}

// The cell matrix S (lower triangle) with the `pinned` cells (pinned_cells) pinned (their rows
// and columns replaced by 1 on the diagonal); vptr, vcell: vertex_cells.
Eigen::SparseMatrix<double> pinned_cell_matrix(const FrictionOperator& op, const std::vector<int>& pinned,
                                               const std::vector<int>& vptr, const std::vector<int>& vcell) {
  const int nc = op.num_cells(), nv = op.num_vertices();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  const auto& N = op.vertex_cell_count();
  std::vector<char> is_pinned(nc, 0);
  for (int j : pinned) is_pinned[j] = 1;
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

// The previous assembly, for permuted_cell_matrix to copy the columns that cannot have changed.
struct PreviousAssembly {
  const Eigen::SparseMatrix<double>* Sp;       // its P S P^T (upper triangle, old positions)
  const std::vector<int>* cellv_ptr;           // its cells' vertex lists (old cell indices)
  const std::vector<int>* cellv_idx;
  const std::vector<int>* count;               // its N_i
  const std::vector<int>* old_pos_of;          // new cell -> old position (-1: new)
  const std::vector<int>* old_cell_at;         // old position -> old cell index
  const std::vector<int>* new_of_old;          // old position -> new position
};

// P S P^T (upper triangle, pos: cell -> position) assembled directly: column pos[j] holds the
// cells k with pos[k] <= pos[j] in increasing position, S_jk summed over the shared vertices in
// increasing vertex index (the sums of `pinned_cell_matrix`, so the same values). With `prev`,
// a column is copied from the previous matrix (its old column, positions mapped) when it cannot
// have changed: the cell is old, its vertex list and every N_i of it are as before, and none of
// its vertices belongs to a cell for which that is not so (a new cell, or one whose list or N_i
// changed). Such a column's cells and sums are those of the previous one term by term, so the
// matrix is the same bits as the full assembly's (tested through the partial refactorisation).
Eigen::SparseMatrix<double> permuted_cell_matrix(const FrictionOperator& op, const std::vector<int>& pos,
                                                 const std::vector<int>& pinned, const std::vector<int>& vptr,
                                                 const std::vector<int>& vcell,
                                                 const PreviousAssembly* prev = nullptr) {
  const int nc = op.num_cells();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  const auto& N = op.vertex_cell_count();
  std::vector<char> is_pinned(nc, 0);
  for (int j : pinned) is_pinned[j] = 1;
  // the columns to compute (all without prev)
  std::vector<char> compute(nc, 1);
  if (prev) {
    const auto& optr = *prev->cellv_ptr;
    const auto& oidx = *prev->cellv_idx;
    const auto& oN = *prev->count;
    const int nv_old = static_cast<int>(oN.size());
    std::vector<char> dirty(nc, 0), touched(N.size(), 0);
    for (int j = 0; j < nc; ++j) {
      const int o = (*prev->old_pos_of)[j];
      bool same = o >= 0;
      if (same) {
        const int oc = (*prev->old_cell_at)[o];
        const int b = ptr[j], e = ptr[j + 1], ob = optr[oc];
        same = e - b == optr[oc + 1] - ob;
        for (int q = 0; same && q < e - b; ++q) {
          const int i = idx[b + q];
          same = i == oidx[ob + q] && i < nv_old && N[i] == oN[i];
        }
      }
      if (!same) {
        dirty[j] = 1;
        for (int q = ptr[j]; q < ptr[j + 1]; ++q) touched[idx[q]] = 1;
      }
    }
    for (int j = 0; j < nc; ++j) {
      bool c = dirty[j];
      for (int q = ptr[j]; !c && q < ptr[j + 1]; ++q) c = touched[idx[q]];
      compute[j] = c;
    }
  }
  // -1 / N_i once per vertex instead of once per (cell, vertex, neighbour cell): the same value
  std::vector<double> minus_inv_n(N.size());
  for (std::size_t i = 0; i < N.size(); ++i) minus_inv_n[i] = -1.0 / N[i];
  std::vector<int> at(nc), mark(nc, -1), verts, nbrs;
  for (int j = 0; j < nc; ++j) at[pos[j]] = j;
  std::vector<double> val(nc, 0.0);
  Eigen::SparseMatrix<double> Sp(nc, nc);
  std::vector<int> outer(nc + 1, 0), inner;
  std::vector<double> value;
  inner.reserve(static_cast<std::size_t>(nc) * 8);
  value.reserve(static_cast<std::size_t>(nc) * 8);
  for (int q = 0; q < nc; ++q) {
    const int j = at[q];
    if (!compute[j]) {  // the old column, positions mapped (increasing: the kept order keeps the old cells' order)
      const Eigen::SparseMatrix<double>& O = *prev->Sp;
      const int o = (*prev->old_pos_of)[j];
      const std::size_t start = inner.size();
      bool mapped = true;
      for (int r = O.outerIndexPtr()[o]; mapped && r < O.outerIndexPtr()[o + 1]; ++r) {
        const int to = (*prev->new_of_old)[O.innerIndexPtr()[r]];
        mapped = to >= 0 && to <= q;  // cannot fail when the test above holds; computed afresh if it does
        inner.push_back(to);
        value.push_back(O.valuePtr()[r]);
      }
      if (mapped) {
        outer[q + 1] = static_cast<int>(inner.size());
        continue;
      }
      inner.resize(start);
      value.resize(start);
    }
    nbrs.assign(1, q);
    val[j] = is_pinned[j] ? 1.0 : double(ptr[j + 1] - ptr[j]);
    mark[j] = q;
    if (!is_pinned[j]) {
      verts.assign(idx.begin() + ptr[j], idx.begin() + ptr[j + 1]);
      std::sort(verts.begin(), verts.end());
      for (int i : verts)
        for (int a = vptr[i]; a < vptr[i + 1]; ++a) {
          const int k = vcell[a];
          if (is_pinned[k] || pos[k] > q) continue;
          if (mark[k] != q) {
            mark[k] = q;
            val[k] = 0.0;
            nbrs.push_back(pos[k]);
          }
          val[k] += minus_inv_n[i];
        }
    }
    std::sort(nbrs.begin(), nbrs.end());
    for (int r : nbrs) {
      inner.push_back(r);
      value.push_back(val[at[r]]);
    }
    outer[q + 1] = static_cast<int>(inner.size());
  }
  Sp.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), Sp.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), Sp.innerIndexPtr());
  std::copy(value.begin(), value.end(), Sp.valuePtr());
  return Sp;
}

// The kept elimination order: each cell at its old position (pos_ids: ids in elimination
// order), else beside its mother, else last. False (pos untouched) when more than half of the
// cells are unknown. old_pos_of: each cell's old position, -1 for a new cell.
// The order is that of sorting the cells by (key, id), key = the cell's old position, else its
// mother's, else pos_ids.size(): a counting sort by key (ids are unique, so the order is the
// sort's), with the ids looked up in a table indexed by id (ids are small: never reused, counted
// from 0) instead of a hash map. O(cells) per topology change.
bool kept_order(const std::vector<std::int64_t>& ids, const std::vector<std::int64_t>& parents,
                const std::vector<std::int64_t>& pos_ids, std::vector<int>& pos,
                std::vector<int>& old_pos_of) {
  const int nc = static_cast<int>(ids.size());
  const int n_old = static_cast<int>(pos_ids.size());
  std::int64_t max_id = -1;
  bool ids_ok = true;
  for (std::int64_t id : pos_ids) {
    ids_ok = ids_ok && id >= 0;
    max_id = std::max(max_id, id);
  }
  for (std::int64_t id : ids) {
    ids_ok = ids_ok && id >= 0;
    max_id = std::max(max_id, id);
  }
  ids_ok = ids_ok && max_id < 4 * static_cast<std::int64_t>(nc + n_old) + 1024;  // a table, not a map
  std::vector<int> table;
  std::unordered_map<std::int64_t, int> hashed;
  if (ids_ok) {
    table.assign(static_cast<std::size_t>(max_id + 1), -1);
    for (int k = 0; k < n_old; ++k) table[static_cast<std::size_t>(pos_ids[k])] = k;
  } else {
    hashed.reserve(pos_ids.size());
    for (int k = 0; k < n_old; ++k) hashed.emplace(pos_ids[k], k);
  }
  auto old_pos = [&](std::int64_t id) -> int {
    if (ids_ok) return id >= 0 && id <= max_id ? table[static_cast<std::size_t>(id)] : -1;
    const auto it = hashed.find(id);
    return it == hashed.end() ? -1 : it->second;
  };
  std::vector<int> key(nc);
  int unknown = 0;
  old_pos_of.assign(nc, -1);
  for (int j = 0; j < nc; ++j) {
    int k = old_pos_of[j] = old_pos(ids[j]);
    if (k < 0) k = old_pos(parents[j]);
    if (k < 0) {
      k = n_old;
      ++unknown;
    }
    key[j] = k;
  }
  if (2 * unknown > nc) return false;
  std::vector<int> start(static_cast<std::size_t>(n_old) + 2, 0), order(nc);
  for (int j = 0; j < nc; ++j) ++start[key[j] + 1];
  for (int k = 0; k <= n_old; ++k) start[k + 1] += start[k];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int j = 0; j < nc; ++j) order[fill[key[j]]++] = j;
  auto by_id = [&ids](int a, int b) { return ids[a] < ids[b]; };
  for (int k = 0; k <= n_old; ++k)
    if (start[k + 1] - start[k] > 1) std::sort(order.begin() + start[k], order.begin() + start[k + 1], by_id);
  for (int r = 0; r < nc; ++r) pos[order[r]] = r;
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

// A fresh nested-dissection ordering of S (lower triangle) by METIS (METIS_NodeND, default
// options: its own fixed-seed random numbers, so the same matrix gives the same order), on the
// graph of S's off-diagonal pattern. Falls back to AMD when METIS refuses (it returns an error
// code, e.g. out of memory).
void nd_order(const Eigen::SparseMatrix<double>& S, std::vector<int>& pos) {
  const Eigen::SparseMatrix<double> C = S.selfadjointView<Eigen::Lower>();  // full pattern
  idx_t n = static_cast<idx_t>(C.cols());
  if (n <= 2) {  // nothing to order
    for (int j = 0; j < static_cast<int>(n); ++j) pos[j] = j;
    return;
  }
  std::vector<idx_t> xadj(n + 1, 0), adj;
  adj.reserve(static_cast<std::size_t>(C.nonZeros()) + 1);
  for (idx_t j = 0; j < n; ++j) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(C, j); it; ++it)
      if (it.row() != j) adj.push_back(static_cast<idx_t>(it.row()));
    xadj[j + 1] = static_cast<idx_t>(adj.size());
  }
  if (adj.empty()) adj.push_back(0);  // METIS reads adjncy even with no edges
  std::vector<idx_t> perm(n), iperm(n);
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_NUMBERING] = 0;
  if (METIS_NodeND(&n, xadj.data(), adj.data(), nullptr, options, perm.data(), iperm.data()) != METIS_OK) {
    amd_order(S, pos);
    return;
  }
  for (idx_t j = 0; j < n; ++j) pos[j] = static_cast<int>(iperm[j]);  // iperm: old -> new position
}

bool same_pattern(const Eigen::SparseMatrix<double>& a, const Eigen::SparseMatrix<double>& b) {
  const auto n = a.outerSize();
  return a.rows() == b.rows() && a.nonZeros() == b.nonZeros() &&
         std::equal(a.outerIndexPtr(), a.outerIndexPtr() + n + 1, b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr());
}

}  // namespace

DirectFrictionSolver::DirectFrictionSolver() : ldlt_(std::make_unique<SupernodalLdlt>()) {}
DirectFrictionSolver::~DirectFrictionSolver() = default;

void DirectFrictionSolver::topology_changed(const FrictionOperator& op) {
  const int nc = op.num_cells();
  vertex_cells(op, vptr_, vcell_);  // for the assembly and the solve's gather
  std::vector<int> old_pinned;
  old_pinned.swap(pinned_cells_);
  pinned_cells_ = pinned_cells(op);
  // The elimination order: kept (by cell id) when the ids allow, else a fresh one (ordering_).
  const bool have_ids = static_cast<int>(ids_.size()) == nc && static_cast<int>(parents_.size()) == nc;
  std::vector<int> pos(nc), old_pos_of;
  bool fresh = !have_ids || pos_ids_.empty() || next_fresh_;
  if (!fresh) fresh = !kept_order(ids_, parents_, pos_ids_, pos, old_pos_of);
  // positions between the last matrix Sp_ and this one (kept order only)
  std::vector<int> old_of_new, new_of_old;
  if (!fresh) {
    old_of_new.assign(nc, -1);
    new_of_old.assign(pos_ids_.size(), -1);  // old positions: those of pos_ids_
    for (int j = 0; j < nc; ++j)
      if (old_pos_of[j] >= 0) {
        old_of_new[pos[j]] = old_pos_of[j];
        new_of_old[old_pos_of[j]] = pos[j];
      }
  }
  Eigen::SparseMatrix<double> Sp(nc, nc);
  if (fresh) {
    const Eigen::SparseMatrix<double> S = pinned_cell_matrix(op, pinned_cells_, vptr_, vcell_);
    if (ordering_ == Ordering::Amd)
      amd_order(S, pos);
    else
      nd_order(S, pos);
    Eigen::SparseMatrix<double> assembled = permuted_cell_matrix(op, pos, pinned_cells_, vptr_, vcell_);
    Sp.swap(assembled);
  } else {
    // the previous assembly's columns where they cannot have changed: with the partial
    // refactorisation, when Sp_ is the kept order's last matrix and the pinned cells are the same
    const int n_old = static_cast<int>(Sp_.rows());
    bool reuse = partial_refactorisation && factor_valid_ && assembled_for_ids_ &&
                 static_cast<int>(pos_.size()) == n_old && old_pinned.size() == pinned_cells_.size();
    for (std::size_t k = 0; reuse && k < old_pinned.size(); ++k)
      reuse = old_pos_of[pinned_cells_[k]] >= 0 && old_pos_of[pinned_cells_[k]] == pos_[old_pinned[k]];
    std::vector<int> old_cell_at;
    PreviousAssembly prev{&Sp_, &prev_cellv_ptr_, &prev_cellv_idx_, &prev_count_, &old_pos_of, &old_cell_at, &new_of_old};
    if (reuse) {
      old_cell_at.assign(n_old, -1);
      for (int j = 0; j < n_old; ++j) old_cell_at[pos_[j]] = j;
    }
    Eigen::SparseMatrix<double> assembled =
        permuted_cell_matrix(op, pos, pinned_cells_, vptr_, vcell_, reuse ? &prev : nullptr);
    Sp.swap(assembled);  // not Sp = ...: Eigen 3.4 copies a returned SparseMatrix on assignment
  }
  const bool analyse = fresh || pos != pos_ || !same_pattern(Sp, Sp_);
  ++(!analyse ? counts_.numeric_only : fresh ? counts_.orderings : counts_.symbolic);
  long rows = -1;
  if (!fresh && factor_valid_ && partial_refactorisation) rows = ldlt_->refactorize(Sp, analyse, old_of_new, new_of_old);
  factor_valid_ = false;
  if (rows >= 0) {
    ++counts_.partial;
    counts_.rows_recomputed += rows;
    counts_.rows_total += nc;
  } else {
    if (analyse) ldlt_->analyse(Sp);
    ldlt_->factorize(Sp);
  }
  if (!ldlt_->ok())
    throw SimulationError("mechanics: the factorisation of the cell friction matrix failed (" +
                          std::to_string(nc) + " cells)");
  factor_valid_ = true;
  const double fill_per_cell = static_cast<double>(factor_nonzeros()) / std::max(1, nc);
  if (fresh) fresh_fill_ = fill_per_cell;
  Sp_.swap(Sp);  // not std::move: a copy in Eigen 3.4
  pos_ = std::move(pos);
  // what the next kept-order assembly may copy from (Sp_'s cells: their vertex lists and N_i)
  assembled_for_ids_ = have_ids && partial_refactorisation;
  if (assembled_for_ids_) {
    prev_cellv_ptr_ = op.cellv_ptr();
    prev_cellv_idx_ = op.cellv_idx();
    prev_count_ = op.vertex_cell_count();
  }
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
  factor_valid_ = false;        // the factor is in another order than the saved one: refactorise in full
  assembled_for_ids_ = false;  // and Sp_ too
  topology_changed(op);   // every cell known: exactly the saved order
  fresh_fill_ = fill;
  next_fresh_ = nf == 1;
}

void DirectFrictionSolver::set_cell_ids(const std::vector<std::int64_t>& id,
                                        const std::vector<std::int64_t>& parent) {
  ids_ = id;
  parents_ = parent;
}

long DirectFrictionSolver::factor_nonzeros() const {
  return ldlt_->nonzeros();
}

int DirectFrictionSolver::solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) {
  const int nc = op.num_cells(), nv = op.num_vertices();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  const auto& N = op.vertex_cell_count();
  const double inv_eta = 1.0 / op.eta_c();
  op.project_force(F, inv_eta, Fp_, threads_);  // projected, / eta_c
  rhs_.resize(nc, 3);
  parallel_range(nc, threads_, [&](int j0, int j1) {
    for (int j = j0; j < j1; ++j) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      for (int p = ptr[j]; p < ptr[j + 1]; ++p) s += Fp_.col(idx[p]) / N[idx[p]];
      rhs_.row(j) = s.transpose();
    }
  });
  for (int j : pinned_cells_) rhs_.row(j).setZero();
  // the three coordinates: one pass for all three on one thread; on two, x and y in one pass
  // beside z; on more, one column each (each column's solve is the same operations whatever
  // the grouping, so the same bits). Columns [c0, c0 + k) of the right-hand side go into
  // interleaved_ in elimination order, and back into sol_p_.
  sol_.resize(nc, 3);
  sol_p_.resize(nc, 3);
  auto interleave = [&](int c0, int k) {
    interleaved_.resize(static_cast<std::size_t>(k) * nc);
    for (int j = 0; j < nc; ++j)
      for (int c = 0; c < k; ++c) interleaved_[static_cast<std::size_t>(k) * pos_[j] + c] = rhs_(j, c0 + c);
  };
  auto deinterleave = [&](int c0, int k) {
    for (int q = 0; q < nc; ++q)
      for (int c = 0; c < k; ++c) sol_p_(q, c0 + c) = interleaved_[static_cast<std::size_t>(k) * q + c];
  };
#ifdef TV_HAVE_TBB
  if (threads_ == 2) {
    interleave(0, 2);
    for (int j = 0; j < nc; ++j) sol_p_(pos_[j], 2) = rhs_(j, 2);
    tbb::parallel_invoke([&] { ldlt_->solve2(interleaved_.data()); }, [&] { ldlt_->solve(sol_p_.col(2).data()); });
    deinterleave(0, 2);
  } else if (threads_ > 2) {
    for (int j = 0; j < nc; ++j) sol_p_.row(pos_[j]) = rhs_.row(j);
    tbb::parallel_for(0, 3, [&](int k) { ldlt_->solve(sol_p_.col(k).data()); });
  } else
#endif
  {
    interleave(0, 3);
    ldlt_->solve3(interleaved_.data());
    deinterleave(0, 3);
  }
  // rdot_i = (F_i / eta_c + sum of u_j over the cells j at i, in increasing j) / N_i
  if (threads_ > 1) {  // gathered per vertex (the scatter's order of sums, so the same bits)
    V.resize(3, nv);
    parallel_range(nv, threads_, [&](int i0, int i1) {
      for (int i = i0; i < i1; ++i) {
        Eigen::Vector3d s = Fp_.col(i);
        for (int q = vptr_[i]; q < vptr_[i + 1]; ++q) s += sol_p_.row(pos_[vcell_[q]]).transpose();
        V.col(i) = s / N[i];
      }
    });
  } else {
    for (int j = 0; j < nc; ++j) sol_.row(j) = sol_p_.row(pos_[j]);
    V = Fp_;
    for (int j = 0; j < nc; ++j) {
      const Eigen::Vector3d u = sol_.row(j).transpose();
      for (int p = ptr[j]; p < ptr[j + 1]; ++p) V.col(idx[p]) += u;
    }
    for (int i = 0; i < nv; ++i) V.col(i) /= N[i];
  }
  op.fix_gauge(V, threads_);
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
