// The Brusselator law (src/turing/brusselator.cpp), selected and initialised from a scene only:
// its parameters are its own scene keys, its uniform steady state (a, b/a) is a fixed point of
// every integrator, its Jacobian there is the analytic one, and a small tissue run through
// Simulation (what `turingvertex run` does) ends ok with finite, positive concentrations.
// Also: a species other than A and I initialised from a scene (turing.mean_<S>), and analyze /
// render taking a run's species (not "A") from its scene.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/analysis/analysis.h"
#include "src/checkpoint.h"
#include "src/run/simulation.h"
#include "src/scene/module_params.h"
#include "src/scene/scene.h"
#include "src/turing/reaction.h"
#include "src/turing/turing.h"

using namespace tv;

namespace {

// a = 1.5, b = 2: steady state (a, b/a) = (1.5, 4/3) written to 17 digits in the scene.
const char* kLaw = R"(
[turing]
model = "brusselator"
brusselator_a = 1.5
brusselator_b = 2.0
gamma = 2.0
init = "constant"
mean_A = 1.5
mean_I = 1.3333333333333333
)";

}  // namespace

TEST(Brusselator, SelectedFromASceneWithItsOwnParameters) {
  const chem::Params p = scene::turing_params(scene::Scene::parse(kLaw, "b.toml"));
  EXPECT_EQ(p.model, "brusselator");
  EXPECT_EQ(p.law_param("brusselator_a"), 1.5);
  EXPECT_EQ(p.law_param("brusselator_b"), 2.0);
  const auto law = chem::make_reaction(p);
  EXPECT_EQ(law->species(), (std::vector<std::string>{"A", "I"}));
  const auto ss = law->uniform_steady_state();
  ASSERT_EQ(ss.size(), 2u);
  EXPECT_EQ(ss[0], 1.5);
  EXPECT_EQ(ss[1], 2.0 / 1.5);
  // dR/drho at (a, b/a): gamma [[b - 1, a^2], [-b, -a^2]]
  double J[4];
  law->jacobian(ss.data(), J);
  const double g = 2, a = 1.5, b = 2;
  EXPECT_NEAR(J[0], g * (b - 1), 1e-14);
  EXPECT_NEAR(J[1], g * a * a, 1e-14);
  EXPECT_NEAR(J[2], -g * b, 1e-14);
  EXPECT_NEAR(J[3], -g * a * a, 1e-14);
  // out-of-range law parameters are errors naming the key
  try {
    (void)scene::Scene::parse("[turing]\nmodel = \"brusselator\"\nbrusselator_b = -1.0\n", "bad.toml");
    FAIL() << "a negative brusselator_b was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("turing.brusselator_b"), std::string::npos) << e.what();
  }
}

TEST(Brusselator, SteadyStateStaysPut) {
  Tissue t = Tissue::from_polys(build_block(3, 3, 2));
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  chem::Params p = scene::turing_params(scene::Scene::parse(kLaw, "b.toml"));
  for (const char* integ : {"euler", "imex", "imex2", "split", "ros2"}) {
    p.integrator = integ;
    p.dt = 1e-3;
    chem::Turing tur(p);
    tur.initialise(t, g, 1);
    tur.advance(t, g, 0.5);
    // R(a, b/a) = 0 up to rounding (~1e-16 per evaluation); 500 steps stay far below 1e-12
    for (int j = 0; j < t.num_cells(); ++j) {
      EXPECT_NEAR(t.state.m(0, j) / g.cell_volume[j], 1.5, 1e-12) << integ;
      EXPECT_NEAR(t.state.m(1, j) / g.cell_volume[j], 2.0 / 1.5, 1e-12) << integ;
    }
  }
}

// End to end: the scene as `turingvertex run` reads it; random start around the steady state.
TEST(Brusselator, SheetRunThroughSimulation) {
  RunOptions o;
  o.quiet = true;
  o.write_files = false;
  Simulation sim(scene::Scene::parse(R"(
[run]
t_end = 20.0
[tissue]
kind = "sheet"
cells = 60
[turing]
model = "brusselator"
integrator = "ros2"
dt = 1.0
mean_A = 2.0
mean_I = 1.75
)",
                                     "sheet.toml"),
                 o);
  while (sim.step()) {
  }
  ASSERT_EQ(sim.status(), "ok") << sim.error();
  for (const char* s : {"A", "I"})
    for (double c : sim.concentration(s)) {
      EXPECT_TRUE(std::isfinite(c)) << s;
      EXPECT_GT(c, 0) << s;  // the law keeps the positive quadrant invariant
    }
  EXPECT_EQ(sim.finish().exit_code, 0);
}

// A species other than A and I, initialised from a scene key mean_<S>.
TEST(Brusselator, ThirdSpeciesInitialisedFromAScene) {
  RunOptions o;
  o.quiet = true;
  o.write_files = false;
  Simulation sim(scene::Scene::parse("[run]\nt_end = 0.1\n[tissue]\nkind = \"block\"\ncells = 9\n[turing]\n"
                                     "model = \"diffusion\"\ninit = \"constant\"\nmean_X = 0.75\n",
                                     "x.toml"),
                 o);
  // pure transport of a uniform field: it stays 0.75 (m = 0.75 v and back, a few ulp)
  for (double c : sim.concentration("X")) EXPECT_NEAR(c, 0.75, 1e-15);
  while (sim.step()) {
  }
  EXPECT_EQ(sim.status(), "ok") << sim.error();
  for (double c : sim.concentration("X")) EXPECT_NEAR(c, 0.75, 1e-13);
  EXPECT_THROW((void)scene::turing_params(scene::Scene::parse("[turing]\nmean_X = 1.0\n", "gm.toml")),
               InvalidInput);  // gierer-meinhardt has no species X
}

namespace {
int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
std::string file_text(const std::string& path) {
  std::stringstream s;
  s << std::ifstream(path).rdbuf();
  return s.str();
}
// The `spots` column (the 4th) of analyze's CSV rows, in order.
std::vector<int> spots_column(const std::string& csv) {
  std::vector<int> out;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream l(line);
    std::string f;
    for (int k = 0; k < 4 && std::getline(l, f, ','); ++k) {
    }
    out.push_back(std::stoi(f));
  }
  return out;
}
}  // namespace

// analyze and render take the species from the run, not a hard-wired "A": a two-species run whose
// species are X and Y (the diffusion law, species from turing.mean_<S>) with output.species = "Y".
// The expected spot counts are find_spots() on the checkpoints' own concentrations.
TEST(Species, AnalyzeAndRenderTakeTheRunsSpecies) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / ("tv_test_species_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string run = (d / "run").string(), bin = TV_BINARY;
  std::ofstream((d / "xy.toml").string())
      << "[run]\nt_end = 1.0\n[tissue]\nkind = \"sheet\"\ncells = 40\n"
         "[turing]\nmodel = \"diffusion\"\ndt = 0.01\nmean_X = 0.5\nmean_Y = 0.2\n"
         "[output]\nevery = 1.0\nspecies = \"Y\"\nvtu = false\ncells = false\n"
         "adjacency = false\n";
  ASSERT_EQ(sh(bin + " run " + (d / "xy.toml").string() + " --out " + run + " --quiet"), 0);
  const std::vector<std::string> cps = {run + "/checkpoint_0000.tvc", run + "/checkpoint_0001.tvc"};
  auto expected = [&](const std::string& species, double threshold) {
    std::vector<int> n;
    for (const auto& cp : cps) {
      const Tissue T = read_checkpoint(cp).tissue;
      Geometry g;
      compute_geometry(T.topo, T.X, g);
      const auto it = std::find(T.state.species.begin(), T.state.species.end(), species);
      EXPECT_NE(it, T.state.species.end());
      const int row = static_cast<int>(it - T.state.species.begin());
      std::vector<double> conc;
      for (int j = 0; j < T.num_cells(); ++j) conc.push_back(T.state.m(row, j) / g.cell_volume[j]);
      n.push_back(analysis::find_spots(T.topo, conc, threshold).count);
    }
    return n;
  };
  const std::string out = (d / "out.txt").string();
  // a run folder: its output.species (Y); the random start on [0, 2 mean] has spots above the mean
  ASSERT_EQ(sh(bin + " analyze " + run + " --threshold 0.2 > " + out + " 2>/dev/null"), 0);
  const std::vector<int> y = expected("Y", 0.2);
  EXPECT_GT(y[0], 0);
  EXPECT_EQ(spots_column(file_text(out)), y);
  // --species chooses another
  ASSERT_EQ(sh(bin + " analyze " + run + " --species X --threshold 0.5 > " + out + " 2>/dev/null"), 0);
  EXPECT_EQ(spots_column(file_text(out)), expected("X", 0.5));
  // a single file has no run scene: A (the diffusion law also carries the defaulted mean_A and
  // mean_I as species A and I); a species the tissue lacks is an error naming those it has
  ASSERT_EQ(sh(bin + " analyze " + cps[1] + " > " + out + " 2>/dev/null"), 0);
  EXPECT_EQ(spots_column(file_text(out)), std::vector<int>{expected("A", 0.5)[1]});
  EXPECT_EQ(sh(bin + " analyze " + cps[1] + " --species Q > " + out + " 2>&1"), 1);
  EXPECT_NE(file_text(out).find("no species Q to count spots of (it has A, I, X, Y"), std::string::npos)
      << file_text(out);
  // render --color auto: the run's species (Y), not id
  ASSERT_EQ(
      sh(bin + " render " + cps[1] + " --size 64x48 -o " + (d / "y.png").string() + " > " + out + " 2>&1"),
      0);
  EXPECT_NE(file_text(out).find(" by Y,"), std::string::npos) << file_text(out);
  fs::remove_all(d);
}
