// turingvertex analyze INPUT... : spots and morphology measures (src/analysis/morphology.h) of
// tissues (checkpoints, VTU, meshes) or of every checkpoint in a run folder, as CSV or JSON.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <utility>

#include "geometry/geometry.h"
#include "src/analysis/analysis.h"
#include "src/analysis/classify.h"
#include "src/analysis/morphology.h"
#include "src/checkpoint.h"
#include "src/cli.h"
#include "src/json.h"
#include "src/load.h"
#include "src/scene/module_params.h"

namespace fs = std::filesystem;

namespace {

struct Row {
  std::string file;
  double t = 0;
  int cells = 0;
  tv::analysis::Spots spots;
  tv::analysis::SpotPlacement placement;
  tv::analysis::Morphology morph;
  tv::analysis::OuterSurface surface;  // not closed: the morphology measures are not taken
  tv::analysis::Classification cls;    // the paper's category (closed surfaces only)
};

// Per-cell concentration of `species` (m / v from the state, or a VTU's conc_<species> field);
// empty when the tissue carries no species at all. Throws InvalidInput when it carries species
// but not this one.
std::vector<double> concentration(const tv::LoadedTissue& lt, const tv::Geometry& g,
                                  const std::string& species, const std::string& path) {
  const tv::Tissue& T = lt.tissue;
  std::vector<double> conc;
  const auto& sp = T.state.species;
  const auto it = std::find(sp.begin(), sp.end(), species);
  if (it != sp.end() && T.state.m.cols() == T.num_cells()) {
    const int a = static_cast<int>(it - sp.begin());
    for (int j = 0; j < T.num_cells(); ++j) conc.push_back(T.state.m(a, j) / g.cell_volume[j]);
    return conc;
  }
  if (lt.fields.count("conc_" + species)) return lt.fields.at("conc_" + species);
  std::string have;
  for (const auto& s : sp) have += (have.empty() ? "" : ", ") + s;
  for (const auto& [name, v] : lt.fields)
    if (name.rfind("conc_", 0) == 0) have += (have.empty() ? "" : ", ") + name.substr(5);
  if (!have.empty())
    throw tv::InvalidInput(path + ": no species " + species + " to count spots of (it has " + have +
                           "; choose one with --species)");
  return conc;
}

Row analyse(const std::string& path, const std::string& species, double threshold,
            const tv::analysis::MorphologyParams& mp, const tv::analysis::ClassifyParams& cp) {
  Row row;
  row.file = path;
  tv::LoadedTissue lt;
  if (tv::is_checkpoint(path)) {
    tv::Checkpoint ck = tv::read_checkpoint(path);
    row.t = ck.clock.t;
    lt.tissue = std::move(ck.tissue);
    lt.kind = "checkpoint";
  } else {
    lt = tv::load_any(path);
  }
  const tv::Tissue& T = lt.tissue;
  tv::Geometry g;
  tv::compute_geometry(T.topo, T.X, g);
  row.cells = T.num_cells();
  const std::vector<double> conc = concentration(lt, g, species, path);
  if (!conc.empty()) {
    row.spots = tv::analysis::find_spots(T.topo, conc, threshold);
    row.placement = tv::analysis::spot_placement(T.topo, conc, threshold);
  }
  row.surface = tv::analysis::outer_surface_closure(T.topo, g);
  if (!row.surface.closed) {
    std::fprintf(
        stderr,
        "note: %s: %s; protrusions, undulation and the base sphere are measured only on a closed outer "
        "surface (vesicle, aggregate), so they are left empty\n",
        path.c_str(), row.surface.reason.c_str());
    return row;
  }
  const auto curv = tv::analysis::mean_curvature(T.topo, T.X, g);
  row.morph = tv::analysis::morphology(T.topo, g, curv, mp);
  row.cls = tv::analysis::classify(row.morph, cp);
  return row;
}

// Shares of the active cells inside the tissue and on a sheet's rim, as text ("" / null when
// there is no active cell, or for the rim when the tissue has no face labels).
// Shares of the active cells inside the tissue and on a sheet's rim, then the same over all
// cells (the baseline to compare with), as text ("" when there is no cell to count, or for the
// rim when the tissue has no face labels).
std::array<std::string, 4> placement_shares(const tv::analysis::SpotPlacement& p) {
  auto share = [](int k, int n) {
    if (n <= 0 || k < 0) return std::string();
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", double(k) / n);
    return std::string(b);
  };
  return {share(p.interior, p.active), share(p.rim, p.active), share(p.cells_interior, p.cells),
          share(p.cells_rim, p.cells)};
}

struct AnalyzeOptions {
  std::vector<std::string> inputs;
  bool as_json = false;
  double threshold = 0.5;
  std::string species;  // "": a run folder's output.species, else A
  tv::analysis::MorphologyParams mp;
  tv::analysis::ClassifyParams cp;
};

void add_analyze_options(CLI::App& app, AnalyzeOptions& o) {
  app.add_option("INPUT", o.inputs, "tissue files or run folders")->required();
  app.add_flag("--json", o.as_json, "print JSON (with each protrusion) instead of CSV");
  app.add_option("--species", o.species,
                 "species whose spots are counted (default: a run folder's output.species from its "
                 "scene.toml, else A)");
  app.add_option("--threshold", o.threshold,
                 "spot threshold on the species' concentration (default rho_sw = 0.5)")
      ->check(tv::cli::finite_in(0, 1e300));
  app.add_option("--height", o.mp.height_threshold,
                 "protrusion height threshold above the base sphere (default 1)")
      ->check(tv::cli::finite_in(0, 1e300, true));
  app.add_option(
         "--base-quantile", o.mp.base_quantile,
         "the base sphere is fitted to the nodes at or below this quantile of radial distance (default 0.5)")
      ->check(tv::cli::finite_in(0, 1));
  app.add_option("--min-length", o.cp.min_length,
                 "class: a protrusion at least this high is a tube or a rounded protrusion (default 2)")
      ->check(tv::cli::finite_in(0, 1e300));
  app.add_option("--thick-diameter", o.cp.thick_diameter,
                 "class: tubes with this median diameter or more are thick (default 6)")
      ->check(tv::cli::finite_in(0, 1e300, true));
  app.add_option("--undulation-min", o.cp.undulation_min,
                 "class: undulation index at or above this is an undulation (default 0.015)")
      ->check(tv::cli::finite_in(0, 1e300, true));
}

// The files to analyse with their species: --species, else the run folder's output.species, else
// A. False (after a message) when a folder holds no checkpoint.
bool list_inputs(const AnalyzeOptions& o, std::vector<std::pair<std::string, std::string>>& files) {
  for (const auto& in : o.inputs) {
    if (fs::is_directory(in)) {
      std::string sp = o.species;
      if (sp.empty()) sp = tv::scene::run_folder_species(in);
      if (sp.empty()) sp = "A";
      std::vector<std::string> cps;
      for (const auto& e : fs::directory_iterator(in)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("checkpoint_", 0) == 0 && e.path().extension() == ".tvc")
          cps.push_back(e.path().string());
      }
      std::sort(cps.begin(), cps.end());
      if (cps.empty()) {
        std::cerr << "error: " << in
                  << ": no checkpoint_NNNN.tvc in this folder (was output.checkpoint off?)\n";
        return false;
      }
      for (const auto& c : cps) files.emplace_back(c, sp);
    } else {
      files.emplace_back(in, o.species.empty() ? "A" : o.species);
    }
  }
  return true;
}

void print_json(const std::vector<Row>& rows) {
  namespace json = tv::json;
  std::ostringstream s;
  s << "[\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    const auto& m = r.morph;
    s << "  {\"file\": " << json::str(r.file) << ", \"t\": " << json::num(r.t) << ", \"cells\": " << r.cells
      << ", \"spots\": " << r.spots.count << ", \"spot_sizes\": [";
    for (std::size_t k = 0; k < r.spots.sizes.size(); ++k) s << (k ? ", " : "") << r.spots.sizes[k];
    const auto sh = placement_shares(r.placement);
    auto val = [](const std::string& v) { return v.empty() ? std::string("null") : v; };
    s << "], \"active_cells\": " << r.placement.active << ", \"active_interior_share\": " << val(sh[0])
      << ", \"active_rim_share\": " << val(sh[1]) << ", \"interior_share_all\": " << val(sh[2])
      << ", \"rim_share_all\": " << val(sh[3])
      << ", \"outer_surface\": " << json::str(r.surface.closed ? "closed" : "open");
    if (!r.surface.closed) {
      s << ", \"outer_surface_note\": " << json::str(r.surface.reason)
        << ", \"surface_nodes\": " << r.surface.faces
        << ", \"base_radius\": null, \"mean_radius\": null, \"undulation\": null, "
           "\"negative_curvature_fraction\": null, \"branched\": null, \"mean_tube_diameter\": null, "
           "\"max_length\": null, \"class\": null, \"class_reason\": null, \"protrusions\": null}"
        << (i + 1 < rows.size() ? "," : "") << "\n";
      continue;
    }
    s << ", \"surface_nodes\": " << m.surface_nodes << ", \"base_radius\": " << json::num(m.base_radius)
      << ", \"mean_radius\": " << json::num(m.mean_radius) << ", \"undulation\": " << json::num(m.undulation)
      << ", \"negative_curvature_fraction\": " << json::num(m.negative_curvature_fraction)
      << ", \"branched\": " << m.branched << ", \"mean_tube_diameter\": " << json::num(m.mean_diameter)
      << ", \"max_length\": " << json::num(m.max_length)
      << ", \"class\": " << json::str(tv::analysis::class_name(r.cls.cls))
      << ", \"class_reason\": " << json::str(r.cls.reason) << ", \"protrusions\": [";
    for (std::size_t k = 0; k < m.protrusions.size(); ++k) {
      const auto& p = m.protrusions[k];
      s << (k ? ", " : "") << "{\"nodes\": " << p.nodes << ", \"length\": " << json::num(p.length)
        << ", \"diameter\": " << json::num(p.diameter) << ", \"aspect\": " << json::num(p.aspect)
        << ", \"tips\": " << p.tips << ", \"axis\": [" << json::num(p.axis.x()) << ", "
        << json::num(p.axis.y()) << ", " << json::num(p.axis.z()) << "]}";
    }
    s << "]}" << (i + 1 < rows.size() ? "," : "") << "\n";
  }
  s << "]\n";
  std::cout << s.str();
}

void print_csv(const std::vector<Row>& rows) {
  std::printf(
      "file,t,cells,spots,mean_spot_size,active_cells,interior_share,rim_share,interior_share_all,rim_"
      "share_all,"
      "protrusions,tubes,branched,"
      "max_length,mean_tube_diameter,"
      "undulation,negative_curvature_fraction,base_radius,mean_radius,class,outer_surface\n");
  for (const Row& r : rows) {
    const auto& m = r.morph;
    double mean_spot = 0;
    for (int k : r.spots.sizes) mean_spot += k;
    if (r.spots.count) mean_spot /= r.spots.count;
    const auto sh = placement_shares(r.placement);
    std::printf("%s,%.10g,%d,%d,%.6g,%d,%s,%s,%s,%s,", r.file.c_str(), r.t, r.cells, r.spots.count, mean_spot,
                r.placement.active, sh[0].c_str(), sh[1].c_str(), sh[2].c_str(), sh[3].c_str());
    if (!r.surface.closed) {  // morphology columns empty: no closed surface to measure against
      std::printf(",,,,,,,,,,open\n");
      continue;
    }
    int tubes = 0;
    for (const auto& p : m.protrusions) tubes += p.aspect >= 1;
    std::printf("%zu,%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%s,closed\n", m.protrusions.size(), tubes,
                m.branched, m.max_length, m.mean_diameter, m.undulation, m.negative_curvature_fraction,
                m.base_radius, m.mean_radius, tv::analysis::class_name(r.cls.cls));
  }
}

int run_analyze(const std::vector<std::string>& args) {
  CLI::App app{
      "Spot and morphology measures of tissues: checkpoints, VTU or meshes, or a run folder (every "
      "checkpoint_NNNN.tvc in it, in order). Prints CSV (one row per input) or, with --json, a JSON list "
      "with every protrusion. Measures: figures/README.md.",
      "turingvertex analyze"};
  AnalyzeOptions o;
  add_analyze_options(app, o);
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  tv::analysis::validate(o.cp);
  std::vector<std::pair<std::string, std::string>> files;  // (file, species)
  if (!list_inputs(o, files)) return 2;
  // Unreadable (ReadError, exit 2) and invalid (InvalidInput, exit 1) inputs are reported by main().
  std::vector<Row> rows;
  for (const auto& [f, sp] : files) rows.push_back(analyse(f, sp, o.threshold, o.mp, o.cp));
  if (o.as_json)
    print_json(rows);
  else
    print_csv(rows);
  return 0;
}

const tv::cli::Registrar reg("analyze", "spot and morphology measures of tissues or run folders",
                             run_analyze);

}  // namespace
