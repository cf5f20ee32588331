// Loading a tissue for the command line: a checkpoint, or a mesh file through assimp
// (any format in the docs/interface.md convention).
#pragma once
#include <map>
#include <string>
#include <utility>

#include "geometry/io.h"
#include "geometry/tissue.h"

namespace tv {

// A mesh file's polygons: .vtu / .vtk (VTK XML or legacy, src/vtu_read.h), else import_tissue.
PolyTissue import_any(const std::string& path);

// Imports `path` and builds the network. Throws ReadError / InvalidInput naming the file.
Tissue load_tissue_file(const std::string& path);

// A tissue with whatever per-cell fields the file carries (a checkpoint's concentrations,
// a VTU's cell data). Named fields: "conc_<S>", "m_<S>", "volume", "v_eq", "id", ...
struct LoadedTissue {
  Tissue tissue;
  std::map<std::string, std::vector<double>> fields;
  std::string kind;  // "checkpoint" | "mesh" | "vtu"
};
LoadedTissue load_any(const std::string& path, ImportInfo* info = nullptr);

// Multiplies every position by `scale` (tissue.scale, check --scale). Throws InvalidInput
// when scale is not finite and positive.
void scale_tissue(Tissue& t, double scale, const std::string& source);

// The model's length unit is v_ref^(1/3): a mean cell volume outside [0.1, 10] v_ref (a tissue
// in micrometres, say) makes every time step wrong by orders of magnitude. Returns a warning
// naming the factor (v_ref / mean)^(1/3) that fixes it, or "" when the mean is within range.
std::string volume_scale_warning(double mean_volume, double v_ref, const std::string& source);

// A tissue of several cells none of which shares a face is not one tissue (a triangle-only or
// one-mesh file that lost its shared faces): a problem. Cells that share no face in a joined
// tissue: a warning. Returns {problem, warning}, either "" when there is none.
std::pair<std::string, std::string> joined_check(const Tissue& t, const std::string& source);

}  // namespace tv
