// Frame cost of the renderer on the 4000-cell vesicle at 1600x1200: mesh extraction and
// drawing separately, external and internal views, and the PNG write.
//   ./build/tv_bench --benchmark_filter=Render
#include <benchmark/benchmark.h>

#include <filesystem>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "render/renderer.h"
#include "src/render_extract.h"

namespace {

struct Scene {
  tv::Tissue t;
  tv::Geometry g;
  std::vector<double> values;
  Scene() : t(tv::Tissue::from_polys(tv::build_vesicle(4000, 1))) {
    tv::compute_geometry(t.topo, t.X, g);
    values.resize(t.num_cells());
    for (int j = 0; j < t.num_cells(); ++j) values[j] = 0.5 + 0.5 * std::sin(3.0 * g.cell_centroid(0, j));
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

tv::render::FrameOptions options(bool internal) {
  tv::render::FrameOptions o;
  o.width = 1600, o.height = 1200;
  o.view = internal ? tv::render::View::Internal : tv::render::View::External;
  o.scale.lo = 0, o.scale.hi = 1;
  o.colorbar_label = "activator A";
  o.time = 1.0;
  return o;
}

void BM_RenderExtract(benchmark::State& st) {
  const Scene& s = scene();
  const auto o = options(st.range(0) == 1);
  for (auto _ : st) benchmark::DoNotOptimize(tv::extract_render_mesh(s.t.topo, s.t.X, s.g, s.values, o));
  st.SetLabel(st.range(0) == 1 ? "internal" : "external");
}
BENCHMARK(BM_RenderExtract)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_RenderDraw(benchmark::State& st) {
  const Scene& s = scene();
  auto o = options(st.range(0) == 1);
  o.supersample = static_cast<int>(st.range(1));
  o.msaa_samples = static_cast<int>(st.range(2));
  const auto mesh = tv::extract_render_mesh(s.t.topo, s.t.X, s.g, s.values, o);
  tv::render::thread_renderer().render(mesh, o);  // context and shaders made outside the timing
  for (auto _ : st) benchmark::DoNotOptimize(tv::render::thread_renderer().render(mesh, o));
  st.SetLabel(std::string(st.range(0) == 1 ? "internal" : "external") + " ss=" + std::to_string(o.supersample) +
              " msaa=" + std::to_string(o.msaa_samples) + " " +
              std::to_string(mesh.num_triangles()) + " triangles");
}
BENCHMARK(BM_RenderDraw)->Args({0, 1, 4})->Args({1, 1, 4})->Args({0, 1, 1})->Args({0, 2, 1})->Args({0, 2, 4})->Unit(benchmark::kMillisecond);

void BM_RenderPng(benchmark::State& st) {
  const Scene& s = scene();
  const auto o = options(false);
  const auto img = tv::render::thread_renderer().render(tv::extract_render_mesh(s.t.topo, s.t.X, s.g, s.values, o), o);
  const std::string path = (std::filesystem::temp_directory_path() / "tv_bench_render.png").string();
  for (auto _ : st) tv::render::write_png(path, img);
  std::filesystem::remove(path);
}
BENCHMARK(BM_RenderPng)->Unit(benchmark::kMillisecond);

// The whole frame as the run loop pays it: extract + draw + PNG.
void BM_RenderFrame(benchmark::State& st) {
  const Scene& s = scene();
  const auto o = options(st.range(0) == 1);
  const std::string path = (std::filesystem::temp_directory_path() / "tv_bench_frame.png").string();
  tv::render_tissue_png(s.t, s.g, s.values, o, path);
  for (auto _ : st) tv::render_tissue_png(s.t, s.g, s.values, o, path);
  std::filesystem::remove(path);
  st.SetLabel(st.range(0) == 1 ? "internal" : "external");
}
BENCHMARK(BM_RenderFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
