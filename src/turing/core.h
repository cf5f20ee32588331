// The discrete Turing module's shared core (docs/turing.md): the law, the transport geometry
// and its solves, the guards and the error accounting. Private to src/turing/: turing.cpp (the
// Turing class) and integrators.cpp (one class per turing.integrator) include it.
#pragma once
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "src/mechanics/parallel.h"
#include "src/random/random.h"
#include "src/turing/reaction.h"
#include "src/turing/turing.h"

namespace tv::chem::detail {

inline std::string num(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}

inline void require(bool ok, const std::string& key, const std::string& what, double got) {
  if (!ok) throw InvalidInput("turing." + key + " must be " + what + " (got " + num(got) + ")");
}

// Interior faces as flat (cell a, cell b, area) triples: what every transport loop uses; and per
// cell its faces in increasing face order (entry 2 i for a face where the cell is a, 2 i + 1
// where it is b), for the threaded per-cell gather of add_transport.
struct FaceList {
  std::vector<int> a, b;
  std::vector<double> s;
  std::vector<int> cell_ptr, cell_entry;
  // `topology`: the cells and the per-cell lists too (else only the areas: the same faces as the
  // last build, the positions moved).
  void build(const Compiled& c, const Geometry& g, bool topology = true) {
    const std::size_t n = c.interior_faces.size();
    if (!topology && a.size() == n) {
      for (std::size_t i = 0; i < n; ++i) s[i] = g.face_area[c.interior_faces[i]];
      return;
    }
    a.resize(n);
    b.resize(n);
    s.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const int f = c.interior_faces[i];
      a[i] = c.face_cell0[f];
      b[i] = c.face_cell1[f];
      s[i] = g.face_area[f];
    }
    const int nc = c.num_cells;
    cell_ptr.assign(static_cast<std::size_t>(nc) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      ++cell_ptr[static_cast<std::size_t>(a[i]) + 1];
      ++cell_ptr[static_cast<std::size_t>(b[i]) + 1];
    }
    for (int j = 0; j < nc; ++j) cell_ptr[j + 1] += cell_ptr[j];
    cell_entry.resize(2 * n);
    std::vector<int> fill(cell_ptr.begin(), cell_ptr.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      cell_entry[fill[a[i]]++] = static_cast<int>(2 * i);
      cell_entry[fill[b[i]]++] = static_cast<int>(2 * i + 1);
    }
  }
};

// out += -mu L (rho) for each species row (rho = concentrations, nS x nC). One thread: the face
// loop. More: each cell gathers its faces' fluxes in increasing face order, the order in which
// the face loop adds them to that cell, from the same flux expression, so the result is
// bit-identical for any thread count (tests/test_turing.cpp, Threads.Chemistry*).
inline void add_transport(const FaceList& fl, const Eigen::MatrixXd& rho, const std::vector<double>& mu,
                          Eigen::MatrixXd& out, int threads = 1) {
  const int ns = static_cast<int>(rho.rows());
  if (threads <= 1) {
    for (std::size_t i = 0; i < fl.s.size(); ++i) {
      const int a = fl.a[i], b = fl.b[i];
      const double s = fl.s[i];
      for (int m = 0; m < ns; ++m) {
        const double flux = mu[m] * s * (rho(m, b) - rho(m, a));  // into a
        out(m, a) += flux;
        out(m, b) -= flux;
      }
    }
    return;
  }
  const int nc = static_cast<int>(fl.cell_ptr.size()) - 1;
  mech::parallel_range_balanced(nc, threads, [&](int j0, int j1) {
    for (int j = j0; j < j1; ++j)
      for (int m = 0; m < ns; ++m) {
        double acc = out(m, j);
        for (int p = fl.cell_ptr[j]; p < fl.cell_ptr[j + 1]; ++p) {
          const int e = fl.cell_entry[p], i = e >> 1;
          const int a = fl.a[i], b = fl.b[i];
          const double flux = mu[m] * fl.s[i] * (rho(m, b) - rho(m, a));
          if (e & 1)
            acc -= flux;
          else
            acc += flux;
        }
        out(m, j) = acc;
      }
  });
}

// The symmetric systems (V + c L) x = b of the implicit transport steps (imex, imex2, split):
// one strategy per turing.linear_solver, chosen once (make_transport_solver, integrators.cpp).
class TransportSolver {
 public:
  virtual ~TransportSolver() = default;
  // Volumes or areas changed (`topology`: the topology too, so orderings are dropped as well).
  virtual void geometry_changed(bool topology) = 0;
  // x: on entry the warm start m / v (iterative solvers), on exit the solution.
  virtual void solve(const FaceList& faces, double c, const Eigen::VectorXd& v, const Eigen::VectorXd& b,
                     Eigen::VectorXd& x) = 0;
};
// "iterative": Jacobi-preconditioned CG (p.tolerance; counts into `iterations`); "direct": LDL^T.
std::unique_ptr<TransportSolver> make_transport_solver(LinearSolver kind, const Params& p, long& iterations);

struct Core {
  Params p;
  std::unique_ptr<ReactionLaw> law;
  std::vector<std::string> names;
  std::vector<double> mu;
  int ns = 0;
  double time = 0;
  long total_steps = 0;
  long cg_iterations = 0;
  long reaction_substeps = 0;   // split: accepted per-cell reaction substeps
  long ros_rejected = 0;        // ros2: rejected steps
  long ros_factorizations = 0;  // ros2: sparse LU factorisations (solver or preconditioner)
  double ros_h = 0;             // ros2: the step the controller tries next (0: none yet; checkpointed)

  // Geometry the caches belong to.
  std::uint64_t topo_version = std::numeric_limits<std::uint64_t>::max();
  long geometry_version = 0;  // counts the geometries `faces` was built for (sync_geometry)
  int cached_cells = -1;
  Eigen::VectorXd cached_volume, cached_area;
  FaceList faces;
  // turing.geometry = "linear" (GeometryInTime::Linear), for the current advance call: the cell
  // volumes and `faces` areas at the call's start (v0, s0) and end (v1, s1, the geometry the call
  // was given), so the geometry at call time tau is (1 - w) x0 + w x1, w = tau / span, and its
  // rate (x1 - x0) / span. `linear` is false when the call holds the end geometry fixed.
  bool linear = false;
  double span = 0;
  Eigen::VectorXd v0, v1, vdot;
  std::vector<double> s0, s1, sdot;
  long weights_version = 0;  // counts the changes of faces.s within a call (the products' weights)
  long linear_calls = 0, end_calls = 0;  // advance calls with geometry = "linear": interpolated, held fixed
  // faces.s = s(tau) and v = v(tau) (linear only).
  void geometry_at(double tau, Eigen::VectorXd& v) {
    const double w = tau >= span ? 1.0 : tau / span, u = 1.0 - w;
    v.resize(v1.size());
    for (Eigen::Index j = 0; j < v.size(); ++j) v[j] = u * v0[j] + w * v1[j];
    for (std::size_t i = 0; i < faces.s.size(); ++i) faces.s[i] = u * s0[i] + w * s1[i];
    ++weights_version;
  }
  // The implicit transport solve (V + c L) x = b, chosen once from p.linear_solver.
  std::unique_ptr<TransportSolver> transport;

  // Work arrays.
  Eigen::MatrixXd rho, rate;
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
    const bool topology_changed = t.topology_version != topo_version || c.num_cells != cached_cells;
    transport->geometry_changed(topology_changed);
    topo_version = t.topology_version;
    cached_cells = c.num_cells;
    cached_volume = g.cell_volume;
    faces.build(c, g, topology_changed);
    ++geometry_version;
    cached_area =
        Eigen::Map<const Eigen::VectorXd>(faces.s.data(), static_cast<Eigen::Index>(faces.s.size()));
  }

  // Per-cell loops over [0, n) on p.threads threads (each index writes its own cells only).
  template <class Body>
  void per_cell(Eigen::Index n, Body&& body) const {
    mech::parallel_range_balanced(static_cast<int>(n), p.threads, [&](int j0, int j1) {
      for (int j = j0; j < j1; ++j) body(static_cast<Eigen::Index>(j));
    });
  }
  // out += -mu L (rho) on p.threads threads
  void transport_rate(const Eigen::MatrixXd& r, Eigen::MatrixXd& out) const {
    add_transport(faces, r, mu, out, p.threads);
  }
  // rho = m / v
  void concentrations(const Eigen::MatrixXd& m, const Eigen::VectorXd& v) {
    rho.resize(m.rows(), m.cols());
    per_cell(m.cols(), [&](Eigen::Index j) { rho.col(j) = m.col(j) / v[j]; });
  }
  // out = V R(rho)
  void reactions(const Eigen::VectorXd& v, Eigen::MatrixXd& out) {
    out.resize(rho.rows(), rho.cols());
    per_cell(rho.cols(), [&](Eigen::Index j) {
      law->rates(rho.col(j).data(), out.col(j).data());
      out.col(j) *= v[j];
    });
  }

  void implicit_transport(Eigen::MatrixXd& rhs_m, double c_dt, const Eigen::VectorXd& v) {
    // rhs_m holds the right-hand side in molecule numbers; on return it holds m^{n+1}.
    for (int s = 0; s < ns; ++s) {
      if (mu[s] == 0) continue;  // (V) rho = rhs: m unchanged
      col_in = rhs_m.row(s).transpose();
      col_out = col_in.cwiseQuotient(v);  // warm start (iterative): no transport
      transport->solve(faces, c_dt * mu[s], v, col_in, col_out);
      rhs_m.row(s) = (col_out.array() * v.array()).matrix().transpose();
    }
  }

  // --- guards and the error estimate (docs/turing.md "Guards", "Error estimate") -------------
  bool range_ready = false;
  PlausibleRange range;
  std::vector<double> scale;         // per species: the concentration scale of the step-change guard
  Eigen::MatrixXd m_before, m_copy;  // fixed-step: the state before a sampled step, and its copy
  double err_local_sum = 0;          // fixed-step: sum of the sampled local error estimates
  long err_samples = 0;
  long err_fixed_steps = 0;   // fixed-step steps the samples stand for
  double err_accum = 0;       // ros2: sum of the accepted steps' local error estimates
  long err_steps = 0;         // ros2: accepted steps
  double ros_sample_sum = 0;  // ros2: sum of the step-doubling samples
  long ros_samples = 0;
  double last_max_rho = 0;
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
    Eigen::MatrixXd A(ns, ns);
    for (int a = 0; a < ns; ++a)
      for (int b = 0; b < ns; ++b) A(a, b) = J[a * ns + b];
    return Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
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
    Eigen::Index jr = -1;
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      for (int s = 0; s < ns; ++s) r[s] = m(s, j) / v[j];
      const double x = reaction_radius(r.data(), J.data());
      if (!(x <= lr)) {
        lr = x;
        jr = j;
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
    if (lr >= lt && jr >= 0) {
      L.cell = ids[jr];
      std::ostringstream w;
      w << (in == Integrator::Euler ? "explicit stability limit" : "reaction stability limit") << " ≈ "
        << num(L.limit) << " (" << (C == 2.0 ? "2" : "4/3") << "/|λ|, |λ| = " << num(L.lambda)
        << " from the reaction Jacobian in cell id " << ids[jr] << " where";
      for (int s = 0; s < ns; ++s) w << " ρ_" << names[s] << " = " << num(m(s, jr) / v[jr]);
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
    if (is_rosenbrock(in))
      o << "the adaptive " << in
        << " solution itself left the range (step_tolerance = " << num(p.step_tolerance)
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
  void apply_jacobian(const Eigen::MatrixXd& jr, const Eigen::VectorXd& v, const Eigen::MatrixXd& x,
                      Eigen::MatrixXd& y) const {
    y = Eigen::MatrixXd::Zero(x.rows(), x.cols());
    add_transport(faces, x, mu, y);
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      y.col(j) /= v[j];
      const double* J = jr.col(j).data();
      for (int a = 0; a < ns; ++a)
        for (int b = 0; b < ns; ++b) y(a, j) += J[a * ns + b] * x(b, j);
    }
  }

  Eigen::MatrixXd reaction_jacobians(const Eigen::MatrixXd& rho_ref) const {
    Eigen::MatrixXd jr(ns * ns, rho_ref.cols());
    for (Eigen::Index j = 0; j < rho_ref.cols(); ++j) law->jacobian(rho_ref.col(j).data(), jr.col(j).data());
    return jr;
  }

  double power_limit(const Eigen::MatrixXd& rho_ref, const Eigen::VectorXd& v) const {
    return power_limit_with(reaction_jacobians(rho_ref), v);
  }
  // 2 / |lambda_max| of -mu V^-1 L + J_R with the per-cell reaction Jacobians jr (ns*ns x nc).
  double power_limit_with(const Eigen::MatrixXd& jr, const Eigen::VectorXd& v) const {
    std::mt19937_64 rng(12345);
    Eigen::MatrixXd x(ns, jr.cols()), y;
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rnd::uniform(rng, -1, 1);
    double lambda = 0;
    for (int it = 0; it < 300; ++it) {
      x /= x.norm();
      apply_jacobian(jr, v, x, y);
      lambda = y.norm();
      if (!(lambda > 0)) return std::numeric_limits<double>::infinity();
      x = y;
    }
    return 2.0 / lambda;
  }
  // Why cell j's state (m, with cell_rho = m / v filled) is bad: non-finite, negative beyond
  // round-off, or outside the law's domain; "" for a negative within round-off.
  std::string cell_problem(const Eigen::MatrixXd& m, const Eigen::VectorXd& v, int j) const {
    const double tol = 1e-12 * v[j] * (1 + m.col(j).cwiseAbs().maxCoeff() / v[j]);
    for (int s = 0; s < ns; ++s) {
      const double x = m(s, j);
      if (!std::isfinite(x)) return "m_" + names[s] + " is " + num(x);
      if (x < -tol) return "m_" + names[s] + " = " + num(x) + " is negative beyond round-off";
    }
    return law->domain_problem(cell_rho.data());
  }
  // The likely cause of a fixed-step blow-up (`limit`: the explicit stability limit at the
  // law's steady state).
  std::string blowup_cause(double dt, double limit) const {
    const double mu_max = *std::max_element(mu.begin(), mu.end());
    std::ostringstream msg;
    if (p.integrator == Integrator::Euler && dt > limit) {
      msg << "Likely cause: Δt_m = " << num(dt) << " exceeds the explicit stability limit ≈ " << num(limit)
          << " for γφ = " << num(mu_max) << " (use integrator = \"ros2\" or \"imex\", or dt < " << num(limit)
          << ")";
    } else if (p.integrator == Integrator::Euler) {
      msg << "Likely cause: the reactions themselves diverge (Δt_m = " << num(dt)
          << " is below the transport stability limit ≈ " << num(limit)
          << "); initial inhibitor near 0 makes m_A^2/m_I explode: use a smaller dt or raise init_mean.I";
    } else if (p.integrator == Integrator::Split) {
      msg << "Likely cause: the transport step Δt_m = " << num(dt)
          << " is too large for the state to stay positive; use a smaller dt";
    } else {
      msg << "Likely cause: the explicit reaction step is too large for γ = " << num(p.gamma)
          << " (γ Δt_m = " << num(p.gamma * dt) << "); use integrator = \"ros2\" or a smaller dt";
    }
    return msg.str();
  }
  // 2 / |lambda_max| of the linearised system at the current state (Turing::explicit_stability_limit).
  double limit_at_state(const Tissue& t, const Geometry& g) {
    sync_geometry(t, g);
    Eigen::MatrixXd r = t.state.m;
    for (int j = 0; j < t.num_cells(); ++j) r.col(j) /= g.cell_volume[j];
    return power_limit(r, g.cell_volume);
  }
  // The same at the law's uniform steady state (or the current state if the law has none).
  double limit_at_steady_state(const Tissue& t, const Geometry& g) {
    const auto ss = law->uniform_steady_state();
    if (ss.empty()) return limit_at_state(t, g);
    sync_geometry(t, g);
    Eigen::MatrixXd r(ns, t.num_cells());
    for (int s = 0; s < ns; ++s) r.row(s).setConstant(ss[s]);
    return power_limit(r, g.cell_volume);
  }
};

// One class per turing.integrator (integrators.cpp), chosen once when the Turing is built or a
// stage changes the integrator; each holds its own state (imex2 its BDF2 history, ros2 its
// Jacobian, BiCGSTAB and LU).
class ChemIntegrator {
 public:
  virtual ~ChemIntegrator() = default;
  virtual Integrator kind() const = 0;
  // Advances t.state.m over `duration` on the synced geometry g (Core::sync_geometry); h is the
  // configured step (Params::step()). Fills st (steps, t, dt, rejected, iterations, substeps).
  virtual void advance(Tissue& t, const Geometry& g, double duration, double h, Stats& st) = 0;
};
// The integrator of that kind, working on `core` (which must outlive it).
std::unique_ptr<ChemIntegrator> make_integrator(Integrator kind, Core& core);

}  // namespace tv::chem::detail
