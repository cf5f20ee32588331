// turingvertex study-chemistry: error against wall time of the chemistry integrators on a fixed
// vesicle, the largest stable explicit Euler step against the linear-stability estimate, and the
// extreme cases of issue 5. Writes CSV files into --out (default figures/numerics); the plot is
// figures/numerics/plot_chemistry.py. See figures/numerics/README_chemistry.md.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "src/cli.h"
#include "src/growth/growth.h"
#include "src/mechanics/mechanics.h"
#include "src/random/random.h"
#include "src/turing/turing.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Outcome {
  bool ok = true;
  std::string message;
  Eigen::MatrixXd m;
  double wall = 0;
  long steps = 0;
};

Outcome integrate(tv::Tissue& t, const tv::Geometry& g, const tv::chem::Params& p, const Eigen::MatrixXd& m0,
                  double duration) {
  Outcome o;
  tv::chem::Params q = p;
  q.linear_solver = tv::chem::LinearSolver::Direct;  // exact solves: the study measures the time integrators
  q.guards = false;   // the study probes where the integrators really fail (docs/turing.md "Guards")
  q.error_every = 0;  // and times them without the error samples
  tv::chem::Turing tur(q);
  t.state.species = tur.law().species();
  t.state.m = m0;
  const auto start = Clock::now();
  try {
    o.steps = tur.advance(t, g, duration).steps;
  } catch (const tv::SimulationError& e) {
    o.ok = false;
    o.message = e.what();
  }
  o.wall = std::chrono::duration<double>(Clock::now() - start).count();
  o.m = t.state.m;
  return o;
}

Eigen::MatrixXd concentrations(const Eigen::MatrixXd& m, const tv::Geometry& g) {
  Eigen::MatrixXd r = m;
  for (Eigen::Index j = 0; j < m.cols(); ++j) r.col(j) /= g.cell_volume[j];
  return r;
}

// max over cells and species |rho - rho_ref| / max |rho_ref|
double rel_error(const Eigen::MatrixXd& m, const Eigen::MatrixXd& ref, const tv::Geometry& g) {
  const Eigen::MatrixXd a = concentrations(m, g), b = concentrations(ref, g);
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

std::string csv_escape(std::string s) {
  for (auto& c : s)
    if (c == '"' || c == '\n') c = '\'';
  return "\"" + s + "\"";
}

// ---- A: error vs wall time --------------------------------------------------------------
void study_error(tv::Tissue& t, const tv::Geometry& g, std::uint64_t seed, bool quick,
                 const std::string& out) {
  // model time integrated by every run: 1, or 10 reaction times 10/gamma when shorter (at
  // gamma = 100 a longer run from the random start is dominated by pattern selection, where
  // tiny differences pick different patterns and no integrator converges to a reference)
  auto horizon = [](double gamma) { return std::min(1.0, 10.0 / gamma); };
  // Steps: the paper's 5e-4 sits inside each list. At gamma = 100 the explicit reactions of the
  // random start (rho_I near 0: gamma m_A^2/m_I) need far smaller steps, so that list and the
  // reference step go ten to twenty times lower.
  auto steps_for = [&](double gamma) {
    std::vector<double> d = {2e-2, 1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5};
    if (gamma > 10) d = {2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5, 6.25e-6};
    if (quick) d = {d[1], d[3], d[5], d[7]};
    return d;
  };
  auto ref_step = [&](double gamma) { return (quick ? 4.0 : 1.0) * (gamma > 10 ? 2.5e-7 : 5e-6); };
  std::ostringstream csv;
  csv << "gamma,chi,T,integrator,dt,steps,error,wall_s,status\n";
  for (double gamma : {0.01, 1.0, 100.0})
    for (double chi : {0.01, 0.1}) {
      tv::chem::Params p;
      p.gamma = gamma;
      p.chi = chi;
      p.linear_solver = tv::chem::LinearSolver::Direct;
      tv::chem::Turing init(p);
      init.initialise(t, g, seed);
      const Eigen::MatrixXd m0 = t.state.m;
      p.integrator = "imex2";
      const double dt_ref = ref_step(gamma);
      p.dt = dt_ref;
      const double T = horizon(gamma);
      const Outcome ref = integrate(t, g, p, m0, T);
      if (!ref.ok) throw tv::SimulationError("study-chemistry: the reference run failed: " + ref.message);
      p.dt = 2 * dt_ref;
      const Outcome ref2 = integrate(t, g, p, m0, T);
      const Eigen::MatrixXd rr = concentrations(ref.m, g);
      std::fprintf(
          stderr,
          "gamma %-5g chi %-5g T %g: reference imex2 dt %.1e (%.1f s), final rho_A %.3g..%.3g; imex2 at 2 dt "
          "differs by %.2e\n",
          gamma, chi, T, dt_ref, ref.wall, rr.row(0).minCoeff(), rr.row(0).maxCoeff(),
          rel_error(ref2.m, ref.m, g));
      for (const char* integ : {"euler", "imex", "imex2"})
        for (double dt : steps_for(gamma)) {
          p.integrator = integ;
          p.dt = dt;
          const Outcome o = integrate(t, g, p, m0, T);
          csv << gamma << ',' << chi << ',' << T << ',' << integ << ',' << dt << ',' << o.steps << ','
              << (o.ok ? rel_error(o.m, ref.m, g) : NAN) << ',' << o.wall << ',' << (o.ok ? "ok" : "blow-up")
              << '\n';
        }
    }
  tv::write_file_atomic(out + "/chemistry_error.csv", csv.str());
}

// ---- B: largest stable Euler step ------------------------------------------------------------
void study_euler_limit(tv::Tissue& t, const tv::Geometry& g, std::uint64_t seed, bool quick,
                       const std::string& out) {
  std::ostringstream csv;
  csv << "gamma,chi,start,estimate_power,estimate_gershgorin,measured_max_dt,measured_over_estimate\n";
  const long n_steps = quick ? 1000 : 4000;
  for (double gamma : {0.01, 1.0, 100.0, 1000.0})
    for (double chi : {0.01, 0.1})
      for (const char* start : {"uniform+1e-3", "random"}) {
        tv::chem::Params p;
        p.gamma = gamma;
        p.chi = chi;
        tv::chem::Turing tur(p);
        tur.initialise(t, g, seed);
        if (std::string(start) != "random") {
          std::mt19937_64 rng = tv::rnd::stream(seed, "study.chemistry.perturb");  // docs/random.md
          for (int j = 0; j < t.num_cells(); ++j)
            for (int s = 0; s < 2; ++s)
              t.state.m(s, j) =
                  (1 + 1e-3 * (2 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1)) * g.cell_volume[j];
        }
        const Eigen::MatrixXd m0 = t.state.m;
        const double est = tur.explicit_stability_limit(t, g);
        const double bound = tur.explicit_stability_bound(t, g);
        auto stable = [&](double dt) {
          tv::chem::Params q = p;
          q.dt = dt;
          return integrate(t, g, q, m0, n_steps * dt).ok;
        };
        // bracket [lo stable, hi unstable], then bisect geometrically
        double lo = 0.25 * est, hi = 4 * est;
        for (int k = 0; k < 6 && !stable(lo); ++k) lo /= 4;
        hi = std::max(hi, 4 * lo);
        for (int k = 0; k < 6 && stable(hi); ++k) hi *= 4;
        double measured = NAN;
        if (stable(lo) && !stable(hi)) {
          for (int it = 0; it < (quick ? 8 : 14); ++it) {
            const double mid = std::sqrt(lo * hi);
            (stable(mid) ? lo : hi) = mid;
          }
          measured = lo;
        }
        csv << gamma << ',' << chi << ',' << start << ',' << est << ',' << bound << ',' << measured << ','
            << measured / est << '\n';
        std::fprintf(stderr, "Euler limit gamma %-6g chi %-5g %-13s estimate %.4g, measured %.4g\n", gamma,
                     chi, start, est, measured);
      }
  tv::write_file_atomic(out + "/chemistry_euler_limit.csv", csv.str());
}

// ---- C: extreme cases ------------------------------------------------------------------------
// Cells near division size: every fifth cell gets v_eq = 0.99 v_th and the mechanics relaxes
// the vesicle (implicit integrator, 5 time units), so big cells sit beside squeezed ones.
tv::Tissue near_division_vesicle(tv::Tissue& t, tv::Geometry& gb, const tv::Geometry& g, std::uint64_t seed,
                                 std::ostringstream& csv) {
  tv::Tissue big = t;
  for (int j = 0; j < big.num_cells(); j += 5) big.state.v_eq[j] = 0.99 * 4.0 / 3.0;
  {
    tv::mech::Params mp;
    mp.integrator = "implicit";
    tv::mech::Mechanics mech(mp);
    mech.topology_changed(big);
    mech.advance(big, 5.0);
  }
  tv::compute_geometry(big.topo, big.X, gb);
  {
    tv::chem::Params q;
    q.gamma = 100;
    tv::chem::Turing tq(q);
    tq.initialise(big, gb, seed);
    tv::chem::Turing tu(q);
    tu.initialise(t, g, seed);
    const double lim_big = tq.explicit_stability_limit_at_steady_state(big, gb);
    const double lim = tu.explicit_stability_limit_at_steady_state(t, g);
    std::fprintf(stderr,
                 "near division size: volumes %.3g..%.3g, Euler limit at gamma=100 %.4g (before %.4g)\n",
                 gb.cell_volume.minCoeff(), gb.cell_volume.maxCoeff(), lim_big, lim);
    std::ostringstream msg;
    msg << "volumes " << gb.cell_volume.minCoeff() << ".." << gb.cell_volume.maxCoeff()
        << "; Euler limit at gamma=100: " << lim_big << " (relaxed vesicle: " << lim << ")";
    csv << "near division size,limit,,,,,,," << csv_escape(msg.str()) << '\n';
  }
  return big;
}

// Hill alpha = 50: activator-driven growth on a patterned state.
void hill50_growth(const tv::Tissue& t, const tv::Geometry& g, std::uint64_t seed, std::ostringstream& csv) {
  tv::chem::Params q;
  q.integrator = "imex";
  q.dt = 1e-3;
  tv::chem::Turing tq(q);
  tv::Tissue local = t;
  tq.initialise(local, g, seed);
  tq.advance(local, g, 20.0);
  tv::growth::Params gp;
  gp.hill = 50;
  tv::growth::Growth gr(gp);
  std::mt19937_64 grng = tv::rnd::stream(seed, "study.chemistry.growth");
  const std::vector<double> v0 = local.state.v_eq;
  for (int k = 0; k < 2000; ++k) gr.advance(local, g, 5e-4, grng);
  double max_dv = 0, min_dv = 1e300;
  int growing = 0;
  bool finite = true;
  for (int j = 0; j < local.num_cells(); ++j) {
    const double dv = local.state.v_eq[j] - v0[j];
    finite = finite && std::isfinite(dv);
    max_dv = std::max(max_dv, dv);
    min_dv = std::min(min_dv, dv);
    growing += tv::growth::hill(local.state.m(0, j) / g.cell_volume[j], gp.rho_sw, gp.hill) > 0.5;
  }
  std::ostringstream msg;
  msg << "after 1 time unit: " << growing << " of " << local.num_cells() << " cells with H > 1/2; dv_eq in ["
      << min_dv << ", " << max_dv << "]; finite " << (finite ? "yes" : "NO");
  csv << "hill alpha=50 growth,growth,5e-4,1," << (finite ? "ok" : "non-finite") << ",,,,"
      << csv_escape(msg.str()) << '\n';
  std::fprintf(stderr, "hill alpha=50: %s\n", msg.str().c_str());
}

void study_extremes(tv::Tissue& t, const tv::Geometry& g, std::uint64_t seed, const std::string& out) {
  std::ostringstream csv;
  csv << "case,integrator,dt,duration,status,min_m,max_rho_A,wall_s,message\n";
  auto row = [&](const std::string& name, const tv::Tissue& tt, const tv::Geometry& gg, tv::chem::Params p,
                 double duration) {
    tv::Tissue local = tt;
    tv::chem::Turing init(p);
    init.initialise(local, gg, seed);
    const Eigen::MatrixXd m0 = local.state.m;
    for (const char* integ : {"euler", "imex", "imex2"}) {
      p.integrator = integ;
      const Outcome o = integrate(local, gg, p, m0, duration);
      const Eigen::MatrixXd r = concentrations(o.m, gg);
      csv << name << ',' << integ << ',' << p.dt << ',' << duration << ',' << (o.ok ? "ok" : "blow-up") << ','
          << o.m.minCoeff() << ',' << r.row(0).maxCoeff() << ',' << o.wall << ',' << csv_escape(o.message)
          << '\n';
      std::fprintf(stderr, "%-28s %-6s %s %s\n", name.c_str(), integ, o.ok ? "ok" : "blow-up",
                   o.message.substr(0, 160).c_str());
    }
  };
  tv::chem::Params p;
  p.gamma = 1000;
  row("gamma=1000 dt=5e-4", t, g, p, 0.1);
  p.dt = 2e-5;
  row("gamma=1000 dt=2e-5", t, g, p, 0.1);
  p = {};
  p.init_mean = {{"A", 0.5}, {"I", 1e-4}};
  row("rho_I near 0 (mean 1e-4)", t, g, p, 1.0);
  p = {};
  p.gamma = 100;
  p.init_mean = {{"A", 0.5}, {"I", 1e-4}};
  p.dt = 1e-4;
  row("gamma=100 rho_I near 0 dt=1e-4", t, g, p, 0.2);

  tv::Geometry gb;
  const tv::Tissue big = near_division_vesicle(t, gb, g, seed, csv);
  p = {};
  p.gamma = 100;
  p.dt = 2e-4;
  row("near division size, gamma=100 dt=2e-4", big, gb, p, 0.2);

  hill50_growth(t, g, seed, csv);
  tv::write_file_atomic(out + "/chemistry_extremes.csv", csv.str());
}

int run_study(const std::vector<std::string>& args) {
  CLI::App app{
      "Chemistry numerics study on a fixed vesicle (issue 5): error vs wall time, Euler's\n"
      "largest stable step vs the linear-stability estimate, extreme cases.",
      "turingvertex study-chemistry"};
  std::string out = "figures/numerics";
  int cells = 200;
  std::uint64_t seed = 1;
  bool quick = false;
  app.add_option("--out", out, "output folder (default figures/numerics)");
  app.add_option("--cells", cells, "vesicle cells (default 200)")->check(CLI::Range(10, 1000000));
  app.add_option("--seed", seed, "builder and initial-value seed (default 1)");
  app.add_flag("--quick", quick, "fewer steps and a cheaper reference (smoke run)");
  if (int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  if (cells < 10) throw tv::InvalidInput("study-chemistry: --cells must be >= 10");
  std::filesystem::create_directories(out);

  tv::Tissue t = tv::Tissue::from_polys(tv::build_vesicle(cells, seed));
  tv::Geometry g;
  tv::compute_geometry(t.topo, t.X, g);
  std::fprintf(stderr, "vesicle: %d cells, volumes %.3g..%.3g\n", t.num_cells(), g.cell_volume.minCoeff(),
               g.cell_volume.maxCoeff());

  study_error(t, g, seed, quick, out);
  study_euler_limit(t, g, seed, quick, out);
  study_extremes(t, g, seed, out);
  std::printf("wrote %s/chemistry_error.csv, chemistry_euler_limit.csv, chemistry_extremes.csv\n", out.c_str());
  return 0;
}

const tv::cli::Registrar reg("study-chemistry",
                             "chemistry integrators: error vs wall time, Euler's stability limit, extreme cases",
                             run_study);

}  // namespace
