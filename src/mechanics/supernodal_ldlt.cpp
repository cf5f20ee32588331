#include "src/mechanics/supernodal_ldlt.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace tv::mech {

namespace {

// The dense kernel of one front: F (m x m, column-major, lower triangle) assembled; its first p
// columns are eliminated (left-looking: column j takes the updates of columns k < min(j, p) in
// increasing k, then is a pivot when j < p). W keeps each eliminated column before its scaling
// (W(j, k) = L(j, k) d_k). Entry (i, j) sees exactly: its assembled value, then - L(i,k) W(j,k)
// for k = 0, 1, ... in this order, one multiplication and one subtraction each (no fused
// multiply-add, no reassociation: the unrolled loops below keep that order), so the result does
// not depend on how the loops are blocked. Returns false at a zero pivot.
// Compiled twice (GCC function multi-versioning, chosen once at load time by the CPU): for AVX2
// (4 doubles per instruction) and for the baseline (SSE2, 2). Neither contracts a*b - c into a
// fused multiply-add (AVX2 alone has no FMA; fp-contract off besides), so both give the same
// bits.
__attribute__((target_clones("avx2", "default"), optimize("fp-contract=off")))
bool eliminate(double* F, double* W, int m, int p, double* d) {
  for (int j = 0; j < m; ++j) {
    double* __restrict Fj = F + static_cast<std::size_t>(j) * m;
    const int kmax = std::min(j, p);
    int k = 0;
    for (; k + 4 <= kmax; k += 4) {
      const double* __restrict L0 = F + static_cast<std::size_t>(k) * m;
      const double* __restrict L1 = L0 + m;
      const double* __restrict L2 = L1 + m;
      const double* __restrict L3 = L2 + m;
      const double w0 = W[static_cast<std::size_t>(k) * m + j], w1 = W[static_cast<std::size_t>(k + 1) * m + j],
                   w2 = W[static_cast<std::size_t>(k + 2) * m + j], w3 = W[static_cast<std::size_t>(k + 3) * m + j];
      for (int i = j; i < m; ++i) {
        double x = Fj[i];
        x -= L0[i] * w0;
        x -= L1[i] * w1;
        x -= L2[i] * w2;
        x -= L3[i] * w3;
        Fj[i] = x;
      }
    }
    for (; k < kmax; ++k) {
      const double* __restrict Lk = F + static_cast<std::size_t>(k) * m;
      const double w = W[static_cast<std::size_t>(k) * m + j];
      for (int i = j; i < m; ++i) Fj[i] -= Lk[i] * w;
    }
    if (j < p) {
      const double dj = Fj[j];
      if (dj == 0.0) return false;
      d[j] = dj;
      double* __restrict Wj = W + static_cast<std::size_t>(j) * m;
      for (int i = j + 1; i < m; ++i) {
        Wj[i] = Fj[i];
        Fj[i] = Fj[i] / dj;
      }
    }
  }
  return true;
}

// The children of each node of a forest given by parent[] (-1 at a root), as a CSR (ptr, idx),
// each node's children in increasing order.
void children_of(const std::vector<int>& parent, std::vector<int>& ptr, std::vector<int>& idx) {
  const int n = static_cast<int>(parent.size());
  ptr.assign(n + 1, 0);
  for (int j = 0; j < n; ++j)
    if (parent[j] >= 0) ++ptr[parent[j] + 1];
  for (int j = 0; j < n; ++j) ptr[j + 1] += ptr[j];
  idx.resize(ptr[n]);
  std::vector<int> fill(ptr.begin(), ptr.end() - 1);
  for (int j = 0; j < n; ++j)
    if (parent[j] >= 0) idx[fill[parent[j]]++] = j;
}

}  // namespace

void SupernodalLdlt::clear_numeric() {
  cb_.clear();
  valid_ = false;
  ok_ = false;
}

void SupernodalLdlt::analyse(const Sparse& upper) {
  const int n = static_cast<int>(upper.cols());
  n_ = n;
  clear_numeric();
  // the elimination tree (Liu's algorithm with path compression, as CSparse's cs_etree)
  std::vector<int> parent(n, -1);
  {
    std::vector<int> ancestor(n, -1);
    const int* up = upper.outerIndexPtr();
    const int* ui = upper.innerIndexPtr();
    for (int k = 0; k < n; ++k)
      for (int q = up[k]; q < up[k + 1]; ++q)
        for (int i = ui[q], next; i != -1 && i < k; i = next) {
          next = ancestor[i];
          ancestor[i] = k;
          if (next == -1) parent[i] = k;
        }
  }
  std::vector<int> cptr, cidx;  // each column's children, increasing
  children_of(parent, cptr, cidx);
  lower_ = upper.transpose();
  lower_of_analysis_ = true;
  const int* lp = lower_.outerIndexPtr();
  const int* li = lower_.innerIndexPtr();
  // Supernodes and their rows in one pass over the columns. Column j joins the supernode of j - 1
  // when it is j - 1's parent and its rows of L are those of j - 1 without j itself: every row
  // below j of its matrix column and of its other children's structures is one of j - 1's (the
  // converse always holds), i.e. j has one row fewer below the diagonal than j - 1 (a fundamental
  // supernode, children other than j - 1 allowed). Else j starts a supernode whose rows are the
  // sorted union of those. A supernode's rows below its last column, `below`, are kept in a CSR.
  sym_.sn_first.clear();
  sym_.sn_of_col.assign(n, 0);
  std::vector<int> below_ptr(1, 0), below;
  below.reserve(static_cast<std::size_t>(lower_.nonZeros()) * 2);
  std::vector<int> mark(n, -1), cur;  // cur: the open supernode's rows below its last column
  std::size_t head = 0;                // cur[head..] are they
  auto below_of = [&](int c, auto&& fn) {  // the rows of column c's supernode below it (c is its last column)
    const int sc = sym_.sn_of_col[c];
    for (int q = below_ptr[sc]; q < below_ptr[sc + 1]; ++q) fn(below[q]);
  };
  auto close = [&] {
    below.insert(below.end(), cur.begin() + static_cast<std::ptrdiff_t>(head), cur.end());
    below_ptr.push_back(static_cast<int>(below.size()));
  };
  for (int j = 0; j < n; ++j) {
    const int s_open = static_cast<int>(sym_.sn_first.size()) - 1;
    bool join = j > 0 && parent[j - 1] == j && head < cur.size() && cur[head] == j;
    for (int q = lp[j]; join && q < lp[j + 1]; ++q) join = li[q] <= j || mark[li[q]] == s_open;
    for (int q = cptr[j]; join && q < cptr[j + 1]; ++q)
      if (cidx[q] != j - 1) below_of(cidx[q], [&](int r) { join = join && (r <= j || mark[r] == s_open); });
    if (join) {
      sym_.sn_of_col[j] = s_open;
      ++head;
      continue;
    }
    if (s_open >= 0) close();
    const int s = s_open + 1;
    sym_.sn_first.push_back(j);
    sym_.sn_of_col[j] = s;
    cur.clear();
    head = 0;
    auto add = [&](int r) {
      if (r > j && mark[r] != s) {
        mark[r] = s;
        cur.push_back(r);
      }
    };
    for (int q = lp[j]; q < lp[j + 1]; ++q) add(li[q]);
    for (int q = cptr[j]; q < cptr[j + 1]; ++q) below_of(cidx[q], add);
    std::sort(cur.begin(), cur.end());
  }
  if (n > 0) close();
  const int ns = static_cast<int>(sym_.sn_first.size());
  sym_.sn_first.push_back(n);
  std::vector<int> sn_parent(ns, -1);
  for (int s = 0; s < ns; ++s) {
    const int l = sym_.sn_first[s + 1] - 1;
    if (parent[l] >= 0) sn_parent[s] = sym_.sn_of_col[parent[l]];
  }
  children_of(sn_parent, sym_.ch_ptr, sym_.ch_idx);
  // each supernode's rows: its columns, then `below`; L's entries below the diagonal
  sym_.rs_ptr.assign(ns + 1, 0);
  nnz_l_ = 0;
  for (int s = 0; s < ns; ++s) {
    const long p = sym_.sn_first[s + 1] - sym_.sn_first[s], b = below_ptr[s + 1] - below_ptr[s];
    sym_.rs_ptr[s + 1] = sym_.rs_ptr[s] + static_cast<int>(p + b);
    nnz_l_ += p * (p - 1) / 2 + p * b;
  }
  sym_.rs_idx.resize(sym_.rs_ptr[ns]);
  for (int s = 0; s < ns; ++s) {
    int* out = sym_.rs_idx.data() + sym_.rs_ptr[s];
    for (int c = sym_.sn_first[s]; c < sym_.sn_first[s + 1]; ++c) *out++ = c;
    std::copy(below.begin() + below_ptr[s], below.begin() + below_ptr[s + 1], out);
  }
  sym_.l_off.assign(ns + 1, 0);
  for (int s = 0; s < ns; ++s)
    sym_.l_off[s + 1] = sym_.l_off[s] + static_cast<std::size_t>(sym_.rs_ptr[s + 1] - sym_.rs_ptr[s]) * (sym_.sn_first[s + 1] - sym_.sn_first[s]);
  relpos_.assign(n, -1);
}

bool SupernodalLdlt::factor_front(int s, const Sparse& lower) {
  const int f = sym_.sn_first[s], p = sym_.sn_first[s + 1] - f;
  const int r0 = sym_.rs_ptr[s], m = sym_.rs_ptr[s + 1] - r0;
  const int* R = sym_.rs_idx.data() + r0;
  for (int a = 0; a < m; ++a) relpos_[R[a]] = a;
  const std::size_t mm = static_cast<std::size_t>(m) * m;
  if (work_.size() < 2 * mm) work_.resize(2 * mm);
  double* F = work_.data();
  double* W = F + mm;
  for (int b = 0; b < m; ++b) std::fill(F + static_cast<std::size_t>(b) * m + b, F + static_cast<std::size_t>(b + 1) * m, 0.0);
  // the matrix's entries of the front's columns
  const int* lp = lower.outerIndexPtr();
  const int* li = lower.innerIndexPtr();
  const double* lx = lower.valuePtr();
  for (int t = 0; t < p; ++t) {
    double* Ft = F + static_cast<std::size_t>(t) * m;
    for (int q = lp[f + t]; q < lp[f + t + 1]; ++q) Ft[relpos_[li[q]]] += lx[q];
  }
  // the children's contribution blocks, in increasing order
  std::vector<int> idx;
  for (int q = sym_.ch_ptr[s]; q < sym_.ch_ptr[s + 1]; ++q) {
    const int c = sym_.ch_idx[q];
    const int pc = sym_.sn_first[c + 1] - sym_.sn_first[c];
    const int* Rc = sym_.rs_idx.data() + sym_.rs_ptr[c] + pc;
    const int mc = sym_.rs_ptr[c + 1] - sym_.rs_ptr[c] - pc;
    idx.resize(mc);
    for (int a = 0; a < mc; ++a) idx[a] = relpos_[Rc[a]];
    const double* cb = cb_[c].get();
    for (int b = 0; b < mc; ++b) {
      double* Fb = F + static_cast<std::size_t>(idx[b]) * m;
      const double* cbb = cb + static_cast<std::size_t>(b) * mc;
      for (int a = b; a < mc; ++a) Fb[idx[a]] += cbb[a];
    }
  }
  for (int a = 0; a < m; ++a) relpos_[R[a]] = -1;
  if (!eliminate(F, W, m, p, d_.data() + f)) return false;
  std::copy(F, F + static_cast<std::size_t>(m) * p, lval_.data() + sym_.l_off[s]);
  const int mc = m - p;
  cb_[s].reset(mc ? new double[static_cast<std::size_t>(mc) * mc] : nullptr);
  for (int b = 0; b < mc; ++b) {
    const double* src = F + static_cast<std::size_t>(p + b) * m + p;
    std::copy(src + b, src + mc, cb_[s].get() + static_cast<std::size_t>(b) * mc + b);
  }
  return true;
}

bool SupernodalLdlt::factorize(const Sparse& upper) {
  if (static_cast<int>(upper.cols()) != n_ || sym_.sn_first.empty())
    analyse(upper);
  else if (!lower_of_analysis_)
    lower_ = upper.transpose();
  lower_of_analysis_ = false;
  const int ns = supernodes();
  cb_.clear();
  cb_.resize(ns);
  lval_.resize(sym_.l_off[ns]);
  d_.resize(n_);
  ok_ = true;
  for (int s = 0; s < ns && ok_; ++s) ok_ = factor_front(s, lower_);
  valid_ = ok_;
  return ok_;
}

long SupernodalLdlt::refactorize(const Sparse& upper, bool new_pattern, const std::vector<int>& old_of_new,
                                 const std::vector<int>& new_of_old) {
  if (!valid_) return -1;
  // the last factor, moved aside (its symbolic analysis only when a new one replaces it)
  Symbolic replaced;
  if (new_pattern) replaced = std::move(sym_);
  Sparse o_lower;
  o_lower.swap(lower_);
  std::vector<std::unique_ptr<double[]>> o_cb;
  o_cb.swap(cb_);
  Values o_lval;
  o_lval.swap(lval_);
  const Eigen::VectorXd o_d = d_;
  if (new_pattern)
    analyse(upper);
  else
    lower_ = upper.transpose();
  lower_of_analysis_ = false;
  const Symbolic& o = new_pattern ? replaced : sym_;
  const int n = n_, ns = supernodes();
  if (static_cast<int>(old_of_new.size()) != n) return -1;
  cb_.clear();
  cb_.resize(ns);
  lval_.resize(sym_.l_off[ns]);
  d_.resize(n);
  const int* lp = lower_.outerIndexPtr();
  const int* li = lower_.innerIndexPtr();
  const double* lx = lower_.valuePtr();
  const int* op = o_lower.outerIndexPtr();
  const int* oi = o_lower.innerIndexPtr();
  const double* ox = o_lower.valuePtr();
  const int n_old = static_cast<int>(o_lower.cols());
  auto same_column = [&](int j, int oj) {
    if (lp[j + 1] - lp[j] != op[oj + 1] - op[oj]) return false;
    for (int q = lp[j], r = op[oj]; q < lp[j + 1]; ++q, ++r)
      if (li[q] != new_of_old[oi[r]] || lx[q] != ox[r]) return false;
    return true;
  };
  std::vector<int> match(ns, -1);
  long recomputed = 0;
  ok_ = true;
  for (int s = 0; s < ns && ok_; ++s) {
    const int f = sym_.sn_first[s], p = sym_.sn_first[s + 1] - f;
    const int m = sym_.rs_ptr[s + 1] - sym_.rs_ptr[s];
    int os = -1;
    const int of = old_of_new[f];
    if (of >= 0 && of < n_old) {
      os = o.sn_of_col[of];
      bool same = o.sn_first[os] == of && o.sn_first[os + 1] - of == p && o.rs_ptr[os + 1] - o.rs_ptr[os] == m &&
                  o.ch_ptr[os + 1] - o.ch_ptr[os] == sym_.ch_ptr[s + 1] - sym_.ch_ptr[s];
      for (int t = 1; same && t < p; ++t) same = old_of_new[f + t] == of + t;
      for (int a = 0; same && a < m; ++a) same = new_of_old[o.rs_idx[o.rs_ptr[os] + a]] == sym_.rs_idx[sym_.rs_ptr[s] + a];
      for (int q = sym_.ch_ptr[s], r = o.ch_ptr[os]; same && q < sym_.ch_ptr[s + 1]; ++q, ++r)
        same = match[sym_.ch_idx[q]] >= 0 && match[sym_.ch_idx[q]] == o.ch_idx[r];
      for (int t = 0; same && t < p; ++t) same = same_column(f + t, of + t);
      if (!same) os = -1;
    }
    if (os >= 0) {
      match[s] = os;
      cb_[s] = std::move(o_cb[os]);
      std::copy(o_lval.begin() + static_cast<std::ptrdiff_t>(o.l_off[os]),
                o_lval.begin() + static_cast<std::ptrdiff_t>(o.l_off[os + 1]),
                lval_.begin() + static_cast<std::ptrdiff_t>(sym_.l_off[s]));
      for (int t = 0; t < p; ++t) d_[f + t] = o_d[of + t];
    } else {
      recomputed += p;
      ok_ = factor_front(s, lower_);
    }
  }
  valid_ = ok_;
  return recomputed;
}

void SupernodalLdlt::solve(Eigen::MatrixXd& x) const {
  for (Eigen::Index c = 0; c < x.cols(); ++c) solve(x.col(c).data());
}

// L D L^T x = b for K columns interleaved (x[K i + c]); each column sees the same operations in
// the same order whatever K (the loops over c are independent), so solve() and solve3() agree
// bit for bit.
template <int K>
void SupernodalLdlt::solve_interleaved(double* X) const {
  const int ns = supernodes();
  for (int s = 0; s < ns; ++s) {  // L y = b
    const int f = sym_.sn_first[s], p = sym_.sn_first[s + 1] - f;
    const int m = sym_.rs_ptr[s + 1] - sym_.rs_ptr[s];
    const int* R = sym_.rs_idx.data() + sym_.rs_ptr[s];
    const double* L = lval_.data() + sym_.l_off[s];
    for (int t = 0; t < p; ++t) {
      double xt[K];
      for (int c = 0; c < K; ++c) xt[c] = X[K * (f + t) + c];
      const double* Lt = L + static_cast<std::size_t>(t) * m;
      for (int a = t + 1; a < m; ++a) {
        double* y = X + static_cast<std::size_t>(K) * (a < p ? f + a : R[a]);
        for (int c = 0; c < K; ++c) y[c] -= Lt[a] * xt[c];
      }
    }
  }
  for (int i = 0; i < n_; ++i)
    for (int c = 0; c < K; ++c) X[K * i + c] /= d_[i];
  for (int s = ns - 1; s >= 0; --s) {  // L^T x = y
    const int f = sym_.sn_first[s], p = sym_.sn_first[s + 1] - f;
    const int m = sym_.rs_ptr[s + 1] - sym_.rs_ptr[s];
    const int* R = sym_.rs_idx.data() + sym_.rs_ptr[s];
    const double* L = lval_.data() + sym_.l_off[s];
    for (int t = p - 1; t >= 0; --t) {
      const double* Lt = L + static_cast<std::size_t>(t) * m;
      double* y = X + static_cast<std::size_t>(K) * (f + t);
      double v[K];
      for (int c = 0; c < K; ++c) v[c] = y[c];
      for (int a = t + 1; a < m; ++a) {
        const double* z = X + static_cast<std::size_t>(K) * (a < p ? f + a : R[a]);
        for (int c = 0; c < K; ++c) v[c] -= Lt[a] * z[c];
      }
      for (int c = 0; c < K; ++c) y[c] = v[c];
    }
  }
}

void SupernodalLdlt::solve(double* X) const { solve_interleaved<1>(X); }

void SupernodalLdlt::solve3(double* X) const { solve_interleaved<3>(X); }

void SupernodalLdlt::solve2(double* X) const { solve_interleaved<2>(X); }

}  // namespace tv::mech
