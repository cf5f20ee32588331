#include "geometry/validity.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <cmath>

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
        if (face) *face = f;
        return "cell " + std::to_string(j) + " has an inverted fan tetrahedron on face " + std::to_string(f) +
               " (exact orientation against its centroid)";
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

ValidityReport check_tissue(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  ValidityReport r = check_geometry(t.topo, t.X, g);
  const MapReport m = t.net.check();
  if (!m.ok()) {
    r.valid = false;
    r.problems.insert(r.problems.begin(), m.problems.begin(), m.problems.end());
  }
  return r;
}

}  // namespace tv
