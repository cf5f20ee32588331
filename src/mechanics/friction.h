// Okuda's viscous friction (MODEL.md §3, Eqs 1 and 4):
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
  // Shifts V per component so that sum_i N_i V_i = 0 (the gauge above).
  void fix_gauge(Eigen::Matrix3Xd& V) const;
  // Subtracts from F its per-component (unweighted) mean, i.e. projects F onto the range of M.
  void project_force(Eigen::Matrix3Xd& F) const;
  // The assembled sparse M (scalar, n_V x n_V).
  Eigen::SparseMatrix<double> assemble() const;
  const std::vector<int>& vertex_cell_count() const { return count_; }
  const std::vector<int>& cellv_ptr() const { return cellv_ptr_; }
  const std::vector<int>& cellv_idx() const { return cellv_idx_; }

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

// Sparse LDL^T of M with one vertex of each connected tissue pinned (its row and column
// replaced by the identity), factorised once per topology; each solve projects F onto the
// range of M, back-substitutes the three coordinates at once and restores the gauge.
class DirectFrictionSolver final : public FrictionSolver {
 public:
  void topology_changed(const FrictionOperator& op) override;
  int solve(const FrictionOperator& op, const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& V) override;
  std::string name() const override { return "direct"; }
  long factor_nonzeros() const;
  // Solves M V = F for a scalar-per-coordinate right-hand side without the gauge shift (for
  // the implicit integrator and the stability estimate).
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>& factor() const { return ldlt_; }
  const std::vector<int>& pinned() const { return pinned_; }

 private:
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  std::vector<int> pinned_;
  Eigen::MatrixXd rhs_, sol_;
};

// The paper's self-consistent iteration rdot <- V_f(rdot) + F / eta, stopped when the mean
// residual (1/n_V) sum_i |rdot_i - V_f,i - F_i/eta_i| (velocity units) falls below E_th.
// Note: the residual of an iterate equals the change made by the next iteration.
class IterativeFrictionSolver final : public FrictionSolver {
 public:
  IterativeFrictionSolver(double tolerance, int max_iterations) : tol_(tolerance), max_iter_(max_iterations) {}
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
