// Analytic geometry on the compiled form, and the map <-> compiled agreement.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/validity.h"

using namespace tv;

namespace {
Geometry geom(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return g;
}
}  // namespace

TEST(Geometry, UnitCube) {
  Tissue t = Tissue::from_polys(build_cube(1.0));
  const Geometry g = geom(t);
  ASSERT_EQ(t.topo.num_cells, 1);
  EXPECT_EQ(t.topo.num_faces, 6);
  EXPECT_EQ(t.topo.num_edges(), 12);
  EXPECT_NEAR(g.cell_volume[0], 1.0, 1e-14);
  EXPECT_NEAR(g.cell_area[0], 6.0, 1e-14);
  EXPECT_LT((g.cell_centroid.col(0) - Vec3(0.5, 0.5, 0.5)).norm(), 1e-14);
  for (int f = 0; f < 6; ++f) {
    EXPECT_NEAR(g.face_area[f], 1.0, 1e-14);
    // outward normal points away from the centre
    EXPECT_GT(outward_normal(t.topo, g, f, 0).dot(g.face_centre.col(f) - Vec3(0.5, 0.5, 0.5)), 0.49);
  }
  EXPECT_TRUE(check_tissue(t).valid);
}

TEST(Geometry, HexagonalPrism) {
  const double r = 0.7, h = 1.3;
  Tissue t = Tissue::from_polys(build_prism(6, r, h));
  const Geometry g = geom(t);
  const double base = 1.5 * std::sqrt(3.0) * r * r;  // regular hexagon of circumradius r
  EXPECT_NEAR(g.cell_volume[0], base * h, 1e-13);
  EXPECT_NEAR(g.cell_area[0], 2 * base + 6 * r * h, 1e-13);  // side length of the hexagon = r
  const Vec3 ab = apico_basal_axis(t.topo, g, 0);
  EXPECT_LT((ab - Vec3(0, 0, h)).norm(), 1e-13);
}

TEST(Geometry, TruncatedOctahedron) {
  const double a = 0.8;
  Tissue t = Tissue::from_polys(build_truncated_octahedron(a));
  const Geometry g = geom(t);
  EXPECT_EQ(t.topo.num_faces, 14);
  EXPECT_EQ(t.topo.num_vertices, 24);
  EXPECT_NEAR(g.cell_volume[0], 8 * std::sqrt(2.0) * a * a * a, 1e-12);
  EXPECT_NEAR(g.cell_area[0], (6 + 12 * std::sqrt(3.0)) * a * a, 1e-12);
  EXPECT_TRUE(check_tissue(t).valid);
}

// A cube whose top face is skewed out of plane: vertex (1,1,1) lifted to (1,1,1+d).
// Independent reference: the face centre by the length-weighted formula computed by hand,
// and the volume as the cube plus the tent over the top face (4 fan triangles to that centre).
TEST(Geometry, SkewedNonPlanarFace) {
  PolyTissue p = build_cube(1.0);
  const double d = 0.3;
  int lifted = -1;
  for (std::size_t v = 0; v < p.points.size(); ++v)
    if ((p.points[v] - Vec3(1, 1, 1)).norm() < 1e-12) lifted = static_cast<int>(v);
  ASSERT_GE(lifted, 0);
  p.points[lifted].z() += d;
  Tissue t = Tissue::from_polys(p);
  const Geometry g = geom(t);
  // top face corners in order e(0,0,1) f(1,0,1) g(1,1,1+d) h(0,1,1)
  const Vec3 e(0, 0, 1), f(1, 0, 1), gg(1, 1, 1 + d), h(0, 1, 1);
  const double l1 = 1, l2 = (gg - f).norm(), l3 = (h - gg).norm(), l4 = 1;
  const Vec3 rc = (l1 * (e + f) / 2 + l2 * (f + gg) / 2 + l3 * (gg + h) / 2 + l4 * (h + e) / 2) / (l1 + l2 + l3 + l4);
  // side faces containing g are non-planar too; compute total with the tetra formula about an interior point
  // Reference volume: the tetrahedral decomposition about the interior point o, face by face.
  auto fan_vol = [&](const std::vector<Vec3>& loop) {
    double L = 0;
    Vec3 acc = Vec3::Zero();
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const Vec3& a = loop[k];
      const Vec3& b = loop[(k + 1) % loop.size()];
      L += (b - a).norm();
      acc += (b - a).norm() * (a + b) / 2;
    }
    const Vec3 c = acc / L;
    const Vec3 o(0.5, 0.5, 0.5);
    double v = 0;
    for (std::size_t k = 0; k < loop.size(); ++k)
      v += (c - o).dot((loop[k] - o).cross(loop[(k + 1) % loop.size()] - o)) / 6;
    return v;
  };
  const Vec3 a0(0, 0, 0), b0(1, 0, 0), c0(1, 1, 0), d0(0, 1, 0);
  const double vref = fan_vol({a0, d0, c0, b0}) + fan_vol({e, f, gg, h}) + fan_vol({a0, b0, f, e}) +
                      fan_vol({b0, c0, gg, f}) + fan_vol({c0, d0, h, gg}) + fan_vol({d0, a0, e, h});
  EXPECT_NEAR(g.cell_volume[0], vref, 1e-14);
  EXPECT_GT(g.cell_volume[0], 1.0);
  bool found = false;
  for (int fi = 0; fi < t.topo.num_faces; ++fi)
    if ((g.face_centre.col(fi) - rc).norm() < 1e-14) found = true;
  EXPECT_TRUE(found) << "length-weighted top face centre not found";
}

TEST(Geometry, RigidMotionInvariance) {
  Tissue t = Tissue::from_polys(build_block(3, 2, 2));
  const Geometry g0 = geom(t);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 shift(12.5, -3.25, 7.0);
  Tissue u = t;  // copies map through polygon lists
  u.X = (R * t.X).colwise() + shift;
  const Geometry g1 = geom(u);
  EXPECT_LT((g1.cell_volume - g0.cell_volume).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((g1.face_area - g0.face_area).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((g1.cell_area - g0.cell_area).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Geometry, CellVolumesSumToEnclosedVolume) {
  PolyTissue p = build_block(3, 3, 2);
  // perturb interior and surface vertices a little (deterministic)
  for (std::size_t v = 0; v < p.points.size(); ++v)
    p.points[v] += 0.1 * Vec3(std::sin(3.1 * v), std::cos(1.7 * v), std::sin(0.37 * v * v));
  Tissue t = Tissue::from_polys(p);
  const Geometry g = geom(t);
  // volume enclosed by the surface faces (their loops are outward from their only cell)
  double enclosed = 0;
  for (int f = 0; f < t.topo.num_faces; ++f)
    if (t.topo.is_surface_face(f)) enclosed += g.face_volume[f];
  EXPECT_NEAR(g.cell_volume.sum(), enclosed, 1e-12);
}

TEST(Compiled, MapAgreesWithPolygonCompile) {
  const PolyTissue p = build_block(2, 3, 2);
  Tissue t = Tissue::from_polys(p);
  const Compiled ref = compile_polys(p);
  EXPECT_EQ(t.topo.num_faces, ref.num_faces);
  EXPECT_EQ(t.topo.num_edges(), ref.num_edges());
  EXPECT_EQ(t.topo.interior_faces.size(), ref.interior_faces.size());
  EXPECT_EQ(t.topo.vertex_cell_count, ref.vertex_cell_count);
  const auto n = t.net.cell_counts();
  EXPECT_EQ(n[3], 12u);
  EXPECT_EQ(n[2], static_cast<std::size_t>(ref.num_faces));
  EXPECT_EQ(n[1], static_cast<std::size_t>(ref.num_edges()));
  EXPECT_EQ(n[0], static_cast<std::size_t>(ref.num_vertices));
  EXPECT_TRUE(t.net.check().ok());
}
