// turingvertex bench geometry|gradient|step MESH [--repeat N] [--threads T] [--json]
// Times one geometry pass, one energy+gradient evaluation, or one full mechanics step
// (gradient + friction solve, explicit Euler) on the user's tissue. v_eq = 1 for every cell
// (the builders' mean volume, and what a scene starting from a mesh uses), so the volume term
// is active. Prints the median of N timed repetitions after one untimed warm-up.
//
// turingvertex bench coupled MESH [--steps N] [--growth both|growth|arrested] [--set k=v] [--threads T]
// Times the scene loop's coupled step (mechanics + GM chemistry + growth + division +
// reconnection + the state check, with the paper's steps) for N steps with activator growth
// and then N steps with growth arrested, from the same state, in one process: CPU (all threads)
// and wall per step, and per phase.
//
// --host-check (geometry|gradient|step): also runs the pass with one thread alone and then as N
// independent single-thread copies side by side (N = --threads, at least 2), each on its own
// copy of the tissue, and prints how much throughput the host gives N copies against one: what
// the threads' speedup can be judged against on a shared virtual machine, whose second vCPU may
// be a busy hyperthread or share a core with another guest (docs/performance.md "Two cores").
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <latch>
#include <memory>
#include <thread>

#include "geometry/geometry.h"
#include "src/cli.h"
#include "src/json.h"
#include "src/load.h"
#include "src/mechanics/mechanics.h"
#include "src/mechanics/parallel.h"
#include "src/run/coupled_bench.h"
#include "src/run/setup.h"

namespace {

// ---- bench coupled: the scene loop's coupled step, with growth and with growth arrested ----
int run_coupled_bench(const std::string& path, long steps, int threads, const std::string& modes,
                      const std::vector<std::string>& sets, bool as_json) {
  const tv::Tissue start = tv::load_tissue_file(path);
  struct CoupledResult {
    std::string mode;
    std::unique_ptr<tv::run::CoupledBench> b;
    int cells0 = 0;
    long vertices0 = 0;
  };
  std::vector<CoupledResult> res;
  for (const std::string m : {"activator", "arrested"}) {
    if (modes != "both" && (modes == "growth") != (m == "activator")) continue;
    CoupledResult r{m, std::make_unique<tv::run::CoupledBench>(start, tv::run::coupled_bench_scene(m, sets, threads))};
    r.cells0 = r.b->tissue().num_cells();
    r.vertices0 = r.b->tissue().X.cols();
    for (long s = 0; s < steps; ++s) r.b->step();
    res.push_back(std::move(r));
  }
  using Phase = tv::run::Phase;
  auto ms = [&](const Phase& p) { return std::make_pair(1e3 * p.cpu / steps, 1e3 * p.wall / steps); };
  if (as_json) {
    std::cout << "{\"what\":\"coupled\",\"mesh\":" << tv::json::str(path) << ",\"threads\":" << threads
              << ",\"steps\":" << steps << ",\"modes\":[";
    for (std::size_t k = 0; k < res.size(); ++k) {
      const auto& r = *res[k].b;
      std::cout << (k ? "," : "") << "{\"growth\":" << tv::json::str(res[k].mode)
                << ",\"cells_start\":" << res[k].cells0 << ",\"cells_end\":" << r.tissue().num_cells()
                << ",\"vertices_start\":" << res[k].vertices0 << ",\"vertices_end\":" << r.tissue().X.cols()
                << ",\"divisions\":" << r.ops.divisions << ",\"ih\":" << r.ops.ih << ",\"hi\":" << r.ops.hi
                << ",\"topology_changes\":" << r.topology_changes << ",\"setup_cpu_s\":" << tv::json::num(r.setup_cpu);
      const std::pair<const char*, const Phase*> phases[] = {{"step", &r.total},
                                                              {"mechanics", &r.mechanics},
                                                              {"chemistry", &r.chemistry},
                                                              {"growth", &r.growth},
                                                              {"topology", &r.topology}};
      for (const auto& [name, p] : phases) {
        const auto [c, w] = ms(*p);
        std::cout << ",\"" << name << "_cpu_ms\":" << tv::json::num(c) << ",\"" << name
                  << "_wall_ms\":" << tv::json::num(w);
      }
      std::cout << ",\"step_cpu_us_per_cell\":"
                << tv::json::num(1e6 * r.total.cpu / steps / (0.5 * (res[k].cells0 + r.tissue().num_cells())))
                << "}";
    }
    std::cout << "]";
    if (res.size() == 2)
      std::cout << ",\"growth_over_arrested_cpu\":" << tv::json::num(res[0].b->total.cpu / res[1].b->total.cpu)
                << ",\"growth_over_arrested_wall\":" << tv::json::num(res[0].b->total.wall / res[1].b->total.wall);
    std::cout << "}\n";
    return 0;
  }
  std::printf("coupled step on %s: %ld steps per mode, %d thread(s)\n", path.c_str(), steps, threads);
  std::printf("%-10s %7s %7s %5s %5s %5s | %9s %9s | %9s %9s %9s %9s (CPU ms per step)\n", "growth", "cells0",
              "cells1", "div", "ih", "hi", "cpu ms", "wall ms", "mech", "chem", "growth", "topology");
  for (const auto& rr : res) {
    const auto& r = *rr.b;
    std::printf("%-10s %7d %7d %5ld %5ld %5ld | %9.3f %9.3f | %9.3f %9.3f %9.3f %9.3f\n", rr.mode.c_str(), rr.cells0,
                r.tissue().num_cells(), r.ops.divisions, r.ops.ih, r.ops.hi, ms(r.total).first, ms(r.total).second,
                ms(r.mechanics).first, ms(r.chemistry).first, ms(r.growth).first, ms(r.topology).first);
  }
  if (res.size() == 2)
    std::printf("growth / arrested: %.3f (CPU), %.3f (wall)\n", res[0].b->total.cpu / res[1].b->total.cpu,
                res[0].b->total.wall / res[1].b->total.wall);
  return 0;
}

// One timed pass (geometry, gradient or step): the median and the fastest of `repeat` runs.
struct PassTiming {
  double median = 0, fastest = 0, setup_s = 0;
  double cpu_median = 0;  // process CPU time (all threads) per run, median
  long iterations = 0;  // step: friction solver iterations over the timed runs
};

PassTiming time_pass(const std::string& what, tv::Tissue& t, const std::string& solver, int threads,
                     int repeat) {
  PassTiming out;
  tv::mech::Params p;
  p.threads = threads;
  p.solver = solver;
  tv::mech::Mechanics mech(p);
  using clock = std::chrono::steady_clock;
  const auto f0 = clock::now();
  mech.topology_changed(t);
  out.setup_s = std::chrono::duration<double>(clock::now() - f0).count();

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
  std::vector<double> sec, cpu;
  for (int r = 0; r < repeat; ++r) {
    const auto a = clock::now();
    const double c0 = tv::run::process_cpu_seconds();
    once();
    cpu.push_back(tv::run::process_cpu_seconds() - c0);
    sec.push_back(std::chrono::duration<double>(clock::now() - a).count());
  }
  auto median_of = [](std::vector<double>& x) {
    std::sort(x.begin(), x.end());
    return x.size() % 2 ? x[x.size() / 2] : 0.5 * (x[x.size() / 2 - 1] + x[x.size() / 2]);
  };
  out.median = median_of(sec);
  out.cpu_median = median_of(cpu);
  out.fastest = sec.front();
  out.iterations = iterations;
  return out;
}

// The host check: the pass with one thread alone, then `copies` single-thread copies at once.
struct HostCheck {
  double round_trip_ns = 0;        // a cache line bounced between two threads, per round trip
  double alone = 0;                // median wall seconds of one copy alone
  std::vector<double> side_by_side;  // each copy's median with all of them running
  double capacity() const {        // copies' throughput over one copy's alone
    double c = 0;
    for (double x : side_by_side) c += alone / x;
    return c;
  }
};

HostCheck host_check(const std::string& what, const tv::Tissue& t0, const std::string& solver, int copies,
                     int repeat) {
  HostCheck h;
  {  // two threads hand one cache line back and forth: what sharing data between them costs.
     // At most 200 000 round trips or ~50 ms; a waiter spins, and yields after a while, so that
     // two threads on one busy core (ctest -j) still finish.
    std::atomic<int> flag{0};
    std::atomic<bool> stop{false};
    auto wait_for = [&](int want) {
      for (long spins = 0; flag.load(std::memory_order_acquire) != want;)
        if (++spins > 20000) std::this_thread::yield();
    };
    std::latch go(2);
    std::thread other([&] {
      go.arrive_and_wait();
      while (true) {
        wait_for(1);
        if (stop.load(std::memory_order_relaxed)) break;
        flag.store(0, std::memory_order_release);
      }
    });
    go.arrive_and_wait();
    const auto a = std::chrono::steady_clock::now();
    long trips = 0;
    for (; trips < 200000; ++trips) {
      flag.store(1, std::memory_order_release);
      wait_for(0);
      if ((trips & 1023) == 1023 && std::chrono::steady_clock::now() - a > std::chrono::milliseconds(50)) {
        ++trips;
        break;
      }
    }
    h.round_trip_ns = 1e9 * std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count() / trips;
    stop.store(true, std::memory_order_relaxed);
    flag.store(1, std::memory_order_release);
    other.join();
  }
  {
    tv::Tissue t = t0;
    h.alone = time_pass(what, t, solver, 1, repeat).median;
  }
  std::vector<tv::Tissue> ts(static_cast<std::size_t>(copies), t0);
  h.side_by_side.assign(copies, 0.0);
  std::latch ready(copies);
  std::vector<std::thread> th;
  for (int k = 0; k < copies; ++k)
    th.emplace_back([&, k] {
      ready.arrive_and_wait();
      h.side_by_side[k] = time_pass(what, ts[k], solver, 1, repeat).median;
    });
  for (auto& x : th) x.join();
  return h;
}

void print_host_check(const HostCheck& h, double threaded, int threads, bool as_json) {
  const double speedup = h.alone / threaded;
  if (as_json) {
    std::cout << "{\"what\":\"host-check\",\"copies\":" << h.side_by_side.size()
              << ",\"round_trip_ns\":" << tv::json::num(h.round_trip_ns)
              << ",\"alone_seconds\":" << tv::json::num(h.alone) << ",\"side_by_side_seconds\":[";
    for (std::size_t k = 0; k < h.side_by_side.size(); ++k)
      std::cout << (k ? "," : "") << tv::json::num(h.side_by_side[k]);
    std::cout << "],\"capacity\":" << tv::json::num(h.capacity()) << ",\"threads\":" << threads
              << ",\"speedup\":" << tv::json::num(speedup) << "}\n";
    return;
  }
  std::printf("host check: one thread alone %.4g ms; %zu single-thread copies side by side:", 1e3 * h.alone,
              h.side_by_side.size());
  for (double x : h.side_by_side) std::printf(" %.4g", 1e3 * x);
  std::printf(" ms\n  the host gives %zu copies %.2fx the throughput of one (%zu if every vCPU were a free core);\n",
              h.side_by_side.size(), h.capacity(), h.side_by_side.size());
  std::printf("  %d threads in one pass: %.2fx one thread alone (%.0f %% of what the host gave the copies)\n", threads,
              speedup, 100 * speedup / h.capacity());
  std::printf("  a cache line handed between two threads and back: %.0f ns per round trip (what the threads pay for "
              "data they share)\n",
              h.round_trip_ns);
}

void print_pass(const std::string& what, const std::string& path, const std::string& solver,
                const tv::Tissue& t, int threads, int repeat, const PassTiming& r, bool as_json) {
  const double median = r.median, setup_s = r.setup_s;
  const long iterations = r.iterations;
  const long nv = t.X.cols();
  if (as_json) {
    std::cout << "{\"what\":" << tv::json::str(what) << ",\"cells\":" << t.topo.num_cells
              << ",\"vertices\":" << nv << ",\"threads\":" << threads << ",\"repeat\":" << repeat
              << ",\"seconds_median\":" << tv::json::num(median)
              << ",\"seconds_min\":" << tv::json::num(r.fastest)
              << ",\"us_per_vertex\":" << tv::json::num(1e6 * median / nv)
              << ",\"cpu_seconds_median\":" << tv::json::num(r.cpu_median)
              << ",\"cpu_us_per_vertex\":" << tv::json::num(1e6 * r.cpu_median / nv)
              << ",\"solver\":" << tv::json::str(solver) << ",\"setup_seconds\":" << tv::json::num(setup_s)
              << ",\"solver_iterations_mean\":"
              << tv::json::num(what == "step" ? double(iterations) / repeat : 0.0) << "}\n";
  } else {
    std::printf("%s on %s: %d cells, %ld vertices, %d thread(s)%s\n", what.c_str(), path.c_str(), t.topo.num_cells, nv,
                threads, what == "step" ? (", solver " + solver).c_str() : "");
    std::printf("median %.6g s (min %.6g s) over %d runs = %.4g us per vertex\n", median, r.fastest, repeat,
                1e6 * median / nv);
    std::printf("CPU (all threads) median %.6g s = %.4g us per vertex\n", r.cpu_median, 1e6 * r.cpu_median / nv);
    std::printf("setup (friction operator + factorisation): %.6g s\n", setup_s);
    if (what == "step") std::printf("friction solver iterations per step: %.1f\n", double(iterations) / repeat);
  }
}

int run_bench(const std::vector<std::string>& args) {
  CLI::App app{
      "Time one geometry pass, one energy+gradient evaluation or one full mechanics step (median over "
      "--repeat runs), or the coupled step with growth and with growth arrested (`coupled`), on a tissue "
      "file.",
      "turingvertex bench"};
  std::string what, path, solver = "direct", growth_modes = "both";
  int repeat = 20, threads = 1;
  long steps = 200;
  std::vector<std::string> sets;
  bool as_json = false, check_host = false;
  app.add_option("what", what, "geometry | gradient | step | coupled")
      ->required()
      ->check(CLI::IsMember({"geometry", "gradient", "step", "coupled"}));
  app.add_option("MESH", path, "tissue file")->required();
  app.add_option("--repeat", repeat, "timed repetitions (median reported)")->check(CLI::Range(1, 1000000));
  app.add_option("--threads", threads,
                 "threads (TBB) for the geometry, gradient, chemistry and friction passes, 0 = all cores")
      ->check(CLI::Range(0, 1024));
  app.add_option("--steps", steps, "`coupled`: coupling steps per growth mode (run.dt each)")
      ->check(CLI::Range(1L, 100000000L));
  app.add_option("--growth", growth_modes, "`coupled`: both | growth (activator) | arrested")
      ->check(CLI::IsMember({"both", "growth", "arrested"}));
  app.add_option("--set", sets, "`coupled`: override a scene key, section.key=value (repeatable)");
  app.add_option("--solver", solver, "friction solver for `step`: direct | iterative")
      ->check(CLI::IsMember({"direct", "iterative"}));
  app.add_flag("--json", as_json, "print one JSON object");
  app.add_flag("--host-check", check_host,
               "geometry|gradient|step: also time one thread alone and --threads (at least 2) independent "
               "single-thread copies side by side, and print the throughput the host gives them");
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

#ifndef TV_HAVE_TBB
  if (threads > 1) std::cerr << "warning: built without TBB; --threads ignored\n";
#endif
  threads = tv::mech::resolve_threads(threads);
  const tv::mech::ThreadLimit limit(threads);
  if (what == "coupled") return run_coupled_bench(path, steps, threads, growth_modes, sets, as_json);
  tv::Tissue t = tv::load_tissue_file(path);
  std::fill(t.state.v_eq.begin(), t.state.v_eq.end(), 1.0);

  const tv::Tissue start = check_host ? t : tv::Tissue();
  const PassTiming r = time_pass(what, t, solver, threads, repeat);
  print_pass(what, path, solver, t, threads, repeat, r, as_json);
  if (check_host) print_host_check(host_check(what, start, solver, std::max(2, threads), repeat), r.median, threads, as_json);
  return 0;
}

const tv::cli::Registrar reg("bench",
                             "times geometry, energy+gradient, one mechanics step or the coupled step on a tissue",
                             run_bench);

}  // namespace
