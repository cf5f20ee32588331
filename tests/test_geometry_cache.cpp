// The tissue's geometry cache (geometry/geometry_cache.h): the same numbers as a direct pass,
// one pass per state however often it is read, a new pass after any change of positions or
// topology, required quantities computed alongside requested ones; and the shared geometry
// helpers that replaced repeated definitions (edge keys, loop volume, apical/basal faces).
#include <gtest/gtest.h>

#include <cstring>

#include "geometry/builders.h"
#include "geometry/edge_key.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/run/state_check.h"

using namespace tv;

namespace {

// Bitwise equality of two matrices (the cache must give exactly the direct pass's numbers).
template <class A, class B>
bool same_bits(const A& a, const B& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

}  // namespace

TEST(GeometryCache, GivesTheDirectPassBitForBitAndPassesOncePerState) {
  Tissue t = Tissue::from_polys(build_vesicle(60, 2));
  Geometry direct;
  compute_geometry(t.topo, t.X, direct);
  const long p0 = t.geometry_cache.passes();
  const Geometry& g = t.geometry();
  EXPECT_EQ(t.geometry_cache.passes(), p0 + 1);
  EXPECT_TRUE(same_bits(g.face_centre, direct.face_centre));
  EXPECT_TRUE(same_bits(g.face_vector, direct.face_vector));
  EXPECT_TRUE(same_bits(g.face_area, direct.face_area));
  EXPECT_TRUE(same_bits(g.face_volume, direct.face_volume));
  EXPECT_TRUE(same_bits(g.cell_volume, direct.cell_volume));
  EXPECT_TRUE(same_bits(g.cell_area, direct.cell_area));
  EXPECT_TRUE(same_bits(g.cell_centroid, direct.cell_centroid));
  // more readers of the same state: no further pass
  t.geometry(kCellGeometry);
  t.geometry();
  EXPECT_EQ(t.geometry_cache.passes(), p0 + 1);
  // one coordinate moved by one ulp: stale
  t.X(0, 3) = std::nextafter(t.X(0, 3), 1e300);
  EXPECT_FALSE(t.geometry_cache.current(t.topo, t.topology_version, t.X));
  compute_geometry(t.topo, t.X, direct);
  EXPECT_TRUE(same_bits(t.geometry().cell_volume, direct.cell_volume));
  EXPECT_EQ(t.geometry_cache.passes(), p0 + 2);
  // a recompile (new topology version): stale even with the same positions
  t.recompile();
  t.geometry();
  EXPECT_EQ(t.geometry_cache.passes(), p0 + 3);
}

TEST(GeometryCache, ComputesWhatIsAskedPlusWhatIsRequired) {
  Tissue t = Tissue::from_polys(build_aggregate(30, 4));
  Geometry direct;
  compute_geometry(t.topo, t.X, direct);
  // volumes only: a later reader of centroids needs a second pass
  t.geometry(kCellGeometry);
  const long p0 = t.geometry_cache.passes();
  EXPECT_FALSE(t.geometry_cache.current(t.topo, t.topology_version, t.X, kCellCentroids));
  EXPECT_TRUE(same_bits(t.geometry(kCellCentroids).cell_centroid, direct.cell_centroid));
  EXPECT_EQ(t.geometry_cache.passes(), p0 + 1);
  // with the centroids required, a volume reader's pass computes them too
  t.geometry_cache.require(kCellCentroids);
  EXPECT_EQ(t.geometry_cache.required(), kAllGeometry);  // centroids need cells and faces
  t.X(1, 0) += 1e-3;
  t.geometry(kCellGeometry);
  EXPECT_TRUE(t.geometry_cache.current(t.topo, t.topology_version, t.X, kAllGeometry));
  t.geometry_cache.unrequire(kCellCentroids);
  EXPECT_EQ(t.geometry_cache.required(), 0u);
  t.geometry_cache.unrequire(kCellCentroids);  // saturating: nothing required stays nothing
  EXPECT_EQ(t.geometry_cache.required(), 0u);
}

TEST(GeometryCache, StateCheckReadsTheSharedPass) {
  Tissue t = Tissue::from_polys(build_aggregate(30, 5));
  run::StateCheck sc(std::nullopt);
  sc.initial(t, 0.0);
  EXPECT_EQ(t.geometry_cache.required(), 0u);  // the check holds nothing on the tissue
  // the modules' pass after the step (all quantities, as run::StepContext asks) serves the
  // check: one pass in all
  t.X(2, 5) += 1e-4;
  const long p0 = t.geometry_cache.passes();
  t.geometry();
  topo::OpStats ops;
  EXPECT_FALSE(sc.after_step(t, 1.0, true, ops));
  EXPECT_EQ(t.geometry_cache.passes(), p0 + 1);
}

// After a topology change the state check between outputs computes only the cells it checks
// (compute_geometry_of_cells, issue 14), no pass over the tissue; their values are the full
// pass's bit for bit.
TEST(GeometryCache, StateCheckAfterATopologyChangeComputesOnlyTheCheckedCells) {
  Tissue t = Tissue::from_polys(build_vesicle(60, 3));
  run::StateCheck sc(std::nullopt);
  sc.initial(t, 0.0);
  topo::DivisionParams dp;
  topo::OpStats ops;
  ASSERT_TRUE(topo::divide_cell(t, 17, 0.0, dp, ops));
  const std::vector<int> cells = sc.cells_to_check(t);
  ASSERT_FALSE(cells.empty());
  const long p0 = t.geometry_cache.passes();
  EXPECT_FALSE(sc.after_step(t, 1.0, false, ops));
  EXPECT_EQ(t.geometry_cache.passes(), p0);  // no whole-tissue pass
  Geometry full, local;
  compute_geometry(t.topo, t.X, full);
  compute_geometry_of_cells(t.topo, t.X, cells, local);
  for (int j : cells) {
    EXPECT_EQ(std::memcmp(&full.cell_volume[j], &local.cell_volume[j], sizeof(double)), 0) << j;
    EXPECT_EQ(std::memcmp(&full.cell_area[j], &local.cell_area[j], sizeof(double)), 0) << j;
    EXPECT_TRUE(same_bits(full.cell_centroid.col(j), local.cell_centroid.col(j))) << j;
    for (int p = t.topo.cell_ptr[j]; p < t.topo.cell_ptr[j + 1]; ++p) {
      const int f = t.topo.cell_face[p];
      EXPECT_TRUE(same_bits(full.face_centre.col(f), local.face_centre.col(f))) << f;
      EXPECT_TRUE(same_bits(full.face_vector.col(f), local.face_vector.col(f))) << f;
      EXPECT_EQ(std::memcmp(&full.face_area[f], &local.face_area[f], sizeof(double)), 0) << f;
      EXPECT_EQ(std::memcmp(&full.face_volume[f], &local.face_volume[f], sizeof(double)), 0) << f;
    }
  }
}

TEST(GeometryHelpers, EdgeKeys) {
  const std::uint64_t k = edge_key(7, 123456789);
  EXPECT_EQ(edge_key_ends(k), std::make_pair(7, 123456789));
  EXPECT_EQ(reversed_edge_key(k), edge_key(123456789, 7));
  EXPECT_EQ(undirected_edge_key(9, 2), undirected_edge_key(2, 9));
  EXPECT_EQ(undirected_edge_key(9, 2), edge_key(2, 9));
  EXPECT_NE(edge_key(2, 9), edge_key(9, 2));
  EXPECT_LT(edge_key(1, 1000000), edge_key(2, 0));  // ordered by first vertex, then second
}

TEST(GeometryHelpers, LoopsVolumeOfACubeAndApicalBasalFaces) {
  // unit cube shifted away from the origin: volume 1, centroid its centre (exact in binary)
  Tissue t = Tissue::from_polys(build_cube(1.0));
  t.X.colwise() += Vec3(10, -3, 0.5);
  std::vector<std::vector<int>> loops;
  const Compiled& c = t.topo;
  for (int p = c.cell_ptr[0]; p < c.cell_ptr[1]; ++p) {
    const int f = c.cell_face[p];
    std::vector<int> l(c.face_vtx.begin() + c.face_ptr[f], c.face_vtx.begin() + c.face_ptr[f + 1]);
    if (c.cell_face_sign[p] < 0) std::reverse(l.begin(), l.end());
    loops.push_back(l);
  }
  double v = 0;
  Vec3 ctr;
  loops_volume(loops, t.X, v, ctr);
  EXPECT_NEAR(v, 1.0, 1e-14);
  EXPECT_NEAR((ctr - t.X.rowwise().mean()).norm(), 0.0, 1e-13);
  EXPECT_NEAR(v, t.geometry().cell_volume[0], 1e-14);
  // a one-cell-thick block: every cell has one apical (top, z = 1) and one basal (bottom) face
  Tissue b = Tissue::from_polys(build_block(2, 2, 1));
  for (int j = 0; j < b.num_cells(); ++j) {
    const auto [ap, ba] = apical_basal_faces(b.topo, j);
    ASSERT_GE(ap, 0);
    ASSERT_GE(ba, 0);
    EXPECT_NEAR(b.geometry().face_centre(2, ap), 1.0, 1e-15);
    EXPECT_NEAR(b.geometry().face_centre(2, ba), 0.0, 1e-15);
  }
  // an aggregate's cells are unlabelled
  Tissue a = Tissue::from_polys(build_aggregate(10, 1));
  EXPECT_EQ(apical_basal_faces(a.topo, 0), std::make_pair(-1, -1));
}
