// One full coupled step of the scene loop (mechanics + geometry + chemistry + growth), with the
// paper's steps: dt_v = 0.005 (one explicit Euler mechanics step, direct friction solve) and
// dt_m = 5e-4 Euler chemistry (10 substeps), activator-dependent growth.
#include <benchmark/benchmark.h>

#include <random>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/growth/growth.h"
#include "src/mechanics/mechanics.h"
#include "src/turing/turing.h"

namespace {

void BM_CoupledStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  tv::Tissue t = tv::Tissue::from_polys(tv::build_vesicle(n, 1));
  tv::mech::Params mp;
  tv::mech::Mechanics mech(mp);
  tv::chem::Params cp;
  cp.integrator = state.range(1) ? "imex" : "euler";
  tv::chem::Turing chem(cp);
  chem.initialise(t, 1);
  tv::growth::Params gp;
  tv::growth::Growth growth(gp);
  mech.topology_changed(t);
  std::mt19937_64 rng(1);
  tv::Geometry g;
  for (auto _ : state) {
    mech.advance(t, 0.005);
    tv::compute_geometry(t.topo, t.X, g);
    chem.advance(t, g, 0.005);
    growth.advance(t, g, 0.005, rng);
    benchmark::DoNotOptimize(t.X.data());
  }
  state.counters["cells"] = n;
  state.SetLabel(cp.integrator);
}
BENCHMARK(BM_CoupledStep)->Args({2000, 0})->Args({4000, 0})->Args({4000, 1})->Unit(benchmark::kMillisecond);

}  // namespace
