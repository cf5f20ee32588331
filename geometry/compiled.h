// The compiled flat form of the cell network: every hot loop runs on this, never on darts.
// Brought up to date after each topology change (CellNetwork::update_compiled) from per-cell
// loops the network keeps current: only the changed cells are walked in the CGAL map, and only
// their entries are rebuilt (the others are copied block-wise, renumbered).
#pragma once
#include "geometry/types.h"

namespace tv {

struct Compiled {
  int num_vertices = 0;
  int num_faces = 0;
  int num_cells = 0;

  // Faces: vertex loops in CSR, face f = face_vtx[face_ptr[f] .. face_ptr[f+1]).
  // The loop is oriented outward from face_cell0[f]; face_cell1[f] is the cell on the
  // other side, or -1 when the face lies on the tissue surface.
  std::vector<int> face_ptr, face_vtx;
  std::vector<int> face_cell0, face_cell1;
  std::vector<FaceKind> face_kind;

  // Cell -> faces, with +1 where the stored loop is outward for this cell, -1 otherwise.
  std::vector<int> cell_ptr, cell_face;
  std::vector<std::int8_t> cell_face_sign;

  // Cell -> its distinct vertices (CSR), and the number of cells at each vertex (N_i).
  std::vector<int> cellv_ptr, cellv_idx;
  std::vector<int> vertex_cell_count;

  // Unique undirected edges (edge_a < edge_b), and the faces that have two cells.
  std::vector<int> edge_a, edge_b;
  std::vector<int> interior_faces;

  int face_size(int f) const { return face_ptr[f + 1] - face_ptr[f]; }
  int cell_face_count(int c) const { return cell_ptr[c + 1] - cell_ptr[c]; }
  int num_edges() const { return static_cast<int>(edge_a.size()); }
  bool is_surface_face(int f) const { return face_cell1[f] < 0; }
};

// Builds the flat form directly from polygon lists (faces matched by vertex sets).
// Used by the importer before a map exists and by tests as an independent reference;
// a simulation compiles from the map (CellNetwork::compile).
Compiled compile_polys(const PolyTissue& t);

// Finishes the derived arrays (cell vertices, N_i, edges, interior faces) from the
// face and cell-face arrays. Shared by both compile routes.
void finish_compiled(Compiled& c);
// The same with the unique undirected edge keys (geometry/edge_key.h) given in ascending order:
// the network keeps them current across topology changes, so a recompile sorts no edges.
void finish_compiled(Compiled& c, const std::vector<std::uint64_t>& sorted_edge_keys);
// Only the edges and the interior faces (CellNetwork::update_compiled patches the rest).
void finish_edges(Compiled& c, const std::vector<std::uint64_t>& sorted_edge_keys);
// Appends cell j's distinct vertices (first occurrence over its faces in order, as
// finish_compiled numbers them) to c.cellv_idx; `stamp` holds -1 or another cell's index at
// every vertex (j's is written). Used by finish_compiled and CellNetwork::update_compiled.
void append_cell_vertices(Compiled& c, int j, std::vector<int>& stamp);

}  // namespace tv
