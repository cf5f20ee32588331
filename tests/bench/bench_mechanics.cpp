// Mechanics benchmarks (issue 3): energy+gradient, the friction solve alone, and one full
// mechanics step (gradient + friction solve, explicit Euler) on the 200-, 2000- and 4000-cell
// vesicles, 1 and 2 threads. v_eq = 1 (the builder's mean volume), so every term is active.
//   ./build/tv_bench --benchmark_filter=Mech
// Counters: us_per_vertex (per evaluation), iterations of the friction solver per step.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "geometry/builders.h"
#include "src/mechanics/mechanics.h"
#ifdef TV_HAVE_TBB
#include <tbb/global_control.h>
#endif

namespace {

const tv::Tissue& vesicle(int cells) {
  static std::map<int, std::unique_ptr<tv::Tissue>> cache;
  auto& p = cache[cells];
  if (!p) p = std::make_unique<tv::Tissue>(tv::Tissue::from_polys(tv::build_vesicle(cells, 1)));
  return *p;
}

struct Threads {
#ifdef TV_HAVE_TBB
  explicit Threads(int n) : limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(n)) {}
  tbb::global_control limit;
#else
  explicit Threads(int) {}
#endif
};

void per_vertex(benchmark::State& s, const tv::Tissue& t) {
  s.counters["vertices"] = static_cast<double>(t.num_vertices());
  s.counters["us_per_vertex"] = benchmark::Counter(static_cast<double>(s.iterations()) * t.num_vertices() * 1e-6,
                                                   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_MechGeometry(benchmark::State& s) {
  const int threads = static_cast<int>(s.range(1));
  Threads th(threads);
  const tv::Tissue& t = vesicle(static_cast<int>(s.range(0)));
  tv::Geometry g;
  for (auto _ : s) {
    tv::mech::compute_mechanics_geometry(t.topo, t.X, g, threads);
    benchmark::DoNotOptimize(g.cell_volume.data());
  }
  per_vertex(s, t);
}

void BM_MechGradient(benchmark::State& s) {
  const int threads = static_cast<int>(s.range(1));
  Threads th(threads);
  const tv::Tissue& t = vesicle(static_cast<int>(s.range(0)));
  tv::mech::Params p;
  p.threads = threads;
  auto model = tv::mech::make_model(p);
  tv::Geometry g;
  Eigen::Matrix3Xd G;
  for (auto _ : s) {
    benchmark::DoNotOptimize(model->energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G));
  }
  per_vertex(s, t);
}

// The friction solve alone: 0 = direct (cell Schur), 1 = vertex-level LDL^T, 2 = iterative (cold start).
void BM_MechFrictionSolve(benchmark::State& s) {
  const tv::Tissue& t = vesicle(static_cast<int>(s.range(0)));
  tv::mech::FrictionOperator op;
  op.build(t.topo, 0.25);
  std::unique_ptr<tv::mech::FrictionSolver> solver;
  if (s.range(1) == 0) solver = std::make_unique<tv::mech::DirectFrictionSolver>();
  if (s.range(1) == 1) solver = std::make_unique<tv::mech::VertexLdltFrictionSolver>();
  if (s.range(1) == 2) solver = std::make_unique<tv::mech::IterativeFrictionSolver>(1e-5, 1000000);
  solver->topology_changed(op);
  auto model = tv::mech::make_model(tv::mech::Params{});
  tv::Geometry g;
  Eigen::Matrix3Xd G, V;
  model->energy_and_gradient(t.topo, t.X, t.state.v_eq, g, G);
  const Eigen::Matrix3Xd F = -G;
  long iters = 0;
  for (auto _ : s) {
    V.setZero(3, t.num_vertices());
    iters += solver->solve(op, F, V);
  }
  s.SetLabel(solver->name());
  s.counters["solver_iterations"] = static_cast<double>(iters) / s.iterations();
  per_vertex(s, t);
}

// One full step: gradient + friction solve + Euler update (warm-started iterative solve).
void BM_MechStep(benchmark::State& s) {
  const int threads = static_cast<int>(s.range(1));
  Threads th(threads);
  tv::Tissue t = vesicle(static_cast<int>(s.range(0)));
  tv::mech::Params p;
  p.threads = threads;
  p.solver = s.range(2) == 0 ? "direct" : "iterative";
  tv::mech::Mechanics mech(p);
  mech.topology_changed(t);
  mech.advance(t, p.dt);  // warm-up: first evaluation
  long iters = 0;
  for (auto _ : s) iters += mech.advance(t, p.dt).solver_iterations;
  s.SetLabel(p.solver);
  s.counters["solver_iterations"] = static_cast<double>(iters) / s.iterations();
  per_vertex(s, t);
}

}  // namespace

BENCHMARK(BM_MechGeometry)->ArgsProduct({{200, 2000, 4000}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MechGradient)->ArgsProduct({{200, 2000, 4000}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MechFrictionSolve)->ArgsProduct({{200, 2000, 4000}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MechFrictionSolve)->ArgsProduct({{200, 2000, 4000}, {2}})->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_MechStep)->ArgsProduct({{200, 2000, 4000}, {1, 2}, {0}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MechStep)->ArgsProduct({{200, 2000, 4000}, {1}, {1}})->Unit(benchmark::kMillisecond)->Iterations(3);
