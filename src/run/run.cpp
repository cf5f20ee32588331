#include "src/run/run.h"

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/topology.h"
#include "src/analysis/analysis.h"
#include "src/checkpoint.h"
#include "src/growth/growth.h"
#include "src/json.h"
#include "src/load.h"
#include "src/mechanics/mechanics.h"
#include "src/random/random.h"
#include "src/run/frames.h"
#include "src/run/progress.h"
#include "src/run/report.h"
#include "src/run/state_check.h"
#include "src/scene/module_params.h"
#include "src/turing/turing.h"

namespace tv {
namespace fs = std::filesystem;
namespace {

// SIGINT / SIGTERM: the run stops at the next step boundary with status "interrupted" (exit
// code 128 + signal: 130 for SIGINT, 143 for SIGTERM), naming the last checkpoint written.
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) { g_signal = sig; }

struct StopSignals {
  using Handler = void (*)(int);
  Handler old_int, old_term;
  StopSignals() {
    g_signal = 0;
    old_int = std::signal(SIGINT, on_stop_signal);
    old_term = std::signal(SIGTERM, on_stop_signal);
  }
  ~StopSignals() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
};

// Everything the next step depends on beyond the tissue: module state and random streams
// (src/module_state.h), kept in RunClock::extra.
template <class M>
void save_module(const M& m, const Tissue& T, StateMap& out) {
  if (m) m->save_state(T, out);
}

std::string fmt17(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string numbered(const std::string& stem, int n, const std::string& ext) {
  char b[16];
  std::snprintf(b, sizeof b, "%04d", n);
  return stem + "_" + b + ext;
}

// Picks the run folder and makes sure nothing already there is overwritten by accident.
std::string prepare_dir(const scene::Scene& sc, const RunOptions& opt) {
  std::string dir = opt.out_dir;
  bool explicit_dir = !dir.empty();
  if (dir.empty()) dir = sc.text("output", "dir");
  if (dir.empty()) dir = "runs/" + sc.text("run", "name");
  else explicit_dir = true;
  std::error_code ec;
  auto non_empty = [&](const std::string& d) { return fs::exists(d, ec) && !fs::is_empty(d, ec); };
  if (non_empty(dir)) {
    if (explicit_dir && !opt.overwrite)
      throw InvalidInput(dir + ": the run folder exists and is not empty (use --overwrite, or another --out)");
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
  PolyTissue p;
  if (kind == "sheet") p = build_sheet(n, seed);
  else if (kind == "vesicle") p = build_vesicle(n, seed);
  else if (kind == "aggregate") p = build_aggregate(n, seed);
  else if (kind == "block") {
    const int side = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n)))));
    p = build_block(side, side, 1);
  } else p = import_tissue(sc.text("tissue", "path"));
  // tissue.scale multiplies the positions (a mesh in other units, docs/model.md: length unit v_ref^(1/3))
  const double scale = sc.real("tissue", "scale");
  for (auto& x : p.points) x *= scale;
  return Tissue::from_polys(p, kind == "mesh" ? sc.text("tissue", "path") : kind);
}

// Warnings about the initial tissue, printed and kept for summary.json: cells far from v_ref in
// volume (wrong units), cells that share no face (a tissue that is not joined).
std::vector<std::string> tissue_warnings(const scene::Scene& sc, const Tissue& T) {
  std::vector<std::string> w;
  Geometry g;
  compute_geometry(T.topo, T.X, g);
  const double v_ref = sc.has("growth") ? sc.real("growth", "v_ref") : 1.0;
  const std::string src = sc.text("tissue", "kind") == "mesh" ? sc.text("tissue", "path") : "tissue";
  if (auto s = volume_scale_warning(g.cell_volume.size() ? g.cell_volume.mean() : 0, v_ref, src); !s.empty())
    w.push_back(s);
  const auto [problem, warning] = joined_check(T, src);
  if (!problem.empty()) w.push_back(problem);
  if (!warning.empty()) w.push_back(warning);
  for (const auto& s : w) std::cerr << "warning: " << s << "\n";
  return w;
}

struct Modules {
  std::unique_ptr<mech::Mechanics> mechanics;
  std::unique_ptr<chem::Turing> turing;
  std::unique_ptr<growth::Growth> growth;
  std::optional<topo::ReconnectionParams> reconnection;
  std::optional<topo::DivisionParams> division;
  double reconnection_interval = 1;
};

using scene::growth_params;
using scene::mechanics_params;
using scene::turing_params;

// A stage's `set` entries and its growth-mode actions, written into the scene.
void apply_stage_settings(scene::Scene& sc, const scene::Stage& st) {
  sc.apply(st);
  for (const auto& a : st.actions) {
    scene::Value v;
    v.kind = scene::Value::Text;
    if (a == "arrest_growth") v.text = "arrested";
    else if (a == "constant_growth") v.text = "constant";
    else if (a == "activator_growth") v.text = "activator";
    else continue;
    if (sc.has("growth")) sc.set("growth", "mode", v);
  }
}


struct Series {
  std::ofstream f;
  std::vector<std::string> species;
  void open(const std::string& path, const std::vector<std::string>& sp) {
    species = sp;
    f.open(path, std::ios::trunc);
    if (!f) throw WriteError(path + ": cannot open for writing");
    f << "t,cells,vertices,spots,energy";
    for (const auto& s : sp) f << ",conc_" << s << "_mean,conc_" << s << "_min,conc_" << s << "_max";
    f << ",ih,hi,divisions,rejected_ops,wall_s\n";
  }
};

}  // namespace

RunResult run_scene(scene::Scene& sc, const RunOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto wall0 = clock::now();
  RunResult res;
  res.dir = prepare_dir(sc, opt);
  const std::string dir = res.dir;
  write_file_atomic(dir + "/scene.toml", sc.resolved_toml());

  std::optional<Checkpoint> cp;
  Tissue T = make_tissue(sc, cp);
  const std::vector<std::string> warnings = tissue_warnings(sc, T);
  // tissue.restart = "new": a new experiment on a checkpointed tissue (clock from 0, stages and
  // RNG afresh, concentrations kept); "continue": the checkpoint's run goes on bit-identically.
  const bool fresh_from_checkpoint = cp && sc.text("tissue", "restart") == "new";
  if (fresh_from_checkpoint) cp.reset();
  RunClock clk;
  // one stream per purpose, derived from run.seed (geometry/random_stream.h, docs/random.md)
  rnd::Streams streams(static_cast<std::uint64_t>(sc.integer("run", "seed")));
  Modules M;
  const double t_end = sc.real("run", "t_end");
  const double every = sc.real("output", "every");

  // A restarted run re-applies the stages already passed (their settings, not their actions),
  // so the scene is in the state it had when the checkpoint was written.
  std::vector<bool> stage_done(sc.stages().size(), false);
  if (cp) {
    for (std::size_t k = 0; k < sc.stages().size(); ++k)
      if (sc.stages()[k].t <= cp->clock.t + 1e-12 * std::max(1.0, cp->clock.t)) {
        apply_stage_settings(sc, sc.stages()[k]);
        stage_done[k] = true;
      }
  }

  // ---- modules: only those the scene names are built ----
  if (sc.has("turing")) M.turing = std::make_unique<chem::Turing>(turing_params(sc));
  if (sc.has("mechanics")) M.mechanics = std::make_unique<mech::Mechanics>(mechanics_params(sc));
  if (sc.has("growth")) M.growth = std::make_unique<growth::Growth>(growth_params(sc));
  if (sc.has("division")) M.division = topo::DivisionParams{sc.real("division", "v_th")};
  if (sc.has("reconnection")) {
    M.reconnection = topo::ReconnectionParams{sc.real("reconnection", "dl_th")};
    M.reconnection_interval = sc.real("reconnection", "interval");
  }

  if (cp) {
    clk = cp->clock;
    if (clk.format < 2)
      throw InvalidInput(sc.text("tissue", "path") +
                         ": a format-1 checkpoint (one random stream shared by every consumer) cannot be continued "
                         "under independent streams; use tissue.restart = \"new\" (a new experiment on its tissue), "
                         "or rerun from the start");
    try {
      streams.load_state(clk.extra);
      if (M.turing) {
        M.turing->set_time(clk.t);
        M.turing->load_state(T, clk.extra);
      }
    } catch (const InvalidInput& e) {
      throw InvalidInput(sc.text("tissue", "path") + ": " + e.what());
    }
  } else {
    const bool keep_m = fresh_from_checkpoint && M.turing && T.state.species == M.turing->params_species() &&
                        T.state.m.cols() == T.num_cells();
    if (M.turing && !keep_m) M.turing->initialise(T, static_cast<std::uint64_t>(sc.integer("run", "seed")));
    std::string v_eq = sc.text("tissue", "v_eq");
    if (v_eq == "auto") v_eq = M.growth ? "cycle" : (fresh_from_checkpoint ? "keep" : "one");
    Geometry g0;
    compute_geometry(T.topo, T.X, g0);
    const double v_th = sc.has("division") ? sc.real("division", "v_th") : 4.0 / 3.0;
    for (int j = 0; j < T.num_cells(); ++j) {
      if (v_eq == "one") T.state.v_eq[j] = sc.has("growth") ? sc.real("growth", "v_ref") : 1.0;
      else if (v_eq == "volume") T.state.v_eq[j] = g0.cell_volume[j];
      else if (v_eq == "keep") continue;
      else T.state.v_eq[j] = v_th / 2 + rnd::uniform01(streams.get("tissue.v_eq")) * v_th / 2;
    }
  }
  if (M.mechanics) M.mechanics->topology_changed(T);
  if (cp && M.mechanics) {
    try {
      M.mechanics->load_state(T, clk.extra);
    } catch (const InvalidInput& e) {
      throw InvalidInput(sc.text("tissue", "path") + ": " + e.what());
    }
  }

  const bool want_frames = sc.has("output.frames");
  FrameSpec frames;
  if (want_frames) frames = frame_spec(sc);
  Series series;
  series.open(dir + "/series.csv", T.state.species);
  std::string pvd_entries;
  topo::OpStats interval_ops, total_ops;
  const bool coupled = M.mechanics || M.growth || M.reconnection || M.division;
  const double dt_couple = sc.real("run", "dt");
  // reconnection at k * interval, k = 1, 2, ...: the same instants for a fresh and a restarted run
  long next_reconnect_k = static_cast<long>(std::floor(clk.t / M.reconnection_interval + 1e-9)) + 1;
  ProgressOptions popt;
  popt.quiet = opt.quiet;
  popt.every_s = sc.real("run", "progress_every");
  Progress progress(popt, clk.t, t_end);
  Geometry g;

  std::string last_checkpoint;  // file name of the last checkpoint written by this run
  int last_output = -1;  // the last output written (every guard passed up to it)
  double last_output_t = 0;
  double mech_err_carried = 0;  // error estimates of mechanics modules replaced by stages
  auto write_outputs = [&](int n) {
    compute_geometry(T.topo, T.X, g);
    const Compiled& c = T.topo;
    const CellState& st = T.state;
    const int nc = c.num_cells, ns = static_cast<int>(st.species.size());
    Eigen::MatrixXd conc(ns, nc);
    for (int k = 0; k < ns; ++k)
      for (int j = 0; j < nc; ++j) conc(k, j) = st.m(k, j) / g.cell_volume[j];
    const std::vector<double> curv = analysis::mean_curvature(c, T.X, g);
    std::vector<int> neighbours(nc, 0);
    for (int f : c.interior_faces) {
      ++neighbours[c.face_cell0[f]];
      ++neighbours[c.face_cell1[f]];
    }
    int spots = 0;
    if (ns > 0) {
      const double thr = sc.has("growth") ? sc.real("growth", "rho_sw") : 0.5;
      // the activator: species "A" (Gierer-Meinhardt, Schnakenberg), else the first species
      int row = 0;
      for (int k = 0; k < ns; ++k)
        if (st.species[k] == "A") row = k;
      std::vector<double> a(nc);
      for (int j = 0; j < nc; ++j) a[j] = conc(row, j);  // conc is column-major: rows are strided
      spots = analysis::find_spots(c, a, thr).count;
    }
    const double wall = std::chrono::duration<double>(clock::now() - wall0).count();
    auto& f = series.f;
    f << fmt17(clk.t) << "," << nc << "," << T.X.cols() << "," << spots << ",";
    if (M.mechanics) f << fmt17(M.mechanics->energy(T));
    for (int k = 0; k < ns; ++k)
      f << "," << fmt17(conc.row(k).mean()) << "," << fmt17(conc.row(k).minCoeff()) << "," << fmt17(conc.row(k).maxCoeff());
    f << "," << interval_ops.ih << "," << interval_ops.hi << "," << interval_ops.divisions << ","
      << interval_ops.rejected_total() << "," << fmt17(wall) << "\n";
    f.flush();
    total_ops.ih += interval_ops.ih;
    total_ops.hi += interval_ops.hi;
    total_ops.divisions += interval_ops.divisions;
    for (const auto& [k, v] : interval_ops.rejected) total_ops.rejected[k] += v;
    interval_ops = topo::OpStats{};
    if (sc.boolean("output", "cells")) {
      std::ostringstream s;
      s << "id,parent,birth_t,cx,cy,cz,volume,area,v_eq";
      for (const auto& sp : st.species) s << ",m_" << sp;
      for (const auto& sp : st.species) s << ",conc_" << sp;
      s << ",curvature,neighbours\n";
      for (int j = 0; j < nc; ++j) {
        s << st.id[j] << "," << st.parent[j] << "," << fmt17(st.birth_t[j]) << "," << fmt17(g.cell_centroid(0, j)) << ","
          << fmt17(g.cell_centroid(1, j)) << "," << fmt17(g.cell_centroid(2, j)) << "," << fmt17(g.cell_volume[j]) << ","
          << fmt17(g.cell_area[j]) << "," << fmt17(st.v_eq[j]);
        for (int k = 0; k < ns; ++k) s << "," << fmt17(st.m(k, j));
        for (int k = 0; k < ns; ++k) s << "," << fmt17(conc(k, j));
        s << "," << fmt17(curv[j]) << "," << neighbours[j] << "\n";
      }
      write_file_atomic(dir + "/" + numbered("cells", n, ".csv"), s.str());
    }
    if (sc.boolean("output", "adjacency")) {
      std::ostringstream s;
      s << "cell_a,cell_b,shared_area\n";
      for (int fi : c.interior_faces)
        s << st.id[c.face_cell0[fi]] << "," << st.id[c.face_cell1[fi]] << "," << fmt17(g.face_area[fi]) << "\n";
      write_file_atomic(dir + "/" + numbered("adjacency", n, ".csv"), s.str());
    }
    if (sc.boolean("output", "vtu")) {
      CellFields fields;
      fields.emplace_back("id", std::vector<double>(st.id.begin(), st.id.end()));
      fields.emplace_back("volume", std::vector<double>(g.cell_volume.data(), g.cell_volume.data() + nc));
      fields.emplace_back("v_eq", st.v_eq);
      for (int k = 0; k < ns; ++k) {
        fields.emplace_back("m_" + st.species[k], std::vector<double>(nc));
        fields.emplace_back("conc_" + st.species[k], std::vector<double>(nc));
        for (int j = 0; j < nc; ++j) {
          fields[fields.size() - 2].second[j] = st.m(k, j);
          fields.back().second[j] = conc(k, j);
        }
      }
      fields.emplace_back("curvature", curv);
      const std::string name = numbered("tissue", n, ".vtu");
      export_vtu(dir + "/" + name, c, T.X, fields);
      pvd_entries += "<DataSet timestep=\"" + fmt17(clk.t) + "\" file=\"" + name + "\"/>\n";
      write_file_atomic(dir + "/tissue.pvd",
                        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n<Collection>\n" +
                            pvd_entries + "</Collection>\n</VTKFile>\n");
    }
    if (sc.boolean("output", "checkpoint")) {
      clk.next_output = n + 1;
      clk.next_output_t = (n + 1) * every;
      streams.save_state(clk.extra);
      save_module(M.mechanics, T, clk.extra);
      save_module(M.turing, T, clk.extra);
      const std::string name = numbered("checkpoint", n, ".tvc");
      write_checkpoint(dir + "/" + name, T, clk, opt.scene_text);
      last_checkpoint = name;
    }
    if (want_frames) {
      std::vector<double> scalar = frame_scalar(frames, T, g, curv);
      std::error_code ec;
      fs::create_directories(dir + "/frames", ec);
      write_frame(frames, T, g, scalar, clk.t, dir + "/frames/" + numbered("frame", n, ".png"));
    }
    last_output = n;
    last_output_t = clk.t;
  };

  std::string error;
  const StopSignals stop_signals;
  long steps = 0;
  int out_n = clk.next_output;
  run::StateCheck state_check(M.reconnection);  // no invalid state is written (state_check.h)
  try {
    state_check.initial(T, clk.t);
    if (!cp) {
      clk.next_output = 0;
      write_outputs(out_n++);
    }
    progress.update({clk.t, T.num_cells(), steps, std::nullopt});  // a log shows the run has started
    const double eps = 1e-12 * std::max(1.0, t_end);
    while (clk.t < t_end - eps) {
      if (g_signal) break;  // SIGINT / SIGTERM: stop at this step boundary
      // next event: output, stage, end
      double t_next = std::min(t_end, out_n * every);
      for (std::size_t k = 0; k < sc.stages().size(); ++k)
        if (!stage_done[k]) t_next = std::min(t_next, std::max(sc.stages()[k].t, clk.t));
      if (coupled && clk.t + dt_couple < t_next) {
        t_next = clk.t + dt_couple;
        // snap onto the coming event instead of leaving a sliver step (keeps output times exact)
        double event = std::min(t_end, out_n * every);
        for (std::size_t k = 0; k < sc.stages().size(); ++k)
          if (!stage_done[k]) event = std::min(event, std::max(sc.stages()[k].t, clk.t));
        if (event - t_next < 1e-6 * dt_couple) t_next = event;
      }
      const double h = t_next - clk.t;
      if (h > eps) {
        bool topology_changed = false;
        if (M.mechanics) {
          M.mechanics->advance(T, h);
          const topo::OpStats s = M.mechanics->take_reconnection_ops();  // passes at threshold crossings
          interval_ops += s;
          topology_changed = s.ih + s.hi > 0;
        }
        if (M.turing || M.growth) compute_geometry(T.topo, T.X, g);
        if (M.turing) M.turing->advance(T, g, h);
        if (M.growth) M.growth->advance(T, g, h, streams.get("growth.noise"));
        clk.t = t_next;
        ++steps;
        ++clk.step;
        if (M.division && M.growth) {
          for (int cell : M.growth->cells_to_divide(T))
            topology_changed |= topo::divide_cell(T, cell, clk.t, *M.division, interval_ops);
        }
        if (M.reconnection && clk.t >= next_reconnect_k * M.reconnection_interval - eps) {
          const topo::OpStats s = topo::reconnect_pass(T, *M.reconnection);
          interval_ops.ih += s.ih;
          interval_ops.hi += s.hi;
          for (const auto& [k, v] : s.rejected) interval_ops.rejected[k] += v;
          topology_changed |= (s.ih + s.hi) > 0;
          ++next_reconnect_k;
        }
        const bool output_due = clk.t >= out_n * every - eps || clk.t >= t_end - eps;
        topology_changed |= state_check.after_step(T, clk.t, output_due, interval_ops);
        if (topology_changed) {
          if (M.mechanics) M.mechanics->topology_changed(T);
          if (M.turing) M.turing->geometry_changed();
        }
        if (!T.X.allFinite())
          throw SimulationError("non-finite vertex position at t = " + fmt17(clk.t) + " (step " + std::to_string(clk.step) + ")");
      }
      // stages due now
      for (std::size_t k = 0; k < sc.stages().size(); ++k) {
        if (stage_done[k] || sc.stages()[k].t > clk.t + eps) continue;
        const scene::Stage& stg = sc.stages()[k];
        apply_stage_settings(sc, stg);
        for (const auto& a : stg.actions) {
          if (a == "randomise" && M.turing) {
            compute_geometry(T.topo, T.X, g);
            M.turing->randomise(T, g, streams.get("stage." + std::to_string(k) + ".randomise"));
          }
        }
        if (M.growth) M.growth->set_params(growth_params(sc));
        if (M.turing && !stg.set.empty()) M.turing->set_params(turing_params(sc));
        if (M.mechanics && !stg.set.empty()) {
          const auto me = M.mechanics->error_estimate();
          if (std::isfinite(me.absolute)) mech_err_carried += me.absolute;
          M.mechanics = std::make_unique<mech::Mechanics>(mechanics_params(sc));
          M.mechanics->topology_changed(T);
        }
        stage_done[k] = true;
      }
      if (clk.t >= out_n * every - eps || clk.t >= t_end - eps) write_outputs(out_n++);
      std::optional<double> err_now;  // the chemistry's running error estimate, on the progress line
      if (M.turing) err_now = collect_error_estimate(M.turing.get(), nullptr, 0).chem.absolute;
      progress.update({clk.t, T.num_cells(), steps, err_now});
    }
    progress.finish();
  } catch (const std::exception& e) {
    // Any exception inside the loop (a blow-up, growth refusing a value mid-run, an output that
    // cannot be written) ends the run "failed" with its message, and summary.json is still written.
    // Exit codes as main() gives them: 3 a write failure, 2 unreadable input, else 1.
    error = e.what();
    res.exit_code = dynamic_cast<const WriteError*>(&e) ? 3 : dynamic_cast<const ReadError*>(&e) ? 2 : 1;
    progress.finish();
    std::cerr << "error: " << error << "\n  (the last trustworthy output: "
              << (last_output < 0
                      ? std::string("none")
                      : "number " + std::to_string(last_output) + " at t = " + fmt17(last_output_t))
              << ", in " << dir << ")\n";
  }
  const int stop_signal = g_signal;
  if (stop_signal && error.empty()) {
    res.exit_code = 128 + stop_signal;
    progress.finish();
    std::cerr << "interrupted (signal " << stop_signal << ") at t = " << fmt17(clk.t) << "; last checkpoint: "
              << (last_checkpoint.empty() ? "none" : dir + "/" + last_checkpoint) << "\n";
  }
  if (want_frames && sc.boolean("output.frames", "movie") && error.empty() && !stop_signal)
    make_movie(dir + "/frames", dir + "/movie.mp4", frames.fps);
  const double wall = std::chrono::duration<double>(clock::now() - wall0).count();
  const double cpu_s = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  const RunErrorEstimate err_est =
      collect_error_estimate(M.turing.get(), M.mechanics.get(), mech_err_carried);
  if (!opt.quiet)  // the last progress line: CPU time beside the run's own error estimate
    std::fprintf(stderr, "%s\n", final_progress_line(err_est, clk.t, t_end, cpu_s, !error.empty()).c_str());
  std::ostringstream s;
  s << "{\n  \"status\": " << json::str(!error.empty() ? "failed" : stop_signal ? "interrupted" : "ok")
    << ",\n  \"error\": " << json::str(error) << ",\n  \"last_checkpoint\": " << json::str(last_checkpoint)
    << ",\n  \"t\": " << json::num(clk.t) << ",\n  \"t_end\": " << json::num(t_end) << ",\n  \"steps\": " << steps
    << ",\n  \"chemistry_steps\": " << (M.turing ? M.turing->total_steps() : 0)
    << ",\n  \"chemistry_rejected\": " << (M.turing ? M.turing->rejected_steps() : 0)
    << ",\n  \"chemistry_solver_iterations\": " << (M.turing ? M.turing->solver_iterations() : 0)
    << ",\n  \"cpu_s\": " << json::num(cpu_s) << ",\n  " << error_estimate_json(err_est)
    << ",\n  \"last_good_output\": "
    << (last_output < 0
            ? std::string("null")
            : "{\"index\": " + std::to_string(last_output) + ", \"t\": " + json::num(last_output_t) + "}")
    << ",\n  \"peak_rss_mb\": " << json::num(peak_rss_mb()) << ",\n  \"outputs\": " << out_n
    << ",\n  \"cells\": " << T.num_cells() << ",\n  \"vertices\": " << T.X.cols()
    << ",\n  \"modules\": " << json::list(sc.sections()) << ",\n  \"wall_s\": " << json::num(wall)
    << ",\n  \"ih\": " << total_ops.ih << ",\n  \"hi\": " << total_ops.hi << ",\n  \"divisions\": " << total_ops.divisions
    << ",\n  \"state_check\": " << state_check.json() << ",\n  \"rejected_by_reason\": {";
  {
    bool first = true;
    for (const auto& [k, v] : total_ops.rejected) {
      s << (first ? "" : ", ") << json::str(k) << ": " << v;
      first = false;
    }
  }
  s << "},\n  \"warnings\": " << json::list(warnings) << "\n}\n";
  write_file_atomic(dir + "/summary.json", s.str());
  res.error = error;
  return res;
}

}  // namespace tv
