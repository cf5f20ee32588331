#include "src/render_extract.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "render/camera.h"
#include "render/renderer.h"
#include "src/analysis/analysis.h"

namespace tv {

namespace {

void whole_tissue_sphere(const Positions& X, Eigen::Vector3d& centre, double& radius) {
  if (X.cols() == 0) {
    centre.setZero();
    radius = 1.0;
    return;
  }
  const Eigen::Vector3d lo = X.rowwise().minCoeff(), hi = X.rowwise().maxCoeff();
  centre = 0.5 * (lo + hi);
  radius = (X.colwise() - centre).colwise().norm().maxCoeff();
  if (!(radius > 0)) radius = 1.0;
}

}  // namespace

render::RenderMesh extract_render_mesh(const Compiled& c, const Positions& X, const Geometry& g,
                                       const std::vector<double>& cell_scalar, const render::FrameOptions& opt) {
  if (static_cast<int>(cell_scalar.size()) != c.num_cells)
    throw InvalidInput("render: " + std::to_string(cell_scalar.size()) + " cell values given for " +
                       std::to_string(c.num_cells) + " cells");
  if (X.cols() != c.num_vertices || g.face_centre.cols() != c.num_faces || g.cell_centroid.cols() != c.num_cells)
    throw InvalidInput("render: positions or geometry do not match the tissue (recompute the geometry)");
  if (c.num_cells == 0) throw InvalidInput("render: the tissue has no cells");

  render::RenderMesh m;
  whole_tissue_sphere(X, m.frame_centre, m.frame_radius);

  // Which cells are kept (all, in the external view).
  std::vector<char> kept(c.num_cells, 1);
  if (opt.view == render::View::Internal) {
    const Eigen::Vector3d p = opt.clip.point.value_or(m.frame_centre);
    Eigen::Vector3d n = opt.clip.normal ? *opt.clip.normal : render::towards_camera(opt.camera, m.frame_centre);
    if (!(n.norm() > 0) || !n.allFinite()) throw InvalidInput("render: the clip plane normal is zero");
    n.normalize();
    for (int j = 0; j < c.num_cells; ++j) kept[j] = n.dot(g.cell_centroid.col(j) - p) <= 0.0;
  }

  // Faces to draw, each with the cell it is drawn for (its outward side).
  std::vector<std::pair<int, int>> shown;  // (face, cell)
  shown.reserve(c.num_faces);
  for (int f = 0; f < c.num_faces; ++f) {
    const int a = c.face_cell0[f], b = c.face_cell1[f];
    if (b < 0) {
      if (kept[a]) shown.emplace_back(f, a);
    } else if (kept[a] != kept[b]) {
      shown.emplace_back(f, kept[a] ? a : b);
    }
  }

  std::size_t ntri = 0;
  for (const auto& [f, cell] : shown) ntri += c.face_size(f);
  m.tri_xyz.reserve(9 * ntri);
  m.tri_normal.reserve(3 * ntri);
  m.tri_value.reserve(ntri);
  std::vector<std::pair<int, int>> edges;
  edges.reserve(ntri);
  auto push = [](std::vector<float>& out, const Eigen::Vector3d& v) {
    out.push_back(static_cast<float>(v.x()));
    out.push_back(static_cast<float>(v.y()));
    out.push_back(static_cast<float>(v.z()));
  };
  for (const auto& [f, cell] : shown) {
    const bool forward = c.face_cell0[f] == cell;
    Eigen::Vector3d n = g.face_vector.col(f);
    if (!forward) n = -n;
    const double len = n.norm();
    if (len > 0) n /= len;
    const Eigen::Vector3d centre = g.face_centre.col(f);
    const int b = c.face_ptr[f], e = c.face_ptr[f + 1], k = e - b;
    for (int i = 0; i < k; ++i) {
      int va = c.face_vtx[b + i], vb = c.face_vtx[b + (i + 1) % k];
      edges.emplace_back(std::min(va, vb), std::max(va, vb));
      if (!forward) std::swap(va, vb);
      push(m.tri_xyz, centre);
      push(m.tri_xyz, X.col(va));
      push(m.tri_xyz, X.col(vb));
      push(m.tri_normal, n);
      m.tri_value.push_back(cell_scalar[cell]);
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  m.edge_xyz.reserve(6 * edges.size());
  for (const auto& [va, vb] : edges) {
    push(m.edge_xyz, X.col(va));
    push(m.edge_xyz, X.col(vb));
  }
  return m;
}

namespace {

int species_row(const CellState& s, const std::string& name) {
  for (std::size_t i = 0; i < s.species.size(); ++i)
    if (s.species[i] == name) return static_cast<int>(i);
  return -1;
}

const std::vector<double>* find_field(const CellFields& fields, const std::string& name) {
  for (const auto& [n, v] : fields)
    if (n == name) return &v;
  return nullptr;
}

// Concentration of species S per cell from the state (m / v), or a field named S / conc_S / rho_S.
bool species_values(const Tissue& t, const Geometry& g, const CellFields& fields, const std::string& S,
                    std::vector<double>& out) {
  const int row = species_row(t.state, S);
  if (row >= 0 && t.state.m.cols() == t.num_cells()) {
    out.resize(t.num_cells());
    for (int j = 0; j < t.num_cells(); ++j) out[j] = t.state.m(row, j) / g.cell_volume[j];
    return true;
  }
  for (const std::string& n : {S, "conc_" + S, "rho_" + S})
    if (const auto* v = find_field(fields, n)) {
      out = *v;
      return true;
    }
  return false;
}

}  // namespace

std::vector<std::string> available_color_fields(const Tissue& t, const CellFields& fields) {
  std::vector<std::string> names = {"id", "parent", "volume", "curvature"};
  const bool has_A = species_row(t.state, "A") >= 0 || find_field(fields, "A") || find_field(fields, "conc_A") ||
                     find_field(fields, "rho_A") || find_field(fields, "activator");
  const bool has_I = species_row(t.state, "I") >= 0 || find_field(fields, "I") || find_field(fields, "conc_I") ||
                     find_field(fields, "rho_I") || find_field(fields, "inhibitor");
  if (has_A) names.push_back("activator");
  if (has_I) names.push_back("inhibitor");
  for (const auto& s : t.state.species) names.push_back(s);
  for (const auto& [n, v] : fields)
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  return names;
}

std::string auto_color_field(const Tissue& t, const CellFields& fields, const std::string& species) {
  const auto names = available_color_fields(t, fields);
  auto has = [&](const std::string& n) { return std::find(names.begin(), names.end(), n) != names.end(); };
  const std::string preferred = species == "A" ? "activator" : species;
  if (!preferred.empty() && has(preferred)) return preferred;
  if (has("activator")) return "activator";
  if (!t.state.species.empty() && has(t.state.species.front())) return t.state.species.front();
  return "id";
}

ColorField cell_color_field(const Tissue& t, const Geometry& g, const std::string& name, const CellFields& fields,
                            const std::string& source) {
  const int n = t.num_cells();
  for (const auto& [fname, v] : fields)
    if (static_cast<int>(v.size()) != n)
      throw InvalidInput(source + ": cell field '" + fname + "' has " + std::to_string(v.size()) + " values for " +
                         std::to_string(n) + " cells");
  ColorField cf;
  cf.label = name;
  if (name == "id" || name == "parent") {
    cf.kind = render::ColorMapKind::Categorical;
    cf.label = name == "id" ? "cell id" : "parent id";
    if (const auto* v = find_field(fields, name)) {
      cf.values = *v;
    } else {
      const auto& src = name == "id" ? t.state.id : t.state.parent;
      cf.values.assign(src.begin(), src.end());
      if (static_cast<int>(cf.values.size()) != n) throw InvalidInput(source + ": the cell state has no " + name + "s");
    }
    return cf;
  }
  if (name == "curvature") {
    cf.kind = render::ColorMapKind::Diverging;
    cf.label = "mean curvature";
    const auto* v = find_field(fields, "curvature");
    cf.values = v ? *v : analysis::mean_curvature(t.topo, t.X, g);
    return cf;
  }
  if (name == "volume" && !find_field(fields, "volume")) {
    cf.values.assign(g.cell_volume.data(), g.cell_volume.data() + n);
    return cf;
  }
  if (name == "activator" || name == "inhibitor") {
    const std::string S = name == "activator" ? "A" : "I";
    cf.label = name + " " + S;
    if (species_values(t, g, fields, S, cf.values)) return cf;
    if (const auto* v = find_field(fields, name)) {
      cf.values = *v;
      return cf;
    }
  } else if (species_values(t, g, fields, name, cf.values) ||
             (find_field(fields, name) && (cf.values = *find_field(fields, name), true))) {
    return cf;
  }
  std::string avail;
  for (const auto& a : available_color_fields(t, fields)) avail += (avail.empty() ? "" : ", ") + a;
  throw InvalidInput(source + ": no cell field '" + name + "' to colour by" +
                     (name == "activator" || name == "inhibitor"
                          ? std::string(" (this input carries no species ") + (name == "activator" ? "A" : "I") +
                                "; mesh files have none — render a VTU or checkpoint of a run)"
                          : std::string()) +
                     "; available: " + avail);
}

void parse_image_size(const std::string& s, int& w, int& h, const std::string& what) {
  const auto x = s.find_first_of("xX");
  if (x == std::string::npos) throw InvalidInput(what + ": '" + s + "' is not WIDTHxHEIGHT (e.g. 1600x1200)");
  const std::string a = s.substr(0, x), b = s.substr(x + 1);
  char* e1 = nullptr;
  char* e2 = nullptr;
  const long lw = std::strtol(a.c_str(), &e1, 10), lh = std::strtol(b.c_str(), &e2, 10);
  if (a.empty() || b.empty() || *e1 || *e2) throw InvalidInput(what + ": '" + s + "' is not WIDTHxHEIGHT (e.g. 1600x1200)");
  if (lw <= 0 || lh <= 0) throw InvalidInput(what + ": " + s + " must be at least 1x1");
  if (lw > 1000000 || lh > 1000000) throw InvalidInput(what + ": " + s + " is far beyond any OpenGL context's maximum");
  w = static_cast<int>(lw), h = static_cast<int>(lh);
}

void render_tissue_png(const Tissue& t, const Geometry& g, const std::vector<double>& cell_scalar,
                       const render::FrameOptions& opt, const std::string& path) {
  render::FrameOptions o = opt;
  o.scale.resolve(cell_scalar.data(), cell_scalar.data() + cell_scalar.size());
  const render::RenderMesh m = extract_render_mesh(t.topo, t.X, g, cell_scalar, o);
  render::render_png(m, o, path);
}

}  // namespace tv
