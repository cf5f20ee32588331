// Cost of the topology operations on the 4000-cell vesicle, each including the recompile of
// the flat form: one reconnection pass with no operation due, one with 1 % of the edges short,
// one division; and the pieces they are made of (recompile, full check, a geometry pass).
// Run: ./build/tv_bench --benchmark_filter=Topo
#include <benchmark/benchmark.h>

#include <random>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/topology.h"
#include "geometry/validity.h"

namespace {
using namespace tv;

const Tissue& vesicle4000() {
  static const Tissue t = Tissue::from_polys(build_vesicle(4000, 1));
  return t;
}
const Tissue& aggregate200() {
  static const Tissue t = Tissue::from_polys(build_aggregate(200, 11));
  return t;
}

// 1 % of the edges, chosen at random, shrunk to 0.02 about their midpoints (dl_th = 0.05).
Tissue with_short_edges(const Tissue& base, int* shortened) {
  Tissue t = base;
  std::mt19937_64 rng(7);
  const int ne = t.topo.num_edges();
  std::vector<char> moved(t.X.cols(), 0);
  int n = 0;
  for (int k = 0; k < ne / 100; ++k) {
    const int e = static_cast<int>(rng() % ne);
    const int a = t.topo.edge_a[e], b = t.topo.edge_b[e];
    if (moved[a] || moved[b]) continue;  // keep the shrunk edges apart
    moved[a] = moved[b] = 1;
    const Vec3 m = 0.5 * (t.X.col(a) + t.X.col(b));
    const Vec3 d = (t.X.col(b) - t.X.col(a)).normalized();
    t.X.col(a) = m - 0.01 * d;
    t.X.col(b) = m + 0.01 * d;
    ++n;
  }
  *shortened = n;
  return t;
}

void BM_TopoRecompileVesicle4000(benchmark::State& st) {
  Tissue t = vesicle4000();
  for (auto _ : st) {
    t.recompile();
    benchmark::DoNotOptimize(t.topo.face_vtx.data());
  }
  st.counters["cells"] = t.topo.num_cells;
  st.counters["faces"] = t.topo.num_faces;
}
BENCHMARK(BM_TopoRecompileVesicle4000)->Unit(benchmark::kMillisecond);

void BM_TopoGeometryPassVesicle4000(benchmark::State& st) {  // the floor of one mechanics step
  const Tissue& t = vesicle4000();
  Geometry g;
  for (auto _ : st) {
    compute_geometry(t.topo, t.X, g);
    benchmark::DoNotOptimize(g.cell_volume.data());
  }
}
BENCHMARK(BM_TopoGeometryPassVesicle4000)->Unit(benchmark::kMillisecond);

void BM_TopoReconnectPassNoOpVesicle4000(benchmark::State& st) {
  Tissue t = vesicle4000();
  topo::ReconnectionParams p;
  long ops = 0;
  for (auto _ : st) {
    const topo::OpStats s = topo::reconnect_pass(t, p);
    ops += s.ih + s.hi;
  }
  st.counters["ops"] = static_cast<double>(ops);
}
BENCHMARK(BM_TopoReconnectPassNoOpVesicle4000)->Unit(benchmark::kMillisecond);

void BM_TopoReconnectPass1pctVesicle4000(benchmark::State& st) {
  int shortened = 0;
  const Tissue base = with_short_edges(vesicle4000(), &shortened);
  topo::ReconnectionParams p;
  topo::OpStats total;
  for (auto _ : st) {
    st.PauseTiming();
    Tissue t = base;
    st.ResumeTiming();
    total += topo::reconnect_pass(t, p);
  }
  const double it = static_cast<double>(st.iterations());
  st.counters["short_edges"] = shortened;
  st.counters["ih"] = total.ih / it;
  st.counters["hi"] = total.hi / it;
  st.counters["rejected"] = total.rejected_total() / it;
  st.counters["deferred"] = total.deferred / it;
}
BENCHMARK(BM_TopoReconnectPass1pctVesicle4000)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_TopoDivisionVesicle4000(benchmark::State& st) {
  const Tissue& base = vesicle4000();
  topo::DivisionParams p;
  topo::OpStats s;
  int cell = 0;
  for (auto _ : st) {
    st.PauseTiming();
    Tissue t = base;
    st.ResumeTiming();
    topo::divide_cell(t, cell++ % base.topo.num_cells, 0.0, p, s);
  }
  st.counters["divisions"] = static_cast<double>(s.divisions);
  st.counters["refused"] = static_cast<double>(s.rejected_total());
}
BENCHMARK(BM_TopoDivisionVesicle4000)->Unit(benchmark::kMillisecond)->Iterations(10);

void BM_TopoCheckTissueAggregate200(benchmark::State& st) {
  const Tissue& t = aggregate200();
  for (auto _ : st) benchmark::DoNotOptimize(check_tissue(t).valid);
}
BENCHMARK(BM_TopoCheckTissueAggregate200)->Unit(benchmark::kMillisecond);

void BM_TopoRecompileAggregate200(benchmark::State& st) {
  Tissue t = aggregate200();
  for (auto _ : st) t.recompile();
}
BENCHMARK(BM_TopoRecompileAggregate200)->Unit(benchmark::kMillisecond);

}  // namespace
