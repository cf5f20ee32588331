// One geometry pass over the compiled form, with Okuda's conventions (docs/model.md §2):
//  - face centre r_a = sum_l l_ab (r_a + r_b)/2 / sum_l l_ab (length-weighted edge midpoints)
//  - a face is the fan of triangles (r_alpha, r_a, r_b) over its edges
//  - face area = sum of fan triangle areas; face vector = sum of fan (r_a-r_alpha)x(r_b-r_alpha)/2
//  - cell volume = signed tetrahedra (origin, r_alpha, r_a, r_b) over its outward faces
#pragma once
#include <utility>

#include "geometry/compiled.h"

namespace tv {

struct Geometry {
  Eigen::Matrix3Xd face_centre;   // 3 x #F
  Eigen::Matrix3Xd face_vector;   // 3 x #F, area-weighted normal, outward from face_cell0
  Eigen::VectorXd face_area;      // #F
  Eigen::VectorXd face_volume;    // #F, (1/6) sum r_alpha.(r_a x r_b): the face's share of its cell0 volume
  Eigen::VectorXd cell_volume;    // #C
  Eigen::VectorXd cell_area;      // #C, surface s_j
  Eigen::Matrix3Xd cell_centroid; // 3 x #C, volume centroid

  // Sizes every array for nf faces and nc cells; allocates only when a size changes. Each array
  // on its own: GeometryCache::adopt_by_swap exchanges some arrays and not others.
  void resize(int nf, int nc) {
    if (face_centre.cols() != nf) face_centre.resize(3, nf);
    if (face_vector.cols() != nf) face_vector.resize(3, nf);
    if (face_area.size() != nf) face_area.resize(nf);
    if (face_volume.size() != nf) face_volume.resize(nf);
    if (cell_volume.size() != nc) cell_volume.resize(nc);
    if (cell_area.size() != nc) cell_area.resize(nc);
    if (cell_centroid.cols() != nc) cell_centroid.resize(3, nc);
  }
};

// The quantities a pass can compute (bits; a consumer asks for the ones it reads):
//  - kFaceGeometry: face_centre, face_vector, face_area, face_volume
//  - kCellGeometry: cell_volume, cell_area (needs the faces)
//  - kCellCentroids: cell_centroid (needs the faces and cells, and each face's first moment)
enum GeometryQuantity : unsigned {
  kFaceGeometry = 1u,
  kCellGeometry = 2u,
  kCellCentroids = 4u,
  kAllGeometry = kFaceGeometry | kCellGeometry | kCellCentroids,
};
// The quantities `what` depends on, included: a pass computes this closure.
inline unsigned geometry_closure(unsigned what) {
  if (what & kCellCentroids) what |= kCellGeometry;
  if (what & kCellGeometry) what |= kFaceGeometry;
  return what;
}

// Computes the quantities in `what` (closed under dependencies; default every quantity above)
// and leaves the others as they were. X is 3 x #V. Allocates only when sizes change. Each value
// does not depend on what else is computed. The one geometry pass: a tissue's GeometryCache
// (geometry/geometry_cache.h) calls it once per state.
void compute_geometry(const Compiled& c, const Positions& X, Geometry& g, unsigned what = kAllGeometry);
// Every quantity of compute_geometry for the listed cells and their faces only (the same
// arithmetic, so each value equals the full pass's bit for bit); g is sized for the whole tissue
// and its other entries are left as they were. The run's state check after a topology change
// (src/run/state_check.cpp): O(cells listed), not a pass over the tissue.
void compute_geometry_of_cells(const Compiled& c, const Positions& X, const std::vector<int>& cells,
                               Geometry& g);

// Okuda's face centre of a loop of n points, point(k) giving the k-th: the length-weighted
// mean of its edge midpoints, sum_k l_k (p_k + p_k+1)/2 / sum_k l_k; a loop of zero length
// falls back to its vertex mean. The one definition every pass uses. With `lengths` (n values)
// and `perimeter`, also the edge lengths l_k and their sum L it took (for a backward pass).
template <class Point>
inline Vec3 length_weighted_centre(int n, Point&& point, double* lengths = nullptr, double* perimeter = nullptr) {
  Vec3 acc = Vec3::Zero(), mean = Vec3::Zero();
  double L = 0;
  for (int k = 0; k < n; ++k) {
    const Vec3 ra = point(k);
    const Vec3 rb = point(k + 1 == n ? 0 : k + 1);
    const double l = (rb - ra).norm();
    if (lengths) lengths[k] = l;
    acc.noalias() += (0.5 * l) * (ra + rb);
    L += l;
    mean += ra;
  }
  if (perimeter) *perimeter = L;
  return L > 0 ? Vec3(acc / L) : Vec3(mean / n);
}

// Okuda's cell volume is a fan of tetrahedra: the edge (r_a, r_b) of a face with centre r_c
// spans, with the origin, a tetrahedron of signed volume r_c.(r_a x r_b)/6 and centroid
// (r_c + r_a + r_b)/4. Adds that volume to `volume` and its first moment to `moment`
// (loops_volume; compute_geometry takes the moments from here and a face's volume as
// r_c.(sum_k r_a x r_b)/6, the mechanics' forward pass's rounding).
inline double fan_tetrahedron_volume(const Vec3& rc, const Vec3& ra, const Vec3& rb) {
  return rc.dot(ra.cross(rb)) / 6.0;
}
inline void add_fan_tetrahedron(const Vec3& rc, const Vec3& ra, const Vec3& rb, double& volume, Vec3& moment) {
  const double v6 = fan_tetrahedron_volume(rc, ra, rb);
  volume += v6;
  moment += v6 * 0.25 * (rc + ra + rb);
}

// Face centre of one face of the compiled form (length_weighted_centre of its loop).
Vec3 face_centre(const Compiled& c, const Positions& X, int f);

// Volume and volume centroid of one closed cell given by its face loops (vertex ids into X,
// each loop outward): Okuda's fan with length-weighted face centres, like compute_geometry,
// taken about the cell's first vertex so that round-off stays relative to the cell (the
// centroid is 0 + that vertex when the volume is 0).
void loops_volume(const std::vector<std::vector<int>>& loops, const Positions& X, double& volume, Vec3& centroid);

// The apical and the basal face of a monolayer cell, -1 where the cell has no face of that
// label (with several, the last in the cell's face order).
std::pair<int, int> apical_basal_faces(const Compiled& c, int cell);

// Mean of a cell's distinct vertices.
Vec3 cell_vertex_mean(const Compiled& c, const Positions& X, int cell);

// Apico-basal axis of a monolayer cell: apical face centre - basal face centre.
// Returns zero when the cell lacks a labelled apical or basal face.
Vec3 apico_basal_axis(const Compiled& c, const Geometry& g, int cell);

// Outward unit normal of face f as seen from `cell` (flips for face_cell1).
Vec3 outward_normal(const Compiled& c, const Geometry& g, int f, int cell);

// Area shared by cells a and b (sum over their common faces); 0 if not neighbours.
double shared_face_area(const Compiled& c, const Geometry& g, int a, int b);

}  // namespace tv
