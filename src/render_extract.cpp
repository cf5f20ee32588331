#include "src/render_extract.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "render/camera.h"
#include "render/renderer.h"

namespace tv {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

std::vector<double> local_mean_curvature(const Compiled& c, const Geometry& g) {
  std::vector<Eigen::Vector3d> normal(c.num_cells, Eigen::Vector3d::Zero()), point(c.num_cells, Eigen::Vector3d::Zero());
  std::vector<char> has(c.num_cells, 0);
  std::vector<std::vector<int>> surface(c.num_cells);
  for (int f = 0; f < c.num_faces; ++f)
    if (c.face_cell1[f] < 0) surface[c.face_cell0[f]].push_back(f);
  for (int j = 0; j < c.num_cells; ++j) {
    std::vector<int> patch;
    for (int f : surface[j])
      if (c.face_kind[f] == FaceKind::Apical) patch.push_back(f);
    if (patch.empty() && !surface[j].empty()) {
      // Unlabelled: the faces on the side of the largest surface face (not its opposite side,
      // which on a monolayer is the basal surface).
      const int big = *std::max_element(surface[j].begin(), surface[j].end(),
                                        [&](int a, int b) { return g.face_area[a] < g.face_area[b]; });
      for (int f : surface[j])
        if (g.face_vector.col(f).dot(g.face_vector.col(big)) > 0) patch.push_back(f);
    }
    Eigen::Vector3d v = Eigen::Vector3d::Zero(), p = Eigen::Vector3d::Zero();
    double area = 0;
    for (int f : patch) {
      v += g.face_vector.col(f);
      p += g.face_area[f] * g.face_centre.col(f);
      area += g.face_area[f];
    }
    if (area > 0 && v.norm() > 0) {
      normal[j] = v.normalized();
      point[j] = p / area;
      has[j] = 1;
    }
  }
  std::vector<double> sum(c.num_cells, 0.0);
  std::vector<int> count(c.num_cells, 0);
  std::vector<std::pair<int, int>> pairs;
  for (int f : c.interior_faces) {
    const int a = c.face_cell0[f], b = c.face_cell1[f];
    if (has[a] && has[b]) pairs.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (const auto& [a, b] : pairs) {
    const Eigen::Vector3d dp = point[b] - point[a];
    const double d2 = dp.squaredNorm();
    if (!(d2 > 0)) continue;
    const double k = (normal[b] - normal[a]).dot(dp) / d2;
    sum[a] += k, sum[b] += k;
    ++count[a], ++count[b];
  }
  std::vector<double> H(c.num_cells, kNaN);
  for (int j = 0; j < c.num_cells; ++j)
    if (count[j] > 0) H[j] = sum[j] / count[j];
  return H;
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
    cf.values = v ? *v : local_mean_curvature(t.topo, g);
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

void render_tissue_png(const Tissue& t, const Geometry& g, const std::vector<double>& cell_scalar,
                       const render::FrameOptions& opt, const std::string& path) {
  render::FrameOptions o = opt;
  o.scale.resolve(cell_scalar.data(), cell_scalar.data() + cell_scalar.size());
  const render::RenderMesh m = extract_render_mesh(t.topo, t.X, g, cell_scalar, o);
  render::render_png(m, o, path);
}

}  // namespace tv
