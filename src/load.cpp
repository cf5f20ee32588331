#include "src/load.h"

#include "geometry/geometry.h"
#include "geometry/io.h"
#include "src/checkpoint.h"
#include "src/vtu_read.h"

namespace tv {

Tissue load_tissue_file(const std::string& path) {
  if (is_checkpoint(path)) return read_checkpoint(path).tissue;
  PolyTissue p = import_tissue(path);
  return Tissue::from_polys(p, path);
}

LoadedTissue load_any(const std::string& path) {
  LoadedTissue L;
  if (is_checkpoint(path)) {
    L.tissue = read_checkpoint(path).tissue;
    L.kind = "checkpoint";
    Geometry g;
    compute_geometry(L.tissue.topo, L.tissue.X, g);
    const CellState& s = L.tissue.state;
    for (int k = 0; k < static_cast<int>(s.species.size()); ++k) {
      std::vector<double> m(s.size()), c(s.size());
      for (int j = 0; j < s.size(); ++j) {
        m[j] = s.m(k, j);
        c[j] = s.m(k, j) / g.cell_volume[j];
      }
      L.fields["m_" + s.species[k]] = m;
      L.fields["conc_" + s.species[k]] = c;
    }
    L.fields["v_eq"] = s.v_eq;
  } else if (path.size() > 4 && path.substr(path.size() - 4) == ".vtu") {
    VtuTissue v = read_vtu(path);
    L.tissue = Tissue::from_polys(v.polys, path);
    for (auto& [name, vals] : v.fields) L.fields[name] = std::move(vals);
    L.kind = "vtu";
  } else {
    L.tissue = load_tissue_file(path);
    L.kind = "mesh";
  }
  std::vector<double> ids(L.tissue.state.id.begin(), L.tissue.state.id.end());
  L.fields["id"] = ids;
  return L;
}

}  // namespace tv
