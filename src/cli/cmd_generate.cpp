// turingvertex generate sheet|vesicle|aggregate --cells N [--seed S] -o FILE.obj
#include <cstdio>
#include <iostream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "geometry/validity.h"
#include "src/cli.h"

namespace {

int run_generate(const std::vector<std::string>& args) {
  CLI::App app("Builds an initial tissue (mean cell volume 1) and writes it as OBJ", "generate");
  std::string kind, out;
  int cells = 0;
  std::uint64_t seed = 1;
  app.add_option("kind", kind, "sheet | vesicle | aggregate")->required();
  app.add_option("--cells", cells, "number of cells (sheet/vesicle: exact; aggregate: exact)")->required();
  constexpr int kMaxCells = 10000000;  // the scene's tissue.cells bound
  app.add_option("--seed", seed, "random seed (same seed, same tissue)");
  app.add_option("-o,--output", out, "output OBJ file")->required();
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

  if (kind != "sheet" && kind != "vesicle" && kind != "aggregate") {
    std::cerr << "error: generate: unknown tissue kind '" << kind << "' (expected sheet, vesicle or aggregate)\n";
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
  const tv::PolyTissue p = kind == "sheet"     ? tv::build_sheet(cells, seed)
                           : kind == "vesicle" ? tv::build_vesicle(cells, seed)
                                               : tv::build_aggregate(cells, seed);
  const tv::Tissue t = tv::Tissue::from_polys(p, kind);
  const tv::ValidityReport v = tv::check_tissue(t);
  if (!v.valid) {
    std::cerr << "error: generate: the built " << kind << " is not a valid tissue:";
    for (const auto& s : v.problems) std::cerr << "\n  " << s;
    std::cerr << "\n";
    return 1;
  }
  tv::export_obj(out, t.topo, t.X, &t.state.id);  // throws WriteError (exit 3) when unwritable
  tv::Geometry g;
  tv::compute_geometry(t.topo, t.X, g);
  std::printf("%s: %d cells, %d faces, %d vertices, mean volume %.6f -> %s\n", kind.c_str(), t.topo.num_cells,
              t.topo.num_faces, t.topo.num_vertices, g.cell_volume.mean(), out.c_str());
  return 0;
}

const tv::cli::Registrar reg("generate", "builds an initial tissue (sheet, vesicle, aggregate) as OBJ", run_generate);

}  // namespace
