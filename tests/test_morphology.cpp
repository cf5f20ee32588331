// Morphology measures on vesicles with known shapes: Gaussian bumps pushed out of a 500-cell
// vesicle give one protrusion each with the bump's height, one tip each; two peaks on a common
// stalk are one branched protrusion, two close peaks without one are two protrusions; a tall narrow bump is a tube (aspect > 1) and a low wide one is not; the plain
// vesicle has no protrusion and an undulation near 0.
#include <gtest/gtest.h>

#include <cmath>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/analysis/analysis.h"
#include "src/analysis/morphology.h"
#include "tests/synthetic_shapes.h"

using namespace tv;

namespace {

using shapes::Bump;
using shapes::bumped_vesicle;

analysis::Morphology measure(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return analysis::morphology(t.topo, g, analysis::mean_curvature(t.topo, t.X, g));
}

std::string describe(const analysis::Morphology& m) {
  std::string s = "base " + std::to_string(m.base_radius) + ":";
  for (const auto& p : m.protrusions)
    s += " [" + std::to_string(p.nodes) + " nodes, length " + std::to_string(p.length) + ", tips " +
         std::to_string(p.tips) + "]";
  return s;
}

}  // namespace

TEST(Morphology, PlainVesicleHasNoProtrusion) {
  const auto m = measure(bumped_vesicle({}));
  EXPECT_EQ(m.protrusions.size(), 0u);
  EXPECT_LT(m.undulation, 0.02);  // a builder vesicle is a sphere up to its cell-scale roughness
  EXPECT_GT(m.base_radius, 3);
  EXPECT_NEAR(m.mean_radius, m.base_radius, 0.1 * m.base_radius);
}

TEST(Morphology, BumpsAreCountedWithTheirHeight) {
  const double H = 3;
  const auto m = measure(bumped_vesicle({{{1, 0, 0}, H, 0.2}, {{-1, 0.2, 0}, H, 0.2}, {{0, 0, 1}, H, 0.2}}));
  ASSERT_EQ(m.protrusions.size(), 3u);
  for (const auto& p : m.protrusions) {
    // the height is sampled at face centres (within ~half a cell of the peak): H to within 15 %,
    // measured from a base radius that the bumps shift by less than a cell.
    EXPECT_NEAR(p.length, H, 0.15 * H + 0.5);
    EXPECT_EQ(p.tips, 1);
  }
  EXPECT_EQ(m.branched, 0);
  // the longest one points along one of the three directions
  const Eigen::Vector3d a = m.protrusions[0].axis;
  EXPECT_GT(std::max({a.dot(Eigen::Vector3d(1, 0, 0)), a.dot(Eigen::Vector3d(-1, 0.2, 0).normalized()), a.z()}), 0.95);
}

TEST(Morphology, TwoPeaksOnOneBaseAreBranched) {
  // a wide stalk of height 3 (s.d. 0.5 rad) with two peaks 1.2 rad apart: tips at ~5.0, the
  // saddle between them at ~3.1, 1.9 below the tips (> tip_prominence) and above half their
  // height (branch_fraction): one protrusion, two tips
  const auto m = measure(bumped_vesicle({{{1, 0, 0}, 3, 0.5}, {{1, 0.6, 0}, 3.5, 0.2}, {{1, -0.6, 0}, 3.5, 0.2}}));
  ASSERT_EQ(m.protrusions.size(), 1u) << describe(m);
  EXPECT_EQ(m.protrusions[0].tips, 2);
  EXPECT_EQ(m.branched, 1);
}

// Two bumps of height 5, 1 rad apart, on no common stalk: they touch above the threshold
// (saddle ~1.35) but far below half their height, so they are two protrusions, not one branched one.
TEST(Morphology, NeighboursWithoutAStalkAreSeparate) {
  const auto m = measure(bumped_vesicle({{{1, 0.5, 0}, 5, 0.25}, {{1, -0.5, 0}, 5, 0.25}}));
  ASSERT_EQ(m.protrusions.size(), 2u) << describe(m);
  EXPECT_EQ(m.branched, 0);
}

TEST(Morphology, TubeVersusBump) {
  const auto tube = measure(bumped_vesicle({{{0, 1, 0}, 6, 0.12}}));
  const auto bump = measure(bumped_vesicle({{{0, 1, 0}, 2.0, 0.45}}));
  ASSERT_EQ(tube.protrusions.size(), 1u);
  ASSERT_EQ(bump.protrusions.size(), 1u);
  EXPECT_GT(tube.protrusions[0].aspect, 1);
  EXPECT_LT(bump.protrusions[0].aspect, 1);
  EXPECT_GT(tube.mean_diameter, 0);
  EXPECT_EQ(bump.mean_diameter, 0);  // only tubes enter the mean diameter
  // undulation grows with the deformation
  EXPECT_GT(tube.undulation, measure(bumped_vesicle({})).undulation);
}
