#include "src/turing/turing.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include "src/random/random.h"

namespace tv::chem {
namespace {

std::string num(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

void require(bool ok, const std::string& key, const std::string& what, double got) {
  if (!ok) throw InvalidInput("turing." + key + " must be " + what + " (got " + num(got) + ")");
}

// Interior faces as flat (cell a, cell b, area) triples: what every transport loop uses.
struct FaceList {
  std::vector<int> a, b;
  std::vector<double> s;
  void build(const Compiled& c, const Geometry& g) {
    const std::size_t n = c.interior_faces.size();
    a.resize(n);
    b.resize(n);
    s.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const int f = c.interior_faces[i];
      a[i] = c.face_cell0[f];
      b[i] = c.face_cell1[f];
      s[i] = g.face_area[f];
    }
  }
};

// out += -mu L (rho) for each species row (rho = concentrations, nS x nC).
void add_transport(const FaceList& fl, const Eigen::MatrixXd& rho, const std::vector<double>& mu,
                   Eigen::MatrixXd& out) {
  const int ns = static_cast<int>(rho.rows());
  for (std::size_t i = 0; i < fl.s.size(); ++i) {
    const int a = fl.a[i], b = fl.b[i];
    const double s = fl.s[i];
    for (int m = 0; m < ns; ++m) {
      const double flux = mu[m] * s * (rho(m, b) - rho(m, a));  // into a
      out(m, a) += flux;
      out(m, b) -= flux;
    }
  }
}

}  // namespace

const param::Table<Params>& param_table() {
  using namespace param;
  // mean_<species>: bound to init_mean[species] (absent = the law's steady state)
  auto mean = [](const char* key, const char* species, const char* doc) {
    Key<Params> k{key, Value::Real, at_least(0), "N/L^3", doc, {}, {}, nullptr, nullptr, nullptr};
    const std::string s = species;
    k.get = [s](const Params& p) {
      auto it = p.init_mean.find(s);
      return it == p.init_mean.end() ? std::string() : shortest(it->second);
    };
    k.set = [s](Params& p, const Value& v) {
      p.init_mean[s] = v.kind == Value::Integer ? double(v.integer) : v.real;
    };
    k.problem = [s](const Params&) { return std::string(); };  // validate() checks every init_mean entry
    return k;
  };
  static const Table<Params> t = {
      text<Params>("model", &Params::model, "reaction law"),
      real<Params>("chi", &Params::chi, positive(), "1", "spatial characteristic chi = mu_A/mu_I [T]"),
      real<Params>("gamma", &Params::gamma, positive(), "1/T", "reaction rate gamma [T]"),
      real<Params>("phi", &Params::phi, positive(), "L", "inhibitor transport / gamma [T]"),
      real<Params>("rho_u", &Params::rho_u, positive(), "N/L^3", "reference concentration [P]"),
      real<Params>("dt", &Params::dt, positive(), "T", "chemistry step dt_m [T]"),
      choice<Params>("dt_units", &Params::dt_unit, "dt in model time, or in units of 1/gamma"),
      choice<Params>(
          "integrator", &Params::integrator,
          "chemistry integrator: euler (the paper), imex, imex2, split, ros2 (adaptive, for gamma >= 100)"),
      real<Params>("step_tolerance", &Params::step_tolerance, positive(), "1",
                   "ros2: local error tolerance per step (dt is then the largest step)"),
      real<Params>("reaction_tolerance", &Params::reaction_tolerance, positive(), "1",
                   "split: local error tolerance of the reaction substeps"),
      real<Params>("tolerance", &Params::tolerance, positive(), "1",
                   "relative residual of the iterative transport solve (CG; BiCGSTAB for ros2)"),
      choice<Params>(
          "linear_solver", &Params::linear_solver,
          "implicit transport solve: iterative (CG; ros2: BiCGSTAB) or direct (LDL^T; ros2: sparse LU); "
          "cg and cholesky are deprecated names of iterative and direct"),
      choice<Params>("init", &Params::init,
                     "initial concentrations (uniform on [0, 2 mean], or = mean, or a CSV)"),
      text<Params>("init_csv", &Params::init_csv, "per-cell CSV for init = csv"),
      mean("mean_A", "A", "initial mean activator concentration [P]"),
      mean("mean_I", "I", "initial mean inhibitor concentration [P]"),
      real<Params>(
          "guard_factor", &Params::guard_factor, at_least(1), "1",
          "guard: a concentration above guard_factor x max(steady state, initial maximum) stops the run"),
      real<Params>(
          "guard_collapse", &Params::guard_collapse, between(0, 0.999999), "1",
          "guard (gierer-meinhardt): max over cells of rho_A below guard_collapse x rho_u is a collapse "
          "onto (0, 0)"),
      real<Params>(
          "guard_step_change", &Params::guard_step_change, positive(), "1",
          "guard (euler, imex, imex2, split): |change of rho in one step| above this x (|rho| + scale) "
          "stops the run"),
      integer<Params>("error_every", &Params::error_every, between(0, 1e9), "1",
                      "fixed-step methods: step-doubling error sample every k-th step (0: off; summary.json "
                      "error_estimate)"),
  };
  return t;
}

void validate(const Params& p) {
  auto fin = [](double x) { return std::isfinite(x); };
  param::check(param_table(), p, "turing");
  for (const auto& e : reaction_entries()) param::check(e.keys, p, "turing");
  for (const auto& [k, v] : p.mu) require(fin(v) && v >= 0, "mu." + k, ">= 0", v);
  if (p.init == InitKind::Csv && p.init_csv.empty())
    throw InvalidInput("turing.init = \"csv\" needs turing.init_csv (a per-cell concentration file)");
  const auto law = make_reaction(p);  // throws on an unknown model
  const auto names = law->species();
  if (names.empty()) throw InvalidInput("turing.model \"" + p.model + "\" has no species (set turing.init_mean)");
  for (const auto& [k, v] : p.init_mean) {
    if (std::find(names.begin(), names.end(), k) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw InvalidInput("turing.init_mean." + k + ": model \"" + p.model + "\" has no species " + k +
                         " (its species: " + list + ")");
    }
    require(fin(v) && v >= 0, "init_mean." + k, ">= 0", v);
  }
  for (const auto& n : names)
    if (!p.init_mean.count(n) && law->uniform_steady_state().empty())
      throw InvalidInput("turing.init_mean." + n + " is missing (model \"" + p.model + "\" has no default)");
}

Eigen::MatrixXd transport_rate(const Compiled& c, const Geometry& g, const Eigen::MatrixXd& m,
                               const std::vector<double>& mu) {
  FaceList fl;
  fl.build(c, g);
  Eigen::MatrixXd rho = m;
  for (int j = 0; j < c.num_cells; ++j) rho.col(j) /= g.cell_volume[j];
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(m.rows(), m.cols());
  add_transport(fl, rho, mu, out);
  return out;
}

struct Turing::Impl {
  Params p;
  std::unique_ptr<ReactionLaw> law;
  std::vector<std::string> names;
  std::vector<double> mu;
  int ns = 0;
  double time = 0;
  long total_steps = 0;
  long cg_iterations = 0;
  long reaction_substeps = 0;  // split: accepted per-cell reaction substeps

  // Geometry the caches belong to.
  std::uint64_t topo_version = std::numeric_limits<std::uint64_t>::max();
  int cached_cells = -1;
  Eigen::VectorXd cached_volume, cached_area;
  FaceList faces;
  Eigen::SparseMatrix<double> lap;  // area-weighted Laplacian with explicit diagonal
  using Solver = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>;
  struct Factor {
    std::unique_ptr<Solver> solver;
    bool fresh = false;  // factored for the current geometry
  };
  // Keyed by c in (V + c L). The symbolic analysis (ordering) lives while the topology does;
  // a geometry change only re-runs the numeric factorisation.
  std::map<double, Factor> solvers;

  // Work arrays.
  Eigen::MatrixXd rho, rate, prev_m, prev_f, rhs;
  Eigen::VectorXd col_in, col_out;
  std::vector<double> cell_rho;

  void sync_geometry(const Tissue& t, const Geometry& g) {
    const Compiled& c = t.topo;
    bool same = t.topology_version == topo_version && c.num_cells == cached_cells &&
                cached_volume.size() == g.cell_volume.size() && cached_volume == g.cell_volume;
    if (same) {
      for (std::size_t i = 0; i < c.interior_faces.size() && same; ++i)
        same = cached_area[static_cast<Eigen::Index>(i)] == g.face_area[c.interior_faces[i]];
    }
    if (same) return;
    transport_radius_cache = -1;
    if (t.topology_version != topo_version || c.num_cells != cached_cells) solvers.clear();
    for (auto& [coeff, f] : solvers) f.fresh = false;
    topo_version = t.topology_version;
    cached_cells = c.num_cells;
    cached_volume = g.cell_volume;
    faces.build(c, g);
    cached_area = Eigen::Map<const Eigen::VectorXd>(faces.s.data(), static_cast<Eigen::Index>(faces.s.size()));
    if (p.integrator != Integrator::Euler && p.linear_solver == LinearSolver::Direct) {
      std::vector<Eigen::Triplet<double>> triplets;
      triplets.reserve(4 * faces.s.size() + c.num_cells);
      for (int j = 0; j < c.num_cells; ++j) triplets.emplace_back(j, j, 0.0);
      for (std::size_t i = 0; i < faces.s.size(); ++i) {
        const int a = faces.a[i], b = faces.b[i];
        const double s = faces.s[i];
        triplets.emplace_back(a, a, s);
        triplets.emplace_back(b, b, s);
        triplets.emplace_back(a, b, -s);
        triplets.emplace_back(b, a, -s);
      }
      lap.resize(c.num_cells, c.num_cells);
      lap.setFromTriplets(triplets.begin(), triplets.end());
      lap.makeCompressed();
    }
  }

  Solver& solver(double coeff) {
    Factor& f = solvers[coeff];
    if (f.solver && f.fresh) return *f.solver;
    Eigen::SparseMatrix<double> Op = coeff * lap;
    Op.diagonal() += cached_volume;
    if (!f.solver) {
      f.solver = std::make_unique<Solver>();
      f.solver->analyzePattern(Op);
    }
    f.solver->factorize(Op);
    if (f.solver->info() != Eigen::Success)
      throw SimulationError("chemistry: the implicit transport matrix could not be factored (a cell volume <= 0?)");
    f.fresh = true;
    return *f.solver;
  }

  // rho = m / v
  void concentrations(const Eigen::MatrixXd& m, const Eigen::VectorXd& v) {
    rho.resize(m.rows(), m.cols());
    for (Eigen::Index j = 0; j < m.cols(); ++j) rho.col(j) = m.col(j) / v[j];
  }
  // out = V R(rho)
  void reactions(const Eigen::VectorXd& v, Eigen::MatrixXd& out) {
    out.resize(rho.rows(), rho.cols());
    for (Eigen::Index j = 0; j < rho.cols(); ++j) {
      law->rates(rho.col(j).data(), out.col(j).data());
      out.col(j) *= v[j];
    }
  }

  // y = (V + c L) x, matrix-free over the interior faces.
  void apply_system(double c, const Eigen::VectorXd& v, const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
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
  void solve_cg(double c, const Eigen::VectorXd& v, const Eigen::VectorXd& b, Eigen::VectorXd& x) {
    const Eigen::Index n = b.size();
    Eigen::VectorXd diag = v;
    for (std::size_t i = 0; i < faces.s.size(); ++i) {
      diag[faces.a[i]] += c * faces.s[i];
      diag[faces.b[i]] += c * faces.s[i];
    }
    Eigen::VectorXd r(n), z(n), d(n), q(n);
    apply_system(c, v, x, q);
    r = b - q;
    // Relative to the initial residual (the transport change of this step), not to |b|: the
    // state is O(1) while the dynamics that matter may be tiny deviations from it. Floored at
    // round-off of |b|.
    const double bnorm = b.norm();
    const double stop = std::max(p.tolerance * r.norm(), 1e-14 * bnorm);
    z = r.cwiseQuotient(diag);
    d = z;
    double rz = r.dot(z);
    for (int it = 0; it < 10 * static_cast<int>(n) + 100 && r.norm() > stop; ++it) {
      apply_system(c, v, d, q);
      const double alpha = rz / d.dot(q);
      x += alpha * d;
      r -= alpha * q;
      z = r.cwiseQuotient(diag);
      const double rz_new = r.dot(z);
      d = z + (rz_new / rz) * d;
      rz = rz_new;
      ++cg_iterations;
    }
    if (!(r.norm() <= stop))
      throw SimulationError("chemistry: conjugate gradients did not converge (residual " + num(r.norm() / std::max(bnorm, 1e-300)) +
                            " relative; a cell volume <= 0?)");
    x.array() += (b.sum() - v.dot(x)) / v.sum();
  }

  void implicit_transport(Eigen::MatrixXd& rhs_m, double c_dt, const Eigen::VectorXd& v) {
    // rhs_m holds the right-hand side in molecule numbers; on return it holds m^{n+1}.
    for (int s = 0; s < ns; ++s) {
      if (mu[s] == 0) continue;  // (V) rho = rhs: m unchanged
      col_in = rhs_m.row(s).transpose();
      if (p.linear_solver == LinearSolver::Iterative) {
        col_out = col_in.cwiseQuotient(v);  // warm start: no transport
        solve_cg(c_dt * mu[s], v, col_in, col_out);
      } else {
        col_out = solver(c_dt * mu[s]).solve(col_in);
      }
      rhs_m.row(s) = (col_out.array() * v.array()).matrix().transpose();
    }
  }


  // --- "split": Strang splitting R(dt/2) T(dt) R(dt/2) ---------------------------------------
  // Transport T by backward Euler, (V + dt mu L) rho^{n+1} = m^n: V + dt mu L is an M-matrix, so
  // the transport step keeps m >= 0 at any dt (TR-BDF2, tried first, is second order but its
  // trapezoidal stage goes negative when dt gamma phi >> 1, which is the case this scheme is for).
  // The splitting is therefore first order in dt; the reactions are resolved to their tolerance.

  // Reactions alone, dm_j/dt = v_j R(m_j / v_j), cell by cell for `dt`, by Bogacki-Shampine
  // 3(2) with per-cell step control (error <= tol (|m| + v) per species) and rejection of
  // steps that leave the law's domain or go negative. A cell in a fast transient (an inhibitor
  // near 0 at gamma = 100) takes many small steps; the others take one.
  long react(Eigen::MatrixXd& m, const Eigen::VectorXd& v, double dt, double t_now,
             const std::vector<std::int64_t>& ids) {
    const double tol = p.reaction_tolerance;
    long substeps = 0;
    // work space for any number of species (a fixed double[8] overflowed past 8 species)
    std::vector<double> work(7 * static_cast<std::size_t>(ns));
    double *y = work.data(), *q1 = y + ns, *q2 = q1 + ns, *q3 = q2 + ns, *q4 = q3 + ns, *yt = q4 + ns,
           *r = yt + ns;
    auto f = [&](const double* yy, double vj, double* out) {
      for (int s = 0; s < ns; ++s) r[s] = yy[s] / vj;
      law->rates(r, out);
      for (int s = 0; s < ns; ++s) out[s] *= vj;
    };
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      const double vj = v[j];
      for (int s = 0; s < ns; ++s) y[s] = m(s, j);
      double t = 0, h = dt;
      f(y, vj, q1);
      long local = 0;
      while (t < dt) {
        if (++local > 1000000)
          throw SimulationError("chemistry (split) at t = " + num(t_now) + ": cell id " + std::to_string(ids[j]) +
                                " needed more than 10^6 reaction substeps (a reaction blowing up?)");
        h = std::min(h, dt - t);
        for (int s = 0; s < ns; ++s) yt[s] = y[s] + 0.5 * h * q1[s];
        f(yt, vj, q2);
        for (int s = 0; s < ns; ++s) yt[s] = y[s] + 0.75 * h * q2[s];
        f(yt, vj, q3);
        for (int s = 0; s < ns; ++s) yt[s] = y[s] + h * (2.0 / 9 * q1[s] + 1.0 / 3 * q2[s] + 4.0 / 9 * q3[s]);
        bool ok = true;
        for (int s = 0; s < ns; ++s) ok = ok && std::isfinite(yt[s]) && yt[s] >= 0;
        double err = 0;
        if (ok) {
          for (int s = 0; s < ns; ++s) r[s] = yt[s] / vj;
          ok = law->domain_problem(r).empty();
        }
        if (ok) {
          f(yt, vj, q4);
          for (int s = 0; s < ns; ++s) {
            const double e = h * (-5.0 / 72 * q1[s] + 1.0 / 12 * q2[s] + 1.0 / 9 * q3[s] - 1.0 / 8 * q4[s]);
            err = std::max(err, std::abs(e) / (tol * (std::abs(y[s]) + vj)));
          }
          ok = std::isfinite(err);
        }
        if (ok && err <= 1) {
          t = (dt - t - h <= 1e-14 * dt) ? dt : t + h;
          for (int s = 0; s < ns; ++s) {
            y[s] = yt[s];
            q1[s] = q4[s];
          }
          ++substeps;
          h *= std::min(5.0, 0.9 * std::cbrt(1 / std::max(err, 1e-12)));
        } else {
          h *= ok ? std::max(0.1, 0.9 * std::cbrt(1 / err)) : 0.25;
          if (!(h > 1e-14 * dt))
            throw SimulationError("chemistry (split) at t = " + num(t_now) + ": cell id " + std::to_string(ids[j]) +
                                  ": the reaction step fell below 1e-14 dt (state m = " + num(y[0]) +
                                  (ns > 1 ? ", " + num(y[1]) : std::string()) + ")");
        }
      }
      for (int s = 0; s < ns; ++s) m(s, j) = y[s];
    }
    return substeps;
  }


  // --- "ros2": Rosenbrock ROS2 (Verwer et al. 1999) on the whole system, with step control ----
  // (I - g h J) k1 = f(y),  (I - g h J) k2 = f(y + h k1) - 2 k1,  y+ = y + 3/2 h k1 + 1/2 h k2,
  // g = 1 + 1/sqrt 2: second order, L-stable, one sparse LU per step; J = the exact Jacobian of
  // transport + reactions. Error estimate y+ - (y + h k1) = h/2 (k1 + k2) (the embedded
  // linearly implicit Euler), max norm scaled by tol (|m| + v). Steps that leave the law's
  // domain or make m negative are rejected. Fixed points are exactly the ODE's steady states.
  double ros_h = 0;                   // last accepted step (0: none yet)
  bool use_direct = false;            // BiCGSTAB failed on this topology: sparse LU instead
  long ros_rejected = 0;
  std::uint64_t lu_topo = std::numeric_limits<std::uint64_t>::max();
  int lu_cells = -1;
  std::unique_ptr<Eigen::SparseLU<Eigen::SparseMatrix<double>>> lu;
  Eigen::MatrixXd k1, k2, ytmp, ftmp, jr;
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::SparseMatrix<double> A;

  void full_rate(const Eigen::MatrixXd& m, const Eigen::VectorXd& v, Eigen::MatrixXd& out) {
    concentrations(m, v);
    reactions(v, out);
    add_transport(faces, rho, mu, out);
  }
  bool admissible(const Eigen::MatrixXd& m, const Eigen::VectorXd& v) {
    std::vector<double> r(ns);
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      for (int s = 0; s < ns; ++s) {
        const double x = m(s, j);
        if (!std::isfinite(x) || x < 0) return false;
        r[s] = x / v[j];
      }
      if (!law->domain_problem(r.data()).empty()) return false;
    }
    return true;
  }
  // A = I - c J at the state m (concentrations in rho already).
  void assemble(const Eigen::VectorXd& v, double c) {
    const Eigen::Index nc = rho.cols(), n = ns * nc;
    trip.clear();
    trip.reserve(static_cast<std::size_t>(ns * ns * nc + 4 * ns * faces.s.size()));
    jr.resize(ns * ns, nc);
    for (Eigen::Index j = 0; j < nc; ++j) {
      law->jacobian(rho.col(j).data(), jr.col(j).data());  // d(v R(m/v))/dm = J_R(rho)
      for (int a = 0; a < ns; ++a)
        for (int b = 0; b < ns; ++b)
          trip.emplace_back(j * ns + a, j * ns + b, (a == b ? 1.0 : 0.0) - c * jr(a * ns + b, j));
    }
    for (std::size_t i = 0; i < faces.s.size(); ++i) {
      const int a = faces.a[i], b = faces.b[i];
      for (int sp = 0; sp < ns; ++sp) {
        const double w = c * mu[sp] * faces.s[i];
        if (w == 0) continue;
        trip.emplace_back(a * ns + sp, a * ns + sp, w / v[a]);
        trip.emplace_back(b * ns + sp, b * ns + sp, w / v[b]);
        trip.emplace_back(a * ns + sp, b * ns + sp, -w / v[b]);
        trip.emplace_back(b * ns + sp, a * ns + sp, -w / v[a]);
      }
    }
    A.resize(n, n);
    A.setFromTriplets(trip.begin(), trip.end());
    A.makeCompressed();
  }

  // Inverses of the ns x ns diagonal blocks of A (one per cell): the BiCGSTAB preconditioner.
  // (A species-wise sparse Cholesky of the transport part was tried instead: 35 iterations per
  // solve and 3x slower on a 500-cell vesicle at gamma = 1, because it leaves out the reaction
  // coupling, which is O(c gamma) and large at the long steps of a steady pattern.)
  Eigen::MatrixXd bj;  // (ns*ns) x nc, row-major blocks
  void block_jacobi() {
    const Eigen::Index nc = A.rows() / ns;
    bj.resize(ns * ns, nc);
    Eigen::MatrixXd blk(ns, ns);
    for (Eigen::Index j = 0; j < nc; ++j) {
      for (int a = 0; a < ns; ++a)
        for (int b = 0; b < ns; ++b) blk(a, b) = A.coeff(j * ns + a, j * ns + b);
      const Eigen::MatrixXd inv = blk.inverse();
      for (int a = 0; a < ns; ++a)
        for (int b = 0; b < ns; ++b) bj(a * ns + b, j) = inv(a, b);
    }
  }
  void precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    z.resize(r.size());
    for (Eigen::Index j = 0; j < bj.cols(); ++j)
      for (int a = 0; a < ns; ++a) {
        double acc = 0;
        for (int b = 0; b < ns; ++b) acc += bj(a * ns + b, j) * r[j * ns + b];
        z[j * ns + a] = acc;
      }
  }
  // Solves A x = b: sparse LU (linear_solver = "direct") or right-
  // preconditioned BiCGSTAB (linear_solver = "iterative") to |r| <= 1e-12 |b|. False when it fails.
  Eigen::VectorXd bi_r, bi_rhat, bi_p, bi_v, bi_s, bi_t, bi_ph, bi_sh;
  template <class In, class Out>
  bool linsolve(const In& b, Out x) {
    if (p.linear_solver == LinearSolver::Direct || use_direct) {
      x = lu->solve(b);
      return lu->info() == Eigen::Success;
    }
    const double bnorm = b.norm(), stop = 1e-12 * bnorm;
    if (bnorm == 0) {
      x.setZero();
      return true;
    }
    Eigen::VectorXd xx;
    precondition(b, xx);  // initial guess: the block-Jacobi solution
    bi_r = b - A * xx;
    bi_rhat = bi_r;
    double rho_old = 1, alpha = 1, omega = 1;
    bi_v = Eigen::VectorXd::Zero(b.size());
    bi_p = bi_v;
    const int maxit = 300;
    int it = 0;
    for (; it < maxit && bi_r.norm() > stop; ++it) {
      const double rho_new = bi_rhat.dot(bi_r);
      if (rho_new == 0) break;
      const double beta = (rho_new / rho_old) * (alpha / omega);
      bi_p = bi_r + beta * (bi_p - omega * bi_v);
      precondition(bi_p, bi_ph);
      bi_v = A * bi_ph;
      alpha = rho_new / bi_rhat.dot(bi_v);
      bi_s = bi_r - alpha * bi_v;
      if (bi_s.norm() <= stop) {
        xx += alpha * bi_ph;
        bi_r = bi_s;
        break;
      }
      precondition(bi_s, bi_sh);
      bi_t = A * bi_sh;
      const double tt = bi_t.squaredNorm();
      omega = tt > 0 ? bi_t.dot(bi_s) / tt : 0;
      xx += alpha * bi_ph + omega * bi_sh;
      bi_r = bi_s - omega * bi_t;
      rho_old = rho_new;
      if (omega == 0) break;
    }
    cg_iterations += it;
    x = xx;
    return bi_r.norm() <= stop && xx.allFinite();
  }
  // One ROS2 step of size hs from y (no step control) into out; false when a solve fails or the
  // result is inadmissible. For the error samples; uses the step's work arrays.
  Eigen::MatrixXd y_before;
  double ros_sample_sum = 0;
  long ros_samples = 0;
  bool ros2_trial(const Eigen::MatrixXd& y, const Eigen::VectorXd& v, double hs, Eigen::MatrixXd& out) {
    const double g = 1 + 1 / std::sqrt(2.0);
    const Eigen::Index nc = y.cols(), n = ns * nc;
    const bool direct = p.linear_solver == LinearSolver::Direct || use_direct;
    concentrations(y, v);
    assemble(v, g * hs);
    if (direct) {
      if (!lu) return false;
      lu->factorize(A);
      if (lu->info() != Eigen::Success) return false;
    } else {
      block_jacobi();
    }
    reactions(v, ftmp);
    add_transport(faces, rho, mu, ftmp);
    k1.resize(ns, nc);
    if (!linsolve(Eigen::Map<const Eigen::VectorXd>(ftmp.data(), n),
                  Eigen::Map<Eigen::VectorXd>(k1.data(), n)))
      return false;
    out = y + hs * k1;
    if (!admissible(out, v)) return false;
    full_rate(out, v, ftmp);
    ftmp -= 2 * k1;
    k2.resize(ns, nc);
    if (!linsolve(Eigen::Map<const Eigen::VectorXd>(ftmp.data(), n),
                  Eigen::Map<Eigen::VectorXd>(k2.data(), n)))
      return false;
    out = y + (1.5 * hs) * k1 + (0.5 * hs) * k2;
    return admissible(out, v);
  }

  // Advances m by `duration` with adaptive steps capped at hmax; returns the accepted steps.
  long ros2(Eigen::MatrixXd& m, const Eigen::VectorXd& v, double duration, double hmax, std::uint64_t topo,
            const std::vector<std::int64_t>& ids, long& rejected) {
    const double g = 1 + 1 / std::sqrt(2.0), tol = p.step_tolerance;
    const Eigen::Index nc = m.cols(), n = ns * nc;
    if (topo != lu_topo || static_cast<int>(nc) != lu_cells) use_direct = false;  // retry BiCGSTAB
    bool direct = p.linear_solver == LinearSolver::Direct || use_direct;
    // The LU's ordering is computed once per topology, on the pattern of A (the same for every c).
    auto ensure_lu = [&](bool have_A) {
      if (lu && topo == lu_topo && static_cast<int>(nc) == lu_cells) return;
      lu = std::make_unique<Eigen::SparseLU<Eigen::SparseMatrix<double>>>();
      lu_topo = topo;
      lu_cells = static_cast<int>(nc);
      if (!have_A) {
        concentrations(m, v);
        assemble(v, 1.0);
      }
      lu->analyzePattern(A);
    };
    if (direct) ensure_lu(false);
    double h = ros_h > 0 ? ros_h : std::min(hmax, 1e-3 / std::max(1.0, p.gamma));
    double t = 0;
    long accepted = 0;
    double step_err = 0;
    while (t < duration) {
      const bool last = h >= duration - t;
      const double hs = last ? duration - t : h;
      concentrations(m, v);
      assemble(v, g * hs);
      bool ok = true;
      if (direct) {
        lu->factorize(A);
        ok = lu->info() == Eigen::Success;
      } else {
        block_jacobi();
      }
      // BiCGSTAB is cheap while c = g h gamma phi (Sum s / v) is moderate; at long steps with a
      // stiff transport it stalls (1e6 iterations and 650 rejected steps for 2 time units on the
      // 2525-cell Fig 4 vesicle at gamma = 100, against 18 LU steps in 1 s). On the first
      // failure the sparse LU takes over until the topology changes.
      auto solve_or_switch = [&](auto&& src, auto&& out) {
        if (linsolve(src, out)) return true;
        if (direct) return false;
        use_direct = direct = true;
        ensure_lu(true);
        lu->factorize(A);
        if (lu->info() != Eigen::Success) return false;
        return linsolve(src, out);
      };
      double err = std::numeric_limits<double>::infinity();
      if (ok) {
        reactions(v, ftmp);
        add_transport(faces, rho, mu, ftmp);
        k1.resize(ns, nc);
        ok = solve_or_switch(Eigen::Map<const Eigen::VectorXd>(ftmp.data(), n), Eigen::Map<Eigen::VectorXd>(k1.data(), n));
        ytmp = m + hs * k1;
        ok = ok && admissible(ytmp, v);
      }
      if (ok) {
        full_rate(ytmp, v, ftmp);
        ftmp -= 2 * k1;
        k2.resize(ns, nc);
        ok = solve_or_switch(Eigen::Map<const Eigen::VectorXd>(ftmp.data(), n), Eigen::Map<Eigen::VectorXd>(k2.data(), n));
        ytmp = m + (1.5 * hs) * k1 + (0.5 * hs) * k2;
        ok = ok && admissible(ytmp, v);
        if (ok) {
          // weighted RMS norm (as in CVODE / Hairer-Wanner): local error per entry relative to
          // tol (|m| + v); positivity is guarded separately by rejecting inadmissible steps
          err = 0;
          step_err = 0;
          for (Eigen::Index j = 0; j < nc; ++j)
            for (int s = 0; s < ns; ++s) {
              const double d = 0.5 * hs * (k1(s, j) + k2(s, j));
              const double e = d / (tol * (std::abs(m(s, j)) + v[j]));
              err += e * e;
              step_err = std::max(step_err, std::abs(d) / v[j]);  // concentration units
            }
          err = std::sqrt(err / static_cast<double>(n));
          ok = std::isfinite(err);
        }
      }
      if (ok && err <= 1) {
        if (p.error_every > 0 && err_steps % p.error_every == 0) y_before = m;
        m = ytmp;
        t = last ? duration : t + hs;
        ++accepted;
        err_accum += step_err;
        ++err_steps;
        if (p.error_every > 0 && (err_steps - 1) % p.error_every == 0) {
          // Step doubling on a copy: the same step as two halves from the state before it
          // (Richardson, order 2: the full step's local error is 4/3 |y_h - y_h/2|). The next
          // step reassembles and refactors anyway, so the run is unchanged.
          const Eigen::MatrixXd y_full = ytmp;
          Eigen::MatrixXd half;
          double e = std::numeric_limits<double>::quiet_NaN();
          if (ros2_trial(y_before, v, 0.5 * hs, half) &&
              ros2_trial(Eigen::MatrixXd(half), v, 0.5 * hs, half)) {
            e = 0;
            for (Eigen::Index j = 0; j < nc; ++j)
              for (int s = 0; s < ns; ++s)
                e = std::max(e, 4.0 / 3.0 * std::abs(y_full(s, j) - half(s, j)) / v[j]);
          }
          if (std::isfinite(e)) {
            ros_sample_sum += e;
            ++ros_samples;
          }
        }
        const double grow = std::min(4.0, 0.8 / std::sqrt(std::max(err, 1e-8)));
        if (!last || hs >= h) h = std::min(hmax, hs * grow);  // a short final step does not shrink h
      } else {
        ++rejected;
        h = hs * (ok ? std::max(0.2, 0.8 / std::sqrt(err)) : 0.25);
        if (!(h > 1e-14 * std::max(1.0, duration))) {
          // name the worst cell
          Eigen::Index worst = 0;
          for (Eigen::Index j = 0; j < nc; ++j)
            if (m.col(j).minCoeff() / v[j] < m.col(worst).minCoeff() / v[worst]) worst = j;
          throw SimulationError("chemistry (ros2): the step fell below 1e-14 at t = " + num(time + t) +
                                "; the state leaves the law's domain (cell id " + std::to_string(ids[worst]) + ": m = " +
                                num(m(0, worst)) + (ns > 1 ? ", " + num(m(1, worst)) : std::string()) + ")");
        }
      }
    }
    ros_h = h;
    return accepted;
  }

  // One step of a fixed-step integrator (euler, imex, imex2, split) on mm. `first`: the first
  // step of an advance() call (imex2 starts with IMEX Euler). `history`: imex2 keeps its
  // previous step (false on the error-sample copies).
  void fixed_step(Eigen::MatrixXd& mm, const Eigen::VectorXd& v, double dt, bool first, double t_now,
                  const std::vector<std::int64_t>& ids, bool history) {
    concentrations(mm, v);
    if (p.integrator == Integrator::Split) {
      reaction_substeps += react(mm, v, 0.5 * dt, t_now, ids);
      implicit_transport(mm, dt, v);
      reaction_substeps += react(mm, v, 0.5 * dt, t_now, ids);
    } else if (p.integrator == Integrator::Euler) {
      reactions(v, rate);
      if (history && p.guards) check_reaction_increment(rate, v, dt, ids, t_now);
      add_transport(faces, rho, mu, rate);
      mm += dt * rate;
    } else if (p.integrator == Integrator::Imex || first || !history) {
      reactions(v, rate);
      if (history && p.guards) check_reaction_increment(rate, v, dt, ids, t_now);
      if (p.integrator == Integrator::Imex2 && history) {
        prev_m = mm;
        prev_f = rate;
      }
      mm += dt * rate;
      implicit_transport(mm, dt, v);
    } else {  // imex2, k >= 1
      reactions(v, rate);
      if (p.guards) check_reaction_increment(rate, v, dt, ids, t_now);
      rhs = (4.0 * mm - prev_m + 2 * dt * (2 * rate - prev_f)) / 3.0;
      prev_m = mm;
      prev_f = rate;
      implicit_transport(rhs, 2.0 * dt / 3.0, v);
      mm = rhs;
    }
  }

  // Error sample after a step from m_before to the current state `now` (in the caller's m):
  // euler, imex, split: step doubling (two half steps on a copy; Richardson for order 1: the
  // local error of the full step is 2 |m_full - m_half|); imex2: the difference to an IMEX
  // Euler step from the same state (the first-order method's local error: an upper bound).
  void sample_error(const Eigen::MatrixXd& now, const Eigen::VectorXd& v, double dt,
                    const std::vector<std::int64_t>& ids) {
    const long rs = reaction_substeps;
    double factor = 2;  // Richardson, order 1: e_full = 2 (m_full - m_half) / (2 - 1)
    double e = std::numeric_limits<double>::infinity();
    try {
      m_copy = m_before;
      if (p.integrator == Integrator::Imex2) {
        fixed_step(m_copy, v, dt, true, 0, ids, false);
        factor = 1;
      } else {
        fixed_step(m_copy, v, 0.5 * dt, true, 0, ids, false);
        fixed_step(m_copy, v, 0.5 * dt, true, 0, ids, false);
      }
      e = 0;
      for (Eigen::Index j = 0; j < now.cols(); ++j)
        for (int s = 0; s < ns; ++s) e = std::max(e, factor * std::abs(now(s, j) - m_copy(s, j)) / v[j]);
      if (!std::isfinite(e)) e = std::numeric_limits<double>::infinity();
    } catch (const SimulationError&) {
      // the copy failed where the real step did not: the estimate is "unbounded"
    }
    reaction_substeps = rs;
    err_local_sum += e;
    ++err_samples;
  }

  // --- guards and the error estimate (docs/turing.md "Guards", "Error estimate") -------------
  bool range_ready = false;
  PlausibleRange range;
  std::vector<double> scale;  // per species: the concentration scale of the step-change guard
  Eigen::MatrixXd m_before, m_copy, sample_rate;
  double err_local_sum = 0;  // fixed-step: sum of the sampled local error estimates
  long err_samples = 0;
  long err_fixed_steps = 0;  // fixed-step steps the samples stand for
  double err_accum = 0;      // ros2: sum of the accepted steps' local error estimates
  long err_steps = 0;
  double last_max_rho = 0;
  std::string last_method;
  double transport_radius_cache = -1;  // power-iteration |lambda_T| for the cached geometry (-1: none)

  // The plausible range, from the law, the configured initial range and the state at the first
  // call (so a CSV start or a kept checkpoint state counts too).
  void prepare_range(const Eigen::MatrixXd& m, const Eigen::VectorXd& v) {
    if (range_ready) return;
    std::vector<double> init_max(ns, 0);
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (int s = 0; s < ns; ++s) init_max[s] = std::max(init_max[s], m(s, j) / v[j]);
    const auto ss = law->uniform_steady_state();
    scale.assign(ns, 0);
    for (int s = 0; s < ns; ++s) {
      auto it = p.init_mean.find(names[s]);
      if (it != p.init_mean.end()) {
        init_max[s] = std::max(init_max[s], (p.init == InitKind::Uniform ? 2 : 1) * it->second);
        scale[s] = it->second;
      }
      if (s < static_cast<int>(ss.size())) scale[s] = std::max(scale[s], ss[s]);
      if (!(scale[s] > 0)) scale[s] = std::max(init_max[s], 1.0);
    }
    range = law->plausible_range(init_max, p.guard_factor, p.guard_collapse);
    range_ready = true;
  }

  // Spectral radius of the ns x ns reaction Jacobian at rho (exact eigenvalues).
  double reaction_radius(const double* r, double* J) const {
    law->jacobian(r, J);
    if (ns == 1) return std::abs(J[0]);
    if (ns == 2) {
      const double tr = J[0] + J[3], det = J[0] * J[3] - J[1] * J[2], disc = 0.25 * tr * tr - det;
      if (disc >= 0) {
        const double sq = std::sqrt(disc);
        return std::max(std::abs(0.5 * tr + sq), std::abs(0.5 * tr - sq));
      }
      return std::sqrt(det);  // complex pair: |lambda|^2 = det
    }
    Eigen::MatrixXd Jm(ns, ns);
    for (int a = 0; a < ns; ++a)
      for (int b = 0; b < ns; ++b) Jm(a, b) = J[a * ns + b];
    return Eigen::EigenSolver<Eigen::MatrixXd>(Jm, false).eigenvalues().cwiseAbs().maxCoeff();
  }

  // Largest admissible step of the configured fixed-step integrator at the state m.
  StepLimit limit_at(const Eigen::MatrixXd& m, const Eigen::VectorXd& v, const std::vector<std::int64_t>& ids,
                     double dt) {
    StepLimit L;
    L.limit = std::numeric_limits<double>::infinity();
    const param::Choice<Integrator>& in = p.integrator;
    if (in != Integrator::Euler && in != Integrator::Imex && in != Integrator::Imex2) return L;
    const double C = in == Integrator::Imex2 ? 4.0 / 3.0 : 2.0;
    std::vector<double> J(ns * ns), r(ns);
    double lr = 0;
    Eigen::Index jrc = -1;
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      for (int s = 0; s < ns; ++s) r[s] = m(s, j) / v[j];
      const double x = reaction_radius(r.data(), J.data());
      if (!(x <= lr)) {
        lr = x;
        jrc = j;
      }
    }
    double lt = 0;
    Eigen::Index jt = -1;
    if (in == Integrator::Euler) {
      // Gershgorin bound of mu V^-1 L (>= its spectral radius); refined by power iteration
      // (once per geometry) only when the step is near the bound.
      Eigen::VectorXd ssum = Eigen::VectorXd::Zero(m.cols());
      for (std::size_t i = 0; i < faces.s.size(); ++i) {
        ssum[faces.a[i]] += faces.s[i];
        ssum[faces.b[i]] += faces.s[i];
      }
      const double mu_max = mu.empty() ? 0 : *std::max_element(mu.begin(), mu.end());
      for (Eigen::Index j = 0; j < m.cols(); ++j) {
        const double x = mu_max * 2 * ssum[j] / v[j];
        if (x > lt) {
          lt = x;
          jt = j;
        }
      }
      if (dt * (lt + lr) > C && lt > 0) {
        if (transport_radius_cache < 0) {
          Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(ns * ns, m.cols());
          transport_radius_cache = 2.0 / power_limit_with(zero, v);
        }
        lt = std::min(lt, transport_radius_cache);
      }
    }
    L.lambda = lr + lt;
    if (L.lambda > 0) L.limit = C / L.lambda;
    if (lr >= lt && jrc >= 0) {
      L.cell = ids[jrc];
      std::ostringstream w;
      w << (in == Integrator::Euler ? "explicit stability limit" : "reaction stability limit") << " ≈ "
        << num(L.limit) << " (" << (C == 2.0 ? "2" : "4/3") << "/|λ|, |λ| = " << num(L.lambda)
        << " from the reaction Jacobian in cell id " << ids[jrc] << " where";
      for (int s = 0; s < ns; ++s) w << " ρ_" << names[s] << " = " << num(m(s, jrc) / v[jrc]);
      w << ")";
      L.what = w.str();
    } else {
      L.cell = jt >= 0 ? ids[jt] : -1;
      std::ostringstream w;
      w << "explicit stability limit ≈ " << num(L.limit) << " (2/|λ|, |λ| = " << num(L.lambda)
        << ": transport μ_max = " << num(mu.empty() ? 0 : *std::max_element(mu.begin(), mu.end()))
        << " on the tissue, fastest in cell id " << L.cell << ")";
      L.what = w.str();
    }
    return L;
  }

  std::string remedy(double dt, double limit) const {
    std::ostringstream o;
    o << "use integrator = \"ros2\" (adaptive; the default scene's choice)";
    if (std::isfinite(limit) && limit > 0)
      o << " or dt < " << num(0.5 * limit);
    else
      o << " or a smaller dt (now " << num(dt) << ")";
    return o.str();
  }

  [[noreturn]] void refuse(const StepLimit& L, double dt, double t_now, long step) const {
    std::ostringstream msg;
    msg << "chemistry (" << p.integrator << ") refused the step at t = " << num(t_now) << " (step " << step
        << "): Δt_m = " << num(dt) << " exceeds its " << L.what << ". Likely cause: "
        << (L.cell >= 0 && L.lambda > 0 && L.what.find("reaction") != std::string::npos
                ? "an inhibitor near 0 (the paper's random start) makes the explicit reaction term stiff; "
                : "")
        << remedy(dt, L.limit) << ".";
    throw SimulationError(msg.str());
  }

  std::string cause_text(double dt, double limit) const {
    const param::Choice<Integrator>& in = p.integrator;
    std::ostringstream o;
    if (in == Integrator::Ros2)
      o << "the adaptive ros2 solution itself left the range (step_tolerance = " << num(p.step_tolerance)
        << "; tighten it), or the dynamics are real: then raise turing.guard_factor";
    else if (in == Integrator::Split)
      o << "the splitting step Δt_m = " << num(dt)
        << " is too coarse for the transport/reaction coupling; use integrator = \"ros2\" or a smaller dt";
    else
      o << "the fixed step Δt_m = " << num(dt) << " does not resolve the dynamics (" << in
        << "'s step limit at the last good state ≈ " << num(limit) << "); " << remedy(dt, limit);
    return o.str();
  }

  // The explicit reaction increment of a fixed step (euler, imex, imex2; rate = V R at the state
  // before the step, which is not yet taken): |dt R| > guard_step_change (|rho| + scale) is more
  // than an explicit step resolves. (Transport is implicit in imex/imex2 and bounded by the
  // stability limit in euler; split resolves its reactions by substeps.)
  void check_reaction_increment(const Eigen::MatrixXd& rate_, const Eigen::VectorXd& v, double dt,
                                const std::vector<std::int64_t>& ids, double t_now) const {
    for (Eigen::Index j = 0; j < rate_.cols(); ++j)
      for (int s = 0; s < ns; ++s) {
        const double inc = dt * rate_(s, j) / v[j], r0 = rho(s, j);
        const double allowed = p.guard_step_change * (std::abs(r0) + scale[s]);
        if (!(std::abs(inc) <= allowed)) {
          std::ostringstream msg;
          msg << "chemistry guard at t = " << num(t_now) << " (step " << total_steps + 1 << "): cell id "
              << ids[j] << ": the explicit reaction step would change ρ_" << names[s] << " = " << num(r0)
              << " by " << num(inc) << " in one step of Δt_m = " << num(dt) << ", more than " << p.integrator
              << " can resolve (turing.guard_step_change " << num(p.guard_step_change) << " × (|ρ| + "
              << num(scale[s]) << ") = " << num(allowed)
              << "); the step is not taken. Likely cause: a reaction transient faster than "
              << "the step; " << remedy(dt, std::numeric_limits<double>::quiet_NaN()) << ".";
          throw SimulationError(msg.str());
        }
      }
  }

  // Range and collapse guards on the state m. Throws SimulationError naming cell, time, quantity.
  void guard_state(const Eigen::MatrixXd& m, const Eigen::VectorXd& v, const std::vector<std::int64_t>& ids,
                   double dt, double limit, double t_now, long step) {
    const Eigen::Index nc = m.cols();
    double coll_max = -1;
    Eigen::Index coll_cell = -1;
    last_max_rho = 0;
    for (Eigen::Index j = 0; j < nc; ++j) {
      for (int s = 0; s < ns; ++s) {
        const double r = m(s, j) / v[j];
        last_max_rho = std::max(last_max_rho, r);
        if (s == range.collapse_species && r > coll_max) {
          coll_max = r;
          coll_cell = j;
        }
        if (p.guard_factor > 0 && s < static_cast<int>(range.hi.size()) && r > range.hi[s]) {
          std::ostringstream msg;
          msg << "chemistry guard at t = " << num(t_now) << " (step " << step << "): cell id " << ids[j]
              << ": ρ_" << names[s] << " = " << num(r) << " left the plausible range (≤ " << num(range.hi[s])
              << " = turing.guard_factor " << num(p.guard_factor)
              << " × max(steady state, initial maximum)). Likely cause: " << cause_text(dt, limit) << ".";
          throw SimulationError(msg.str());
        }
      }
    }
    if (range.collapse_species >= 0 && nc > 0 && coll_max < range.collapse_level) {
      std::ostringstream msg;
      msg << "chemistry guard at t = " << num(t_now) << " (step " << step
          << "): the whole tissue collapsed onto " << range.trivial_state << ": the largest ρ_"
          << names[range.collapse_species] << " over all cells is " << num(coll_max) << " (cell id "
          << ids[coll_cell] << "), below turing.guard_collapse " << num(p.guard_collapse)
          << " × its steady state. Likely cause: " << cause_text(dt, limit) << ".";
      throw SimulationError(msg.str());
    }
  }

  // Linearised operator y = J x in concentration variables: J = -mu V^-1 L + J_R(rho_ref).
  void apply_jacobian(const Eigen::MatrixXd& jac, const Eigen::VectorXd& v, const Eigen::MatrixXd& x,
                      Eigen::MatrixXd& y) const {
    y = Eigen::MatrixXd::Zero(x.rows(), x.cols());
    add_transport(faces, x, mu, y);
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      y.col(j) /= v[j];
      const double* J = jac.col(j).data();
      for (int a = 0; a < ns; ++a)
        for (int b = 0; b < ns; ++b) y(a, j) += J[a * ns + b] * x(b, j);
    }
  }

  Eigen::MatrixXd reaction_jacobians(const Eigen::MatrixXd& rho_ref) const {
    Eigen::MatrixXd jac(ns * ns, rho_ref.cols());
    for (Eigen::Index j = 0; j < rho_ref.cols(); ++j) law->jacobian(rho_ref.col(j).data(), jac.col(j).data());
    return jac;
  }

  double power_limit(const Eigen::MatrixXd& rho_ref, const Eigen::VectorXd& v) const {
    return power_limit_with(reaction_jacobians(rho_ref), v);
  }
  // 2 / |lambda_max| of -mu V^-1 L + J_R with the per-cell reaction Jacobians jac (ns*ns x nc).
  double power_limit_with(const Eigen::MatrixXd& jac, const Eigen::VectorXd& v) const {
    std::mt19937_64 rng(12345);
    Eigen::MatrixXd x(ns, jac.cols()), y;
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rnd::uniform(rng, -1, 1);
    double lambda = 0;
    for (int it = 0; it < 300; ++it) {
      x /= x.norm();
      apply_jacobian(jac, v, x, y);
      lambda = y.norm();
      if (!(lambda > 0)) return std::numeric_limits<double>::infinity();
      x = y;
    }
    return 2.0 / lambda;
  }
};

Turing::Turing(const Params& p) : impl_(std::make_unique<Impl>()) {
  validate(p);
  impl_->p = p;
  impl_->law = make_reaction(p);
  impl_->names = impl_->law->species();
  impl_->mu = impl_->law->transport();
  impl_->ns = static_cast<int>(impl_->names.size());
}
Turing::~Turing() = default;
Turing::Turing(Turing&&) noexcept = default;
Turing& Turing::operator=(Turing&&) noexcept = default;

const Params& Turing::params() const { return impl_->p; }
void Turing::set_params(const Params& p) {
  validate(p);
  auto law = make_reaction(p);
  if (law->species() != impl_->names)
    throw InvalidInput("turing.model: a stage cannot change the species (\"" + impl_->p.model + "\" -> \"" + p.model + "\")");
  impl_->p = p;
  impl_->law = std::move(law);
  impl_->mu = impl_->law->transport();
  impl_->range_ready = false;  // the plausible range follows the new parameters
  geometry_changed();
}
const ReactionLaw& Turing::law() const { return *impl_->law; }
const std::vector<std::string>& Turing::params_species() const { return impl_->names; }
int Turing::species_index(const std::string& name) const {
  auto it = std::find(impl_->names.begin(), impl_->names.end(), name);
  return it == impl_->names.end() ? -1 : static_cast<int>(it - impl_->names.begin());
}
double Turing::time() const { return impl_->time; }
void Turing::set_time(double t) { impl_->time = t; }
double Turing::adaptive_step() const { return impl_->ros_h; }
void Turing::set_adaptive_step(double h) { impl_->ros_h = h; }
void Turing::save_state(const Tissue&, StateMap& out) const {
  state::put(out, "turing.time", impl_->time);
  state::put(out, "turing.adaptive_step", impl_->ros_h);
}
void Turing::load_state(const Tissue&, const StateMap& in) {
  state::get(in, "turing.time", impl_->time);
  if (state::get(in, "turing.adaptive_step", impl_->ros_h) && !(impl_->ros_h >= 0))
    state::bad("turing.adaptive_step", "must be >= 0");
}
long Turing::total_steps() const { return impl_->total_steps; }
long Turing::rejected_steps() const { return impl_->ros_rejected; }
long Turing::solver_iterations() const { return impl_->cg_iterations; }
void Turing::geometry_changed() {
  impl_->topo_version = std::numeric_limits<std::uint64_t>::max();
  impl_->solvers.clear();
  impl_->transport_radius_cache = -1;
}

StepLimit Turing::step_limit(const Tissue& t, const Geometry& g) const {
  impl_->sync_geometry(t, g);
  return impl_->limit_at(t.state.m, g.cell_volume, t.state.id, impl_->p.step());
}

ErrorEstimate Turing::error_estimate() const {
  const Impl& I = *impl_;
  ErrorEstimate e;
  const bool adaptive = I.err_steps > 0;
  if (adaptive && I.ros_samples > 0) {
    e.absolute = I.ros_sample_sum / static_cast<double>(I.ros_samples) * static_cast<double>(I.err_steps);
    e.samples = I.ros_samples;
    e.method = "ros2: step doubling on every " + std::to_string(I.p.error_every) +
               "th accepted step (Richardson, order 2), mean local error x accepted steps";
  } else if (adaptive) {  // no samples (error_every = 0): the embedded estimates, an upper bound
    e.absolute = I.err_accum;
    e.samples = I.err_steps;
    e.method =
        "ros2: sum over accepted steps of the embedded first-order estimate h/2 |k1 + k2| (an upper bound)";
  }
  if (I.err_samples > 0) {
    e.absolute +=
        I.err_local_sum / static_cast<double>(I.err_samples) * static_cast<double>(I.err_fixed_steps);
    e.samples += I.err_samples;
    const std::string m =
        I.p.integrator == Integrator::Imex2
            ? "imex2: difference to an IMEX Euler step on every " + std::to_string(I.p.error_every) +
                  "th step (a first-order bound), mean x steps"
            : I.p.integrator.name() + ": step doubling on every " + std::to_string(I.p.error_every) +
                  "th step (Richardson, order 1), mean local error x steps";
    e.method = adaptive ? e.method + "; " + m : m;
  }
  if (e.samples == 0) {
    e.method = I.total_steps == 0 ? "no steps" : "not estimated (turing.error_every = 0)";
    if (I.total_steps > 0) e.absolute = std::numeric_limits<double>::quiet_NaN();
  }
  e.relative = I.last_max_rho > 0 ? e.absolute / I.last_max_rho : e.absolute;
  return e;
}

void Turing::reset_error_estimate() {
  Impl& I = *impl_;
  I.err_local_sum = I.err_accum = 0;
  I.err_samples = I.err_steps = I.err_fixed_steps = I.ros_samples = 0;
  I.ros_sample_sum = 0;
}

namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream s(line);
  while (std::getline(s, cur, ',')) {
    const auto b = cur.find_first_not_of(" \t\r");
    const auto e = cur.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cur.substr(b, e - b + 1));
  }
  return out;
}
}  // namespace

void Turing::initialise(Tissue& t, std::uint64_t seed) {
  initialise(t, t.geometry(kFaceGeometry | kCellGeometry), seed);
}

void Turing::initialise(Tissue& t, const Geometry& g, std::uint64_t seed) {
  const Impl& I = *impl_;
  const int nc = t.num_cells();
  t.state.species = I.names;
  t.state.m.resize(I.ns, nc);
  if (I.p.init == InitKind::Csv) {
    const std::string& path = I.p.init_csv;
    std::ifstream in(path);
    if (!in) throw ReadError(path + ": cannot open the initial concentration file (turing.init_csv)");
    std::string line;
    if (!std::getline(in, line)) throw ReadError(path + ": empty file (expected a header `id,A,I`)");
    const auto header = split_csv(line);
    int id_col = -1;
    std::vector<int> col(I.ns, -1);
    for (int c = 0; c < static_cast<int>(header.size()); ++c) {
      if (header[c] == "id") id_col = c;
      for (int s = 0; s < I.ns; ++s)
        if (header[c] == I.names[s] || header[c] == "conc_" + I.names[s]) col[s] = c;
    }
    if (id_col < 0) throw ReadError(path + ":1: no `id` column in the header");
    for (int s = 0; s < I.ns; ++s)
      if (col[s] < 0) throw ReadError(path + ":1: no column `" + I.names[s] + "` (or `conc_" + I.names[s] + "`)");
    std::unordered_map<std::int64_t, int> index;
    for (int j = 0; j < nc; ++j) index[t.state.id[j]] = j;
    std::vector<char> seen(nc, 0);
    int lineno = 1;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const auto f = split_csv(line);
      const std::string where = path + ":" + std::to_string(lineno);
      auto parse = [&](int c, double& out) {
        if (c >= static_cast<int>(f.size())) throw ReadError(where + ": too few columns");
        char* end = nullptr;
        out = std::strtod(f[c].c_str(), &end);
        if (f[c].empty() || *end != '\0') throw ReadError(where + ": `" + f[c] + "` is not a number");
      };
      double idv = 0;
      parse(id_col, idv);
      // an id must be an integer before the cast (casting NaN or 1e300 to int64 is undefined)
      if (!(std::abs(idv) < 9.0e18) || std::trunc(idv) != idv)
        throw InvalidInput(where + ": id `" + f[id_col] + "` is not an integer cell id");
      const auto id = static_cast<std::int64_t>(idv);
      auto it = index.find(id);
      if (it == index.end()) throw InvalidInput(where + ": no cell with id " + f[id_col] + " in the tissue");
      if (seen[it->second]) throw InvalidInput(where + ": cell id " + f[id_col] + " appears twice");
      seen[it->second] = 1;
      for (int s = 0; s < I.ns; ++s) {
        double r = 0;
        parse(col[s], r);
        if (!std::isfinite(r) || r < 0)
          throw InvalidInput(where + ": concentration " + I.names[s] + " = " + f[col[s]] +
                             " must be finite and >= 0");
        t.state.m(s, it->second) = r * g.cell_volume[it->second];
        if (!std::isfinite(t.state.m(s, it->second)))  // found by the fuzzer: 1.8e308 x volume
          throw InvalidInput(where + ": concentration " + I.names[s] + " = " + f[col[s]] +
                             " overflows when multiplied by the cell volume");
      }
    }
    for (int j = 0; j < nc; ++j)
      if (!seen[j]) throw InvalidInput(path + ": no row for cell id " + std::to_string(t.state.id[j]));
    return;
  }
  if (I.p.init == InitKind::Constant) {
    const auto ss = I.law->uniform_steady_state();
    for (int s = 0; s < I.ns; ++s) {
      auto it = I.p.init_mean.find(I.names[s]);
      const double mean = it != I.p.init_mean.end() ? it->second : ss[s];
      for (int j = 0; j < nc; ++j) t.state.m(s, j) = mean * g.cell_volume[j];
    }
    return;
  }
  std::mt19937_64 rng = rnd::stream(seed, "turing.init");  // its own stream (geometry/random_stream.h)
  randomise(t, g, rng);
}

void Turing::randomise(Tissue& t, const Geometry& g, std::mt19937_64& rng) {
  const Impl& I = *impl_;
  const int nc = t.num_cells();
  t.state.species = I.names;
  t.state.m.resize(I.ns, nc);
  const auto ss = I.law->uniform_steady_state();
  std::vector<double> mean(I.ns);
  for (int s = 0; s < I.ns; ++s) {
    auto it = I.p.init_mean.find(I.names[s]);
    mean[s] = it != I.p.init_mean.end() ? it->second : ss[s];
  }
  for (int j = 0; j < nc; ++j)
    for (int s = 0; s < I.ns; ++s) t.state.m(s, j) = rnd::uniform(rng, 0, 2 * mean[s]) * g.cell_volume[j];
}

Stats Turing::advance(Tissue& t, const Geometry& g, double duration) {
  Impl& I = *impl_;
  const int nc = t.num_cells();
  if (t.state.m.rows() != I.ns || t.state.m.cols() != nc)
    throw SimulationError("chemistry: the state has " + std::to_string(t.state.m.rows()) + " x " +
                          std::to_string(t.state.m.cols()) + " molecule numbers, expected " +
                          std::to_string(I.ns) + " x " + std::to_string(nc) + " (call initialise first)");
  Stats st;
  st.t = I.time;
  if (!(duration > 0)) {
    st.min_m = nc ? t.state.m.minCoeff() : 0;
    return st;
  }
  for (int j = 0; j < nc; ++j)
    if (!(g.cell_volume[j] > 0))
      throw SimulationError("chemistry at t = " + num(I.time) + ": cell id " + std::to_string(t.state.id[j]) +
                           " has volume " + num(g.cell_volume[j]) + " <= 0 (inverted cell)");
  I.sync_geometry(t, g);
  const double h = I.p.step();
  const long n = std::max<long>(1, static_cast<long>(std::ceil(duration / h * (1 - 1e-12))));
  const double dt = duration / static_cast<double>(n);
  st.dt = dt;
  const Eigen::VectorXd& v = g.cell_volume;
  Eigen::MatrixXd& m = t.state.m;

  if (I.p.integrator == Integrator::Ros2) {
    long rejected = 0;
    const long it0 = I.cg_iterations;
    st.steps = I.ros2(m, v, duration, h, t.topology_version, t.state.id, rejected);
    st.rejected_steps = rejected;
    I.ros_rejected += rejected;
    st.solver_iterations = I.cg_iterations - it0;
    I.total_steps += st.steps;
    I.time += duration;
    st.t = I.time;
    st.dt = duration / static_cast<double>(std::max<long>(1, st.steps));
    st.min_m = nc ? m.minCoeff() : 0;
    I.prepare_range(m, v);
    if (I.p.guards)
      I.guard_state(m, v, t.state.id, st.dt, std::numeric_limits<double>::infinity(), I.time, I.total_steps);
    return st;
  }
  const double t0 = I.time;
  const long cg0 = I.cg_iterations;
  const long rs0 = I.reaction_substeps;
  I.prepare_range(m, v);
  const bool doubling = I.p.error_every > 0;
  for (long k = 0; k < n; ++k) {
    // Refuse a step past the method's limit at the current state (before it is taken).
    StepLimit lim;
    lim.limit = std::numeric_limits<double>::infinity();
    if (I.p.guards) {
      lim = I.limit_at(m, v, t.state.id, dt);
      if (dt > lim.limit) I.refuse(lim, dt, I.time, I.total_steps + 1);
    }
    const bool sample = doubling && I.total_steps % I.p.error_every == 0;
    if (sample) I.m_before = m;
    I.fixed_step(m, v, dt, k == 0, I.time, t.state.id, true);
    ++I.total_steps;
    ++I.err_fixed_steps;
    I.time = t0 + dt * static_cast<double>(k + 1);
    if (sample) I.sample_error(m, v, dt, t.state.id);

    // Blow-up detection: non-finite or negative beyond round-off, or outside the law's domain.
    I.cell_rho.resize(I.ns);
    for (int j = 0; j < nc; ++j) {
      // cheap screen first: all finite and non-negative, and inside the law's domain
      bool fine = true;
      for (int s = 0; s < I.ns; ++s) {
        const double x = m(s, j);
        fine = fine && std::isfinite(x) && x >= 0;
        I.cell_rho[s] = x / v[j];
      }
      std::string problem;
      if (fine) {
        problem = I.law->domain_problem(I.cell_rho.data());
        if (problem.empty()) continue;
      } else {
        const double tol = 1e-12 * v[j] * (1 + m.col(j).cwiseAbs().maxCoeff() / v[j]);
        int bad = -1;
        for (int s = 0; s < I.ns && bad < 0; ++s) {
          const double x = m(s, j);
          if (!std::isfinite(x)) {
            bad = s;
            problem = "m_" + I.names[s] + " is " + num(x);
          } else if (x < -tol) {
            bad = s;
            problem = "m_" + I.names[s] + " = " + num(x) + " is negative beyond round-off";
          }
        }
        if (bad < 0) {
          problem = I.law->domain_problem(I.cell_rho.data());
          if (problem.empty()) continue;  // a negative within round-off
        }
      }
      std::ostringstream msg;
      msg << "chemistry blew up at t = " << num(I.time) << " (step " << I.total_steps << ", " << (k + 1)
          << " of this call): cell id " << t.state.id[j] << ": " << problem << ". ";
      const double limit = explicit_stability_limit_at_steady_state(t, g);
      const double mu_max = *std::max_element(I.mu.begin(), I.mu.end());
      if (I.p.integrator == Integrator::Euler && dt > limit) {
        msg << "Likely cause: Δt_m = " << num(dt) << " exceeds the explicit stability limit ≈ " << num(limit)
            << " for γφ = " << num(mu_max) << " (use integrator = \"ros2\" or \"imex\", or dt < " << num(limit) << ")";
      } else if (I.p.integrator == Integrator::Euler) {
        msg << "Likely cause: the reactions themselves diverge (Δt_m = " << num(dt)
            << " is below the transport stability limit ≈ " << num(limit)
            << "); initial inhibitor near 0 makes m_A^2/m_I explode: use a smaller dt or raise init_mean.I";
      } else if (I.p.integrator == Integrator::Split) {
        msg << "Likely cause: the transport step Δt_m = " << num(dt) << " is too large for the state to stay positive; use a smaller dt";
      } else {
        msg << "Likely cause: the explicit reaction step is too large for γ = " << num(I.p.gamma)
            << " (γ Δt_m = " << num(I.p.gamma * dt) << "); use integrator = \"ros2\" or a smaller dt";
      }
      throw SimulationError(msg.str());
    }
    if (I.p.guards) I.guard_state(m, v, t.state.id, dt, lim.limit, I.time, I.total_steps);
  }
  st.steps = n;
  st.t = I.time;
  st.solver_iterations = I.cg_iterations - cg0;
  st.reaction_substeps = I.reaction_substeps - rs0;
  st.min_m = nc ? m.minCoeff() : 0;
  return st;
}

double Turing::explicit_stability_limit(const Tissue& t, const Geometry& g) const {
  impl_->sync_geometry(t, g);
  Eigen::MatrixXd rho = t.state.m;
  for (int j = 0; j < t.num_cells(); ++j) rho.col(j) /= g.cell_volume[j];
  return impl_->power_limit(rho, g.cell_volume);
}

double Turing::explicit_stability_limit_at_steady_state(const Tissue& t, const Geometry& g) const {
  const auto ss = impl_->law->uniform_steady_state();
  if (ss.empty()) return explicit_stability_limit(t, g);
  impl_->sync_geometry(t, g);
  Eigen::MatrixXd rho(impl_->ns, t.num_cells());
  for (int s = 0; s < impl_->ns; ++s) rho.row(s).setConstant(ss[s]);
  return impl_->power_limit(rho, g.cell_volume);
}

double Turing::explicit_stability_bound(const Tissue& t, const Geometry& g) const {
  // Gershgorin on J = -mu V^-1 L + J_R: row (M, j) has |diag| + off-diagonal sum
  //   mu_M (2 sum_k s_jk) / v_j  +  sum_N |J_R,MN|.
  const Impl& I = *impl_;
  impl_->sync_geometry(t, g);
  const int nc = t.num_cells();
  Eigen::VectorXd ssum = Eigen::VectorXd::Zero(nc);
  for (std::size_t i = 0; i < I.faces.s.size(); ++i) {
    ssum[I.faces.a[i]] += I.faces.s[i];
    ssum[I.faces.b[i]] += I.faces.s[i];
  }
  std::vector<double> J(I.ns * I.ns);
  double radius = 0;
  for (int j = 0; j < nc; ++j) {
    Eigen::VectorXd r = t.state.m.col(j) / g.cell_volume[j];
    I.law->jacobian(r.data(), J.data());
    for (int a = 0; a < I.ns; ++a) {
      double row = I.mu[a] * 2 * ssum[j] / g.cell_volume[j];
      for (int b = 0; b < I.ns; ++b) row += std::abs(J[a * I.ns + b]);
      radius = std::max(radius, row);
    }
  }
  return radius > 0 ? 2.0 / radius : std::numeric_limits<double>::infinity();
}

}  // namespace tv::chem
