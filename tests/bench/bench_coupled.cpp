// The coupled step of the scene loop (src/run/coupled_bench.h: mechanics + geometry + GM
// chemistry + growth + division + reconnection + the state check), with the paper's steps:
// run.dt = dt_v = 0.005 (one explicit Euler mechanics step, direct friction solve), Euler
// dt_m = 5e-4 chemistry (10 substeps) from the homogeneous means, activator growth vs growth
// arrested, from the same state. The same driver as `turingvertex bench coupled MESH`.
// Args: cells, growth (1 activator, 0 arrested), threads. Fixed iterations, so that both modes
// take the same steps; counters: process CPU ms per step (all threads) and divisions.
#include <benchmark/benchmark.h>

#include <map>
#include <utility>

#include "geometry/builders.h"
#include "geometry/tissue.h"
#include "src/mechanics/parallel.h"
#include "src/run/coupled_bench.h"

namespace {

const tv::Tissue& vesicle(int n) {
  static std::map<int, tv::Tissue> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, tv::Tissue::from_polys(tv::build_vesicle(n, 1))).first;
  return it->second;
}

void BM_CoupledStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool grow = state.range(1) != 0;
  const int threads = static_cast<int>(state.range(2));
  const tv::mech::ThreadLimit limit(threads);
  tv::run::CoupledBench b(vesicle(n),
                          tv::run::coupled_bench_scene(grow ? "activator" : "arrested", {}, threads));
  for (auto _ : state) {
    b.step();
    benchmark::DoNotOptimize(b.tissue().X.data());
  }
  state.counters["cells"] = n;
  state.counters["cpu_ms_per_step"] = 1e3 * b.total.cpu / static_cast<double>(b.steps);
  state.counters["divisions"] = static_cast<double>(b.ops.divisions);
  state.SetLabel(grow ? "activator growth" : "growth arrested");
}
BENCHMARK(BM_CoupledStep)
    ->ArgNames({"cells", "growth", "threads"})
    ->Args({2000, 1, 1})
    ->Args({2000, 0, 1})
    ->Args({8000, 1, 1})
    ->Args({8000, 0, 1})
    ->Args({8000, 1, 2})
    ->Args({8000, 0, 2})
    ->Iterations(100)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
