// Geometry-room timings on relaxed vesicles of 200, 2000 and 4000 cells:
//   Build    - CellNetwork::build (polygon lists -> CGAL combinatorial map)
//   Compile  - CellNetwork::compile (map -> flat form, one walk over the darts)
//   Geometry - one compute_geometry pass (face centres, areas, vectors, volumes, centroids)
// The tissue is built once per size (outside every timed loop).
// Run: ./build/tv_bench --benchmark_filter=Vesicle --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <map>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"

namespace {

struct Cached {
  tv::PolyTissue polys;
  tv::Tissue tissue;
};

const Cached& vesicle(int n) {
  static std::map<int, Cached> cache;
  auto it = cache.find(n);
  if (it == cache.end()) {
    Cached c;
    c.polys = tv::build_vesicle(n, 1);
    c.tissue = tv::Tissue::from_polys(c.polys, "vesicle");
    it = cache.emplace(n, std::move(c)).first;
  }
  return it->second;
}

void counters(benchmark::State& st, const tv::Tissue& t) {
  st.counters["cells"] = t.topo.num_cells;
  st.counters["faces"] = t.topo.num_faces;
  st.counters["vertices"] = t.topo.num_vertices;
}

void BM_VesicleBuild(benchmark::State& st) {
  const Cached& c = vesicle(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    tv::CellNetwork net = tv::CellNetwork::build(c.polys, "vesicle");
    benchmark::DoNotOptimize(net);
  }
  counters(st, c.tissue);
}

void BM_VesicleCompile(benchmark::State& st) {
  const Cached& c = vesicle(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    tv::Compiled topo = c.tissue.net.compile();
    benchmark::DoNotOptimize(topo.face_vtx.data());
  }
  counters(st, c.tissue);
}

void BM_VesicleGeometry(benchmark::State& st) {
  const Cached& c = vesicle(static_cast<int>(st.range(0)));
  tv::Geometry g;
  tv::compute_geometry(c.tissue.topo, c.tissue.X, g);  // allocate once
  for (auto _ : st) {
    tv::compute_geometry(c.tissue.topo, c.tissue.X, g);
    benchmark::DoNotOptimize(g.cell_volume.data());
    benchmark::ClobberMemory();
  }
  counters(st, c.tissue);
}

}  // namespace

BENCHMARK(BM_VesicleBuild)->Arg(200)->Arg(2000)->Arg(4000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VesicleCompile)->Arg(200)->Arg(2000)->Arg(4000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VesicleGeometry)->Arg(200)->Arg(2000)->Arg(4000)->Unit(benchmark::kMicrosecond);
