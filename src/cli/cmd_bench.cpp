// turingvertex bench geometry|gradient|step MESH [--repeat N] [--threads T] [--json]
// Times one geometry pass, one energy+gradient evaluation, or one full mechanics step
// (gradient + friction solve, explicit Euler) on the user's tissue. v_eq = 1 for every cell
// (the builders' mean volume, and what a scene starting from a mesh uses), so the volume term
// is active. Prints the median of N timed repetitions after one untimed warm-up.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "geometry/geometry.h"
#include "src/cli.h"
#include "src/json.h"
#include "src/load.h"
#include "src/mechanics/mechanics.h"
#ifdef TV_HAVE_TBB
#include <tbb/global_control.h>
#endif

namespace {

int run_bench(const std::vector<std::string>& args) {
  CLI::App app{"Time one geometry pass, one energy+gradient evaluation, or one full mechanics step "
               "(gradient + friction solve) on a tissue file; prints the median over --repeat runs.",
               "turingvertex bench"};
  std::string what, path, solver = "direct";
  int repeat = 20, threads = 1;
  bool as_json = false;
  app.add_option("what", what, "geometry | gradient | step")->required()->check(CLI::IsMember({"geometry", "gradient", "step"}));
  app.add_option("MESH", path, "tissue file")->required();
  app.add_option("--repeat", repeat, "timed repetitions (median reported)")->check(CLI::Range(1, 1000000));
  app.add_option("--threads", threads, "threads for the geometry and gradient passes (TBB)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--solver", solver, "friction solver for `step`: direct | iterative")->check(CLI::IsMember({"direct", "iterative"}));
  app.add_flag("--json", as_json, "print one JSON object");
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

#ifdef TV_HAVE_TBB
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
#else
  if (threads > 1) std::cerr << "warning: built without TBB; --threads ignored\n";
#endif
  tv::Tissue t = tv::load_tissue_file(path);
  std::fill(t.state.v_eq.begin(), t.state.v_eq.end(), 1.0);

  tv::mech::Params p;
  p.threads = threads;
  p.solver = solver;
  tv::mech::Mechanics mech(p);
  using clock = std::chrono::steady_clock;
  const auto f0 = clock::now();
  mech.topology_changed(t);
  const double setup_s = std::chrono::duration<double>(clock::now() - f0).count();

  tv::Geometry g;
  Eigen::Matrix3Xd G;
  long iterations = 0;
  auto once = [&]() {
    if (what == "geometry") {
      tv::mech::compute_mechanics_geometry(t.topo, t.X, g, threads);
    } else if (what == "gradient") {
      mech.energy_and_gradient(t, G);
    } else {
      iterations += mech.advance(t, p.dt).solver_iterations;
    }
  };
  once();  // warm-up (first step also pays the first evaluation)
  iterations = 0;
  std::vector<double> sec;
  for (int r = 0; r < repeat; ++r) {
    const auto a = clock::now();
    once();
    sec.push_back(std::chrono::duration<double>(clock::now() - a).count());
  }
  std::sort(sec.begin(), sec.end());
  const double median = sec.size() % 2 ? sec[sec.size() / 2] : 0.5 * (sec[sec.size() / 2 - 1] + sec[sec.size() / 2]);
  const long nv = t.X.cols();
  if (as_json) {
    std::cout << "{\"what\":" << tv::json::str(what) << ",\"cells\":" << t.topo.num_cells << ",\"vertices\":" << nv
              << ",\"threads\":" << threads << ",\"repeat\":" << repeat << ",\"seconds_median\":" << tv::json::num(median)
              << ",\"seconds_min\":" << tv::json::num(sec.front()) << ",\"us_per_vertex\":" << tv::json::num(1e6 * median / nv)
              << ",\"solver\":" << tv::json::str(solver) << ",\"setup_seconds\":" << tv::json::num(setup_s)
              << ",\"solver_iterations_mean\":" << tv::json::num(what == "step" ? double(iterations) / repeat : 0.0) << "}\n";
  } else {
    std::printf("%s on %s: %d cells, %ld vertices, %d thread(s)%s\n", what.c_str(), path.c_str(), t.topo.num_cells, nv,
                threads, what == "step" ? (", solver " + solver).c_str() : "");
    std::printf("median %.6g s (min %.6g s) over %d runs = %.4g us per vertex\n", median, sec.front(), repeat,
                1e6 * median / nv);
    std::printf("setup (friction operator + factorisation): %.6g s\n", setup_s);
    if (what == "step") std::printf("friction solver iterations per step: %.1f\n", double(iterations) / repeat);
  }
  return 0;
}

const tv::cli::Registrar reg("bench", "times geometry, energy+gradient or one mechanics step on a tissue", run_bench);

}  // namespace
