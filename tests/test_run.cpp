// The scene loop end to end: the run folder, modules left out, bit-identical restart from a
// checkpoint, and a numerical blow-up reported instead of written out as results.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "geometry/types.h"
#include "geometry/geometry.h"
#include "src/analysis/analysis.h"
#include "src/checkpoint.h"
#include "src/run/run.h"
#include "src/scene/scene.h"

namespace fs = std::filesystem;

namespace {

fs::path tmp(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("tv_test_run_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

tv::RunResult run(const std::string& text, const fs::path& out) {
  tv::scene::Scene sc = tv::scene::Scene::parse(text, "test.toml");
  tv::RunOptions o;
  o.out_dir = out.string();
  o.quiet = true;
  o.scene_text = sc.resolved_toml();
  return tv::run_scene(sc, o);
}

const char* kCoupled = R"(
[run]
t_end = 0.2
seed = 11
[tissue]
kind = "vesicle"
cells = 60
[mechanics]
[turing]
gamma = 1.0
integrator = "imex"
[growth]
mode = "constant"
tau_cycle = 1.0
[division]
[reconnection]
interval = 0.05
[output]
every = 0.1
vtu = false
)";

}  // namespace

TEST(Run, PatternOnlySceneWritesTheRunFolder) {
  const fs::path out = tmp("pattern");
  const auto r = run(R"(
[run]
t_end = 2.0
[tissue]
kind = "block"
cells = 16
[turing]
integrator = "imex"
dt = 0.01
[output]
every = 1.0
)", out);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  for (const char* f : {"scene.toml", "series.csv", "summary.json", "tissue.pvd", "cells_0000.csv", "cells_0002.csv",
                        "adjacency_0001.csv", "tissue_0002.vtu", "checkpoint_0002.tvc"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_FALSE(fs::exists(out / "cells_0003.csv"));
  const std::string summary = slurp(out / "summary.json");
  // only the named modules were built: no mechanics, growth, division or reconnection
  EXPECT_NE(summary.find("\"modules\": [\"run\",\"tissue\",\"turing\",\"output\"]"), std::string::npos) << summary;
  const std::string series = slurp(out / "series.csv");
  EXPECT_EQ(std::count(series.begin(), series.end(), '\n'), 4);  // header + t = 0, 1, 2
  EXPECT_EQ(series.find("t,cells,vertices,spots,energy,conc_A_mean"), 0u);
  // the series' spot count is the analysis of the state written beside it
  {
    tv::Checkpoint cp = tv::read_checkpoint((out / "checkpoint_0002.tvc").string());
    tv::Geometry g;
    tv::compute_geometry(cp.tissue.topo, cp.tissue.X, g);
    std::vector<double> a(cp.tissue.num_cells());
    for (int j = 0; j < cp.tissue.num_cells(); ++j) a[j] = cp.tissue.state.m(0, j) / g.cell_volume[j];
    ASSERT_EQ(cp.tissue.state.species[0], "A");
    const int expect = tv::analysis::find_spots(cp.tissue.topo, a, 0.5).count;
    const std::string last = series.substr(series.rfind('\n', series.size() - 2) + 1);
    int spots_col = 0;
    std::stringstream ls(last);
    std::string cell;
    for (int k = 0; k < 4 && std::getline(ls, cell, ','); ++k) spots_col = std::atoi(cell.c_str());
    EXPECT_EQ(spots_col, expect) << last;
  }
  const std::string cells = slurp(out / "cells_0001.csv");
  EXPECT_EQ(cells.find("id,parent,birth_t,cx,cy,cz,volume,area,v_eq,m_A,m_I,conc_A,conc_I,curvature,neighbours"), 0u);
}

void restart_is_bit_identical(const std::string& scene, const std::string& tag) {
  const fs::path a = tmp("full" + tag), b = tmp("restarted" + tag);
  const auto ra = run(scene, a);
  ASSERT_EQ(ra.exit_code, 0) << ra.error;
  ASSERT_TRUE(fs::exists(a / "checkpoint_0001.tvc"));
  // the scene exercises every module, topology changes included, after the checkpoint
  const std::string sb = slurp(a / "summary.json");
  const auto div = sb.find("\"divisions\": ");
  ASSERT_NE(div, std::string::npos);
  EXPECT_GT(std::stol(sb.substr(div + 13)), 0) << sb;
  std::string restart = scene;
  restart.replace(restart.find("kind = \"vesicle\""), 16,
                  "kind = \"checkpoint\"\npath = \"" + (a / "checkpoint_0001.tvc").string() + "\"");
  const auto rb = run(restart, b);
  ASSERT_EQ(rb.exit_code, 0) << rb.error;
  ASSERT_TRUE(fs::exists(b / "cells_0002.csv"));
  EXPECT_EQ(slurp(a / "cells_0002.csv"), slurp(b / "cells_0002.csv"));
  EXPECT_EQ(slurp(a / "adjacency_0002.csv"), slurp(b / "adjacency_0002.csv"));
  // the checkpoints at the end agree too (positions, state, rng), up to the scene text they carry
  auto state_part = [](const std::string& s) { return s.substr(0, s.find("\nscene ")); };
  const std::string ca = slurp(a / "checkpoint_0002.tvc");
  EXPECT_GT(state_part(ca).size(), 1000u);
  EXPECT_EQ(state_part(ca), state_part(slurp(b / "checkpoint_0002.tvc")));
}

TEST(Run, RestartFromCheckpointIsBitIdentical) { restart_is_bit_identical(kCoupled, ""); }

// The adaptive chemistry integrator keeps its step size in the checkpoint (RunClock::extra).
TEST(Run, RestartWithAdaptiveChemistryIsBitIdentical) {
  std::string scene = kCoupled;
  scene.replace(scene.find("integrator = \"imex\""), 19, "integrator = \"ros2\"\ndt = 0.05");
  ASSERT_NE(scene.find("ros2"), std::string::npos);
  restart_is_bit_identical(scene, "_ros2");
}

TEST(Run, BlowUpIsReportedNotWritten) {
  const fs::path out = tmp("blowup");
  // gamma = 100, phi = 10: mu_I = 1000, explicit Euler at dt_m = 5e-3 is far past its limit
  const auto r = run(R"(
[run]
t_end = 1.0
[tissue]
kind = "block"
cells = 16
[turing]
gamma = 100.0
integrator = "euler"
dt = 0.005
[output]
every = 0.5
)", out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(r.error.empty());
  const std::string summary = slurp(out / "summary.json");
  EXPECT_NE(summary.find("\"status\": \"failed\""), std::string::npos) << summary;
  EXPECT_TRUE(fs::exists(out / "cells_0000.csv"));   // the initial state is good
  EXPECT_FALSE(fs::exists(out / "cells_0001.csv"));  // nothing after the blow-up
}

TEST(Run, ExistingExplicitFolderIsNotOverwritten) {
  const fs::path out = tmp("keep");
  fs::create_directories(out);
  std::ofstream(out / "precious.txt") << "data";
  tv::scene::Scene sc = tv::scene::Scene::parse("[turing]\n", "t.toml");
  tv::RunOptions o;
  o.out_dir = out.string();
  o.quiet = true;
  EXPECT_THROW(tv::run_scene(sc, o), tv::InvalidInput);
  EXPECT_EQ(slurp(out / "precious.txt"), "data");
}

// tissue.restart = "new": a new experiment on a checkpointed tissue: the clock starts at 0 (the
// checkpoint was written at t = 0.2), the concentrations are the checkpoint's (not re-drawn),
// and a stage at t = 0 can act on them (here: re-randomise).
TEST(Run, NewExperimentFromCheckpointKeepsConcentrations) {
  const fs::path a = tmp("source"), b = tmp("new"), c = tmp("new_randomised");
  const auto ra = run(kCoupled, a);
  ASSERT_EQ(ra.exit_code, 0) << ra.error;
  const std::string cp = (a / "checkpoint_0002.tvc").string();
  const std::string base = "[run]\nt_end = 0.1\nseed = 5\n[tissue]\nkind = \"checkpoint\"\npath = \"" + cp +
                           "\"\nrestart = \"new\"\n[turing]\ngamma = 1.0\nintegrator = \"imex\"\n[output]\nevery = 0.1\nvtu = false\n";
  const auto rb = run(base, b);
  ASSERT_EQ(rb.exit_code, 0) << rb.error;
  ASSERT_TRUE(fs::exists(b / "cells_0001.csv"));  // t = 0 and t = 0.1: the clock restarted
  EXPECT_FALSE(fs::exists(b / "cells_0002.csv"));
  // output 0000 of the new run is the source's last state (same ids, concentrations, positions)
  EXPECT_EQ(slurp(a / "cells_0002.csv"), slurp(b / "cells_0000.csv"));
  const auto rc = run(base + "[[stage]]\nt = 0.0\nactions = [\"randomise\"]\n", c);
  ASSERT_EQ(rc.exit_code, 0) << rc.error;
  EXPECT_EQ(slurp(b / "cells_0000.csv"), slurp(c / "cells_0000.csv"));
  EXPECT_NE(slurp(b / "cells_0001.csv"), slurp(c / "cells_0001.csv"));
}
