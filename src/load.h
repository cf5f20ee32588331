// Loading a tissue for the command line: a checkpoint, or a mesh file through assimp
// (any format in the INTERFACE.md convention).
#pragma once
#include <map>
#include <string>

#include "geometry/tissue.h"

namespace tv {

// Imports `path` and builds the network. Throws ReadError / InvalidInput naming the file.
Tissue load_tissue_file(const std::string& path);

// A tissue with whatever per-cell fields the file carries (a checkpoint's concentrations,
// a VTU's cell data). Named fields: "conc_<S>", "m_<S>", "volume", "v_eq", "id", ...
struct LoadedTissue {
  Tissue tissue;
  std::map<std::string, std::vector<double>> fields;
  std::string kind;  // "checkpoint" | "mesh" | "vtu"
};
LoadedTissue load_any(const std::string& path);

}  // namespace tv
