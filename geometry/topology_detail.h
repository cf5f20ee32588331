// Internals shared by the topology operations (not part of the public API). Plain header.
#pragma once
#include <string>
#include <vector>

#include "geometry/topology.h"

namespace tv::topo::detail {

using Loop = std::vector<int>;

// The faces of one cell as outward loops, with their compiled face ids and kinds.
struct CellFaces {
  std::vector<Loop> loops;
  std::vector<int> faces;
  std::vector<FaceKind> kinds;
};
CellFaces cell_faces(const Compiled& c, int cell);

// vertex -> faces containing it (CSR).
struct VertexFaces {
  std::vector<int> ptr, idx;
  void build(const Compiled& c);
  const int* begin(int v) const { return idx.data() + ptr[v]; }
  const int* end(int v) const { return idx.data() + ptr[v + 1]; }
};

// Position of vertex v in face f's loop, or -1.
int position_in_face(const Compiled& c, int f, int v);
// True when u and w are consecutive (either order) in face f's loop.
bool face_has_edge(const Compiled& c, int f, int u, int w);

// Connected components of the free-face surface (faces joined through shared edges):
// comp[f] = -1 for an interior face, else the component id. Each component is one virtual cell.
std::vector<int> surface_components(const Compiled& c);
// The same with the vertex -> face index of c already built.
std::vector<int> surface_components(const Compiled& c, const VertexFaces& vf);

// A "slot" is a real cell (>= 0) or a virtual cell coded as -1 - component.
inline int virtual_code(int comp) { return -1 - comp; }
inline bool is_virtual(int slot) { return slot < 0; }
// The two slots of face f: (face_cell0, face_cell1 or the virtual cell of its component).
inline std::pair<int, int> face_slots(const Compiled& c, const std::vector<int>& comp, int f) {
  return {c.face_cell0[f], c.face_cell1[f] >= 0 ? c.face_cell1[f] : virtual_code(comp[f])};
}

// Local check of a patch of new cells (outward loops over vertex ids, positions X):
// combinatorial (loops of >= 3 distinct vertices; each cell closed, Euler characteristic 2,
// no two of its faces sharing two or more edges) and geometric with exact predicates
// (positive volume, every fan tetrahedron (centroid, face centre, a, b) positive, no face
// folded over itself). Returns "" when valid, else the reason.
std::string check_patch(const std::vector<std::vector<Loop>>& cells, const Positions& X);

// (a cell's volume from its loops: tv::loops_volume in geometry/geometry.h)

// Test-only hook: when true, apply_patch treats the full map check after the operation as
// failed, so that its undo path ("map_invalid_after") runs on a real operation. Only the
// tests set it (tests/test_topology_matrix.cpp); it is never true in a run.
inline bool test_fail_map_check = false;

// Runs replace_cells and, when asked, the full map checker; on any failure restores the old
// loops (undo) and returns the reason ("" on success). X must already hold new positions;
// the caller restores X when this fails.
std::string apply_patch(Tissue& t, const std::vector<int>& remove_sorted,
                        const std::vector<std::vector<Loop>>& add,
                        const std::vector<std::vector<FaceKind>>& add_kinds,
                        const std::vector<std::vector<Loop>>& old_loops,
                        const std::vector<std::vector<FaceKind>>& old_kinds, bool check_map,
                        std::vector<std::pair<int, int>>* moves = nullptr);

}  // namespace tv::topo::detail
