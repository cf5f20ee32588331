// The supernodal multifrontal LDL^T (src/mechanics/supernodal_ldlt.h) on its own: its solves
// agree with Eigen's SimplicialLDLT to round-off (1e-12 relative on these well-conditioned
// matrices: condition numbers below 1e3, so two backward-stable solves differ by ~1e3 eps), its
// factor has Eigen's fill exactly (the same pattern: fundamental supernodes, no amalgamation), and
// a partial re-factorisation after a change in a few columns, with and without inserted rows, is
// bit for bit the full factorisation of the new matrix in the same order.
#include <gtest/gtest.h>

#include <Eigen/SparseCholesky>
#include <cstring>
#include <random>
#include <string>

#include "src/mechanics/supernodal_ldlt.h"

namespace {

using tv::mech::SupernodalLdlt;
using Sparse = Eigen::SparseMatrix<double>;

// A symmetric, diagonally dominant matrix on an nx x ny grid with 8-neighbour couplings (a cell
// matrix's shape: positive off-diagonal weights w, diagonal sum(w) + shift), each node's row
// given by `weight(i, j)`; returned as its upper triangle in the order `pos` (node -> position).
template <class Weight>
Sparse grid_matrix(int nx, int ny, const std::vector<int>& pos, Weight&& weight) {
  const int n = nx * ny;
  std::vector<Eigen::Triplet<double>> trip;
  std::vector<double> diag(n, 0.5);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const int a = y * nx + x;
      for (int dy = 0; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dy == 0 && dx <= 0) continue;
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || xx >= nx || yy >= ny) continue;
          const int b = yy * nx + xx;
          const double w = weight(a, b);
          if (w == 0) continue;
          diag[a] += w;
          diag[b] += w;
          const int pa = pos[a], pb = pos[b];
          trip.emplace_back(std::min(pa, pb), std::max(pa, pb), -w);
        }
    }
  for (int a = 0; a < n; ++a) trip.emplace_back(pos[a], pos[a], diag[a]);
  Sparse S(n, n);
  S.setFromTriplets(trip.begin(), trip.end());
  S.makeCompressed();
  return S;
}

std::vector<int> shuffled(int n, unsigned seed) {
  std::vector<int> p(n);
  for (int i = 0; i < n; ++i) p[i] = i;
  std::mt19937 rng(seed);
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}

// A nested-dissection-like order of the grid (recursive bisection, separators last), so that
// the factor has the large fronts at the top that the friction matrix has.
void dissect(int x0, int x1, int y0, int y1, int nx, std::vector<int>& order) {
  const int w = x1 - x0, h = y1 - y0;
  if (w * h <= 6) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) order.push_back(y * nx + x);
    return;
  }
  if (w >= h) {
    const int xm = x0 + w / 2;
    dissect(x0, xm, y0, y1, nx, order);
    dissect(xm + 1, x1, y0, y1, nx, order);
    for (int y = y0; y < y1; ++y) order.push_back(y * nx + xm);
  } else {
    const int ym = y0 + h / 2;
    dissect(x0, x1, y0, ym, nx, order);
    dissect(x0, x1, ym + 1, y1, nx, order);
    for (int x = x0; x < x1; ++x) order.push_back(ym * nx + x);
  }
}

std::vector<int> nd_pos(int nx, int ny) {
  std::vector<int> order;
  dissect(0, nx, 0, ny, nx, order);
  std::vector<int> pos(order.size());
  for (int r = 0; r < static_cast<int>(order.size()); ++r) pos[order[r]] = r;
  return pos;
}

double weight_of(int a, int b, unsigned salt) {
  std::seed_seq s{a, b, static_cast<int>(salt)};
  std::mt19937 rng(s);
  return std::uniform_real_distribution<double>(0.1, 1.0)(rng);
}

Eigen::MatrixXd rhs(int n, int k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd b(n, k);
  for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = u(rng);
  return b;
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

void expect_solves_like_eigen(const Sparse& S, const SupernodalLdlt& f) {
  Eigen::SimplicialLDLT<Sparse, Eigen::Upper, Eigen::NaturalOrdering<int>> ref(S);
  ASSERT_EQ(ref.info(), Eigen::Success);
  EXPECT_EQ(f.nonzeros(), ref.matrixL().nestedExpression().nonZeros());
  const Eigen::MatrixXd b = rhs(static_cast<int>(S.rows()), 3, 7);
  Eigen::MatrixXd x = b;
  f.solve(x);
  const Eigen::MatrixXd xr = ref.solve(b);
  EXPECT_LT((x - xr).norm(), 1e-12 * xr.norm());
  const Sparse Sfull = S.selfadjointView<Eigen::Upper>();
  EXPECT_LT((Sfull * x - b).norm(), 1e-12 * b.norm());
}

// The partial refactorisation of S1 from a factor of S0 (positions mapped) against a full
// factorisation of S1: it recomputes some columns but fewer than half, its fill and its solves'
// bits are the full one's, and it solves like Eigen.
void expect_partial_is_full(const Sparse& S0, const Sparse& S1, bool new_pattern, const std::vector<int>& old_of_new,
                            const std::vector<int>& new_of_old, const std::string& what) {
  const int n1 = static_cast<int>(S1.rows());
  SupernodalLdlt part;
  ASSERT_TRUE(part.factorize(S0));
  const long cols = part.refactorize(S1, new_pattern, old_of_new, new_of_old);
  ASSERT_GE(cols, 1) << what;
  EXPECT_LT(cols, n1 / 2) << what;  // a local change redoes its paths only
  ASSERT_TRUE(part.ok());
  SupernodalLdlt full;
  ASSERT_TRUE(full.factorize(S1));
  EXPECT_EQ(part.nonzeros(), full.nonzeros()) << what;
  const Eigen::MatrixXd b = rhs(n1, 3, 9);
  Eigen::MatrixXd xp = b, xf = b;
  part.solve(xp);
  full.solve(xf);
  EXPECT_TRUE(same_bits(xp, xf)) << what;
  expect_solves_like_eigen(S1, part);
}

TEST(SupernodalLdlt, SolvesLikeEigenInAnyOrder) {
  const int nx = 23, ny = 17;
  for (int variant = 0; variant < 3; ++variant) {
    const std::vector<int> pos = variant == 0   ? nd_pos(nx, ny)
                                 : variant == 1 ? shuffled(nx * ny, 3)
                                                : [&] {
                                                    std::vector<int> p(nx * ny);
                                                    for (int i = 0; i < nx * ny; ++i) p[i] = i;
                                                    return p;
                                                  }();
    const Sparse S = grid_matrix(nx, ny, pos, [](int a, int b) { return weight_of(a, b, 1); });
    SupernodalLdlt f;
    f.analyse(S);
    ASSERT_TRUE(f.factorize(S));
    EXPECT_LT(f.supernodes(), nx * ny);  // some columns did merge
    expect_solves_like_eigen(S, f);
  }
}

TEST(SupernodalLdlt, SolveOfSeveralColumnsIsEachColumnsOwn) {
  const int nx = 20, ny = 20;
  const Sparse S = grid_matrix(nx, ny, nd_pos(nx, ny), [](int a, int b) { return weight_of(a, b, 2); });
  SupernodalLdlt f;
  ASSERT_TRUE(f.factorize(S));
  Eigen::MatrixXd b = rhs(nx * ny, 3, 11), x = b;
  f.solve(x);
  std::vector<double> inter(3 * nx * ny);
  for (int i = 0; i < nx * ny; ++i)
    for (int c = 0; c < 3; ++c) inter[3 * i + c] = b(i, c);
  f.solve3(inter.data());
  std::vector<double> two(2 * nx * ny);
  for (int i = 0; i < nx * ny; ++i)
    for (int c = 0; c < 2; ++c) two[2 * i + c] = b(i, c);
  f.solve2(two.data());
  for (int c = 0; c < 2; ++c) {
    Eigen::MatrixXd one = b.col(c), got(nx * ny, 1);
    f.solve(one);
    for (int i = 0; i < nx * ny; ++i) got(i, 0) = two[2 * i + c];
    EXPECT_TRUE(same_bits(one, got)) << "column " << c << " of solve2";
  }
  for (int c = 0; c < 3; ++c) {
    Eigen::MatrixXd one = b.col(c);
    f.solve(one);
    EXPECT_TRUE(same_bits(one, x.col(c))) << "column " << c;
    Eigen::MatrixXd three(nx * ny, 1);
    for (int i = 0; i < nx * ny; ++i) three(i, 0) = inter[3 * i + c];
    EXPECT_TRUE(same_bits(one, three)) << "column " << c << " of solve3";
  }
}

// New values in a few columns (same pattern): the partial re-factorisation keeps most fronts and
// gives the full factorisation's bits.
TEST(SupernodalLdlt, PartialRefactorisationOfChangedValuesIsTheFullOnes) {
  const int nx = 30, ny = 25, n = nx * ny;
  const std::vector<int> pos = nd_pos(nx, ny);
  const Sparse S0 = grid_matrix(nx, ny, pos, [](int a, int b) { return weight_of(a, b, 3); });
  std::vector<int> id(n);
  for (int i = 0; i < n; ++i) id[i] = i;
  for (int node : {5, 377, 640}) {
    const Sparse S1 = grid_matrix(nx, ny, pos, [&](int a, int b) {
      return weight_of(a, b, (a == node || b == node) ? 99 : 3);
    });
    expect_partial_is_full(S0, S1, false, id, id, "node " + std::to_string(node));
  }
}

// Rows inserted (a division's new cell beside its mother) and couplings added and removed: a new
// pattern, the kept positions mapped; the partial factor is bit for bit the full one.
TEST(SupernodalLdlt, PartialRefactorisationWithInsertedRowsIsTheFullOnes) {
  const int nx = 30, ny = 25, n0 = nx * ny;
  const std::vector<int> pos0 = nd_pos(nx, ny);
  const Sparse S0 = grid_matrix(nx, ny, pos0, [](int a, int b) { return weight_of(a, b, 4); });
  // The new matrix: the old one with node `mother`'s couplings changed, plus a new node coupled
  // to the mother and her neighbours, at the position after the mother's; later positions shift.
  for (int mother : {40, 401, 733}) {
    const int p_m = pos0[mother];
    const int n1 = n0 + 1;
    std::vector<int> new_of_old(n0), old_of_new(n1, -1);
    for (int q = 0; q < n0; ++q) new_of_old[q] = q <= p_m ? q : q + 1;
    for (int q = 0; q < n0; ++q) old_of_new[new_of_old[q]] = q;
    const int p_new = p_m + 1;
    // S0's entries as they are (the same bits), except the changed couplings and the diagonals
    // of their nodes (old diagonal + the change: only those differ)
    std::vector<Eigen::Triplet<double>> trip;
    std::vector<double> diag(n1, 0.0), delta(n1, 0.0);
    const int mx = mother % nx, my = mother / nx;
    auto near_mother = [&](int a) { return std::abs(a % nx - mx) <= 1 && std::abs(a / nx - my) <= 1; };
    for (int k = 0; k < S0.outerSize(); ++k)
      for (Sparse::InnerIterator it(S0, k); it; ++it) {
        const int a = static_cast<int>(it.row()), b = static_cast<int>(it.col());
        if (a == b) {
          diag[new_of_old[a]] = it.value();
          continue;
        }
        double v = it.value();
        if (a == p_m || b == p_m) {  // the mother's couplings halve
          v *= 0.5;
          delta[new_of_old[a]] += v;
          delta[new_of_old[b]] += v;
        }
        trip.emplace_back(new_of_old[a], new_of_old[b], v);
      }
    diag[p_new] = 0.5;
    for (int a = 0; a < n0; ++a)
      if (near_mother(a)) {
        const int q = new_of_old[pos0[a]];
        const double w = a == mother ? 0.7 : 0.3;
        delta[q] += w;
        diag[p_new] += w;
        trip.emplace_back(std::min(q, p_new), std::max(q, p_new), -w);
      }
    for (int q = 0; q < n1; ++q)
      if (delta[q] != 0) diag[q] += delta[q];
    for (int q = 0; q < n1; ++q) trip.emplace_back(q, q, diag[q]);
    Sparse S1(n1, n1);
    S1.setFromTriplets(trip.begin(), trip.end());
    S1.makeCompressed();
    expect_partial_is_full(S0, S1, true, old_of_new, new_of_old, "mother " + std::to_string(mother));
  }
}

TEST(SupernodalLdlt, ZeroPivotIsReported) {
  Sparse S(3, 3);
  S.insert(0, 0) = 1;
  S.insert(0, 1) = 1;
  S.insert(1, 1) = 1;  // [[1,1],[1,1]]: the second pivot is 0
  S.insert(2, 2) = 2;
  S.makeCompressed();
  SupernodalLdlt f;
  EXPECT_FALSE(f.factorize(S));
  EXPECT_FALSE(f.ok());
  std::vector<int> id{0, 1, 2};
  EXPECT_EQ(f.refactorize(S, false, id, id), -1);  // no valid factor to start from
}

}  // namespace
