// The direct friction solver across topology changes (src/mechanics/friction.h): an unchanged
// pattern is re-factorised numerically only, a division keeps the fill-reducing ordering (only
// the symbolic pass is redone), and the velocities equal those of a fresh factorisation and of
// the independent vertex-level LDL^T to the round-off standard the solvers are held to
// elsewhere (tests/test_mechanics.cpp: 1e-10 relative between two exact solves).
#include <gtest/gtest.h>

#include <random>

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
  DirectFrictionSolver fresh;  // no ids: a fresh AMD ordering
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
