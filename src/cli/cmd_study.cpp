// turingvertex study mechanics [options]: error against run time of the mechanics integrators
// and friction solvers (issue 3). Relaxes a perturbed vesicle (v_eq = 1) from t = 0 to t_end
// with each method at several step sizes / tolerances and compares the final positions with a
// reference run (rk, direct solver, the tightest tolerance, --ref-tol). Writes CSV
//   method,dt_or_tol,error,wall_s,steps,cpu_s
// (error = max vertex distance to the reference at t_end; a run stopped by the blow-up
// detection is written with error "nan" and its message on stderr). Plot with
// figures/numerics/mechanics_study.py.
#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/io.h"
#include "src/cli.h"
#include "src/load.h"
#include "src/mechanics/mechanics.h"
#include "src/random/random.h"

namespace {

struct Run {
  std::string method;
  double dt_or_tol;
};

struct StudyOptions {
  int cells = 200;
  std::uint64_t seed = 1;
  std::string mesh, out = "mechanics_study.csv";
  double perturb = 0.05, t_end = 5, kv = 10, ref_tol = 1e-11;
  bool quick = false, quiet = false;
  std::vector<double> euler_dt{0.02, 0.01, 0.005, 0.0025, 0.00125}, iter_dt{0.02, 0.01, 0.005},
      rk_tol{1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9}, imp_dt{0.2, 0.1, 0.05, 0.02, 0.01, 0.005};
};

void add_study_options(CLI::App& app, StudyOptions& o) {
  app.add_option("--cells", o.cells, "vesicle cells (ignored with --mesh)")->check(CLI::Range(4, 1000000));
  app.add_option("--seed", o.seed, "vesicle and perturbation seed");
  app.add_option("--mesh", o.mesh, "use this tissue file instead of a vesicle");
  app.add_option("--perturb", o.perturb, "vertex perturbation amplitude (uniform in [-a, a] per coordinate)")
      ->check(tv::cli::finite_in(0, 1));
  app.add_option("--t-end", o.t_end, "model time of the comparison")->check(tv::cli::finite_in(0, 1e6, true));
  app.add_option("--kv", o.kv, "volume elasticity k_v")->check(tv::cli::finite_in(0, 1e12));
  app.add_option("--ref-tol", o.ref_tol, "rk tolerance of the reference run")
      ->check(tv::cli::finite_in(0, 1, true));
  app.add_option("-o,--out", o.out, "CSV file");
  app.add_option("--euler-dt", o.euler_dt, "explicit Euler steps (direct solver)")
      ->delimiter(',')
      ->check(tv::cli::finite_in(0, 1e3, true));
  app.add_option("--iterative-dt", o.iter_dt, "explicit Euler steps with the iterative solver (E_th = 1e-5)")
      ->delimiter(',')
      ->check(tv::cli::finite_in(0, 1e3, true));
  app.add_option("--rk-tol", o.rk_tol, "rk tolerances (direct solver)")
      ->delimiter(',')
      ->check(tv::cli::finite_in(0, 1, true));
  app.add_option("--implicit-dt", o.imp_dt, "linearly implicit Euler steps (direct solver)")
      ->delimiter(',')
      ->check(tv::cli::finite_in(0, 1e3, true));
  app.add_flag("--quick", o.quick, "fewer runs (a smoke test)");
  app.add_flag("--quiet", o.quiet, "no progress on stderr");
}

// The runs: "integrator-solver" with its step (rk: its tolerance).
std::vector<Run> study_runs(StudyOptions& o) {
  std::vector<Run> runs;
  if (o.quick) {
    o.euler_dt = {0.01, 0.005};
    o.iter_dt = {0.01};
    o.rk_tol = {1e-4, 1e-6};
    o.imp_dt = {0.05};
  }
  for (double x : o.euler_dt) runs.push_back({"euler-direct", x});
  for (double x : o.iter_dt) runs.push_back({"euler-iterative", x});
  for (double x : o.rk_tol) runs.push_back({"rk-direct", x});
  for (double x : o.imp_dt) runs.push_back({"implicit-direct", x});
  return runs;
}

// One run of `method` from t0 over t_end: the final positions, steps and error message (a
// stopped run). Returns the wall time; cpu_s gets the process CPU time (robust when the machine
// is shared).
double simulate(const StudyOptions& o, const tv::Tissue& t0, const std::string& method, double x,
                tv::Positions& X, long& steps, std::string& err, double& cpu_s) {
  tv::mech::Params p;
  p.kv = o.kv;
  const auto dash = method.find('-');
  p.integrator = method.substr(0, dash);
  p.solver = method.substr(dash + 1);
  if (p.integrator == "rk") {
    p.rk_tolerance = x;
    p.dt = 1e-3;
  } else {
    p.dt = x;
  }
  tv::Tissue t = t0;
  tv::mech::Mechanics mech(p);
  const auto a = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  steps = 0;
  try {
    steps = mech.advance(t, o.t_end).steps;
  } catch (const tv::SimulationError& e) {
    err = e.what();
  }
  X = t.X;
  cpu_s = double(std::clock() - c0) / CLOCKS_PER_SEC;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

int run_mechanics_study(const std::vector<std::string>& args) {
  CLI::App app{"Error against run time of the mechanics integrators and solvers on a perturbed vesicle.",
               "turingvertex study mechanics"};
  StudyOptions o;
  add_study_options(app, o);
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;

  tv::Tissue t0 = o.mesh.empty() ? tv::Tissue::from_polys(tv::build_vesicle(o.cells, o.seed))
                                 : tv::load_tissue_file(o.mesh);
  std::fill(t0.state.v_eq.begin(), t0.state.v_eq.end(), 1.0);
  std::mt19937_64 rng = tv::rnd::stream(o.seed, "study.mechanics.perturb");  // docs/random.md
  for (int i = 0; i < t0.X.size(); ++i) t0.X.data()[i] += tv::rnd::uniform(rng, -o.perturb, o.perturb);

  double cpu_s = 0;
  tv::Positions Xref;
  long ref_steps = 0;
  std::string ref_err;
  const double ref_wall = simulate(o, t0, "rk-direct", o.ref_tol, Xref, ref_steps, ref_err, cpu_s);
  if (!ref_err.empty()) throw tv::SimulationError("study mechanics: the reference run failed: " + ref_err);
  if (!o.quiet)
    std::fprintf(stderr, "reference rk-direct tol %g: %ld steps, %.3g s (%d cells, %ld vertices, k_v = %g)\n",
                 o.ref_tol, ref_steps, ref_wall, t0.num_cells(), static_cast<long>(t0.X.cols()), o.kv);

  std::ostringstream csv;
  csv << "method,dt_or_tol,error,wall_s,steps,cpu_s\n";
  for (const Run& r : study_runs(o)) {
    tv::Positions X;
    long steps = 0;
    std::string err;
    const double wall = simulate(o, t0, r.method, r.dt_or_tol, X, steps, err, cpu_s);
    const double e = err.empty() ? (X - Xref).colwise().norm().maxCoeff() : NAN;
    char line[256];
    std::snprintf(line, sizeof line, "%s,%.6g,%.6e,%.6g,%ld,%.6g\n", r.method.c_str(), r.dt_or_tol, e, wall, steps,
                  cpu_s);
    csv << line;
    if (!o.quiet) {
      std::fprintf(stderr, "%s", line);
      if (!err.empty()) std::fprintf(stderr, "  stopped: %s\n", err.c_str());
    }
  }
  tv::write_file_atomic(o.out, csv.str());
  if (!o.quiet) std::fprintf(stderr, "wrote %s\n", o.out.c_str());
  return 0;
}

int run_study(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::cout << "usage: turingvertex study mechanics [options]   (study mechanics --help for its options)\n"
                 "studies:\n  mechanics  error against run time of the mechanics integrators and friction solvers\n";
    return args.empty() ? 2 : 0;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (args[0] == "mechanics") return run_mechanics_study(rest);
  std::cerr << "error: study: unknown study '" << args[0] << "' (known: mechanics)\n";
  return 2;
}

const tv::cli::Registrar reg("study", "numerical studies (error against run time): mechanics", run_study);

}  // namespace
