// Reading back the VTU files turingvertex writes (tv::export_vtu): VTK XML UnstructuredGrid,
// ASCII, one VTK_POLYHEDRON (type 42) per cell with `faces`/`faceoffsets`, scalar cell data.
#pragma once
#include <string>

#include "geometry/io.h"

namespace tv {

struct VtuTissue {
  PolyTissue polys;   // points and per-cell outward face loops (no face kinds: VTU has none)
  CellFields fields;  // every one-component cell-data array, by name, #C values each
};

// Throws ReadError (missing file, not a VTK UnstructuredGrid, binary/appended data, a truncated
// or inconsistent array, a non-polyhedron cell) or InvalidInput (no cells, an index out of range,
// non-finite coordinates, a cell that cannot be oriented), each naming the file and what is wrong.
VtuTissue read_vtu(const std::string& path);

}  // namespace tv
