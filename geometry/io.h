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
  // Files whose faces are all triangles (STL, glTF, 3MF, AMF, triangulated OBJ/PLY) get their
  // polygons back: see merge_triangles. Off: the triangles are the faces.
  bool merge_triangles = true;
  double coplanar_degrees = 30;  // two triangles of one face differ in normal by less than this
  bool obj_through_assimp = false;  // read .obj with assimp instead of the direct reader (tests)
};

// What the import did, for `check` and the run's log.
struct ImportInfo {
  std::string reader;    // "obj" (direct) | "assimp"
  std::string grouping;  // what a cell is in the file: "object (o)", "group (g)", "mesh", "node (mesh)"
  int cells_read = 0;
  int triangles_read = 0;    // > 0 when every face was a triangle and merging ran
  int triangles_merged = 0;  // triangles folded into polygons
};

// Reads a tissue file: .obj with the direct reader (linear time; the project's convention and
// common variants), any other format through assimp. Throws ReadError (missing, empty, not a mesh,
// an OBJ syntax error with its line) or InvalidInput (non-finite coordinates, open cells,
// non-manifold edges, a face in three cells, inverted or non-orientable cells, zero cells,
// triangles that cannot be matched), each naming the file and the cell/face.
PolyTissue import_tissue(const std::string& path, const ImportOptions& opt = {}, ImportInfo* info = nullptr);

// Triangle-only formats triangulate each cell's faces on their own. Merges, within each cell,
// edge-adjacent triangles that lie on the same neighbouring cell (the one other cell that holds
// all three vertices) or, on the outer surface, across an edge no other cell holds, and whose
// normals differ by less than max_angle_deg, back into one polygon (the patch's boundary loop;
// a patch must be a disc with no inner vertex, else its triangles are kept). Then every face on
// a neighbour must have its twin in that neighbour: else throws InvalidInput naming both cells.
// Returns the number of triangles merged.
int merge_triangles(PolyTissue& t, double max_angle_deg, const std::string& source);

// Orients each cell's loops consistently and outward (positive signed volume).
// Throws InvalidInput naming `source` and the cell when a cell cannot be oriented.
void orient_cells_outward(PolyTissue& t, const std::string& source);

// OBJ export: one `o cell_<id>` per cell, faces as outward polygons, full precision.
// Written to a temporary file, then renamed.
void export_obj(const std::string& path, const Compiled& c, const Positions& X,
                const std::vector<std::int64_t>* ids = nullptr);

// Writes through assimp's exporter, `format` as Assimp::Exporter names it ("stl", "stlb", "ply",
// "plyb", "gltf2", "glb2", "3mf", "obj", ...): one node and mesh per cell (`cell_<id>`), its
// faces outward, 32-bit coordinates; triangulated by assimp when `triangulate`. The cell
// `two_materials_cell` (>= 0) is split into two meshes with two materials under its node, as
// modelling tools do (tests). Throws ReadError when assimp fails.
void export_assimp(const std::string& path, const std::string& format, const Compiled& c, const Positions& X,
                   bool triangulate, const std::vector<std::int64_t>* ids = nullptr, int two_materials_cell = -1);
// assimp's export formats: "id .ext (description)".
std::vector<std::string> assimp_export_formats();

// Named per-cell scalar fields for VTU cell data.
using CellFields = std::vector<std::pair<std::string, std::vector<double>>>;

// How export_vtu writes (docs/outputs.md, tissue_NNNN.vtu).
struct VtuOptions {
  // false: binary, appended raw, zlib-compressed (vtkZLibDataCompressor, UInt64 headers): what
  // ParaView saves by default. true: every array as ASCII text (output.vtu_format = "ascii").
  bool ascii = false;
  // Stable cell ids, used for `neighbours` (else the cells' positions in the file), and the `parent` and `birth_t`
  // cell arrays, each written when given (#C values).
  const std::vector<std::int64_t>* ids = nullptr;
  const std::vector<std::int64_t>* parent = nullptr;
  const std::vector<double>* birth_t = nullptr;
};

// VTU export: VTK XML unstructured grid, one VTK_POLYHEDRON (42) per cell with faces and
// faceoffsets; cell data: `fields` (Float64), then `parent`, `birth_t` when given, then
// `neighbour_count` and `neighbours` (padded with -1 to the largest count); field data
// `volume_convention` = 1 (the fan around length-weighted face centres, model.md §2). Cells are
// written in ascending order of their vertex count (stable), which meshio 5 needs to read mixed
// polyhedra; the `id` array, not the position, follows a cell. Written to a temporary file, then
// renamed.
void export_vtu(const std::string& path, const Compiled& c, const Positions& X, const CellFields& fields,
                const VtuOptions& opt = {});

// Writes `content` to path atomically and durably: a temporary name in the same folder, fsync,
// rename onto the final name, fsync of the folder (a crash at any moment leaves the old file or
// the new one, never a part). A failure removes the temporary file, leaves the old file intact
// and throws WriteError "<path>: cannot write <what> (<step>: <reason>)". The one writer of
// summary.json, the CSV and VTU outputs, the scene copy and checkpoints (what = "the checkpoint").
void write_file_atomic(const std::string& path, const std::string& content, const std::string& what = "the file");

}  // namespace tv
