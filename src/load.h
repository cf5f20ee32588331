// Loading a tissue for the command line: a mesh file through assimp (any format in the
// INTERFACE.md convention) or, once the run module has them, a checkpoint.
#pragma once
#include <string>

#include "geometry/tissue.h"

namespace tv {

// Imports `path` and builds the network. Throws ReadError / InvalidInput naming the file.
Tissue load_tissue_file(const std::string& path);

}  // namespace tv
