// turingvertex check MESH [--json]: import a tissue (mesh or checkpoint), print counts and validity.
#include <iostream>

#include "geometry/geometry.h"
#include "geometry/validity.h"
#include "src/cli.h"
#include "src/json.h"
#include "src/load.h"

namespace {

int run_check(const std::vector<std::string>& args) {
  CLI::App app{"Import a tissue file (any assimp format in the INTERFACE.md convention, a VTU written by turingvertex, "
               "or a checkpoint), "
               "print its counts and validity. Exit 0 valid, 1 invalid, 2 unreadable.",
               "turingvertex check"};
  std::string path;
  bool as_json = false;
  app.add_option("MESH", path, "tissue file (OBJ/PLY/OFF/... or checkpoint)")->required();
  app.add_flag("--json", as_json, "print one JSON object");
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

  tv::Tissue t;
  std::vector<std::string> problems;
  bool built = false;
  try {
    t = std::move(tv::load_any(path).tissue);
    built = true;
  } catch (const tv::InvalidInput& e) {
    problems.push_back(e.what());
  }
  tv::ValidityReport rep;
  double vmin = 0, vmean = 0, vmax = 0;
  if (built) {
    rep = tv::check_tissue(t);
    problems.insert(problems.end(), rep.problems.begin(), rep.problems.end());
    tv::Geometry g;
    tv::compute_geometry(t.topo, t.X, g);
    if (g.cell_volume.size()) {
      vmin = g.cell_volume.minCoeff();
      vmax = g.cell_volume.maxCoeff();
      vmean = g.cell_volume.mean();
    }
  }
  const bool valid = built && problems.empty();
  if (as_json) {
    std::cout << "{\"cells\":" << (built ? t.topo.num_cells : 0) << ",\"faces\":" << (built ? t.topo.num_faces : 0)
              << ",\"edges\":" << (built ? t.topo.num_edges() : 0) << ",\"vertices\":" << (built ? t.X.cols() : 0)
              << ",\"volume_min\":" << tv::json::num(vmin) << ",\"volume_mean\":" << tv::json::num(vmean)
              << ",\"volume_max\":" << tv::json::num(vmax) << ",\"valid\":" << (valid ? "true" : "false")
              << ",\"problems\":" << tv::json::list(problems) << "}\n";
  } else {
    if (built) {
      std::cout << path << ": " << t.topo.num_cells << " cells, " << t.topo.num_faces << " faces ("
                << t.topo.interior_faces.size() << " shared), " << t.topo.num_edges() << " edges, " << t.X.cols()
                << " vertices\n";
      std::printf("volume min %.6g mean %.6g max %.6g\n", vmin, vmean, vmax);
    }
    std::cout << (valid ? "valid" : "INVALID") << "\n";
    for (const auto& p : problems) std::cout << "  problem: " << p << "\n";
  }
  if (!valid) {
    if (!problems.empty()) {
      const std::string& first = problems.front();
      std::cerr << "error: " << (first.rfind(path, 0) == 0 ? "" : path + ": ") << first << "\n";
    }
    return 1;
  }
  return 0;
}

const tv::cli::Registrar reg("check", "import a tissue file, print counts and validity", run_check);

}  // namespace
