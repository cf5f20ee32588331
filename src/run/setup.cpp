#include "src/run/setup.h"

#include <sys/resource.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <time.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "src/load.h"
#include "src/scene/module_params.h"

namespace tv::run {
namespace fs = std::filesystem;

std::string prepare_dir(const scene::Scene& sc, const RunOptions& opt) {
  std::string dir = opt.out_dir;
  bool explicit_dir = !dir.empty();
  if (dir.empty()) dir = sc.text("output", "dir");
  if (dir.empty())
    dir = "runs/" + sc.text("run", "name");
  else
    explicit_dir = true;
  std::error_code ec;
  auto non_empty = [&](const std::string& d) { return fs::exists(d, ec) && !fs::is_empty(d, ec); };
  if (non_empty(dir)) {
    if (explicit_dir && !opt.overwrite)
      throw InvalidInput(dir +
                         ": the run folder exists and is not empty (use --overwrite, or another --out)");
    if (!explicit_dir) {  // default folder: keep earlier runs, take the next free name
      int k = 2;
      while (non_empty(dir + "-" + std::to_string(k))) ++k;
      dir += "-" + std::to_string(k);
    }
  }
  fs::create_directories(dir, ec);
  if (ec) throw WriteError(dir + ": cannot create the run folder: " + ec.message());
  return dir;
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void keep_freed_memory() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);  // glibc's largest allowed value (HEAP_MAX_SIZE / 2)
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

double peak_rss_mb() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // Linux: KiB
}

Tissue make_tissue(const scene::Scene& sc, std::optional<Checkpoint>& cp) {
  const std::string kind = sc.text("tissue", "kind");
  const int n = static_cast<int>(sc.integer("tissue", "cells"));
  const auto seed = static_cast<std::uint64_t>(sc.integer("run", "seed"));
  if (kind == "checkpoint") {
    cp = read_checkpoint(sc.text("tissue", "path"));
    return std::move(cp->tissue);
  }
  // tissue.order: the builders number spatially unless told "input"; a mesh keeps its file's
  // order unless told "spatial" (its cells are then not numbered as in the file)
  const std::string order = sc.text("tissue", "order");
  const CellOrder built = order == "input" ? CellOrder::Seeds : CellOrder::Spatial;
  PolyTissue p;
  if (kind == "sheet")
    p = build_sheet(n, seed, built);
  else if (kind == "vesicle")
    p = build_vesicle(n, seed, built);
  else if (kind == "aggregate")
    p = build_aggregate(n, seed, built);
  else if (kind == "block") {
    const int side = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n)))));
    p = build_block(side, side, 1);
  } else {
    p = import_any(sc.text("tissue", "path"));
  }
  if (order == "spatial" && (kind == "block" || kind == "mesh")) order_spatially(p);  // the others: built so
  // tissue.scale multiplies the positions (a mesh in other units, docs/model.md: length unit v_ref^(1/3))
  const double scale = sc.real("tissue", "scale");
  for (auto& x : p.points) x *= scale;
  return Tissue::from_polys(p, kind == "mesh" ? sc.text("tissue", "path") : kind);
}

std::vector<std::string> tissue_warnings(const scene::Scene& sc, const Tissue& T) {
  std::vector<std::string> w;
  const Geometry& g = T.geometry(kCellGeometry);
  const double v_ref = scene::read_section(sc, "growth", growth::param_table()).v_ref;
  const std::string src = sc.text("tissue", "kind") == "mesh" ? sc.text("tissue", "path") : "tissue";
  if (auto s = volume_scale_warning(g.cell_volume.size() ? g.cell_volume.mean() : 0, v_ref, src); !s.empty())
    w.push_back(s);
  const auto [problem, warning] = joined_check(T, src);
  if (!problem.empty()) w.push_back(problem);
  if (!warning.empty()) w.push_back(warning);
  for (const auto& s : w) std::cerr << "warning: " << s << "\n";
  return w;
}

void apply_stage_settings(scene::Scene& sc, const scene::Stage& st) {
  sc.apply(st);
  for (const auto& a : st.actions) {
    scene::Value v;
    v.kind = scene::Value::Text;
    if (a == "arrest_growth")
      v.text = "arrested";
    else if (a == "constant_growth")
      v.text = "constant";
    else if (a == "activator_growth")
      v.text = "activator";
    else
      continue;
    if (sc.has("growth")) sc.set("growth", "mode", v);
  }
}

}  // namespace tv::run
