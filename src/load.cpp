#include "src/load.h"

#include "geometry/io.h"

namespace tv {

Tissue load_tissue_file(const std::string& path) {
  PolyTissue p = import_tissue(path);
  return Tissue::from_polys(p, path);
}

}  // namespace tv
