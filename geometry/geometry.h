// One geometry pass over the compiled form, with Okuda's conventions (docs/model.md §2):
//  - face centre r_a = sum_l l_ab (r_a + r_b)/2 / sum_l l_ab (length-weighted edge midpoints)
//  - a face is the fan of triangles (r_alpha, r_a, r_b) over its edges
//  - face area = sum of fan triangle areas; face vector = sum of fan (r_a-r_alpha)x(r_b-r_alpha)/2
//  - cell volume = signed tetrahedra (origin, r_alpha, r_a, r_b) over its outward faces
#pragma once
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

  // Sizes every array for nf faces and nc cells; allocates only when a size changes.
  void resize(int nf, int nc) {
    if (face_centre.cols() != nf) {
      face_centre.resize(3, nf);
      face_vector.resize(3, nf);
      face_area.resize(nf);
      face_volume.resize(nf);
    }
    if (cell_volume.size() != nc) {
      cell_volume.resize(nc);
      cell_area.resize(nc);
      cell_centroid.resize(3, nc);
    }
  }
};

// Computes every quantity above. X is 3 x #V. Allocates only when sizes change.
void compute_geometry(const Compiled& c, const Positions& X, Geometry& g);

// Okuda's face centre of a loop of n points, point(k) giving the k-th: the length-weighted
// mean of its edge midpoints, sum_k l_k (p_k + p_k+1)/2 / sum_k l_k; a loop of zero length
// falls back to its vertex mean. The one definition every pass uses.
template <class Point>
inline Vec3 length_weighted_centre(int n, Point&& point) {
  Vec3 acc = Vec3::Zero(), mean = Vec3::Zero();
  double L = 0;
  for (int k = 0; k < n; ++k) {
    const Vec3 ra = point(k);
    const Vec3 rb = point(k + 1 == n ? 0 : k + 1);
    const double l = (rb - ra).norm();
    acc.noalias() += (0.5 * l) * (ra + rb);
    L += l;
    mean += ra;
  }
  return L > 0 ? Vec3(acc / L) : Vec3(mean / n);
}

// Face centre of one face of the compiled form (length_weighted_centre of its loop).
Vec3 face_centre(const Compiled& c, const Positions& X, int f);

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
