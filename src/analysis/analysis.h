// Analysis of a tissue state: activator spots and the local mean curvature of the outer surface.
#pragma once
#include <vector>

#include "geometry/geometry.h"

namespace tv::analysis {

struct Spots {
  int count = 0;
  std::vector<int> sizes;  // cells per spot, descending
  std::vector<int> label;  // per cell: spot index, or -1
};

// Connected components of the cells with concentration > threshold on the cell adjacency
// graph (cells sharing a face).
Spots find_spots(const Compiled& c, const std::vector<double>& conc, double threshold);

// Where the active cells (concentration > threshold) sit: inside the tissue (no face on the
// tissue surface: a 3D spot inside an aggregate) or on the rim of an open sheet (a surface face
// labelled lateral: the sheet's edge, not its apical or basal side). `rim` is -1 when no face of
// the tissue is labelled (an imported mesh), since the rim is then not known.
struct SpotPlacement {
  int active = 0;
  int interior = 0;
  int rim = 0;
  int cells = 0, cells_interior = 0, cells_rim = 0;  // the same over all cells (the baseline)
};
SpotPlacement spot_placement(const Compiled& c, const std::vector<double>& conc, double threshold);

// For a list of faces: per face (index into `faces`) the faces of the list sharing an edge with it.
std::vector<std::vector<int>> face_edge_neighbours(const Compiled& c, const std::vector<int>& faces);

// The faces of the tissue's outer surface: the apical faces (with the islands of other surface
// faces inside them that hold no basal face: mislabelled faces of older runs), or, when no face
// is labelled apical, the connected component of surface faces with the largest area.
std::vector<int> outer_surface_faces(const Compiled& c, const Geometry& g);

// Per-cell local mean curvature of the tissue's outer surface: the apical faces (or, when no
// face is labelled apical, the connected component of surface faces with the largest area —
// a vesicle's outer sphere rather than its lumen). The surface is sampled at the outer faces'
// centres (one node per cell); around each surface vertex with a complete ring the centres
// are fan-triangulated (the dual mesh), and the cotangent Laplacian gives
// H = -(1/2) (Delta x) . n with the face's outward n: positive where the surface bulges
// outward (a sphere of radius R gives +1/R), negative in dents. Cells on the rim of an open
// surface, and cells not on the outer surface, get 0.
std::vector<double> mean_curvature(const Compiled& c, const Positions& X, const Geometry& g);

}  // namespace tv::analysis
