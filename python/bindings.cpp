// turingvertex._core: the compiled part of the Python package (docs/python.md). A thin layer over
// the library: tissues as the loaders and builders make them, their geometry by the library's own
// geometry pass (Okuda's conventions), figures by the OSMesa renderer, runs by tv::Simulation.
// Everything a user calls is re-exported, with the pure-Python parts, by turingvertex/__init__.py.
#include "python/bindings.h"

#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "geometry/validity.h"
#include "render/renderer.h"
#include "src/analysis/analysis.h"
#include "src/load.h"
#include "src/render_extract.h"
#include "src/scene/scene.h"
#include "src/vtu_read.h"

namespace py = pybind11;
using namespace tv::python;

namespace {

int species_row(const tv::CellState& s, const std::string& species, const std::string& source) {
  for (std::size_t k = 0; k < s.species.size(); ++k)
    if (s.species[k] == species) return static_cast<int>(k);
  std::string known;
  for (const auto& n : s.species) known += (known.empty() ? "" : ", ") + n;
  throw tv::InvalidInput(
      source + ": no species '" + species + "' (" +
      (known.empty() ? std::string("the tissue carries no species") : "species: " + known) + ")");
}

std::shared_ptr<PyTissue> load_tissue(const std::string& path, double scale) {
  tv::LoadedTissue L;
  {
    py::gil_scoped_release nogil;
    L = tv::load_any(path);
    tv::scale_tissue(L.tissue, scale, path);
  }
  auto p = wrap(std::move(L.tissue), L.kind, path);
  p->fields = std::move(L.fields);
  if (scale != 1) {
    // Fields that carry a length unit would be stale after scaling: recomputed from the geometry instead.
    p->fields.erase("volume");
    p->fields.erase("curvature");
    for (auto it = p->fields.begin(); it != p->fields.end();)
      it = it->first.rfind("conc_", 0) == 0 ? p->fields.erase(it) : std::next(it);
  }
  return p;
}

std::shared_ptr<PyTissue> from_polys(const tv::PolyTissue& poly, const std::string& kind,
                                     const std::string& source) {
  tv::Tissue t;
  {
    py::gil_scoped_release nogil;
    t = tv::Tissue::from_polys(poly, source);
  }
  return wrap(std::move(t), kind, source);
}

std::shared_ptr<PyTissue> generate(const std::string& kind, int cells, std::uint64_t seed) {
  if (kind != "sheet" && kind != "vesicle" && kind != "aggregate")
    throw tv::InvalidInput("generate: unknown tissue kind '" + kind +
                           "' (expected sheet, vesicle or aggregate)");
  const int minimum = kind == "vesicle" ? 4 : 1;
  if (cells < minimum || cells > 10000000)
    throw tv::InvalidInput("generate: cells must be in [" + std::to_string(minimum) + ", 10000000] for a " +
                           kind + ", got " + std::to_string(cells));
  tv::PolyTissue p;
  {
    py::gil_scoped_release nogil;
    p = kind == "sheet"     ? tv::build_sheet(cells, seed)
        : kind == "vesicle" ? tv::build_vesicle(cells, seed)
                            : tv::build_aggregate(cells, seed);
  }
  return from_polys(p, "builder", kind);
}

std::shared_ptr<PyTissue> polygons_to_tissue(
    const py::array_t<double, py::array::c_style | py::array::forcecast>& pts,
    const std::vector<std::vector<std::vector<int>>>& cells,
    const std::optional<std::vector<std::vector<std::string>>>& kinds) {
  if (pts.ndim() != 2 || pts.shape(1) != 3)
    throw tv::InvalidInput(
        "from_polygons: points must be an (N, 3) array, got shape " +
        std::string(py::str(py::cast(std::vector<py::ssize_t>(pts.shape(), pts.shape() + pts.ndim())))));
  tv::PolyTissue p;
  const auto r = pts.unchecked<2>();
  for (py::ssize_t i = 0; i < r.shape(0); ++i) {
    const tv::Vec3 x(r(i, 0), r(i, 1), r(i, 2));
    if (!x.allFinite())
      throw tv::InvalidInput("from_polygons: point " + std::to_string(i) + " is not finite");
    p.points.push_back(x);
  }
  p.cells = cells;
  if (kinds) {
    if (kinds->size() != cells.size())
      throw tv::InvalidInput("from_polygons: kinds has " + std::to_string(kinds->size()) +
                             " cells, cells has " + std::to_string(cells.size()));
    for (std::size_t j = 0; j < cells.size(); ++j) {
      if ((*kinds)[j].size() != cells[j].size())
        throw tv::InvalidInput("from_polygons: kinds of cell " + std::to_string(j) +
                               " do not match its faces");
      std::vector<tv::FaceKind> k;
      for (const auto& s : (*kinds)[j]) {
        if (s == "lateral")
          k.push_back(tv::FaceKind::Lateral);
        else if (s == "apical")
          k.push_back(tv::FaceKind::Apical);
        else if (s == "basal")
          k.push_back(tv::FaceKind::Basal);
        else if (s == "unknown")
          k.push_back(tv::FaceKind::Unknown);
        else
          throw tv::InvalidInput("from_polygons: face kind '" + s +
                                 "' (expected lateral, apical, basal or unknown)");
      }
      p.kinds.push_back(std::move(k));
    }
  }
  return from_polys(p, "polygons", "polygons");
}

// --- Tissue accessors ----------------------------------------------------------------------

py::list tissue_cells(const PyTissue& T) {
  const tv::Compiled& c = T.t.topo;
  py::list out(c.num_cells);
  for (int j = 0; j < c.num_cells; ++j) {
    py::list faces(c.cell_face_count(j));
    for (int p = c.cell_ptr[j], q = 0; p < c.cell_ptr[j + 1]; ++p, ++q) {
      const int f = c.cell_face[p];
      const int n = c.face_size(f);
      py::list loop(n);
      for (int k = 0; k < n; ++k) {
        const int idx = c.cell_face_sign[p] > 0 ? k : n - 1 - k;  // outward for this cell
        loop[k] = c.face_vtx[c.face_ptr[f] + idx];
      }
      faces[q] = loop;
    }
    out[j] = faces;
  }
  return out;
}

py::list tissue_faces(const PyTissue& T) {
  const tv::Compiled& c = T.t.topo;
  py::list out(c.num_faces);
  for (int f = 0; f < c.num_faces; ++f) {
    py::list loop(c.face_size(f));
    for (int k = 0; k < c.face_size(f); ++k) loop[k] = c.face_vtx[c.face_ptr[f] + k];
    out[f] = loop;
  }
  return out;
}

py::array_t<int> tissue_face_cells(const PyTissue& T) {
  const tv::Compiled& c = T.t.topo;
  py::array_t<int> a({static_cast<py::ssize_t>(c.num_faces), py::ssize_t{2}});
  auto w = a.mutable_unchecked<2>();
  for (int f = 0; f < c.num_faces; ++f) w(f, 0) = c.face_cell0[f], w(f, 1) = c.face_cell1[f];
  return a;
}

py::list tissue_face_kinds(const PyTissue& T) {
  const tv::Compiled& c = T.t.topo;
  py::list out(c.num_faces);
  for (int f = 0; f < c.num_faces; ++f) out[f] = tv::face_kind_name(c.face_kind[f]);
  return out;
}

py::tuple tissue_adjacency(const PyTissue& T) {
  const tv::Compiled& c = T.t.topo;
  const tv::Geometry& g = T.geometry();
  const auto n = static_cast<py::ssize_t>(c.interior_faces.size());
  py::array_t<std::int64_t> a(n), b(n);
  py::array_t<double> area(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const int f = c.interior_faces[i];
    a.mutable_data()[i] = T.t.state.id[c.face_cell0[f]];
    b.mutable_data()[i] = T.t.state.id[c.face_cell1[f]];
    area.mutable_data()[i] = g.face_area[f];
  }
  return py::make_tuple(a, b, area);
}

py::array_t<double> tissue_molecules(const PyTissue& T, const std::string& species) {
  const int k = species_row(T.t.state, species, T.source);
  const Eigen::VectorXd row = T.t.state.m.row(k).transpose();
  return vec_array(row.data(), row.size());
}

py::array_t<double> tissue_concentration(const PyTissue& T, const std::string& species) {
  const int k = species_row(T.t.state, species, T.source);
  const tv::Geometry& g = T.geometry();
  py::array_t<double> a(T.t.num_cells());
  for (int j = 0; j < T.t.num_cells(); ++j) a.mutable_data()[j] = T.t.state.m(k, j) / g.cell_volume[j];
  return a;
}

py::dict tissue_fields(const PyTissue& T) {
  py::dict d;
  for (const auto& [k, v] : T.fields) d[py::str(k)] = vec_array(v);
  return d;
}

py::tuple tissue_check(const PyTissue& T) {
  tv::ValidityReport r;
  {
    py::gil_scoped_release nogil;
    r = tv::check_tissue(T.t);
  }
  return py::make_tuple(r.valid, r.problems);
}

bool ends_with_ci(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}

void tissue_save(const PyTissue& T, const std::string& path) {
  py::gil_scoped_release nogil;
  const tv::Geometry& g = T.geometry();
  if (ends_with_ci(path, ".obj")) {
    tv::export_obj(path, T.t.topo, T.t.X, &T.t.state.id);
  } else if (ends_with_ci(path, ".vtu")) {
    const tv::CellState& s = T.t.state;
    tv::CellFields f;
    f.emplace_back("id", std::vector<double>(s.id.begin(), s.id.end()));
    f.emplace_back("volume",
                   std::vector<double>(g.cell_volume.data(), g.cell_volume.data() + g.cell_volume.size()));
    if (s.size() == T.t.num_cells()) f.emplace_back("v_eq", s.v_eq);
    for (std::size_t k = 0; k < s.species.size(); ++k) {
      std::vector<double> m(s.size()), c(s.size());
      for (int j = 0; j < s.size(); ++j) m[j] = s.m(k, j), c[j] = s.m(k, j) / g.cell_volume[j];
      f.emplace_back("m_" + s.species[k], m);
      f.emplace_back("conc_" + s.species[k], c);
    }
    tv::export_vtu(path, T.t.topo, T.t.X, f);
  } else {
    throw tv::InvalidInput(path +
                           ": Tissue.save writes .obj (the project's OBJ) or .vtu (ParaView); use the "
                           "extension to choose");
  }
}

std::string tissue_repr(const PyTissue& T) {
  return "<turingvertex.Tissue " + std::to_string(T.t.num_cells()) + " cells, " +
         std::to_string(T.t.num_vertices()) + " vertices, " + std::to_string(T.t.topo.num_faces) +
         " faces (" + T.kind + ": " + T.source + ")>";
}

// --- render --------------------------------------------------------------------------------

std::optional<Eigen::Vector3d> opt_vec3(const std::optional<std::vector<double>>& v, const char* what) {
  if (!v) return std::nullopt;
  if (v->size() != 3 || !std::isfinite((*v)[0]) || !std::isfinite((*v)[1]) || !std::isfinite((*v)[2]))
    throw tv::InvalidInput(std::string("render: ") + what + " must be 3 finite numbers");
  return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
}

// The camera settings of render() (validated).
void set_camera(tv::render::FrameOptions& opt, const std::optional<std::vector<double>>& camera_dir,
                const std::optional<std::vector<double>>& camera_pos,
                const std::optional<std::vector<double>>& target,
                const std::optional<std::vector<double>>& up, double zoom, bool ortho, double fov) {
  if (auto d = opt_vec3(camera_dir, "camera_dir")) opt.camera.direction = *d;
  opt.camera.position = opt_vec3(camera_pos, "camera_pos");
  opt.camera.target = opt_vec3(target, "target");
  if (auto u = opt_vec3(up, "up")) opt.camera.up = *u;
  if (!(std::isfinite(zoom) && zoom > 0)) throw tv::InvalidInput("render: zoom must be > 0");
  if (!(std::isfinite(fov) && fov > 0 && fov < 179))
    throw tv::InvalidInput("render: fov must be in (0, 179) degrees");
  opt.camera.zoom = zoom;
  opt.camera.fov_deg = fov;
  opt.camera.projection = ortho ? tv::render::Projection::Orthographic : tv::render::Projection::Perspective;
}

// The cut-away plane and background of render() (validated).
void set_clip_and_background(tv::render::FrameOptions& opt, const std::optional<std::vector<double>>& clip,
                             const std::optional<std::vector<double>>& background) {
  if (clip) {
    if (clip->size() != 6) throw tv::InvalidInput("render: clip must be 6 numbers px, py, pz, nx, ny, nz");
    opt.clip.point = Eigen::Vector3d((*clip)[0], (*clip)[1], (*clip)[2]);
    opt.clip.normal = Eigen::Vector3d((*clip)[3], (*clip)[4], (*clip)[5]);
  }
  if (background) {
    if (background->size() != 3)
      throw tv::InvalidInput("render: background must be 3 numbers r, g, b in [0, 1]");
    for (int i = 0; i < 3; ++i) {
      const double b = (*background)[i];
      if (!(b >= 0 && b <= 1)) throw tv::InvalidInput("render: background components must be in [0, 1]");
      opt.background[i] = static_cast<float>(b);
    }
  }
}

// The colour field of render(): a field name ('auto': activator when the tissue has it, else its
// first species, else id), or one value per cell.
tv::ColorField color_field(const PyTissue& T, const py::object& color, const tv::Geometry& g,
                           const tv::CellFields& fields) {
  tv::ColorField cf;
  if (py::isinstance<py::str>(color)) {
    std::string name = color.cast<std::string>();
    if (name == "auto") {
      name = tv::auto_color_field(T.t, fields);
    }
    cf = tv::cell_color_field(T.t, g, name, fields, T.source);
  } else {
    // Per-cell values given by the caller (NaN = no value, drawn grey).
    const auto v = color.cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
    if (v.ndim() != 1 || v.shape(0) != T.t.num_cells())
      throw tv::InvalidInput(
          "render: color values must be one per cell (" + std::to_string(T.t.num_cells()) + "), got shape " +
          std::string(py::str(py::cast(std::vector<py::ssize_t>(v.shape(), v.shape() + v.ndim())))));
    cf.values.assign(v.data(), v.data() + v.shape(0));
    cf.kind = tv::render::ColorMapKind::Viridis;
    cf.label = "value";
  }
  return cf;
}

py::array_t<std::uint8_t> render(
    const PyTissue& T, const py::object& color, const std::string& view, const std::pair<int, int>& size,
    const std::optional<std::string>& cmap, const std::optional<std::pair<double, double>>& range,
    const std::optional<std::vector<double>>& camera_dir,
    const std::optional<std::vector<double>>& camera_pos, const std::optional<std::vector<double>>& target,
    const std::optional<std::vector<double>>& up, double zoom, bool ortho, double fov,
    const std::optional<std::vector<double>>& clip, const std::optional<std::vector<double>>& background,
    bool edges, double edge_width, bool colorbar, const std::optional<std::string>& label,
    const std::string& title, const std::optional<double>& time, int supersample, int msaa) {
  tv::render::FrameOptions opt;
  opt.width = size.first;
  opt.height = size.second;
  if (opt.width <= 0 || opt.height <= 0) throw tv::InvalidInput("render: size must be (width, height) > 0");
  if (view == "external")
    opt.view = tv::render::View::External;
  else if (view == "internal")
    opt.view = tv::render::View::Internal;
  else
    throw tv::InvalidInput("render: view '" + view + "' is not 'external' or 'internal'");
  set_camera(opt, camera_dir, camera_pos, target, up, zoom, ortho, fov);
  set_clip_and_background(opt, clip, background);
  if (!(std::isfinite(edge_width) && edge_width >= 0))
    throw tv::InvalidInput("render: edge_width must be >= 0");
  if (supersample < 1 || supersample > 16) throw tv::InvalidInput("render: supersample must be in [1, 16]");
  if (msaa < 1 || msaa > 64) throw tv::InvalidInput("render: msaa must be in [1, 64]");
  opt.edges = edges;
  opt.edge_width = edge_width;
  opt.colorbar = colorbar;
  opt.supersample = supersample;
  opt.msaa_samples = msaa;
  opt.title = title;
  if (time && std::isfinite(*time)) opt.time = *time;

  const tv::Geometry& g = T.geometry();
  const tv::CellFields fields = T.cell_fields();
  const tv::ColorField cf = color_field(T, color, g, fields);
  opt.scale.kind = cmap ? tv::render::parse_colormap(*cmap, "render: cmap") : cf.kind;
  if (range) {
    if (!(std::isfinite(range->first) && std::isfinite(range->second) && range->second > range->first))
      throw tv::InvalidInput("render: range must be (lo, hi) with hi > lo");
    opt.scale.lo = range->first, opt.scale.hi = range->second;
  }
  opt.colorbar_label = label ? *label : cf.label;
  opt.scale.resolve(cf.values.data(), cf.values.data() + cf.values.size());

  tv::render::Image img;
  {
    py::gil_scoped_release nogil;
    const tv::render::RenderMesh mesh = tv::extract_render_mesh(T.t.topo, T.t.X, g, cf.values, opt);
    img = tv::render::thread_renderer().render(mesh, opt);
  }
  py::array_t<std::uint8_t> a(
      {static_cast<py::ssize_t>(img.height), static_cast<py::ssize_t>(img.width), py::ssize_t{3}});
  std::copy(img.rgb.begin(), img.rgb.end(), a.mutable_data());
  return a;
}

void write_image(const std::string& path,
                 const py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 3 || a.shape(2) != 3)
    throw tv::InvalidInput("write_image: the image must be an (h, w, 3) uint8 array");
  tv::render::Image img;
  img.height = static_cast<int>(a.shape(0));
  img.width = static_cast<int>(a.shape(1));
  img.rgb.assign(a.data(), a.data() + a.size());
  py::gil_scoped_release nogil;
  tv::render::write_image(path, img);
}

}  // namespace

namespace {

using TissueClass = py::class_<PyTissue, std::shared_ptr<PyTissue>>;

// The library's four error kinds, as Python exceptions with the usual bases (the CLI's exit codes
// 2, 1, 3, 1): a file that cannot be read is an OSError, bad input a ValueError.
void bind_errors(py::module_& m) {
  auto& read_error = py::register_exception<tv::ReadError>(m, "ReadError", PyExc_OSError);
  auto& invalid_input = py::register_exception<tv::InvalidInput>(m, "InvalidInput", PyExc_ValueError);
  auto& write_error = py::register_exception<tv::WriteError>(m, "WriteError", PyExc_OSError);
  auto& simulation_error =
      py::register_exception<tv::SimulationError>(m, "SimulationError", PyExc_RuntimeError);
  read_error.doc() = "A file that cannot be read or parsed (the CLI's exit code 2). Subclass of OSError.";
  invalid_input.doc() =
      "Input understood but invalid: a bad mesh, a bad value (exit code 1). Subclass of ValueError.";
  write_error.doc() = "Output that cannot be written (exit code 3). Subclass of OSError.";
  simulation_error.doc() =
      "A simulation that cannot continue: a guard tripped (exit code 1). Subclass of RuntimeError.";
}

// Tissue's geometry: volumes, areas, centroids, faces, curvature, adjacency.
void bind_tissue_geometry(TissueClass& c) {
  c.def(
       "volumes",
       [](const PyTissue& T) {
         const auto& g = T.geometry();
         return vec_array(g.cell_volume.data(), g.cell_volume.size());
       },
       "Cell volumes v_j (L^3), one per cell in cell order: signed tetrahedra (origin, face centre, edge) "
       "over "
       "each cell's outward faces, faces as fans around their length-weighted centres (the model's "
       "volume; "
       "cells_NNNN.csv's `volume`).")
      .def(
          "areas",
          [](const PyTissue& T) {
            const auto& g = T.geometry();
            return vec_array(g.cell_area.data(), g.cell_area.size());
          },
          "Cell surface areas s_j (L^2): the sum over all the cell's faces, shared and free, of the "
          "fan-triangle "
          "areas (cells_NNNN.csv's `area`).")
      .def(
          "centroids", [](const PyTissue& T) { return rows3(T.geometry().cell_centroid); },
          "Cell volume centroids, a (C, 3) array (cells_NNNN.csv's cx, cy, cz).")
      .def(
          "face_areas",
          [](const PyTissue& T) {
            const auto& g = T.geometry();
            return vec_array(g.face_area.data(), g.face_area.size());
          },
          "Area of each face of `faces` (fan around its length-weighted centre).")
      .def(
          "face_centres", [](const PyTissue& T) { return rows3(T.geometry().face_centre); },
          "Okuda's face centres (length-weighted mean of edge midpoints), an (F, 3) array.")
      .def(
          "curvature",
          [](const PyTissue& T) {
            return vec_array(tv::analysis::mean_curvature(T.t.topo, T.t.X, T.geometry()));
          },
          "Local mean curvature (1/L) of the outer surface at each cell, as in cells_NNNN.csv (0 off the "
          "surface).")
      .def("adjacency", &tissue_adjacency,
           "Shared faces as three arrays (cell_a ids, cell_b ids, shared_area), as in adjacency_NNNN.csv. "
           "turingvertex.Tissue.adjacency_frame() gives them as a pandas DataFrame.");
}

// Tissue's cell state, fields, check, save.
void bind_tissue_state(TissueClass& c) {
  c.def_property_readonly(
       "ids", [](const PyTissue& T) { return id_array(T.t.state.id); },
       "Stable cell ids (int64), one per cell in cell order.")
      .def_property_readonly(
          "parents", [](const PyTissue& T) { return id_array(T.t.state.parent); },
          "Mother cell ids (-1 for initial cells).")
      .def_property_readonly(
          "birth_times", [](const PyTissue& T) { return vec_array(T.t.state.birth_t); },
          "Time of the division that made each cell (0 for initial cells).")
      .def_property_readonly(
          "v_eq", [](const PyTissue& T) { return vec_array(T.t.state.v_eq); },
          "Equilibrium volumes v_eq (L^3).")
      .def_property_readonly(
          "species", [](const PyTissue& T) { return T.t.state.species; },
          "Names of the chemical species the cells carry (e.g. ['A', 'I']; [] for a mesh).")
      .def("molecules", &tissue_molecules, py::arg("species"),
           "Molecule numbers m_S (N) of a species per cell. Raises InvalidInput for an unknown species.")
      .def("concentration", &tissue_concentration, py::arg("species"),
           "Concentration rho_S = m_S / v (N/L^3) per cell. Raises InvalidInput for an unknown species.")
      .def_property_readonly(
          "fields", &tissue_fields,
          "The per-cell fields the file carried, by name (a VTU's cell data, a checkpoint's "
          "m_<S>, conc_<S>, v_eq; always `id`), as float64 arrays.")
      .def("check", &tissue_check,
           "The library's validity check (map invariants and exact geometric predicates, as `turingvertex "
           "check`): "
           "returns (valid, problems).")
      .def("save", &tissue_save, py::arg("path"),
           "Writes the tissue: .obj (one object per cell, 17 digits) or .vtu (ParaView; id, volume, v_eq and "
           "the "
           "species' m_/conc_ as cell data). Raises WriteError when the file cannot be written.")
      .def("__repr__", &tissue_repr);
}

// Tissue: its structure (points, cells, faces), then geometry and state.
void bind_tissue(py::module_& m) {
  TissueClass c(m, "Tissue", R"doc(
A tissue of polyhedral cells: vertex positions, each cell's faces, and per-cell state.

Made by load_tissue (a mesh file, a VTU or a checkpoint), generate / block / cube (the library's
builders), from_polygons, or Simulation.tissue(). Immutable: every array it returns is a copy.
Geometry follows the model's conventions (docs/model.md section 2): a face is the fan of triangles
around its length-weighted centre, so volumes() and areas() are exactly what a run uses and writes
to cells_NNNN.csv.
)doc");
  c.def_property_readonly(
       "points", [](const PyTissue& T) { return rows3(T.t.X); },
       "Vertex positions, a (V, 3) float64 array (a copy). Row i is vertex i of `cells` and `faces`.")
      .def_property_readonly(
          "cells", &tissue_cells,
          "Per cell, its faces as vertex-id lists, each loop oriented outward from that cell "
          "(counter-clockwise seen from outside). A face shared by two cells appears in both, "
          "with opposite winding.")
      .def_property_readonly("faces", &tissue_faces,
                             "Every face once, as a vertex-id list oriented outward from face_cells[f, 0].")
      .def_property_readonly("face_cells", &tissue_face_cells,
                             "(F, 2) int array: the cell indices on either side of each face of `faces`; "
                             "column 1 is -1 for a face on the tissue surface.")
      .def_property_readonly(
          "face_kinds", &tissue_face_kinds,
          "Per face of `faces`: 'apical', 'basal', 'lateral' or 'unknown' (imported meshes).")
      .def_property_readonly(
          "num_cells", [](const PyTissue& T) { return T.t.num_cells(); }, "Number of cells.")
      .def_property_readonly(
          "num_vertices", [](const PyTissue& T) { return T.t.num_vertices(); }, "Number of vertices.")
      .def_property_readonly(
          "num_faces", [](const PyTissue& T) { return T.t.topo.num_faces; }, "Number of distinct faces.")
      .def(
          "__len__", [](const PyTissue& T) { return T.t.num_cells(); }, "The number of cells.")
      .def_property_readonly(
          "kind", [](const PyTissue& T) { return T.kind; },
          "Where it came from: 'mesh', 'vtu', 'checkpoint', 'builder', 'polygons' or 'simulation'.")
      .def_property_readonly(
          "source", [](const PyTissue& T) { return T.source; }, "The file it was read from, or the builder.")
      .def_property_readonly(
          "time",
          [](const PyTissue& T) -> py::object {
            return std::isnan(T.time) ? py::object(py::none()) : py::object(py::float_(T.time));
          },
          "Model time of a Simulation snapshot, else None.");
  bind_tissue_geometry(c);
  bind_tissue_state(c);
}

// The module functions: loaders and builders.
void bind_tissue_functions(py::module_& m) {
  m.def("load_tissue", &load_tissue, py::arg("path"), py::arg("scale") = 1.0, R"doc(
Reads a tissue with the library's own loaders (as `turingvertex check` and `render` do).

path: a checkpoint (.tvc), a VTU written by turingvertex, or a mesh file assimp reads (OBJ with one
object or group per cell, PLY, OFF, glTF, ...; docs/formats.md). scale multiplies every position
(tissue.scale). A checkpoint brings its species and cell state; a VTU its cell data (`fields`).
Raises ReadError (unreadable, OSError) or InvalidInput (not a valid tissue, ValueError), naming the
file and the problem.
)doc");
  m.def("generate", &generate, py::arg("kind"), py::arg("cells"), py::arg("seed") = 1, R"doc(
Builds an initial tissue like `turingvertex generate`: kind 'sheet', 'vesicle' or 'aggregate',
`cells` cells, mean cell volume 1, deterministic by seed.
)doc");
  m.def(
      "block",
      [](int nx, int ny, int nz) {
        if (nx < 1 || ny < 1 || nz < 1) throw tv::InvalidInput("block: nx, ny, nz must be >= 1");
        return from_polys(tv::build_block(nx, ny, nz), "builder", "block");
      },
      py::arg("nx"), py::arg("ny"), py::arg("nz"),
      "nx * ny * nz unit cubes sharing faces (cell volume 1, area 6): a tissue with analytic geometry. With "
      "nz = 1 the faces at z = 0 / 1 are basal / apical.");
  m.def(
      "cube",
      [](double a) {
        if (!(std::isfinite(a) && a > 0)) throw tv::InvalidInput("cube: the edge length must be > 0");
        return from_polys(tv::build_cube(a), "builder", "cube");
      },
      py::arg("a") = 1.0, "A single cube of edge a as a one-cell tissue (volume a^3, area 6 a^2).");
  m.def("from_polygons", &polygons_to_tissue, py::arg("points"), py::arg("cells"),
        py::arg("kinds") = py::none(),
        R"doc(
A tissue from plain lists: points (N, 3) and, per cell, its faces as vertex-id loops oriented outward
(a shared face listed by both cells with the same vertices). kinds, optional: per cell per face
'apical', 'basal', 'lateral' or 'unknown'. Raises InvalidInput naming the cell and face at fault.
)doc");
}

// The renderer and the scene helpers.
void bind_render_and_scene(py::module_& m) {
  m.def("_render", &render, py::arg("tissue"), py::arg("color"), py::arg("view"), py::arg("size"),
        py::arg("cmap"), py::arg("range"), py::arg("camera_dir"), py::arg("camera_pos"), py::arg("target"),
        py::arg("up"), py::arg("zoom"), py::arg("ortho"), py::arg("fov"), py::arg("clip"),
        py::arg("background"), py::arg("edges"), py::arg("edge_width"), py::arg("colorbar"), py::arg("label"),
        py::arg("title"), py::arg("time"), py::arg("supersample"), py::arg("msaa"),
        "The renderer behind turingvertex.render (which documents the arguments).");
  m.def("write_image", &write_image, py::arg("path"), py::arg("image"),
        "Writes an (h, w, 3) uint8 image as PNG or JPEG by the file's extension (as the CLI does).");
  m.def("_default_scene_text", &tv::scene::Scene::default_text, "The built-in default scene's TOML text.");
  m.def(
      "scene_keys", [] { return tv::scene::schema_reference(); },
      "Every scene key with its default, range and meaning (the text of `turingvertex run --keys`).");
  m.def(
      "resolve_scene",
      [](const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
        return tv::scene::Scene::parse(text, source, overrides).resolved_toml();
      },
      py::arg("text"), py::arg("source") = "<string>", py::arg("overrides") = std::vector<std::string>{},
      "Checks a scene's TOML text against the schema and returns it resolved (every key filled in), as a run "
      "folder's scene.toml. Raises ReadError (unparsable TOML) or InvalidInput (a bad key or value).");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "turingvertex._core: the compiled part of the turingvertex package (import turingvertex instead).";
  m.attr("__version__") = TV_VERSION_STRING;

  bind_errors(m);
  bind_tissue(m);
  bind_tissue_functions(m);
  bind_render_and_scene(m);
#ifdef TV_HAVE_SIMULATION
  bind_simulation(m);
  m.attr("_have_simulation") = true;
#else
  m.attr("_have_simulation") = false;
#endif
}
