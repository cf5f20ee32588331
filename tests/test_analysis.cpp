// Spot counting and the surface mean curvature, against hand-countable and analytic cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "geometry/builders.h"
#include "geometry/tissue.h"
#include "src/analysis/analysis.h"

using namespace tv;

TEST(Analysis, SpotsAreConnectedComponents) {
  Tissue t = Tissue::from_polys(build_block(4, 4, 1));  // cell index = j * 4 + i
  std::vector<double> a(16, 0.0);
  // spot 1: an L of three cells; spot 2: a single cell; diagonal contact does not connect
  a[0] = a[1] = a[4] = 1.0;
  a[10] = 1.0;
  a[15] = 0.5;  // exactly the threshold: not above it
  const auto s = analysis::find_spots(t.topo, a, 0.5);
  EXPECT_EQ(s.count, 2);
  ASSERT_EQ(s.sizes.size(), 2u);
  EXPECT_EQ(s.sizes[0], 3);
  EXPECT_EQ(s.sizes[1], 1);
  EXPECT_EQ(s.label[0], s.label[4]);
  EXPECT_NE(s.label[0], s.label[10]);
  EXPECT_EQ(s.label[15], -1);
}

// Interior cells have no face on the tissue surface: of a 3 x 3 x 3 block only the centre one.
// A builder sheet's rim cells carry a lateral surface face; its apical and basal faces do not count.
TEST(Analysis, SpotPlacementInteriorAndRim) {
  const Tissue block = Tissue::from_polys(build_block(3, 3, 3));
  std::vector<double> a(27, 0.0);
  a[13] = a[0] = 1.0;  // the centre (index (1 * 3 + 1) * 3 + 1) and a corner
  const auto p = analysis::spot_placement(block.topo, a, 0.5);
  EXPECT_EQ(p.active, 2);
  EXPECT_EQ(p.interior, 1);
  EXPECT_EQ(p.cells, 27);
  EXPECT_EQ(p.cells_interior, 1);
  EXPECT_EQ(p.rim, 1);  // a 3-deep block labels every face lateral: the corner is "rim", the centre not
  Tissue unlabelled = block;
  std::fill(unlabelled.topo.face_kind.begin(), unlabelled.topo.face_kind.end(), FaceKind::Unknown);
  EXPECT_EQ(analysis::spot_placement(unlabelled.topo, a, 0.5).rim, -1);  // no labels: rim not known
  const Tissue sheet = Tissue::from_polys(build_sheet(60, 1));
  const auto q = analysis::spot_placement(sheet.topo, std::vector<double>(sheet.num_cells(), 1.0), 0.5);
  EXPECT_EQ(q.active, sheet.num_cells());
  EXPECT_EQ(q.interior, 0);  // a monolayer: every cell is on the surface
  EXPECT_GT(q.rim, 0);
  EXPECT_LT(q.rim, q.active);  // the sheet has cells off its rim
  EXPECT_EQ(q.rim, q.cells_rim);
}

TEST(Analysis, FlatSheetHasZeroCurvature) {
  Tissue t = Tissue::from_polys(build_block(4, 3, 1));
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  const auto H = analysis::mean_curvature(t.topo, t.X, g);
  for (double h : H) EXPECT_NEAR(h, 0.0, 1e-12);
}

TEST(Analysis, CurvedSheetSignAndMagnitude) {
  // Bend a flat one-layer block onto a cylinder of radius R about the y axis (bulging up, +z):
  // the apical (top) surface has mean curvature H = 1/(2 R_top) for a cylinder, positive (convex).
  const double R = 6.0;
  PolyTissue p = build_block(8, 8, 1);
  for (auto& q : p.points) {
    const double r = R + q.z(), th = (q.x() - 4.0) / R;
    q = Vec3(r * std::sin(th), q.y(), r * std::cos(th) - R);
  }
  Tissue t = Tissue::from_polys(p);
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  const auto H = analysis::mean_curvature(t.topo, t.X, g);
  // interior cells (away from the rim, where the cotangent ring is incomplete). The nodes are
  // the top faces' centres, at radius (R+1) cos(theta/2) with theta = 1/R the angle per cell
  // (the centre of a flat quad lies on its chord): H = 1/(2 r_c).
  const double expect = 1.0 / (2 * (R + 1.0) * std::cos(0.5 / R));
  for (int j = 0; j < t.num_cells(); ++j) {
    const int i = j % 8, k = j / 8;
    if (i < 2 || i > 5 || k < 2 || k > 5) continue;
    // discretisation error of the cotangent Laplacian, O((h/R)^2) ~ 3 % for h = 1, R = 6
    EXPECT_NEAR(H[j], expect, 0.05 * expect) << "cell " << j;
    EXPECT_GT(H[j], 0) << "a bulge must read positive";
  }
}

TEST(Analysis, VesicleCurvatureIsOneOverRadius) {
  Tissue t = Tissue::from_polys(build_vesicle(200, 3));
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  const auto H = analysis::mean_curvature(t.topo, t.X, g);
  // radius of the sampled surface: mean distance of the apical face centres from the centre
  Vec3 ctr = g.cell_centroid.rowwise().mean();
  double r = 0;
  int n = 0;
  for (int f = 0; f < t.topo.num_faces; ++f)
    if (t.topo.face_kind[f] == FaceKind::Apical) {
      r += (g.face_centre.col(f) - ctr).norm();
      ++n;
    }
  r /= n;
  double mean = 0;
  for (double h : H) mean += h;
  mean /= H.size();
  // a closed sphere: every cell has a complete ring; the Voronoi irregularity spreads single
  // values (checked loosely), the mean is within the O((h/R)^2) discretisation error
  EXPECT_NEAR(mean, 1.0 / r, 0.03 / r);
  for (double h : H) EXPECT_NEAR(h, 1.0 / r, 0.5 / r);
}

TEST(Analysis, UnlabelledVesicleUsesItsOuterSurface) {
  // an imported vesicle has no apical labels: the outer sphere must still be the one measured
  PolyTissue p = build_vesicle(200, 3);
  Tissue labelled = Tissue::from_polys(p);
  p.kinds.clear();
  Tissue bare = Tissue::from_polys(p);
  Geometry g;
  compute_geometry(bare.topo, bare.X, g);
  const auto Hb = analysis::mean_curvature(bare.topo, bare.X, g);
  const auto Hl = analysis::mean_curvature(labelled.topo, labelled.X, g);
  for (std::size_t j = 0; j < Hb.size(); ++j) EXPECT_DOUBLE_EQ(Hb[j], Hl[j]);
}
