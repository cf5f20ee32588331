#include "geometry/validity.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "geometry/topology_detail.h"

namespace tv {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_3 P(const Vec3& v) { return K::Point_3(v.x(), v.y(), v.z()); }
}  // namespace

int exact_orientation(const Vec3& p, const Vec3& q, const Vec3& r, const Vec3& s) {
  // CGAL::orientation(p,q,r,s) is POSITIVE when s is on the positive side of (p,q,r),
  // i.e. det(q-p, r-p, s-p) > 0.
  const auto o = CGAL::orientation(P(p), P(q), P(r), P(s));
  return o == CGAL::POSITIVE ? 1 : (o == CGAL::NEGATIVE ? -1 : 0);
}

int exact_side_of_plane(const Vec3& o, const Vec3& n, const Vec3& x) {
  // Fast path with a forward error bound; exact rational arithmetic when the sign is unsure.
  const Vec3 d = x - o;
  const double v = n.dot(d);
  const double bound = 1e-14 * (n.cwiseAbs().dot(x.cwiseAbs() + o.cwiseAbs()));
  if (v > bound) return 1;
  if (v < -bound) return -1;
  using FT = CGAL::Exact_predicates_exact_constructions_kernel::FT;
  FT s = 0;
  for (int i = 0; i < 3; ++i) s += FT(n[i]) * (FT(x[i]) - FT(o[i]));
  const auto sg = CGAL::sign(s);
  return sg == CGAL::POSITIVE ? 1 : (sg == CGAL::NEGATIVE ? -1 : 0);
}

std::string face_problem(const Compiled& c, const Positions& X, const Geometry& g, int f) {
  const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
  bool all_collinear = true;
  const Vec3 p0 = X.col(c.face_vtx[b]);
  for (int k = 1; k + 1 < n && all_collinear; ++k)
    if (!CGAL::collinear(P(p0), P(X.col(c.face_vtx[b + k])), P(X.col(c.face_vtx[b + k + 1]))))
      all_collinear = false;
  if (all_collinear || !(g.face_area[f] > 0))
    return "face " + std::to_string(f) + " of cell " + std::to_string(c.face_cell0[f]) +
           " is degenerate (its vertices are collinear or coincide)";
  return "";
}

bool sees_all_fan_triangles(const std::vector<FanTriangle>& tris, const Vec3& p, double margin) {
  for (const FanTriangle& t : tris) {
    if (exact_orientation(p, t.rc, t.a, t.b) <= 0) return false;
    if (margin > 0) {
      const Vec3 u = t.rc - p, v = t.a - p, w = t.b - p;
      if (!(u.dot(v.cross(w)) > margin * u.norm() * v.norm() * w.norm())) return false;
    }
  }
  return true;
}

bool kernel_centre(const std::vector<FanTriangle>& tris, Vec3& p, double& radius) {
  if (tris.empty()) return false;
  // Coordinates relative to the triangles' mean corner (conditioning); variables x, y, z, r:
  // maximise r subject to n_i . x + r <= n_i . rc_i for each triangle's unit normal n_i
  // (pointing away from the inside: (p, rc, a, b) > 0 <=> n . p < n . rc), and r <= the
  // spread of the corners (bounded even when the constraints are not).
  Vec3 o = Vec3::Zero();
  double spread = 0;
  for (const FanTriangle& t : tris) o += t.rc;
  o /= static_cast<double>(tris.size());
  for (const FanTriangle& t : tris) spread = std::max(spread, (t.a - o).norm());
  if (!(spread > 0) || !std::isfinite(spread)) return false;
  CGAL::Quadratic_program<double> lp(CGAL::SMALLER, false, 0, false, 0);
  int row = 0;
  for (const FanTriangle& t : tris) {
    const Vec3 N = (t.a - t.rc).cross(t.b - t.rc);
    const double len = N.norm();
    if (!(len > 0) || !std::isfinite(len)) continue;  // a degenerate triangle: the exact check refuses it
    const Vec3 n = N / len;
    for (int d = 0; d < 3; ++d) lp.set_a(d, row, n[d]);
    lp.set_a(3, row, 1.0);
    lp.set_b(row, n.dot(t.rc - o));
    ++row;
  }
  lp.set_a(3, row, 1.0);
  lp.set_b(row, spread);
  lp.set_c(3, -1.0);
  const CGAL::Quadratic_program_solution<CGAL::Gmpzf> sol = CGAL::solve_linear_program(lp, CGAL::Gmpzf());
  if (!sol.is_optimal()) return false;
  double x[4];
  int i = 0;
  for (auto it = sol.variable_values_begin(); it != sol.variable_values_end() && i < 4; ++it) x[i++] = CGAL::to_double(*it);
  if (i != 4) return false;
  p = o + Vec3(x[0], x[1], x[2]);
  radius = x[3];
  return radius > 0 && p.allFinite();
}

std::vector<FanTriangle> loop_fan_triangles(const std::vector<std::vector<int>>& loops, const Positions& X) {
  std::vector<FanTriangle> out;
  for (const std::vector<int>& l : loops) {
    const int n = static_cast<int>(l.size());
    const Vec3 rc = length_weighted_centre(n, [&](int k) { return Vec3(X.col(l[k])); });
    for (int k = 0; k < n; ++k) out.push_back({rc, X.col(l[k]), X.col(l[(k + 1) % n])});
  }
  return out;
}

std::vector<FanTriangle> cell_fan_triangles(const Compiled& c, const Positions& X, const Geometry& g, int j) {
  std::vector<FanTriangle> out;
  for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
    const int f = c.cell_face[p];
    const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
    for (int k = 0; k < n; ++k) {
      Vec3 ra = X.col(c.face_vtx[b + k]), rb = X.col(c.face_vtx[b + (k + 1) % n]);
      if (c.cell_face_sign[p] < 0) std::swap(ra, rb);
      out.push_back({g.face_centre.col(f), ra, rb});
    }
  }
  return out;
}

std::string cell_problem(const Compiled& c, const Positions& X, const Geometry& g, int j, int* face) {
  if (face) *face = -1;
  if (!(g.cell_volume[j] > 0))
    return "cell " + std::to_string(j) + " is inverted (volume " + std::to_string(g.cell_volume[j]) + ")";
  const Vec3 ctr = g.cell_centroid.col(j);
  for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
    const int f = c.cell_face[p];
    const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
    const Vec3 rc = g.face_centre.col(f);
    for (int k = 0; k < n; ++k) {
      Vec3 ra = X.col(c.face_vtx[b + k]), rb = X.col(c.face_vtx[b + (k + 1) % n]);
      if (c.cell_face_sign[p] < 0) std::swap(ra, rb);
      if (exact_orientation(ctr, rc, ra, rb) <= 0) {
        // Not star-shaped from its centroid: a thin cell bent over a large face may still be
        // star-shaped from another point (then its surface is embedded all the same).
        const std::vector<FanTriangle> tris = cell_fan_triangles(c, X, g, j);
        Vec3 q;
        double r = 0;
        if (kernel_centre(tris, q, r) && sees_all_fan_triangles(tris, q)) return "";
        if (face) *face = f;
        return "cell " + std::to_string(j) + " has an inverted fan tetrahedron on face " + std::to_string(f) +
               " (exact orientation against its centroid, and it is star-shaped from no other point)";
      }
    }
  }
  return "";
}

ValidityReport check_cells(const Compiled& c, const Positions& X, const Geometry& g, const std::vector<int>& cells) {
  ValidityReport r;
  for (int j : cells) {
    int f = -1;
    std::string s = cell_problem(c, X, g, j, &f);
    if (s.empty()) continue;
    r.valid = false;
    ++r.inverted_cells;
    if (r.first_cell < 0) r.first_cell = j, r.first_face = f;
    if (r.problems.size() < 50) r.problems.push_back(std::move(s));
  }
  return r;
}

ValidityReport check_geometry(const Compiled& c, const Positions& X, const Geometry& g) {
  ValidityReport r;
  auto add = [&](std::string s) {
    r.valid = false;
    if (r.problems.size() < 50) r.problems.push_back(std::move(s));
  };
  for (int v = 0; v < X.cols(); ++v)
    if (!X.col(v).allFinite()) {
      add("vertex " + std::to_string(v) + " has a non-finite coordinate");
      return r;  // nothing else is meaningful
    }
  for (int f = 0; f < c.num_faces; ++f) {
    std::string s = face_problem(c, X, g, f);
    if (s.empty()) continue;
    ++r.degenerate_faces;
    if (r.first_cell < 0) r.first_cell = c.face_cell0[f], r.first_face = f;
    add(std::move(s));
  }
  for (int j = 0; j < c.num_cells; ++j) {
    int f = -1;
    std::string s = cell_problem(c, X, g, j, &f);
    if (s.empty()) continue;
    ++r.inverted_cells;
    if (r.first_cell < 0) r.first_cell = j, r.first_face = f;
    add(std::move(s));
  }
  return r;
}

namespace {
// One face at a vertex v: its two edges at v (v-x, v-y: v's loop neighbours) and its two slots.
struct StarFace {
  int f, x, y, s0, s1;
  bool has(int s) const { return s0 == s || s1 == s; }
};

std::string slot_name(int s) {
  return s >= 0 ? "cell " + std::to_string(s) : "the surface (component " + std::to_string(-1 - s) + ")";
}

// The faces of one slot at a vertex: how many fans they form (joined through shared edges at v).
int count_fans(const std::vector<StarFace>& at, const std::vector<int>& mine) {
  std::vector<int> fan(mine.size(), -1);
  int fans = 0;
  for (std::size_t i = 0; i < mine.size(); ++i) {
    if (fan[i] >= 0) continue;
    fan[i] = fans;
    for (bool grew = true; grew;) {  // a fan has a handful of faces: grow until stable
      grew = false;
      for (std::size_t j = 0; j < mine.size(); ++j) {
        if (fan[j] >= 0) continue;
        const StarFace& b = at[mine[j]];
        for (std::size_t k = 0; k < mine.size() && fan[j] < 0; ++k) {
          const StarFace& a = at[mine[k]];
          if (fan[k] == fans && (a.x == b.x || a.x == b.y || a.y == b.x || a.y == b.y))
            fan[j] = fans, grew = true;
        }
      }
    }
    ++fans;
  }
  return fans;
}

// The problems of one slot s at vertex v (its faces at v: `mine`, indices into `at`).
void slot_star_problems(int v, int s, const std::vector<StarFace>& at, const std::vector<int>& mine,
                        const std::vector<int>& nodes, std::size_t num_slots,
                        const std::function<void(std::string, const char*)>& add) {
  const std::string who = "vertex " + std::to_string(v) + ": " + slot_name(s);
  for (int x : nodes) {
    int n = 0;
    for (int i : mine) n += (at[i].x == x) + (at[i].y == x);
    if (n != 0 && n != 2)
      add(who + " holds the edge " + std::to_string(v) + "-" + std::to_string(x) + " in " +
              std::to_string(n) + " of its faces, not 2",
          "vertex_star_edge");
  }
  if (const int fans = count_fans(at, mine); fans > 1)
    add(who + " touches it in " + std::to_string(fans) + " separate fans of faces", "vertex_star_split_fan");
  if (num_slots >= 5) return;  // division's subdivided edge (docs/topology.md): refused by every operation
  for (std::size_t i = 0; i < mine.size(); ++i)
    for (std::size_t j = i + 1; j < mine.size(); ++j) {
      const StarFace &a = at[mine[i]], &b = at[mine[j]];
      if (std::minmax(a.x, a.y) == std::minmax(b.x, b.y))
        add(who + ": its faces " + std::to_string(a.f) + " and " + std::to_string(b.f) +
                " share both their edges at the vertex (to " + std::to_string(a.x) + " and " +
                std::to_string(a.y) + ") at a vertex of " + std::to_string(num_slots) + " cells and surfaces",
            "vertex_star_digon");
    }
}
}  // namespace

std::vector<std::string> vertex_star_problems(const Compiled& c, std::size_t max_problems) {
  std::vector<std::string> out;
  const auto add = [&](std::string what, const char* name) {
    if (out.size() < max_problems) out.push_back(std::move(what) + " [" + name + "]");
  };
  topo::detail::VertexFaces vf;
  vf.build(c);
  const std::vector<int> comp = topo::detail::surface_components(c, vf);
  std::vector<StarFace> at;       // the faces at v
  std::vector<int> slots, nodes;  // the distinct slots and edge ends at v
  std::vector<int> mine;
  for (int v = 0; v < c.num_vertices && out.size() < max_problems; ++v) {
    at.clear();
    slots.clear();
    nodes.clear();
    for (const int* it = vf.begin(v); it != vf.end(v); ++it) {
      const int f = *it, b = c.face_ptr[f], n = c.face_size(f);
      const int k = topo::detail::position_in_face(c, f, v);
      const auto [s0, s1] = topo::detail::face_slots(c, comp, f);
      at.push_back({f, c.face_vtx[b + (k + n - 1) % n], c.face_vtx[b + (k + 1) % n], s0, s1});
      slots.insert(slots.end(), {s0, s1});
      nodes.insert(nodes.end(), {at.back().x, at.back().y});
    }
    if (at.empty()) continue;  // an unused id
    for (auto* l : {&slots, &nodes}) {
      std::sort(l->begin(), l->end());
      l->erase(std::unique(l->begin(), l->end()), l->end());
    }
    for (int s : slots) {
      mine.clear();
      for (std::size_t i = 0; i < at.size(); ++i)
        if (at[i].has(s)) mine.push_back(static_cast<int>(i));
      slot_star_problems(v, s, at, mine, nodes, slots.size(), add);
    }
    const long chi =
        static_cast<long>(nodes.size()) - static_cast<long>(at.size()) + static_cast<long>(slots.size());
    if (chi != 2)
      add("vertex " + std::to_string(v) + ": its star is not a ball: " + std::to_string(nodes.size()) +
              " edges, " + std::to_string(at.size()) + " faces and " + std::to_string(slots.size()) +
              " cells and surfaces around it give a link of Euler characteristic " + std::to_string(chi) +
              ", not 2",
          "vertex_star_not_ball");
  }
  return out;
}

ValidityReport check_tissue(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  ValidityReport r = check_geometry(t.topo, t.X, g);
  const std::vector<std::string> star = vertex_star_problems(t.topo);
  if (!star.empty()) {
    r.valid = false;
    r.problems.insert(r.problems.begin(), star.begin(), star.end());
  }
  const MapReport m = t.net.check();
  if (!m.ok()) {
    r.valid = false;
    r.problems.insert(r.problems.begin(), m.problems.begin(), m.problems.end());
  }
  return r;
}

}  // namespace tv
