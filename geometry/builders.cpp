// Relaxed Voronoi tissues: a monolayer sheet, a spherical vesicle and a 3D aggregate.
//
// All three follow the same recipe: draw random generators from std::mt19937_64 (with our own
// mapping to [0,1), so the output does not depend on the standard library), Lloyd-relax them a
// few times, take the Voronoi diagram, and emit one polygon loop per cell face. Voronoi vertices
// are identified by the sorted generator indices of their Delaunay simplex, so a vertex is shared
// by exactly the cells that meet there, and every vertex id, loop start and circumcentre is fixed
// by the generators alone (not by CGAL's internal storage order). Finally all points are scaled
// so that the mean Okuda cell volume (compute_geometry on compile_polys) is 1.
//
// Boundaries: the sheet and the aggregate are bounded by ghost generators, the real generators
// near the rim reflected across the disc / sphere (p -> p (2R - |p|)/|p|). The bisector of a
// generator and its ghost is the tangent line / plane at radius R, so the outer surface is a
// polygonal approximation of the circle / sphere, every real cell is bounded, and exactly n
// cells are kept (the ghost cells are dropped). A far ring / shell of extra ghosts makes sure no
// real generator is on the convex hull. The rim clusters of nearly coincident vertices this makes
// are cleaned up (single-cell rim vertices dropped in the sheet, ghost faces merged into one outer
// face in the aggregate), and generators around Voronoi edges far below the cell spacing are
// pulled together (pull_short_edges). See docs/builders.md.
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/Triangulation_3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <cstring>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <unordered_map>

#include "geometry/builders.h"
#include "geometry/compiled.h"
#include "geometry/geometry.h"
#include "geometry/random_stream.h"

namespace tv {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

// Uniform double in [0, 1) from the top 53 bits: the same sequence on every platform.
struct Rng {
  std::mt19937_64 gen;
  explicit Rng(std::mt19937_64 g) : gen(std::move(g)) {}
  double uniform() { return static_cast<double>(gen() >> 11) * 0x1.0p-53; }
};

void require_cells(int n, int minimum, const char* kind) {
  if (n < minimum)
    throw InvalidInput(std::string("build_") + kind + ": needs at least " + std::to_string(minimum) +
                       " cells, got " + std::to_string(n));
}

// Scales all points so that the mean Okuda cell volume is exactly 1.
void normalise_mean_volume(PolyTissue& t) {
  const Compiled c = compile_polys(t);
  Positions X(3, static_cast<Eigen::Index>(t.points.size()));
  for (std::size_t v = 0; v < t.points.size(); ++v) X.col(static_cast<Eigen::Index>(v)) = t.points[v];
  Geometry g;
  compute_geometry(c, X, g);
  const double mean = g.cell_volume.mean();
  if (!(mean > 0)) throw SimulationError("builder: non-positive mean cell volume " + std::to_string(mean));
  const double s = std::cbrt(1.0 / mean);
  for (auto& p : t.points) p *= s;
}

// Removes points no face uses and renumbers the loops (order of first use is by old id).
void drop_unused_points(PolyTissue& t) {
  std::vector<int> remap(t.points.size(), -1);
  for (const auto& c : t.cells)
    for (const auto& l : c)
      for (int v : l) remap[v] = 0;
  std::vector<Vec3> pts;
  for (std::size_t v = 0; v < remap.size(); ++v)
    if (remap[v] == 0) {
      remap[v] = static_cast<int>(pts.size());
      pts.push_back(t.points[v]);
    }
  t.points = std::move(pts);
  for (auto& c : t.cells)
    for (auto& l : c)
      for (int& v : l) v = remap[v];
}

// Rotates a loop so it starts at its smallest vertex id (a canonical form).
void canonical_start(std::vector<int>& loop) {
  std::rotate(loop.begin(), std::min_element(loop.begin(), loop.end()), loop.end());
}

// Relaxed Voronoi diagrams still have a few nearly degenerate vertices (four generators almost
// cocircular, five almost cospherical) joined by tiny edges, which would trip the reconnection
// threshold at the first step (docs/model.md: dl_th = 0.05) or the vertex welding of an OBJ round
// trip. A shorter Delaunay edge has a longer dual: for every edge shorter than `min_len`, pull
// the real generators of its dual simplex 10 % towards their centroid (by the mean pull when a
// generator is in several short edges). Returns false when no
// edge was short. `dual[i][k]` lists the generators of the Delaunay simplex dual to edge
// (loop[k], loop[k+1]) of face i (besides the cell's own generator, which `owner` gives).
template <class P>
bool pull_short_edges(std::vector<P>& pts, int n, const std::vector<std::vector<int>>& loops,
                      const std::vector<int>& owner, const std::vector<std::vector<std::vector<int>>>& dual,
                      const std::vector<P>& vertex, double min_len) {
  std::vector<P> shift(pts.size(), P::Zero());
  std::vector<int> pulls(pts.size(), 0);
  bool any = false;
  for (std::size_t i = 0; i < loops.size(); ++i) {
    const auto& l = loops[i];
    for (std::size_t k = 0; k < l.size(); ++k) {
      if ((vertex[l[k]] - vertex[l[(k + 1) % l.size()]]).norm() >= min_len) continue;
      std::vector<int> g{owner[i]};
      for (int x : dual[i][k])
        if (x != owner[i]) g.push_back(x);
      if (std::any_of(g.begin(), g.end(), [&](int x) { return x >= n; })) continue;  // rim edge
      P c = P::Zero();
      for (int x : g) c += pts[x];
      c /= static_cast<double>(g.size());
      for (int x : g) {
        shift[x] += 0.1 * (c - pts[x]);
        ++pulls[x];
      }
      any = true;
    }
  }
  // a generator in several short edges moves by the mean of its pulls, never more than 10 %
  for (int i = 0; i < n; ++i)
    if (pulls[i]) pts[i] += shift[i] / static_cast<double>(pulls[i]);
  return any;
}

// Maps Voronoi-vertex keys (sorted generator tuples) to dense ids in key order.
template <class Key>
std::map<Key, int> number_keys(const std::vector<std::vector<Key>>& loops) {
  std::map<Key, int> id;
  for (const auto& l : loops)
    for (const auto& k : l) id.emplace(k, 0);
  int next = 0;
  for (auto& [k, v] : id) v = next++;
  return id;
}

// Prism cells over polygons: `polys` are loops over base vertex ids, counter-clockwise seen
// from the apical side; base vertex k becomes basal vertex 2k (at `low[k]`) and apical vertex
// 2k+1 (at `high[k]`). Face kinds: apical, basal, then one lateral face per polygon edge.
PolyTissue extrude(const std::vector<std::vector<int>>& polys, const std::vector<Vec3>& low,
                   const std::vector<Vec3>& high) {
  PolyTissue t;
  t.points.resize(2 * low.size());
  for (std::size_t k = 0; k < low.size(); ++k) {
    t.points[2 * k] = low[k];
    t.points[2 * k + 1] = high[k];
  }
  for (const auto& poly : polys) {
    const int m = static_cast<int>(poly.size());
    std::vector<std::vector<int>> faces;
    std::vector<FaceKind> kinds;
    std::vector<int> top, bottom;
    for (int k = 0; k < m; ++k) top.push_back(2 * poly[k] + 1);
    for (int k = m - 1; k >= 0; --k) bottom.push_back(2 * poly[k]);
    canonical_start(top);
    canonical_start(bottom);
    faces.push_back(top);
    kinds.push_back(FaceKind::Apical);
    faces.push_back(bottom);
    kinds.push_back(FaceKind::Basal);
    for (int k = 0; k < m; ++k) {
      const int a = poly[k], b = poly[(k + 1) % m];
      std::vector<int> side{2 * a, 2 * b, 2 * b + 1, 2 * a + 1};
      canonical_start(side);
      faces.push_back(side);
      kinds.push_back(FaceKind::Lateral);
    }
    t.cells.push_back(std::move(faces));
    t.kinds.push_back(std::move(kinds));
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
// Sheet: 2D Voronoi in a disc.

using Vb2 = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Tds2 = CGAL::Triangulation_data_structure_2<Vb2>;
using DT2 = CGAL::Delaunay_triangulation_2<K, Tds2>;
using Key3 = std::array<int, 3>;

struct Voronoi2 {
  std::vector<std::vector<Key3>> loops;  // per real generator, CCW, Voronoi vertices by key
  std::vector<Eigen::Vector2d> centre;   // circumcentre of each key, indexed via `id`
  std::map<Key3, int> id;
  std::vector<std::vector<int>> loop_ids;  // loops as ids (id.at of each key, looked up once)
};

// Voronoi cells of the first n generators of `pts` (the rest are ghosts).
Voronoi2 voronoi_2d(const std::vector<Eigen::Vector2d>& pts, int n) {
  std::vector<std::pair<K::Point_2, int>> in;
  in.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) in.emplace_back(K::Point_2(pts[i].x(), pts[i].y()), static_cast<int>(i));
  DT2 dt;
  dt.insert(in.begin(), in.end());
  std::vector<DT2::Vertex_handle> vh(pts.size());
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) vh[v->info()] = v;
  Voronoi2 V;
  V.loops.resize(n);
  for (int i = 0; i < n; ++i) {
    if (vh[i] == DT2::Vertex_handle())
      throw SimulationError("build_sheet: generator " + std::to_string(i) + " was merged (duplicate point)");
    auto fc = dt.incident_faces(vh[i]), done = fc;
    do {
      if (dt.is_infinite(fc))
        throw SimulationError("build_sheet: generator " + std::to_string(i) + " lies on the hull (unbounded cell)");
      Key3 k{fc->vertex(0)->info(), fc->vertex(1)->info(), fc->vertex(2)->info()};
      std::sort(k.begin(), k.end());
      V.loops[i].push_back(k);
    } while (++fc != done);
  }
  V.id = number_keys(V.loops);
  V.centre.resize(V.id.size());
  for (const auto& [k, idx] : V.id) {
    const K::Point_2 c = CGAL::circumcenter(K::Point_2(pts[k[0]].x(), pts[k[0]].y()),
                                            K::Point_2(pts[k[1]].x(), pts[k[1]].y()),
                                            K::Point_2(pts[k[2]].x(), pts[k[2]].y()));
    V.centre[idx] = Eigen::Vector2d(c.x(), c.y());
  }
  V.loop_ids.resize(n);
  for (int i = 0; i < n; ++i)
    for (const auto& k : V.loops[i]) V.loop_ids[i].push_back(V.id.at(k));
  return V;
}

// Ghosts for a disc of radius R: reflections of the generators within `band` of the rim, plus a
// far ring so that no real generator is on the convex hull.
std::vector<Eigen::Vector2d> with_ghosts_2d(const std::vector<Eigen::Vector2d>& real, double R, double band) {
  std::vector<Eigen::Vector2d> all = real;
  for (const auto& p : real) {
    const double r = p.norm();
    if (r > R - band && r > 0) all.push_back(p * ((2 * R - r) / r));
  }
  // Far ring with slightly different radii: cocircular ghosts would make ties in the Delaunay
  // triangulation (coincident Voronoi vertices, zero-length edges) when a small tissue reaches them.
  const int ring = 16;
  for (int k = 0; k < ring; ++k) {
    const double th = 2 * M_PI * (k + 0.3) / ring, r = 4 * R * (1 + 0.013 * k);
    all.emplace_back(r * std::cos(th), r * std::sin(th));
  }
  return all;
}

double polygon_area_centroid(const std::vector<Eigen::Vector2d>& poly, Eigen::Vector2d& centroid) {
  double a = 0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  const std::size_t m = poly.size();
  for (std::size_t k = 0; k < m; ++k) {
    const auto& p = poly[k];
    const auto& q = poly[(k + 1) % m];
    const double cr = p.x() * q.y() - q.x() * p.y();
    a += cr;
    c += cr * (p + q);
  }
  a *= 0.5;
  centroid = a != 0 ? Eigen::Vector2d(c / (6 * a)) : poly[0];
  return a;
}

}  // namespace

namespace {
// Lloyd iterations of the sheet's generators in the disc of radius R (mirror ghosts in a band).
Voronoi2 sheet_lloyd(std::vector<Eigen::Vector2d>& pts, int n, double R, double band) {
  const int lloyd_iterations = 50;
  Voronoi2 V;
  for (int it = 0;; ++it) {
    V = voronoi_2d(with_ghosts_2d(pts, R, band), n);
    if (it == lloyd_iterations) break;
    for (int i = 0; i < n; ++i) {
      std::vector<Eigen::Vector2d> poly;
      for (int k : V.loop_ids[i]) poly.push_back(V.centre[k]);
      Eigen::Vector2d c;
      polygon_area_centroid(poly, c);
      // The rim tangent lines let a cell poke slightly past R at its corners; keep generators inside.
      const double r = c.norm();
      if (r > 0.999 * R) c *= 0.999 * R / r;
      pts[i] = c;
    }
  }
  return V;
}

// Rounds of pulling the generators of short Voronoi edges apart (pull_short_edges), up to 20.
void sheet_pull_short_edges(std::vector<Eigen::Vector2d>& pts, int n, double R, double band, Voronoi2& V) {
  for (int round = 0; round < 20; ++round) {
    std::vector<std::vector<int>> loops(n);
    std::vector<std::vector<std::vector<int>>> duals(n);
    std::vector<int> owner(n);
    for (int i = 0; i < n; ++i) {
      owner[i] = i;
      const auto& L = V.loops[i];
      for (std::size_t k = 0; k < L.size(); ++k) {
        loops[i].push_back(V.loop_ids[i][k]);
        const Key3& a = L[k];
        const Key3& b = L[(k + 1) % L.size()];
        std::vector<int> common;
        std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common));
        duals[i].push_back(common);
      }
    }
    if (!pull_short_edges(pts, n, loops, owner, duals, V.centre, 0.1)) break;
    for (auto& p : pts) {
      const double r = p.norm();
      if (r > 0.999 * R) p *= 0.999 * R / r;
    }
    V = voronoi_2d(with_ghosts_2d(pts, R, band), n);
  }
}

// The real cells' polygons (counter-clockwise, rim clusters dropped) and their total area.
std::vector<std::vector<int>> sheet_polygons(const Voronoi2& V, int n, double& total_area) {
  total_area = 0;
  std::vector<std::vector<int>> polys(n);
  for (int i = 0; i < n; ++i) {
    std::vector<Eigen::Vector2d> poly;
    for (int k : V.loop_ids[i]) {
      polys[i].push_back(k);
      poly.push_back(V.centre[k]);
    }
    Eigen::Vector2d c;
    const double a = polygon_area_centroid(poly, c);
    if (a < 0) std::reverse(polys[i].begin(), polys[i].end());
    total_area += std::abs(a);
    // The mirror ghosts put clusters of nearly coincident Voronoi vertices on the rim (p, q and
    // their ghosts are almost cocircular when p and q sit at the same depth): tiny edges. A vertex
    // with a single real generator belongs to this cell only, so dropping it is consistent; the
    // rim of the cell becomes the chord between its two vertices shared with rim neighbours.
    std::vector<int> kept;
    for (std::size_t k = 0; k < polys[i].size(); ++k) {
      const Key3& key = V.loops[i][a < 0 ? polys[i].size() - 1 - k : k];
      const int reals = static_cast<int>(std::count_if(key.begin(), key.end(), [&](int g) { return g < n; }));
      if (reals >= 2) kept.push_back(polys[i][k]);
    }
    if (kept.size() >= 3) polys[i] = std::move(kept);
  }
  return polys;
}
}  // namespace

PolyTissue build_sheet(int n, std::uint64_t seed, CellOrder order) {
  require_cells(n, 1, "sheet");
  Rng rng(rnd::stream(seed, "builder.sheet"));
  const double R = std::sqrt(n / M_PI);  // disc of area n: cells of area ~1 before scaling
  const double band = 3.0;                // ~3 cell diameters of generators get a ghost
  std::vector<Eigen::Vector2d> pts(n);
  for (auto& p : pts) {
    const double r = R * std::sqrt(rng.uniform()), th = 2 * M_PI * rng.uniform();
    p = Eigen::Vector2d(r * std::cos(th), r * std::sin(th));
  }
  Voronoi2 V = sheet_lloyd(pts, n, R, band);
  sheet_pull_short_edges(pts, n, R, band, V);
  double total_area = 0;
  const std::vector<std::vector<int>> polys = sheet_polygons(V, n, total_area);
  const double h = std::sqrt(total_area / n);  // roughly cuboidal cells
  std::vector<Vec3> low(V.centre.size()), high(V.centre.size());
  for (std::size_t k = 0; k < V.centre.size(); ++k) {
    low[k] = Vec3(V.centre[k].x(), V.centre[k].y(), 0.0);
    high[k] = Vec3(V.centre[k].x(), V.centre[k].y(), h);
  }
  PolyTissue t = extrude(polys, low, high);
  drop_unused_points(t);
  normalise_mean_volume(t);
  if (order == CellOrder::Spatial) order_spatially(t);
  return t;
}

// ---------------------------------------------------------------------------------------------
// Vesicle: spherical Voronoi as the dual of the convex hull of points on the unit sphere.

namespace {

struct SphereVoronoi {
  std::vector<std::vector<int>> loops;  // per generator, CCW seen from outside, vertex ids
  std::vector<std::vector<std::vector<int>>> across;  // generator across edge (k, k+1) of each loop
  std::vector<Vec3> vertex;             // unit vectors (circumcentres on the sphere)
};

using HullVb = CGAL::Triangulation_vertex_base_with_info_3<int, K>;
using HullTds = CGAL::Triangulation_data_structure_3<HullVb>;
using HullT3 = CGAL::Triangulation_3<K, HullTds>;

// The output depends on the hull's faces only (each a sorted generator triple and whether that
// order is outward), not on the order CGAL lists them in, so the same generators give the same
// diagram whatever the hull's storage order. One sort replaces ordered maps (100 Lloyd
// iterations at 100 000 cells made them a hot spot).
// The convex hull of the generators (points on the unit sphere, in convex position) as triangles
// of generator ids, oriented outward.
std::vector<std::array<int, 3>> outward_hull(const std::vector<Vec3>& pts) {
  const int n = static_cast<int>(pts.size());
  // The hull as the boundary of a plain (not Delaunay) triangulation: the points are in convex
  // position, so each insertion only extends the hull; CGAL's quickhull (convex_hull_3) spends
  // most of its time re-testing points against faces when every point is extreme (100 000
  // generators: ~1 s per Lloyd iteration). The hull of points in general position is unique,
  // so the faces are the same; they are oriented outward with the exact orientation predicate
  // against the generators' centroid, a point strictly inside the hull.
  std::vector<std::pair<K::Point_3, int>> in;
  in.reserve(n);
  Vec3 mean = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    in.emplace_back(K::Point_3(pts[i].x(), pts[i].y(), pts[i].z()), i);
    mean += pts[i];
  }
  mean /= n;
  HullT3 tr;
  tr.insert(in.begin(), in.end());
  if (static_cast<int>(tr.number_of_vertices()) != n) throw SimulationError("build_vesicle: two generators coincide");
  if (tr.dimension() < 3) throw SimulationError("build_vesicle: the generators are coplanar");
  std::vector<HullT3::Cell_handle> outer;
  tr.incident_cells(tr.infinite_vertex(), std::back_inserter(outer));
  const K::Point_3 inside(mean.x(), mean.y(), mean.z());
  std::vector<std::array<int, 3>> hull_faces;
  hull_faces.reserve(outer.size());
  std::vector<char> on_hull(n, 0);
  for (const auto& c : outer) {
    const int i = c->index(tr.infinite_vertex());
    std::array<int, 3> f{c->vertex((i + 1) & 3)->info(), c->vertex((i + 2) & 3)->info(), c->vertex((i + 3) & 3)->info()};
    auto P = [&](int g) { return in[g].first; };
    if (CGAL::orientation(P(f[0]), P(f[1]), P(f[2]), inside) == CGAL::POSITIVE) std::swap(f[1], f[2]);
    for (int g : f) on_hull[g] = 1;
    hull_faces.push_back(f);
  }
  const auto hull_vertices = std::count(on_hull.begin(), on_hull.end(), 1);
  if (hull_vertices != n)
    throw SimulationError("build_vesicle: only " + std::to_string(hull_vertices) + " of " + std::to_string(n) +
                          " generators are on the convex hull");
  return hull_faces;
}

// The hull kept between Lloyd iterations. The generators move little from one iteration to the
// next, so the previous hull's triangles, re-tested at the moved points and repaired by edge
// flips (Lawson), are almost always the new hull after a few flips: O(n) exact orientation tests
// instead of a full triangulation (whose point location dominated 100 000-cell vesicles). The
// result is accepted only with a certificate that it is the convex hull: every edge strictly
// convex (exact orientation predicate), every triangle seen counter-clockwise from the origin
// (exact), and the triangles' spherical areas summing to 4 pi (the radial projection covers the
// sphere once, so the surface is star-shaped around the origin and embedded). A closed surface
// that is star-shaped and strictly convex at every edge bounds a convex polyhedron, whose vertices
// are the generators: the hull, with no two adjacent triangles coplanar, hence unique. Anything
// else (a tie, a blocked flip, too many flips, a small tissue whose hull misses the origin) falls
// back to the full triangulation, so the faces are exactly those outward_hull gives.
class KeptHull {
 public:
  const std::vector<std::array<int, 3>>& faces() const { return tri_; }
  // Takes a hull (outward triangles over all n generators) and builds its adjacency.
  void reset(std::vector<std::array<int, 3>> faces, int n);
  // Re-triangulates for moved generators; false when the certificate fails (then call reset).
  bool repair(const std::vector<K::Point_3>& P);
  bool empty() const { return tri_.empty(); }

 private:
  bool flip_if_reflex(const std::vector<K::Point_3>& P, int t, int j, std::vector<std::array<int, 2>>& stack);
  bool adjacent(int c, int d) const;
  void relink(int x, int p, int q, int new_t);  // edge (p, q) of triangle x now borders new_t
  bool certified(const std::vector<K::Point_3>& P) const;
  std::vector<std::array<int, 3>> tri_;  // outward (counter-clockwise seen from outside)
  std::vector<std::array<int, 3>> nb_;   // nb_[t][j]: triangle across edge (tri_[t][j], tri_[t][j+1])
  std::vector<int> deg_, v2t_;           // vertex degree, one triangle holding the vertex
  long flips_ = 0;
};

void KeptHull::reset(std::vector<std::array<int, 3>> faces, int n) {
  tri_ = std::move(faces);
  const int nt = static_cast<int>(tri_.size());
  nb_.assign(nt, {-1, -1, -1});
  deg_.assign(n, 0);
  v2t_.assign(n, -1);
  std::vector<std::pair<std::uint64_t, int>> half(3 * static_cast<std::size_t>(nt));  // (a, b) -> 3 t + j
  auto key = [n](int a, int b) { return static_cast<std::uint64_t>(a) * static_cast<std::uint64_t>(n) + b; };
  for (int t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j) {
      half[3 * t + j] = {key(tri_[t][j], tri_[t][(j + 1) % 3]), 3 * t + j};
      ++deg_[tri_[t][j]];
      v2t_[tri_[t][j]] = t;
    }
  std::sort(half.begin(), half.end());
  for (int t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j) {
      const std::uint64_t rev = key(tri_[t][(j + 1) % 3], tri_[t][j]);
      auto it = std::lower_bound(half.begin(), half.end(), std::make_pair(rev, -1));
      if (it == half.end() || it->first != rev) throw SimulationError("build_vesicle: hull is not closed");
      nb_[t][j] = it->second / 3;
    }
}

bool KeptHull::adjacent(int c, int d) const {
  int x = v2t_[c];
  for (int guard = 0; guard <= deg_[c]; ++guard) {
    int i = 0;
    while (tri_[x][i] != c) ++i;
    if (tri_[x][(i + 1) % 3] == d) return true;
    x = nb_[x][i];  // across edge (c, next): the next triangle around c
    if (x == v2t_[c]) return false;
  }
  return true;  // a broken fan: treat as blocked
}

void KeptHull::relink(int x, int p, int q, int new_t) {
  for (int k = 0; k < 3; ++k)
    if (tri_[x][k] == p && tri_[x][(k + 1) % 3] == q) nb_[x][k] = new_t;
}

// Tests edge j of triangle t; flips it when reflex. False on a tie or a blocked flip.
bool KeptHull::flip_if_reflex(const std::vector<K::Point_3>& P, int t, int j,
                              std::vector<std::array<int, 2>>& stack) {
  const int a = tri_[t][j], b = tri_[t][(j + 1) % 3], c = tri_[t][(j + 2) % 3];
  const int u = nb_[t][j];
  int k = 0;
  while (k < 3 && tri_[u][k] != b) ++k;
  if (k == 3 || tri_[u][(k + 1) % 3] != a) return false;  // adjacency broken
  const int d = tri_[u][(k + 2) % 3];
  const CGAL::Orientation o = CGAL::orientation(P[a], P[b], P[c], P[d]);
  if (o == CGAL::NEGATIVE) return true;  // strictly convex
  if (o == CGAL::ZERO || c == d || deg_[a] <= 3 || deg_[b] <= 3 || adjacent(c, d)) return false;
  // quad a, d, b, c (counter-clockwise): diagonal a-b becomes d-c
  const int n_ad = nb_[u][(k + 1) % 3], n_db = nb_[u][(k + 2) % 3];
  const int n_bc = nb_[t][(j + 1) % 3], n_ca = nb_[t][(j + 2) % 3];
  tri_[t] = {a, d, c};
  nb_[t] = {n_ad, u, n_ca};
  tri_[u] = {d, b, c};
  nb_[u] = {n_db, n_bc, t};
  relink(n_ad, d, a, t);
  relink(n_bc, c, b, u);
  --deg_[a];
  --deg_[b];
  ++deg_[c];
  ++deg_[d];
  v2t_[a] = t;
  v2t_[b] = u;
  v2t_[c] = t;
  v2t_[d] = t;
  ++flips_;
  stack.push_back({t, 0});
  stack.push_back({t, 2});
  stack.push_back({u, 0});
  stack.push_back({u, 1});
  return true;
}

// The certificate besides the strictly convex edges (which repair leaves: every edge is tested
// after the last flip that touched one of its triangles, and a flipped reflex edge becomes convex
// under the same exact predicate): every triangle seen counter-clockwise from the origin, and a
// radial projection of degree 1 (spherical areas summing to 4 pi; the degree is an integer).
bool KeptHull::certified(const std::vector<K::Point_3>& P) const {
  const K::Point_3 origin(0, 0, 0);
  double area = 0;
  for (const auto& f : tri_) {
    const K::Point_3 &A = P[f[0]], &B = P[f[1]], &C = P[f[2]];
    if (CGAL::orientation(A, B, C, origin) != CGAL::NEGATIVE) return false;
    // spherical area of the radial projection (Van Oosterom & Strackee), in (0, 2 pi) when positive;
    // the generators are unit vectors up to rounding, far below the tolerance below
    const Vec3 a(A.x(), A.y(), A.z()), b(B.x(), B.y(), B.z()), c(C.x(), C.y(), C.z());
    area += 2 * std::atan2(a.dot(b.cross(c)), 1 + a.dot(b) + b.dot(c) + c.dot(a));
  }
  return std::abs(area - 4 * M_PI) < M_PI;
}

bool KeptHull::repair(const std::vector<K::Point_3>& P) {
  std::vector<std::array<int, 2>> stack;
  const int nt = static_cast<int>(tri_.size());
  stack.reserve(3 * static_cast<std::size_t>(nt));
  for (int t = nt - 1; t >= 0; --t)
    for (int j = 2; j >= 0; --j)
      if (nb_[t][j] > t) stack.push_back({t, j});
  const long max_flips = flips_ + 20L * nt + 100;
  while (!stack.empty()) {
    const auto [t, j] = stack.back();
    stack.pop_back();
    if (!flip_if_reflex(P, t, j, stack) || flips_ > max_flips) return false;
  }
  return certified(P);
}

// The Voronoi vertex of hull face `key` (sorted generators; `outward` when that order is
// counter-clockwise seen from outside): the hull's outward unit normal, the circumcentre on the
// sphere (also when a cell is larger than a hemisphere, i.e. the origin is outside the hull).
Vec3 sphere_vertex(const std::vector<Vec3>& pts, const Key3& k, bool outward) {
  Vec3 nrm = (pts[k[1]] - pts[k[0]]).cross(pts[k[2]] - pts[k[0]]);
  if (!outward) nrm = -nrm;
  return nrm.normalized();
}

// A hull face's sorted generators and whether that order is outward (an even permutation of
// the outward face v).
Key3 sorted_face(const std::array<int, 3>& v, bool& outward) {
  Key3 key = v;
  std::sort(key.begin(), key.end());
  outward =
      (key == Key3{v[0], v[1], v[2]}) || (key == Key3{v[1], v[2], v[0]}) || (key == Key3{v[2], v[0], v[1]});
  return key;
}

// The spherical Voronoi cells as flat arrays with vertices numbered by hull face: what a Lloyd
// iteration needs, without sphere_voronoi's per-loop allocations and its sort of the face keys
// (which only fixes the output's numbering). Each loop starts and runs as in sphere_voronoi (from
// the smallest neighbour, counter-clockwise seen from outside) and each vertex is sphere_vertex,
// so the Lloyd centroids are the same numbers in the same order.
struct FlatCells {
  std::vector<int> start;    // generator a's loop: face[start[a]] .. face[start[a + 1] - 1]
  std::vector<int> face;     // hull face ids
  std::vector<int> across;   // the generator across edge (k, k + 1) of the loop, beside `face`
  std::vector<Vec3> vertex;  // per hull face
};

void flat_cells(const std::vector<Vec3>& pts, const std::vector<std::array<int, 3>>& hull_faces,
                FlatCells& C) {
  const int n = static_cast<int>(pts.size());
  const int nf = static_cast<int>(hull_faces.size());
  C.vertex.resize(nf);
  C.start.assign(n + 1, 0);
  for (int f = 0; f < nf; ++f) {
    bool outward = false;
    const Key3 key = sorted_face(hull_faces[f], outward);
    C.vertex[f] = sphere_vertex(pts, key, outward);
    for (int g : hull_faces[f]) ++C.start[g + 1];
  }
  for (int a = 0; a < n; ++a) C.start[a + 1] += C.start[a];
  // around generator a, the outward triangle (a, b, c) links b -> c
  std::vector<std::array<int, 3>> link(3 * static_cast<std::size_t>(nf));  // (b, c, face), by a
  std::vector<int> fill(C.start.begin(), C.start.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int j = 0; j < 3; ++j) {
      const auto& v = hull_faces[f];
      link[fill[v[j]]++] = {v[(j + 1) % 3], v[(j + 2) % 3], f};
    }
  C.face.resize(link.size());
  C.across.resize(link.size());
  for (int a = 0; a < n; ++a) {
    const int s = C.start[a], m = C.start[a + 1] - s;
    const std::array<int, 3>* L = link.data() + s;
    int e = 0;
    for (int q = 1; q < m; ++q)
      if (L[q][0] < L[e][0]) e = q;
    const int first = e;
    for (int k = 0; k < m; ++k) {
      C.face[s + k] = L[e][2];
      C.across[s + k] = L[e][1];
      int nx = -1;
      for (int q = 0; q < m; ++q)
        if (L[q][0] == L[e][1]) nx = q;
      if (nx < 0 || (nx == first) != (k == m - 1))
        throw SimulationError("build_vesicle: hull fan at generator " + std::to_string(a) +
                              " is not a single cycle");
      e = nx;
    }
  }
}

// One Lloyd step: each generator to the area centroid of the planar fan (generator, v_k,
// v_k+1) of its cell, projected back to the sphere.
void lloyd_step(std::vector<Vec3>& pts, const FlatCells& C) {
  const int n = static_cast<int>(pts.size());
  for (int i = 0; i < n; ++i) {
    const int s = C.start[i], m = C.start[i + 1] - s;
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < m; ++k) {
      const Vec3& a = C.vertex[C.face[s + k]];
      const Vec3& b = C.vertex[C.face[s + (k + 1) % m]];
      const double area = 0.5 * (a - pts[i]).cross(b - pts[i]).norm();
      c += area * (pts[i] + a + b) / 3;
    }
    pts[i] = c.normalized();
  }
}

// The outward hull of the generators: the kept hull repaired for the moved points, or when
// that is not certified (or on the first call) the full triangulation (outward_hull).
const std::vector<std::array<int, 3>>& current_hull(const std::vector<Vec3>& pts, KeptHull& hull) {
  std::vector<K::Point_3> P;
  P.reserve(pts.size());
  for (const auto& p : pts) P.emplace_back(p.x(), p.y(), p.z());
  if (hull.empty() || !hull.repair(P)) hull.reset(outward_hull(pts), static_cast<int>(pts.size()));
  return hull.faces();
}

SphereVoronoi sphere_voronoi(const std::vector<Vec3>& pts, KeptHull& hull) {
  const int n = static_cast<int>(pts.size());
  const std::vector<std::array<int, 3>>& hull_faces = current_hull(pts, hull);
  const std::size_t nf = hull_faces.size();
  FlatCells C;
  flat_cells(pts, hull_faces, C);
  std::vector<Key3> keys(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    bool outward = false;
    keys[f] = sorted_face(hull_faces[f], outward);
  }
  // Voronoi vertex ids in the order of the sorted keys
  std::vector<int> order(nf), id(nf);
  for (std::size_t f = 0; f < nf; ++f) order[f] = static_cast<int>(f);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
  SphereVoronoi V;
  V.vertex.resize(nf);
  for (std::size_t t = 0; t < nf; ++t) {
    id[order[t]] = static_cast<int>(t);
    V.vertex[t] = C.vertex[order[t]];
  }
  V.loops.resize(n);
  V.across.resize(n);
  for (int a = 0; a < n; ++a)
    for (int q = C.start[a]; q < C.start[a + 1]; ++q) {
      V.loops[a].push_back(id[C.face[q]]);
      V.across[a].push_back({C.across[q]});
    }
  return V;
}

}  // namespace

PolyTissue build_vesicle(int n, std::uint64_t seed, CellOrder order) {
  require_cells(n, 4, "vesicle");
  Rng rng(rnd::stream(seed, "builder.vesicle"));
  std::vector<Vec3> pts(n);
  for (auto& p : pts) {  // uniform on the sphere (Archimedes: z uniform)
    const double z = 2 * rng.uniform() - 1, ph = 2 * M_PI * rng.uniform();
    const double s = std::sqrt(std::max(0.0, 1 - z * z));
    p = Vec3(s * std::cos(ph), s * std::sin(ph), z);
  }
  const int lloyd_iterations = 100;  // Lloyd converges slowly at long wavelengths: 30 leaves cell volumes in 0.66..1.39 at n = 4000, 100 in 0.79..1.25
  KeptHull hull;
  FlatCells cells;
  for (int it = 0; it < lloyd_iterations; ++it) {
    flat_cells(pts, current_hull(pts, hull), cells);
    lloyd_step(pts, cells);
  }
  SphereVoronoi V = sphere_voronoi(pts, hull);
  std::vector<int> owner(n);
  for (int i = 0; i < n; ++i) owner[i] = i;
  for (int round = 0; round < 20; ++round) {
    if (!pull_short_edges(pts, n, V.loops, owner, V.across, V.vertex, 0.1 * std::sqrt(4 * M_PI / n))) break;
    for (auto& p : pts) p.normalize();
    V = sphere_voronoi(pts, hull);
  }
  // Thickness ~ the side of a cell's apical patch, capped so the lumen stays open for tiny n.
  const double h = std::min(std::sqrt(4 * M_PI / n), 1.0);
  const double r_in = 1 - h / 2, r_out = 1 + h / 2;
  std::vector<Vec3> low(V.vertex.size()), high(V.vertex.size());
  for (std::size_t k = 0; k < V.vertex.size(); ++k) {
    low[k] = r_in * V.vertex[k];
    high[k] = r_out * V.vertex[k];
  }
  PolyTissue t = extrude(V.loops, low, high);
  normalise_mean_volume(t);
  if (order == CellOrder::Spatial) order_spatially(t);
  return t;
}

// ---------------------------------------------------------------------------------------------
// Aggregate: 3D Voronoi in a ball.

namespace {

using Vb3 = CGAL::Triangulation_vertex_base_with_info_3<int, K>;
using Cb3 = CGAL::Triangulation_cell_base_with_info_3<int, K, CGAL::Delaunay_triangulation_cell_base_3<K>>;
using Tds3 = CGAL::Triangulation_data_structure_3<Vb3, Cb3>;
using DT3 = CGAL::Delaunay_triangulation_3<K, Tds3>;
using Key4 = std::array<int, 4>;

struct Voronoi3 {
  // per real generator: its faces, each a loop of Voronoi vertex ids, outward from the cell
  std::vector<std::vector<std::vector<int>>> faces;
  std::vector<std::vector<int>> neighbour;  // generator across each face (>= n: a ghost)
  std::vector<Vec3> centre;                 // Voronoi vertex positions
  std::vector<int> reals;                   // number of real generators of each Voronoi vertex
  std::vector<Key4> keys;                   // sorted generators of each Voronoi vertex
};

Voronoi3 voronoi_3d(const std::vector<Vec3>& pts, int n) {
  std::vector<std::pair<K::Point_3, int>> in;
  in.reserve(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i)
    in.emplace_back(K::Point_3(pts[i].x(), pts[i].y(), pts[i].z()), static_cast<int>(i));
  DT3 dt;
  dt.insert(in.begin(), in.end());
  std::vector<DT3::Vertex_handle> vh(pts.size());
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) vh[v->info()] = v;
  // Voronoi vertex ids in the order of the sorted generator tuples of their tetrahedra, so they
  // do not depend on CGAL's storage order.
  std::vector<Key4> keys;
  std::vector<DT3::Cell_handle> cells;
  for (auto c = dt.finite_cells_begin(); c != dt.finite_cells_end(); ++c) {
    Key4 k{c->vertex(0)->info(), c->vertex(1)->info(), c->vertex(2)->info(), c->vertex(3)->info()};
    std::sort(k.begin(), k.end());
    c->info() = -1;
    if (k[0] >= n) continue;  // ghosts only
    keys.push_back(k);
    cells.push_back(c);
  }
  std::vector<int> order(keys.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return keys[a] < keys[b]; });
  Voronoi3 V;
  V.centre.resize(keys.size());
  V.reals.resize(keys.size());
  V.keys.resize(keys.size());
  auto P = [&](int j) { return K::Point_3(pts[j].x(), pts[j].y(), pts[j].z()); };
  for (std::size_t r = 0; r < order.size(); ++r) {
    const Key4& k = keys[order[r]];
    cells[order[r]]->info() = static_cast<int>(r);
    V.keys[r] = k;
    const K::Point_3 c = CGAL::circumcenter(P(k[0]), P(k[1]), P(k[2]), P(k[3]));
    V.centre[r] = Vec3(c.x(), c.y(), c.z());
    V.reals[r] = static_cast<int>(std::count_if(k.begin(), k.end(), [&](int g) { return g < n; }));
  }
  V.faces.resize(n);
  V.neighbour.resize(n);
  std::vector<std::pair<int, std::vector<int>>> cell_faces;  // (neighbour, loop) of one generator
  std::vector<DT3::Edge> edges;
  for (int i = 0; i < n; ++i) {
    if (vh[i] == DT3::Vertex_handle())
      throw SimulationError("build_aggregate: generator " + std::to_string(i) + " was merged (duplicate point)");
    edges.clear();
    dt.finite_incident_edges(vh[i], std::back_inserter(edges));
    cell_faces.clear();
    for (const auto& e : edges) {
      const auto va = e.first->vertex(e.second), vb = e.first->vertex(e.third);
      const int other = (va == vh[i] ? vb : va)->info();
      std::vector<int> loop;
      auto cc = dt.incident_cells(e), done = cc;
      do {
        if (dt.is_infinite(cc))
          throw SimulationError("build_aggregate: generator " + std::to_string(i) + " has an unbounded cell");
        loop.push_back(cc->info());
      } while (++cc != done);
      // outward from the generator: the loop's normal points away from it
      Vec3 newell = Vec3::Zero(), mean = Vec3::Zero();
      for (std::size_t k = 0; k < loop.size(); ++k) {
        newell += V.centre[loop[k]].cross(V.centre[loop[(k + 1) % loop.size()]]);
        mean += V.centre[loop[k]];
      }
      mean /= static_cast<double>(loop.size());
      if (newell.dot(mean - pts[i]) < 0) std::reverse(loop.begin(), loop.end());
      canonical_start(loop);
      cell_faces.emplace_back(other, std::move(loop));
    }
    // canonical face order: by neighbour generator
    std::sort(cell_faces.begin(), cell_faces.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [other, loop] : cell_faces) {
      V.faces[i].push_back(std::move(loop));
      V.neighbour[i].push_back(other);
    }
  }
  return V;
}

// A fixed pseudo-random unit vector per index (splitmix64), for the ghost tilt below.
Vec3 hashed_direction(std::uint64_t i) {
  auto mix = [](std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  const double u = static_cast<double>(mix(2 * i) >> 11) * 0x1.0p-53;
  const double w = static_cast<double>(mix(2 * i + 1) >> 11) * 0x1.0p-53;
  const double z = 2 * u - 1, s = std::sqrt(std::max(0.0, 1 - z * z)), ph = 2 * M_PI * w;
  return Vec3(s * std::cos(ph), s * std::sin(ph), z);
}

std::vector<Vec3> with_ghosts_3d(const std::vector<Vec3>& real, double R, double band) {
  std::vector<Vec3> all = real;
  for (std::size_t i = 0; i < real.size(); ++i) {
    const Vec3& p = real[i];
    const double r = p.norm();
    if (!(r > R - band && r > 0)) continue;
    // Mirror image across the sphere, nudged sideways by 5% of the generator's depth: two
    // generators at the same depth and their exact mirrors would be four coplanar, cocircular
    // points (a tie in the Delaunay triangulation whose circumcentre is undefined).
    const Vec3 rad = p / r;
    Vec3 side = hashed_direction(i);
    side -= side.dot(rad) * rad;
    const double sn = side.norm();
    if (sn > 0) side /= sn;
    all.push_back(rad * (2 * R - r) + 0.05 * (R - r) * side);
  }
  // Far shell: a golden-angle spiral with slightly different radii (no four cocircular, no five
  // cospherical ghosts, which would tie the Delaunay triangulation for small tissues).
  const int shell = 32;
  for (int k = 0; k < shell; ++k) {
    const double z = 1 - (2 * k + 1.0) / shell, s = std::sqrt(1 - z * z);
    const double ph = k * M_PI * (3 - std::sqrt(5.0)), r = 4 * R * (1 + 0.011 * k);
    all.emplace_back(r * s * std::cos(ph), r * s * std::sin(ph), r * z);
  }
  return all;
}

// Volume centroid of a Voronoi cell from fan tetrahedra (generator, face mean, a, b).
Vec3 cell_centroid(const Voronoi3& V, int i, const Vec3& g) {
  double vol = 0;
  Vec3 m = Vec3::Zero();
  for (const auto& loop : V.faces[i]) {
    Vec3 fc = Vec3::Zero();
    for (int k : loop) fc += V.centre[k];
    fc /= static_cast<double>(loop.size());
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const Vec3& a = V.centre[loop[k]];
      const Vec3& b = V.centre[loop[(k + 1) % loop.size()]];
      const double v = (fc - g).dot((a - g).cross(b - g)) / 6;
      vol += v;
      m += v * (g + fc + a + b) / 4;
    }
  }
  return vol > 0 ? Vec3(m / vol) : g;
}

// The mirror ghosts make the outer surface a cluster of nearly coincident Voronoi vertices
// wherever neighbouring generators sit at almost the same depth (p, q and their ghosts are
// almost cospherical), i.e. many tiny edges. We therefore replace each surface cell's ghost
// faces by one (non-planar) outer face through its vertices shared with at least two other real
// cells (3 real generators in the Delaunay tetrahedron), and drop the vertices in fewer cells from
// the faces between real cells. A vertex with 2 real generators is kept where dropping it would
// leave a face between two real cells with fewer than 3 vertices. Interior vertices (4 real
// generators) are untouched. Returns an empty list when a cell's ghost faces do not form a
// single disc (tiny tissues), in which case the caller keeps the ghost faces.
std::vector<std::vector<std::vector<int>>> merge_outer_faces(const std::vector<std::vector<std::vector<int>>>& raw,
                                                             const std::vector<std::vector<int>>& neighbour,
                                                             const std::vector<int>& reals, int n) {
  std::vector<char> keep(reals.size());
  for (std::size_t v = 0; v < reals.size(); ++v) keep[v] = reals[v] >= 3;
  for (int i = 0; i < n; ++i)
    for (std::size_t f = 0; f < raw[i].size(); ++f) {
      if (neighbour[i][f] >= n) continue;
      const auto& l = raw[i][f];
      if (std::count_if(l.begin(), l.end(), [&](int v) { return keep[v]; }) < 3)
        for (int v : l) keep[v] = keep[v] || reals[v] >= 2;
    }
  std::vector<std::vector<std::vector<int>>> out(n);
  for (int i = 0; i < n; ++i) {
    std::map<int, int> boundary_next;  // directed boundary edges of the ghost patch
    std::map<std::pair<int, int>, int> directed;
    bool has_ghost = false;
    for (std::size_t f = 0; f < raw[i].size(); ++f) {
      const auto& l = raw[i][f];
      if (neighbour[i][f] < n) {
        std::vector<int> kept;
        for (int v : l)
          if (keep[v]) kept.push_back(v);
        if (kept.size() < 3) return {};
        out[i].push_back(std::move(kept));
        continue;
      }
      has_ghost = true;
      for (std::size_t k = 0; k < l.size(); ++k) ++directed[{l[k], l[(k + 1) % l.size()]}];
    }
    if (!has_ghost) continue;
    for (const auto& [e, count] : directed) {
      if (count != 1) return {};
      if (directed.count({e.second, e.first})) continue;  // inside the patch
      if (!boundary_next.emplace(e.first, e.second).second) return {};  // patch not a disc
    }
    if (boundary_next.empty()) return {};
    std::vector<int> cycle;
    int v = boundary_next.begin()->first;
    for (std::size_t guard = 0; guard < boundary_next.size(); ++guard) {
      cycle.push_back(v);
      auto it = boundary_next.find(v);
      if (it == boundary_next.end()) return {};
      v = it->second;
      if (v == cycle.front()) break;
    }
    if (v != cycle.front() || cycle.size() != boundary_next.size()) return {};
    std::vector<int> outer;
    for (int w : cycle)
      if (keep[w]) outer.push_back(w);
    if (outer.size() < 3) return {};
    out[i].push_back(std::move(outer));
    if (out[i].size() < 4) return {};
  }
  return out;
}

}  // namespace

PolyTissue build_aggregate(int n, std::uint64_t seed, CellOrder order) {
  require_cells(n, 1, "aggregate");
  Rng rng(rnd::stream(seed, "builder.aggregate"));
  const double R = std::cbrt(3.0 * n / (4 * M_PI));  // ball of volume n: cells of volume ~1
  const double band = 3.0;
  std::vector<Vec3> pts;
  pts.reserve(n);
  while (static_cast<int>(pts.size()) < n) {  // rejection sampling in the cube
    const Vec3 p(R * (2 * rng.uniform() - 1), R * (2 * rng.uniform() - 1), R * (2 * rng.uniform() - 1));
    if (p.norm() < R) pts.push_back(p);
  }
  const int lloyd_iterations = 50;
  Voronoi3 V;
  for (int it = 0;; ++it) {
    V = voronoi_3d(with_ghosts_3d(pts, R, band), n);
    if (it == lloyd_iterations) break;
    for (int i = 0; i < n; ++i) {
      Vec3 c = cell_centroid(V, i, pts[i]);
      const double r = c.norm();
      if (r > 0.999 * R) c *= 0.999 * R / r;
      pts[i] = c;
    }
  }
  // Nearly degenerate vertices (five generators almost cospherical): see pull_short_edges.
  // Faces are the loops here; the dual of a Voronoi edge is the Delaunay triangle of the three
  // generators its two end vertices share.
  for (int round = 0; round < 20; ++round) {
    std::vector<std::vector<int>> loops;
    std::vector<int> owner;
    std::vector<std::vector<std::vector<int>>> duals;
    for (int i = 0; i < n; ++i)
      for (const auto& l : V.faces[i]) {
        loops.push_back(l);
        owner.push_back(i);
        duals.emplace_back();
        for (std::size_t k = 0; k < l.size(); ++k) {
          const Key4& x = V.keys[l[k]];
          const Key4& y = V.keys[l[(k + 1) % l.size()]];
          std::vector<int> common;
          std::set_intersection(x.begin(), x.end(), y.begin(), y.end(), std::back_inserter(common));
          duals.back().push_back(common);
        }
      }
    if (!pull_short_edges(pts, n, loops, owner, duals, V.centre, 0.07)) break;
    for (auto& p : pts) {
      const double r = p.norm();
      if (r > 0.999 * R) p *= 0.999 * R / r;
    }
    V = voronoi_3d(with_ghosts_3d(pts, R, band), n);
  }
  PolyTissue t;
  t.points = V.centre;
  const auto& raw = V.faces;
  const auto& reals = V.reals;
  t.cells = merge_outer_faces(raw, V.neighbour, reals, n);
  if (t.cells.empty()) t.cells = raw;  // tiny tissues: keep the plain ghost-bounded cells
  for (auto& c : t.cells)
    for (auto& l : c) canonical_start(l);
  for (const auto& c : t.cells) t.kinds.emplace_back(c.size(), FaceKind::Unknown);
  drop_unused_points(t);
  normalise_mean_volume(t);
  if (order == CellOrder::Spatial) order_spatially(t);
  return t;
}

// order_spatially (builders.h): cells along a space-filling (Morton, Z-order) curve through
// their centroids and
// the points in the order the cells' loops first use them, so that cells, faces and vertices
// close in index are close in space: a pass over a range of faces then touches a compact patch
// of vertices and cells (cache lines reused; two threads on two halves share only the halves'
// border). The random Voronoi seeds of sheet, vesicle and aggregate otherwise number cells in
// no spatial order (docs/performance.md, "Numbering"). Ties keep the old order.
void order_spatially(PolyTissue& t) {
  const std::size_t nc = t.cells.size();
  if (nc < 2) return;
  std::vector<Vec3> centre(nc, Vec3::Zero());
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (std::size_t j = 0; j < nc; ++j) {
    int n = 0;
    for (const auto& l : t.cells[j])
      for (int v : l) {
        centre[j] += t.points[v];
        ++n;
      }
    centre[j] /= std::max(n, 1);  // corner-weighted: any interior point serves
    lo = lo.cwiseMin(centre[j]);
    hi = hi.cwiseMax(centre[j]);
  }
  const Vec3 span = (hi - lo).cwiseMax(Vec3::Constant(1e-300));
  std::vector<std::uint64_t> key(nc);
  for (std::size_t j = 0; j < nc; ++j) {
    std::uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const auto q = static_cast<std::uint64_t>(std::clamp((centre[j][a] - lo[a]) / span[a], 0.0, 1.0) * 1048575.0);
      for (int b = 0; b < 20; ++b) k |= ((q >> b) & 1u) << (3 * b + a);
    }
    key[j] = k;
  }
  std::vector<int> order(nc);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  PolyTissue out;
  out.cells.reserve(nc);
  if (!t.kinds.empty()) out.kinds.reserve(nc);
  std::vector<int> remap(t.points.size(), -1);
  for (int j : order) {
    for (auto& l : t.cells[j])
      for (int& v : l) {
        if (remap[v] < 0) {
          remap[v] = static_cast<int>(out.points.size());
          out.points.push_back(t.points[v]);
        }
        v = remap[v];
      }
    out.cells.push_back(std::move(t.cells[j]));
    if (!t.kinds.empty()) out.kinds.push_back(std::move(t.kinds[j]));
  }
  t = std::move(out);
}

}  // namespace tv
