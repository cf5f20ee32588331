// The direct friction solver's refactorisation after a division (src/mechanics/friction.h), side
// by side in one process: the kept fill-reducing ordering (cell ids given: symbolic pass +
// numeric factorisation) against a fresh AMD ordering every time (no ids, what main did), and
// an unchanged pattern (numeric only); with the kept ordering, the partial refactorisation (only
// the elimination-tree paths from the changed columns; the default) against a full one. One
// division per iteration, untimed; the friction operator build is untimed too.
#include <benchmark/benchmark.h>

#include <string>

#include "geometry/builders.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/mechanics/friction.h"

namespace {

void BM_FrictionRefactor(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int mode =
      static_cast<int>(state.range(1));  // 0 fresh ordering, 1 kept ordering, 2 unchanged pattern
  tv::Tissue t = tv::Tissue::from_polys(tv::build_vesicle(n, 1));
  tv::mech::FrictionOperator op;
  op.build(t.topo, 0.25);
  tv::mech::DirectFrictionSolver ds;
  ds.partial_refactorisation = state.range(2) != 0;
  if (mode) ds.set_cell_ids(t.state.id, t.state.parent);
  ds.topology_changed(op);
  tv::topo::OpStats ops;
  int next = 0;
  for (auto _ : state) {
    state.PauseTiming();
    if (mode != 2) {
      while (!tv::topo::divide_cell(t, (next += 37) % t.num_cells(), 0.0, {}, ops)) {
      }
      op.build(t.topo, 0.25);
    }
    if (mode) ds.set_cell_ids(t.state.id, t.state.parent);
    state.ResumeTiming();
    ds.topology_changed(op);
  }
  state.counters["factor_nnz"] = static_cast<double>(ds.factor_nonzeros());
  state.counters["orderings"] = static_cast<double>(ds.counts().orderings);
  if (ds.counts().rows_total > 0)
    state.counters["rows_recomputed"] =
        static_cast<double>(ds.counts().rows_recomputed) / static_cast<double>(ds.counts().rows_total);
  state.SetLabel(std::string(mode == 0   ? "fresh AMD ordering"
                             : mode == 1 ? "kept ordering"
                                         : "unchanged pattern") +
                 (mode != 0 && ds.partial_refactorisation ? ", partial" : ""));
}
BENCHMARK(BM_FrictionRefactor)
    ->ArgNames({"cells", "mode", "partial"})
    ->Args({8000, 0, 0})
    ->Args({8000, 1, 0})
    ->Args({8000, 1, 1})
    ->Args({8000, 2, 0})
    ->Args({8000, 2, 1})
    ->Args({2000, 1, 1})
    ->Args({32000, 1, 1})
    ->Iterations(40)
    ->Unit(benchmark::kMillisecond);

}  // namespace
