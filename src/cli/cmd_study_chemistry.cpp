// turingvertex study-chemistry: where the pattern forms from the paper's random start (horizon
// probe), error against CPU time of the chemistry integrators on a fixed vesicle against a
// converged ros2 reference (work-precision), the largest stable explicit Euler step against the
// linear-stability estimate, and the extreme cases of issue 5. Writes CSV files into --out (default
// figures/numerics); the plot is figures/numerics/plot_chemistry.py. See
// figures/numerics/README_chemistry.md.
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
#include "src/analysis/analysis.h"
#include "src/cli.h"
#include "src/growth/growth.h"
#include "src/mechanics/mechanics.h"
#include "src/random/random.h"
#include "src/run/setup.h"
#include "src/turing/turing.h"

namespace {

struct Outcome {
  bool ok = true;
  std::string message;
  Eigen::MatrixXd m;
  double cpu = 0;  // process CPU seconds of one run (the mean over `repeats` runs when timed())
  long steps = 0, rejected = 0;
  int repeats = 1;
};

Outcome integrate(tv::Tissue& t, const tv::Geometry& g, const tv::chem::Params& p, const Eigen::MatrixXd& m0,
                  double duration) {
  Outcome o;
  tv::chem::Params q = p;
  // exact solves for the symmetric transport systems of euler/imex/imex2/split (the factor is
  // reused on this fixed geometry), so the study measures the time integrators; ros2 keeps the
  // figures' solver (BiCGSTAB to 1e-12 with the LU fallback; the same result to 1e-13)
  q.linear_solver = tv::chem::is_rosenbrock(q.integrator) ? tv::chem::LinearSolver::Iterative
                                                          : tv::chem::LinearSolver::Direct;
  q.guards = false;   // the study probes where the integrators really fail (docs/turing.md "Guards")
  q.error_every = 0;  // and times them without the error samples
  tv::chem::Turing tur(q);
  t.state.species = tur.law().species();
  t.state.m = m0;
  const double c0 = tv::run::process_cpu_seconds();
  try {
    const auto st = tur.advance(t, g, duration);
    o.steps = st.steps;
    o.rejected = st.rejected_steps;
  } catch (const tv::SimulationError& e) {
    o.ok = false;
    o.message = e.what();
  }
  o.cpu = tv::run::process_cpu_seconds() - c0;
  o.m = t.state.m;
  return o;
}

// One run, repeated until the repeats add up to min_cpu seconds of CPU (at most 20 runs), so a
// millisecond run is timed over enough repeats; cpu is the mean per run.
Outcome timed(tv::Tissue& t, const tv::Geometry& g, const tv::chem::Params& p, const Eigen::MatrixXd& m0,
              double duration, double min_cpu) {
  Outcome o = integrate(t, g, p, m0, duration);
  double total = o.cpu;
  while (total < min_cpu && o.repeats < 20) {
    total += integrate(t, g, p, m0, duration).cpu;
    ++o.repeats;
  }
  o.cpu = total / o.repeats;
  return o;
}

Eigen::MatrixXd concentrations(const Eigen::MatrixXd& m, const tv::Geometry& g) {
  Eigen::MatrixXd r = m;
  for (Eigen::Index j = 0; j < m.cols(); ++j) r.col(j) /= g.cell_volume[j];
  return r;
}

std::string csv_escape(std::string s) {
  for (auto& c : s)
    if (c == '"' || c == '\n') c = '\'';
  return "\"" + s + "\"";
}

// ---- A: work-precision ----------------------------------------------------------------------
// Every right-hand side of the model is proportional to gamma (R = gamma (...), mu_A = gamma chi
// phi, mu_I = gamma phi), so the problem at gamma is the gamma = 1 problem in tau = gamma t; a
// fixed-step method at step dt sees gamma dt. Horizons and steps below are therefore given in
// units of 1/gamma (tau), and the paper's fixed dt = 5e-4 is gamma dt = 5e-6, 5e-4, 5e-2.

struct Snapshots {
  std::vector<double> tau;           // checkpoints in gamma t
  std::vector<Eigen::MatrixXd> rho;  // concentrations there
  double cpu = 0;
  long steps = 0, rejected = 0;
};

// ros2 (the figures' solver: iterative BiCGSTAB, |r| <= 1e-12 |b|) from m0, with snapshots.
Snapshots ros2_snapshots(tv::Tissue& t, const tv::Geometry& g, tv::chem::Params p, const Eigen::MatrixXd& m0,
                         double tol, const std::vector<double>& taus) {
  p.integrator = "ros2";
  p.step_tolerance = tol;
  p.linear_solver = tv::chem::LinearSolver::Iterative;
  p.guards = false;
  p.error_every = 0;
  tv::chem::Turing tur(p);
  t.state.species = tur.law().species();
  t.state.m = m0;
  Snapshots s;
  const double c0 = tv::run::process_cpu_seconds();
  double now = 0;
  for (double tau : taus) {
    const auto st = tur.advance(t, g, (tau - now) / p.gamma);
    now = tau;
    s.steps += st.steps;
    s.rejected += st.rejected_steps;
    s.tau.push_back(tau);
    s.rho.push_back(concentrations(t.state.m, g));
  }
  s.cpu = tv::run::process_cpu_seconds() - c0;
  return s;
}

double rel_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

int spot_count(const tv::Tissue& t, const Eigen::MatrixXd& rho) {
  std::vector<double> a(rho.cols());
  for (Eigen::Index j = 0; j < rho.cols(); ++j) a[j] = rho(0, j);
  return tv::analysis::find_spots(t.topo, a, 0.5).count;  // analyze's default threshold rho_sw
}

// Where the pattern forms and whether a reference converges there: two ros2 references (tolerance
// tol and tol/10) from the paper's random start, compared at checkpoints in gamma t.
void study_horizon(tv::Tissue& t, const tv::Geometry& g, std::uint64_t seed, double tol, double tau_max,
                   const std::string& out) {
  std::vector<double> taus;
  for (double tau : {0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 50.0, 100.0, 200.0, 500.0})
    if (tau <= tau_max) taus.push_back(tau);
  std::ostringstream csv;
  csv << "gamma,chi,tau,ref_tol,diff_tol_vs_tol_over_10,max_rho_A,spots,spots_check,change_since_previous,"
         "cpu_ref_s\n";
  for (double gamma : {1.0})  // the same in tau at every gamma (see above; chemistry_reference.csv)
    for (double chi : {0.01, 0.1}) {
      tv::chem::Params p;
      p.gamma = gamma;
      p.chi = chi;
      p.dt = 1;  // the figures' largest step (model time)
      tv::chem::Turing init(p);
      init.initialise(t, g, seed);
      const Eigen::MatrixXd m0 = t.state.m;
      const Snapshots a = ros2_snapshots(t, g, p, m0, tol, taus);
      const Snapshots b = ros2_snapshots(t, g, p, m0, tol / 10, taus);
      for (std::size_t k = 0; k < taus.size(); ++k) {
        const double change = k ? rel_diff(b.rho[k], b.rho[k - 1]) : NAN;
        csv << gamma << ',' << chi << ',' << taus[k] << ',' << tol / 10 << ',' << rel_diff(a.rho[k], b.rho[k])
            << ',' << b.rho[k].row(0).maxCoeff() << ',' << spot_count(t, b.rho[k]) << ','
            << spot_count(t, a.rho[k]) << ',' << change << ',' << b.cpu << '\n';
      }
      std::fprintf(stderr,
                   "horizon gamma %g chi %g: ros2 tol %.0e (%.1f s CPU, %ld steps) vs %.0e (%.1f s)\n", gamma,
                   chi, tol / 10, b.cpu, b.steps, tol, a.cpu);
    }
  tv::write_file_atomic(out + "/chemistry_horizon.csv", csv.str());
}

// One point of the sweep: a fixed-step method at gamma dt = knob, or ros2 at step_tolerance = knob
// (largest step dt = 1 in model time, the figures' setting). `setting` marks the paper's
// (euler, dt = 5e-4) and the figures' (ros2, tolerance 1e-4, dt = 1) settings.
struct Point {
  std::string integ;
  double knob;
  std::string setting;
};

std::vector<Point> sweep_points(double gamma, bool quick) {
  std::vector<double> fixed = {4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4};
  std::vector<double> split = {1e-2, 4e-3, 2e-3, 1e-3, 5e-4};
  std::vector<double> tols = {1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6};
  if (quick) fixed = split = {2e-3, 1e-3}, tols = {1e-3, 1e-4};
  std::vector<Point> v;
  const double paper = 5e-4 * gamma;  // the paper's dt = 5e-4 in units of 1/gamma
  for (const char* integ : {"euler", "imex", "imex2", "split"}) {
    const bool is_split = std::string(integ) == "split";
    for (double k : is_split ? split : fixed)
      v.push_back({integ, k, std::abs(k - paper) < 1e-12 * paper && !is_split ? "paper" : ""});
    // the paper's step where it is off the list: at gamma = 100 (5e-2, cheap) for every method,
    // at gamma = 0.01 (5e-6: 6e6 steps) for Euler only, the paper's method
    if (paper > fixed.front() || (paper < fixed.back() && std::string(integ) == "euler" && !quick))
      v.push_back({integ, paper, is_split ? "" : "paper"});
  }
  for (double k : tols) v.push_back({"ros2", k, k == 1e-4 ? "figures" : ""});
  return v;
}

struct Reference {
  Eigen::MatrixXd rho;     // concentrations at tau_end
  double agreement = NAN;  // max rel. difference to the check at twice the tolerance
};

// The reference of one chi: ros2 at tol / 2 and the check at tol, at gamma = 1 with the largest
// step 1 (the same run in tau at every gamma, which scaling_check() confirms).
Reference reference(tv::Tissue& t, const tv::Geometry& g, const tv::chem::Params& p,
                    const Eigen::MatrixXd& m0, double tau_end, double tol, std::ostringstream& csv) {
  tv::chem::Params q = p;
  q.gamma = 1;
  q.dt = 1;
  const Snapshots a = ros2_snapshots(t, g, q, m0, tol, {tau_end});
  const Snapshots b = ros2_snapshots(t, g, q, m0, tol / 2, {tau_end});
  Reference r;
  r.rho = b.rho[0];
  r.agreement = rel_diff(a.rho[0], b.rho[0]);
  csv << "reference," << q.gamma << ',' << p.chi << ',' << tau_end << ',' << tol / 2 << ',' << b.steps << ','
      << b.cpu << ',' << tol << ',' << a.steps << ',' << a.cpu << ',' << r.agreement << ','
      << r.rho.row(0).maxCoeff() << ',' << spot_count(t, r.rho) << '\n';
  std::fprintf(
      stderr,
      "chi %-5g tau %g: reference ros2 tol %.1e (%ld steps, %.1f s CPU), max rho_A %.4g, %d spots; check at "
      "tol %.1e differs by %.2e\n",
      p.chi, tau_end, tol / 2, b.steps, b.cpu, r.rho.row(0).maxCoeff(), spot_count(t, r.rho), tol,
      r.agreement);
  return r;
}

// The problem at gamma is the gamma = 1 problem in tau: ros2 at tolerance tol with the largest
// step 1/gamma, run at gamma and at gamma = 1, must agree to round-off (amplified by the dynamics).
void scaling_check(tv::Tissue& t, const tv::Geometry& g, const tv::chem::Params& p, const Eigen::MatrixXd& m0,
                   double tau_end, double tol, std::ostringstream& csv) {
  tv::chem::Params q = p, q1 = p;
  q.dt = 1 / p.gamma;
  q1.gamma = q1.dt = 1;
  const Snapshots a = ros2_snapshots(t, g, q, m0, tol, {tau_end});
  const Snapshots b = ros2_snapshots(t, g, q1, m0, tol, {tau_end});
  const double d = rel_diff(a.rho[0], b.rho[0]);
  csv << "scaling," << p.gamma << ',' << p.chi << ',' << tau_end << ',' << tol << ',' << a.steps << ','
      << a.cpu << ',' << tol << ',' << b.steps << ',' << b.cpu << ',' << d << ','
      << a.rho[0].row(0).maxCoeff() << ',' << spot_count(t, a.rho[0]) << '\n';
  std::fprintf(stderr,
               "gamma %-5g chi %-5g: ros2 tol %.0e at gamma vs at gamma = 1 in tau: %ld vs %ld steps, differ "
               "by %.2e\n",
               p.gamma, p.chi, tol, a.steps, b.steps, d);
}

// Error (max over cells and species |rho - rho_ref| / max |rho_ref| at tau_end) against CPU time.
void study_error(tv::Tissue& t, const tv::Geometry& g, std::uint64_t seed, bool quick, double tau_end,
                 double ref_tol, const std::vector<double>& chis, const std::string& out) {
  std::ostringstream csv, refs;
  csv << "gamma,chi,tau_end,integrator,dt,gamma_dt,step_tolerance,steps,rejected,error,cpu_s,repeats,spots,"
         "status,setting\n";
  refs << "kind,gamma,chi,tau_end,tol,steps,cpu_s,check_tol,check_steps,check_cpu_s,difference,"
          "max_rho_A,spots\n";
  for (double chi : chis) {
    Reference ref;
    for (double gamma : {1.0, 0.01, 100.0}) {
      tv::chem::Params p;
      p.gamma = gamma;
      p.chi = chi;
      tv::chem::Turing init(p);
      init.initialise(t, g, seed);
      const Eigen::MatrixXd m0 = t.state.m;
      if (gamma == 1.0)
        ref = reference(t, g, p, m0, tau_end, quick ? 100 * ref_tol : ref_tol, refs);
      else
        scaling_check(t, g, p, m0, tau_end, quick ? 1e-4 : 1e-6, refs);
      for (const Point& pt : sweep_points(gamma, quick)) {
        p.integrator = pt.integ;
        const bool ros2 = pt.integ == "ros2";
        p.dt = ros2 ? 1.0 : pt.knob / gamma;
        p.step_tolerance = ros2 ? pt.knob : 1e-4;
        const Outcome o = timed(t, g, p, m0, tau_end / gamma, 0.2);
        const Eigen::MatrixXd rho = concentrations(o.m, g);
        csv << gamma << ',' << chi << ',' << tau_end << ',' << pt.integ << ',' << p.dt << ','
            << (ros2 ? NAN : pt.knob) << ',' << (ros2 ? pt.knob : NAN) << ',' << o.steps << ',' << o.rejected
            << ',' << (o.ok ? rel_diff(rho, ref.rho) : NAN) << ',' << o.cpu << ',' << o.repeats << ','
            << (o.ok ? spot_count(t, rho) : -1) << ',' << (o.ok ? "ok" : "blow-up") << ',' << pt.setting
            << '\n';
      }
      std::fprintf(stderr, "gamma %g chi %g: sweep done\n", gamma, chi);
    }
  }
  tv::write_file_atomic(out + "/chemistry_error.csv", csv.str());
  tv::write_file_atomic(out + "/chemistry_reference.csv", refs.str());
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
  csv << "case,integrator,dt,duration,status,min_m,max_rho_A,cpu_s,message\n";
  auto row = [&](const std::string& name, const tv::Tissue& tt, const tv::Geometry& gg, tv::chem::Params p,
                 double duration) {
    tv::Tissue local = tt;
    tv::chem::Turing init(p);
    init.initialise(local, gg, seed);
    const Eigen::MatrixXd m0 = local.state.m;
    for (const char* integ : {"euler", "imex", "imex2"}) {
      p.integrator = integ;
      const Outcome o = timed(local, gg, p, m0, duration, 0.2);
      const Eigen::MatrixXd r = concentrations(o.m, gg);
      csv << csv_escape(name) << ',' << integ << ',' << p.dt << ',' << duration << ','
          << (o.ok ? "ok" : "blow-up") << ',' << o.m.minCoeff() << ',' << r.row(0).maxCoeff() << ',' << o.cpu
          << ',' << csv_escape(o.message) << '\n';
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
      "Chemistry numerics study on a fixed vesicle (issues 5, 13): horizon probe, error vs CPU time\n"
      "(work-precision) against a converged ros2 reference, Euler's largest stable step vs the\n"
      "linear-stability estimate, extreme cases.",
      "turingvertex study-chemistry"};
  std::string out = "figures/numerics";
  int cells = 200;
  std::uint64_t seed = 1;
  bool quick = false;
  std::string part = "all";
  std::vector<double> chis = {0.01, 0.1};
  double horizon_tol = 1e-5, horizon_tau = 200, tau_end = 30, ref_tol = 2e-8;
  app.add_option("--out", out, "output folder (default figures/numerics)");
  app.add_option("--cells", cells, "vesicle cells (default 200)")->check(CLI::Range(10, 1000000));
  app.add_option("--seed", seed, "builder and initial-value seed (default 1)");
  app.add_flag("--quick", quick, "fewer steps and a cheaper reference (smoke run)");
  app.add_option("--part", part, "all | horizon | error | limit | extremes (default all)")
      ->check(CLI::IsMember({"all", "horizon", "error", "limit", "extremes"}));
  app.add_option("--horizon-tol", horizon_tol,
                 "horizon probe: the looser reference tolerance (default 1e-5)");
  app.add_option("--horizon-tau", horizon_tau, "horizon probe: last checkpoint in gamma t (default 200)");
  app.add_option("--chi", chis, "work-precision: the chi values (default 0.01 0.1)");
  app.add_option("--tau", tau_end, "work-precision horizon in gamma t (default 30)");
  app.add_option("--ref-tol", ref_tol,
                 "work-precision reference: ros2 at ref-tol/2, checked at ref-tol (default 2e-8)");
  if (int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  if (cells < 10) throw tv::InvalidInput("study-chemistry: --cells must be >= 10");
  std::filesystem::create_directories(out);

  tv::Tissue t = tv::Tissue::from_polys(tv::build_vesicle(cells, seed));
  tv::Geometry g;
  tv::compute_geometry(t.topo, t.X, g);
  std::fprintf(stderr, "vesicle: %d cells, volumes %.3g..%.3g\n", t.num_cells(), g.cell_volume.minCoeff(),
               g.cell_volume.maxCoeff());

  if (part == "all" || part == "horizon") study_horizon(t, g, seed, horizon_tol, horizon_tau, out);
  if (part == "all" || part == "error") study_error(t, g, seed, quick, tau_end, ref_tol, chis, out);
  if (part == "all" || part == "limit") study_euler_limit(t, g, seed, quick, out);
  if (part == "all" || part == "extremes") study_extremes(t, g, seed, out);
  std::printf("wrote (part %s) into %s\n", part.c_str(), out.c_str());
  return 0;
}

const tv::cli::Registrar reg("study-chemistry",
                             "chemistry integrators: work-precision, Euler's stability limit, extreme cases",
                             run_study);

}  // namespace
