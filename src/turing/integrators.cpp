// The chemistry integrators (docs/turing.md "Integrators"), one class per turing.integrator,
// and the transport linear solvers, one class per turing.linear_solver; chosen once by
// make_integrator / make_transport_solver when the Turing is built or a stage changes them.
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>
#include <map>

#include "src/turing/core.h"

namespace tv::chem::detail {
namespace {

// --- transport solvers: (V + c L) x = b, symmetric positive definite ----------------------------

// "iterative": matrix-free Jacobi-preconditioned conjugate gradients.
class CgTransport final : public TransportSolver {
 public:
  CgTransport(const Params& p, long& iterations) : p_(p), cg_iterations_(iterations) {}
  void geometry_changed(bool) override {}
  void solve(const FaceList& faces, double c, const Eigen::VectorXd& v, const Eigen::VectorXd& b,
             Eigen::VectorXd& x) override {
    solve_cg(faces, c, v, b, x);
  }

 private:
  const Params& p_;
  long& cg_iterations_;

  // y = (V + c L) x, matrix-free over the interior faces.
  static void apply_system(const FaceList& faces, double c, const Eigen::VectorXd& v,
                           const Eigen::VectorXd& x, Eigen::VectorXd& y) {
    y = v.cwiseProduct(x);
    for (std::size_t i = 0; i < faces.s.size(); ++i) {
      const int a = faces.a[i], b = faces.b[i];
      const double f = c * faces.s[i] * (x[a] - x[b]);
      y[a] += f;
      y[b] -= f;
    }
  }

  // Solves (V + c L) x = b by Jacobi-preconditioned CG from the initial guess in x; then shifts
  // x by a constant so that sum(V x) = sum(b) exactly (L 1 = 0: the shift leaves the transport
  // untouched and makes the step conserve total m to round-off whatever the CG residual).
  void solve_cg(const FaceList& faces, double c, const Eigen::VectorXd& v, const Eigen::VectorXd& b,
                Eigen::VectorXd& x) {
    const Eigen::Index n = b.size();
    Eigen::VectorXd diag = v;
    for (std::size_t i = 0; i < faces.s.size(); ++i) {
      diag[faces.a[i]] += c * faces.s[i];
      diag[faces.b[i]] += c * faces.s[i];
    }
    Eigen::VectorXd r(n), z(n), d(n), q(n);
    apply_system(faces, c, v, x, q);
    r = b - q;
    // Relative to the initial residual (the transport change of this step), not to |b|: the
    // state is O(1) while the dynamics that matter may be tiny deviations from it. Floored at
    // round-off of |b|.
    const double bnorm = b.norm();
    const double stop = std::max(p_.tolerance * r.norm(), 1e-14 * bnorm);
    z = r.cwiseQuotient(diag);
    d = z;
    double rz = r.dot(z);
    for (int it = 0; it < 10 * static_cast<int>(n) + 100 && r.norm() > stop; ++it) {
      apply_system(faces, c, v, d, q);
      const double alpha = rz / d.dot(q);
      x += alpha * d;
      r -= alpha * q;
      z = r.cwiseQuotient(diag);
      const double rz_new = r.dot(z);
      d = z + (rz_new / rz) * d;
      rz = rz_new;
      ++cg_iterations_;
    }
    if (!(r.norm() <= stop))
      throw SimulationError("chemistry: conjugate gradients did not converge (residual " +
                            num(r.norm() / std::max(bnorm, 1e-300)) + " relative; a cell volume <= 0?)");
    x.array() += (b.sum() - v.dot(x)) / v.sum();
  }
};

// "direct": Eigen's SimplicialLDLT of V + c L per coefficient c; the ordering (symbolic
// analysis) lives while the topology does, a geometry change re-runs the numeric factorisation.
class LdltTransport final : public TransportSolver {
 public:
  void geometry_changed(bool topology) override {
    if (topology) solvers.clear();
    for (auto& [coeff, f] : solvers) f.fresh = false;
    lap_ready_ = false;
  }
  void solve(const FaceList& faces, double c, const Eigen::VectorXd& v, const Eigen::VectorXd& b,
             Eigen::VectorXd& x) override {
    if (!lap_ready_) build_laplacian(faces, static_cast<int>(v.size()));
    x = solver(c, v).solve(b);
  }

 private:
  using Solver = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>;
  struct Factor {
    std::unique_ptr<Solver> solver;
    bool fresh = false;  // factored for the current geometry
  };
  std::map<double, Factor> solvers;  // keyed by c in (V + c L)
  Eigen::SparseMatrix<double> lap;   // area-weighted Laplacian with explicit diagonal
  bool lap_ready_ = false;

  void build_laplacian(const FaceList& faces, int nc) {
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(4 * faces.s.size() + nc);
    for (int j = 0; j < nc; ++j) trip.emplace_back(j, j, 0.0);
    for (std::size_t i = 0; i < faces.s.size(); ++i) {
      const int a = faces.a[i], b = faces.b[i];
      const double s = faces.s[i];
      trip.emplace_back(a, a, s);
      trip.emplace_back(b, b, s);
      trip.emplace_back(a, b, -s);
      trip.emplace_back(b, a, -s);
    }
    lap.resize(nc, nc);
    lap.setFromTriplets(trip.begin(), trip.end());
    lap.makeCompressed();
    lap_ready_ = true;
  }
  Solver& solver(double coeff, const Eigen::VectorXd& volume) {
    Factor& f = solvers[coeff];
    if (f.solver && f.fresh) return *f.solver;
    Eigen::SparseMatrix<double> A = coeff * lap;
    A.diagonal() += volume;
    if (!f.solver) {
      f.solver = std::make_unique<Solver>();
      f.solver->analyzePattern(A);
    }
    f.solver->factorize(A);
    if (f.solver->info() != Eigen::Success)
      throw SimulationError(
          "chemistry: the implicit transport matrix could not be factored (a cell volume <= 0?)");
    f.fresh = true;
    return *f.solver;
  }
};

}  // namespace

std::unique_ptr<TransportSolver> make_transport_solver(LinearSolver kind, const Params& p, long& iterations) {
  if (kind == LinearSolver::Direct) return std::make_unique<LdltTransport>();
  return std::make_unique<CgTransport>(p, iterations);
}

namespace {

// --- fixed-step integrators: euler, imex, imex2, split ------------------------------------------

// What the fixed-step methods share: the loop of equal steps with its guards (step refusal,
// blow-up, range), and the error sample.
class FixedStepIntegrator : public ChemIntegrator {
 public:
  explicit FixedStepIntegrator(Core& core) : C(core) {}
  void advance(Tissue& t, const Geometry& g, double duration, double h, Stats& st) override;
  // One step on mm. `first`: the first step of an advance() call (imex2 starts with IMEX
  // Euler). `history`: a step of the run (false on the error-sample copies: no guards, imex2
  // keeps its history).
  virtual void step(Eigen::MatrixXd& mm, const Eigen::VectorXd& v, double dt, bool first, double t_now,
                    const std::vector<std::int64_t>& ids, bool history) = 0;

 protected:
  Core& C;
  // The explicit-Euler-type step shared by euler and the IMEX methods' reactions: rate = V R
  // (guarded by the per-step change when `history`).
  void explicit_reactions(const Eigen::VectorXd& v, double dt, double t_now,
                          const std::vector<std::int64_t>& ids, bool history) {
    C.reactions(v, C.rate);
    if (history && C.p.guards) C.check_reaction_increment(C.rate, v, dt, ids, t_now);
  }
  // The error sample on C.m_copy (from C.m_before): step doubling, two half steps; returns the
  // Richardson factor of the local error (order 1: e_full = 2 (m_full - m_half) / (2 - 1)).
  virtual double sample_copy(const Eigen::VectorXd& v, double dt, const std::vector<std::int64_t>& ids) {
    step(C.m_copy, v, 0.5 * dt, true, 0, ids, false);
    step(C.m_copy, v, 0.5 * dt, true, 0, ids, false);
    return 2;
  }

 private:
  void sample_error(const Eigen::MatrixXd& now, const Eigen::VectorXd& v, double dt,
                    const std::vector<std::int64_t>& ids);
  void check_cells(const Tissue& t, const Geometry& g, double dt, long k);
};

// "euler": explicit Euler on transport and reactions (the paper's).
class EulerIntegrator final : public FixedStepIntegrator {
 public:
  using FixedStepIntegrator::FixedStepIntegrator;
  Integrator kind() const override { return Integrator::Euler; }
  void step(Eigen::MatrixXd& mm, const Eigen::VectorXd& v, double dt, bool, double t_now,
            const std::vector<std::int64_t>& ids, bool history) override {
    C.concentrations(mm, v);
    explicit_reactions(v, dt, t_now, ids, history);
    C.transport_rate(C.rho, C.rate);
    mm += dt * C.rate;
  }
};

// "imex": IMEX Euler, reactions explicit, transport by backward Euler.
class ImexIntegrator final : public FixedStepIntegrator {
 public:
  using FixedStepIntegrator::FixedStepIntegrator;
  Integrator kind() const override { return Integrator::Imex; }
  void step(Eigen::MatrixXd& mm, const Eigen::VectorXd& v, double dt, bool, double t_now,
            const std::vector<std::int64_t>& ids, bool history) override {
    C.concentrations(mm, v);
    explicit_reactions(v, dt, t_now, ids, history);
    mm += dt * C.rate;
    C.implicit_transport(mm, dt, v);
  }
};

// "imex2": IMEX BDF2 (SBDF2), started by one IMEX Euler step per advance() call; its history
// (the previous state and reaction rate) is its own state.
class Imex2Integrator final : public FixedStepIntegrator {
 public:
  using FixedStepIntegrator::FixedStepIntegrator;
  Integrator kind() const override { return Integrator::Imex2; }
  void step(Eigen::MatrixXd& mm, const Eigen::VectorXd& v, double dt, bool first, double t_now,
            const std::vector<std::int64_t>& ids, bool history) override {
    C.concentrations(mm, v);
    explicit_reactions(v, dt, t_now, ids, history);
    if (first || !history) {  // IMEX Euler
      if (history) {
        prev_m_ = mm;
        prev_f_ = C.rate;
      }
      mm += dt * C.rate;
      C.implicit_transport(mm, dt, v);
      return;
    }
    rhs_ = (4.0 * mm - prev_m_ + 2 * dt * (2 * C.rate - prev_f_)) / 3.0;
    prev_m_ = mm;
    prev_f_ = C.rate;
    C.implicit_transport(rhs_, 2.0 * dt / 3.0, v);
    mm = rhs_;
  }

 private:
  Eigen::MatrixXd prev_m_, prev_f_, rhs_;
  // The difference to an IMEX Euler step from the same state (the first-order method's local
  // error: an upper bound of SBDF2's).
  double sample_copy(const Eigen::VectorXd& v, double dt, const std::vector<std::int64_t>& ids) override {
    step(C.m_copy, v, dt, true, 0, ids, false);
    return 1;
  }
};

// "split": Strang splitting R(dt/2) T(dt) R(dt/2).
// Transport T by backward Euler, (V + dt mu L) rho^{n+1} = m^n: V + dt mu L is an M-matrix, so
// the transport step keeps m >= 0 at any dt (TR-BDF2, tried first, is second order but its
// trapezoidal stage goes negative when dt gamma phi >> 1, which is the case this scheme is for).
// The splitting is therefore first order in dt; the reactions are resolved to their tolerance.
// Reactions alone, dm_j/dt = v_j R(m_j / v_j), cell by cell for `dt`, by Bogacki-Shampine
// 3(2) with per-cell step control (error <= tol (|m| + v) per species) and rejection of
// steps that leave the law's domain or go negative. A cell in a fast transient (an inhibitor
// near 0 at gamma = 100) takes many small steps; the others take one.
class SplitIntegrator final : public FixedStepIntegrator {
 public:
  using FixedStepIntegrator::FixedStepIntegrator;
  Integrator kind() const override { return Integrator::Split; }
  void step(Eigen::MatrixXd& mm, const Eigen::VectorXd& v, double dt, bool, double t_now,
            const std::vector<std::int64_t>& ids, bool) override {
    C.concentrations(mm, v);
    C.reaction_substeps += react(mm, v, 0.5 * dt, t_now, ids);
    C.implicit_transport(mm, dt, v);
    C.reaction_substeps += react(mm, v, 0.5 * dt, t_now, ids);
  }

 private:
  long react(Eigen::MatrixXd& m, const Eigen::VectorXd& v, double dt, double t_now,
             const std::vector<std::int64_t>& ids) {
    const double tol = C.p.reaction_tolerance;
    long substeps = 0;
    // work space for any number of species (a fixed double[8] overflowed past 8 species)
    std::vector<double> work(7 * static_cast<std::size_t>(C.ns));
    double *y = work.data(), *k1 = y + C.ns, *k2 = k1 + C.ns, *k3 = k2 + C.ns, *k4 = k3 + C.ns,
           *yt = k4 + C.ns, *r = yt + C.ns;
    auto f = [&](const double* yy, double vj, double* out) {
      for (int s = 0; s < C.ns; ++s) r[s] = yy[s] / vj;
      C.law->rates(r, out);
      for (int s = 0; s < C.ns; ++s) out[s] *= vj;
    };
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      const double vj = v[j];
      for (int s = 0; s < C.ns; ++s) y[s] = m(s, j);
      double t = 0, h = dt;
      f(y, vj, k1);
      long local = 0;
      while (t < dt) {
        if (++local > 1000000)
          throw SimulationError("chemistry (split) at t = " + num(t_now) + ": cell id " +
                                std::to_string(ids[j]) +
                                " needed more than 10^6 reaction substeps (a reaction blowing up?)");
        h = std::min(h, dt - t);
        for (int s = 0; s < C.ns; ++s) yt[s] = y[s] + 0.5 * h * k1[s];
        f(yt, vj, k2);
        for (int s = 0; s < C.ns; ++s) yt[s] = y[s] + 0.75 * h * k2[s];
        f(yt, vj, k3);
        for (int s = 0; s < C.ns; ++s)
          yt[s] = y[s] + h * (2.0 / 9 * k1[s] + 1.0 / 3 * k2[s] + 4.0 / 9 * k3[s]);
        bool ok = true;
        for (int s = 0; s < C.ns; ++s) ok = ok && std::isfinite(yt[s]) && yt[s] >= 0;
        double err = 0;
        if (ok) {
          for (int s = 0; s < C.ns; ++s) r[s] = yt[s] / vj;
          ok = C.law->domain_problem(r).empty();
        }
        if (ok) {
          f(yt, vj, k4);
          for (int s = 0; s < C.ns; ++s) {
            const double e = h * (-5.0 / 72 * k1[s] + 1.0 / 12 * k2[s] + 1.0 / 9 * k3[s] - 1.0 / 8 * k4[s]);
            err = std::max(err, std::abs(e) / (tol * (std::abs(y[s]) + vj)));
          }
          ok = std::isfinite(err);
        }
        if (ok && err <= 1) {
          t = (dt - t - h <= 1e-14 * dt) ? dt : t + h;
          for (int s = 0; s < C.ns; ++s) {
            y[s] = yt[s];
            k1[s] = k4[s];
          }
          ++substeps;
          h *= std::min(5.0, 0.9 * std::cbrt(1 / std::max(err, 1e-12)));
        } else {
          h *= ok ? std::max(0.1, 0.9 * std::cbrt(1 / err)) : 0.25;
          if (!(h > 1e-14 * dt))
            throw SimulationError("chemistry (split) at t = " + num(t_now) + ": cell id " +
                                  std::to_string(ids[j]) +
                                  ": the reaction step fell below 1e-14 dt (state m = " + num(y[0]) +
                                  (C.ns > 1 ? ", " + num(y[1]) : std::string()) + ")");
        }
      }
      for (int s = 0; s < C.ns; ++s) m(s, j) = y[s];
    }
    return substeps;
  }
};

void FixedStepIntegrator::advance(Tissue& t, const Geometry& g, double duration, double h, Stats& st) {
  const long n = std::max<long>(1, static_cast<long>(std::ceil(duration / h * (1 - 1e-12))));
  const double dt = duration / static_cast<double>(n);
  st.dt = dt;
  const Eigen::VectorXd& v = g.cell_volume;
  Eigen::MatrixXd& m = t.state.m;
  const double t0 = C.time;
  const long cg0 = C.cg_iterations;
  const long rs0 = C.reaction_substeps;
  C.prepare_range(m, v);
  const bool doubling = C.p.error_every > 0;
  for (long k = 0; k < n; ++k) {
    // Refuse a step past the method's limit at the current state (before it is taken).
    StepLimit lim;
    lim.limit = std::numeric_limits<double>::infinity();
    if (C.p.guards) {
      lim = C.limit_at(m, v, t.state.id, dt);
      if (dt > lim.limit) C.refuse(lim, dt, C.time, C.total_steps + 1);
    }
    const bool sample = doubling && C.total_steps % C.p.error_every == 0;
    if (sample) C.m_before = m;
    step(m, v, dt, k == 0, C.time, t.state.id, true);
    ++C.total_steps;
    ++C.err_fixed_steps;
    C.time = t0 + dt * static_cast<double>(k + 1);
    if (sample) sample_error(m, v, dt, t.state.id);
    check_cells(t, g, dt, k);
    if (C.p.guards) C.guard_state(m, v, t.state.id, dt, lim.limit, C.time, C.total_steps);
  }
  st.steps = n;
  st.t = C.time;
  st.solver_iterations = C.cg_iterations - cg0;
  st.reaction_substeps = C.reaction_substeps - rs0;
  st.min_m = m.cols() ? m.minCoeff() : 0;
}

// Error sample after a step from C.m_before to the current state `now`: sample_copy's steps on
// a copy (euler, imex, split: step doubling; imex2: an IMEX Euler step), the local error of the
// full step = factor x max |m_full - m_copy| / v.
void FixedStepIntegrator::sample_error(const Eigen::MatrixXd& now, const Eigen::VectorXd& v, double dt,
                                       const std::vector<std::int64_t>& ids) {
  const long rs = C.reaction_substeps;
  double e = std::numeric_limits<double>::infinity();
  try {
    C.m_copy = C.m_before;
    const double factor = sample_copy(v, dt, ids);
    e = 0;
    for (Eigen::Index j = 0; j < now.cols(); ++j)
      for (int s = 0; s < C.ns; ++s) e = std::max(e, factor * std::abs(now(s, j) - C.m_copy(s, j)) / v[j]);
    if (!std::isfinite(e)) e = std::numeric_limits<double>::infinity();
  } catch (const SimulationError&) {
    // the copy failed where the real step did not: the estimate is "unbounded"
  }
  C.reaction_substeps = rs;
  C.err_local_sum += e;
  ++C.err_samples;
}

// Blow-up detection after step k of this call: non-finite or negative beyond round-off, or
// outside the law's domain.
void FixedStepIntegrator::check_cells(const Tissue& t, const Geometry& g, double dt, long k) {
  const Eigen::MatrixXd& m = t.state.m;
  const Eigen::VectorXd& v = g.cell_volume;
  C.cell_rho.resize(C.ns);
  for (int j = 0; j < t.num_cells(); ++j) {
    // cheap screen first: all finite and non-negative, and inside the law's domain
    bool fine = true;
    for (int s = 0; s < C.ns; ++s) {
      const double x = m(s, j);
      fine = fine && std::isfinite(x) && x >= 0;
      C.cell_rho[s] = x / v[j];
    }
    std::string problem;
    if (fine) {
      problem = C.law->domain_problem(C.cell_rho.data());
      if (problem.empty()) continue;
    } else {
      problem = C.cell_problem(m, v, j);
      if (problem.empty()) continue;  // a negative within round-off
    }
    std::ostringstream msg;
    msg << "chemistry blew up at t = " << num(C.time) << " (step " << C.total_steps << ", " << (k + 1)
        << " of this call): cell id " << t.state.id[j] << ": " << problem << ". "
        << C.blowup_cause(dt, C.limit_at_steady_state(t, g));
    throw SimulationError(msg.str());
  }
}

// --- Rosenbrock methods of order 3 ("ros3p", "ros34pw2") ---------------------------------------
// In the transformed form of Hairer & Wanner II, IV.7 (7.25)-(7.27), which needs no products with J:
//   (I - gamma h J) U_i = gamma h f(y + sum_j<i a_ij U_j) + gamma sum_j<i c_ij U_j,
//   y+ = y + sum m_i U_i,  error estimate sum (m_i - m^_i) U_i (the embedded order-2 solution's),
// i.e. every stage solves with the same A = I - c J, c = gamma h, as ros2's two stages do.
struct RosTableau {
  const char* name;
  int s = 0, order = 0;
  double gamma = 0;
  static constexpr int kMaxStages = 6;
  double a[kMaxStages][kMaxStages] = {}, c[kMaxStages][kMaxStages] = {}, m[kMaxStages] = {},
         e[kMaxStages] = {};      // e = m - m^
  bool new_f[kMaxStages] = {};  // stage i's argument differs from stage i-1's (else its f is reused)
  // The non-autonomous terms (turing.geometry = "linear"): stage i's time t + alpha_i h and its
  // coefficient gamma_i of h f_t (Hairer & Wanner IV.7 (7.4')), from the untransformed form
  // Gamma = (diag(1/gamma) - C)^-1, alpha = A Gamma: alpha_i = sum_j alpha_ij, gamma_i = sum_j Gamma_ij.
  double alpha[kMaxStages] = {}, gsum[kMaxStages] = {};
  void finish() {
    for (int i = 0; i < s; ++i) {
      new_f[i] = i == 0;
      for (int j = 0; j < i; ++j) new_f[i] = new_f[i] || a[i][j] != a[i - 1][j];
    }
    Eigen::MatrixXd Gi = Eigen::MatrixXd::Zero(s, s), Am = Eigen::MatrixXd::Zero(s, s);
    for (int i = 0; i < s; ++i) {
      Gi(i, i) = 1.0 / gamma;
      for (int j = 0; j < i; ++j) {
        Gi(i, j) = -c[i][j];
        Am(i, j) = a[i][j];
      }
    }
    const Eigen::MatrixXd G = Gi.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(s, s));
    const Eigen::MatrixXd Al = Am * G;
    for (int i = 0; i < s; ++i) {
      alpha[i] = Al.row(i).sum();
      gsum[i] = G.row(i).sum();
    }
  }
};

// ROS3P (Lang & Verwer, BIT 41 (2001) 731-738, Table 1, given there in the transformed form):
// order 3, 3 stages (2 evaluations of f: a_3j = a_2j), A-stable with R(inf) = -0.73, no order
// reduction for parabolic problems; an exact Jacobian is required (not a W-method).
inline RosTableau ros3p_tableau() {
  RosTableau t;
  t.name = "ros3p";
  t.s = 3;
  t.order = 3;
  t.gamma = 7.886751345948129e-01;  // 1/2 + sqrt(3)/6
  t.a[1][0] = t.a[2][0] = 1.267949192431123;
  t.c[1][0] = -1.607695154586736;
  t.c[2][0] = -3.464101615137755;
  t.c[2][1] = -1.732050807568877;
  const double m[3] = {2.0, 5.773502691896258e-01, 4.226497308103742e-01};
  const double mh[3] = {2.113248654051871, 1.0, 4.226497308103742e-01};
  for (int i = 0; i < 3; ++i) {
    t.m[i] = m[i];
    t.e[i] = m[i] - mh[i];
  }
  t.finish();
  return t;
}

// ROS34PW2 (Rang & Angermann, BIT 45 (2005) 761-787, Table 4.2 ("ROS34PW2"), given in the
// (alpha_ij, gamma_ij, b, b^) form): order 3, 4 stages, L-stable, stiffly accurate, a W-method
// (order 3 with any approximation of J; here J is exact), embedded order 2. Converted once to the
// transformed form: Gamma = (gamma_ij) with gamma on the diagonal, A = alpha Gamma^-1,
// C = diag(1/gamma) - Gamma^-1, m = b Gamma^-1, m^ = b^ Gamma^-1.
inline RosTableau ros34pw2_tableau() {
  const double g = 4.3586652150845900e-01;
  const double alpha[4][4] = {{0, 0, 0, 0},
                              {8.7173304301691801e-01, 0, 0, 0},
                              {8.4457060015369423e-01, -1.1299064236484185e-01, 0, 0},
                              {0, 0, 1, 0}};
  const double gam[4][4] = {{g, 0, 0, 0},
                            {-8.7173304301691801e-01, g, 0, 0},
                            {-9.0338057013044082e-01, 5.4180672388095326e-02, g, 0},
                            {2.4212380706095346e-01, -1.2232505839045147, 5.4526025533510214e-01, g}};
  const double b[4] = {2.4212380706095346e-01, -1.2232505839045147, 1.5452602553351020,
                       4.3586652150845900e-01};
  const double bh[4] = {3.7810903145819369e-01, -9.6042292212423178e-02, 0.5, 2.1793326075422950e-01};
  Eigen::Matrix4d G, Al;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      G(i, j) = gam[i][j];
      Al(i, j) = alpha[i][j];
    }
  const Eigen::Matrix4d Gi = G.triangularView<Eigen::Lower>().solve(Eigen::Matrix4d::Identity());
  const Eigen::Matrix4d Am = Al * Gi;
  const Eigen::RowVector4d m = Eigen::Map<const Eigen::RowVector4d>(b) * Gi;
  const Eigen::RowVector4d mh = Eigen::Map<const Eigen::RowVector4d>(bh) * Gi;
  RosTableau t;
  t.name = "ros34pw2";
  t.s = 4;
  t.order = 3;
  t.gamma = g;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < i; ++j) {
      t.a[i][j] = Am(i, j);
      t.c[i][j] = -Gi(i, j);  // the diagonal of diag(1/gamma) - Gamma^-1 is 0
    }
    t.m[i] = m[i];
    t.e[i] = m[i] - mh[i];
  }
  t.finish();
  return t;
}

// RODAS4 (Hairer & Wanner, Solving ODEs II, 2nd ed., IV.7, Table 7.4 (coefficients of "RODAS");
// the values of their code rodas.f, METH = 1, given there in this transformed form): order 4,
// 6 stages (6 evaluations of f), L-stable, stiffly accurate: y+ is the argument of a seventh
// stage, y + sum_j<6 a_6j U_j + U_6 with a_6j = a_5j (j < 5), a_65 = 1, and the embedded
// order-3 solution is stage 6's argument, so the error estimate is U_6 alone. The
// non-autonomous terms (alpha_i, gamma_i, for turing.geometry = "linear") come from
// RosTableau::finish: 0, 0.386, 0.21, 0.63, 1, 1 and 0.25, -0.1043, 0.1035, -0.0362, 0, 0, rodas.f's
// C2-C4 and D1-D4 (tested in Turing.LinearGeometryInTimeKeepsTheOrders through the orders).
inline RosTableau rodas4_tableau() {
  RosTableau t;
  t.name = "rodas4";
  t.s = 6;
  t.order = 4;
  t.gamma = 0.25;
  const double a5[4] = {1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950};
  t.a[1][0] = 1.544;
  t.a[2][0] = 0.9466785280815826;
  t.a[2][1] = 0.2557011698983284;
  t.a[3][0] = 3.314825187068521;
  t.a[3][1] = 2.896124015972201;
  t.a[3][2] = 0.9986419139977817;
  for (int j = 0; j < 4; ++j) t.a[4][j] = t.a[5][j] = a5[j];
  t.a[5][4] = 1.0;
  t.c[1][0] = -5.6688;
  t.c[2][0] = -2.430093356833875;
  t.c[2][1] = -0.2063599157091915;
  t.c[3][0] = -0.1073529058151375;
  t.c[3][1] = -9.594562251023355;
  t.c[3][2] = -20.47028614809616;
  t.c[4][0] = 7.496443313967647;
  t.c[4][1] = -10.24680431464352;
  t.c[4][2] = -33.99990352819905;
  t.c[4][3] = 11.70890893206160;
  t.c[5][0] = 8.083246795921522;
  t.c[5][1] = -7.981132988064893;
  t.c[5][2] = -31.52159432874371;
  t.c[5][3] = 16.31930543123136;
  t.c[5][4] = -6.058818238834054;
  for (int j = 0; j < 4; ++j) t.m[j] = a5[j];
  t.m[4] = t.m[5] = 1.0;
  t.e[5] = 1.0;  // m - m^: the embedded solution leaves out U_6
  t.finish();
  return t;
}

// --- "ros2" --------------------------------------------------------------------------------------
// "ros2": Rosenbrock ROS2 (Verwer et al. 1999) on the whole system, with step control ----
// (I - g h J) k1 = f(y),  (I - g h J) k2 = f(y + h k1) - 2 k1,  y+ = y + 3/2 h k1 + 1/2 h k2,
// g = 1 + 1/sqrt 2: second order, L-stable, two linear solves per step; J = the exact Jacobian of
// transport + reactions. Error estimate y+ - (y + h k1) = h/2 (k1 + k2) (the embedded
// linearly implicit Euler), max norm scaled by tol (|m| + v). Steps that leave the law's
// domain or make m negative are rejected. Fixed points are exactly the ODE's steady states.
class Ros2Integrator final : public ChemIntegrator {
 public:
  // kind: ros2 (its own two-stage code), or ros3p / ros34pw2 / rodas4 (the tableau's stages)
  Ros2Integrator(Core& core, Integrator kind) : C(core), kind_(kind) {
    if (kind == Integrator::Ros3p) tab_ = ros3p_tableau();
    if (kind == Integrator::Ros34pw2) tab_ = ros34pw2_tableau();
    if (kind == Integrator::Rodas4) tab_ = rodas4_tableau();
    order_ = kind == Integrator::Ros2 ? 2 : tab_.order;
  }
  Integrator kind() const override { return kind_; }
  void advance(Tissue& t, const Geometry& g, double duration, double h, Stats& st) override;

 private:
  using Lu = Eigen::SparseLU<Eigen::SparseMatrix<double>>;
  using Ilu = Eigen::IncompleteLUT<double>;
  enum class Prec { Jacobi, Ilu, Lu };
  // The factorisations the linear solves of A = I - c J use, and when they were made. "direct":
  // the sparse LU of every A. "iterative": the incomplete LU, made at some A of this advance call
  // and kept (frozen) while BiCGSTAB converges with it in a few iterations; the sparse LU only
  // when that fails. The orderings (symbolic analyses) live while the topology does.
  struct Factors {
    std::unique_ptr<Lu> lu;
    std::unique_ptr<Ilu> ilu;
    std::uint64_t topo = std::numeric_limits<std::uint64_t>::max();
    int cells = -1;
    long lu_assembly = -1;   // the assembly the LU was made from (== assembly_: the current A)
    long ilu_assembly = -1;  // the same for the ILU; -1: none in this call
    double ilu_c = 0;        // the c of the A the ILU was made from
    bool refactor = false;   // the last solve with the ILU was slow: refactor at the next A
    bool strong = false;     // even a fresh ILU was slow: more fill from the next one on
    double c_slow = std::numeric_limits<double>::infinity();  // block-Jacobi was slow at this c
    // A call's start: no factors of this call (the orderings stay), the given fill and slow mark.
    void start(bool strong_fill, double slow_c) {
      ilu_assembly = lu_assembly = -1;
      refactor = false;
      strong = strong_fill;
      c_slow = slow_c;
    }
  };
  Core& C;
  Integrator kind_;
  RosTableau tab_;  // ros3p, ros34pw2, rodas4
  int order_ = 2;
  std::vector<Eigen::MatrixXd> U_;  // the tableau's stages
  Eigen::MatrixXd est_;             // their error estimate sum e_i U_i
  Factors main_, sample_;  // the step's; the error sample's own (so sampling leaves the run unchanged)
  Factors* S_ = &main_;
  std::uint64_t topo_ = 0;
  double c_ = 0;       // the c of the current A
  long assembly_ = 0;  // counts assemble() calls
  Eigen::MatrixXd k1, k2, ytmp, ftmp, jr;
  Eigen::SparseMatrix<double, Eigen::RowMajor> A;  // row-major: the products gather per row
  Eigen::SparseMatrix<double> A_col;               // A for the sparse LU
  Eigen::MatrixXd y_before;

  // Block-Jacobi BiCGSTAB: a solve that needs more than kJacobiSlowIts marks its c as slow (the
  // ILU is cheaper from there), one that needs more than kJacobiMaxIts gives up. ILU: refactored
  // at the next A after a solve that needed more than kRefactorIts, or when c moved by more than
  // kIluRange from the factored one. (Costs on the 4000-cell Fig 8 tissue, docs/turing.md: a
  // block-Jacobi iteration 0.2 ms, an ILU iteration ~0.8 ms, an ILU ~20 ms, a sparse LU ~120 ms.)
  static constexpr int kJacobiSlowIts = 30, kJacobiMaxIts = 100, kIluMaxIts = 100, kRefactorIts = 15;
  static constexpr double kIluRange = 3;

  void full_rate(const Eigen::MatrixXd& m, const Eigen::VectorXd& v, Eigen::MatrixXd& out) {
    C.concentrations(m, v);
    C.reactions(v, out);
    C.transport_rate(C.rho, out);
  }
  bool admissible(const Eigen::MatrixXd& m, const Eigen::VectorXd& v) {
    std::vector<double> r(C.ns);
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      for (int s = 0; s < C.ns; ++s) {
        const double x = m(s, j);
        if (!std::isfinite(x) || x < 0) return false;
        r[s] = x / v[j];
      }
      if (!C.law->domain_problem(r.data()).empty()) return false;
    }
    return true;
  }
  // Where each term of A = I - c J goes in A's row-major storage. The pattern and the transport
  // entries' places depend on the faces only (frozen while the geometry is: a coupling interval),
  // so they are found once per geometry instead of sorting ~10^5 triplets per assembly. The terms
  // are summed into each slot in the order Eigen's setFromTriplets summed the triplets list that
  // the assembly built before (the cell blocks, then the faces in order: aa, bb, ab, ba per
  // species), so A is bit-identical to that.
  struct Plan {
    long geometry = -1;      // Core::geometry_version it was made for
    std::vector<int> block;  // cell j's block entry (a, b): slot block[j nb + a ns + b]
    std::vector<int> face;   // face i, species sp: slots of aa, bb, ab, ba at 4 (i ns + sp) (-1: none)
    // The products' form of the transport part: cell j's neighbours k (one entry per face, in
    // the cell's face order) with s / v_k, so (A x)_(j,sp) = (B_j x_j)_sp - c mu_sp sum s x_(k,sp) / v_k
    // (B_j: the 2x2 diagonal block, with the transport diagonal).
    std::vector<int> nbr_ptr, nbr_cell;
    std::vector<double> nbr_g;
    long weights = -1;  // Core::weights_version nbr_g was computed at
  } plan_;
  // nbr_g again from the current faces.s and v (turing.geometry = "linear": the areas and volumes
  // change within a call; the pattern does not).
  void refresh_weights(const Eigen::VectorXd& v) {
    const FaceList& fl = C.faces;
    for (std::size_t e = 0; e < fl.cell_entry.size(); ++e)
      plan_.nbr_g[e] = fl.s[static_cast<std::size_t>(fl.cell_entry[e] / 2)] / v[plan_.nbr_cell[e]];
    plan_.weights = C.weights_version;
  }
  void make_plan(const Eigen::VectorXd& v) {
    const Eigen::Index nc = C.rho.cols(), n = C.ns * nc;
    const int nb = C.ns * C.ns;
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<std::size_t>(nb * nc + 4 * C.ns * C.faces.s.size()));
    for (Eigen::Index j = 0; j < nc; ++j)
      for (int a = 0; a < C.ns; ++a)
        for (int b = 0; b < C.ns; ++b)
          trip.emplace_back(static_cast<int>(j * C.ns + a), static_cast<int>(j * C.ns + b), 1.0);
    // ("linear": the end areas, all > 0; faces.s may be a start area 0 of a face that is new)
    auto planned = [&](std::size_t i, int sp) { return C.mu[sp] * (C.linear ? C.s1[i] : C.faces.s[i]) != 0; };
    for (std::size_t i = 0; i < C.faces.s.size(); ++i)
      for (int sp = 0; sp < C.ns; ++sp) {
        if (!planned(i, sp)) continue;
        const int a = C.faces.a[i] * C.ns + sp, b = C.faces.b[i] * C.ns + sp;
        for (const auto& [r, c] : std::initializer_list<std::pair<int, int>>{{a, a}, {b, b}, {a, b}, {b, a}})
          trip.emplace_back(r, c, 1.0);
      }
    A.resize(n, n);
    A.setFromTriplets(trip.begin(), trip.end());
    A.makeCompressed();
    const int* outer = A.outerIndexPtr();
    const int* inner = A.innerIndexPtr();
    auto slot = [&](int r, int c) {
      return static_cast<int>(std::lower_bound(inner + outer[r], inner + outer[r + 1], c) - inner);
    };
    plan_.block.resize(static_cast<std::size_t>(nb * nc));
    for (std::size_t k = 0; k < plan_.block.size(); ++k) plan_.block[k] = slot(trip[k].row(), trip[k].col());
    plan_.face.assign(4 * static_cast<std::size_t>(C.ns) * C.faces.s.size(), -1);
    std::size_t k = plan_.block.size();
    for (std::size_t i = 0; i < C.faces.s.size(); ++i)
      for (int sp = 0; sp < C.ns; ++sp)
        if (planned(i, sp))
          for (int e = 0; e < 4; ++e, ++k)
            plan_.face[4 * (i * C.ns + sp) + e] = slot(trip[k].row(), trip[k].col());
    const FaceList& fl = C.faces;
    plan_.nbr_ptr = fl.cell_ptr;
    plan_.nbr_cell.resize(fl.cell_entry.size());
    plan_.nbr_g.resize(fl.cell_entry.size());
    for (std::size_t e = 0; e < fl.cell_entry.size(); ++e) {
      const int f = fl.cell_entry[e] / 2;
      const int other =
          fl.cell_entry[e] % 2 ? fl.a[static_cast<std::size_t>(f)] : fl.b[static_cast<std::size_t>(f)];
      plan_.nbr_cell[e] = other;
      plan_.nbr_g[e] = fl.s[static_cast<std::size_t>(f)] / v[other];
    }
    plan_.geometry = C.geometry_version;
    plan_.weights = C.weights_version;
  }
  // A = I - c J at the state m (concentrations in rho already), and its block-Jacobi inverse.
  void assemble(const Eigen::VectorXd& v, double c) {
    if (plan_.geometry != C.geometry_version || A.rows() != C.ns * C.rho.cols())
      make_plan(v);
    else if (plan_.weights != C.weights_version)
      refresh_weights(v);
    const Eigen::Index nc = C.rho.cols();
    const int nb = C.ns * C.ns;
    double* val = A.valuePtr();
    std::fill(val, val + A.nonZeros(), 0.0);
    jr.resize(nb, nc);
    C.per_cell(nc, [&](Eigen::Index j) {
      C.law->jacobian(C.rho.col(j).data(), jr.col(j).data());  // d(v R(m/v))/dm = J_R(rho)
      for (int a = 0; a < C.ns; ++a)
        for (int b = 0; b < C.ns; ++b)
          val[plan_.block[static_cast<std::size_t>(j * nb + a * C.ns + b)]] =
              (a == b ? 1.0 : 0.0) - c * jr(a * C.ns + b, j);
    });
    const int* fs = plan_.face.data();
    for (std::size_t i = 0; i < C.faces.s.size(); ++i) {
      const int a = C.faces.a[i], b = C.faces.b[i];
      for (int sp = 0; sp < C.ns; ++sp, fs += 4) {
        if (fs[0] < 0) continue;
        // (w == 0 here only if c mu s underflows: then a structural zero where the triplets had none)
        const double w = c * C.mu[sp] * C.faces.s[i];
        val[fs[0]] += w / v[a];
        val[fs[1]] += w / v[b];
        val[fs[2]] += -w / v[b];
        val[fs[3]] += -w / v[a];
      }
    }
    c_ = c;
    ++assembly_;
    if (C.p.linear_solver != LinearSolver::Direct) {
      cmu_.resize(static_cast<std::size_t>(C.ns));
      for (int sp = 0; sp < C.ns; ++sp) cmu_[static_cast<std::size_t>(sp)] = c * C.mu[sp];
      block_jacobi();
    }
  }
  Eigen::MatrixXd blocks_;   // (ns*ns) x nc: A's diagonal blocks, row-major (block_jacobi; the products)
  std::vector<double> cmu_;  // c mu_sp

  // Inverses of the ns x ns diagonal blocks of A (one per cell): the BiCGSTAB preconditioner.
  // (A species-wise sparse Cholesky of the transport part was tried instead: 35 iterations per
  // solve and 3x slower on a 500-cell vesicle at gamma = 1, because it leaves out the reaction
  // coupling, which is O(c gamma) and large at the long steps of a steady pattern.)
  // Gathers A's diagonal blocks into blocks_ (for the products) and their inverses into bj.
  Eigen::MatrixXd bj;  // (ns*ns) x nc, row-major blocks
  void block_jacobi() {
    const Eigen::Index nc = A.rows() / C.ns;
    const int nb = C.ns * C.ns;
    blocks_.resize(nb, nc);
    bj.resize(nb, nc);
    const double* val = A.valuePtr();
    mech::parallel_range_balanced(static_cast<int>(nc), C.p.threads, [&](int j0, int j1) {
      Eigen::MatrixXd blk, inv;
      for (int j = j0; j < j1; ++j) {
        double* D = blocks_.col(j).data();
        for (int e = 0; e < nb; ++e) D[e] = val[plan_.block[static_cast<std::size_t>(j * nb + e)]];
        double* B = bj.col(j).data();
        std::copy(D, D + nb, B);
        if (C.ns == 2) {
          inverse2(B);
          continue;
        }
        blk = Eigen::Map<const Eigen::MatrixXd>(B, C.ns, C.ns).transpose();
        inv = blk.inverse();
        Eigen::Map<Eigen::MatrixXd>(B, C.ns, C.ns) = inv.transpose();
      }
    });
  }
  // The inverse of the row-major 2x2 matrix m, in place: the arithmetic of Eigen's dynamic-size
  // inverse (partial-pivoting LU, then the unit-lower and upper triangular solves of the permuted
  // identity, multiplying by reciprocal pivots) written out, so bit-identical to
  // Eigen::MatrixXd::inverse() (checked on 2e6 random matrices) without its per-cell heap
  // allocations and generic kernels (~6 % of a gamma = 100 run).
  static void inverse2(double* m) {
    double a00 = m[0], a01 = m[1], a10 = m[2], a11 = m[3];
    double r0 = 1, r1 = 0, s0 = 0, s1 = 1;  // the rows of P I
    if (std::abs(a10) > std::abs(a00)) {
      std::swap(a00, a10);
      std::swap(a01, a11);
      std::swap(r0, s0);
      std::swap(r1, s1);
    }
    const double l = a00 != 0 ? a10 / a00 : a10;
    const double u11 = a11 - l * a01;
    s0 = s0 - r0 * l;
    s1 = s1 - r1 * l;
    const double iu = 1.0 / u11, ia = 1.0 / a00;
    s0 *= iu;
    s1 *= iu;
    r0 = (r0 - s0 * a01) * ia;
    r1 = (r1 - s1 * a01) * ia;
    m[0] = r0;
    m[1] = r1;
    m[2] = s0;
    m[3] = s1;
  }
  // z = M^-1 r: the block-Jacobi inverse, the ILU's or the sparse LU's solve.
  void precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z, Prec m) const {
    if (m == Prec::Lu) {
      z = S_->lu->solve(r);
      return;
    }
    if (m == Prec::Ilu) {
      z = S_->ilu->solve(r);
      return;
    }
    z.resize(r.size());
    if (C.ns == 2) {  // the common case, unrolled (the same sums in the same order)
      const double* B = bj.data();
      const double* x = r.data();
      double* y = z.data();
      mech::parallel_range_balanced(static_cast<int>(bj.cols()), C.p.threads, [&](int j0, int j1) {
        for (int j = j0; j < j1; ++j) {
          const double* b = B + 4 * j;
          const double x0 = x[2 * j], x1 = x[2 * j + 1];
          y[2 * j] = 0 + b[0] * x0 + b[1] * x1;
          y[2 * j + 1] = 0 + b[2] * x0 + b[3] * x1;
        }
      });
      return;
    }
    C.per_cell(bj.cols(), [&](Eigen::Index j) {
      for (int a = 0; a < C.ns; ++a) {
        double acc = 0;
        for (int b = 0; b < C.ns; ++b) acc += bj(a * C.ns + b, j) * r[j * C.ns + b];
        z[j * C.ns + a] = acc;
      }
    });
  }
  // Makes the sparse LU (lu) or the ILU of the current A in S_, keeping the orderings while the
  // topology does; false when the LU finds A singular.
  bool factor(bool lu) {
    Factors& F = *S_;
    const int nc = static_cast<int>(A.rows() / C.ns);
    if (F.topo != topo_ || F.cells != nc) {
      F.lu.reset();
      F.ilu.reset();
      F.topo = topo_;
      F.cells = nc;
    }
    ++C.ros_factorizations;
    if (!lu) {
      if (!F.ilu) {
        F.ilu = std::make_unique<Ilu>();
        F.ilu->analyzePattern(A);  // the ordering: from the pattern only
      }
      // measured on the 4000-cell Fig 8 growth tissue: 4-7 iterations from c = 1e-3 to 10 with
      // fill 10, drop 1e-3; the steady 2000-cell chi = 0.1 pattern at its longest steps needed
      // 20-90, and 2x fewer with fill 20, drop 1e-4 (which costs ~15 % more where it is not needed)
      F.ilu->setDroptol(F.strong ? 1e-4 : 1e-3);
      F.ilu->setFillfactor(F.strong ? 20 : 10);
      F.ilu->factorize(A);
      F.ilu_assembly = assembly_;
      F.ilu_c = c_;
      F.refactor = false;
      return true;
    }
    A_col = A;
    if (!F.lu) {
      F.lu = std::make_unique<Lu>();
      F.lu->analyzePattern(A_col);
    }
    F.lu->factorize(A_col);
    F.lu_assembly = assembly_;
    return F.lu->info() == Eigen::Success;
  }

  // y = A x from the diagonal blocks and the neighbour lists (the cells on p.threads threads,
  // each cell one serial sum: the same y on any count). A's stored entries are the same terms
  // (B_j, and -c mu s / v_k off the diagonal); this form reads ~2x less memory than the CSR.
  void product(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
    y.resize(A.rows());
    const int ns = C.ns, nb = ns * ns;
    const int nc = static_cast<int>(blocks_.cols());
    const int* ptr = plan_.nbr_ptr.data();
    const int* cell = plan_.nbr_cell.data();
    const double* g = plan_.nbr_g.data();
    const double* B = blocks_.data();
    const double* xs = x.data();
    double* ys = y.data();
    if (ns == 2) {
      const double c0 = cmu_[0], c1 = cmu_[1];
      mech::parallel_range_balanced(nc, C.p.threads, [&](int j0, int j1) {
        for (int j = j0; j < j1; ++j) {
          double t0 = 0, t1 = 0;
          for (int e = ptr[j]; e < ptr[j + 1]; ++e) {
            const double* xk = xs + 2 * cell[e];
            t0 += g[e] * xk[0];
            t1 += g[e] * xk[1];
          }
          const double* b = B + 4 * j;
          const double x0 = xs[2 * j], x1 = xs[2 * j + 1];
          ys[2 * j] = b[0] * x0 + b[1] * x1 - c0 * t0;
          ys[2 * j + 1] = b[2] * x0 + b[3] * x1 - c1 * t1;
        }
      });
      return;
    }
    mech::parallel_range_balanced(nc, C.p.threads, [&](int j0, int j1) {
      std::vector<double> t(static_cast<std::size_t>(ns));
      for (int j = j0; j < j1; ++j) {
        std::fill(t.begin(), t.end(), 0.0);
        for (int e = ptr[j]; e < ptr[j + 1]; ++e)
          for (int sp = 0; sp < ns; ++sp) t[sp] += g[e] * xs[ns * cell[e] + sp];
        const double* b = B + nb * j;
        for (int a = 0; a < ns; ++a) {
          double acc = 0;
          for (int bb = 0; bb < ns; ++bb) acc += b[a * ns + bb] * xs[ns * j + bb];
          ys[ns * j + a] = acc - cmu_[static_cast<std::size_t>(a)] * t[static_cast<std::size_t>(a)];
        }
      }
    });
  }
  // Right-preconditioned BiCGSTAB on A x = b to |r| <= eta |b| from x = M^-1 b (eta: the
  // stage solve tolerance, Params::stage_solve_tolerance); returns the iterations, or -1 when it
  // did not converge within maxit.
  Eigen::VectorXd bi_x, bi_r, bi_rhat, bi_p, bi_v, bi_s, bi_t, bi_ph, bi_sh;
  int bicgstab(const Eigen::VectorXd& b, Prec m, int maxit) {
    const double stop = C.p.stage_solve_tolerance() * b.norm();
    precondition(b, bi_x, m);  // initial guess: the preconditioner's solution
    product(bi_x, bi_t);
    bi_r = b - bi_t;
    bi_rhat = bi_r;
    double rho_old = 1, alpha = 1, omega = 1;
    bi_v = Eigen::VectorXd::Zero(b.size());
    bi_p = bi_v;
    int it = 0;
    for (; it < maxit && bi_r.norm() > stop; ++it) {
      const double rho_new = bi_rhat.dot(bi_r);
      if (rho_new == 0) break;
      const double beta = (rho_new / rho_old) * (alpha / omega);
      bi_p = bi_r + beta * (bi_p - omega * bi_v);
      precondition(bi_p, bi_ph, m);
      product(bi_ph, bi_v);
      alpha = rho_new / bi_rhat.dot(bi_v);
      bi_s = bi_r - alpha * bi_v;
      if (bi_s.norm() <= stop) {
        bi_x += alpha * bi_ph;
        bi_r = bi_s;
        ++it;
        break;
      }
      precondition(bi_s, bi_sh, m);
      product(bi_sh, bi_t);
      const double tt = bi_t.squaredNorm();
      omega = tt > 0 ? bi_t.dot(bi_s) / tt : 0;
      bi_x += alpha * bi_ph + omega * bi_sh;
      bi_r = bi_s - omega * bi_t;
      rho_old = rho_new;
      if (omega == 0) break;
    }
    C.cg_iterations += it;
    return bi_r.norm() <= stop && bi_x.allFinite() ? it : -1;
  }
  // Solves A x = b. "direct": the sparse LU of this A. "iterative": BiCGSTAB preconditioned by
  // the 2x2 block-Jacobi inverse (cheap at short steps) until a solve needed more than
  // kJacobiSlowIts iterations at some c; from 1/2 of that c on (stiff transport at long steps),
  // by the ILU of an A of this call with c within kIluRange (A - M = (c_M - c) J, so M^-1 A stays
  // near I); by this A's sparse LU when even a fresh ILU fails. Every solve goes to
  // |r| <= eta |b| (1e-8 at step_tolerance 1e-5: docs/turing.md "Stage solve tolerance"), so the
  // preconditioner changes the result only below that. False when it fails.
  bool linsolve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
    Factors& F = *S_;
    if (C.p.linear_solver == LinearSolver::Direct) {
      if (F.lu_assembly != assembly_ && !factor(true)) return false;
      x = F.lu->solve(b);
      return F.lu->info() == Eigen::Success;
    }
    if (b.norm() == 0) {
      x.setZero(b.size());
      return true;
    }
    if (c_ < 0.5 * F.c_slow) {
      const int it = bicgstab(b, Prec::Jacobi, kJacobiMaxIts);
      if (it < 0 || it > kJacobiSlowIts) F.c_slow = std::min(F.c_slow, c_);
      if (it >= 0) {
        x = bi_x;
        return true;
      }
    }
    const bool near = F.ilu_assembly >= 0 && c_ >= F.ilu_c / kIluRange && c_ <= kIluRange * F.ilu_c;
    if ((!near || F.refactor) && F.ilu_assembly != assembly_) factor(false);
    int it = bicgstab(b, Prec::Ilu, kIluMaxIts);
    if (it < 0 && F.ilu_assembly != assembly_) {  // the frozen ILU was too far off: this A's
      factor(false);
      it = bicgstab(b, Prec::Ilu, kIluMaxIts);
    }
    if (it > kRefactorIts) {
      F.refactor = true;
      if (F.ilu_assembly == assembly_) F.strong = true;  // not stale, weak
    }
    if (it < 0) {  // even this A's ILU failed: its sparse LU
      if (!factor(true)) return false;
      it = bicgstab(b, Prec::Lu, kIluMaxIts);
    }
    x = bi_x;
    return it >= 0;
  }
  // out (ns x cells) = A^-1 rhs (ns x cells, column-major: the unknown order of A).
  Eigen::VectorXd lin_b, lin_x;
  bool linsolve_into(const Eigen::MatrixXd& rhs, Eigen::MatrixXd& out) {
    lin_b = Eigen::Map<const Eigen::VectorXd>(rhs.data(), rhs.size());
    if (!linsolve(lin_b, lin_x)) return false;
    out.resize(rhs.rows(), rhs.cols());
    Eigen::Map<Eigen::VectorXd>(out.data(), rhs.size()) = lin_x;
    return true;
  }
  // One ROS2 step of size hs from y (no step control) into out; false when a solve fails or the
  // result is inadmissible. For the error samples; uses the step's work arrays.
  bool ros2_trial(const Eigen::MatrixXd& y, const Eigen::VectorXd& v, double hs, Eigen::MatrixXd& out) {
    const double g = 1 + 1 / std::sqrt(2.0);
    C.concentrations(y, v);
    assemble(v, g * hs);
    C.reactions(v, ftmp);
    C.transport_rate(C.rho, ftmp);
    if (!linsolve_into(ftmp, k1)) return false;
    out = y + hs * k1;
    if (!admissible(out, v)) return false;
    full_rate(out, v, ftmp);
    ftmp -= 2 * k1;
    if (!linsolve_into(ftmp, k2)) return false;
    out = y + (1.5 * hs) * k1 + (0.5 * hs) * k2;
    return admissible(out, v);
  }

  // One step of the tableau of size hs from y (no step control) into out, its error estimate
  // sum e_i U_i into est_; false when a solve fails or a stage or the result is inadmissible.
  // turing.geometry = "linear": the step starts at call time t0_ (the sample's half steps at
  // theirs), and the volumes and areas of each evaluation are those of its stage time.
  bool tableau_trial(const Eigen::MatrixXd& y, const Eigen::VectorXd& v, double hs, Eigen::MatrixXd& out) {
    const RosTableau& T = tab_;
    const double c = T.gamma * hs;
    const bool lin = C.linear;
    U_.resize(static_cast<std::size_t>(T.s));
    if (lin) C.geometry_at(t0_, vt_);
    const Eigen::VectorXd& v0 = lin ? vt_ : v;
    C.concentrations(y, v0);
    assemble(v0, c);
    C.reactions(v0, ftmp);
    C.transport_rate(C.rho, ftmp);
    if (lin) time_derivative(v0, ft_);
    for (int i = 0; i < T.s; ++i) {
      if (i > 0 && (T.new_f[i] || (lin && T.alpha[i] != T.alpha[i - 1]))) {
        out = y;
        for (int j = 0; j < i; ++j)
          if (T.a[i][j] != 0) out += T.a[i][j] * U_[j];
        if (lin) C.geometry_at(t0_ + T.alpha[i] * hs, vs_);
        const Eigen::VectorXd& vi = lin ? vs_ : v;
        if (!admissible(out, vi)) return false;
        full_rate(out, vi, ftmp);
      }
      k1 = c * ftmp;  // the right-hand side
      for (int j = 0; j < i; ++j)
        if (T.c[i][j] != 0) k1 += (T.gamma * T.c[i][j]) * U_[j];
      if (lin && T.gsum[i] != 0) k1 += (c * T.gsum[i] * hs) * ft_;
      if (!linsolve_into(k1, U_[i])) return false;
    }
    out = y;
    est_.setZero(y.rows(), y.cols());
    for (int i = 0; i < T.s; ++i) {
      out += T.m[i] * U_[i];
      est_ += T.e[i] * U_[i];
    }
    if (lin) C.geometry_at(t0_ + hs, vs_);
    return admissible(out, lin ? vs_ : v);
  }
  double t0_ = 0;                    // the current step's start, call time ("linear")
  Eigen::VectorXd vt_, vs_;          // the volumes at the step's start and at a stage ("linear")
  Eigen::MatrixXd ft_;               // f_t at the step's start ("linear")
  // f_t at fixed m, with rho = C.rho = m / v(t) and faces.s = s(t) (geometry_at(t)): from
  // d/dt [v R(m/v)] = vdot (R(rho) - J_R(rho) rho) and the transport's mu sum sdot (rho_k - rho_j)
  // + mu sum s (rhodot_k - rhodot_j), rhodot = -rho vdot / v. J_R(rho): jr, which assemble()
  // just evaluated at this rho.
  void time_derivative(const Eigen::VectorXd& v, Eigen::MatrixXd& out) {
    const int ns = C.ns;
    const Eigen::Index nc = C.rho.cols();
    out.resize(ns, nc);
    Eigen::MatrixXd rhodot(ns, nc);
    C.per_cell(nc, [&](Eigen::Index j) {
      thread_local std::vector<double> r;
      r.resize(static_cast<std::size_t>(ns));
      C.law->rates(C.rho.col(j).data(), r.data());
      const double* jac = jr.col(j).data();
      for (int a = 0; a < ns; ++a) {
        double jrho = 0;
        for (int b = 0; b < ns; ++b) jrho += jac[a * ns + b] * C.rho(b, j);
        out(a, j) = C.vdot[j] * (r[a] - jrho);
        rhodot(a, j) = -C.rho(a, j) * C.vdot[j] / v[j];
      }
    });
    add_transport(C.faces, rhodot, C.mu, out, C.p.threads);
    std::swap(C.faces.s, C.sdot);  // the transport with the areas' rate (the same faces)
    add_transport(C.faces, C.rho, C.mu, out, C.p.threads);
    std::swap(C.faces.s, C.sdot);
  }
  bool trial(const Eigen::MatrixXd& y, const Eigen::VectorXd& v, double hs, Eigen::MatrixXd& out) {
    return kind_ == Integrator::Ros2 ? ros2_trial(y, v, hs, out) : tableau_trial(y, v, hs, out);
  }
  // The step factor 0.8 err^(-1/order) of the controller (the embedded estimate is O(h^order)).
  double step_factor(double err) const {
    return order_ == 2 ? 0.8 / std::sqrt(err) : order_ == 3 ? 0.8 / std::cbrt(err) : 0.8 * std::pow(err, -0.25);
  }

  // One attempt of a step hs from m into ytmp. False when a solve fails or a stage is
  // inadmissible; else err = the weighted RMS local error (as in CVODE / Hairer-Wanner: per
  // entry relative to tol (|m| + v); positivity is guarded separately by rejecting inadmissible
  // steps) and step_err = the max local error in concentration units.
  bool attempt(const Eigen::MatrixXd& m, const Eigen::VectorXd& v, double hs, double& err, double& step_err) {
    const double tol = C.p.step_tolerance;
    if (!trial(m, v, hs, ytmp)) return false;
    const bool two = kind_ == Integrator::Ros2;
    const Eigen::Index nc = m.cols(), n = C.ns * nc;
    err = 0;
    step_err = 0;
    for (Eigen::Index j = 0; j < nc; ++j)
      for (int s = 0; s < C.ns; ++s) {
        const double d = two ? 0.5 * hs * (k1(s, j) + k2(s, j)) : est_(s, j);
        const double e = d / (tol * (std::abs(m(s, j)) + v[j]));
        err += e * e;
        step_err = std::max(step_err, std::abs(d) / v[j]);  // concentration units
      }
    err = std::sqrt(err / static_cast<double>(n));
    return std::isfinite(err);
  }
  // Step doubling on a copy after the accepted step hs from y_before to ytmp: the same step as
  // two halves (Richardson, order 2: the full step's local error is 4/3 |y_h - y_h/2|). The
  // next step reassembles, and the sample solves with its own LU state, so the run is unchanged.
  void sample(const Eigen::VectorXd& v, double hs) {
    const Eigen::MatrixXd y_full = ytmp;
    Eigen::MatrixXd half;
    double e = std::numeric_limits<double>::quiet_NaN();
    // the sample's own LU state (no factors, the step's slow-Jacobi mark): the step's is untouched
    sample_.start(main_.strong, main_.c_slow);
    S_ = &sample_;
    const double ts = t0_;  // "linear": the halves at their own times
    bool ok = trial(y_before, v, 0.5 * hs, half);
    t0_ = ts + 0.5 * hs;
    ok = ok && trial(Eigen::MatrixXd(half), v, 0.5 * hs, half);
    t0_ = ts;
    // Richardson: the full step's local error is 2^p / (2^p - 1) |y_h - y_h/2| for order p
    const double rich = order_ == 2 ? 4.0 / 3.0 : order_ == 3 ? 8.0 / 7.0 : 16.0 / 15.0;
    S_ = &main_;
    if (ok) {
      e = 0;
      for (Eigen::Index j = 0; j < y_full.cols(); ++j)
        for (int s = 0; s < C.ns; ++s) e = std::max(e, rich * std::abs(y_full(s, j) - half(s, j)) / v[j]);
    }
    if (std::isfinite(e)) {
      C.ros_sample_sum += e;
      ++C.ros_samples;
    }
  }
  [[noreturn]] void step_too_small(const Eigen::MatrixXd& m, const Eigen::VectorXd& v,
                                   const std::vector<std::int64_t>& ids, double t) const {
    // name the worst cell
    Eigen::Index worst = 0;
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      if (m.col(j).minCoeff() / v[j] < m.col(worst).minCoeff() / v[worst]) worst = j;
    throw SimulationError(
        "chemistry (" + C.p.integrator.name() + "): the step fell below 1e-14 at t = " + num(C.time + t) +
        "; the state leaves the law's domain (cell id " + std::to_string(ids[worst]) +
        ": m = " + num(m(0, worst)) + (C.ns > 1 ? ", " + num(m(1, worst)) : std::string()) + ")");
  }

  // Advances m by `duration` with adaptive steps capped at hmax; returns the accepted steps.
  // Each call starts without LU factors and slow-Jacobi mark (what a restart from a checkpoint
  // between calls sees, so restarts stay bit-identical); the ordering is kept per topology.
  long ros2(Eigen::MatrixXd& m, const Eigen::VectorXd& v, double duration, double hmax, std::uint64_t topo,
            const std::vector<std::int64_t>& ids, long& rejected) {
    topo_ = topo;
    main_.start(false, std::numeric_limits<double>::infinity());
    double h = C.ros_h > 0 ? C.ros_h : std::min(hmax, 1e-3 / std::max(1.0, C.p.gamma));
    double t = 0, first = 0;  // first: the first full step accepted in this call
    long accepted = 0;
    while (t < duration) {
      // (a remainder below 1e-12 of the call after a step is taken along: no 1e-17 step)
      const bool last = h >= (duration - t) * (1 - 1e-12);
      const double hs = last ? duration - t : h;
      t0_ = t;
      double err = std::numeric_limits<double>::infinity(), step_err = 0;
      const bool ok = attempt(m, v, hs, err, step_err);
      if (ok && err <= 1) {
        if (C.p.error_every > 0 && C.err_steps % C.p.error_every == 0) y_before = m;
        m = ytmp;
        t = last ? duration : t + hs;
        ++accepted;
        if (first == 0 && !last) first = hs;
        C.err_accum += step_err;
        ++C.err_steps;
        if (C.p.error_every > 0 && (C.err_steps - 1) % C.p.error_every == 0) sample(v, hs);
        const double grow = std::min(4.0, step_factor(std::max(err, 1e-8)));
        if (!last || hs >= h) h = std::min(hmax, hs * grow);  // a short final step does not shrink h
      } else {
        ++rejected;
        h = hs * (ok ? std::max(0.2, step_factor(err)) : 0.25);
        if (!(h > 1e-14 * std::max(1.0, duration))) step_too_small(m, v, ids, t);
      }
    }
    // ros3p, ros34pw2: the next call starts from this call's first accepted step (if smaller). A
    // call (coupling interval) starts on a new geometry with a fast transient of the stiff modes,
    // which the order-2 embedded estimates (R^(inf) != 0) see at almost any step: from the carried
    // end-of-interval step ros34pw2 took ~6 rejections per interval (0.05, gamma = 100). ros2 keeps
    // its carried step (its trajectory unchanged). Restart-exact: this is the checkpointed step.
    C.ros_h = kind_ != Integrator::Ros2 && first > 0 && !C.linear ? std::min(h, first) : h;
    return accepted;
  }
};

void Ros2Integrator::advance(Tissue& t, const Geometry& g, double duration, double h, Stats& st) {
  const Eigen::VectorXd& v = g.cell_volume;
  Eigen::MatrixXd& m = t.state.m;
  long rejected = 0;
  const long it0 = C.cg_iterations, f0 = C.ros_factorizations;
  st.steps = ros2(m, v, duration, h, t.topology_version, t.state.id, rejected);
  st.factorizations = C.ros_factorizations - f0;
  st.rejected_steps = rejected;
  C.ros_rejected += rejected;
  st.solver_iterations = C.cg_iterations - it0;
  C.total_steps += st.steps;
  C.time += duration;
  st.t = C.time;
  st.dt = duration / static_cast<double>(std::max<long>(1, st.steps));
  st.min_m = m.cols() ? m.minCoeff() : 0;
  C.prepare_range(m, v);
  if (C.p.guards)
    C.guard_state(m, v, t.state.id, st.dt, std::numeric_limits<double>::infinity(), C.time, C.total_steps);
}

}  // namespace

std::unique_ptr<ChemIntegrator> make_integrator(Integrator kind, Core& core) {
  switch (kind) {
    case Integrator::Imex:
      return std::make_unique<ImexIntegrator>(core);
    case Integrator::Imex2:
      return std::make_unique<Imex2Integrator>(core);
    case Integrator::Split:
      return std::make_unique<SplitIntegrator>(core);
    case Integrator::Ros2:
    case Integrator::Ros3p:
    case Integrator::Ros34pw2:
    case Integrator::Rodas4:
      return std::make_unique<Ros2Integrator>(core, kind);
    case Integrator::Euler:
      break;
  }
  return std::make_unique<EulerIntegrator>(core);
}

}  // namespace tv::chem::detail
