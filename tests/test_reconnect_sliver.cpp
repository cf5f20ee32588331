// The vanishing-edge case of growth runs (issue 13, docs/topology.md "Sliver H->I"): in a
// monolayer a lateral face between cells 1 and 2 shrinks at its apical and its basal edge. The
// apical I->H makes the caps 3 and 4 share a triangle and leaves the lateral face 1|2 a triangle
// over the basal edge; the basal edge's own I->H is then refused (caps_share_face: 3 and 4
// already share a face). Before the sliver H->I the pass refused it for ever and the mechanics
// drove it through zero length. Now the pass turns the thin triangle 1|2 into an edge at the
// basal edge: the rearrangement is complete (3|4 one quad face, 1 and 2 no longer neighbours).
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/topology.h"
#include "geometry/topology_detail.h"
#include "geometry/validity.h"

using namespace tv;
namespace tp = tv::topo;

namespace {

bool all_valid(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return t.net.check().ok() && check_geometry(t.topo, t.X, g).valid;
}

// Moves the ends of edge u-w onto a segment of length `len` about its midpoint.
void shrink(Tissue& t, int u, int w, double len) {
  const Vec3 m = 0.5 * (t.X.col(u) + t.X.col(w)), d = (t.X.col(w) - t.X.col(u)).normalized();
  t.X.col(u) = m - 0.5 * len * d;
  t.X.col(w) = m + 0.5 * len * d;
}

// Faces shared by cells i and j.
std::vector<int> shared_faces(const Compiled& c, int i, int j) {
  std::vector<int> out;
  for (int f : c.interior_faces)
    if ((c.face_cell0[f] == i && c.face_cell1[f] == j) || (c.face_cell0[f] == j && c.face_cell1[f] == i))
      out.push_back(f);
  return out;
}

// The I->H of edge a-b alone, on a copy of t: refused because its caps already share a face.
void expect_ih_refused_caps_share_face(const Tissue& t, int a, int b, const tp::ReconnectionParams& rp) {
  Tissue u = t;
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(u, a, b, rp, s));
  EXPECT_EQ(s.rejected["ih_caps_share_face"], 1);
}

bool in_kind(const Compiled& c, int v, FaceKind k) {
  for (int f = 0; f < c.num_faces; ++f)
    if (c.face_kind[f] == k)
      for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q)
        if (c.face_vtx[q] == v) return true;
  return false;
}

}  // namespace

TEST(ReconnectSliver, MonolayerRearrangementCompletes) {
  const Tissue t0 = Tissue::from_polys(build_sheet(60, 3));
  ASSERT_TRUE(all_valid(t0));
  const double len = 0.02;  // < dl_th = 0.05
  tp::ReconnectionParams rp;
  rp.check_map = true;
  int done = 0;
  for (int f0 : t0.topo.interior_faces) {
    if (done >= 3) break;
    const Compiled& c0 = t0.topo;
    if (c0.face_kind[f0] != FaceKind::Lateral || c0.face_size(f0) != 4) continue;
    // the lateral quad's apical edge (a, b) and basal edge (a2, b2)
    const int* v = c0.face_vtx.data() + c0.face_ptr[f0];
    int a = -1, b = -1, a2 = -1, b2 = -1;
    for (int k = 0; k < 4; ++k) {
      const int u = v[k], w = v[(k + 1) % 4];
      if (in_kind(c0, u, FaceKind::Apical) && in_kind(c0, w, FaceKind::Apical)) a = u, b = w;
      if (in_kind(c0, u, FaceKind::Basal) && in_kind(c0, w, FaceKind::Basal)) a2 = u, b2 = w;
    }
    if (a < 0 || a2 < 0) continue;
    const int c1 = c0.face_cell0[f0], c2 = c0.face_cell1[f0];
    Tissue t = t0;
    shrink(t, a, b, len);
    tp::OpStats s1;
    if (!all_valid(t) || !tp::edge_to_triangle(t, a, b, rp, s1)) continue;  // the rim, or a bent site
    // the caps: the cells sharing the new triangle (I->H reuses the ids a and b for two of its
    // three vertices)
    std::set<int> caps;
    for (int f : t.topo.interior_faces) {
      if (t.topo.face_size(f) != 3) continue;
      const int* q = t.topo.face_vtx.data() + t.topo.face_ptr[f];
      const std::set<int> vs(q, q + 3);
      if (vs.count(a) && vs.count(b)) caps = {t.topo.face_cell0[f], t.topo.face_cell1[f]};
    }
    ASSERT_EQ(caps.size(), 2u);
    const int c3 = *caps.begin(), c4 = *caps.rbegin();
    ASSERT_EQ(shared_faces(t.topo, c1, c2).size(), 1u);
    ASSERT_EQ(t.topo.face_size(shared_faces(t.topo, c1, c2)[0]), 3)
        << "1|2 is now a triangle over the basal edge";
    shrink(t, a2, b2, len);
    if (!all_valid(t)) continue;
    // the basal edge's I->H alone: refused, the caps already share the triangle
    expect_ih_refused_caps_share_face(t, a2, b2, rp);
    {
      // its sliver H->I refused (the test hook fails the map check after it): counted as
      // sliver_<the H->I reason> besides the I->H's own reason, the tissue untouched
      Tissue u = t;
      tp::OpStats s;
      tp::detail::test_fail_map_check = true;
      const bool changed = tp::resolve_short_edge(u, a2, b2, rp, s);
      tp::detail::test_fail_map_check = false;
      EXPECT_FALSE(changed);
      EXPECT_EQ(s.rejected["sliver_map_invalid_after"], 1);
      EXPECT_EQ(s.rejected["ih_caps_share_face"], 1);
      EXPECT_EQ(s.rejected.size(), 2u);
      EXPECT_TRUE(u.X == t.X);
    }
    const tp::OpStats s2 = tp::reconnect_pass(t, rp);
    EXPECT_EQ(s2.sliver, 1);
    EXPECT_EQ(s2.hi, 1);
    EXPECT_EQ(s2.ih, 0);
    EXPECT_TRUE(all_valid(t));
    EXPECT_TRUE(shared_faces(t.topo, c1, c2).empty()) << "1 and 2 are no longer neighbours";
    const std::vector<int> f34 = shared_faces(t.topo, c3, c4);
    ASSERT_EQ(f34.size(), 1u);
    EXPECT_EQ(t.topo.face_size(f34[0]), 4) << "3|4 is one lateral quad from the apical to the basal side";
    EXPECT_EQ(t.num_vertices(), t0.num_vertices()) << "a rearrangement keeps the vertex count";
    // the new basal edge sits at the old basal edge's midpoint, new_length_factor * dl_th long
    bool found = false;
    for (int e = 0; e < t.topo.num_edges(); ++e) {
      const Vec3 p = t.X.col(t.topo.edge_a[e]), q = t.X.col(t.topo.edge_b[e]);
      if ((0.5 * (p + q) - 0.5 * (t0.X.col(a2) + t0.X.col(b2))).norm() < 1e-9) {
        EXPECT_NEAR((p - q).norm(), rp.new_length_factor * rp.dl_th, 1e-12);
        found = true;
      }
    }
    EXPECT_TRUE(found);
    ++done;
  }
  EXPECT_GE(done, 1) << "no interior lateral face of the sheet took both halves";
}

// The trigger of the passes inside the mechanics: a crossing of a level of the ladder.
TEST(ReconnectSliver, EdgesCrossingTheLadder) {
  Tissue t = Tissue::from_polys(build_sheet(20, 1));
  const int a = t.topo.edge_a[0], b = t.topo.edge_b[0];
  auto at = [&](double len) {
    Tissue u = t;
    shrink(u, a, b, len);
    return u.X;
  };
  const double th = 0.05;
  auto crosses = [&](double l0, double l1) {
    return !tp::edges_crossing(t.topo, at(l0), at(l1), th).empty();
  };
  EXPECT_TRUE(crosses(0.06, 0.04));     // crossed th
  EXPECT_FALSE(crosses(0.04, 0.03));    // below th, same level [th/2, th)
  EXPECT_TRUE(crosses(0.03, 0.02));     // below th/2
  EXPECT_TRUE(crosses(0.02, 1e-6));     // many levels at once
  EXPECT_FALSE(crosses(0.04, 0.06));    // growing
  EXPECT_FALSE(crosses(0.001, 0.001));  // not moving
  const auto e = tp::edges_crossing(t.topo, at(0.06), at(0.04), th);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(std::min(e[0].first, e[0].second), std::min(a, b));
}

namespace {

// A tissue excerpt in the text format of tests/data/sliver/*.txt: `v x y z` (17 digits), `c`
// (a new cell), `f i j k ...` (a face of the current cell, outward, 0-based into the v list).
PolyTissue read_excerpt(const std::string& path) {
  std::ifstream in(path);
  PolyTissue pt;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      Vec3 x;
      ls >> x.x() >> x.y() >> x.z();
      pt.points.push_back(x);
    } else if (tag == "c") {
      pt.cells.emplace_back();
    } else if (tag == "f" && !pt.cells.empty()) {
      std::vector<int> loop;
      for (int v; ls >> v;) loop.push_back(v);
      pt.cells.back().push_back(std::move(loop));
    }
  }
  return pt;
}

// The last interior triangle with exactly one edge shorter than dl_th (a-b) and its longest edge
// longer than min_longest: face -1 when none.
struct Sliver {
  int face = -1, a = -1, b = -1;
};
Sliver find_sliver(const Tissue& t, double dl_th, double min_longest) {
  Sliver out;
  for (int f : t.topo.interior_faces) {
    if (t.topo.face_size(f) != 3) continue;
    const int* q = t.topo.face_vtx.data() + t.topo.face_ptr[f];
    int n_short = 0, sa = -1, sb = -1;
    double longest = 0;
    for (int k = 0; k < 3; ++k) {
      const double l = (t.X.col(q[k]) - t.X.col(q[(k + 1) % 3])).norm();
      longest = std::max(longest, l);
      if (l < dl_th) ++n_short, sa = q[k], sb = q[(k + 1) % 3];
    }
    if (n_short == 1 && longest > min_longest) out = {f, sa, sb};
  }
  return out;
}

}  // namespace

// The Fig 8 grid run stopped by the state check at t = 192.35 (issue 13; chi 0.001, gamma 0.01,
// seed 2, grow.toml): the face between two cells had narrowed to a needle triangle (edges 0.467,
// 0.467, 6e-4; the excerpt is the run's state at t = 192.30, the 20 cells within two vertex
// rings of it, tests/data/sliver/needle_fig8_t192.30.txt). Its short edge's I->H is refused
// (caps_share_face) and its sliver H->I along the needle's own normal is refused by the exact
// checks (inverted_fan_tetrahedron): that normal is set by the 6e-4 edge's direction, which
// the mechanics turns. With the new edge along the direction between the two cells the sliver
// passes, and the needle is gone.
TEST(ReconnectSliver, NeedleTriangleTakesTheCellDirection) {
  const std::string path = std::string(TV_SOURCE_DIR) + "/tests/data/sliver/needle_fig8_t192.30.txt";
  const Tissue t0 = Tissue::from_polys(read_excerpt(path));
  ASSERT_EQ(t0.num_cells(), 20);
  ASSERT_TRUE(all_valid(t0));
  tp::ReconnectionParams rp;  // dl_th 0.05 as in the run
  rp.check_map = true;
  // the needle: a triangle between two real cells with one edge shorter than dl_th, the others long
  const auto [face, a, b] = find_sliver(t0, rp.dl_th, 0.4);
  ASSERT_GE(face, 0) << "no needle triangle in the excerpt";
  EXPECT_LT((t0.X.col(a) - t0.X.col(b)).norm(), 1e-3);
  const int c1 = t0.topo.face_cell0[face], c2 = t0.topo.face_cell1[face];
  expect_ih_refused_caps_share_face(t0, a, b, rp);
  Tissue t = t0;
  tp::OpStats s;
  const bool changed = tp::resolve_short_edge(t, a, b, rp, s);
  std::string why;
  for (const auto& [k, n] : s.rejected) why += " " + k + " x" + std::to_string(n);
  ASSERT_TRUE(changed) << "the needle's sliver H->I is refused:" << why;
  EXPECT_EQ(s.hi, 1);
  EXPECT_EQ(s.sliver, 1);
  EXPECT_EQ(s.ih, 0);  // the I->H is refused (caps_share_face): the sliver took the edge
  EXPECT_TRUE(s.rejected.empty());
  EXPECT_TRUE(all_valid(t));
  EXPECT_TRUE(shared_faces(t.topo, c1, c2).empty()) << "the two cells are no longer neighbours";
}

// docs/topology.md, "I->H in a crowded site": the Fig 8 grid run chi 0.001, gamma 1, seed 3 (issue
// 13; grow.toml, --t-max 3000) stopped at t = 1507 (state check: an inverted fan tetrahedron) after
// a burst of refused I->H. The excerpt is its state at t = 1400 (checkpoint_0140, the 39 cells within
// two vertex rings of the site, tests/data/crowded/quad_fig8_t1400.txt): a quadrilateral face of the
// outer surface whose four edges are all below dl_th (0.012-0.024 against 0.05). A triangle of side 1.05 dl_th around
// its shortest edge inverts a fan tetrahedron; without the retry (ih_shrink_tries = 0) the I->H is
// refused, and in the run the edge shrank on to 1e-4, refused at every halving. With the retry the
// scaled triangle passes, the tissue is valid, the quadrilateral is a triangle and the new
// triangle's longest edge is 1.05 dl_th / 2^k for k in 1..3.
TEST(ReconnectSliver, EdgeOfASmallQuadGetsAScaledTriangle) {
  const std::string path = std::string(TV_SOURCE_DIR) + "/tests/data/crowded/quad_fig8_t1400.txt";
  const Tissue t0 = Tissue::from_polys(read_excerpt(path));
  ASSERT_EQ(t0.num_cells(), 39);
  ASSERT_TRUE(all_valid(t0));
  tp::ReconnectionParams rp;  // dl_th 0.05 as in the run
  rp.check_map = true;
  int quad = -1, a = -1, b = -1;
  for (int f = 0; f < t0.topo.num_faces; ++f) {  // a face of the tissue's outer surface
    if (t0.topo.face_size(f) != 4) continue;
    const int* q = t0.topo.face_vtx.data() + t0.topo.face_ptr[f];
    double longest = 0, shortest = 1e300;
    int sa = -1, sb = -1;
    for (int k = 0; k < 4; ++k) {
      const double l = (t0.X.col(q[k]) - t0.X.col(q[(k + 1) % 4])).norm();
      longest = std::max(longest, l);
      if (l < shortest) shortest = l, sa = q[k], sb = q[(k + 1) % 4];
    }
    if (longest < rp.dl_th) quad = f, a = sa, b = sb;
  }
  ASSERT_GE(quad, 0) << "no quadrilateral with every edge below dl_th in the excerpt";
  // 0.0115 in the excerpt; the run tried it a few steps later, at 0.0118, then at every halving
  EXPECT_LT((t0.X.col(a) - t0.X.col(b)).norm(), 0.25 * rp.dl_th);
  {
    Tissue t = t0;
    tp::ReconnectionParams off = rp;
    off.ih_shrink_tries = 0;
    tp::OpStats s;
    EXPECT_FALSE(tp::edge_to_triangle(t, a, b, off, s));
    EXPECT_EQ(s.rejected["ih_inverted_fan_tetrahedron"], 1);
  }
  Tissue t = t0;
  tp::OpStats s;
  std::string why;
  const bool changed = tp::edge_to_triangle(t, a, b, rp, s);
  for (const auto& [k, n] : s.rejected) why += " " + k + " x" + std::to_string(n);
  ASSERT_TRUE(changed) << "refused with the retry:" << why;
  EXPECT_EQ(s.ih, 1);
  EXPECT_TRUE(all_valid(t));
  // the new triangle: the only triangle holding the reused ids a and b (before: none held both)
  int tri = 0;
  for (int g = 0; g < t.topo.num_faces; ++g) {
    if (t.topo.face_size(g) != 3) continue;
    const int* w = t.topo.face_vtx.data() + t.topo.face_ptr[g];
    if (std::count(w, w + 3, a) + std::count(w, w + 3, b) != 2) continue;
    ++tri;
    double l = 0;
    for (int k = 0; k < 3; ++k) l = std::max(l, (t.X.col(w[k]) - t.X.col(w[(k + 1) % 3])).norm());
    const double k_half = std::log2(rp.new_length_factor * rp.dl_th / l);
    EXPECT_NEAR(k_half, std::round(k_half), 1e-9) << "longest edge " << l;
    EXPECT_GE(std::round(k_half), 1);
    EXPECT_LE(std::round(k_half), 3);
  }
  EXPECT_EQ(tri, 1);
}

namespace {
// The fan triangles of cell j (tv::FanTriangle) and its volume centroid, from the geometry pass.
std::vector<FanTriangle> fan_of(const Tissue& t, int j, Vec3& centroid) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  centroid = g.cell_centroid.col(j);
  return cell_fan_triangles(t.topo, t.X, g, j);
}

// The cells not star-shaped from their centroid.
std::vector<int> bent_cells(const Tissue& t) {
  std::vector<int> out;
  for (int j = 0; j < t.num_cells(); ++j) {
    Vec3 ctr;
    const std::vector<FanTriangle> tris = fan_of(t, j, ctr);
    if (!sees_all_fan_triangles(tris, ctr)) out.push_back(j);
  }
  return out;
}
}  // namespace

// docs/topology.md, "A cell star-shaped from its kernel": the Fig 8 grid run chi 0.001, gamma 1,
// seed 2 (issue 13) stopped at t = 1453.3 on cell 135, "an inverted fan tetrahedron". That cell
// is a thin cell (15 faces, volume 1.13, one free face of 12-13 vertices and area 2.07 whose
// centre is 0.24 from the centroid) bent over its free face: its surface intersects neither
// itself nor its neighbours, but its centroid came within 1e-4 (fan volume) of the free face's
// far side. Beside it, the sliver triangle 6274-9182 (edges 0.024, 0.077, 0.085) between cells
// 135 and 2199: its I->H vetoed (side_face_triangle), its H->I refused at every placement because
// the patch's new cell 135 was not star-shaped from its new centroid. The excerpt is the run's
// state at t = 1453.2 (59 cells within two vertex rings of the sliver's edge). With the kernel
// test (a cell is valid when star-shaped from its centroid or from its kernel's centre, both
// checked exactly) the sliver H->I passes and the tissue is valid; cell 135 after it is star-shaped
// from its kernel's centre only, so the centroid test alone would have refused it.
TEST(ReconnectSliver, SliverBesideACellBentOverItsFreeFace) {
  const std::string path = std::string(TV_SOURCE_DIR) + "/tests/data/bent/cell135_fig8_t1453.2.txt";
  const Tissue t0 = Tissue::from_polys(read_excerpt(path));
  ASSERT_EQ(t0.num_cells(), 59);
  ASSERT_TRUE(all_valid(t0));
  tp::ReconnectionParams rp;  // dl_th 0.05 as in the run
  rp.check_map = true;
  const auto [face, a, b] = find_sliver(t0, rp.dl_th, 0);  // one edge below dl_th, the others above
  ASSERT_GE(face, 0) << "no sliver triangle in the excerpt";
  EXPECT_NEAR((t0.X.col(a) - t0.X.col(b)).norm(), 0.024, 0.001);
  const int c1 = t0.topo.face_cell0[face], c2 = t0.topo.face_cell1[face];
  Tissue t = t0;
  tp::OpStats s;
  const bool changed = tp::resolve_short_edge(t, a, b, rp, s);
  std::string why;
  for (const auto& [k, n] : s.rejected) why += " " + k + " x" + std::to_string(n);
  ASSERT_TRUE(changed) << "the sliver H->I is refused:" << why;
  EXPECT_EQ(s.hi, 1);
  EXPECT_EQ(s.sliver, 1);
  EXPECT_TRUE(all_valid(t));
  EXPECT_TRUE(shared_faces(t.topo, c1, c2).empty()) << "the two cells are no longer neighbours";
  // after it, a cell that only its kernel's centre sees whole (the old criterion refused this)
  const std::vector<int> bent = bent_cells(t);
  ASSERT_FALSE(bent.empty());
  for (int j : bent) {
    Vec3 ctr, p;
    double r = 0;
    const std::vector<FanTriangle> tris = fan_of(t, j, ctr);
    ASSERT_TRUE(kernel_centre(tris, p, r)) << "cell " << j;
    EXPECT_TRUE(sees_all_fan_triangles(tris, p)) << "cell " << j;
    EXPECT_GT(r, 0.1) << "cell " << j << ": a wide kernel, not a sliver of one";
  }
}
