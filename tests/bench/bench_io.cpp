// Building and loading big tissues (issue: 100 000 cells; here 10 000 so a run stays short):
//   GenerateVesicle/Sheet/Aggregate - build_* + Tissue::from_polys, as `generate` does
//   ImportObj   - import_tissue + Tissue::from_polys of the OBJ export_obj writes (direct reader)
//   ImportGlb   - the same tissue as triangulated binary glTF through assimp (triangle merging)
// Run: ./build/tv_bench --benchmark_filter='Generate|Import' --benchmark_repetitions=3
// 100 000 cells (manual, docs/formats.md): /usr/bin/time -v build/turingvertex generate vesicle
//   --cells 100000 -o /tmp/v100k.obj; /usr/bin/time -v build/turingvertex check /tmp/v100k.obj
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <map>

#include "geometry/builders.h"
#include "geometry/io.h"
#include "geometry/tissue.h"

namespace {

void counters(benchmark::State& st, const tv::Tissue& t) {
  st.counters["cells"] = t.topo.num_cells;
  st.counters["s_per_Mcell"] =
      benchmark::Counter(static_cast<double>(t.topo.num_cells) * 1e-6,
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

template <class Build>
void generate(benchmark::State& st, Build build) {
  tv::Tissue t;
  for (auto _ : st) {
    t = tv::Tissue::from_polys(build(static_cast<int>(st.range(0))), "bench");
    benchmark::DoNotOptimize(t.topo.num_faces);
  }
  counters(st, t);
}

void BM_GenerateVesicle(benchmark::State& st) {
  generate(st, [](int n) { return tv::build_vesicle(n, 1); });
}
void BM_GenerateSheet(benchmark::State& st) {
  generate(st, [](int n) { return tv::build_sheet(n, 1); });
}
void BM_GenerateAggregate(benchmark::State& st) {
  generate(st, [](int n) { return tv::build_aggregate(n, 1); });
}

// A vesicle written once per (size, format) in the temp folder.
const std::string& written(int n, const std::string& ext) {
  static std::map<std::pair<int, std::string>, std::string> cache;
  auto key = std::make_pair(n, ext);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const tv::Tissue t = tv::Tissue::from_polys(tv::build_vesicle(n, 1), "bench");
  const std::string path =
      (std::filesystem::temp_directory_path() /
       ("tv_bench_io_" + std::to_string(::getpid()) + "_" + std::to_string(n) + "." + ext))
          .string();
  if (ext == "obj")
    tv::export_obj(path, t.topo, t.X, &t.state.id);
  else
    tv::export_assimp(path, "glb2", t.topo, t.X, true, &t.state.id);
  return cache.emplace(key, path).first->second;
}

void import(benchmark::State& st, const std::string& ext) {
  const std::string& path = written(static_cast<int>(st.range(0)), ext);
  tv::Tissue t;
  for (auto _ : st) {
    t = tv::Tissue::from_polys(tv::import_tissue(path), path);
    benchmark::DoNotOptimize(t.topo.num_faces);
  }
  counters(st, t);
  std::filesystem::remove(path);
}

void BM_ImportObj(benchmark::State& st) { import(st, "obj"); }
void BM_ImportGlb(benchmark::State& st) { import(st, "glb"); }

}  // namespace

BENCHMARK(BM_GenerateVesicle)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_GenerateSheet)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_GenerateAggregate)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ImportObj)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ImportGlb)->Arg(10000)->Unit(benchmark::kMillisecond)->Iterations(3);
