// Tissue files. Import goes through assimp (OBJ, PLY, OFF, STL-less polygon formats...):
// one group/object/mesh per cell, polygon faces, a shared face listed in both cells.
// Vertices are welded by position, faces matched across cells, each cell's faces oriented
// outward. Export writes OBJ in the same convention and VTU (VTK_POLYHEDRON) for ParaView.
#pragma once
#include <string>
#include <utility>

#include "geometry/compiled.h"

namespace tv {

struct ImportOptions {
  // Vertices closer than weld_tolerance * (bounding-box diagonal) are the same vertex.
  double weld_tolerance = 1e-6;
};

// Reads a tissue file. Throws ReadError (missing, empty, not a mesh) or InvalidInput
// (non-finite coordinates, open cells, non-manifold edges, a face in three cells,
// inverted or non-orientable cells, zero cells), each naming the file and the cell/face.
PolyTissue import_tissue(const std::string& path, const ImportOptions& opt = {});

// Orients each cell's loops consistently and outward (positive signed volume).
// Throws InvalidInput naming `source` and the cell when a cell cannot be oriented.
void orient_cells_outward(PolyTissue& t, const std::string& source);

// OBJ export: one `o cell_<id>` per cell, faces as outward polygons, full precision.
// Written to a temporary file, then renamed.
void export_obj(const std::string& path, const Compiled& c, const Positions& X,
                const std::vector<std::int64_t>* ids = nullptr);

// Named per-cell scalar fields for VTU cell data.
using CellFields = std::vector<std::pair<std::string, std::vector<double>>>;

// VTU export: VTK XML unstructured grid, one VTK_POLYHEDRON (42) per cell with faces and
// faceoffsets, cell data from `fields`. Written to a temporary file, then renamed.
void export_vtu(const std::string& path, const Compiled& c, const Positions& X, const CellFields& fields);

// Writes `content` to path atomically (temporary name in the same folder, then rename).
void write_file_atomic(const std::string& path, const std::string& content);

}  // namespace tv
