// A supernodal multifrontal LDL^T factorisation of a sparse symmetric matrix in a given
// elimination order, with a partial re-factorisation that keeps every subtree the change did not
// reach. The cell friction matrix's solver (friction.cpp) uses it.
//
// Why its own: after a division or a reconnection the friction matrix changes in a few columns,
// but every exact re-factorisation must redo the elimination-tree paths from those columns to the
// root, and with a nested-dissection order the fronts at the top of the tree (a dense block of
// ~260 cells at 8000) hold most of the work. Eigen's SimplicialLDLT (up-looking, one scattered
// update per entry) recomputes whole rows of L there; here each front is a dense block updated
// with contiguous loops, and a kept subtree gives its parent the contribution block it gave
// before. CHOLMOD's supernodal factorisation is faster on large fronts with a tuned BLAS, but it
// has no partial re-factorisation (its update/downdate is history-dependent, which would break
// bit-identical restarts) and Debian's default BLAS is the reference one.
//
// Exactness: every number of a front is computed by the same operations in the same order from
// the matrix entries of its columns and its children's contribution blocks (children in
// increasing order), so a front whose subtree is unchanged holds the same bits as a fresh
// factorisation's, and the partial re-factorisation gives bit for bit the full factorisation of
// the new matrix in the same order (tested). The factor depends on the matrix and the order only.
#pragma once
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <utility>
#include <vector>

namespace tv::mech {

class SupernodalLdlt {
 public:
  using Sparse = Eigen::SparseMatrix<double>;
  // The symbolic analysis of `upper` (n x n, its upper triangle, compressed, sorted columns):
  // elimination tree, fundamental supernodes and their row structures.
  void analyse(const Sparse& upper);
  // The numeric factorisation of `upper` (its pattern analysed last; analysed here when nothing
  // or another size was) from scratch. False when a pivot is zero.
  bool factorize(const Sparse& upper);
  // After a change: `upper` the new matrix; new_pattern: its pattern differs from the last one's
  // (a new analysis is run here); old_of_new / new_of_old: positions between the last factorised
  // matrix and `upper` (-1: none). Fronts whose matrix columns, row structure and children are
  // those of an old front with an unchanged subtree are kept; the others are recomputed. Returns
  // the number of columns recomputed, or -1 when there is no valid last factor (then call
  // factorize()). ok() tells whether a pivot was zero.
  long refactorize(const Sparse& upper, bool new_pattern, const std::vector<int>& old_of_new,
                   const std::vector<int>& new_of_old);
  bool ok() const { return ok_; }
  // Solves L D L^T x = b in place for the columns of x (n x k, column-major); each column is
  // solved by the same operations whatever k.
  void solve(Eigen::MatrixXd& x) const;
  void solve(double* x) const;  // one column of n
  // Three columns at once, interleaved (x[3 i + c]: row i of column c): the same operations on
  // each column as solve(double*), in the same order (so the same bits), one pass over L.
  void solve3(double* x) const;
  void solve2(double* x) const;  // two columns, interleaved likewise
  int rows() const { return n_; }
  // Entries of L strictly below the diagonal (as Eigen's SimplicialLDLT counts them).
  long nonzeros() const { return nnz_l_; }
  int supernodes() const { return static_cast<int>(sym_.sn_first.size()) - 1; }

 private:
  // The symbolic analysis (analyse()): what a partial refactorisation compares the old with.
  struct Symbolic {
    std::vector<int> sn_first;         // supernode s has columns [sn_first[s], sn_first[s+1])
    std::vector<int> sn_of_col;        // column -> supernode
    std::vector<int> rs_ptr, rs_idx;   // each supernode's rows: its columns, then the rows below
    std::vector<int> ch_ptr, ch_idx;   // children, increasing
    std::vector<std::size_t> l_off;    // where each supernode's block of L starts in lval_
  };
  bool factor_front(int s, const Sparse& lower);
  template <int K>
  void solve_interleaved(double* x) const;
  void clear_numeric();

  int n_ = 0;
  long nnz_l_ = 0;
  bool ok_ = false, valid_ = false;
  bool lower_of_analysis_ = false;  // lower_ is the matrix analyse() was given (factorize() takes it)
  Symbolic sym_;
  // numeric
  Sparse lower_;  // the factorised matrix's lower triangle
  // each supernode's contribution block: (m - p) x (m - p), column-major, lower triangle, the
  // update to its parent (the upper triangle is never written or read, so it is not zeroed)
  std::vector<std::unique_ptr<double[]>> cb_;
  // each supernode's block of L (m x p, column-major: unit lower triangle + the rows below) at
  // sym_.l_off[s], one array for all (the solves walk it in order). Every block is written whole
  // (factor_front or a kept block's copy), so resizing does not zero it (a memset of all of L per
  // topology change otherwise).
  template <class T>
  struct NoZeroAllocator : std::allocator<T> {
    template <class U>
    struct rebind {
      using other = NoZeroAllocator<U>;
    };
    NoZeroAllocator() = default;
    template <class U>
    NoZeroAllocator(const NoZeroAllocator<U>&) noexcept {}
    template <class U>
    void construct(U* p) noexcept {
      ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... A>
    void construct(U* p, A&&... a) {
      ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
  };
  using Values = std::vector<double, NoZeroAllocator<double>>;
  Values lval_;
  Eigen::VectorXd d_;
  // workspace
  std::vector<int> relpos_;
  std::vector<double> work_;
};

}  // namespace tv::mech
