// Reading VTK unstructured grids of polyhedra into a tissue: the XML format (.vtu) as turingvertex,
// ParaView/VTK and meshio write it (ASCII, inline base64 binary, appended raw or base64, zlib
// compressed with UInt32 or UInt64 headers, either byte order, <InformationKey> blocks), and the
// legacy format (.vtk, ASCII or binary, versions 2.0 to 5.1) with VTK_POLYHEDRON (42) face streams.
#pragma once
#include <string>

#include "geometry/io.h"

namespace tv {

struct VtuTissue {
  PolyTissue polys;   // points and per-cell outward face loops (no face kinds: VTU has none)
  CellFields fields;  // every one-component numeric cell-data array, by name, #C values each
};

// Reads a .vtu file. Throws ReadError (missing file, not a VTK UnstructuredGrid, an unsupported
// encoding or compressor, a truncated or inconsistent array, corrupt compressed data, a
// non-polyhedron cell) or InvalidInput (no cells, an index out of range, non-finite coordinates, a
// cell that cannot be oriented), each naming the file and what is wrong.
VtuTissue read_vtu(const std::string& path);

// Reads a legacy .vtk file (DATASET UNSTRUCTURED_GRID of VTK_POLYHEDRON cells; CELL_DATA
// SCALARS and FIELD arrays become fields). Errors as read_vtu, naming the file and the line.
VtuTissue read_vtk_legacy(const std::string& path);

// True when `path` ends in .vtu or .vtk (any case): the files read_vtk_any takes.
bool is_vtk_path(const std::string& path);
// read_vtk_legacy for a file that starts "# vtk DataFile", else read_vtu.
VtuTissue read_vtk_any(const std::string& path);

}  // namespace tv
