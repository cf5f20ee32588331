// run.threads / --threads: the coupled step (mechanics geometry, gradient and friction solve,
// chemistry, growth, divisions, reconnection) gives bit-identical results for 1 and 2 threads,
// because every parallel pass writes disjoint slots and sums in a fixed order (parallel.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/mechanics/parallel.h"
#include "src/run/coupled_bench.h"
#include "src/run/run.h"
#include "src/scene/scene.h"
#include "src/turing/turing.h"
#include "tests/test_files.h"

namespace fs = std::filesystem;

namespace {

#if defined(TV_SANITIZE) || !defined(NDEBUG)
constexpr int kSteps = 8;
#else
constexpr int kSteps = 30;
#endif

template <class A>
bool same_bits(const A& a, const A& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(*a.data()) * a.size()) == 0;
}

struct Outcome {
  tv::Tissue T;
  long divisions = 0, reconnections = 0;
};

Outcome coupled(const tv::Tissue& start, int threads) {
  const tv::mech::ThreadLimit limit(threads);
  // fast growth (a cycle of 1) and a reconnection pass every 10 steps, so that divisions and
  // reconnections happen within a few steps
  tv::run::CoupledBench b(
      start, tv::run::coupled_bench_scene(
                 "activator", {"growth.tau_cycle=1", "reconnection.interval=0.05", "reconnection.dl_th=0.1"},
                 threads));
  for (int s = 0; s < kSteps; ++s) b.step();
  return {b.tissue(), b.ops.divisions, b.ops.ih + b.ops.hi};
}

TEST(Threads, CoupledStepsBitIdenticalForOneAndTwoThreads) {
  const tv::Tissue start = tv::Tissue::from_polys(tv::build_vesicle(300, 3));
  ASSERT_GT(start.topo.num_faces, 2 * 512);  // the passes really split (parallel.h: grain 512)
  const Outcome one = coupled(start, 1), two = coupled(start, 2);
  EXPECT_GT(one.divisions, 0);  // the run went through topology changes
  EXPECT_EQ(one.divisions, two.divisions);
  EXPECT_EQ(one.reconnections, two.reconnections);
  ASSERT_EQ(one.T.num_cells(), two.T.num_cells());
  EXPECT_EQ(one.T.topo.face_vtx, two.T.topo.face_vtx);
  EXPECT_EQ(one.T.topo.cell_face, two.T.topo.cell_face);
  EXPECT_TRUE(same_bits(one.T.X, two.T.X));
  EXPECT_TRUE(same_bits(one.T.state.m, two.T.state.m));
  EXPECT_EQ(one.T.state.v_eq, two.T.state.v_eq);  // exact: operator== on doubles
  EXPECT_NE(start.X.cols(), one.T.X.cols());
}

// The chemistry alone (src/turing/: concentrations, reactions, transport, the ros2 Jacobian,
// block-Jacobi preconditioner and its application, the products A x) on 1 and 2 threads: every
// integrator gives the same bits. More than 2 x 512 cells, so the per-cell passes really split
// (parallel.h). stiff: ros2 at gamma = 100 from a first step of 0.001, where block-Jacobi
// stalls and the frozen ILU preconditions (2 ILUs here).
std::string chemistry_state(const char* integrator, const char* linear_solver, int threads,
                            bool stiff = false, bool linear = false) {
  const tv::mech::ThreadLimit limit(threads);
  tv::Tissue t = tv::Tissue::from_polys(tv::build_block(12, 12, 8));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.08, 0.08);
  for (Eigen::Index i = 0; i < t.X.size(); ++i) t.X.data()[i] += u(rng);  // unequal volumes and areas
  tv::Geometry g;
  tv::compute_geometry(t.topo, t.X, g);
  tv::chem::Params p;
  p.integrator = integrator;
  p.linear_solver = linear_solver;
  p.gamma = stiff ? 100 : 10;
  p.dt = stiff ? 1.0 : 2e-4;
  p.threads = threads;
  p.init = "constant";
  if (linear) p.geometry = "linear";  // the time derivative and the per-step weights too
  tv::chem::Turing tur(p);
  tur.initialise(t, g, 3);
  for (Eigen::Index i = 0; i < t.state.m.size(); ++i) t.state.m.data()[i] *= 1.0 + 2.0 * u(rng);  // +-16 %
  const Eigen::MatrixXd m0 = t.state.m;
  if (stiff) tur.set_adaptive_step(0.001);   // a long first step: block-Jacobi stalls there
  tv::chem::StartGeometry start = tv::chem::StartGeometry::of(t, g);  // 3 % and 2 % smaller
  start.cell_volume *= 0.97;
  for (double& s : start.face_s) s *= 0.98;
  const auto st = tur.advance(t, g, 0.001, linear ? &start : nullptr);  // not stiff: 5 fixed steps
  if (linear) {
    EXPECT_EQ(tur.linear_calls(), 1);
  }
  EXPECT_GT((t.state.m - m0).cwiseAbs().maxCoeff(), 1e-6) << integrator;  // the state moved
  if (stiff) {
    EXPECT_GT(st.factorizations, 0);
  }
  return std::string(reinterpret_cast<const char*>(t.state.m.data()), sizeof(double) * t.state.m.size());
}

TEST(Threads, ChemistryBitIdenticalForOneAndTwoThreads) {
  ASSERT_GT(12 * 12 * 8, 2 * 512);
#if defined(TV_SANITIZE) || !defined(NDEBUG)
  const char* const integrators[] = {"euler", "ros2"};  // the shared passes and ros2's own
#else
  const char* const integrators[] = {"euler", "imex", "imex2", "split", "ros2", "ros3p", "ros34pw2", "rodas4"};
#endif
  for (const char* in : integrators)
    EXPECT_EQ(chemistry_state(in, "iterative", 1), chemistry_state(in, "iterative", 2)) << in;
  EXPECT_EQ(chemistry_state("ros2", "direct", 1), chemistry_state("ros2", "direct", 2));
  EXPECT_EQ(chemistry_state("ros2", "iterative", 1, true), chemistry_state("ros2", "iterative", 2, true));
  EXPECT_EQ(chemistry_state("rodas4", "iterative", 1, false, true), chemistry_state("rodas4", "iterative", 2, false, true));
}

using tv::test::slurp;

// series.csv without its last column (wall_s, the wall clock)
std::string series_without_wall(const fs::path& p) {
  std::istringstream in(slurp(p));
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

// The run command end to end: run.threads = 1 and 2 write the same series and cell tables.
TEST(Threads, RunOutputsBitIdenticalForOneAndTwoThreads) {
  const fs::path base = fs::temp_directory_path() / ("tv_test_threads_" + std::to_string(::getpid()));
  fs::remove_all(base);
  const std::string text = std::string(R"(
[run]
t_end = )") + (kSteps >= 30 ? "0.1" : "0.03") +
                           R"(
seed = 5
[tissue]
kind = "vesicle"
cells = 300
[mechanics]
[turing]
init = "constant"
[growth]
tau_cycle = 1.0
[division]
[reconnection]
interval = 0.05
dl_th = 0.1
[output]
every = 0.05
)";
  for (int threads : {1, 2}) {
    tv::scene::Scene sc =
        tv::scene::Scene::parse(text, "threads.toml", {"run.threads=" + std::to_string(threads)});
    tv::RunOptions o;
    o.out_dir = (base / std::to_string(threads)).string();
    o.quiet = true;
    o.scene_text = text;
    const tv::RunResult r = tv::run_scene(sc, o);
    ASSERT_EQ(r.exit_code, 0) << r.error;
  }
  const std::string s1 = series_without_wall(base / "1" / "series.csv");
  EXPECT_EQ(s1, series_without_wall(base / "2" / "series.csv"));
  EXPECT_GT(std::count(s1.begin(), s1.end(), '\n'), 2);
  int tables = 0;
  for (const auto& e : fs::directory_iterator(base / "1"))
    if (e.path().filename().string().rfind("cells_", 0) == 0) {
      ++tables;
      EXPECT_EQ(slurp(e.path()), slurp(base / "2" / e.path().filename())) << e.path().filename();
    }
  EXPECT_GE(tables, 2);
  fs::remove_all(base);
}

}  // namespace
