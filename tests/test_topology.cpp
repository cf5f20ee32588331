// The topology edge-case suite (issue 4): I->H / H->I on minimal and builder tissues, every veto
// with its reason, reversibility, divisions with degenerate planes, lineage, soak and fuzz.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "geometry/builders.h"
#include "geometry/topology.h"
#include "geometry/topology_detail.h"
#include "topology_fixtures.h"

using namespace tv;
using namespace tvtest;
namespace tp = tv::topo;

namespace {

// The triangle shared by cells j and k (or a surface triangle of j when k = -1).
int triangle_between(const Compiled& c, int j, int k) {
  for (int f = 0; f < c.num_faces; ++f)
    if (c.face_size(f) == 3 && ((c.face_cell0[f] == j && c.face_cell1[f] == k) ||
                                (c.face_cell0[f] == k && c.face_cell1[f] == j)))
      return f;
  return -1;
}

// Cells around the edge u-w (sorted, -1 for the surface once).
std::vector<int> cells_around(const Compiled& c, int u, int w) {
  std::set<int> s;
  for (int f = 0; f < c.num_faces; ++f) {
    const int b = c.face_ptr[f], n = c.face_size(f);
    for (int k = 0; k < n; ++k) {
      const int x = c.face_vtx[b + k], y = c.face_vtx[b + (k + 1) % n];
      if ((x == u && y == w) || (x == w && y == u)) {
        s.insert(c.face_cell0[f]);
        s.insert(c.face_cell1[f]);
      }
    }
  }
  return {s.begin(), s.end()};
}

// Moves both ends of edge (u, w) toward its midpoint so that it has length `len`.
void shrink_edge(Tissue& t, int u, int w, double len) {
  const Vec3 m = 0.5 * (t.X.col(u) + t.X.col(w));
  const Vec3 d = (t.X.col(w) - t.X.col(u)).normalized();
  t.X.col(u) = m - 0.5 * len * d;
  t.X.col(w) = m + 0.5 * len * d;
}

long env_count(const char* name, long fallback) {
  const char* s = std::getenv(name);
  return s ? std::atol(s) : fallback;
}

tp::ReconnectionParams checked() {
  tp::ReconnectionParams p;
  p.check_map = true;
  return p;
}

}  // namespace

// ---------------------------------------------------------------- I->H / H->I, minimal config

TEST(Reconnection, EdgeToTriangleOnFiveCells) {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  ASSERT_TRUE(valid(t));
  const auto V0 = t.topo.num_vertices, E0 = t.topo.num_edges(), F0 = t.topo.num_faces;
  tp::OpStats s;
  ASSERT_TRUE(tp::edge_to_triangle(t, 0, 1, checked(), s)) << s.rejected.begin()->first;
  EXPECT_EQ(s.ih, 1);
  EXPECT_TRUE(valid(t));
  // docs/model.md §6 counts: V +1, E +2, F +1, C 0
  EXPECT_EQ(t.topo.num_vertices, V0 + 1);
  EXPECT_EQ(t.topo.num_edges(), E0 + 2);
  EXPECT_EQ(t.topo.num_faces, F0 + 1);
  EXPECT_EQ(t.topo.num_cells, 5);
  const int tri = triangle_between(t.topo, 3, 4);  // shared by the caps T and B
  ASSERT_GE(tri, 0);
  const int* p = t.topo.face_vtx.data() + t.topo.face_ptr[tri];
  double longest = 0;
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(vertex_degree(t.topo, p[k]), 4);
    EXPECT_EQ(t.topo.vertex_cell_count[p[k]], 4);
    longest = std::max(longest, (t.X.col(p[k]) - t.X.col(p[(k + 1) % 3])).norm());
  }
  // placement: longest edge = new_length_factor * dl_th, centroid at the old edge midpoint (origin)
  const tp::ReconnectionParams rp;
  EXPECT_NEAR(longest, rp.new_length_factor * rp.dl_th, 1e-12);
  EXPECT_LT(((t.X.col(p[0]) + t.X.col(p[1]) + t.X.col(p[2])) / 3).norm(), 1e-15);
  // the caps no longer touch a single vertex: T now meets every side cell along an edge
  for (int k = 0; k < 3; ++k) {
    const auto around = cells_around(t.topo, p[k], p[(k + 1) % 3]);
    EXPECT_EQ(around.size(), 3u);
  }
}

TEST(Reconnection, ReversibleIHI) {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  const auto sig0 = signature(t.topo);
  const auto around0 = cells_around(t.topo, 0, 1);
  const Vec3 mid0 = 0.5 * (t.X.col(0) + t.X.col(1));
  tp::OpStats s;
  ASSERT_TRUE(tp::edge_to_triangle(t, 0, 1, checked(), s));
  const int tri = triangle_between(t.topo, 3, 4);
  ASSERT_GE(tri, 0);
  ASSERT_TRUE(tp::triangle_to_edge(t, tri, checked(), s)) << s.rejected.begin()->first;
  EXPECT_TRUE(valid(t));
  EXPECT_EQ(signature(t.topo), sig0);  // same cells around the same faces, same face sizes
  EXPECT_EQ(t.topo.num_vertices, 8);   // the freed id was compacted away
  // the new edge: same cells around it, midpoint at the old one, length new_length_factor*dl_th
  int u = -1, w = -1;
  for (int e = 0; e < t.topo.num_edges(); ++e)
    if (cells_around(t.topo, t.topo.edge_a[e], t.topo.edge_b[e]) == around0 &&
        t.topo.vertex_cell_count[t.topo.edge_a[e]] == 4 && t.topo.vertex_cell_count[t.topo.edge_b[e]] == 4) {
      u = t.topo.edge_a[e];
      w = t.topo.edge_b[e];
    }
  ASSERT_GE(u, 0);
  EXPECT_LT((0.5 * (t.X.col(u) + t.X.col(w)) - mid0).norm(), 1e-15);
  const tp::ReconnectionParams rp;
  EXPECT_NEAR((t.X.col(u) - t.X.col(w)).norm(), rp.new_length_factor * rp.dl_th, 1e-12);
}

TEST(Reconnection, ReversibleHIH) {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  tp::OpStats s;
  ASSERT_TRUE(tp::edge_to_triangle(t, 0, 1, checked(), s));
  const auto sig1 = signature(t.topo);
  const int tri = triangle_between(t.topo, 3, 4);
  const int* p = t.topo.face_vtx.data() + t.topo.face_ptr[tri];
  const Vec3 c0 = (t.X.col(p[0]) + t.X.col(p[1]) + t.X.col(p[2])) / 3;
  ASSERT_TRUE(tp::triangle_to_edge(t, tri, checked(), s));
  // the new edge is the one whose ends are both in the five cells
  int u = -1, w = -1;
  for (int e = 0; e < t.topo.num_edges(); ++e)
    if (cells_around(t.topo, t.topo.edge_a[e], t.topo.edge_b[e]) == std::vector<int>{0, 1, 2}) {
      u = t.topo.edge_a[e];
      w = t.topo.edge_b[e];
    }
  ASSERT_GE(u, 0);
  ASSERT_TRUE(tp::edge_to_triangle(t, u, w, checked(), s));
  EXPECT_TRUE(valid(t));
  EXPECT_EQ(signature(t.topo), sig1);
  const int tri2 = triangle_between(t.topo, 3, 4);
  ASSERT_GE(tri2, 0);
  const int* q = t.topo.face_vtx.data() + t.topo.face_ptr[tri2];
  EXPECT_LT(((t.X.col(q[0]) + t.X.col(q[1]) + t.X.col(q[2])) / 3 - c0).norm(), 1e-15);
  EXPECT_EQ(s.ih, 2);
  EXPECT_EQ(s.hi, 1);
}

TEST(Reconnection, PassFindsShortEdgeThenNothing) {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  tp::OpStats s = tp::reconnect_pass(t, checked());
  EXPECT_EQ(s.ih, 1);
  EXPECT_EQ(s.hi, 0);  // the new triangle is above the threshold (hysteresis)
  EXPECT_TRUE(valid(t));
  s = tp::reconnect_pass(t, checked());
  EXPECT_EQ(s.ih + s.hi, 0);
  // shrink the triangle below the threshold: the next pass turns it back into an edge
  const int tri = triangle_between(t.topo, 3, 4);
  const int* p = t.topo.face_vtx.data() + t.topo.face_ptr[tri];
  const Vec3 c = (t.X.col(p[0]) + t.X.col(p[1]) + t.X.col(p[2])) / 3;
  for (int k = 0; k < 3; ++k) t.X.col(p[k]) = c + 0.5 * (t.X.col(p[k]) - c);
  s = tp::reconnect_pass(t, checked());
  EXPECT_EQ(s.hi, 1);
  EXPECT_EQ(s.ih, 0);
  EXPECT_TRUE(valid(t));
  EXPECT_EQ(t.topo.num_vertices, 8);
}

// ---------------------------------------------------------------- vetoes, each with its reason

TEST(Reconnection, VetoBothCapsVirtual) {
  Tissue t = Tissue::from_polys(five_cell(0.01, /*with_caps=*/false));
  ASSERT_TRUE(valid(t));
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));
  EXPECT_EQ(s.rejected["ih_caps_both_virtual"], 1);
  EXPECT_TRUE(valid(t));
}

TEST(Reconnection, VetoCapsShareFace) {
  Tissue t = Tissue::from_polys(triangle_sheet());
  ASSERT_TRUE(valid(t));
  const auto sig = signature(t.topo);
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));  // apical edge P0-P1
  EXPECT_EQ(s.rejected["ih_caps_share_face"], 1);
  EXPECT_EQ(signature(t.topo), sig);
}

TEST(Reconnection, VetoSideFaceTriangle) {
  // merge x_0 and y_0 of the five-cell configuration: side face F_0 becomes the triangle (a, z, b)
  PolyTissue p = five_cell(0.01);
  p.points[2] = Vec3(p.points[2].x(), p.points[2].y(), 0.0);
  for (auto& cell : p.cells) {
    for (auto& l : cell) {
      for (int& v : l)
        if (v == 5) v = 2;
      std::vector<int> m;  // drop the repeated id (the vertical edge x_0-y_0 collapsed)
      for (std::size_t i = 0; i < l.size(); ++i)
        if (l[i] != l[(i + 1) % l.size()]) m.push_back(l[i]);
      l = m;
    }
  }
  Tissue t = Tissue::from_polys(p);
  ASSERT_TRUE(t.net.check().ok());
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));
  EXPECT_EQ(s.rejected["ih_side_face_triangle"], 1) << s.rejected.begin()->first;
}

TEST(Reconnection, VetoNotThreeValent) {
  Tissue t = Tissue::from_polys(build_block(2, 2, 2));  // the centre edges have 4 cells
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(t, 13, 4, checked(), s));  // (1,1,1)-(1,1,0): 4 cells around
  EXPECT_EQ(s.rejected["ih_not_3_valent"], 1);
}

TEST(Reconnection, VetoTwoVirtualCells) {
  // a 3x3x3 block without its centre: an outer surface and an inner lumen
  PolyTissue p = build_block(3, 3, 3);
  p.cells.erase(p.cells.begin() + 13);
  p.kinds.erase(p.kinds.begin() + 13);
  Tissue t = Tissue::from_polys(p);
  ASSERT_TRUE(valid(t));
  auto vid = [](int i, int j, int k) { return (k * 4 + j) * 4 + i; };
  tp::OpStats s;
  // (1,1,1) on the lumen, (1,1,0) on the outer surface
  EXPECT_FALSE(tp::edge_to_triangle(t, vid(1, 1, 1), vid(1, 1, 0), checked(), s));
  EXPECT_EQ(s.rejected["ih_two_virtual_cells"], 1);
}

TEST(Reconnection, HIVetoes) {
  Tissue t = Tissue::from_polys(tetrahedron());
  tp::OpStats s;
  // a face that is no triangle, and a tetrahedron's face (its other faces would become 2-gons;
  // at its vertices the outside appears twice)
  Tissue cube = Tissue::from_polys(build_cube());
  EXPECT_FALSE(tp::triangle_to_edge(cube, 0, checked(), s));
  EXPECT_EQ(s.rejected["hi_not_a_triangle"], 1);
  EXPECT_FALSE(tp::triangle_to_edge(t, 0, checked(), s));
  EXPECT_EQ(s.rejected["hi_not_3_valent"], 1);  // each triangle edge has 2 faces, not 3
  EXPECT_EQ(s.rejected_total(), 2);
  EXPECT_TRUE(valid(t));
}

// ---------------------------------------------------------------- at the apical surface

TEST(Reconnection, ApicalSurfaceOfSheet) {
 for (std::uint64_t seed = 1; seed <= 10; ++seed) {
  SCOPED_TRACE("build_sheet(40, " + std::to_string(seed) + ")");
  Tissue t = Tissue::from_polys(build_sheet(40, seed));
  ASSERT_TRUE(valid(t));
  // an apical edge whose ends are each in 3 cells (+ the outside), away from the rim
  const Compiled& c = t.topo;
  int u = -1, w = -1;
  double best = 1e9;
  for (int f = 0; f < c.num_faces; ++f) {
    if (c.face_kind[f] != FaceKind::Apical) continue;
    const int b = c.face_ptr[f], n = c.face_size(f);
    for (int k = 0; k < n; ++k) {
      const int x = c.face_vtx[b + k], y = c.face_vtx[b + (k + 1) % n];
      if (c.vertex_cell_count[x] != 3 || c.vertex_cell_count[y] != 3) continue;
      const double r = (0.5 * (t.X.col(x) + t.X.col(y))).head<2>().norm();
      if (r < best) best = r, u = x, w = y;
    }
  }
  ASSERT_GE(u, 0);
  const auto sig0 = signature(t.topo);
  const int nv0 = t.topo.num_vertices;
  shrink_edge(t, u, w, 0.02);
  ASSERT_TRUE(valid(t));
  // the operation itself (a pass would also take any other edge the builder left short)
  tp::OpStats s;
  ASSERT_TRUE(tp::edge_to_triangle(t, u, w, checked(), s)) << (s.rejected.empty() ? "" : s.rejected.begin()->first);
  ASSERT_EQ(s.ih, 1);
  EXPECT_TRUE(valid(t));
  // the new triangle lies on the apical surface: two of its vertices are apical
  // (the new triangle is the interior triangle on a vertex the operation added: ids >= nv0)
  int tri = -1;
  for (int f = 0; f < t.topo.num_faces; ++f)
    if (t.topo.face_size(f) == 3 && t.topo.face_cell1[f] >= 0)
      for (int q = t.topo.face_ptr[f]; q < t.topo.face_ptr[f + 1]; ++q)
        if (t.topo.face_vtx[q] >= nv0) tri = f;
  ASSERT_GE(tri, 0);
  EXPECT_EQ(t.topo.face_kind[tri], FaceKind::Lateral);
  ASSERT_TRUE(tp::triangle_to_edge(t, tri, checked(), s));
  EXPECT_TRUE(valid(t));
  EXPECT_EQ(signature(t.topo), sig0);
 }
}

TEST(Reconnection, BulkOfAggregatePass) {
  Tissue t = Tissue::from_polys(build_aggregate(60, 3));
  ASSERT_TRUE(valid(t));
  // an interior edge (all its cells real) shrunk a little below the threshold
  const Compiled& c = t.topo;
  std::vector<char> surf(c.num_vertices, 0);
  for (int f = 0; f < c.num_faces; ++f)
    if (c.face_cell1[f] < 0)
      for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q) surf[c.face_vtx[q]] = 1;
  std::vector<std::pair<double, int>> order;
  for (int e = 0; e < c.num_edges(); ++e) {
    const int x = c.edge_a[e], y = c.edge_b[e];
    if (!surf[x] && !surf[y]) order.emplace_back((t.X.col(x) - t.X.col(y)).norm(), e);
  }
  std::sort(order.begin(), order.end());
  // the shortest interior edges, shrunk below the threshold: each either passes I->H (and the
  // tissue stays valid) or is refused for a combinatorial reason (caps already share a face)
  tp::OpStats s;
  int done = 0;
  for (std::size_t k = 0; k < 10 && k < order.size(); ++k) {
    Tissue u2 = t;
    const int x = c.edge_a[order[k].second], y = c.edge_b[order[k].second];
    shrink_edge(u2, x, y, 0.04);
    if (!check_geometry(u2.topo, u2.X, geom(u2)).valid) continue;  // shrinking it broke a neighbour
    ASSERT_EQ(cells_around(u2.topo, x, y).size(), 3u);
    if (tp::edge_to_triangle(u2, x, y, checked(), s)) {
      ++done;
      EXPECT_TRUE(valid(u2));
    }
  }
  EXPECT_GT(done, 0);
  for (auto& [r, n] : s.rejected) EXPECT_TRUE(r == "ih_caps_share_face") << r;
}

namespace {
double total_volume(const Tissue& t) { return geom(t).cell_volume.sum(); }
}  // namespace

TEST(Division, CubeThroughCentre) {
  Tissue t = Tissue::from_polys(build_cube());
  t.state.species = {"A", "I"};
  t.state.init(1);
  t.state.m.col(0) << 2.0, 0.5;
  tp::OpStats s;
  tp::DivisionParams dp;
  dp.check_map = true;
  ASSERT_TRUE(tp::divide_cell_by_plane(t, 0, Vec3(0.3, 0.5, 0.5), Vec3(1, 0, 0), 7.5, dp, s));
  EXPECT_TRUE(valid(t));
  ASSERT_EQ(t.topo.num_cells, 2);
  const Geometry g = geom(t);
  // + side (x > 0.3) keeps index 0: volume 0.7; - side 0.3 (exact planar split)
  EXPECT_NEAR(g.cell_volume[0], 0.7, 1e-14);
  EXPECT_NEAR(g.cell_volume[1], 0.3, 1e-14);
  EXPECT_EQ(t.topo.num_vertices, 12);
  EXPECT_EQ(t.topo.num_faces, 11);
  // state: new ids, lineage, v_eq, molecules by volume (same concentration)
  EXPECT_EQ(t.state.parent[0], 0);
  EXPECT_EQ(t.state.parent[1], 0);
  EXPECT_EQ(t.state.id[0], 1);
  EXPECT_EQ(t.state.id[1], 2);
  EXPECT_EQ(t.state.next_id, 3);
  EXPECT_EQ(t.state.birth_t[1], 7.5);
  EXPECT_DOUBLE_EQ(t.state.v_eq[0], dp.v_th / 2);
  EXPECT_NEAR(t.state.m(0, 0) / g.cell_volume[0], 2.0, 1e-12);
  EXPECT_NEAR(t.state.m(0, 1) / g.cell_volume[1], 2.0, 1e-12);
  EXPECT_NEAR(t.state.m(1, 0) + t.state.m(1, 1), 0.5, 1e-15);
}

TEST(Division, HexagonalPrismNormalInTissuePlane) {
  Tissue t = Tissue::from_polys(build_prism(6, 1.0, 0.5));
  // stretch it along y: the longest in-plane axis is y (the covariance would otherwise be isotropic)
  for (int v = 0; v < t.X.cols(); ++v) t.X(1, v) *= 1.5;
  const double v0 = total_volume(t);
  const Vec3 n = tp::division_normal(t, 0);
  EXPECT_NEAR(std::abs(n.y()), 1.0, 1e-12);
  tp::OpStats s;
  ASSERT_TRUE(tp::divide_cell(t, 0, 0.0, {}, s));
  EXPECT_TRUE(valid(t));
  EXPECT_NEAR(total_volume(t), v0, 1e-13);
  // each daughter keeps an apical and a basal face; the septum is lateral
  for (int j = 0; j < 2; ++j) {
    int ap = 0, ba = 0;
    for (int q = t.topo.cell_ptr[j]; q < t.topo.cell_ptr[j + 1]; ++q) {
      ap += t.topo.face_kind[t.topo.cell_face[q]] == FaceKind::Apical;
      ba += t.topo.face_kind[t.topo.cell_face[q]] == FaceKind::Basal;
    }
    EXPECT_EQ(ap, 1);
    EXPECT_EQ(ba, 1);
  }
  // a tall monolayer cell still divides across the tissue plane, never horizontally
  Tissue tall = Tissue::from_polys(build_prism(6, 0.3, 3.0));
  EXPECT_LT(std::abs(tp::division_normal(tall, 0).z()), 1e-12);
}

TEST(Division, Tetrahedron) {
  Tissue t = Tissue::from_polys(tetrahedron());
  const double v0 = total_volume(t);  // 1/6
  EXPECT_NEAR(v0, 1.0 / 6, 1e-15);
  tp::OpStats s;
  ASSERT_TRUE(tp::divide_cell(t, 0, 0.0, {}, s));
  EXPECT_TRUE(valid(t));
  EXPECT_NEAR(total_volume(t), v0, 1e-15);
}

TEST(Division, DegeneratePlanes) {
  tp::DivisionParams dp;
  dp.check_map = true;
  // through two vertices (0,0,0) and (1,1,1) of the cube and its centre
  {
    Tissue t = Tissue::from_polys(build_cube());
    tp::OpStats s;
    ASSERT_TRUE(tp::divide_cell_by_plane(t, 0, Vec3(0.5, 0.5, 0.5), Vec3(1, 1, -2), 0, dp, s));
    EXPECT_TRUE(valid(t));
    EXPECT_NEAR(total_volume(t), 1.0, 1e-14);
    // symbolic perturbation: the on-plane vertices went to the + side; new vertices only on edges
    const Geometry g = geom(t);
    EXPECT_NEAR(g.cell_volume[0], 0.5, 0.01);
  }
  // along two opposite edges (the diagonal plane x = y)
  {
    Tissue t = Tissue::from_polys(build_cube());
    tp::OpStats s;
    ASSERT_TRUE(tp::divide_cell_by_plane(t, 0, Vec3(0.5, 0.5, 0.5), Vec3(1, -1, 0), 0, dp, s));
    EXPECT_TRUE(valid(t));
    EXPECT_NEAR(total_volume(t), 1.0, 1e-14);
  }
  // containing a face: normal +z at z = 0 misses the cell (all vertices on +)
  {
    Tissue t = Tissue::from_polys(build_cube());
    tp::OpStats s;
    EXPECT_FALSE(tp::divide_cell_by_plane(t, 0, Vec3(0.2, 0.7, 0), Vec3(0, 0, 1), 0, dp, s));
    EXPECT_EQ(s.rejected["div_plane_misses_cell"], 1);
    // normal -z: the face counts as + and would be a sliver of 1e-3: refused, tissue unchanged
    EXPECT_FALSE(tp::divide_cell_by_plane(t, 0, Vec3(0.2, 0.7, 0), Vec3(0, 0, -1), 0, dp, s));
    EXPECT_EQ(s.rejected["div_daughter_too_small"], 1);
    EXPECT_EQ(t.topo.num_cells, 1);
    EXPECT_EQ(t.X.cols(), 8);
    EXPECT_TRUE(valid(t));
  }
  // a plane through a vertex shared with neighbours, inside a block: the neighbours gain the cut vertices
  {
    Tissue t = Tissue::from_polys(build_block(3, 3, 3));
    const double v0 = total_volume(t);
    tp::OpStats s;
    ASSERT_TRUE(tp::divide_cell_by_plane(t, 13, Vec3(1.5, 1.5, 1.5), Vec3(1, 1, -2), 0, dp, s));
    EXPECT_TRUE(valid(t));
    EXPECT_NEAR(total_volume(t), v0, 1e-13);
    const Geometry g = geom(t);
    for (int j = 0; j < 27; ++j)
      if (j != 13) {
        EXPECT_NEAR(g.cell_volume[j], 1.0, 1e-14) << j;  // neighbours only gained collinear vertices
      }
  }
}

TEST(Division, TenGenerationsOfOneLineage) {
  Tissue t = Tissue::from_polys(build_prism(6, 1.0, 0.6));
  const double v0 = total_volume(t);
  tp::OpStats s;
  tp::DivisionParams dp;
  dp.check_map = true;
  int cell = 0;
  std::int64_t parent_id = t.state.id[0];
  for (int gen = 0; gen < 10; ++gen) {
    ASSERT_TRUE(tp::divide_cell(t, cell, gen, dp, s)) << "generation " << gen;
    ASSERT_TRUE(valid(t)) << "generation " << gen;
    const int other = t.topo.num_cells - 1;
    EXPECT_EQ(t.state.parent[cell], parent_id);
    EXPECT_EQ(t.state.parent[other], parent_id);
    // follow the larger daughter
    const Geometry g = geom(t);
    cell = g.cell_volume[cell] >= g.cell_volume[other] ? cell : other;
    parent_id = t.state.id[cell];
  }
  EXPECT_EQ(t.topo.num_cells, 11);
  EXPECT_EQ(s.divisions, 10);
  EXPECT_NEAR(total_volume(t), v0, 1e-12);
  std::set<std::int64_t> ids(t.state.id.begin(), t.state.id.end());
  EXPECT_EQ(ids.size(), 11u);
}

TEST(Division, CellOfVesicle) {
  Tissue t = Tissue::from_polys(build_vesicle(40, 5));
  ASSERT_TRUE(valid(t));
  const double v0 = total_volume(t);
  const Geometry g0 = geom(t);
  tp::OpStats s;
  tp::DivisionParams dp;
  dp.check_map = true;
  const Vec3 n = tp::division_normal(t, 7);
  const Vec3 ab = apico_basal_axis(t.topo, g0, 7).normalized();
  EXPECT_LT(std::abs(n.dot(ab)), 1e-12);
  ASSERT_TRUE(tp::divide_cell(t, 7, 1.0, dp, s));
  EXPECT_TRUE(valid(t));
  // faces of a vesicle are not planar: splitting one changes its fan surface slightly
  EXPECT_NEAR(total_volume(t), v0, 1e-3 * v0);
  const Geometry g = geom(t);
  EXPECT_NEAR(g.cell_volume[7] + g.cell_volume[t.topo.num_cells - 1], g0.cell_volume[7], 2e-2 * g0.cell_volume[7]);
}

// ---------------------------------------------------------------- fuzz and soak

TEST(Division, FuzzRandomPlanesEveryBuilder) {
  std::vector<std::pair<std::string, PolyTissue>> tissues = {
      {"cube", build_cube()},          {"prism", build_prism(7, 0.8, 1.0)}, {"tetra", tetrahedron()},
      {"octa", build_truncated_octahedron()}, {"block", build_block(3, 2, 2)},
      {"sheet", build_sheet(30, 1)},   {"vesicle", build_vesicle(30, 2)},   {"aggregate", build_aggregate(30, 3)}};
  const long cuts = env_count("TV_FUZZ_CUTS", 1000);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> N(0, 1);
  long done = 0, refused = 0;
  tp::OpStats s;
  for (std::size_t k = 0; k < tissues.size(); ++k) {
    Tissue t = Tissue::from_polys(tissues[k].second);
    const long per = cuts / static_cast<long>(tissues.size());
    for (long i = 0; i < per; ++i) {
      const int cell = static_cast<int>(rng() % t.topo.num_cells);
      const Vec3 n(N(rng), N(rng), N(rng));
      const Vec3 o = tp::cell_volume_centroid(t, cell);
      const bool ok = tp::divide_cell_by_plane(t, cell, o, n, 0, {}, s);
      ok ? ++done : ++refused;
      ASSERT_TRUE(valid(t)) << tissues[k].first << " cut " << i;
    }
  }
  std::cout << "[fuzz] " << done << " divisions, " << refused << " refused";
  for (auto& [r, n] : s.rejected) std::cout << " " << r << "=" << n;
  std::cout << "\n";
  // a plane through the centroid of a convex cell leaves >= (3/4)^3 = 27/64 of it on each side
  // (Grünbaum), far above min_volume_fraction, and every cell here stays convex: none may be refused.
  EXPECT_EQ(refused, 0);
}

TEST(Reconnection, SoakAggregateRandomOperations) {
  Tissue t = Tissue::from_polys(build_aggregate(200, 11));
  ASSERT_TRUE(valid(t));
  const long attempts = env_count("TV_SOAK_OPS", 1000);
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> N(0, 1);
  tp::ReconnectionParams p;
  tp::OpStats s;
  long perturbations_kept = 0;
  for (long i = 0; i < attempts; ++i) {
    if (i % 10 == 0) {  // perturb a few random vertices; kept only when their cells pass the
      // operations' own check (exact predicates plus a small margin), so that no cell is left
      // balanced on a flat fan tetrahedron
      std::vector<std::pair<int, Vec3>> saved;
      std::set<int> vs;
      for (int k = 0; k < 10; ++k) vs.insert(static_cast<int>(rng() % t.X.cols()));
      for (int v : vs) {
        saved.emplace_back(v, t.X.col(v));
        t.X.col(v) += 0.003 * Vec3(N(rng), N(rng), N(rng));
      }
      bool ok_all = true;
      for (int j = 0; j < t.topo.num_cells && ok_all; ++j) {
        bool touched = false;
        for (int q = t.topo.cellv_ptr[j]; q < t.topo.cellv_ptr[j + 1]; ++q) touched |= vs.count(t.topo.cellv_idx[q]) > 0;
        if (touched)
          ok_all = tv::topo::detail::check_patch({tv::topo::detail::cell_faces(t.topo, j).loops}, t.X).empty();
      }
      if (ok_all) {
        ++perturbations_kept;
      } else {
        for (auto& [v, x] : saved) t.X.col(v) = x;
      }
    }
    bool ok;
    const Positions X_before = t.X;
    const auto version_before = t.topology_version;
    const bool ih = rng() % 2 == 0;
    if (ih) {  // I->H on a random edge (short or not: the combinatorics do not care)
      const int e = static_cast<int>(rng() % t.topo.num_edges());
      ok = tp::edge_to_triangle(t, t.topo.edge_a[e], t.topo.edge_b[e], p, s);
    } else {  // H->I on a random triangle
      std::vector<int> tris;
      for (int f = 0; f < t.topo.num_faces; ++f)
        if (t.topo.face_size(f) == 3) tris.push_back(f);
      if (tris.empty()) continue;
      ok = tp::triangle_to_edge(t, tris[rng() % tris.size()], p, s);
    }
    if (!ok) {  // a refusal leaves the tissue exactly as it was
      ASSERT_EQ(t.topology_version, version_before);
      ASSERT_EQ(t.X.cols(), X_before.cols());
      ASSERT_TRUE(t.X == X_before) << "refused operation " << i << " moved vertices";
    }
    if (ok) {
      ASSERT_TRUE(valid(t)) << "after operation " << i << (ih ? " (I->H)" : " (H->I)");
    }
  }
  ASSERT_TRUE(valid(t));
  std::cout << "[soak] " << attempts << " attempts: I->H " << s.ih << ", H->I " << s.hi << ", rejected "
            << s.rejected_total() << ", perturbations kept " << perturbations_kept << "\n";
  for (auto& [r, n] : s.rejected) std::cout << "  " << r << " " << n << "\n";
  EXPECT_GT(s.ih, 0);
  EXPECT_GT(s.hi, 0);
}

namespace {
// Every array of two compiled forms, named in the failure.
::testing::AssertionResult same_compiled(const Compiled& a, const Compiled& b) {
  auto f = ::testing::AssertionFailure();
  bool ok = true;
  auto cmp = [&](bool eq, const char* what) {
    if (!eq) f << what << " differs; ";
    ok &= eq;
  };
  cmp(a.num_vertices == b.num_vertices, "num_vertices");
  cmp(a.num_faces == b.num_faces, "num_faces");
  cmp(a.num_cells == b.num_cells, "num_cells");
  cmp(a.face_ptr == b.face_ptr, "face_ptr");
  cmp(a.face_vtx == b.face_vtx, "face_vtx");
  cmp(a.face_cell0 == b.face_cell0, "face_cell0");
  cmp(a.face_cell1 == b.face_cell1, "face_cell1");
  cmp(a.face_kind == b.face_kind, "face_kind");
  cmp(a.cell_ptr == b.cell_ptr, "cell_ptr");
  cmp(a.cell_face == b.cell_face, "cell_face");
  cmp(a.cell_face_sign == b.cell_face_sign, "cell_face_sign");
  cmp(a.cellv_ptr == b.cellv_ptr, "cellv_ptr");
  cmp(a.cellv_idx == b.cellv_idx, "cellv_idx");
  cmp(a.vertex_cell_count == b.vertex_cell_count, "vertex_cell_count");
  cmp(a.edge_a == b.edge_a, "edge_a");
  cmp(a.edge_b == b.edge_b, "edge_b");
  cmp(a.interior_faces == b.interior_faces, "interior_faces");
  return ok ? ::testing::AssertionSuccess() : f;
}

// Step k of a random reconnection sequence: I->H on a random edge (even k) or H->I on a random
// triangle (odd k); refusals are fine (the callers count what was done in s).
void random_reconnection(Tissue& t, int k, std::mt19937_64& rng, const tp::ReconnectionParams& rp,
                         tp::OpStats& s) {
  if (k % 2 == 0) {
    const int e = static_cast<int>(rng() % t.topo.num_edges());
    tp::edge_to_triangle(t, t.topo.edge_a[e], t.topo.edge_b[e], rp, s);
  } else {
    std::vector<int> tris;
    for (int f = 0; f < t.topo.num_faces; ++f)
      if (t.topo.face_size(f) == 3) tris.push_back(f);
    if (!tris.empty()) tp::triangle_to_edge(t, tris[rng() % tris.size()], rp, s);
  }
}
}  // namespace

// The compiled form is assembled from per-cell loop lists that replace_cells keeps current
// (issue 14: no whole-map walk and no edge sort per topology change). After divisions, I->H,
// H->I with vertex compaction, and a removed cell (the last cell moves into its hole) it is
// the walk over the whole map, array for array: the same face order, so the same round-off.
TEST(Network, CompiledFormFromLoopCachesEqualsMapWalk) {
  Tissue t = Tissue::from_polys(build_vesicle(120, 5));
  ASSERT_TRUE(same_compiled(t.topo, t.net.compile_from_map()));
  tp::DivisionParams dp;
  dp.check_map = false;  // the point is the cache, not the checker that compares it too
  tp::OpStats s;
  for (int k = 0; k < 12; ++k) tp::divide_cell(t, (k * 37) % t.num_cells(), 0.0, dp, s);
  ASSERT_GE(s.divisions, 8);
  ASSERT_TRUE(same_compiled(t.topo, t.net.compile_from_map())) << "after divisions";
  tp::ReconnectionParams rp;
  rp.check_map = false;
  std::mt19937_64 rng(7);
  for (int k = 0; k < 40; ++k) random_reconnection(t, k, rng, rp, s);
  ASSERT_GT(s.ih, 0);
  ASSERT_GT(s.hi, 0);  // each H->I leaves a vertex id, which compaction fills (replace_cells again)
  ASSERT_TRUE(same_compiled(t.topo, t.net.compile_from_map())) << "after reconnections";
  ASSERT_TRUE(valid(t));
  // a cell removed outright: the highest cell moves into its index
  const int n = t.num_cells();
  const auto moves = t.net.replace_cells({3}, {});
  ASSERT_EQ(moves.size(), 1u);
  EXPECT_EQ(moves[0], std::make_pair(n - 1, 3));
  EXPECT_TRUE(same_compiled(t.net.compile(), t.net.compile_from_map())) << "after a removal";
  EXPECT_TRUE(t.net.check().ok());
}

// Tissue::recompile patches the compiled form (CellNetwork::update_compiled: only the changed
// cells and their neighbours rebuilt, the rest copied and renumbered; issue 14). On a sequence of
// real operations (divisions, I->H, H->I with compaction, a reconnection pass) every patched
// form equals a full compile of the same network, array for array, and the patch was taken.
TEST(Network, UpdateCompiledEqualsCompile) {
  Tissue t = Tissue::from_polys(build_vesicle(120, 11));
  auto same_as_full = [&t] {
    Compiled full;
    t.net.compile_into(full, static_cast<int>(t.X.cols()));
    return same_compiled(t.topo, full);
  };
  const long patches0 = t.net.patched_compiles();
  tp::DivisionParams dp;
  dp.check_map = false;
  tp::OpStats s;
  for (int k = 0; k < 16; ++k) {
    tp::divide_cell(t, (k * 53 + 7) % t.num_cells(), 0.0, dp, s);
    ASSERT_TRUE(same_as_full()) << "after division " << k;
  }
  ASSERT_GE(s.divisions, 10);
  tp::ReconnectionParams rp;
  rp.check_map = false;
  std::mt19937_64 rng(3);
  for (int k = 0; k < 40; ++k) {
    random_reconnection(t, k, rng, rp, s);
    ASSERT_TRUE(same_as_full()) << "after reconnection " << k;
  }
  ASSERT_GT(s.ih, 0);
  ASSERT_GT(s.hi, 0);
  // a pass with a large threshold: several operations in one pass, then compaction
  rp.dl_th = 0.3;
  const tp::OpStats ps = tp::reconnect_pass(t, rp);
  EXPECT_GT(ps.ih + ps.hi, 0);
  EXPECT_TRUE(same_as_full()) << "after a pass";
  EXPECT_GT(t.net.patched_compiles() - patches0, s.divisions + s.ih);
  EXPECT_TRUE(valid(t));
  // a removal moves the last cell into the hole: the next recompile is a full one, still equal
  t.net.replace_cells({5}, {});
  t.state.resize(t.net.num_cells());
  t.recompile();
  EXPECT_TRUE(same_as_full()) << "after a removal";
}
