// The run's state check (src/run/state_check.h, issue 11 §5): what it checks between outputs,
// the repair of a short edge that turned a cell inside out, the stop with a message naming the
// cell, face and time, and a run's summary reporting the checks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/topology.h"
#include "src/run/run.h"
#include "src/run/state_check.h"
#include "src/scene/scene.h"
#include "topology_fixtures.h"

using namespace tv;
using namespace tvtest;
namespace fs = std::filesystem;

namespace {

// five_cell with its short central edge a-b (ids 0, 1) pushed through itself: a and b swap
// sides, so the side faces' loops run backward along that edge and their fan tetrahedra invert.
Tissue flipped_five_cell() {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  std::swap(t.X(2, 0), t.X(2, 1));
  return t;
}

}  // namespace

TEST(StateCheck, ValidTissuePassesAndChecksTheMovedCells) {
  Tissue t = Tissue::from_polys(build_aggregate(60, 3));
  run::StateCheck sc(std::nullopt);
  sc.initial(t, 0.0);
  // nothing moved: the k "moved most" cells (ties by index: 0..k-1) and the round-robin slice (the same)
  EXPECT_EQ(static_cast<int>(sc.cells_to_check(t).size()), run::StateCheck::moved_most_count(60));
  // one vertex moved far: every cell holding it is among the checked cells
  const int v = t.topo.cellv_idx[t.topo.cellv_ptr[17]];
  t.X.col(v) += Vec3(1e-3, 0, 0);
  const std::vector<int> cells = sc.cells_to_check(t);
  for (int j = 0; j < t.topo.num_cells; ++j)
    for (int q = t.topo.cellv_ptr[j]; q < t.topo.cellv_ptr[j + 1]; ++q)
      if (t.topo.cellv_idx[q] == v) {
        EXPECT_TRUE(std::binary_search(cells.begin(), cells.end(), j)) << "cell " << j;
      }
  topo::OpStats ops;
  EXPECT_FALSE(sc.after_step(t, 0.05, false, ops));
  EXPECT_FALSE(sc.after_step(t, 0.10, true, ops));
  EXPECT_EQ(sc.stats().full_checks, 2);  // initial + one full
  EXPECT_EQ(sc.stats().step_checks, 1);
}

// A cell that does not move while the cells around it do is still checked between outputs: the
// round-robin slice reaches it within ceil(cells / k) steps (before, only the k that moved most
// since the last step were checked, so a slowly moving cell could sit invalid until the next output).
TEST(StateCheck, ACellThatHardlyMovesIsCheckedWithinOneRound) {
  Tissue t = Tissue::from_polys(build_aggregate(60, 3));
  run::StateCheck sc(std::nullopt);
  sc.initial(t, 0.0);
  const int still = 30, nc = t.topo.num_cells, k = run::StateCheck::moved_most_count(nc);
  std::vector<char> fixed(t.X.cols(), 0);
  for (int q = t.topo.cellv_ptr[still]; q < t.topo.cellv_ptr[still + 1]; ++q) fixed[t.topo.cellv_idx[q]] = 1;
  topo::OpStats ops;
  int first = -1;
  for (int step = 0; step < (nc + k - 1) / k && first < 0; ++step) {
    for (int v = 0; v < t.X.cols(); ++v)
      if (!fixed[v]) t.X.col(v) += Vec3(1e-3, 0, 0);
    const std::vector<int> cells = sc.cells_to_check(t);
    if (std::binary_search(cells.begin(), cells.end(), still)) first = step;
    EXPECT_FALSE(sc.after_step(t, 0.05 * (step + 1), false, ops));
  }
  EXPECT_GE(first, 0) << "cell " << still << " was not checked in " << (nc + k - 1) / k << " steps";
  EXPECT_GT(first, 0);  // not at once: more than k cells moved more, and 30 is past the first slice
}

TEST(StateCheck, TopologyChangesAreChecked) {
  Tissue t = Tissue::from_polys(build_aggregate(60, 3));
  run::StateCheck sc(std::nullopt);
  sc.initial(t, 0.0);
  topo::OpStats ops;
  const int n0 = t.topo.num_cells, nv0 = t.topo.num_vertices;
  ASSERT_TRUE(topo::divide_cell(t, 5, 0.0, {}, ops));
  const std::vector<int> cells = sc.cells_to_check(t);
  // both daughters (5 and the appended one) and every neighbour whose faces gained a cut vertex
  EXPECT_TRUE(std::binary_search(cells.begin(), cells.end(), 5));
  EXPECT_TRUE(std::binary_search(cells.begin(), cells.end(), n0));
  int gained = 0;
  for (int j = 0; j < t.topo.num_cells; ++j)
    for (int q = t.topo.cellv_ptr[j]; q < t.topo.cellv_ptr[j + 1]; ++q)
      if (t.topo.cellv_idx[q] >= nv0) {
        ++gained;
        EXPECT_TRUE(std::binary_search(cells.begin(), cells.end(), j)) << "cell " << j;
        break;
      }
  EXPECT_GT(gained, 2);
  EXPECT_FALSE(sc.after_step(t, 0.05, false, ops));
}

TEST(StateCheck, InvertedCellStopsTheRunNamingCellFaceAndTime) {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  run::StateCheck sc(std::nullopt);  // no reconnection: no repair
  sc.initial(t, 0.0);
  std::swap(t.X(2, 0), t.X(2, 1));
  topo::OpStats ops;
  try {
    sc.after_step(t, 12.5, false, ops);
    FAIL() << "an inverted cell passed";
  } catch (const SimulationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("t = 12.5"), std::string::npos) << m;
    EXPECT_NE(m.find("cell "), std::string::npos) << m;
    EXPECT_NE(m.find(", face "), std::string::npos) << m;
    EXPECT_NE(m.find("inverted fan tetrahedron"), std::string::npos) << m;
  }
  // the initial check refuses an invalid start too
  run::StateCheck sc2(std::nullopt);
  EXPECT_THROW(sc2.initial(flipped_five_cell(), 0.0), SimulationError);
}

TEST(StateCheck, ShortFlippedEdgeIsRepairedByReconnection) {
  Tissue t = Tissue::from_polys(five_cell(0.01));
  run::StateCheck sc(topo::ReconnectionParams{});
  sc.initial(t, 0.0);
  std::swap(t.X(2, 0), t.X(2, 1));
  ASSERT_FALSE(check_tissue(t).valid);
  topo::OpStats ops;
  EXPECT_TRUE(sc.after_step(t, 1.0, true, ops));  // repaired: the topology changed
  EXPECT_EQ(ops.ih, 1);
  EXPECT_EQ(sc.stats().repairs, 1);
  EXPECT_TRUE(valid(t));
}

TEST(StateCheck, RunSummaryReportsTheChecks) {
  const fs::path out = fs::temp_directory_path() / ("tv_test_state_check_" + std::to_string(::getpid()));
  fs::remove_all(out);
  scene::Scene sc = scene::Scene::parse(R"(
[run]
t_end = 0.2
seed = 11
[tissue]
kind = "vesicle"
cells = 40
[mechanics]
[growth]
mode = "constant"
tau_cycle = 1.0
[division]
[reconnection]
interval = 0.05
[output]
every = 0.1
vtu = false
)",
                                        "test.toml");
  RunOptions o;
  o.out_dir = out.string();
  o.quiet = true;
  o.scene_text = sc.resolved_toml();
  const RunResult r = run_scene(sc, o);
  EXPECT_EQ(r.exit_code, 0) << r.error;
  std::ifstream f(out / "summary.json");
  std::stringstream s;
  s << f.rdbuf();
  const std::string j = s.str();
  // initial + one per output at t = 0.1 and 0.2; a partial check after every other step
  EXPECT_NE(j.find("\"state_check\": {\"full_checks\": 3"), std::string::npos) << j;
  fs::remove_all(out);
}

// The run's start (and every full check) applies the vertex-star invariant, as `check` does: two
// valid cubes that touch along one edge (the outside holds it in four faces) are refused.
TEST(StateCheck, VertexStarInvariantAtTheStart) {
  const PolyTissue p = two_cubes(Vec3(1, 1, 0));
  const Tissue t = Tissue::from_polys(p);
  run::StateCheck sc(std::nullopt);
  try {
    sc.initial(t, 0.0);
    FAIL() << "a broken vertex star passed";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("[vertex_star_edge]"), std::string::npos) << e.what();
  }
}
