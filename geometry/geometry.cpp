#include "geometry/geometry.h"

#include <cmath>

namespace tv {

const char* face_kind_name(FaceKind k) {
  switch (k) {
    case FaceKind::Lateral: return "lateral";
    case FaceKind::Apical: return "apical";
    case FaceKind::Basal: return "basal";
    default: return "unknown";
  }
}

Vec3 face_centre(const Compiled& c, const Positions& X, int f) {
  const int* v = c.face_vtx.data() + c.face_ptr[f];
  return length_weighted_centre(c.face_ptr[f + 1] - c.face_ptr[f], [&](int k) { return Vec3(X.col(v[k])); });
}

namespace {

// One face of a pass: centre, vector, area, volume share and (centroids) first moment.
inline void face_pass(const Compiled& c, const Positions& X, int f, bool centroids, Geometry& g,
                      Eigen::Matrix3Xd& face_moment) {
  const int* fv = c.face_vtx.data();
  const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
  const Vec3 rc = length_weighted_centre(n, [&](int k) { return Vec3(X.col(fv[b + k])); });
  Vec3 vec = Vec3::Zero(), mom = Vec3::Zero(), rr = Vec3::Zero();
  double area = 0, unused = 0;
  for (int k = 0; k < n; ++k) {
    const Vec3 ra = X.col(fv[b + k]);
    const Vec3 rb = X.col(fv[b + (k + 1 == n ? 0 : k + 1)]);
    const Vec3 cr = (ra - rc).cross(rb - rc);
    vec += 0.5 * cr;
    area += 0.5 * cr.norm();
    rr += ra.cross(rb);
    if (centroids) add_fan_tetrahedron(rc, ra, rb, unused, mom);
  }
  g.face_centre.col(f) = rc;
  g.face_vector.col(f) = vec;
  g.face_area[f] = area;
  // sum_k rc.(ra x rb) / 6 as rc.(sum_k ra x rb) / 6: the mechanics' forward pass
  // (src/mechanics/energy.cpp) computes it so, and the two give the same bits, so that the
  // geometry cache can take the mechanics' pass instead of running its own (GeometryCache::adopt).
  g.face_volume[f] = rc.dot(rr) / 6.0;
  if (centroids) face_moment.col(f) = mom;
}

// One cell of a pass, from its faces' values.
inline void cell_pass(const Compiled& c, const Positions& X, int j, bool centroids, Geometry& g,
                      const Eigen::Matrix3Xd& face_moment) {
  double v = 0, s = 0;
  Vec3 m = Vec3::Zero();
  for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
    const int f = c.cell_face[p];
    const double sg = c.cell_face_sign[p];
    v += sg * g.face_volume[f];
    if (centroids) m += sg * face_moment.col(f);
    s += g.face_area[f];
  }
  g.cell_volume[j] = v;
  g.cell_area[j] = s;
  if (centroids) g.cell_centroid.col(j) = v != 0 ? Vec3(m / v) : cell_vertex_mean(c, X, j);
}

}  // namespace

void compute_geometry(const Compiled& c, const Positions& X, Geometry& g, unsigned what) {
  what = geometry_closure(what);
  if (!what) return;
  const int nf = c.num_faces, nc = c.num_cells;
  g.resize(nf, nc);
  const bool centroids = what & kCellCentroids;
  // Per-face first moment of the fan tetrahedra (origin, r_alpha, r_a, r_b), outward for cell0.
  // A per-thread scratch buffer, so that a pass allocates nothing once sizes are stable.
  thread_local Eigen::Matrix3Xd face_moment;
  if (centroids && face_moment.cols() != nf) face_moment.resize(3, nf);
  for (int f = 0; f < nf; ++f) face_pass(c, X, f, centroids, g, face_moment);
  if (!(what & kCellGeometry)) return;
  for (int j = 0; j < nc; ++j) cell_pass(c, X, j, centroids, g, face_moment);
}

void compute_geometry_of_cells(const Compiled& c, const Positions& X, const std::vector<int>& cells,
                               Geometry& g) {
  g.resize(c.num_faces, c.num_cells);
  thread_local Eigen::Matrix3Xd face_moment;
  if (face_moment.cols() < c.num_faces) face_moment.resize(3, c.num_faces);
  for (int j : cells)
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p)
      face_pass(c, X, c.cell_face[p], true, g, face_moment);
  for (int j : cells) cell_pass(c, X, j, true, g, face_moment);
}

void loops_volume(const std::vector<std::vector<int>>& loops, const Positions& X, double& volume, Vec3& centroid) {
  const Vec3 o = X.col(loops.front().front());  // local origin: keeps round-off relative to the cell
  double v = 0;
  Vec3 m = Vec3::Zero();
  for (const auto& l : loops) {
    const int n = static_cast<int>(l.size());
    const Vec3 rc = length_weighted_centre(n, [&](int k) { return Vec3(X.col(l[k])); }) - o;
    for (int k = 0; k < n; ++k)
      add_fan_tetrahedron(rc, Vec3(X.col(l[k]) - o), Vec3(X.col(l[k + 1 == n ? 0 : k + 1]) - o), v, m);
  }
  volume = v;
  centroid = (v != 0 ? Vec3(m / v) : Vec3::Zero()) + o;
}

std::pair<int, int> apical_basal_faces(const Compiled& c, int cell) {
  int ap = -1, ba = -1;
  for (int p = c.cell_ptr[cell]; p < c.cell_ptr[cell + 1]; ++p) {
    const int f = c.cell_face[p];
    if (c.face_kind[f] == FaceKind::Apical) ap = f;
    if (c.face_kind[f] == FaceKind::Basal) ba = f;
  }
  return {ap, ba};
}

Vec3 cell_vertex_mean(const Compiled& c, const Positions& X, int cell) {
  Vec3 m = Vec3::Zero();
  const int b = c.cellv_ptr[cell], e = c.cellv_ptr[cell + 1];
  for (int p = b; p < e; ++p) m += X.col(c.cellv_idx[p]);
  return e > b ? Vec3(m / (e - b)) : m;
}

Vec3 apico_basal_axis(const Compiled& c, const Geometry& g, int cell) {
  const auto [ap, ba] = apical_basal_faces(c, cell);
  if (ap < 0 || ba < 0) return Vec3::Zero();
  return g.face_centre.col(ap) - g.face_centre.col(ba);
}

Vec3 outward_normal(const Compiled& c, const Geometry& g, int f, int cell) {
  Vec3 n = g.face_vector.col(f);
  const double l = n.norm();
  if (l > 0) n /= l;
  return c.face_cell0[f] == cell ? n : Vec3(-n);
}

double shared_face_area(const Compiled& c, const Geometry& g, int a, int b) {
  double s = 0;
  for (int p = c.cell_ptr[a]; p < c.cell_ptr[a + 1]; ++p) {
    const int f = c.cell_face[p];
    const int other = c.face_cell0[f] == a ? c.face_cell1[f] : c.face_cell0[f];
    if (other == b) s += g.face_area[f];
  }
  return s;
}

}  // namespace tv
