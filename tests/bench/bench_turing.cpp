// One chemistry step on the 2000- and 4000-cell vesicles, per integrator.
//   ./build/tv_bench --benchmark_filter=Chem
// "fixed" reuses the factorisation (pattern-only scenes); "moving" changes the geometry every
// step as a coupled run does, so IMEX with Cholesky pays a numeric refactorisation each step
// (imex/cg: matrix-free conjugate gradients, no factorisation).
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/turing/turing.h"
#ifdef TV_HAVE_TBB
#include <tbb/global_control.h>
#endif

namespace {

struct Fixture {
  tv::Tissue t;
  tv::Geometry g;
};

Fixture& vesicle(int n) {
  static std::map<int, std::unique_ptr<Fixture>> cache;
  auto& f = cache[n];
  if (!f) {
    f = std::make_unique<Fixture>();
    f->t = tv::Tissue::from_polys(tv::build_vesicle(n, 1));
    tv::compute_geometry(f->t.topo, f->t.X, f->g);
  }
  return *f;
}

const char* kNames[] = {"euler", "imex", "imex2", "imex"};  // index 3: imex with linear_solver = cg

void BM_ChemStep(benchmark::State& state) {
  Fixture& f = vesicle(static_cast<int>(state.range(0)));
  tv::chem::Params p;
  p.integrator = kNames[state.range(1)];
  p.linear_solver = state.range(1) == 3 ? "iterative" : "direct";
  p.gamma = 1;
  p.dt = 5e-4;
  const bool moving = state.range(2) != 0;
  tv::chem::Turing tur(p);
  tur.initialise(f.t, f.g, 1);
  tv::Geometry g = f.g;
  const int steps = p.integrator == "imex2" ? 2 : 1;  // imex2: one start step + one BDF2 step
  for (auto _ : state) {
    if (moving) g.cell_volume[0] *= 1.0 + 1e-12;  // a different geometry every step
    auto st = tur.advance(f.t, g, steps * p.dt);
    benchmark::DoNotOptimize(st);
  }
  state.counters["cells"] = f.t.num_cells();
  state.counters["steps_per_iter"] = steps;
  state.SetLabel(p.integrator.name() + (state.range(1) == 3 ? "/cg" : "") + (moving ? " moving" : " fixed"));
}
BENCHMARK(BM_ChemStep)
    ->ArgsProduct({{2000, 4000}, {0, 1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

// Threaded chemistry (issue 14): one euler or ros2 step (the default scene's: iterative
// BiCGSTAB), geometry moving, on 1 and 2 threads (run.threads; bit-identical results).
void BM_ChemThreads(benchmark::State& state) {
  Fixture& f = vesicle(static_cast<int>(state.range(0)));
  const int threads = static_cast<int>(state.range(2));
#ifdef TV_HAVE_TBB
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
#endif
  tv::chem::Params p;
  p.integrator = state.range(1) == 0 ? "euler" : "ros2";
  p.gamma = 1;
  p.dt = 5e-4;
  p.threads = threads;
  p.init = "constant";  // perturbed below: a random start makes euler's reactions stiff
  tv::chem::Turing tur(p);
  tv::Tissue t = f.t;  // the same start for every thread count
  tur.initialise(t, f.g, 1);
  for (Eigen::Index i = 0; i < t.state.m.size(); ++i) t.state.m.data()[i] *= 1.0 + 0.1 * std::sin(0.7 * i);
  tv::Geometry g = f.g;
  for (auto _ : state) {
    g.cell_volume[0] *= 1.0 + 1e-12;
    auto st = tur.advance(t, g, p.dt);
    benchmark::DoNotOptimize(st);
  }
  state.counters["cells"] = t.num_cells();
  state.SetLabel(p.integrator.name() + " threads " + std::to_string(threads));
}
BENCHMARK(BM_ChemThreads)->ArgsProduct({{4000}, {0, 1}, {1, 2}})->Unit(benchmark::kMicrosecond);

// ros2 at gamma = 100 (the Fig 8 growth runs' chemistry, issue 14): one coupling interval of
// 0.05 per iteration, the geometry moving between them, on the 2000- and 4000-cell vesicles, 1
// and 2 threads. The state is first advanced through the fast start (0.3, untimed), so the
// iterations see the stiff regime where block-Jacobi BiCGSTAB stalls and the frozen ILU
// preconditions (docs/turing.md "ros2 linear solves"). Counters: per iteration.
void BM_Ros2Gamma100(benchmark::State& state) {
  Fixture& f = vesicle(static_cast<int>(state.range(0)));
  const int threads = static_cast<int>(state.range(1));
#ifdef TV_HAVE_TBB
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
#endif
  tv::chem::Params p;
  p.integrator = "ros2";
  p.chi = 0.01;
  p.gamma = 100;
  p.dt = 0.05;
  p.step_tolerance = 1e-3;
  p.threads = threads;
  tv::chem::Turing tur(p);
  tv::Tissue t = f.t;
  tur.initialise(t, f.g, 1);
  tv::Geometry g = f.g;
  tur.advance(t, g, 0.3);
  long steps = 0, its = 0, facts = 0, calls = 0;
  for (auto _ : state) {
    g.cell_volume[0] *= 1.0 + 1e-12;
    const auto st = tur.advance(t, g, 0.05);
    steps += st.steps + st.rejected_steps;
    its += st.solver_iterations;
    facts += st.factorizations;
    ++calls;
  }
  state.counters["cells"] = t.num_cells();
  state.counters["attempts"] = benchmark::Counter(static_cast<double>(steps) / std::max(1L, calls));
  state.counters["iterations"] = benchmark::Counter(static_cast<double>(its) / std::max(1L, calls));
  state.counters["factorizations"] = benchmark::Counter(static_cast<double>(facts) / std::max(1L, calls));
  state.SetLabel("ros2 gamma 100, threads " + std::to_string(threads));
}
BENCHMARK(BM_Ros2Gamma100)->ArgsProduct({{2000, 4000}, {1, 2}})->Unit(benchmark::kMillisecond);

void BM_ChemStabilityLimit(benchmark::State& state) {
  Fixture& f = vesicle(static_cast<int>(state.range(0)));
  tv::chem::Params p;
  p.gamma = 100;
  tv::chem::Turing tur(p);
  tur.initialise(f.t, f.g, 1);
  for (auto _ : state) benchmark::DoNotOptimize(tur.explicit_stability_limit(f.t, f.g));
  state.counters["cells"] = f.t.num_cells();
}
BENCHMARK(BM_ChemStabilityLimit)->Arg(2000)->Arg(4000)->Unit(benchmark::kMillisecond);

}  // namespace
