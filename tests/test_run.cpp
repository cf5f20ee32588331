// The scene loop end to end: the run folder, modules left out, bit-identical restart from a
// checkpoint, and a numerical blow-up reported instead of written out as results.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/types.h"
#include "src/analysis/analysis.h"
#include "src/checkpoint.h"
#include "src/run/run.h"
#include "src/run/simulation.h"
#include "src/scene/scene.h"
#include "tests/test_files.h"

namespace fs = std::filesystem;

namespace {

fs::path tmp(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("tv_test_run_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

using tv::test::slurp;

tv::RunOptions options(const tv::scene::Scene& sc, const fs::path& out) {
  tv::RunOptions o;
  o.out_dir = out.string();
  o.quiet = true;
  o.scene_text = sc.resolved_toml();
  return o;
}

tv::RunResult run(const std::string& text, const fs::path& out) {
  tv::scene::Scene sc = tv::scene::Scene::parse(text, "test.toml");
  return tv::run_scene(sc, options(sc, out));
}

// tests/scenes/fast_growing_vesicle.toml with its mesh found from anywhere and reconnection.log on.
std::string logged_vesicle() {
  std::string text = slurp(fs::path(TV_SOURCE_DIR) / "tests/scenes/fast_growing_vesicle.toml");
  const std::string mesh = "path = \"meshes/vesicle_200.obj\"";
  text.replace(text.find(mesh), mesh.size(), "path = \"" + std::string(TV_SOURCE_DIR) + "/meshes/vesicle_200.obj\"");
  text.replace(text.find("[reconnection]"), 14, "[reconnection]\nlog = true");
  return text;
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

// Restart identity for every mechanics integrator x friction solver and every chemistry
// integrator, on the growing, dividing, reconnecting vesicle of kCoupled (60 cells): each module
// saves everything its next step depends on (src/module_state.h). Before the save/load
// contract, rk (carried step), the iterative solve (warm start) and rk + imex differed.
struct RestartCase {
  const char* mechanics;
  const char* solver;
  const char* chemistry;
  const char* geometry = "end";  // turing.geometry
};

void PrintTo(const RestartCase& c, std::ostream* os) {
  *os << c.mechanics << "/" << c.solver << "/" << c.chemistry << "/" << c.geometry;
}

class RestartMatrix : public ::testing::TestWithParam<RestartCase> {};

TEST_P(RestartMatrix, IsBitIdentical) {
  const RestartCase c = GetParam();
  std::string scene = kCoupled;
  scene.replace(
      scene.find("[mechanics]\n"), 12,
      std::string("[mechanics]\nintegrator = \"") + c.mechanics + "\"\nsolver = \"" + c.solver + "\"\n");
  std::string chem = std::string("integrator = \"") + c.chemistry + "\"";
  if (std::string(c.chemistry).rfind("ros", 0) == 0) chem += "\ndt = 0.05";
  if (std::string(c.chemistry) == "euler") chem += "\ndt = 0.002";
  chem += std::string("\ngeometry = \"") + c.geometry + "\"";
  scene.replace(scene.find("integrator = \"imex\""), 19, chem);
  // checkpoint at t = 0.13: no division or reconnection in that step, so the iterative solve's
  // warm start is live there (at t = 0.1 cells divide, and a topology change resets it)
  scene.replace(scene.find("every = 0.1\n"), 12, "every = 0.13\n");
  const std::string tag = std::string("_") + c.mechanics + "_" + c.solver + "_" + c.chemistry + "_" + c.geometry;
  restart_is_bit_identical(scene, tag);
  // the checkpoint carries the module state and the streams the restart needed
  const std::string cp = slurp(fs::temp_directory_path() / ("tv_test_run_" + std::to_string(::getpid())) /
                               ("full" + tag) / "checkpoint_0001.tvc");
  for (const char* key : {"mechanics.rk_dt", "turing.time", "rng.growth.noise", "rng.tissue.v_eq"})
    EXPECT_NE(cp.find(std::string("\nextra ") + key + " "), std::string::npos) << key;
  if (std::string(c.solver) == "iterative") {
    EXPECT_NE(cp.find("\nextra mechanics.warm_start "), std::string::npos);
  }
  if (std::string(c.geometry) == "linear") {  // the interpolated path ran (and its fallback)
    const std::string sum = slurp(fs::temp_directory_path() / ("tv_test_run_" + std::to_string(::getpid())) /
                                  ("full" + tag) / "summary.json");
    const auto k = sum.find("\"chemistry_linear_intervals\": ");
    ASSERT_NE(k, std::string::npos);
    EXPECT_GT(std::stol(sum.substr(k + 30)), 0) << sum;
    // every interval interpolated, across the divisions and reconnections of the run
    EXPECT_NE(sum.find("\"chemistry_end_intervals\": 0,"), std::string::npos) << sum;
    EXPECT_EQ(sum.find("\"ih\": 0,"), std::string::npos) << "no reconnection ran: " << sum;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Run, RestartMatrix,
    ::testing::Values(RestartCase{"euler", "direct", "imex"}, RestartCase{"euler", "iterative", "imex"},
                      RestartCase{"rk", "direct", "imex"}, RestartCase{"rk", "iterative", "imex"},
                      RestartCase{"implicit", "direct", "imex"}, RestartCase{"implicit", "iterative", "imex"},
                      RestartCase{"euler", "direct", "euler"}, RestartCase{"euler", "direct", "imex2"},
                      RestartCase{"euler", "direct", "ros2"}, RestartCase{"euler", "direct", "split"},
                      RestartCase{"rk", "iterative", "ros2"}, RestartCase{"rk", "iterative", "ros3p"},
                      RestartCase{"rk", "iterative", "ros34pw2"}, RestartCase{"rk", "iterative", "rodas4"},
                      RestartCase{"rk", "iterative", "rodas4", "linear"}),
    [](const ::testing::TestParamInfo<RestartCase>& i) {
      return std::string(i.param.mechanics) + "_" + i.param.solver + "_" + i.param.chemistry +
             (std::string(i.param.geometry) == "end" ? "" : std::string("_") + i.param.geometry);
    });

// A format-1 checkpoint (one stream shared by every consumer) cannot be continued.
TEST(Run, FormatOneCheckpointIsNotContinued) {
  const fs::path a = tmp("v1src"), b = tmp("v1cont");
  const auto ra = run(kCoupled, a);
  ASSERT_EQ(ra.exit_code, 0) << ra.error;
  std::string text = slurp(a / "checkpoint_0001.tvc");
  // format 1: its magic line, and the one shared stream on an "rng" line after "next_output"
  text.replace(0, text.find('\n'), "turingvertex-checkpoint 1");
  const auto after = text.find('\n', text.find("\nnext_output ") + 1) + 1;
  std::ostringstream shared;  // a valid mt19937_64 state, as format 1 wrote it
  shared << std::mt19937_64(5489);
  text.insert(after, "rng " + shared.str() + "\n");
  const fs::path v1 = tmp("v1.tvc");
  std::ofstream(v1) << text;
  ASSERT_EQ(tv::read_checkpoint(v1.string()).clock.format, 1);  // still readable (check, restart = "new")
  std::string restart = kCoupled;
  restart.replace(restart.find("kind = \"vesicle\""), 16,
                  "kind = \"checkpoint\"\npath = \"" + v1.string() + "\"");
  try {
    run(restart, b);
    FAIL() << "a format-1 checkpoint was continued";
  } catch (const tv::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("format-1 checkpoint"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("v1.tvc"), std::string::npos) << e.what();
  }
}

// A run continued with another output.every is refused before it writes anything: its outputs are
// numbered t / output.every, so every output from the checkpoint's next one up to its t would be due
// at once (a flood of files), or the run's numbering would change.
TEST(Run, ContinueWithAnotherOutputEveryIsRefused) {
  const fs::path a = tmp("every_src"), b = tmp("every_cont"), c = tmp("every_same");
  const auto ra = run(kCoupled, a);
  ASSERT_EQ(ra.exit_code, 0) << ra.error;
  const std::string cp = (a / "checkpoint_0001.tvc").string();
  std::string restart = kCoupled;
  restart.replace(restart.find("kind = \"vesicle\""), 16, "kind = \"checkpoint\"\npath = \"" + cp + "\"");
  std::string finer = restart;
  finer.replace(finer.find("every = 0.1\n"), 12, "every = 0.01\n");
  try {
    run(finer, b);
    FAIL() << "continued with output.every 0.01 after a run with 0.1";
  } catch (const tv::InvalidInput& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("checkpoint_0001.tvc"), std::string::npos) << w;
    EXPECT_NE(w.find("output.every = 0.1 "), std::string::npos) << w;
    EXPECT_NE(w.find("output.every = 0.01,"), std::string::npos) << w;
  }
  EXPECT_FALSE(fs::exists(b / "checkpoint_0002.tvc"));
  // the same output.every continues (output 0002 at t = 0.2, the end)
  const auto rc = run(restart, c);
  ASSERT_EQ(rc.exit_code, 0) << rc.error;
  EXPECT_TRUE(fs::exists(c / "checkpoint_0002.tvc"));
  EXPECT_FALSE(fs::exists(c / "checkpoint_0003.tvc"));
}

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

namespace {

// Starts `TV_BINARY run scene --out dir --quiet` as a child process.
pid_t spawn_run(const fs::path& scene, const fs::path& dir) {
  const std::string bin = TV_BINARY, sc = scene.string(), out = dir.string();
  std::vector<char*> argv = {const_cast<char*>(bin.c_str()),
                             const_cast<char*>("run"),
                             const_cast<char*>(sc.c_str()),
                             const_cast<char*>("--out"),
                             const_cast<char*>(out.c_str()),
                             const_cast<char*>("--quiet"),
                             nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

bool wait_for(const fs::path& p, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(p)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// A pattern run that would take hours, writing a checkpoint every 50 steps.
const char* kEndless = R"(
[run]
t_end = 1.0e6
[tissue]
kind = "block"
cells = 16
[turing]
integrator = "imex"
dt = 0.01
[output]
every = 0.5
vtu = false
cells = false
adjacency = false
)";

}  // namespace

// SIGTERM / SIGINT: the run stops at a step boundary, exit code 128 + signal, summary.json
// says "interrupted" and names the last checkpoint, which is complete.
TEST(Run, SignalEndsTheRunAsInterrupted) {
  for (int sig : {SIGTERM, SIGINT}) {
    const fs::path dir = tmp("signal" + std::to_string(sig)),
                   scene = tmp("endless" + std::to_string(sig) + ".toml");
    std::ofstream(scene) << kEndless;
    const pid_t pid = spawn_run(scene, dir);
    ASSERT_GT(pid, 0);
    const bool started = wait_for(dir / "checkpoint_0002.tvc", 60);
    ::kill(pid, sig);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(started) << "the run wrote no checkpoint";
    ASSERT_TRUE(WIFEXITED(status)) << "killed by the signal instead of stopping";
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    const std::string summary = slurp(dir / "summary.json");
    EXPECT_NE(summary.find("\"status\": \"interrupted\""), std::string::npos) << summary;
    const auto k = summary.find("\"last_checkpoint\": \"");
    ASSERT_NE(k, std::string::npos) << summary;
    const std::string name = summary.substr(k + 20, summary.find('"', k + 20) - (k + 20));
    EXPECT_EQ(name.rfind("checkpoint_", 0), 0u) << name;
    EXPECT_NO_THROW(tv::read_checkpoint((dir / name).string())) << name;
    EXPECT_TRUE(fs::exists(dir / "series.csv"));
  }
}

// kill -9 at arbitrary moments of a run that writes checkpoints all the time: every file under
// a checkpoint's final name is complete (the temporary name is never the final name), and a
// rewritten checkpoint is replaced whole.
TEST(Run, KilledRunLeavesOnlyCompleteCheckpoints) {
  const fs::path scene = tmp("endless9.toml");
  std::ofstream(scene) << kEndless;
  int files = 0;
  fs::path first;
  for (int trial = 0; trial < 3; ++trial) {
    const fs::path dir = tmp("kill9_" + std::to_string(trial));
    if (trial == 0) first = dir;
    const pid_t pid = spawn_run(scene, dir);
    ASSERT_GT(pid, 0);
    const bool started = wait_for(dir / "checkpoint_0001.tvc", 60);
    std::this_thread::sleep_for(std::chrono::milliseconds(7 * trial + 3));
    ::kill(pid, SIGKILL);  // before any assertion: never leave the endless run behind
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(started) << "the run wrote no checkpoint";
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("checkpoint_", 0) != 0) continue;
      if (n.find(".tmp.") != std::string::npos) continue;  // an unfinished temporary: allowed
      ASSERT_EQ(n.size(), std::string("checkpoint_0000.tvc").size()) << n;
      EXPECT_NO_THROW(tv::read_checkpoint(e.path().string())) << n << " is incomplete";
      ++files;
    }
  }
  EXPECT_GE(files, 6);
  // rewriting in place: the old content is replaced whole, no temporary left behind
  const fs::path d = tmp("rewrite");
  fs::create_directories(d);
  const tv::Checkpoint cp = tv::read_checkpoint((first / "checkpoint_0001.tvc").string());
  tv::write_checkpoint((d / "c.tvc").string(), cp.tissue, cp.clock, "old");
  tv::write_checkpoint((d / "c.tvc").string(), cp.tissue, cp.clock, "new");
  EXPECT_EQ(tv::read_checkpoint((d / "c.tvc").string()).scene, "new");
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator{}), 1);
}

// reconnection.log = true (docs/outputs.md, topology_ops.csv): every I->H / H->I attempt, ok or
// not, with its time. Its rows agree with the summary's counts: I->H ok = ih; sliver and H->I ok
// = hi; a refused I->H that no sliver took (ok or deferred) is rejected_by_reason["ih_" reason];
// a refused sliver is "sliver_" reason, a refused H->I "hi_" reason. Times lie in (0, t_end].
TEST(Run, TopologyLogAgreesWithTheSummary) {
  const fs::path out = tmp("topology_log");
  std::string text = logged_vesicle();
  text.replace(text.find("t_end = 60.0"), 12, "t_end = 3.0");
  text.replace(text.find("every = 5.0"), 11, "every = 1.0");
  ASSERT_EQ(run(text, out).exit_code, 0);
  std::istringstream csv(slurp(out / "topology_ops.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "t,op,outcome,length,x,y,z,v0,v1,v2");
  long ih_ok = 0, hi_ok = 0, rows = 0;
  std::map<std::string, long> refused;
  std::string pending;  // the last refused I->H, until we know whether a sliver took its edge
  auto settle = [&] {
    if (!pending.empty()) ++refused["ih_" + pending];
    pending.clear();
  };
  while (std::getline(csv, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    ASSERT_GE(f.size(), 9u) << line;
    const double t = std::stod(f[0]);
    EXPECT_GT(t, 0) << line;
    EXPECT_LE(t, 3.0 + 1e-9) << line;
    const std::string& op = f[1];
    const std::string& outcome = f[2];
    if (op == "sliver") {
      if (outcome == "ok" || outcome == "deferred") pending.clear();
      else refused["sliver_" + outcome] += 1;
      hi_ok += outcome == "ok";
      continue;
    }
    settle();
    if (outcome == "deferred") continue;
    if (op == "ih") {
      if (outcome == "ok") ++ih_ok;
      else pending = outcome;
    } else {
      ASSERT_EQ(op, "hi") << line;
      if (outcome == "ok") ++hi_ok;
      else ++refused["hi_" + outcome];
    }
  }
  settle();
  EXPECT_GT(rows, 10);
  const std::string summary = slurp(out / "summary.json");
  auto count = [&](const std::string& key) {
    const auto k = summary.find("\"" + key + "\": ");
    return k == std::string::npos ? -1L : std::stol(summary.substr(k + key.size() + 4));
  };
  EXPECT_EQ(ih_ok, count("ih"));
  EXPECT_EQ(hi_ok, count("hi"));
  EXPECT_GT(ih_ok + hi_ok, 0);
  for (const auto& [reason, n] : refused) EXPECT_EQ(n, count(reason)) << reason;
  long total = 0;
  for (const auto& [reason, n] : refused) total += n;
  EXPECT_GT(total, 0);
  // without the key: no file
  const fs::path quiet = tmp("topology_log_off");
  text.replace(text.find("log = true"), 10, "log = false");
  ASSERT_EQ(run(text, quiet).exit_code, 0);
  EXPECT_FALSE(fs::exists(quiet / "topology_ops.csv"));
}

// A run that ends between outputs (here finish() at t = 3.5, outputs every 5; the same for a
// failure or a signal) still writes the attempts since its last output: the rows that led up to it.
TEST(Run, TopologyLogKeepsTheAttemptsAfterTheLastOutput) {
  const fs::path out = tmp("topology_log_pending");
  tv::scene::Scene sc = tv::scene::Scene::parse(logged_vesicle(), "test.toml");
  tv::Simulation sim(sc, options(sc, out));
  ASSERT_TRUE(sim.advance_to(3.5));  // the passes at t = 1, 2, 3 and the crossings
  const std::size_t pending = sim.operations().events.size();  // since the output at t = 0
  ASSERT_GT(pending, 0u);
  sim.finish();
  std::istringstream csv(slurp(out / "topology_ops.csv"));
  std::string line;
  std::getline(csv, line);
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    const double t = std::stod(line.substr(0, line.find(',')));
    EXPECT_GT(t, 0) << line;
    EXPECT_LE(t, sim.time() + 1e-9) << line;
    ++rows;
  }
  EXPECT_EQ(rows, pending);
}
