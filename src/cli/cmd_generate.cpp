// turingvertex generate sheet|vesicle|aggregate --cells N [--seed S] [--order spatial|input] -o FILE.{obj,vtu,glb,gltf,3mf}
#include <cctype>
#include <cstdio>
#include <iostream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "geometry/validity.h"
#include "src/cli.h"

namespace {

// What generate writes, by the output's extension: the project's own OBJ and VTU writers, and
// assimp's exporter for the triangle formats that keep one mesh per cell (import merges the
// triangles back, docs/formats.md). Other extensions are refused with this list.
struct OutFormat {
  const char* ext;
  const char* assimp_id;  // nullptr: our own writer
  const char* what;
};
const OutFormat kOutFormats[] = {
    {"obj", nullptr, "OBJ, one object per cell, polygon faces, 17 digits (the project's format)"},
    {"vtu", nullptr, "VTK XML unstructured grid, one VTK_POLYHEDRON per cell (ParaView)"},
    {"glb", "glb2", "binary glTF 2, one node per cell, triangulated, 32-bit floats"},
    {"gltf", "gltf2", "glTF 2 (+ .bin), one node per cell, triangulated, 32-bit floats"},
    {"3mf", "3mf", "3MF, one object per cell, triangulated, 32-bit floats"},
};

std::string lower_ext(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot + 1);
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

int run_generate(const std::vector<std::string>& args) {
  CLI::App app("Builds an initial tissue (mean cell volume 1) and writes it (OBJ, VTU, glTF or 3MF by the extension)", "generate");
  std::string kind, out;
  int cells = 0;
  std::uint64_t seed = 1;
  app.add_option("kind", kind, "sheet | vesicle | aggregate")->required();
  app.add_option("--cells", cells, "number of cells (sheet/vesicle: exact; aggregate: exact)")->required();
  constexpr int kMaxCells = 10000000;  // the scene's tissue.cells bound
  app.add_option("--seed", seed, "random seed (same seed, same tissue)");
  std::string order = "spatial";
  app.add_option("--order", order,
                 "numbering of cells and vertices: spatial (along a Morton curve: faster, on two threads much "
                 "faster) or input (the Voronoi seeds' order, the builders' before 2026-12-25); the same tissue "
                 "either way (scene key tissue.order)")
      ->check(CLI::IsMember({"spatial", "input"}));
  app.add_option("-o,--output", out, "output file: .obj, .vtu, .glb, .gltf or .3mf (by its extension)")
      ->required();
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

  if (kind != "sheet" && kind != "vesicle" && kind != "aggregate") {
    std::cerr << "error: generate: unknown tissue kind '" << kind << "' (expected sheet, vesicle or aggregate)\n";
    return 2;
  }
  const std::string ext = lower_ext(out);
  const OutFormat* fmt = nullptr;
  for (const auto& f : kOutFormats)
    if (ext == f.ext) fmt = &f;
  if (!fmt) {
    std::cerr << "error: generate: " << out << ": cannot write '." << ext << "' files; supported extensions:\n";
    for (const auto& f : kOutFormats) std::cerr << "  ." << f.ext << "  " << f.what << "\n";
    std::cerr << "(STL, PLY and OFF as written by assimp hold one mesh for the whole tissue and would lose its "
                 "cells)\n";
    return 2;
  }
  const int minimum = kind == "vesicle" ? 4 : 1;
  if (cells > kMaxCells) {
    std::cerr << "error: generate: --cells must be at most " << kMaxCells << ", got " << cells << "\n";
    return 1;
  }
  if (cells < minimum) {
    std::cerr << "error: generate: --cells must be at least " << minimum << " for a " << kind << ", got " << cells
              << "\n";
    return 1;
  }
  const tv::CellOrder co = order == "input" ? tv::CellOrder::Seeds : tv::CellOrder::Spatial;
  const tv::PolyTissue p = kind == "sheet"     ? tv::build_sheet(cells, seed, co)
                           : kind == "vesicle" ? tv::build_vesicle(cells, seed, co)
                                               : tv::build_aggregate(cells, seed, co);
  const tv::Tissue t = tv::Tissue::from_polys(p, kind);
  const tv::ValidityReport v = tv::check_tissue(t);
  if (!v.valid) {
    std::cerr << "error: generate: the built " << kind << " is not a valid tissue:";
    for (const auto& s : v.problems) std::cerr << "\n  " << s;
    std::cerr << "\n";
    return 1;
  }
  tv::Geometry g;
  tv::compute_geometry(t.topo, t.X, g);
  // each writer throws WriteError (exit 3) when the file cannot be written
  if (ext == "obj") {
    tv::export_obj(out, t.topo, t.X, &t.state.id);
  } else if (ext == "vtu") {
    std::vector<double> id(t.state.id.begin(), t.state.id.end());
    std::vector<double> vol(g.cell_volume.data(), g.cell_volume.data() + g.cell_volume.size());
    tv::export_vtu(out, t.topo, t.X, {{"id", id}, {"volume", vol}}, {false, &t.state.id});  // neighbours as ids
  } else {
    tv::export_assimp(out, fmt->assimp_id, t.topo, t.X, /*triangulate=*/true, &t.state.id);
  }
  std::printf("%s: %d cells, %d faces, %d vertices, mean volume %.6f -> %s\n", kind.c_str(), t.topo.num_cells,
              t.topo.num_faces, t.topo.num_vertices, g.cell_volume.mean(), out.c_str());
  return 0;
}

const tv::cli::Registrar reg("generate", "builds an initial tissue (sheet, vesicle, aggregate) as OBJ", run_generate);

}  // namespace
