// The steppable run (src/run/simulation.h): stepping in pieces gives the CLI run's outputs bit
// for bit; concentrations per cell by species; a run without files; a stage that changes the
// mechanics' settings keeps its adaptive step (issue 12).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/io.h"
#include "src/checkpoint.h"
#include "src/mechanics/mechanics.h"
#include "src/module_state.h"
#include "src/run/observer.h"
#include "src/run/run.h"
#include "src/run/setup.h"
#include "src/run/simulation.h"
#include "src/scene/scene.h"
#include "tests/test_files.h"

namespace fs = std::filesystem;

namespace {

fs::path tmp(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("tv_test_sim_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

using tv::test::slurp;

tv::RunOptions options(const fs::path& out) {
  tv::RunOptions o;
  o.out_dir = out.string();
  o.quiet = true;
  return o;
}

// Every module (mechanics, turing, growth, division, reconnection) on a small vesicle.
const char* kScene = R"(
[run]
t_end = 0.2
seed = 11
[tissue]
kind = "vesicle"
cells = 40
[mechanics]
[turing]
integrator = "imex"
[growth]
mode = "constant"
tau_cycle = 1.0
[division]
[reconnection]
interval = 0.05
[output]
every = 0.1
)";

// series.csv without its last column (wall time).
std::string series_without_wall(const std::string& s) {
  std::istringstream in(s);
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

// summary.json without its timing lines (cpu_s, wall_s, peak_rss_mb, state_check's cpu times).
std::string summary_without_timing(const std::string& s) {
  std::istringstream in(s);
  std::string line, out;
  while (std::getline(in, line))
    if (line.find("cpu_s") == std::string::npos && line.find("wall_s") == std::string::npos &&
        line.find("peak_rss_mb") == std::string::npos)
      out += line + "\n";
  return out;
}

// One column of a cells_*.csv, as written (%.17g: round-trips).
std::vector<double> column(const std::string& csv, const std::string& name) {
  std::istringstream in(csv);
  std::string line, cell;
  std::getline(in, line);
  int col = -1, k = 0;
  std::istringstream h(line);
  while (std::getline(h, cell, ',')) {
    if (cell == name) col = k;
    ++k;
  }
  std::vector<double> v;
  if (col < 0) return v;
  while (std::getline(in, line)) {
    std::istringstream r(line);
    for (int i = 0; i <= col; ++i) std::getline(r, cell, ',');
    v.push_back(std::strtod(cell.c_str(), nullptr));
  }
  return v;
}

}  // namespace

TEST(Simulation, SteppedInPiecesIsBitIdenticalToOneRun) {
  const fs::path a = tmp("one"), b = tmp("pieces");
  tv::scene::Scene sa = tv::scene::Scene::parse(kScene, "s.toml");
  const tv::RunResult ra = tv::run_scene(sa, options(a));
  ASSERT_EQ(ra.exit_code, 0) << ra.error;

  tv::Simulation sim(tv::scene::Scene::parse(kScene, "s.toml"), options(b));
  EXPECT_EQ(sim.time(), 0.0);
  for (double t : {0.0123, 0.05, 0.1, 0.1371}) {
    ASSERT_TRUE(sim.advance_to(t));
    EXPECT_GE(sim.time(), t - 1e-12);
    EXPECT_LT(sim.time(), t + 0.005 + 1e-12);  // whole coupling steps (run.dt = 0.005) only
  }
  ASSERT_TRUE(sim.step());
  while (sim.step()) {
  }
  EXPECT_EQ(sim.status(), "ok");
  // the concentrations by species are those the cells file has (cell order, m / v)
  const std::vector<double> conc_a = sim.concentration("A");
  EXPECT_EQ(conc_a, column(slurp(b / "cells_0002.csv"), "conc_A"));
  EXPECT_EQ(static_cast<int>(conc_a.size()), sim.tissue().num_cells());
  const tv::RunResult rb = sim.finish();
  ASSERT_EQ(rb.exit_code, 0) << rb.error;

  // the scene divided and reconnected: topology changes are part of what is compared
  const std::string summary = slurp(a / "summary.json");
  EXPECT_EQ(summary.find("\"divisions\": 0,"), std::string::npos) << summary;
  for (const char* f :
       {"cells_0000.csv", "cells_0001.csv", "cells_0002.csv", "adjacency_0002.csv", "tissue_0002.vtu",
        "tissue.pvd", "checkpoint_0001.tvc", "checkpoint_0002.tvc", "scene.toml"})
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  EXPECT_GT(slurp(a / "checkpoint_0002.tvc").size(), 1000u);
  EXPECT_EQ(series_without_wall(slurp(a / "series.csv")), series_without_wall(slurp(b / "series.csv")));
  EXPECT_EQ(summary_without_timing(summary), summary_without_timing(slurp(b / "summary.json")));
}

// run.stop_cells (the paper's stage: runs compared at equal cell count): the run ends "ok" at the
// first coupling step after which the tissue has at least that many cells, with an output (and
// checkpoint) of that state, summary.json's "stop" naming its time and cells; up to there it is
// the run without the key, step for step. Not reached: "stop" is null and the run goes to t_end.
TEST(Simulation, StopCellsEndsTheRunAtThatSize) {
  const std::string scene = kScene;
  tv::RunOptions o;
  o.quiet = true;
  o.write_files = false;
  // the reference: the same scene without the key, the cell count after every step
  tv::Simulation ref(tv::scene::Scene::parse(scene, "s.toml"), o);
  std::vector<std::pair<double, int>> after;  // (time, cells) after each step
  while (ref.step()) after.emplace_back(ref.time(), ref.tissue().num_cells());
  after.emplace_back(ref.time(), ref.tissue().num_cells());
  const int n0 = 40, n_end = after.back().second;
  ASSERT_GT(n_end, n0 + 1) << "the scene must divide for this test";
  // a target between the start and the end: the first step that reaches it is where the run ends
  const int target = n0 + (n_end - n0 + 1) / 2;
  std::size_t k = 0;
  while (after[k].second < target) ++k;
  const double t_stop = after[k].first;
  const int cells_stop = after[k].second;
  ASSERT_LT(t_stop, 0.2 - 1e-9) << "the target must be reached before t_end";

  const fs::path d = tmp("stop");
  tv::Simulation sim(tv::scene::Scene::parse(scene, "s.toml", {"run.stop_cells=" + std::to_string(target)}),
                     options(d));
  while (sim.step()) {
  }
  EXPECT_EQ(sim.status(), "ok");
  EXPECT_EQ(sim.time(), t_stop);
  EXPECT_EQ(sim.tissue().num_cells(), cells_stop);
  ASSERT_EQ(sim.finish().exit_code, 0);
  const std::string summary = slurp(d / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"ok\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"stop\": {\"cells\": " + std::to_string(cells_stop) + ", \"t\": "),
            std::string::npos)
      << summary;
  // the last output is the stopped state: its cells file and checkpoint hold cells_stop cells
  int last = 0;
  while (fs::exists(d / ("cells_000" + std::to_string(last + 1) + ".csv"))) ++last;
  const std::string lastname = "000" + std::to_string(last);
  EXPECT_EQ(column(slurp(d / ("cells_" + lastname + ".csv")), "id").size(),
            static_cast<std::size_t>(cells_stop));
  const tv::Checkpoint ck = tv::read_checkpoint((d / ("checkpoint_" + lastname + ".tvc")).string());
  EXPECT_EQ(ck.clock.t, t_stop);
  EXPECT_EQ(ck.tissue.num_cells(), cells_stop);
  EXPECT_NE(summary.find("\"last_checkpoint\": \"checkpoint_" + lastname + ".tvc\""), std::string::npos)
      << summary;

  // not reached by t_end: the run goes on to t_end, "stop" null
  const fs::path e = tmp("nostop");
  tv::scene::Scene big =
      tv::scene::Scene::parse(scene, "s.toml", {"run.stop_cells=" + std::to_string(n_end + 1000)});
  ASSERT_EQ(tv::run_scene(big, options(e)).exit_code, 0);
  const std::string s2 = slurp(e / "summary.json");
  EXPECT_NE(s2.find("\"stop\": null"), std::string::npos) << s2;
  EXPECT_NE(s2.find("\"cells\": " + std::to_string(n_end) + ","), std::string::npos) << s2;
}

TEST(Simulation, ConcentrationsBySpeciesWithClearErrors) {
  tv::RunOptions o;
  o.quiet = true;
  o.write_files = false;
  tv::Simulation sim(tv::scene::Scene::parse(
                         "[run]\nt_end = 0.1\n[tissue]\nkind = \"block\"\ncells = 9\n[turing]\n", "s.toml"),
                     o);
  EXPECT_EQ(sim.dir(), "");
  const int n = sim.tissue().num_cells();
  std::vector<double> c(n);
  for (int j = 0; j < n; ++j) c[j] = 0.25 + 0.125 * j;
  sim.set_concentration("I", c);
  const std::vector<double> back = sim.concentration("I");
  ASSERT_EQ(back.size(), c.size());
  // stored as amounts m = c v and read back as m / v: two roundings, at most 2 ulp apart
  for (int j = 0; j < n; ++j) EXPECT_NEAR(back[j], c[j], 4e-16 * c[j]) << j;
  try {
    (void)sim.concentration("Z");
    FAIL() << "an unknown species was accepted";
  } catch (const tv::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("unknown species 'Z' (the tissue has: A, I)"), std::string::npos)
        << e.what();
  }
  try {
    sim.set_concentration("A", std::vector<double>(n + 1, 1.0));
    FAIL() << "a vector of the wrong length was accepted";
  } catch (const tv::InvalidInput& e) {
    EXPECT_NE(
        std::string(e.what()).find(std::to_string(n + 1) + " values for " + std::to_string(n) + " cells"),
        std::string::npos)
        << e.what();
  }
  EXPECT_THROW(sim.set_concentration("A", std::vector<double>(n, -1.0)), tv::InvalidInput);
  while (sim.step()) {
  }
  EXPECT_EQ(sim.status(), "ok");
  EXPECT_EQ(sim.finish().exit_code, 0);
}

// A run that writes no files, checkpointed by hand at an output time, continues as the CLI run
// from its own checkpoint: the same tissue, state and streams.
TEST(Simulation, HandCheckpointWithoutFilesContinuesTheRun) {
  const fs::path a = tmp("ref"), cp = tmp("hand.tvc");
  tv::scene::Scene sa = tv::scene::Scene::parse(kScene, "s.toml");
  ASSERT_EQ(tv::run_scene(sa, options(a)).exit_code, 0);
  tv::RunOptions o;
  o.quiet = true;
  o.write_files = false;
  tv::Simulation sim(tv::scene::Scene::parse(kScene, "s.toml"), o);
  ASSERT_TRUE(sim.advance_to(0.1));
  EXPECT_DOUBLE_EQ(sim.time(), 0.1);
  sim.checkpoint(cp.string());
  const tv::Checkpoint mine = tv::read_checkpoint(cp.string());
  const tv::Checkpoint cli = tv::read_checkpoint((a / "checkpoint_0001.tvc").string());
  EXPECT_EQ(mine.clock.t, cli.clock.t);
  EXPECT_EQ(mine.clock.next_output, cli.clock.next_output);
  EXPECT_EQ(mine.clock.extra, cli.clock.extra);
  EXPECT_TRUE(mine.tissue.X == cli.tissue.X);
  EXPECT_TRUE(mine.tissue.state.m == cli.tissue.state.m);
  EXPECT_EQ(mine.tissue.state.v_eq, cli.tissue.state.v_eq);
}

// RunOptions::tissue (a given start, as `bench coupled` uses) takes exactly the steps of the
// scene's own tissue; RunOptions::time_phases sums the phases of every coupling step.
TEST(Simulation, GivenTissueTakesTheSameStepsAndPhasesAreTimed) {
  tv::RunOptions o;
  o.quiet = true;
  o.write_files = false;
  tv::Simulation ref(tv::scene::Scene::parse(kScene, "s.toml"), o);
  ASSERT_TRUE(ref.advance_to(0.1));
  EXPECT_TRUE(ref.step_times().advance.empty());  // not asked for: nothing recorded
  const tv::Tissue start = tv::Tissue::from_polys(tv::build_vesicle(40, 11));
  o.tissue = &start;
  o.time_phases = true;
  tv::Simulation sim(tv::scene::Scene::parse(kScene, "s.toml"), o);
  ASSERT_TRUE(sim.advance_to(0.1));
  EXPECT_TRUE(sim.tissue().X == ref.tissue().X);
  EXPECT_TRUE(sim.tissue().state.m == ref.tissue().state.m);
  EXPECT_EQ(sim.operations().divisions, ref.operations().divisions);
  EXPECT_GT(sim.operations().divisions, 0);  // tau_cycle = 1: the run divides by t = 0.1
  const tv::StepTimes& st = sim.step_times();
  EXPECT_GT(st.steps, 0);
  EXPECT_GT(st.topology_changes, 0);
  double parts = st.topology.cpu;
  for (const char* m : {"mechanics", "turing", "growth", "division", "reconnection"}) {
    ASSERT_TRUE(st.advance.count(m)) << m;
    parts += st.advance.at(m).cpu;
  }
  EXPECT_GT(st.advance.at("mechanics").cpu, 0);
  EXPECT_LE(parts, st.step.cpu);  // the phases lie inside the step
}

// A stage that changes the mechanics' settings updates it in place (before: a new Mechanics,
// which reset the rk step to mechanics.dt and dropped caches, counters and the error estimate).
TEST(Simulation, MechanicsStageUpdatesInPlace) {
  tv::Tissue t = tv::Tissue::from_polys(tv::build_vesicle(30, 1));
  for (auto& v : t.state.v_eq) v = 1.3;  // far from rest: the rk step adapts
  tv::mech::Params p;
  p.integrator = "rk";
  tv::mech::Mechanics m(p);
  m.topology_changed(t);
  m.advance(t, 0.3);
  tv::StateMap before, after;
  m.save_state(t, before);
  ASSERT_NE(before.at("mechanics.rk_dt"), tv::state::hex(p.dt));  // the step has adapted
  const auto err_before = m.error_estimate();
  ASSERT_GT(err_before.samples, 0);
  p.kv = 12;
  m.set_params(p, t);
  EXPECT_EQ(m.params().kv, 12);
  m.save_state(t, after);
  EXPECT_EQ(after.at("mechanics.rk_dt"), before.at("mechanics.rk_dt"));
  EXPECT_EQ(after.at("mechanics.steps"), before.at("mechanics.steps"));
  EXPECT_EQ(m.error_estimate().samples, err_before.samples);
  // the new energy is in force: the same as a mechanics built with kv = 12
  tv::mech::Mechanics fresh(p);
  fresh.topology_changed(t);
  EXPECT_EQ(m.energy(t), fresh.energy(t));
  tv::mech::Mechanics old(tv::mech::Params{});  // kv = 10
  old.topology_changed(t);
  EXPECT_NE(m.energy(t), old.energy(t));
  m.advance(t, 0.05);
  EXPECT_TRUE(t.X.allFinite());
  p.kv = -1;
  EXPECT_THROW(m.set_params(p, t), tv::InvalidInput);
}

// A run whose stage changes mechanics.kv: the stage is taken and the run goes on.
TEST(Simulation, StageChangingMechanicsRuns) {
  tv::scene::Scene sc = tv::scene::Scene::parse(
      "[run]\nt_end = 0.1\n[tissue]\nkind = \"vesicle\"\ncells = 30\n[mechanics]\nintegrator = \"rk\"\n"
      "[output]\nevery = 0.1\n[[stage]]\nt = 0.05\n[stage.set]\n\"mechanics.kv\" = 12.0\n",
      "s.toml");
  tv::RunOptions o;
  o.quiet = true;
  o.write_files = false;
  tv::Simulation sim(sc, o);
  ASSERT_TRUE(sim.advance_to(0.05));
  EXPECT_EQ(sim.scene().real("mechanics", "kv"), 12.0);  // taken with the step that reached t = 0.05
  while (sim.step()) {
  }
  EXPECT_EQ(sim.status(), "ok");
  EXPECT_EQ(sim.finish().exit_code, 0);
}

// A blow-up inside step() is kept, not thrown: step() says false, status() "failed", and finish()
// writes summary.json with the error and exit code 1, as the CLI run does.
TEST(Simulation, BlowUpEndsTheRunFailed) {
  const fs::path out = tmp("blowup");
  // gamma = 100, phi = 10: mu_I = 1000, explicit Euler at dt_m = 5e-3 is far past its limit
  tv::Simulation sim(tv::scene::Scene::parse("[run]\nt_end = 1.0\n[tissue]\nkind = \"block\"\ncells = 16\n"
                                             "[turing]\ngamma = 100.0\nintegrator = \"euler\"\ndt = 0.005\n"
                                             "[output]\nevery = 0.5\n",
                                             "s.toml"),
                     options(out));
  EXPECT_EQ(sim.status(), "running");
  EXPECT_FALSE(sim.step());
  EXPECT_EQ(sim.status(), "failed");
  EXPECT_FALSE(sim.error().empty());
  EXPECT_FALSE(sim.step());  // stays ended
  const tv::RunResult r = sim.finish();
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.error, sim.error());
  EXPECT_NE(slurp(out / "summary.json").find("\"status\": \"failed\""), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "cells_0001.csv"));
}

// The renderer is optional (CMake option TV_RENDER): the frames observer is registered by the
// tvframes library, which tv_tests links. Without it, a scene asking for frames is refused by
// name, before the first output.
TEST(Simulation, FramesWithoutTheRendererAreRefusedByName) {
  tv::run::ObserverMaker& maker = tv::run::frames_observer_maker();
  const tv::run::ObserverMaker saved = maker;
  ASSERT_NE(saved, nullptr) << "tvframes is linked but did not register the frames observer";
  maker = nullptr;
  std::string message;
  try {
    tv::Simulation sim(tv::scene::Scene::parse("[run]\nt_end = 0.01\n[tissue]\nkind = \"block\"\ncells = 8\n"
                                               "[output.frames]\nsize = \"64x48\"\n",
                                               "frames.toml"),
                       options(tmp("noframes")));
  } catch (const tv::InvalidInput& e) {
    message = e.what();
  }
  maker = saved;
  EXPECT_NE(message.find("frames.toml: [output.frames]"), std::string::npos) << message;
  EXPECT_NE(message.find("TV_RENDER"), std::string::npos) << message;
}

// An error before the first step (here an unreadable tissue file) leaves a summary.json saying
// "failed" with the message in the run folder it prepared; a refused --out folder is untouched.
TEST(Simulation, SetupErrorLeavesAFailedSummary) {
  const fs::path out = tmp("setup_error");
  const std::string scene = "[run]\nt_end = 1.0\n[tissue]\nkind = \"mesh\"\npath = \"" +
                            (out.parent_path() / "no_such_mesh.obj").string() + "\"\n";
  EXPECT_ANY_THROW(tv::Simulation(tv::scene::Scene::parse(scene, "s.toml"), options(out)));
  const std::string s = slurp(out / "summary.json");
  EXPECT_NE(s.find("\"status\": \"failed\""), std::string::npos) << s;
  EXPECT_NE(s.find("no_such_mesh.obj"), std::string::npos) << s;
  EXPECT_NE(s.find("\"failed_in\": \"setup\""), std::string::npos) << s;

  const fs::path busy = tmp("busy");
  fs::create_directories(busy);
  std::ofstream(busy / "keep.txt") << "mine";
  EXPECT_ANY_THROW(tv::Simulation(tv::scene::Scene::parse(scene, "s.toml"), options(busy)));
  EXPECT_FALSE(fs::exists(busy / "summary.json"));
  EXPECT_EQ(slurp(busy / "keep.txt"), "mine");
}

// tissue.order: builders number spatially unless told "input" (the seeds' order), a mesh keeps
// its file's order unless told "spatial" (then the builders' renumbering of it); not for a
// checkpoint.
TEST(Simulation, TissueOrderKey) {
  auto tissue_of = [](const std::string& text) {
    std::optional<tv::Checkpoint> cp;
    return tv::run::make_tissue(tv::scene::Scene::parse(text, "s.toml"), cp);
  };
  const std::string vesicle = "[tissue]\nkind = \"vesicle\"\ncells = 40\n[run]\nseed = 11\n";
  const tv::Tissue spatial = tv::Tissue::from_polys(tv::build_vesicle(40, 11));
  const tv::Tissue seeds = tv::Tissue::from_polys(tv::build_vesicle(40, 11, tv::CellOrder::Seeds));
  ASSERT_FALSE(spatial.X == seeds.X);  // the two numberings differ
  EXPECT_TRUE(tissue_of(vesicle).X == spatial.X);
  EXPECT_TRUE(tissue_of("[tissue]\nkind = \"vesicle\"\ncells = 40\norder = \"input\"\n[run]\nseed = 11\n").X == seeds.X);
  const fs::path mesh = tmp("seeds.obj");
  tv::export_obj(mesh.string(), seeds.topo, seeds.X);
  const std::string m = "[tissue]\nkind = \"mesh\"\npath = \"" + mesh.string() + "\"\n";
  EXPECT_TRUE(tissue_of(m).X == seeds.X);  // the file's order
  tv::PolyTissue p = tv::import_tissue(mesh.string());
  tv::order_spatially(p);
  const tv::Tissue renumbered = tv::Tissue::from_polys(p);
  EXPECT_TRUE(tissue_of(m + "order = \"spatial\"\n").X == renumbered.X);
  EXPECT_EQ(tissue_of(m + "order = \"spatial\"\n").topo.face_vtx, renumbered.topo.face_vtx);
  EXPECT_THROW(tissue_of("[tissue]\nkind = \"checkpoint\"\npath = \"x.tvc\"\norder = \"spatial\"\n"), tv::InvalidInput);
}
