// turingvertex check MESH [--json]: import a tissue (mesh or checkpoint), print counts and validity.
#include <iostream>

#include "geometry/geometry.h"
#include "geometry/validity.h"
#include "src/cli.h"
#include "src/json.h"
#include "src/load.h"

namespace {

int run_check(const std::vector<std::string>& args) {
  CLI::App app{"Import a tissue file (any assimp format in the docs/interface.md convention, a VTU written by turingvertex, "
               "or a checkpoint), "
               "print its counts (shared faces among them) and validity. Exit 0 valid, 1 invalid, 2 unreadable. "
               "Warns when the mean cell volume is outside [0.1, 10] v_ref (v_ref = 1).",
               "turingvertex check"};
  std::string path;
  bool as_json = false;
  double scale = 1;
  app.add_option("MESH", path, "tissue file (OBJ/PLY/OFF/... or checkpoint)")->required();
  app.add_flag("--json", as_json, "print one JSON object");
  app.add_option("--scale", scale, "multiply every position by S before checking (as tissue.scale does)");
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

  tv::Tissue t;
  std::vector<std::string> problems, warnings;
  bool built = false;
  tv::ImportInfo info;
  try {
    t = std::move(tv::load_any(path, &info).tissue);
    tv::scale_tissue(t, scale, "--scale");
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
    // the model's unit volume v_ref = 1 (docs/model.md); a scene may set growth.v_ref otherwise
    if (const std::string w = tv::volume_scale_warning(vmean, 1.0, path); !w.empty()) warnings.push_back(w);
    const auto [problem, warning] = tv::joined_check(t, path);
    if (!problem.empty()) problems.push_back(problem);
    if (!warning.empty()) warnings.push_back(warning);
  }
  const bool valid = built && problems.empty();
  if (as_json) {
    std::cout << "{\"cells\":" << (built ? t.topo.num_cells : 0) << ",\"faces\":" << (built ? t.topo.num_faces : 0)
              << ",\"edges\":" << (built ? t.topo.num_edges() : 0) << ",\"vertices\":" << (built ? t.X.cols() : 0)
              << ",\"shared_faces\":" << (built ? t.topo.interior_faces.size() : 0)
              << ",\"triangles_merged\":" << info.triangles_merged << ",\"volume_min\":" << tv::json::num(vmin)
              << ",\"volume_mean\":" << tv::json::num(vmean) << ",\"volume_max\":" << tv::json::num(vmax)
              << ",\"valid\":" << (valid ? "true" : "false") << ",\"problems\":" << tv::json::list(problems)
              << ",\"warnings\":" << tv::json::list(warnings) << "}\n";
  } else {
    if (built) {
      std::cout << path << ": " << t.topo.num_cells << " cells, " << t.topo.num_faces << " faces ("
                << t.topo.interior_faces.size() << " shared), " << t.topo.num_edges() << " edges, " << t.X.cols()
                << " vertices\n";
      std::printf("volume min %.6g mean %.6g max %.6g\n", vmin, vmean, vmax);
      if (info.triangles_read > 0)
        std::cout << "triangle-only file: " << info.triangles_merged << " of " << info.triangles_read
                  << " triangles merged back into polygon faces (docs/formats.md)\n";
    }
    std::cout << (valid ? "valid" : "INVALID") << "\n";
    for (const auto& p : problems) std::cout << "  problem: " << p << "\n";
  }
  for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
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
