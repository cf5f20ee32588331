// The run guards (docs/turing.md "Guards"): a fixed step past its limit is refused before it is
// taken; concentrations leaving the plausible range, a collapse onto the trivial state and a
// per-step change the method cannot resolve stop the run; every run reports an error estimate;
// the default scene ends "ok" with a pattern for several seeds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/mechanics/mechanics.h"
#include "src/run/run.h"
#include "src/scene/scene.h"
#include "src/turing/turing.h"

using namespace tv;
namespace fs = std::filesystem;

namespace {

Geometry geom(const Tissue& t) {
  Geometry g;
  compute_geometry(t.topo, t.X, g);
  return g;
}

std::string error_of(chem::Turing& tur, Tissue& t, const Geometry& g, double duration) {
  try {
    tur.advance(t, g, duration);
  } catch (const SimulationError& e) {
    return e.what();
  }
  return "";
}

#if defined(__SANITIZE_ADDRESS__) || !defined(NDEBUG)
constexpr bool kSlowBuild = true;
#else
constexpr bool kSlowBuild = false;
#endif

}  // namespace

// The default scene's old setting (IMEX, dt = 0.01) on the paper's random start: refused at the
// first step with the limit, the cell and the remedy in the message; the state is untouched.
TEST(Guards, FixedStepPastReactionLimitIsRefused) {
  Tissue t = Tissue::from_polys(build_sheet(200, 2));
  const Geometry g = geom(t);
  chem::Params p;
  p.integrator = "imex";
  p.dt = 0.01;
  chem::Turing tur(p);
  tur.initialise(t, g, 2);
  const Eigen::MatrixXd m0 = t.state.m;
  const chem::StepLimit lim = tur.step_limit(t, g);
  EXPECT_LT(lim.limit, p.dt);
  EXPECT_GE(lim.cell, 0);
  const std::string msg = error_of(tur, t, g, 1.0);
  EXPECT_NE(msg.find("refused"), std::string::npos) << msg;
  EXPECT_NE(msg.find("reaction stability limit"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cell id " + std::to_string(lim.cell)), std::string::npos) << msg;
  EXPECT_NE(msg.find("integrator = \"ros2\""), std::string::npos) << msg;
  EXPECT_EQ(t.state.m, m0);  // nothing was run
  EXPECT_EQ(tur.total_steps(), 0);
  // The limit is 2/|lambda| of the cell's reaction Jacobian: check it against Eigen's eigenvalues.
  int j = 0;
  while (t.state.id[j] != lim.cell) ++j;
  const double ra = t.state.m(0, j) / g.cell_volume[j], ri = t.state.m(1, j) / g.cell_volume[j];
  Eigen::Matrix2d J;
  J << 2 * ra / ri - 1, -ra * ra / (ri * ri), 2 * ra, -1;
  EXPECT_NEAR(lim.limit, 2 / J.eigenvalues().cwiseAbs().maxCoeff(), 1e-9 * lim.limit);
  // Euler's limit adds the transport: at the uniform state on this sheet the step 0.03 is past it.
  p.integrator = "euler";
  p.init = "constant";
  p.init_mean = {{"A", 1.0}, {"I", 1.0}};
  p.dt = 0.05;
  chem::Turing eu(p);
  eu.initialise(t, g, 1);
  const std::string m2 = error_of(eu, t, g, 0.1);
  EXPECT_NE(m2.find("explicit stability limit"), std::string::npos) << m2;
  EXPECT_NE(m2.find("transport"), std::string::npos) << m2;
}

// A concentration above guard_factor x max(steady state, initial maximum) stops the run, naming
// the cell, the species and the key.
TEST(Guards, ImplausibleConcentrationStopsTheRun) {
  Tissue t = Tissue::from_polys(build_block(4, 4, 1));
  const Geometry g = geom(t);
  chem::Params p;
  p.init = "constant";
  p.init_mean = {{"A", 1.0}, {"I", 1.0}};
  p.integrator = "ros2";
  p.dt = 0.01;
  chem::Turing tur(p);
  tur.initialise(t, g, 1);
  tur.advance(t, g, 0.01);  // the range is fixed at the first call: hi = 100 x max(1, 1) = 100
  t.state.m(0, 5) = 500 * g.cell_volume[5];  // rho_A = 500 in cell 5
  const std::string msg = error_of(tur, t, g, 1e-3);
  EXPECT_NE(msg.find("cell id 5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("ρ_A"), std::string::npos) << msg;
  EXPECT_NE(msg.find("turing.guard_factor"), std::string::npos) << msg;
  // the range is the law's: 100 x max(rho_u = 1, initial max = 1)
  const auto r = tur.law().plausible_range({1.0, 1.0}, 100, 1e-3);
  EXPECT_DOUBLE_EQ(r.hi[0], 100);
  EXPECT_EQ(r.collapse_species, 0);
}

// Every cell's activator far below rho_u: the tissue has fallen onto (0, 0) (what IMEX at a
// large step did to seed 3 of the default scene).
TEST(Guards, CollapseOntoTrivialStateStopsTheRun) {
  Tissue t = Tissue::from_polys(build_block(4, 4, 1));
  const Geometry g = geom(t);
  chem::Params p;
  p.init = "constant";
  p.init_mean = {{"A", 1e-5}, {"I", 1.0}};
  p.integrator = "imex";
  p.dt = 1e-3;
  chem::Turing tur(p);
  tur.initialise(t, g, 1);
  const std::string msg = error_of(tur, t, g, 0.01);
  EXPECT_NE(msg.find("collapsed"), std::string::npos) << msg;
  EXPECT_NE(msg.find("turing.guard_collapse"), std::string::npos) << msg;
  EXPECT_EQ(tur.total_steps(), 1);  // caught after the first step
}

// A per-step change above guard_step_change x (|rho| + scale) stops a fixed-step run.
TEST(Guards, UnresolvedStepChangeStopsTheRun) {
  Tissue t = Tissue::from_polys(build_block(4, 4, 1));
  const Geometry g = geom(t);
  chem::Params p;
  p.integrator = "euler";
  p.dt = 1e-3;
  p.guard_step_change = 1e-4;  // far below what one step changes from a random start
  chem::Turing tur(p);
  tur.initialise(t, g, 3);
  const std::string msg = error_of(tur, t, g, 0.01);
  EXPECT_NE(msg.find("in one step"), std::string::npos) << msg;
  EXPECT_NE(msg.find("turing.guard_step_change"), std::string::npos) << msg;
  p.guard_step_change = 0.5;  // the default passes the same run
  chem::Turing ok(p);
  ok.initialise(t, g, 3);
  EXPECT_EQ(error_of(ok, t, g, 0.01), "");
}

// The step-doubling estimate of a fixed-step run against its true error (a run at dt/8, whose
// own error is 8x smaller, as reference): within a factor 3 either way.
TEST(Guards, StepDoublingEstimateMatchesTrueError) {
  Tissue t0 = Tissue::from_polys(build_vesicle(100, 1));
  const Geometry g = geom(t0);
  for (const char* integ : {"euler", "imex"}) {
    auto run = [&](double dt, chem::ErrorEstimate* est) {
      Tissue t = t0;
      chem::Params p;
      p.integrator = integ;
      p.dt = dt;
      p.init = "constant";
      chem::Turing tur(p);
      tur.initialise(t, g, 1);
      for (int j = 0; j < t.num_cells(); ++j) t.state.m(0, j) *= 1 + 0.3 * std::sin(0.7 * j);  // smooth start
      tur.advance(t, g, 1.0);
      if (est) *est = tur.error_estimate();
      Eigen::MatrixXd rho = t.state.m;
      for (int j = 0; j < t.num_cells(); ++j) rho.col(j) /= g.cell_volume[j];
      return rho;
    };
    chem::ErrorEstimate est;
    const Eigen::MatrixXd coarse = run(2e-3, &est), fine = run(2.5e-4, nullptr);
    const double truth = (coarse - fine).cwiseAbs().maxCoeff() * 8.0 / 7.0;  // Richardson on the reference
    EXPECT_GT(est.samples, 0) << integ;
    EXPECT_GT(est.absolute, truth / 3) << integ << ": estimate " << est.absolute << ", true " << truth;
    EXPECT_LT(est.absolute, truth * 3) << integ << ": estimate " << est.absolute << ", true " << truth;
  }
}

// The mechanics' step-doubling estimate (explicit Euler) against its true error (a run at dt/8
// as reference, Richardson-corrected) and its order; rk's accumulated estimate is reported: a
// relaxation of a perturbed block with v_eq spread around 1.
// The 6-cell block of the mechanics error tests: positions jittered by +-0.05, v_eq in 0.7..1.3.
static Tissue perturbed_block() {
  Tissue t0 = Tissue::from_polys(build_block(3, 2, 1));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05), w(0.7, 1.3);
  for (Eigen::Index i = 0; i < t0.X.size(); ++i) t0.X.data()[i] += u(rng);
  for (auto& v : t0.state.v_eq) v = w(rng);
  return t0;
}

TEST(Guards, MechanicsErrorEstimateMatchesTrueError) {
  const Tissue t0 = perturbed_block();
  auto run = [&](const char* integ, double dt, mech::ErrorEstimate* est) {
    Tissue t = t0;
    mech::Params p;
    p.integrator = integ;
    p.dt = dt;
    p.rk_tolerance = 1e-7;
    mech::Mechanics m(p);
    m.topology_changed(t);
    m.advance(t, 0.5);
    if (est) *est = m.error_estimate();
    return Positions(t.X);
  };
  mech::ErrorEstimate est, est_rk;
  const Positions coarse = run("euler", 0.002, &est), fine = run("euler", 0.002 / 8, nullptr);
  const double truth = (coarse - fine).colwise().norm().maxCoeff() * 8.0 / 7.0;
  EXPECT_GT(est.samples, 0);
  // A stiff, damped relaxation: the early local errors decay, so the sum of local errors is an
  // upper bound here (measured at dt 0.005: 0.24 against a true 5.9e-4), not a match. Halving
  // dt must shrink it between first order (x1/2) and the sampled transient's h^2 (x1/4: each
  // sample stands for the next error_every steps, and the first one dominates; measured 3.3).
  EXPECT_GT(est.absolute, truth) << "estimate " << est.absolute << ", true " << truth;
  mech::ErrorEstimate half;
  run("euler", 0.001, &half);
  EXPECT_GT(est.absolute / half.absolute, 1.6);
  EXPECT_LT(est.absolute / half.absolute, 4.4);
  run("rk", 0.005, &est_rk);
  EXPECT_GT(est_rk.samples, 0);
  EXPECT_GT(est_rk.absolute, 0);
  EXPECT_LT(est_rk.absolute, est.absolute);  // rk at 1e-7 per step is far more accurate
}

// The implicit integrator's step-doubling estimate on the same perturbed block. The reference is
// rk at rk_tolerance 1e-11 per step (its error, <= 1e-11 x steps, is far below the implicit
// errors compared).
TEST(Guards, ImplicitErrorEstimateMatchesTrueError) {
  const Tissue t0 = perturbed_block();
  auto params = [](const char* integ, double dt, int every) {
    mech::Params p;
    p.integrator = integ;
    p.dt = dt;
    p.rk_tolerance = 1e-11;
    p.error_every = every;
    return p;
  };
  auto run = [&](Tissue& t, const mech::Params& p, double duration, mech::ErrorEstimate* est = nullptr) {
    mech::Mechanics m(p);
    m.topology_changed(t);
    m.advance(t, duration);
    if (est) *est = m.error_estimate();
  };
  // One step's local error, at the start (fast transient) and after 0.1 (slow relaxation): the
  // Richardson estimate 2|X_h - X_h/2,h/2| matched the true local error to 1-6 % (measured
  // ratios 0.94 and 0.97; dt 0.02: 0.90, 0.91; dt 0.001: 0.985, 0.994).
  for (double t_start : {0.0, 0.1}) {
    Tissue t = t0;
    if (t_start > 0) run(t, params("rk", 0.001, 16), t_start);
    Tissue ti = t;
    const double dt = 0.005;
    run(t, params("rk", 0.001, 16), dt);
    mech::ErrorEstimate one;
    run(ti, params("implicit", dt, 1), dt, &one);
    const double local = (ti.X - t.X).colwise().norm().maxCoeff();
    EXPECT_EQ(one.samples, 1);
    EXPECT_NE(one.method.find("implicit: step doubling"), std::string::npos) << one.method;
    EXPECT_GT(one.absolute / local, 0.8)
        << "t0 " << t_start << ": estimate " << one.absolute << ", true " << local;
    EXPECT_LT(one.absolute / local, 1.25)
        << "t0 " << t_start << ": estimate " << one.absolute << ", true " << local;
  }
  // The global estimate (mean sampled local error x steps, default error_every = 16) over 0.5:
  // like euler's, an upper bound on this stiff damped relaxation, since the early local errors
  // are damped out (measured dt 0.01: 0.194 against a true 3.6e-4, 541x; every step sampled:
  // 0.036, 100x). The sampling must not change the trajectory: bit-identical to error_every = 0.
  Tissue ref = t0, a = t0, b = t0;
  run(ref, params("rk", 0.001, 16), 0.5);
  mech::ErrorEstimate est, off;
  run(a, params("implicit", 0.01, 16), 0.5, &est);
  run(b, params("implicit", 0.01, 0), 0.5, &off);
  const double truth = (a.X - ref.X).colwise().norm().maxCoeff();
  EXPECT_EQ(est.samples, 4);  // steps 0, 16, 32, 48 of 50
  EXPECT_GT(est.absolute, truth) << "estimate " << est.absolute << ", true " << truth;
  EXPECT_LT(est.absolute, 2000 * truth) << "estimate " << est.absolute << ", true " << truth;
  EXPECT_TRUE(a.X == b.X) << "the error samples changed the implicit trajectory";
  EXPECT_EQ(off.samples, 0);
  EXPECT_TRUE(std::isnan(off.absolute));
}

// The main job for several seeds: the default scene ends "ok" with >= 1 spot and a plausible
// maximum (ros2 reference: 3-4 spots, max rho_A ~ 2.8), and reports its error estimate.
class DefaultSceneSeed : public ::testing::TestWithParam<int> {};
TEST_P(DefaultSceneSeed, EndsOkWithAPattern) {
  const int seed = GetParam();
  const fs::path out = fs::temp_directory_path() / ("tv_test_guards_" + std::to_string(::getpid())) /
                       ("seed" + std::to_string(seed));
  fs::remove_all(out);
  std::vector<std::string> sets = {"run.seed=" + std::to_string(seed), "output.vtu=false",
                                   "output.checkpoint=false", "output.adjacency=false", "output.cells=false"};
  if (kSlowBuild) sets.push_back("run.t_end=10");  // sanitizer builds: the start only
  scene::Scene sc = scene::Scene::parse(scene::Scene::default_text(), "<default scene>", sets);
  RunOptions o;
  o.out_dir = out.string();
  o.quiet = true;
  o.scene_text = sc.resolved_toml();
  const RunResult r = run_scene(sc, o);
  ASSERT_EQ(r.exit_code, 0) << r.error;
  std::ifstream f(out / "series.csv");
  std::string line, last, header;
  std::getline(f, header);
  while (std::getline(f, line)) last = line;
  std::vector<std::string> cols, vals;
  for (std::stringstream a(header), b(last);;) {
    std::string x, y;
    if (!std::getline(a, x, ',') || !std::getline(b, y, ',')) break;
    cols.push_back(x);
    vals.push_back(y);
  }
  auto col = [&](const std::string& name) {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return std::stod(vals[i]);
    ADD_FAILURE() << "no column " << name;
    return 0.0;
  };
  const double amax = col("conc_A_max");
  EXPECT_GT(amax, kSlowBuild ? 0.5 : 1.5);
  EXPECT_LT(amax, 10.0);
  if (!kSlowBuild) {
    EXPECT_GE(col("spots"), 1);
  }
  std::ifstream sj(out / "summary.json");
  std::stringstream ss;
  ss << sj.rdbuf();
  EXPECT_NE(ss.str().find("\"error_estimate\": {"), std::string::npos);
  EXPECT_NE(ss.str().find("\"status\": \"ok\""), std::string::npos);
  fs::remove_all(out);
}
// Seeds 2, 3 and 6 gave 7e5, 1e-42 and 9e14 with "ok" under the old IMEX default.
INSTANTIATE_TEST_SUITE_P(Guards, DefaultSceneSeed, ::testing::Values(2, 3, 6));
