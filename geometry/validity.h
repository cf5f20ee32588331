// Validity of a tissue: the map invariants (CellNetwork::check) plus geometry checked with
// exact predicates (CGAL Exact_predicates_inexact_constructions_kernel): no degenerate face,
// every fan tetrahedron (cell centroid, face centre, a, b) positively oriented -- or, for a cell
// not star-shaped from its centroid, from the centre of its kernel (kernel_centre below) -- every
// cell volume positive, all coordinates finite.
#pragma once
#include "geometry/geometry.h"
#include "geometry/tissue.h"

namespace tv {

struct ValidityReport {
  bool valid = true;
  std::vector<std::string> problems;
  int inverted_cells = 0;
  int degenerate_faces = 0;
  int first_cell = -1, first_face = -1;  // the first problem's cell and face (-1: none, or not a face)
};

// Geometric checks only, on the compiled form (cells listed by index).
ValidityReport check_geometry(const Compiled& c, const Positions& X, const Geometry& g);

// The exact tests of one cell (positive volume, every fan tetrahedron positive from the
// centroid or else from the kernel's centre): "" when
// valid, else the problem; *face gets the offending face or -1. check_geometry runs this on
// every cell, the run's state check (src/run/state_check.h) on some.
std::string cell_problem(const Compiled& c, const Positions& X, const Geometry& g, int j, int* face = nullptr);
// The degenerate-face test of face f: "" or the problem.
std::string face_problem(const Compiled& c, const Positions& X, const Geometry& g, int f);
// cell_problem on the listed cells only.
ValidityReport check_cells(const Compiled& c, const Positions& X, const Geometry& g, const std::vector<int>& cells);

// The vertex-star invariant (docs/topology.md, "The vertex-star invariant"), combinatorial: at
// every vertex v, for every slot touching v (a cell, or a connected component of the tissue's
// surface, the outside or a lumen):
//   each edge v-x that the slot holds lies in exactly two of its faces      [vertex_star_edge]
//   its faces at v form one fan (joined through the edges at v)              [vertex_star_split_fan]
//   no two of them share both their edges at v, except at a vertex of >= 5
//   slots (the vertex a division puts on an edge of >= 4 cells)              [vertex_star_digon]
//   and #edges - #faces + #slots at v = 2 (the link of v is a sphere)        [vertex_star_not_ball]
// Returns the problems (each ends with its bracketed name), at most max_problems of them.
std::vector<std::string> vertex_star_problems(const Compiled& c, std::size_t max_problems = 50);

// Everything: map invariants + the vertex-star invariant + geometry.
ValidityReport check_tissue(const Tissue& t);

// ---- Star-shapedness (docs/topology.md, "The run's state check")
// One fan triangle of a cell: a face's centre rc and one of its edges (a, b), directed so that
// the tetrahedron (p, rc, a, b) is positive for a point p inside a cell star-shaped from p.
struct FanTriangle {
  Vec3 rc, a, b;
};

// A cell's fan triangles: from its outward loops (face centres as loops_volume computes them,
// the patch check's), or cell j of the compiled form (face centres from the geometry pass g,
// edges in the cell's outward direction, the state check's).
std::vector<FanTriangle> loop_fan_triangles(const std::vector<std::vector<int>>& loops, const Positions& X);
std::vector<FanTriangle> cell_fan_triangles(const Compiled& c, const Positions& X, const Geometry& g, int j);

// True when every fan tetrahedron (p, rc, a, b) is positive (exact); with margin > 0 also not
// nearly flat (relative volume > margin, the [E] margin of the patch check).
bool sees_all_fan_triangles(const std::vector<FanTriangle>& tris, const Vec3& p, double margin = 0);

// [E] The cell's kernel (the points from which it is star-shaped: on the inner side of every
// fan triangle's plane), for a cell whose centroid is not in it: the centre of the largest ball
// inside, by linear programming with CGAL's exact solver (CGAL/QP_functions.h), and that ball's
// radius. False when the kernel has no interior. The caller checks p exactly
// (sees_all_fan_triangles): the programme only proposes the point.
bool kernel_centre(const std::vector<FanTriangle>& tris, Vec3& p, double& radius);

// Exact orientation of the tetrahedron (p, q, r, s): +1 when det(q-p, r-p, s-p) > 0.
int exact_orientation(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s);

// Exact side of point x against the plane through `o` with normal `n`:
// +1 in front (n.(x-o) > 0), -1 behind, 0 on the plane. Exact for the double inputs.
int exact_side_of_plane(const Vec3& o, const Vec3& n, const Vec3& x);

}  // namespace tv
