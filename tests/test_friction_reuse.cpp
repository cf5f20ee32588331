// The direct friction solver across topology changes (src/mechanics/friction.h): an unchanged
// pattern is re-factorised numerically only, a division keeps the fill-reducing ordering (only
// the symbolic pass is redone), and the velocities equal those of a fresh factorisation and of
// the independent vertex-level LDL^T to the round-off standard the solvers are held to
// elsewhere (tests/test_mechanics.cpp: 1e-10 relative between two exact solves).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <limits>
#include <random>
#include <stdexcept>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/mechanics/friction.h"
#include "src/mechanics/mechanics.h"

namespace {

using namespace tv;
using namespace tv::mech;

Eigen::Matrix3Xd forces(const Tissue& t, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3Xd F(3, t.X.cols());
  for (Eigen::Index i = 0; i < F.size(); ++i) F.data()[i] = u(rng);
  return F;
}

// V from a kept-order solver equals a fresh one's and the vertex-level solve's; M V = P F.
void expect_same_velocities(const Tissue& t, DirectFrictionSolver& kept, unsigned seed) {
  FrictionOperator op;
  op.build(t.topo, 0.25);
  DirectFrictionSolver fresh;  // no ids: a fresh ordering (nested dissection)
  fresh.topology_changed(op);
  VertexLdltFrictionSolver vs;
  vs.topology_changed(op);
  const Eigen::Matrix3Xd F = forces(t, seed);
  Eigen::Matrix3Xd Vk, Vf, Vv, MV;
  kept.solve(op, F, Vk);
  fresh.solve(op, F, Vf);
  vs.solve(op, F, Vv);
  EXPECT_LT((Vk - Vf).norm(), 1e-10 * Vf.norm());
  EXPECT_LT((Vk - Vv).norm(), 1e-10 * Vv.norm());
  Eigen::Matrix3Xd Fp = F;
  op.project_force(Fp);
  op.apply(Vk, MV);
  EXPECT_LT((MV - Fp).norm(), 1e-10 * Fp.norm());
}

TEST(FrictionReuse, KeptOrderingAcrossDivisionsMatchesFreshFactorisation) {
  Tissue t = Tissue::from_polys(build_vesicle(200, 2));
  FrictionOperator op;
  op.build(t.topo, 0.25);
  DirectFrictionSolver kept;
  kept.set_cell_ids(t.state.id, t.state.parent);
  kept.topology_changed(op);
  EXPECT_EQ(kept.counts().orderings, 1);
  // the same topology again: numeric factorisation only
  kept.set_cell_ids(t.state.id, t.state.parent);
  kept.topology_changed(op);
  EXPECT_EQ(kept.counts().numeric_only, 1);
  EXPECT_EQ(kept.counts().orderings, 1);
  expect_same_velocities(t, kept, 1);
  // divisions change the pattern: the ordering is kept, the symbolic pass redone
  topo::OpStats ops;
  int divided = 0;
  for (int cell : {3, 50, 120, 180})
    if (topo::divide_cell(t, cell, 0.0, {}, ops)) ++divided;
  ASSERT_GT(divided, 0);
  op.build(t.topo, 0.25);
  kept.set_cell_ids(t.state.id, t.state.parent);
  kept.topology_changed(op);
  EXPECT_EQ(kept.counts().orderings, 1);
  EXPECT_EQ(kept.counts().symbolic, 1);
  expect_same_velocities(t, kept, 2);
}

// The fill guard: with refresh_fill below 1 every kept ordering counts as too much fill, so the
// change after it takes a fresh AMD ordering again.
TEST(FrictionReuse, FillGuardTakesAFreshOrdering) {
  Tissue t = Tissue::from_polys(build_vesicle(200, 2));
  FrictionOperator op;
  DirectFrictionSolver kept;
  kept.refresh_fill = 0.5;
  topo::OpStats ops;
  for (int round = 0; round < 3; ++round) {
    if (round > 0) {
      ASSERT_TRUE(topo::divide_cell(t, 10 + 40 * round, 0.0, {}, ops));
    }
    op.build(t.topo, 0.25);
    kept.set_cell_ids(t.state.id, t.state.parent);
    kept.topology_changed(op);
  }
  // round 0: fresh; round 1: kept (fill above 0.5 x fresh, guard trips); round 2: fresh
  EXPECT_EQ(kept.counts().orderings, 2);
  EXPECT_EQ(kept.counts().symbolic, 1);
  expect_same_velocities(t, kept, 3);
}

}  // namespace

namespace {

// The kept ordering travels in checkpoints (Mechanics::save_state): restoring it re-factorises in
// exactly that order (same velocities bit for bit); malformed or foreign text is refused.
TEST(FrictionReuse, SavedOrderingRestoresTheSameFactorisation) {
  using namespace tv;
  using namespace tv::mech;
  Tissue t = Tissue::from_polys(build_vesicle(200, 2));
  FrictionOperator op;
  op.build(t.topo, 0.25);
  DirectFrictionSolver a;
  a.set_cell_ids(t.state.id, t.state.parent);
  a.topology_changed(op);
  topo::OpStats ops;
  ASSERT_TRUE(topo::divide_cell(t, 7, 0.0, {}, ops));
  op.build(t.topo, 0.25);
  a.set_cell_ids(t.state.id, t.state.parent);
  a.topology_changed(op);  // kept order, not what a fresh solver would take
  DirectFrictionSolver b;
  b.set_cell_ids(t.state.id, t.state.parent);
  b.topology_changed(op);  // fresh AMD
  b.restore_ordering(a.ordering_state(), op);
  Eigen::Matrix3Xd F = Eigen::Matrix3Xd::Random(3, t.X.cols()), Va, Vb;
  a.solve(op, F, Va);
  b.solve(op, F, Vb);
  EXPECT_TRUE(Va == Vb);
  EXPECT_EQ(a.ordering_state(), b.ordering_state());
  EXPECT_THROW(b.restore_ordering("garbage", op), InvalidInput);
  EXPECT_THROW(b.restore_ordering("0x1p+0 0 1 2 3", op), InvalidInput);  // not the tissue's cells
}

}  // namespace

namespace {

using namespace tv;
using namespace tv::mech;

// The pinned cell matrix S of friction.h, dense (S_jj = n_j - sum_{i in j} 1/N_i,
// S_jk = -sum_{i in j and k} 1/N_i; the first cell of each tissue pinned: its row and column
// replaced by 1 on the diagonal), for its condition number.
Eigen::MatrixXd dense_cell_matrix(const FrictionOperator& op) {
  const int nc = op.num_cells();
  const auto& ptr = op.cellv_ptr();
  const auto& idx = op.cellv_idx();
  const auto& N = op.vertex_cell_count();
  std::vector<std::vector<int>> cells_at(op.num_vertices());
  for (int j = 0; j < nc; ++j)
    for (int p = ptr[j]; p < ptr[j + 1]; ++p) cells_at[idx[p]].push_back(j);
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(nc, nc);
  for (int j = 0; j < nc; ++j) S(j, j) = ptr[j + 1] - ptr[j];
  for (int i = 0; i < op.num_vertices(); ++i)
    for (int j : cells_at[i])
      for (int k : cells_at[i]) S(j, k) -= 1.0 / N[i];
  std::vector<char> seen(op.num_components(), 0);
  for (int j = 0; j < nc; ++j) {
    const int comp = op.component()[idx[ptr[j]]];
    if (seen[comp]) continue;
    seen[comp] = 1;
    S.row(j).setZero();
    S.col(j).setZero();
    S(j, j) = 1;
  }
  return S;
}

// Two backward-stable Cholesky solves of S u = b (Higham, Thm 10.4: |dS| <= gamma_{3n+1}|L||L^T|,
// and |L||L^T| is ~ |S| for this diagonally dominant S) differ by at most ~ 2 (3n+1) eps kappa(S)
// relative; the velocities are D^-1 (F/eta + B u), no worse conditioned.
double cell_solve_tolerance(const FrictionOperator& op) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(dense_cell_matrix(op), Eigen::EigenvaluesOnly);
  const double kappa = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
  return 2.0 * (3.0 * op.num_cells() + 1) * std::numeric_limits<double>::epsilon() * kappa;
}

// The topology operations of a growth run on a builder tissue, one at a time: divisions, I->H
// on lateral edges, H->I on the triangles they made.
bool next_operation(Tissue& t, int step) {
  topo::OpStats ops;
  topo::ReconnectionParams rp;
  if (step % 3 != 2) {
    for (int k = 0; k < t.num_cells(); ++k)
      if (topo::divide_cell(t, (17 + 31 * step + k) % t.num_cells(), 0.0, {}, ops)) return true;
    return false;
  }
  for (int e = (53 * step) % t.topo.num_edges(), n = 0; n < t.topo.num_edges();
       ++n, e = (e + 1) % t.topo.num_edges())
    if (topo::edge_to_triangle(t, t.topo.edge_a[e], t.topo.edge_b[e], rp, ops)) break;
  if (ops.ih == 0) return false;
  if (step % 2 == 1)  // and back: H->I on a triangle
    for (int f : t.topo.interior_faces)
      if (t.topo.face_size(f) == 3 && topo::triangle_to_edge(t, f, rp, ops)) break;
  return true;
}

// A sequence of real topology operations, the ordering kept by cell id: the partial
// refactorisation gives bit for bit the factor (velocities) of a full one in the same order, a
// solver restoring the saved ordering (a restart) and a second thread give the same velocities
// bit for bit, and they agree with a fresh factorisation (a fresh AMD order) to the derived
// tolerance and with the vertex-level LDL^T; M V = P F to round-off.
TEST(FrictionReuse, PartialRefactorisationAcrossDivisionsAndReconnections) {
#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
  const int cells = 60, steps = 4;
#else
  const int cells = 200, steps = 7;
#endif
  Tissue t = Tissue::from_polys(build_vesicle(cells, 2));
  FrictionOperator op;
  op.build(t.topo, 0.25);
  DirectFrictionSolver kept, kept2, full;
  kept2.set_threads(2);
  full.partial_refactorisation = false;
  for (DirectFrictionSolver* s : {&kept, &kept2, &full}) {
    s->set_cell_ids(t.state.id, t.state.parent);
    s->topology_changed(op);
  }
  int done = 0;
  for (int step = 0; step < steps; ++step) {
    if (!next_operation(t, step)) continue;
    ++done;
    op.build(t.topo, 0.25);
    for (DirectFrictionSolver* s : {&kept, &kept2, &full}) {
      s->set_cell_ids(t.state.id, t.state.parent);
      s->topology_changed(op);
    }
    const Eigen::Matrix3Xd F = forces(t, 10 + step);
    Eigen::Matrix3Xd Vk, Vk2, Vfull, Vf, Vv, Vr, MV;
    kept.solve(op, F, Vk);
    kept2.solve(op, F, Vk2);
    full.solve(op, F, Vfull);
    EXPECT_TRUE(Vk == Vk2) << "step " << step;
    EXPECT_TRUE(Vk == Vfull) << "step " << step;
    EXPECT_EQ(kept.factor_nonzeros(), full.factor_nonzeros());
    DirectFrictionSolver fresh;  // no ids: a fresh ordering (nested dissection)
    fresh.topology_changed(op);
    fresh.solve(op, F, Vf);
    const double tol = cell_solve_tolerance(op);
    EXPECT_LT((Vk - Vf).norm(), tol * Vf.norm()) << "step " << step << ", tolerance " << tol;
    VertexLdltFrictionSolver vs;
    vs.topology_changed(op);
    vs.solve(op, F, Vv);
    EXPECT_LT((Vk - Vv).norm(), 1e-10 * Vv.norm()) << "step " << step;  // the standard of test_mechanics.cpp
    Eigen::Matrix3Xd Fp = F;
    op.project_force(Fp);
    op.apply(Vk, MV);
    EXPECT_LT((MV - Fp).norm(), tol * Fp.norm()) << "step " << step;
    DirectFrictionSolver restarted;
    restarted.set_cell_ids(t.state.id, t.state.parent);
    restarted.restore_ordering(kept.ordering_state(), op);
    restarted.solve(op, F, Vr);
    EXPECT_TRUE(Vk == Vr) << "step " << step;
  }
  EXPECT_GE(done, steps - 2);
  EXPECT_EQ(kept.counts().orderings, 1);  // the kept order throughout (fill guard not tripped)
  EXPECT_EQ(kept.counts().partial, done);
  EXPECT_EQ(full.counts().partial, 0);
  EXPECT_LT(kept.counts().rows_recomputed, kept.counts().rows_total);  // only part of each factor
}

}  // namespace

// The two fresh orderings factorise the same S: the same velocities to round-off (against the
// vertex-level solve as well), and nested dissection with less fill than AMD on a vesicle large
// enough for separators to pay (2000 cells: METIS's factor is ~10 % smaller here, ~20 % at
// 8000; docs/performance.md). The same matrix gives the same order (METIS's fixed seed): two
// solvers give bit-identical velocities.
TEST(FrictionReuse, NestedDissectionAndAmdSolveTheSameSystemWithLessFill) {
  Tissue t = Tissue::from_polys(build_vesicle(2000, 2));
  FrictionOperator op;
  op.build(t.topo, 0.25);
  DirectFrictionSolver nd, nd2, amd;
  amd.set_ordering(DirectFrictionSolver::Ordering::Amd);
  for (auto* s : {&nd, &nd2, &amd}) {
    s->set_cell_ids(t.state.id, t.state.parent);
    s->topology_changed(op);
  }
  EXPECT_LT(nd.factor_nonzeros(), amd.factor_nonzeros());
  const Eigen::Matrix3Xd F = forces(t, 7);
  Eigen::Matrix3Xd Vn, Vn2, Va;
  nd.solve(op, F, Vn);
  nd2.solve(op, F, Vn2);
  amd.solve(op, F, Va);
  EXPECT_TRUE(Vn == Vn2);
  EXPECT_LT((Vn - Va).norm(), 1e-10 * Va.norm());
  expect_same_velocities(t, nd, 8);
  expect_same_velocities(t, amd, 9);
  std::printf("[ordering] 2000 cells: factor nonzeros nd %ld, amd %ld\n", nd.factor_nonzeros(),
              amd.factor_nonzeros());
}

namespace {

// A cell-vertex incidence made by hand (all FrictionOperator reads): an nx x ny grid of square
// cells with their four corners; with `mother` >= 0 that cell is split into a left half (its
// left corners and two new vertices on its top and bottom edges) and a new right half (the new
// vertices and its right corners), appended as the last cell. The right neighbour keeps its
// vertex list and every N_i, yet its coupling to the mother changes and it gains one to the
// daughter: the assembly must recompute its column although nothing of its own changed.
Compiled grid_incidence(int nx, int ny, int mother) {
  Compiled c;
  const int nv0 = (nx + 1) * (ny + 1);
  c.num_vertices = nv0 + (mother >= 0 ? 2 : 0);
  c.num_cells = nx * ny + (mother >= 0 ? 1 : 0);
  c.cellv_ptr.assign(1, 0);
  auto corner = [&](int x, int y) { return y * (nx + 1) + x; };
  auto add = [&](std::initializer_list<int> vs) {
    c.cellv_idx.insert(c.cellv_idx.end(), vs);
    c.cellv_ptr.push_back(static_cast<int>(c.cellv_idx.size()));
  };
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      if (y * nx + x == mother)
        add({corner(x, y), nv0, nv0 + 1, corner(x, y + 1)});  // bottom-left, bottom-mid, top-mid, top-left
      else
        add({corner(x, y), corner(x + 1, y), corner(x + 1, y + 1), corner(x, y + 1)});
    }
  if (mother >= 0) {
    const int x = mother % nx, y = mother / nx;
    add({nv0, corner(x + 1, y), corner(x + 1, y + 1), nv0 + 1});
  }
  c.vertex_cell_count.assign(c.num_vertices, 0);
  for (int v : c.cellv_idx) ++c.vertex_cell_count[v];
  return c;
}

}  // namespace

TEST(FrictionReuse, KeptAssemblyRecomputesTheColumnsOfCellsBesideAChange) {
  const int nx = 14, ny = 11;
  const Compiled c0 = grid_incidence(nx, ny, -1);
  std::vector<std::int64_t> id0(nx * ny), parent0(nx * ny, -1);
  for (int j = 0; j < nx * ny; ++j) id0[j] = j;
  int cases = 0;
  for (int mother : {3, 30, 47, 75, 101, 120, 144}) {
    if (mother % nx == nx - 1) continue;  // needs a right neighbour
    const Compiled c1 = grid_incidence(nx, ny, mother);
    std::vector<std::int64_t> id1 = id0, parent1 = parent0;
    id1.push_back(nx * ny);
    parent1.push_back(mother);
    FrictionOperator op0, op1;
    op0.build(c0, 0.25);
    op1.build(c1, 0.25);
    DirectFrictionSolver kept, full;
    full.partial_refactorisation = false;
    for (DirectFrictionSolver* s : {&kept, &full}) {
      s->set_cell_ids(id0, parent0);
      s->topology_changed(op0);
      s->set_cell_ids(id1, parent1);
      s->topology_changed(op1);
    }
    ASSERT_EQ(kept.counts().partial, 1);
    DirectFrictionSolver fresh;
    fresh.topology_changed(op1);
    std::mt19937_64 rng(mother);
    std::uniform_real_distribution<double> u(-1, 1);
    Eigen::Matrix3Xd F(3, c1.num_vertices), Vk, Vfull, Vf;
    for (Eigen::Index i = 0; i < F.size(); ++i) F.data()[i] = u(rng);
    kept.solve(op1, F, Vk);
    full.solve(op1, F, Vfull);
    fresh.solve(op1, F, Vf);
    EXPECT_TRUE(Vk == Vfull) << "mother " << mother;
    EXPECT_LT((Vk - Vf).norm(), cell_solve_tolerance(op1) * Vf.norm()) << "mother " << mother;
    ++cases;
  }
  EXPECT_GE(cases, 5);
}
