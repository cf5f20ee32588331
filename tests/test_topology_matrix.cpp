// The topology edge cases as a matrix (issue 11 §5): every refusal reason of I->H, H->I and
// division asserted by name (docs/topology.md has the table reason -> test), the undo path of
// the full map check, non-convex and many-faced cells, one virtual cap on an aggregate's
// surface, the sheet rim, H->I of a surface triangle, and sampled operations on every builder
// and every tissue in meshes/.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>

#include "geometry/builders.h"
#include "geometry/io.h"
#include "geometry/topology.h"
#include "geometry/topology_detail.h"
#include "geometry/validity.h"
#include "topology_fixtures.h"

using namespace tv;
using namespace tvtest;
namespace tp = tv::topo;
namespace td = tv::topo::detail;

namespace {

#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
constexpr bool kSlowBuild = true;  // the sanitizer build is Debug: smaller cases
#else
constexpr bool kSlowBuild = false;
#endif

tp::ReconnectionParams checked() {
  tp::ReconnectionParams p;
  p.check_map = true;
  return p;
}

Positions to_positions(const std::vector<Vec3>& pts) {
  Positions X(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) X.col(static_cast<Eigen::Index>(i)) = pts[i];
  return X;
}

// Everything a refused operation must leave exactly as it was.
struct Snapshot {
  Positions X;
  std::uint64_t version;
  Compiled c;
  PolyTissue polys;
  explicit Snapshot(const Tissue& t) : X(t.X), version(t.topology_version), c(t.topo), polys(t.polygons()) {}
};
bool same_compiled(const Compiled& a, const Compiled& b) {
  return a.num_vertices == b.num_vertices && a.num_faces == b.num_faces && a.num_cells == b.num_cells &&
         a.face_ptr == b.face_ptr && a.face_vtx == b.face_vtx && a.face_cell0 == b.face_cell0 &&
         a.face_cell1 == b.face_cell1 && a.face_kind == b.face_kind && a.cell_ptr == b.cell_ptr &&
         a.cell_face == b.cell_face && a.cell_face_sign == b.cell_face_sign && a.cellv_ptr == b.cellv_ptr &&
         a.cellv_idx == b.cellv_idx && a.edge_a == b.edge_a && a.edge_b == b.edge_b;
}
// Each cell's loops, each rotated to start at its smallest id, sorted: the tissue up to the
// order in which a cell's faces are stored.
std::vector<std::vector<std::vector<int>>> canonical(const PolyTissue& p) {
  std::vector<std::vector<std::vector<int>>> out;
  for (const auto& cell : p.cells) {
    std::vector<std::vector<int>> loops;
    for (auto l : cell) {
      std::rotate(l.begin(), std::min_element(l.begin(), l.end()), l.end());
      loops.push_back(l);
    }
    std::sort(loops.begin(), loops.end());
    out.push_back(loops);
  }
  return out;
}
// Positions equal, the compiled form unchanged, and the map holds the same cells with the same
// oriented loops (compiled afresh: the same arrays, or with strict = false the same loops in
// another order: an undo rebuilds a cell's faces, which may change their storage order).
::testing::AssertionResult unchanged(const Tissue& t, const Snapshot& s, bool strict = true) {
  if (t.topology_version != s.version) return ::testing::AssertionFailure() << "topology version changed";
  if (t.X.cols() != s.X.cols() || !(t.X == s.X)) return ::testing::AssertionFailure() << "positions changed";
  if (!same_compiled(t.topo, s.c)) return ::testing::AssertionFailure() << "compiled form changed";
  const Compiled again = t.net.compile();
  if (strict && !same_compiled(again, s.c))
    return ::testing::AssertionFailure() << "the map compiles differently";
  if (canonical(t.polygons()) != canonical(s.polys) || again.num_cells != s.c.num_cells ||
      again.num_faces != s.c.num_faces || again.num_vertices != s.c.num_vertices)
    return ::testing::AssertionFailure() << "the map holds other cells";
  if (!t.net.check().ok()) return ::testing::AssertionFailure() << "the map checker fails";
  return ::testing::AssertionSuccess();
}

std::string only_reason(const tp::OpStats& s) {
  if (s.rejected.size() != 1) return "(" + std::to_string(s.rejected.size()) + " reasons)";
  return s.rejected.begin()->first;
}

// U-shaped prism cell (non-convex): outline in the xy-plane, height 1. With split_top the top
// and bottom are three convex pieces each (16 faces: a many-faced cell), else one U face each.
PolyTissue u_prism(bool split_top) {
  const std::vector<Eigen::Vector2d> o = {{0, 0}, {3, 0}, {3, 1}, {3, 3}, {2, 3},
                                          {2, 1}, {1, 1}, {1, 3}, {0, 3}, {0, 1}};
  PolyTissue t;
  const int n = static_cast<int>(o.size());
  for (double z : {0.0, 1.0})
    for (auto& p : o) t.points.emplace_back(p.x(), p.y(), z);
  std::vector<std::vector<int>> faces;
  auto top = [&](std::vector<int> l) {
    std::vector<int> up, down;
    for (int v : l) up.push_back(v + n);
    faces.push_back(up);
    for (auto it = l.rbegin(); it != l.rend(); ++it) down.push_back(*it);
    faces.push_back(down);
  };
  if (split_top) {
    top({0, 1, 2, 5, 6, 9});  // bar (counter-clockwise from above)
    top({9, 6, 7, 8});        // left arm
    top({5, 2, 3, 4});        // right arm
  } else {
    top({0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  }
  for (int i = 0; i < n; ++i) faces.push_back({i, (i + 1) % n, (i + 1) % n + n, i + n});  // outward sides
  t.cells.push_back(faces);
  return t;
}

}  // namespace

// ---------------------------------------------------------------- the shared patch check

// Every reason of the shared check (detail::check_patch), which I->H, H->I and division run
// on their new cells: hand-made loops, each breaking one rule.
TEST(TopologyMatrix, PatchCheckReasons) {
  const PolyTissue tet = tetrahedron();
  Positions X = to_positions(tet.points);
  const std::vector<td::Loop> good(tet.cells[0].begin(), tet.cells[0].end());
  EXPECT_EQ(td::check_patch({good}, X), "");
  {  // three faces
    std::vector<td::Loop> l(good.begin(), good.begin() + 3);
    EXPECT_EQ(td::check_patch({l}, X), "cell_too_few_faces");
  }
  {  // a 2-gon
    std::vector<td::Loop> l = good;
    l[0].resize(2);
    EXPECT_EQ(td::check_patch({l}, X), "face_too_few_vertices");
  }
  {  // a loop visiting a vertex twice
    std::vector<td::Loop> l = good;
    l[0] = {l[0][0], l[0][1], l[0][2], l[0][1]};
    EXPECT_EQ(td::check_patch({l}, X), "face_repeats_vertex");
  }
  {  // one face twice: a directed edge used twice
    std::vector<td::Loop> l = good;
    l.push_back(l[0]);
    EXPECT_EQ(td::check_patch({l}, X), "cell_not_closed");
  }
  {  // a face missing: open
    PolyTissue cube = build_cube();
    std::vector<td::Loop> l(cube.cells[0].begin() + 1, cube.cells[0].end());
    EXPECT_EQ(td::check_patch({l}, to_positions(cube.points)), "cell_not_closed");
  }
  {  // two faces sharing the two disjoint edges 0-1 and 2-3 (closed, Euler characteristic 2)
    Positions X6 = Positions::Random(3, 6);
    const std::vector<td::Loop> l = {{0, 1, 2, 3}, {1, 0, 5, 3, 2, 4}, {2, 1, 4}, {0, 3, 5}};
    EXPECT_EQ(td::check_patch({l}, X6), "faces_share_two_edges");
  }
  {  // two tetrahedra as one cell: closed, but Euler characteristic 4
    PolyTissue two = tet;
    for (int k = 0; k < 4; ++k) two.points.push_back(tet.points[k] + Vec3(5, 0, 0));
    std::vector<td::Loop> l = good;
    for (const auto& f : good) {
      td::Loop m = f;
      for (int& v : m) v += 4;
      l.push_back(m);
    }
    EXPECT_EQ(td::check_patch({l}, to_positions(two.points)), "cell_not_sphere");
  }
  {  // inside out
    std::vector<td::Loop> l = good;
    for (auto& f : l) std::reverse(f.begin(), f.end());
    EXPECT_EQ(td::check_patch({l}, X), "nonpositive_volume");
  }
  {  // a pancake 1 x 1 x 1e-10: the side faces' fan tetrahedra are flatter than the 1e-9 margin
    PolyTissue cube = build_cube();
    for (auto& p : cube.points) p.z() *= 1e-10;
    std::vector<td::Loop> l(cube.cells[0].begin(), cube.cells[0].end());
    EXPECT_EQ(td::check_patch({l}, to_positions(cube.points)), "flat_fan_tetrahedron");
  }
  {  // a U-shaped prism: its volume centroid lies in the notch, outside the cell, so it sees
    // the notch's walls from behind (a valid polyhedron that is not star-shaped from its centroid)
    PolyTissue u = u_prism(false);
    std::vector<td::Loop> l(u.cells[0].begin(), u.cells[0].end());
    EXPECT_EQ(td::check_patch({l}, to_positions(u.points)), "inverted_fan_tetrahedron");
  }
  {  // a face folded over itself: the top of a cube pulled into a deep, narrow tent whose
    // fan triangles, seen from the centroid, still face outward while two of them face away
    // from the face's own (Newell) vector
    PolyTissue cube = build_cube();
    std::vector<td::Loop> l(cube.cells[0].begin(), cube.cells[0].end());
    Positions Xc = to_positions(cube.points);
    // search, deterministic: random moves of the top face's vertices until only the fold test fails
    std::mt19937_64 rng(7);
    std::normal_distribution<double> N(0, 1);
    int top = -1;
    for (std::size_t k = 0; k < l.size(); ++k) {
      bool all_top = true;
      for (int v : l[k]) all_top &= Xc(2, v) > 0.5;
      if (all_top) top = static_cast<int>(k);
    }
    ASSERT_GE(top, 0);
    bool found = false;
    for (int it = 0; it < 200000 && !found; ++it) {
      Positions Y = Xc;
      for (int v : l[top]) Y.col(v) += 0.8 * Vec3(N(rng), N(rng), N(rng));
      found = td::check_patch({l}, Y) == "folded_face";
    }
    EXPECT_TRUE(found) << "no folded face found by the search";
  }
}

// ---------------------------------------------------------------- map: refused, and the undo path

TEST(TopologyMatrix, MapRefusedLeavesMapIntact) {
  Tissue t = Tissue::from_polys(build_block(2, 1, 1));
  const Snapshot s0(t);
  // replace cell 0 by a copy of cell 1: the shared face would be claimed twice the same way
  const td::CellFaces c0 = td::cell_faces(t.topo, 0), c1 = td::cell_faces(t.topo, 1);
  const std::string why = td::apply_patch(t, {0}, {c1.loops}, {c1.kinds}, {c0.loops}, {c0.kinds}, true);
  EXPECT_EQ(why, "map_refused");
  EXPECT_TRUE(unchanged(t, s0));
}

// The test-only hook makes the full map check after an operation fail: the undo path must give
// back the map (compiled afresh: identical arrays), the compiled form and the positions.
TEST(TopologyMatrix, MapInvalidAfterUndoesEveryOperation) {
  struct Hook {
    Hook() { td::test_fail_map_check = true; }
    ~Hook() { td::test_fail_map_check = false; }
  };
  {  // I->H
    Tissue t = Tissue::from_polys(five_cell(0.01));
    const Snapshot s0(t);
    tp::OpStats s;
    {
      Hook h;
      EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));
    }
    EXPECT_EQ(s.rejected["ih_map_invalid_after"], 1) << only_reason(s);
    EXPECT_TRUE(unchanged(t, s0, /*strict=*/false));
    EXPECT_TRUE(tp::edge_to_triangle(t, 0, 1, checked(), s));  // and it works without the hook
    EXPECT_TRUE(valid(t));
  }
  {  // H->I
    Tissue t = Tissue::from_polys(five_cell(0.01));
    tp::OpStats s;
    ASSERT_TRUE(tp::edge_to_triangle(t, 0, 1, checked(), s));
    int tri = -1;
    for (int f = 0; f < t.topo.num_faces; ++f)
      if (t.topo.face_size(f) == 3 && t.topo.face_cell1[f] >= 0) tri = f;
    ASSERT_GE(tri, 0);
    const Snapshot s0(t);
    {
      Hook h;
      EXPECT_FALSE(tp::triangle_to_edge(t, tri, checked(), s));
    }
    EXPECT_EQ(s.rejected["hi_map_invalid_after"], 1);
    EXPECT_TRUE(unchanged(t, s0, /*strict=*/false));
  }
  {  // division of the centre of a block (neighbours around the cut edges are rewritten too)
    Tissue t = Tissue::from_polys(build_block(3, 3, 1));
    const Snapshot s0(t);
    const CellState st0 = t.state;
    tp::OpStats s;
    tp::DivisionParams dp;
    dp.check_map = true;
    {
      Hook h;
      EXPECT_FALSE(tp::divide_cell(t, 4, 0.0, dp, s));
    }
    EXPECT_EQ(s.rejected["div_map_invalid_after"], 1);
    EXPECT_TRUE(unchanged(t, s0));
    EXPECT_EQ(t.state.id, st0.id);
    EXPECT_EQ(t.net.num_cells(), 9);
  }
}

// ---------------------------------------------------------------- reasons of each operation

TEST(TopologyMatrix, ArgumentRefusals) {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  const Snapshot s0(t);
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(t, 2, 6, checked(), s));  // x_0 - y_1: no edge
  EXPECT_EQ(s.rejected["ih_no_such_edge"], 1);
  EXPECT_FALSE(tp::edge_to_triangle(t, 0, 99, checked(), s));
  EXPECT_EQ(s.rejected["ih_no_such_edge"], 2);
  EXPECT_FALSE(tp::triangle_to_edge(t, -1, checked(), s));
  EXPECT_EQ(s.rejected["hi_no_such_face"], 1);
  EXPECT_FALSE(tp::divide_cell(t, 17, 0, {}, s));
  EXPECT_EQ(s.rejected["div_no_such_cell"], 1);
  EXPECT_FALSE(tp::divide_cell_by_plane(t, -1, Vec3::Zero(), Vec3::UnitX(), 0, {}, s));
  EXPECT_EQ(s.rejected["div_no_such_cell"], 2);
  EXPECT_FALSE(tp::divide_cell_by_plane(t, 0, Vec3::Zero(), Vec3::Zero(), 0, {}, s));
  EXPECT_FALSE(tp::divide_cell_by_plane(t, 0, Vec3(NAN, 0, 0), Vec3::UnitX(), 0, {}, s));
  EXPECT_EQ(s.rejected["div_bad_plane"], 2);
  EXPECT_TRUE(unchanged(t, s0));
}

TEST(TopologyMatrix, PlacementRefusals) {
  {  // I->H: all three side faces in the same direction from the edge (no triangle can be placed)
    PolyTissue p = five_cell(0.01);
    for (int i = 0; i < 3; ++i) {
      p.points[2 + i] = Vec3(1.0 + i, 0, 1);
      p.points[5 + i] = Vec3(1.0 + i, 0, -1);
    }
    Tissue t = Tissue::from_polys(p);
    const Snapshot s0(t);
    tp::OpStats s;
    EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));
    EXPECT_EQ(s.rejected["ih_degenerate_placement"], 1) << only_reason(s);
    EXPECT_TRUE(unchanged(t, s0));
  }
  {  // H->I: a triangle whose vertices are collinear has no normal
    Tissue t = Tissue::from_polys(five_cell(0.01));
    tp::OpStats s;
    ASSERT_TRUE(tp::edge_to_triangle(t, 0, 1, checked(), s));
    int tri = -1;
    for (int f = 0; f < t.topo.num_faces; ++f)
      if (t.topo.face_size(f) == 3 && t.topo.face_cell1[f] >= 0) tri = f;
    ASSERT_GE(tri, 0);
    const int* v = t.topo.face_vtx.data() + t.topo.face_ptr[tri];
    t.X.col(v[2]) = 0.5 * (t.X.col(v[0]) + t.X.col(v[1]));
    const Snapshot s0(t);
    EXPECT_FALSE(tp::triangle_to_edge(t, tri, checked(), s));
    EXPECT_EQ(s.rejected["hi_degenerate_placement"], 1) << only_reason(s);
    EXPECT_TRUE(unchanged(t, s0));
  }
}

// The operations' geometric refusals: the new triangle (I->H) or the new edge (H->I) placed far
// larger than the cells (new_length_factor huge) pokes through the neighbours. Without the I->H
// retry (ih_shrink_tries = 0) and with it: its smallest triangle, factor / 8, still pokes through
// at factor 1000 (side 6.25 against the cells' 1).
TEST(TopologyMatrix, GeometricRefusalsThroughOperations) {
  std::map<std::string, long> seen;
  for (auto [factor, tries] : {std::pair{4.0, 0}, {10.0, 0}, {30.0, 0}, {100.0, 0}, {1000.0, 3}}) {
    tp::ReconnectionParams p = checked();
    p.new_length_factor = factor;
    p.ih_shrink_tries = tries;
    p.dl_th = 0.05;
    Tissue t = Tissue::from_polys(five_cell(0.01));
    const Snapshot s0(t);
    tp::OpStats s;
    if (!tp::edge_to_triangle(t, 0, 1, p, s)) {
      EXPECT_TRUE(unchanged(t, s0));
    } else {
      EXPECT_TRUE(valid(t));
    }
    for (auto& [k, n] : s.rejected) seen[k] += n;
    // H->I with the huge new edge on the triangle made at the normal size
    Tissue u = Tissue::from_polys(five_cell(0.01));
    tp::OpStats s2;
    ASSERT_TRUE(tp::edge_to_triangle(u, 0, 1, checked(), s2));
    int tri = -1;
    for (int f = 0; f < u.topo.num_faces; ++f)
      if (u.topo.face_size(f) == 3 && u.topo.face_cell1[f] >= 0) tri = f;
    const Snapshot s1(u);
    if (!tp::triangle_to_edge(u, tri, p, s2)) {
      EXPECT_TRUE(unchanged(u, s1));
    } else {
      EXPECT_TRUE(valid(u));
    }
    for (auto& [k, n] : s2.rejected) seen[k] += n;
    if (tries > 0) {
      EXPECT_GT(s.rejected["ih_inverted_fan_tetrahedron"] + s.rejected["ih_folded_face"] +
                    s.rejected["ih_nonpositive_volume"],
                0)
          << "factor " << factor << " / 8 is still far larger than the cells";
    }
  }
  for (auto& [k, n] : seen) std::cout << "[geometric] " << k << " " << n << "\n";
  EXPECT_GT(seen["ih_inverted_fan_tetrahedron"] + seen["ih_folded_face"] + seen["ih_nonpositive_volume"], 0);
  EXPECT_GT(seen["hi_inverted_fan_tetrahedron"] + seen["hi_folded_face"] + seen["hi_nonpositive_volume"], 0);
}

namespace {
// An L-shaped prism cell: arms 3 x 1, height 1, its top and bottom in two convex pieces each (the
// bar with (1, 1) on its long edge, and the arm). Its volume centroid (1.1, 1.1, 0.5) lies in the
// notch, outside the cell, but every point of the corner cube [0, 1]^3 sees all of it.
PolyTissue l_prism() {
  const std::vector<Eigen::Vector2d> o = {{0, 0}, {3, 0}, {3, 1}, {1, 1}, {1, 3}, {0, 3}, {0, 1}};
  PolyTissue t;
  const int n = static_cast<int>(o.size());
  for (double z : {0.0, 1.0})
    for (auto& p : o) t.points.emplace_back(p.x(), p.y(), z);
  std::vector<std::vector<int>> faces;
  for (const std::vector<int>& l : {std::vector<int>{0, 1, 2, 3, 6}, std::vector<int>{6, 3, 4, 5}}) {
    std::vector<int> up, down;
    for (int v : l) up.push_back(v + n);
    faces.push_back(up);
    for (auto it = l.rbegin(); it != l.rend(); ++it) down.push_back(*it);
    faces.push_back(down);
  }
  for (int i = 0; i < n; ++i) faces.push_back({i, (i + 1) % n, (i + 1) % n + n, i + n});
  t.cells.push_back(faces);
  return t;
}
}  // namespace

// docs/topology.md, "A cell star-shaped from its kernel": a cell is valid when every fan
// tetrahedron is positive from its centroid or, failing that, from the centre of its kernel
// (tv::kernel_centre, an exact linear programme; the point then checked exactly).
TEST(TopologyMatrix, StarShapedFromItsKernelNotItsCentroid) {
  {  // the unit cube: its kernel is the cube, the largest ball in it has radius 1/2 at the centre
    const PolyTissue cube = build_cube();
    const Positions X = to_positions(cube.points);
    Vec3 p;
    double r = 0;
    ASSERT_TRUE(kernel_centre(loop_fan_triangles(cube.cells[0], X), p, r));
    EXPECT_NEAR(r, 0.5, 1e-12);
    EXPECT_NEAR((p - Vec3(0.5, 0.5, 0.5)).norm(), 0, 1e-12);
  }
  const PolyTissue L = l_prism();
  const Positions X = to_positions(L.points);
  const std::vector<td::Loop> l(L.cells[0].begin(), L.cells[0].end());
  const std::vector<FanTriangle> tris = loop_fan_triangles(l, X);
  double vol;
  Vec3 ctr;
  loops_volume(l, X, vol, ctr);
  EXPECT_NEAR(vol, 5.0, 1e-12);
  EXPECT_NEAR((ctr - Vec3(1.1, 1.1, 0.5)).norm(), 0, 1e-12);
  EXPECT_FALSE(sees_all_fan_triangles(tris, ctr)) << "the centroid is in the notch";
  // the kernel is the corner cube [0, 1]^3 (the walls x = 1 and y = 1 of the notch bound it)
  Vec3 p;
  double r = 0;
  ASSERT_TRUE(kernel_centre(tris, p, r));
  EXPECT_NEAR(r, 0.5, 1e-12);
  EXPECT_NEAR((p - Vec3(0.5, 0.5, 0.5)).norm(), 0, 1e-12);
  EXPECT_TRUE(sees_all_fan_triangles(tris, p, 1e-9));
  EXPECT_EQ(td::check_patch({l}, X), "");
  const Tissue t = Tissue::from_polys(L);
  EXPECT_TRUE(check_tissue(t).valid) << check_tissue(t).problems.front();
  // the U-shaped prism has no kernel (the notch's two walls face each other): still refused
  const PolyTissue U = u_prism(true);
  const Positions XU = to_positions(U.points);
  const std::vector<td::Loop> lu(U.cells[0].begin(), U.cells[0].end());
  EXPECT_FALSE(kernel_centre(loop_fan_triangles(lu, XU), p, r));
  EXPECT_EQ(td::check_patch({lu}, XU), "inverted_fan_tetrahedron");
  const ValidityReport ru = check_tissue(Tissue::from_polys(U));
  ASSERT_FALSE(ru.valid);
  EXPECT_NE(ru.problems.front().find("star-shaped from no other point"), std::string::npos) << ru.problems.front();
}

// Non-convex and many-faced cells: a U-shaped prism cut across both arms.
TEST(TopologyMatrix, NonConvexCellDivision) {
  tp::DivisionParams dp;
  dp.check_map = true;
  {  // one U-shaped top face: the plane y = 2 crosses it four times
    Tissue t = Tissue::from_polys(u_prism(false));
    const Snapshot s0(t);
    tp::OpStats s;
    EXPECT_FALSE(tp::divide_cell_by_plane(t, 0, Vec3(1.5, 2, 0.5), Vec3(0, 1, 0), 0, dp, s));
    EXPECT_EQ(s.rejected["div_face_cut_more_than_twice"], 1) << only_reason(s);
    EXPECT_TRUE(unchanged(t, s0));
  }
  {  // top and bottom in three convex pieces (16 faces): every face is cut at most twice, but
    // the + side is the two arm tips, so the septum is two loops
    Tissue t = Tissue::from_polys(u_prism(true));
    ASSERT_EQ(t.topo.cell_face_count(0), 16);
    const Snapshot s0(t);
    tp::OpStats s;
    EXPECT_FALSE(tp::divide_cell_by_plane(t, 0, Vec3(1.5, 2, 0.5), Vec3(0, 1, 0), 0, dp, s));
    EXPECT_EQ(s.rejected["div_septum_not_simple"], 1) << only_reason(s);
    EXPECT_TRUE(unchanged(t, s0));
    // across the bar and the left arm (x = 0.5): one septum, but the larger daughter is
    // still U-shaped, its centroid in the notch: refused by the fan test, tissue unchanged
    EXPECT_FALSE(tp::divide_cell_by_plane(t, 0, Vec3(0.5, 1.5, 0.5), Vec3(1, 0, 0), 0, dp, s));
    EXPECT_EQ(s.rejected["div_inverted_fan_tetrahedron"], 1) << only_reason(s);
    EXPECT_TRUE(unchanged(t, s0));
  }
}

// ---------------------------------------------------------------- at the surface

// An interior edge with one end on an aggregate's surface: one cap is the outside (a single
// virtual cap). I->H puts the new triangle on the surface; H->I of that surface triangle
// gives the edge back.
TEST(TopologyMatrix, AggregateSingleVirtualCapAndSurfaceTriangle) {
  // labelled as a monolayer's faces are: the surface Apical, the faces between cells Lateral, so
  // that the new surface triangle's kind is seen (docs/topology.md, "Face kinds at the surface")
  PolyTissue pt = build_aggregate(60, 3);
  {
    std::map<std::vector<int>, int> uses;
    for (const auto& cell : pt.cells)
      for (std::vector<int> l : cell) {
        std::sort(l.begin(), l.end());
        ++uses[l];
      }
    pt.kinds.clear();
    for (const auto& cell : pt.cells) {
      pt.kinds.emplace_back();
      for (std::vector<int> l : cell) {
        std::sort(l.begin(), l.end());
        pt.kinds.back().push_back(uses[l] == 1 ? FaceKind::Apical : FaceKind::Lateral);
      }
    }
  }
  Tissue t0 = Tissue::from_polys(pt);
  const Compiled& c = t0.topo;
  std::vector<char> surf(c.num_vertices, 0);
  for (int f = 0; f < c.num_faces; ++f)
    if (c.face_cell1[f] < 0)
      for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q) surf[c.face_vtx[q]] = 1;
  int tried = 0, done = 0;
  std::map<std::string, long> refused;
  for (int e = 0; e < c.num_edges() && done < 3; ++e) {
    const int a = c.edge_a[e], b = c.edge_b[e];
    if (surf[a] == surf[b]) continue;  // exactly one end on the surface
    // the edge itself is interior: 3 real cells around it
    bool interior = true;
    int nfaces = 0;
    for (int f = 0; f < c.num_faces; ++f)
      if (td::face_has_edge(c, f, a, b)) {
        ++nfaces;
        interior &= c.face_cell1[f] >= 0;
      }
    if (!interior || nfaces != 3) continue;
    ++tried;
    Tissue t = t0;
    const Vec3 m = 0.5 * (t.X.col(a) + t.X.col(b)), d = (t.X.col(b) - t.X.col(a)).normalized();
    t.X.col(a) = m - 0.01 * d;
    t.X.col(b) = m + 0.01 * d;
    if (!check_geometry(t.topo, t.X, geom(t)).valid) continue;
    const auto sig0 = signature(t.topo);
    const int nf_free0 = static_cast<int>(std::count(t.topo.face_cell1.begin(), t.topo.face_cell1.end(), -1));
    tp::OpStats s;
    if (!tp::edge_to_triangle(t, a, b, checked(), s)) {
      for (auto& [k, n] : s.rejected) refused[k] += n;
      continue;
    }
    ASSERT_TRUE(valid(t));
    // the new triangle is a free face (between the real cap and the outside)
    int tri = -1;
    for (int f = 0; f < t.topo.num_faces; ++f)
      if (t.topo.face_size(f) == 3 && t.topo.face_cell1[f] < 0)
        for (int q = t.topo.face_ptr[f]; q < t.topo.face_ptr[f + 1]; ++q)
          if (t.topo.face_vtx[q] == t.topo.num_vertices - 1) tri = f;
    ASSERT_GE(tri, 0) << "no surface triangle on the new vertex";
    // a face of the outer surface, labelled as the surface is (it used to get the real cap's
    // Lateral kind: an island in the apical surface)
    EXPECT_EQ(t.topo.face_kind[tri], FaceKind::Apical);
    EXPECT_EQ(static_cast<int>(std::count(t.topo.face_cell1.begin(), t.topo.face_cell1.end(), -1)),
              nf_free0 + 1);
    ASSERT_TRUE(tp::triangle_to_edge(t, tri, checked(), s)) << only_reason(s);
    EXPECT_TRUE(valid(t));
    EXPECT_EQ(signature(t.topo), sig0);
    ++done;
  }
  for (auto& [k, n] : refused) std::cout << "[single virtual cap] refused " << k << " " << n << "\n";
  EXPECT_GT(done, 0) << tried << " candidates tried";
}

// The sheet's rim: every edge with an end on the rim (a vertex of 2 cells). A rim vertex has
// 3 edges (2 cells and the outside around it), so Okuda's rewrite does not apply: every one
// is refused as not 3-valent and leaves the sheet unchanged.
TEST(TopologyMatrix, SheetRim) {
  Tissue t0 = Tissue::from_polys(build_sheet(40, 2));
  const Compiled& c = t0.topo;
  std::map<std::string, long> reasons;
  int rim_edges = 0, ok = 0;
  for (int e = 0; e < c.num_edges(); ++e) {
    const int a = c.edge_a[e], b = c.edge_b[e];
    if (c.vertex_cell_count[a] > 2 && c.vertex_cell_count[b] > 2) continue;
    ++rim_edges;
    Tissue t = t0;
    const Snapshot s0(t);
    tp::OpStats s;
    if (tp::edge_to_triangle(t, a, b, tp::ReconnectionParams{}, s)) {
      ++ok;
      EXPECT_TRUE(valid(t)) << "rim edge " << a << "-" << b;
    } else {
      EXPECT_TRUE(unchanged(t, s0)) << only_reason(s);
      for (auto& [k, n] : s.rejected) reasons[k] += n;
    }
    if (rim_edges >= (kSlowBuild ? 20 : 80)) break;
  }
  for (auto& [k, n] : reasons) std::cout << "[sheet rim] " << k << " " << n << "\n";
  ASSERT_GT(rim_edges, 0);
  EXPECT_EQ(ok, 0);
  EXPECT_EQ(reasons["ih_not_3_valent"], rim_edges);
  std::cout << "[sheet rim] " << rim_edges << " edges, " << ok << " done\n";
}

// ---------------------------------------------------------------- every builder, every mesh

namespace {
struct Sweep {
  std::map<std::string, long> reasons;
  long ih = 0, hi = 0, div = 0;
};

// Sampled I->H (random edges shrunk below the threshold), H->I (random triangles) and divisions
// (random cells); every refusal must leave the tissue untouched, every success must leave the
// cells it touched valid (exact tests), and the whole tissue is checked at the end.
void sweep(Tissue t, int ops, std::uint64_t seed, Sweep& out) {
  std::mt19937_64 rng(seed);
  tp::ReconnectionParams rp;
  tp::DivisionParams dp;
  for (int i = 0; i < ops; ++i) {
    const Snapshot s0(t);
    tp::OpStats s;
    bool ok = false;
    const int kind = static_cast<int>(rng() % 3);
    if (kind == 0) {
      const int e = static_cast<int>(rng() % t.topo.num_edges());
      const int a = t.topo.edge_a[e], b = t.topo.edge_b[e];
      const Vec3 m = 0.5 * (t.X.col(a) + t.X.col(b)), d = (t.X.col(b) - t.X.col(a)).normalized();
      const Vec3 xa = t.X.col(a), xb = t.X.col(b);
      t.X.col(a) = m - 0.015 * d;
      t.X.col(b) = m + 0.015 * d;
      // shrinking may already break a neighbour: then leave the edge as it was
      Geometry g;
      compute_geometry(t.topo, t.X, g);
      std::vector<int> cells;
      for (int j = 0; j < t.topo.num_cells; ++j)
        for (int q = t.topo.cellv_ptr[j]; q < t.topo.cellv_ptr[j + 1]; ++q)
          if (t.topo.cellv_idx[q] == a || t.topo.cellv_idx[q] == b) {
            cells.push_back(j);
            break;
          }
      if (!check_cells(t.topo, t.X, g, cells).valid) {
        t.X.col(a) = xa;
        t.X.col(b) = xb;
        continue;
      }
      const Snapshot s1(t);
      ok = tp::edge_to_triangle(t, a, b, rp, s);
      out.ih += ok;
      if (!ok) {
        ASSERT_TRUE(unchanged(t, s1)) << only_reason(s);
      }
    } else if (kind == 1) {
      std::vector<int> tris;
      for (int f = 0; f < t.topo.num_faces; ++f)
        if (t.topo.face_size(f) == 3) tris.push_back(f);
      if (tris.empty()) continue;
      ok = tp::triangle_to_edge(t, tris[rng() % tris.size()], rp, s);
      out.hi += ok;
      if (!ok) {
        ASSERT_TRUE(unchanged(t, s0)) << only_reason(s);
      }
    } else {
      ok = tp::divide_cell(t, static_cast<int>(rng() % t.topo.num_cells), 0.0, dp, s);
      out.div += ok;
      if (!ok) {
        ASSERT_TRUE(unchanged(t, s0)) << only_reason(s);
      }
    }
    for (auto& [k, n] : s.rejected) out.reasons[k] += n;
    if (ok) {
      Geometry g;
      compute_geometry(t.topo, t.X, g);
      ASSERT_TRUE(check_geometry(t.topo, t.X, g).valid)
          << "after operation " << i << " (kind " << kind << ")";
    }
  }
  ASSERT_TRUE(valid(t));
}
}  // namespace

TEST(TopologyMatrix, EveryBuilder) {
  const int n = kSlowBuild ? 30 : 60, ops = kSlowBuild ? 30 : 90;
  const std::vector<std::pair<std::string, PolyTissue>> tissues = {
      {"sheet", build_sheet(n, 5)}, {"vesicle", build_vesicle(n, 6)}, {"aggregate", build_aggregate(n, 7)}};
  std::map<std::string, long> all;
  for (const auto& [name, p] : tissues) {
    SCOPED_TRACE(name);
    Sweep s;
    // two sweep seeds: one random sweep of 90 operations reaches most reasons, not always all
    for (const unsigned sweep_seed : {99u, 100u}) sweep(Tissue::from_polys(p), ops, sweep_seed, s);
    for (auto& [k, v] : s.reasons) all[k] += v;
    std::cout << "[builder " << name << "] I->H " << s.ih << ", H->I " << s.hi << ", divisions " << s.div;
    for (auto& [k, v] : s.reasons) std::cout << " " << k << "=" << v;
    std::cout << "\n";
    EXPECT_GT(s.ih + s.hi + s.div, 0);
    EXPECT_GT(s.div, 0);
  }
  // Reasons these fixed seeds and sizes reach (Release sizes; the sanitizer build's smaller
  // sweep is not expected to reach all): each is thereby asserted through a real operation.
  if (!kSlowBuild) {
    for (const char* r : {"hi_side_face_triangle", "hi_inverted_fan_tetrahedron",
                          "ih_inverted_fan_tetrahedron", "ih_caps_share_face", "ih_two_virtual_cells",
                          "ih_caps_both_virtual", "hi_not_3_valent", "div_inverted_fan_tetrahedron"}) {
      EXPECT_GT(all[r], 0) << r;
    }
  }
}

TEST(TopologyMatrix, EveryMeshInMeshes) {
  const std::string dir = std::string(TV_SOURCE_DIR) + "/meshes";
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".obj") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 3u);
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    PolyTissue p = import_tissue(f);
    const bool big = p.num_cells() > 1000;
    if (big && kSlowBuild) continue;  // the sanitizer build: the 200-cell meshes only
    Tissue t = Tissue::from_polys(p, f);
    ASSERT_TRUE(valid(t));
    Sweep s;
    sweep(std::move(t), big ? 3 : 45, 17, s);
    std::cout << "[mesh " << std::filesystem::path(f).filename().string() << "] I->H " << s.ih << ", H->I "
              << s.hi << ", divisions " << s.div;
    for (auto& [k, v] : s.reasons) std::cout << " " << k << "=" << v;
    std::cout << "\n";
  }
}

// `deferred`: in one pass, a short edge whose cells an earlier I->H of the same pass changed waits
// (its compiled loops are stale) and is done by the next pass.
TEST(TopologyMatrix, DeferredInAPassThenDone) {
  // (the sanitizer build too: found early). The seeds' numbering: the pass order (by edge index)
  // decides which pair is found first, and this test was built around that pair: in the spatial
  // order the first pair found needs two passes, and then a veto (ih_caps_share_face) keeps it
  const Tissue t0 = Tissue::from_polys(build_aggregate(60, 3, CellOrder::Seeds));
  const Compiled& c = t0.topo;
  const tp::ReconnectionParams rp = checked();
  auto shrink = [](Tissue& t, int a, int b) {
    const Vec3 m = 0.5 * (t.X.col(a) + t.X.col(b)), d = (t.X.col(b) - t.X.col(a)).normalized();
    t.X.col(a) = m - 0.01 * d;
    t.X.col(b) = m + 0.01 * d;
  };
  auto short_edges = [&](const Tissue& t) {
    int n = 0;
    for (int e = 0; e < t.topo.num_edges(); ++e)
      n += (t.X.col(t.topo.edge_a[e]) - t.X.col(t.topo.edge_b[e])).norm() < rp.dl_th;
    return n;
  };
  ASSERT_EQ(short_edges(t0), 0) << "the search below assumes no short edge to start with";
  bool found = false;
  for (int e1 = 0; e1 < c.num_edges() && !found; ++e1) {
    const int a = c.edge_a[e1], b = c.edge_b[e1];
    // a second edge of a face around e1, touching neither end, later in the pass's order: its
    // site holds two of e1's side cells
    for (int e2 = e1 + 1; e2 < c.num_edges() && !found; ++e2) {
      const int u = c.edge_a[e2], w = c.edge_b[e2];
      if (u == a || u == b || w == a || w == b) continue;
      bool beside = false;
      for (int f = 0; f < c.num_faces && !beside; ++f)
        beside = td::face_has_edge(c, f, a, b) && td::face_has_edge(c, f, u, w);
      if (!beside) continue;
      Tissue t = t0;
      shrink(t, a, b);
      shrink(t, u, w);
      if (!check_geometry(t.topo, t.X, geom(t)).valid) continue;
      const tp::OpStats s = tp::reconnect_pass(t, rp);
      if (s.ih != 1 || s.deferred != 1) continue;
      found = true;
      EXPECT_TRUE(s.rejected.empty()) << only_reason(s);
      EXPECT_TRUE(valid(t));
      const tp::OpStats s2 = tp::reconnect_pass(t, rp);  // the deferred edge, now on fresh loops
      EXPECT_EQ(s2.deferred, 0);
      // (here by its sliver H->I: e1's triangle made its caps neighbours, ih_caps_share_face)
      EXPECT_EQ(s2.ih + s2.hi, 1) << "the deferred edge is done: " << only_reason(s2);
      EXPECT_TRUE(valid(t));
    }
  }
  EXPECT_TRUE(found) << "no pair of short edges gave a deferred I->H";
}

// I->H where one cell is both caps: the five-cell configuration without caps, and one C-shaped
// cell C that covers the top (at a), runs down outside the wedge S0 and covers the bottom (at
// b). Combinatorial veto: a cell would share the new triangle with itself.
TEST(TopologyMatrix, CapsSameCell) {
  PolyTissue p = five_cell(0.01, /*with_caps=*/false);
  std::vector<std::vector<int>> c;
  auto add_reversed = [&](std::vector<int> l) {
    std::reverse(l.begin(), l.end());
    c.push_back(l);
  };
  // the wedges' top and bottom triangles, and S0's outer quad (the face of a wedge holding
  // x_0 and x_1 only: vertices 2, 3 on top and 5, 6 below)
  for (const auto& cell : p.cells)
    for (const auto& l : cell) {
      std::set<int> s(l.begin(), l.end());
      const bool top = l.size() == 3 && s.count(0), bottom = l.size() == 3 && s.count(1);
      const bool outer0 = s == std::set<int>{2, 3, 5, 6};
      if (top || bottom || outer0) add_reversed(l);
    }
  ASSERT_EQ(c.size(), 7u);
  // close C with the loop of its unpaired directed edges, reversed
  std::map<int, int> next;
  std::set<std::pair<int, int>> directed;
  for (const auto& l : c)
    for (std::size_t i = 0; i < l.size(); ++i) directed.insert({l[i], l[(i + 1) % l.size()]});
  for (auto [u, w] : directed)
    if (!directed.count({w, u})) next[w] = u;
  std::vector<int> rest{next.begin()->first};
  while (next.count(rest.back()) && next[rest.back()] != rest.front() && rest.size() <= next.size())
    rest.push_back(next[rest.back()]);
  ASSERT_EQ(rest.size(), next.size());
  c.push_back(rest);
  p.cells.push_back(c);
  Tissue t = Tissue::from_polys(p);
  ASSERT_TRUE(t.net.check().ok());
  const Snapshot s0(t);
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));
  EXPECT_EQ(s.rejected["ih_caps_same_cell"], 1) << only_reason(s);
  EXPECT_TRUE(unchanged(t, s0));
}

// I->H where the outside is at both ends of the edge but not a cap alone at a: the five-cell
// configuration without caps, and a tetrahedron T' standing on the top triangle (a x_0 x_1) of
// the wedge S0 only. The faces around a-b are interior (S0, S1, S2); at a the slots beyond them
// are T' and the outside, at b the outside: one virtual cell in two slots.
TEST(TopologyMatrix, IHVirtualCellTwice) {
  PolyTissue p = five_cell(0.01, /*with_caps=*/false);
  const Vec3 a = p.points[0], x0 = p.points[2], x1 = p.points[3];
  const Vec3 centre = (a + x0 + x1) / 3.0;
  Vec3 n = (x0 - a).cross(x1 - a).normalized();
  if (n.z() < 0) n = -n;  // away from the wedges (they lie below their top triangles)
  p.points.push_back(centre + 0.3 * n);
  const int apex = static_cast<int>(p.points.size()) - 1;
  p.cells.push_back({{0, 2, 3}, {0, 2, apex}, {2, 3, apex}, {3, 0, apex}});
  orient_outward(p);
  Tissue t = Tissue::from_polys(p);
  ASSERT_TRUE(valid(t));
  const std::vector<int> comp = td::surface_components(t.topo);
  ASSERT_EQ(*std::max_element(comp.begin(), comp.end()), 0) << "one virtual cell expected";
  const Snapshot s0(t);
  tp::OpStats s;
  EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));
  EXPECT_EQ(s.rejected["ih_virtual_cell_twice"], 1) << only_reason(s);
  EXPECT_TRUE(unchanged(t, s0));
}

namespace {
// A closed shell with a lumen, made of 14 tetrahedra: the outer regular tetrahedron P_0..P_3
// and the inner one Q_i = -s P_i (Q_i sits under the outer face opposite P_i). Cells: 4 face
// tetrahedra (outer face i, Q_i), 6 edge tetrahedra (P_j P_k, Q_i Q_l for the two faces at the
// edge) and 4 vertex tetrahedra (P_j, the three Q_i, i != j). Free faces: the 4 outer faces
// (the outside) and the 4 inner faces (the lumen).
PolyTissue tetra_shell(double s) {
  PolyTissue t;
  const Vec3 P[4] = {Vec3(1, 1, 1), Vec3(1, -1, -1), Vec3(-1, 1, -1), Vec3(-1, -1, 1)};
  for (const Vec3& v : P) t.points.push_back(v);
  for (const Vec3& v : P) t.points.push_back(-s * v);
  auto tet = [&](int a, int b, int c, int d) {
    t.cells.push_back({{a, b, c}, {a, b, d}, {a, c, d}, {b, c, d}});
  };
  auto Q = [](int i) { return 4 + i; };
  for (int i = 0; i < 4; ++i) {
    std::vector<int> o;
    for (int j = 0; j < 4; ++j)
      if (j != i) o.push_back(j);
    tet(o[0], o[1], o[2], Q(i));        // face tetrahedron
    tet(i, Q(o[0]), Q(o[1]), Q(o[2]));  // vertex tetrahedron of P_i
  }
  for (int j = 0; j < 4; ++j)
    for (int k = j + 1; k < 4; ++k) {
      std::vector<int> il;
      for (int m = 0; m < 4; ++m)
        if (m != j && m != k) il.push_back(m);
      tet(j, k, Q(il[0]), Q(il[1]));  // edge tetrahedron
    }
  orient_outward(t);
  return t;
}
}  // namespace

// H->I of a triangle through the wall of a shell: the face (P_0 P_1 Q_2) between a face and an
// edge tetrahedron has two vertices on the outside and one on the lumen: two virtual cells.
TEST(TopologyMatrix, HITwoVirtualCells) {
  Tissue t = Tissue::from_polys(tetra_shell(0.3));
  ASSERT_TRUE(valid(t));
  const std::vector<int> comp = td::surface_components(t.topo);
  ASSERT_EQ(*std::max_element(comp.begin(), comp.end()), 1) << "outside and lumen expected";
  int tri = -1;
  for (int f = 0; f < t.topo.num_faces; ++f) {
    const int* v = t.topo.face_vtx.data() + t.topo.face_ptr[f];
    std::set<int> s(v, v + t.topo.face_size(f));
    if (s == std::set<int>{0, 1, 4 + 2}) tri = f;
  }
  ASSERT_GE(tri, 0);
  ASSERT_GE(t.topo.face_cell1[tri], 0);  // an interior face
  const Snapshot s0(t);
  tp::OpStats s;
  EXPECT_FALSE(tp::triangle_to_edge(t, tri, checked(), s));
  EXPECT_EQ(s.rejected["hi_two_virtual_cells"], 1) << only_reason(s);
  EXPECT_TRUE(unchanged(t, s0));
}

namespace {
// The free-face components as they were found before (d2e0f6c's surface_components): every
// free-face edge keyed and sorted, the faces of equal keys joined, ids in increasing face order.
std::vector<int> components_by_edge_sort(const Compiled& c) {
  std::vector<int> parent(c.num_faces);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x];
    return x;
  };
  std::vector<std::pair<std::pair<int, int>, int>> edge_face;
  for (int f = 0; f < c.num_faces; ++f) {
    if (c.face_cell1[f] >= 0) continue;
    const int b = c.face_ptr[f], n = c.face_size(f);
    for (int k = 0; k < n; ++k) {
      const int u = c.face_vtx[b + k], w = c.face_vtx[b + (k + 1) % n];
      edge_face.push_back({{std::min(u, w), std::max(u, w)}, f});
    }
  }
  std::sort(edge_face.begin(), edge_face.end());
  for (std::size_t i = 1; i < edge_face.size(); ++i)
    if (edge_face[i].first == edge_face[i - 1].first) parent[find(edge_face[i].second)] = find(edge_face[i - 1].second);
  std::vector<int> comp(c.num_faces, -1), id(c.num_faces, -1);
  int next = 0;
  for (int f = 0; f < c.num_faces; ++f) {
    if (c.face_cell1[f] >= 0) continue;
    const int r = find(f);
    if (id[r] < 0) id[r] = next++;
    comp[f] = id[r];
  }
  return comp;
}
}  // namespace

// surface_components finds the pairs of free faces through the vertex -> face index instead of
// a sort of all free-face edges; the components and their ids must be the same. Tissues: one
// surface (sheet: its whole boundary; aggregate), two (vesicle: outside and lumen; the shell),
// a tissue of two parts that touch nowhere (two blocks), and the shell after an I->H.
TEST(TopologyMatrix, SurfaceComponentsMatchTheEdgeSort) {
  PolyTissue two = build_block(2, 2, 2);
  const PolyTissue other = build_block(2, 1, 1);
  const int off = static_cast<int>(two.points.size());
  for (const Vec3& x : other.points) two.points.push_back(x + Vec3(10, 0, 0));
  for (auto cell : other.cells) {
    for (auto& loop : cell)
      for (int& v : loop) v += off;
    two.cells.push_back(cell);
  }
  two.kinds.clear();  // both blocks' kinds, or none: none (the importer's defaults)
  std::vector<std::pair<std::string, Tissue>> cases;
  cases.emplace_back("sheet", Tissue::from_polys(build_sheet(30, 2)));
  cases.emplace_back("vesicle", Tissue::from_polys(build_vesicle(60, 3)));
  cases.emplace_back("aggregate", Tissue::from_polys(build_aggregate(40, 4)));
  cases.emplace_back("shell", Tissue::from_polys(tetra_shell(0.3)));
  cases.emplace_back("two blocks", Tissue::from_polys(two));
  const std::map<std::string, int> expected_count = {{"sheet", 1}, {"vesicle", 2}, {"aggregate", 1},
                                                     {"shell", 2}, {"two blocks", 2}};
  for (auto& [name, t] : cases) {
    const std::vector<int> got = td::surface_components(t.topo);
    EXPECT_EQ(got, components_by_edge_sort(t.topo)) << name;
    EXPECT_EQ(*std::max_element(got.begin(), got.end()) + 1, expected_count.at(name)) << name;
    td::VertexFaces vf;
    vf.build(t.topo);
    EXPECT_EQ(td::surface_components(t.topo, vf), got) << name;
  }
}

// ---------------------------------------------------------------- the vertex-star invariant

namespace {
// Orients loops by combinatorics alone (no geometry): within each cell, faces that share an
// edge traverse it in opposite directions; a face shared by two cells is traversed oppositely
// by them. For the hand-made complexes below, whose cells need not be convex or even spheres.
void orient_combinatorially(PolyTissue& t) {
  auto has_directed = [](const std::vector<int>& l, int u, int w) {
    for (std::size_t i = 0; i < l.size(); ++i)
      if (l[i] == u && l[(i + 1) % l.size()] == w) return true;
    return false;
  };
  auto same_way = [&](const std::vector<int>& a,
                      const std::vector<int>& b) {  // a shared edge in one direction
    for (std::size_t i = 0; i < a.size(); ++i)
      if (has_directed(b, a[i], a[(i + 1) % a.size()])) return true;
    return false;
  };
  auto shares_edge = [&](const std::vector<int>& a, const std::vector<int>& b) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      const int u = a[i], w = a[(i + 1) % a.size()];
      if (has_directed(b, u, w) || has_directed(b, w, u)) return true;
    }
    return false;
  };
  for (auto& cell : t.cells) {
    std::vector<char> done(cell.size(), 0);
    std::vector<std::size_t> todo{0};
    done[0] = 1;
    while (!todo.empty()) {
      const std::size_t k = todo.back();
      todo.pop_back();
      for (std::size_t j = 0; j < cell.size(); ++j) {
        if (done[j] || !shares_edge(cell[k], cell[j])) continue;
        if (same_way(cell[k], cell[j])) std::reverse(cell[j].begin(), cell[j].end());
        done[j] = 1;
        todo.push_back(j);
      }
    }
  }
  auto key = [](std::vector<int> l) {
    std::sort(l.begin(), l.end());
    return l;
  };
  std::vector<char> done(t.cells.size(), 0);
  std::vector<std::size_t> todo{0};
  done[0] = 1;
  while (!todo.empty()) {
    const std::size_t j = todo.back();
    todo.pop_back();
    for (std::size_t k = 0; k < t.cells.size(); ++k) {
      if (done[k]) continue;
      for (const auto& a : t.cells[j])
        for (const auto& b : t.cells[k])
          if (!done[k] && key(a) == key(b)) {
            if (same_way(a, b))
              for (auto& l : t.cells[k]) std::reverse(l.begin(), l.end());
            done[k] = 1;
            todo.push_back(k);
          }
    }
  }
}

bool names(const std::vector<std::string>& problems, const std::string& name) {
  for (const auto& p : problems)
    if (p.find("[" + name + "]") != std::string::npos) return true;
  return false;
}
std::string joined(const std::vector<std::string>& problems) {
  std::string s;
  for (const auto& p : problems) s += p + "; ";
  return s;
}
int find_face(const Compiled& c, std::set<int> verts) {
  for (int f = 0; f < c.num_faces; ++f) {
    const int* v = c.face_vtx.data() + c.face_ptr[f];
    if (std::set<int>(v, v + c.face_size(f)) == verts) return f;
  }
  return -1;
}

// H->I precursor with the side cells not distinct: a triangle f = (P0 P1 P2) between T (apex A
// above) and B (apex A' below, its mirror image); T's and B's faces over each triangle edge are
// free (the outside is the side slot of all three edges), and at each P_k a cell X_k meets T and
// B along the two edges P_k-U_k and P_k-W_k only: its faces there share both edges (a digon).
// Every H->I check before side_cells_not_distinct passes (3 faces around each triangle edge, one
// side slot; 4 edges and 4 slots T, B, X_k, outside at each P_k).
PolyTissue side_cells_precursor() {
  PolyTissue t;
  auto P = [](int k) { return (k + 3) % 3; };
  auto U = [](int k) { return 3 + (k + 3) % 3; };
  auto W = [](int k) { return 6 + (k + 3) % 3; };
  const int A = 9, A2 = 10;
  for (double r : {1.0, 2.0, 2.0})
    for (int k = 0; k < 3; ++k) {
      const double th = 2 * M_PI * k / 3 + (t.points.size() < 3 ? 0.0 : t.points.size() < 6 ? -0.3 : 0.3);
      t.points.emplace_back(r * std::cos(th), r * std::sin(th), 0.0);
    }
  t.points.emplace_back(0, 0, 1);
  t.points.emplace_back(0, 0, -1);
  for (const int apex : {A, A2}) {  // T, then B
    std::vector<std::vector<int>> cell{{P(0), P(1), P(2)}};
    for (int k = 0; k < 3; ++k) {
      cell.push_back({P(k), P(k + 1), W(k + 1), apex, U(k)});
      cell.push_back({U(k), P(k), W(k), apex});
    }
    t.cells.push_back(cell);
  }
  for (int k = 0; k < 3; ++k)  // X_k
    t.cells.push_back({{U(k), P(k), W(k), A}, {U(k), P(k), W(k), A2}, {W(k), A, A2}, {U(k), A, A2}});
  orient_combinatorially(t);
  return t;
}

// I->H precursor with the cap not a fan of three faces: five_cell without S0 (the outside
// takes its place around a-b) and with a cap T' at a whose only faces at a share both edges
// a-x0 and a-x1 (a tetrahedron x0 x1 m1 m2 whose edge x0-x1 is bent through a). The outside
// then meets a in faces of S1, S2 and T' on both sides. Every I->H check before the cap's
// rewrite passes (3 faces around a-b, 4 edges and 4 slots at a and at b, caps T' and B).
PolyTissue cap_precursor() {
  PolyTissue five = five_cell(0.01);
  PolyTissue t;
  t.points = five.points;
  const int a = 0, x0 = 2, x1 = 3;
  t.points.push_back(0.5 * (five.points[x0] + five.points[x1]) + Vec3(0, 0, 0.5));
  t.points.push_back(0.5 * (five.points[x0] + five.points[x1]) + Vec3(0, 0, 0.8));
  const int m1 = static_cast<int>(t.points.size()) - 2, m2 = m1 + 1;
  for (int j : {1, 2, 4}) t.cells.push_back(five.cells[j]);  // S1, S2, B (oriented outward)
  t.cells.push_back({{x1, a, x0, m1}, {x0, a, x1, m2}, {m1, x0, m2}, {m2, x1, m1}});
  return t;
}

// H->I precursor with a face other than the triangle holding all three of its vertices: T and B
// share the triangle f = (P0 P1 P2) and the hexagon q = (P0 Z0 P1 Z1 P2 Z2); over each triangle
// edge P_k P_{k+1} the side cell S_k has a face with T (Z_{k-1} P_k P_{k+1} Z_{k+1}) and one with
// B (the same and W_k), which share both their edges at P_k and at P_{k+1}. (T and B are tori:
// two faces touching at three vertices.) Every H->I check before the rewrite passes (3 faces
// around each triangle edge, one side slot each, the three side cells distinct, 4 edges and 4
// slots at each P_k).
PolyTissue triangle_twice_precursor() {
  PolyTissue t;
  auto P = [](int k) { return (k + 3) % 3; };
  auto Z = [](int k) { return 3 + (k + 3) % 3; };
  auto W = [](int k) { return 6 + (k + 3) % 3; };
  auto C = [](int k) { return 9 + (k + 3) % 3; };
  const double rz[4][2] = {{1.0, 0.0}, {1.5, 0.0}, {2.0, -0.5}, {2.5, 0.5}};  // (radius, z): P, Z, W, C
  for (int g = 0; g < 4; ++g)
    for (int k = 0; k < 3; ++k) {
      const double th = 2 * M_PI * k / 3 + (g == 0 ? 0.0 : M_PI / 3);
      t.points.emplace_back(rz[g][0] * std::cos(th), rz[g][0] * std::sin(th), rz[g][1]);
    }
  const std::vector<int> f{P(0), P(1), P(2)}, q{P(0), Z(0), P(1), Z(1), P(2), Z(2)};
  std::vector<std::vector<int>> T{f, q, {Z(0), Z(1), Z(2)}}, B{f, q, {Z(1), W(0), Z(2), W(1), Z(0), W(2)}};
  for (int k = 0; k < 3; ++k) {
    const std::vector<int> g{Z(k - 1), P(k), P(k + 1), Z(k + 1)}, h{Z(k - 1), P(k), P(k + 1), Z(k + 1), W(k)};
    T.push_back(g);
    B.push_back(h);
    t.cells.push_back({g, h, {Z(k - 1), Z(k + 1), C(k)}, {Z(k + 1), W(k), C(k)}, {W(k), Z(k - 1), C(k)}});
  }
  t.cells.push_back(T);
  t.cells.push_back(B);
  orient_combinatorially(t);
  return t;
}
}  // namespace

// Every builder and the 200-cell meshes in meshes/ satisfy the invariant (the sweeps above check it
// after their operations through check_tissue, and so does the soak in test_topology.cpp).
TEST(TopologyMatrix, VertexStarHoldsOnEveryBuilderAndMesh) {
  const int n = kSlowBuild ? 30 : 200;
  for (const PolyTissue& p : {build_sheet(n, 1), build_vesicle(n, 1), build_aggregate(n, 1)}) {
    const Tissue t = Tissue::from_polys(p);
    EXPECT_EQ(joined(vertex_star_problems(t.topo)), "");
  }
  const std::string dir = std::string(TV_SOURCE_DIR) + "/meshes";
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".obj") continue;
    // (the 2000- and 4000-cell vesicles: `turingvertex check` reports them valid, not re-imported here)
    if (e.path().filename().string().find("_200.obj") == std::string::npos) continue;
    const PolyTissue p = import_tissue(e.path().string());
    EXPECT_EQ(joined(vertex_star_problems(Tissue::from_polys(p).topo)), "") << e.path();
  }
}

// The one exception: a division through an edge of four cells puts a vertex on it at which the
// cell opposite the mother keeps its two faces of that edge, which share both their edges at
// the new vertex. That vertex has 5 slots (the two daughters and three neighbours), and every
// operation refuses it (not_3_valent) before any rewrite.
TEST(TopologyMatrix, VertexStarDivisionDigonIsTheException) {
  Tissue t = Tissue::from_polys(build_block(3, 3, 1));
  // the centre cell's four vertical edges each have 4 cells around them: a horizontal plane
  // through its centre cuts all four
  tp::OpStats s;
  tp::DivisionParams dp;
  dp.check_map = true;
  const Vec3 ctr = geom(t).cell_centroid.col(4);
  ASSERT_TRUE(tp::divide_cell_by_plane(t, 4, ctr, Vec3::UnitZ(), 0, dp, s)) << only_reason(s);
  // find the digon: a cell with exactly two faces at some vertex
  const Compiled& c = t.topo;
  int digons = 0;
  for (int j = 0; j < c.num_cells; ++j) {
    std::map<int, int> faces_at;
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const int f = c.cell_face[p];
      for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q) ++faces_at[c.face_vtx[q]];
    }
    for (auto [v, k] : faces_at) digons += k == 2;
  }
  EXPECT_GT(digons, 0) << "no division digon made";
  EXPECT_EQ(joined(vertex_star_problems(c)), "");
  EXPECT_TRUE(valid(t));
}

// Tissues that break the invariant are refused by check_tissue (`turingvertex check`, the run's
// start and its full checks) by name.
TEST(TopologyMatrix, VertexStarViolationsAreRefusedByName) {
  {  // touching at one corner: the link of the corner is two spheres (the outside counts as
     // two surface components there, joined through no edge)
    const ValidityReport r = check_tissue(Tissue::from_polys(two_cubes(Vec3(1, 1, 1))));
    EXPECT_FALSE(r.valid);
    EXPECT_TRUE(names(r.problems, "vertex_star_not_ball")) << joined(r.problems);
  }
  {  // touching along one edge: the outside holds that edge in four faces
    const ValidityReport r = check_tissue(Tissue::from_polys(two_cubes(Vec3(1, 1, 0))));
    EXPECT_FALSE(r.valid);
    EXPECT_TRUE(names(r.problems, "vertex_star_edge")) << joined(r.problems);
  }
  {  // the three precursors below: each names its violation
    const auto a = vertex_star_problems(Tissue::from_polys(side_cells_precursor()).topo);
    EXPECT_TRUE(names(a, "vertex_star_digon")) << joined(a);
    EXPECT_TRUE(names(a, "vertex_star_split_fan")) << joined(a);
    EXPECT_TRUE(names(a, "vertex_star_not_ball")) << joined(a);
    const auto b = vertex_star_problems(Tissue::from_polys(cap_precursor()).topo);
    EXPECT_TRUE(names(b, "vertex_star_digon")) << joined(b);
    EXPECT_TRUE(names(b, "vertex_star_edge")) << joined(b);
    const auto c = vertex_star_problems(Tissue::from_polys(triangle_twice_precursor()).topo);
    EXPECT_TRUE(names(c, "vertex_star_digon")) << joined(c);
    EXPECT_FALSE(check_tissue(Tissue::from_polys(triangle_twice_precursor())).valid);
  }
}

// hi_side_cells_not_distinct is reached only past the invariant (docs/topology.md proves it
// cannot trip on a tissue that satisfies it).
TEST(TopologyMatrix, HISideCellsNotDistinctNeedsABrokenVertexStar) {
  Tissue t = Tissue::from_polys(side_cells_precursor());
  ASSERT_FALSE(vertex_star_problems(t.topo).empty());
  const int f = find_face(t.topo, {0, 1, 2});
  ASSERT_GE(f, 0);
  ASSERT_GE(t.topo.face_cell1[f], 0);
  const Snapshot s0(t);
  tp::OpStats s;
  EXPECT_FALSE(tp::triangle_to_edge(t, f, checked(), s));
  EXPECT_EQ(s.rejected["hi_side_cells_not_distinct"], 1) << only_reason(s);
  EXPECT_TRUE(unchanged(t, s0));
}

// inconsistent_neighbourhood of I->H (the cap's new p-p edges not one directed triangle) and of
// H->I (a face other than the triangle holding all three of its vertices), each reached only
// past the invariant.
TEST(TopologyMatrix, InconsistentNeighbourhoodNeedsABrokenVertexStar) {
  {
    Tissue t = Tissue::from_polys(cap_precursor());
    ASSERT_FALSE(vertex_star_problems(t.topo).empty());
    const Snapshot s0(t);
    tp::OpStats s;
    EXPECT_FALSE(tp::edge_to_triangle(t, 0, 1, checked(), s));
    EXPECT_EQ(s.rejected["ih_inconsistent_neighbourhood"], 1) << only_reason(s);
    EXPECT_TRUE(unchanged(t, s0));
  }
  {
    Tissue t = Tissue::from_polys(triangle_twice_precursor());
    ASSERT_FALSE(vertex_star_problems(t.topo).empty());
    const int f = find_face(t.topo, {0, 1, 2});
    ASSERT_GE(f, 0);
    const Snapshot s0(t);
    tp::OpStats s;
    EXPECT_FALSE(tp::triangle_to_edge(t, f, checked(), s));
    EXPECT_EQ(s.rejected["hi_inconsistent_neighbourhood"], 1) << only_reason(s);
    // (not `unchanged`: the map checker rejects T and B, tori, from the start)
    EXPECT_TRUE(t.X == s0.X && t.topology_version == s0.version && same_compiled(t.topo, s0.c));
  }
}
