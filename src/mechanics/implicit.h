// The linear system of the linearly implicit Euler step (docs/model.md §3 dynamics, stiff option):
//   (M/h + H) dX = F,  H = sum_j w_j g_j g_j^T  (g_j = grad v_j, w_j = k_v / v_eq,j^2:
//   the Gauss-Newton part of the volume term's Hessian).
// Both M = eta_c (D - B W B^T) and H are low rank beyond the diagonal D = diag(N_i), so the
// step is solved through the Woodbury identity with U = [B (x) I3 | G] (one 3-vector mean
// displacement and one volume multiplier per cell):
//   K y = U^T Dt^-1 F,  K = C^-1 + U^T Dt^-1 U,  dX = Dt^-1 (F - U y),  Dt = (eta_c/h) D (x) I3,
// where K is 4#C x 4#C, sparse with the cell-neighbour pattern and quasi-definite once one
// cell per connected tissue has its mean pinned (K = [-a S (x) I3, .; ., positive]), so a
// sparse LDL^T of it is stable in any ordering. Pattern analysed once per topology; values and
// numeric factorisation each step. The result is put in the gauge (zero N-weighted mean).
#pragma once
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "src/mechanics/friction.h"

namespace tv::mech {

class LinearlyImplicitSystem {
 public:
  void topology_changed(const FrictionOperator& op);
  // vol_grad: 3 x cellv (cell_volume_gradients); w: #C weights > 0; F: 3 x #V; dX: result.
  // Returns false when the factorisation fails.
  bool solve(const FrictionOperator& op, const Eigen::Matrix3Xd& vol_grad, const Eigen::VectorXd& w, double h,
             const Eigen::Matrix3Xd& F, Eigen::Matrix3Xd& dX);

 private:
  std::vector<int> vptr_, vcell_, vpos_;  // vertex -> (cell, position in that cell's cellv list)
  std::vector<int> pair_of_;              // per (vertex, a, b) incidence pair: its cell-pair block
  std::vector<int> block_pos_;            // per cell-pair block: 16 value positions (r*4+c)
  std::vector<int> diag_block_;           // per cell: the block of (j, j)
  std::vector<int> pinned_cells_;
  Eigen::SparseMatrix<double> K_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt_;
  Eigen::VectorXd rhs_, y_;
  Eigen::Matrix3Xd Fp_;
};

}  // namespace tv::mech
