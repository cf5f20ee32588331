#include "src/load.h"

#include "geometry/geometry.h"
#include "geometry/io.h"
#include "src/checkpoint.h"
#include "src/vtu_read.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace tv {

PolyTissue import_any(const std::string& path) {
  return is_vtk_path(path) ? read_vtk_any(path).polys : import_tissue(path);
}

Tissue load_tissue_file(const std::string& path) {
  if (is_checkpoint(path)) return read_checkpoint(path).tissue;
  PolyTissue p = import_any(path);
  return Tissue::from_polys(p, path);
}

LoadedTissue load_any(const std::string& path, ImportInfo* info) {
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
  } else if (is_vtk_path(path)) {
    VtuTissue v = read_vtk_any(path);
    L.tissue = Tissue::from_polys(v.polys, path);
    for (auto& [name, vals] : v.fields) L.fields[name] = std::move(vals);
    L.kind = "vtu";
    // A run's VTU (or ParaView's copy of it) carries the cells' stable ids, parents and birth
    // times: adopt them when they are what they claim (integers, ids distinct and >= 0), so that
    // `render --color id`, analysis and Python see the run's ids, not the file's cell order.
    CellState& st = L.tissue.state;
    const auto f = [&](const char* name) -> const std::vector<double>* {
      auto it = L.fields.find(name);
      return it != L.fields.end() && static_cast<int>(it->second.size()) == st.size() ? &it->second : nullptr;
    };
    if (const auto* id = f("id")) {
      std::vector<std::int64_t> ids(id->size());
      bool ok = true;
      for (std::size_t j = 0; j < id->size() && ok; ++j) {
        ok = std::isfinite((*id)[j]) && (*id)[j] >= 0 && (*id)[j] < 9e15 && (*id)[j] == std::floor((*id)[j]);
        if (ok) ids[j] = static_cast<std::int64_t>((*id)[j]);
      }
      std::vector<std::int64_t> sorted = ids;
      std::sort(sorted.begin(), sorted.end());
      ok = ok && std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end();
      if (ok) {
        for (std::size_t j = 0; j < ids.size(); ++j) st.id[j] = ids[j];
        st.next_id = sorted.empty() ? 0 : sorted.back() + 1;
        const auto* par = f("parent");
        const auto* bt = f("birth_t");
        if (par && std::all_of(par->begin(), par->end(), [](double x) { return x >= -1 && x == std::floor(x); }))
          for (std::size_t j = 0; j < ids.size(); ++j) st.parent[j] = static_cast<std::int64_t>((*par)[j]);
        if (bt && std::all_of(bt->begin(), bt->end(), [](double x) { return std::isfinite(x); }))
          for (std::size_t j = 0; j < ids.size(); ++j) st.birth_t[j] = (*bt)[j];
      }
    }
  } else {
    L.tissue = Tissue::from_polys(import_tissue(path, {}, info), path);
    L.kind = "mesh";
  }
  std::vector<double> ids(L.tissue.state.id.begin(), L.tissue.state.id.end());
  L.fields["id"] = ids;
  return L;
}

void scale_tissue(Tissue& t, double scale, const std::string& source) {
  if (!(std::isfinite(scale) && scale > 0))
    throw InvalidInput(source + ": scale must be a finite positive number, got " + std::to_string(scale));
  if (scale != 1) t.X *= scale;
}

std::string volume_scale_warning(double mean_volume, double v_ref, const std::string& source) {
  if (!(mean_volume > 0) || !(v_ref > 0)) return "";
  const double r = mean_volume / v_ref;
  if (r >= 0.1 && r <= 10) return "";
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s: mean cell volume %.6g is %.3g x v_ref = %.6g (the model's length unit is v_ref^(1/3)); "
                "the time step and every rate assume cells of about v_ref: scale the tissue by %.6g "
                "(tissue.scale / check --scale)",
                source.c_str(), mean_volume, r, v_ref, std::cbrt(v_ref / mean_volume));
  return buf;
}

std::pair<std::string, std::string> joined_check(const Tissue& t, const std::string& source) {
  const int n = t.topo.num_cells;
  if (n < 2) return {};
  std::vector<char> joined(static_cast<std::size_t>(n), 0);
  for (int f : t.topo.interior_faces) joined[t.topo.face_cell0[f]] = joined[t.topo.face_cell1[f]] = 1;
  const auto alone = std::count(joined.begin(), joined.end(), 0);
  if (t.topo.interior_faces.empty())
    return {source + ": none of its " + std::to_string(n) +
                " cells shares a face with another: the cells are not joined into a tissue (a shared face "
                "must be listed in both cells with the same vertices; triangle-only or single-mesh exports lose "
                "this, see docs/formats.md)",
            ""};
  if (alone > 0)
    return {"", source + ": " + std::to_string(alone) + " of " + std::to_string(n) +
                    " cells share no face with any other cell (loose cells)"};
  return {};
}

}  // namespace tv
