// Okuda's viscous friction (docs/model.md §3, Eqs 1 and 4):
//   eta_i (dr_i/dt - V_f,i) = F_i,  eta_i = N_i eta_c,  V_f,i = mean over the cells at i of the
//   cell velocity, cell velocity = mean of its vertices' velocities.
// Written as M rdot = F with M = eta_c sum_j (diag(1_j) - 1_j 1_j^T / n_j): symmetric positive
// semi-definite, one scalar n_V x n_V matrix shared by the three coordinates, depending only on
// the topology. Its null space is uniform translation of each connected tissue.
//
// Gauge: both solvers return the velocity with zero friction-weighted mean, sum_i N_i rdot_i = 0
// over each connected tissue. That is the gauge the paper's self-consistent iteration keeps by
// itself when started from rest (the iteration preserves sum_i N_i rdot_i because 1^T M = 0 and
// internal forces sum to zero), so the two solvers agree without any post-hoc shift.
#pragma once
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "geometry/compiled.h"

namespace tv::mech {

// The topology-only data of the friction operator: N_i, the cell -> vertex CSR, the connected
// tissues (components of the vertex-cell graph) and the matrix-free product.
class FrictionOperator {
 public:
  void build(const Compiled& c, double eta_c);
  int num_vertices() const { return nv_; }
  int num_components() const { return ncomp_; }
  const std::vector<int>& component() const { return comp_; }
  double eta_c() const { return eta_c_; }
  // Y = M V (V, Y: 3 x #V).
  void apply(const Eigen::Matrix3Xd& V, Eigen::Matrix3Xd& Y) const;
  // V_f for every vertex: mean over the cells at i of the cell's vertex-mean velocity.
  void neighbour_velocity(const Eigen::Matrix3Xd& V, Eigen::Matrix3Xd& Vf) const;
  // Shifts V per component so that sum_i N_i V_i = 0 (the gauge above). The sums are serial in
  // vertex order and the shifts per vertex, so the bits do not depend on `threads`.
  void fix_gauge(Eigen::Matrix3Xd& V, int threads = 1) const;
  // Subtracts from F its per-component (unweighted) mean, i.e. projects F onto the range of M.
  void project_force(Eigen::Matrix3Xd& F) const { project_force(F, 1.0, F, 1); }
  // out = (F - F's per-component mean) * scale (out may be F), as fix_gauge for the threads.
  void project_force(const Eigen::Matrix3Xd& F, double scale, Eigen::Matrix3Xd& out, int threads) const;
  // One vertex per connected tissue (the first), pinned by the vertex-level solves.
  std::vector<int> pinned_vertices() const;
  // The assembled sparse M (scalar, n_V x n_V).
  Eigen::SparseMatrix<double> assemble() const;
  const std::vector<int>& vertex_cell_count() const { return count_; }
  const std::vector<int>& cellv_ptr() const { return cellv_ptr_; }
  const std::vector<int>& cellv_idx() const { return cellv_idx_; }
  int num_cells() const { return nc_; }

 private:
  int nv_ = 0, nc_ = 0, ncomp_ = 0;
  double eta_c_ = 1;
  std::vector<int> count_, cellv_ptr_, cellv_idx_, comp_, comp_size_;
  std::vector<double> comp_weight_;  // sum of N_i per component
  mutable Eigen::Matrix3Xd cell_mean_;
};

// Solves M rdot = F. `tolerance` is used by the iterative solver only.
class FrictionSolver {
 public:
  virtual ~FrictionSolver() = default;
  virtual void topology_changed(const FrictionOperator& op) = 0;
  // V: on entry a warm start (may be ignored), on exit the velocity. Returns the iterations.
  virtual int solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) = 0;
  virtual std::string name() const = 0;
};

// The default direct solver: exact, through the low-rank structure of M. With B the #V x #C
// vertex-cell incidence, D = diag(N_i) and W = diag(1/n_j), M = eta_c (D - B W B^T). Writing
// u = W B^T rdot (the cell velocities), M rdot = F becomes
//   S u = B^T D^-1 F / eta_c,  S = W^-1 - B^T D^-1 B,   rdot = D^-1 (F / eta_c + B u).
// S is #C x #C with S_jk = -sum_{i in j and k} 1/N_i: a weighted graph Laplacian of the cells
// (rows sum to zero), sparse with the cell-neighbour pattern, so its LDL^T is small and cheap
// (M itself is dense within each cell, and its LDL^T fills in badly). One cell per connected
// tissue is pinned (the constant null space of S), F is projected onto the range of M, and
// the result is shifted into the gauge. Factorised once per topology.
//
// Across topology changes the fill-reducing ordering is kept (docs/mechanics.md): the cells are
// ordered once (nested dissection or AMD, set_ordering); after a division or a reconnection the surviving cells keep their
// positions (matched by cell id, set_cell_ids) and the daughters take their mother's, so only
// the cheap symbolic pass (elimination tree, column counts) and the numeric factorisation are
// redone; an unchanged pattern is re-factorised numerically only. A fresh ordering is
// taken when the factor has grown by more than `refresh_fill` per cell since the last one, when
// most cells are unknown, or without ids. The solve is exact either way (an LDL^T of the same
// S, only the elimination order differs): results change at round-off level only.
//
// The factorisation is a supernodal multifrontal LDL^T (src/mechanics/supernodal_ldlt.h). In the
// kept order only part of it is recomputed (partial refactorisation): the fronts whose matrix
// columns changed (compared entry by entry with the last ones), whose row structure or children
// changed, and their ancestors in the elimination tree; every other front keeps its block of L,
// its entries of D and the contribution block it gives its parent. A front's numbers come from
// the same operations on the same inputs either way, so the factor is bit for bit the one a full
// factorisation of the same matrix in the same order gives (tested): it depends on S and the
// order only, never on the history, and a restart that re-factorises in the saved order
// continues bit for bit.
class SupernodalLdlt;  // supernodal_ldlt.h
class DirectFrictionSolver final : public FrictionSolver {
 public:
  // Stable cell ids (Tissue::state.id) and their parents (state.parent), compiled order, for
  // the next topology_changed(); without them every topology change takes a fresh ordering.
  void set_cell_ids(const std::vector<std::int64_t>& id, const std::vector<std::int64_t>& parent);
  void topology_changed(const FrictionOperator& op) override;
  int solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) override;
  std::string name() const override { return "direct"; }
  long factor_nonzeros() const;
  // The kept ordering as text (restart state: the elimination order depends on the run's
  // history, so a checkpoint carries it for a bit-identical continuation); empty without one.
  std::string ordering_state() const;
  // Re-factorises the current topology (op, after set_cell_ids) in the saved order. Throws
  // tv::InvalidInput when the text is malformed or names other cells than the tissue's.
  void restore_ordering(const std::string& text, const FrictionOperator& op);
  // > 1: the right-hand side per cell and the three coordinates' triangular solves in parallel
  // (each column is solved alone whatever the count, so the result does not depend on it).
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  // The fill-reducing ordering taken afresh (the first factorisation, and when the kept order's
  // fill has grown past refresh_fill): METIS's nested dissection (default; about half the
  // factor's flops of AMD at 8000 cells, docs/performance.md) or Eigen's AMD. A kept or
  // restored order is used as it is whatever this says.
  enum class Ordering { NestedDissection, Amd };
  void set_ordering(Ordering o) { ordering_ = o; }
  DirectFrictionSolver();
  ~DirectFrictionSolver() override;
  DirectFrictionSolver(const DirectFrictionSolver&) = delete;
  DirectFrictionSolver& operator=(const DirectFrictionSolver&) = delete;
  // Off: every change is re-factorised in full (bench, tests; the same factor bit for bit).
  bool partial_refactorisation = true;
  // What the factorisations since construction took (bench, tests).
  struct Counts {
    long orderings = 0;        // fresh orderings (set_ordering; with symbolic analysis)
    long symbolic = 0;         // symbolic analyses with the kept ordering
    long numeric_only = 0;     // unchanged pattern: numeric factorisation only
    long partial = 0;          // of symbolic and numeric_only: partial refactorisations
    long rows_recomputed = 0;  // by them (columns of the factor in recomputed fronts)
    long rows_total = 0;       // their factors' columns
  };
  const Counts& counts() const { return counts_; }
  double refresh_fill = 1.2;  // fresh ordering when factor nnz per cell exceeds this x the last fresh one

 private:
  int threads_ = 1;
  Ordering ordering_ = Ordering::NestedDissection;
  Counts counts_;
  // LDL^T of P S P^T in the kept order (P: cell -> position, pos_)
  std::unique_ptr<SupernodalLdlt> ldlt_;
  bool factor_valid_ =
      false;  // ldlt_ factorises Sp_ (in the order pos_ids_): a partial refactorisation may start from it
  Eigen::SparseMatrix<double> Sp_;  // P S P^T, upper triangle (its pattern decides numeric-only)
  std::vector<int> pos_;            // elimination position of each cell
  std::vector<std::int64_t> ids_, parents_, pos_ids_;  // ids given; ids in elimination order
  double fresh_fill_ = 0;                              // factor nnz per cell after the last fresh ordering
  bool next_fresh_ = false;  // the fill guard tripped: the next change takes a fresh ordering
  std::vector<int> pinned_cells_;
  // the cells' vertex lists and N_i of Sp_'s assembly (assembled_for_ids_: in the order pos_ids_),
  // for the next kept-order assembly to copy unchanged columns
  bool assembled_for_ids_ = false;
  std::vector<int> prev_cellv_ptr_, prev_cellv_idx_, prev_count_;
  Eigen::MatrixXd rhs_, sol_, sol_p_;
  std::vector<double> interleaved_;  // the one-thread solve's three columns, interleaved
  Eigen::Matrix3Xd Fp_;
  // vertex -> cells (increasing) of the operator factorised last: for its assembly and for the
  // threads' gather of the cell velocities
  std::vector<int> vptr_, vcell_;
};

// The textbook route, kept for comparison (bench) and as an independent check (tests): sparse
// LDL^T of the #V x #V matrix M with one vertex per connected tissue pinned (its row and
// column replaced by eta_c * identity). Exact as well, but M's dense cell blocks make the
// factor large: ~20x slower per solve (and ~60x slower to factorise) than DirectFrictionSolver
// on a 4000-cell vesicle.
class VertexLdltFrictionSolver final : public FrictionSolver {
 public:
  void topology_changed(const FrictionOperator& op) override;
  int solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) override;
  std::string name() const override { return "vertex-ldlt"; }
  long factor_nonzeros() const;

 private:
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  Eigen::MatrixXd rhs_, sol_;
};

// The paper's self-consistent iteration rdot <- V_f(rdot) + F / eta, stopped when the mean
// residual (1/n_V) sum_i |rdot_i - V_f,i - F_i/eta_i| (velocity units) falls below E_th.
// Note: the residual of an iterate equals the change made by the next iteration.
class IterativeFrictionSolver final : public FrictionSolver {
 public:
  IterativeFrictionSolver(double tolerance, int max_iterations)
      : tol_(tolerance), max_iter_(max_iterations) {}
  void topology_changed(const FrictionOperator&) override {}
  int solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) override;
  std::string name() const override { return "iterative"; }
  double last_residual() const { return last_residual_; }

 private:
  double tol_;
  int max_iter_;
  double last_residual_ = 0;
  Eigen::Matrix3Xd Vf_;
};

}  // namespace tv::mech
