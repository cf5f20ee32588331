#include "src/mechanics/implicit.h"

#include <algorithm>
#include <map>

namespace tv::mech {

void LinearlyImplicitSystem::topology_changed(const FrictionOperator& op) {
  const int nc = op.num_cells(), nv = op.num_vertices();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  vptr_.assign(nv + 1, 0);
  for (int i : idx) ++vptr_[i + 1];
  for (int i = 0; i < nv; ++i) vptr_[i + 1] += vptr_[i];
  vcell_.resize(idx.size());
  vpos_.resize(idx.size());
  std::vector<int> fill(vptr_.begin(), vptr_.end() - 1);
  for (int j = 0; j < nc; ++j)
    for (int p = ptr[j]; p < ptr[j + 1]; ++p) {
      const int s = fill[idx[p]]++;
      vcell_[s] = j;
      vpos_[s] = p;
    }
  // Cell-pair blocks.
  std::map<std::pair<int, int>, int> pair_id;
  std::vector<std::pair<int, int>> pairs;
  auto id_of = [&](int j, int k) {
    auto [it, inserted] = pair_id.emplace(std::make_pair(j, k), static_cast<int>(pairs.size()));
    if (inserted) pairs.emplace_back(j, k);
    return it->second;
  };
  diag_block_.resize(nc);
  for (int j = 0; j < nc; ++j) diag_block_[j] = id_of(j, j);
  pair_of_.clear();
  for (int i = 0; i < nv; ++i)
    for (int a = vptr_[i]; a < vptr_[i + 1]; ++a)
      for (int b = vptr_[i]; b < vptr_[i + 1]; ++b) pair_of_.push_back(id_of(vcell_[a], vcell_[b]));
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(pairs.size() * 16);
  for (const auto& [j, k] : pairs)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) trip.emplace_back(4 * j + r, 4 * k + c, 1.0);
  K_.resize(4 * nc, 4 * nc);
  K_.setFromTriplets(trip.begin(), trip.end());
  K_.makeCompressed();
  block_pos_.resize(pairs.size() * 16);
  for (std::size_t q = 0; q < pairs.size(); ++q)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) {
        const int row = 4 * pairs[q].first + r, col = 4 * pairs[q].second + c;
        const int* b = K_.innerIndexPtr() + K_.outerIndexPtr()[col];
        const int* e = K_.innerIndexPtr() + K_.outerIndexPtr()[col + 1];
        block_pos_[q * 16 + r * 4 + c] = static_cast<int>(std::lower_bound(b, e, row) - K_.innerIndexPtr());
      }
  pinned_cells_.assign(op.num_components(), -1);
  for (int j = 0; j < nc; ++j) {
    const int k = op.component()[idx[ptr[j]]];
    if (pinned_cells_[k] < 0) pinned_cells_[k] = j;
  }
  ldlt_.analyzePattern(K_);
}

bool LinearlyImplicitSystem::solve(const FrictionOperator& op, const Eigen::Matrix3Xd& G, const Eigen::VectorXd& w,
                                   double h, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& dX) {
  const int nc = op.num_cells(), nv = op.num_vertices();
  const auto& ptr = op.cellv_ptr();
  const auto& N = op.vertex_cell_count();
  const double alpha = h / op.eta_c();
  double* val = K_.valuePtr();
  std::fill(val, val + K_.nonZeros(), 0.0);
  // U^T Dt^-1 U, vertex by vertex, over the pairs of cells at each vertex.
  std::size_t q = 0;
  for (int i = 0; i < nv; ++i) {
    const double c = alpha / N[i];
    for (int a = vptr_[i]; a < vptr_[i + 1]; ++a) {
      const auto gj = G.col(vpos_[a]);
      for (int b = vptr_[i]; b < vptr_[i + 1]; ++b) {
        const auto gk = G.col(vpos_[b]);
        const int* pos = &block_pos_[16 * pair_of_[q++]];
        for (int d = 0; d < 3; ++d) {
          val[pos[d * 4 + d]] += c;          // u_j . u_k
          val[pos[d * 4 + 3]] += c * gk[d];  // u_j . q_k
          val[pos[12 + d]] += c * gj[d];     // q_j . u_k
        }
        val[pos[15]] += c * gj.dot(gk);  // q_j . q_k
      }
    }
  }
  // C^-1 = blockdiag(-(h/eta) W^-1 (x) I3, W_vol^-1).
  for (int j = 0; j < nc; ++j) {
    const int* pos = &block_pos_[16 * diag_block_[j]];
    const double nj = ptr[j + 1] - ptr[j];
    for (int d = 0; d < 3; ++d) val[pos[d * 4 + d]] -= alpha * nj;
    val[pos[15]] += 1.0 / w[j];
  }
  // Pin the mean displacement of one cell per connected tissue (the translation gauge).
  std::vector<char> pinned_row(4 * nc, 0);
  for (int j : pinned_cells_)
    for (int d = 0; d < 3; ++d) pinned_row[4 * j + d] = 1;
  for (int col = 0; col < 4 * nc; ++col)
    for (int k = K_.outerIndexPtr()[col]; k < K_.outerIndexPtr()[col + 1]; ++k) {
      const int row = K_.innerIndexPtr()[k];
      if (pinned_row[row] || pinned_row[col]) val[k] = row == col ? -alpha : 0.0;
    }
  ldlt_.factorize(K_);
  if (ldlt_.info() != Eigen::Success) return false;
  // Right-hand side U^T Dt^-1 F with F projected onto the range.
  Fp_ = F;
  op.project_force(Fp_);
  rhs_.setZero(4 * nc);
  for (int i = 0; i < nv; ++i) {
    const double c = alpha / N[i];
    for (int a = vptr_[i]; a < vptr_[i + 1]; ++a) {
      const int j = vcell_[a];
      rhs_.segment<3>(4 * j) += c * Fp_.col(i);
      rhs_[4 * j + 3] += c * G.col(vpos_[a]).dot(Fp_.col(i));
    }
  }
  for (int j : pinned_cells_) rhs_.segment<3>(4 * j).setZero();
  y_ = ldlt_.solve(rhs_);
  dX.resize(3, nv);
  for (int i = 0; i < nv; ++i) {
    Eigen::Vector3d s = Fp_.col(i);
    for (int a = vptr_[i]; a < vptr_[i + 1]; ++a) {
      const int j = vcell_[a];
      s -= y_.segment<3>(4 * j) + y_[4 * j + 3] * G.col(vpos_[a]);
    }
    dX.col(i) = (alpha / N[i]) * s;
  }
  op.fix_gauge(dX);
  return dX.allFinite();
}

}  // namespace tv::mech
