#include "src/mechanics/mechanics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "geometry/validity.h"
#include "src/mechanics/implicit.h"
#include "src/mechanics/parallel.h"

namespace tv::mech {

namespace {
std::string num(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}
}  // namespace

std::unique_ptr<EnergyModel> make_model(const Params& p) {
  auto m = std::make_unique<EnergyModel>();
  m->add(std::make_unique<VolumeElasticity>(p.kv));
  if (p.kappa_s != 0) m->add(std::make_unique<SurfaceTension>(p.kappa_s));
  m->set_threads(resolve_threads(p.threads));
  return m;
}

// Scratch and the linearly implicit system, kept between calls.
struct Mechanics::Impl {
  Geometry g;
  Eigen::Matrix3Xd G, F, V, X0, k1, k2, k3, k4, Xs, E;
  // Cache of the last evaluation (U, V at cached_X with cached_veq).
  bool cache_valid = false;
  Positions cached_X;
  std::vector<double> cached_veq;
  double cached_U = 0;
  Eigen::Matrix3Xd cached_V;
  // Linearly implicit Euler (Woodbury form, see implicit.h).
  LinearlyImplicitSystem implicit;
  bool implicit_ready = false;
  Eigen::Matrix3Xd vol_grad;
  Eigen::VectorXd w;
  long solver_iterations = 0;
};

Mechanics::Mechanics(const Params& p) : p_(p), impl_(std::make_unique<Impl>()) {
  validate(p_);
  model_ = make_model(p_);
  if (p_.solver == "iterative")
    solver_ = std::make_unique<IterativeFrictionSolver>(p_.tolerance, p_.max_iterations);
  rk_dt_ = p_.dt;
}

Mechanics::~Mechanics() = default;

void Mechanics::set_params(const Params& p, const tv::Tissue& t) {
  validate(p);
  const bool model_same = p.kv == p_.kv && p.kappa_s == p_.kappa_s && p.threads == p_.threads;
  const bool friction_same = p.eta_c == p_.eta_c && p.solver == p_.solver && p.integrator == p_.integrator &&
                             p.tolerance == p_.tolerance && p.max_iterations == p_.max_iterations;
  p_ = p;
  rk_dt_ = std::clamp(rk_dt_, p_.dt_min, p_.dt_max);
  if (!model_same) {
    model_ = make_model(p_);
    model_->topology_changed(t.topo);
    impl_->cache_valid = false;  // the cached energy and velocities were for the old terms
    impl_->implicit_ready = false;
  }
  if (!friction_same) {
    if (p_.solver == "iterative") solver_ = std::make_unique<IterativeFrictionSolver>(p_.tolerance, p_.max_iterations);
    else solver_.reset();
    topology_changed(t);
  }
}

void Mechanics::topology_changed(const tv::Tissue& t) {
  op_.build(t.topo, p_.eta_c);
  model_->topology_changed(t.topo);
  if (!solver_ || p_.integrator == "implicit" || p_.solver == "direct") {
    if (!direct_) {
      direct_ = std::make_unique<DirectFrictionSolver>();
      direct_->set_threads(model_->threads());
    }
    direct_->set_cell_ids(t.state.id, t.state.parent);
    direct_->topology_changed(op_);
  } else {
    direct_.reset();
  }
  if (solver_) solver_->topology_changed(op_);
  impl_->cache_valid = false;
  impl_->implicit_ready = false;
  impl_->V.resize(3, 0);
  topo_version_ = t.topology_version;
  topo_owner_ = &t;
}

void Mechanics::save_state(const tv::Tissue& t, StateMap& out) const {
  const Impl& m = *impl_;
  state::put(out, "mechanics.rk_dt", rk_dt_);
  state::put(out, "mechanics.steps", total_steps_);
  state::put(out, "mechanics.time", total_time_);
  const bool current =
      topo_owner_ == &t && topo_version_ == t.topology_version && op_.num_vertices() == t.num_vertices();
  out.erase("mechanics.warm_start");
  out.erase("mechanics.cached_U");
  out.erase("mechanics.cached_V");
  out.erase("mechanics.friction_order");
  if (!current) return;
  // the direct solver's elimination order depends on the run's history (friction.h)
  if (direct_)
    if (const std::string o = direct_->ordering_state(); !o.empty()) out["mechanics.friction_order"] = o;
  if (solver_ && m.V.cols() == t.num_vertices()) state::put(out, "mechanics.warm_start", m.V);
  if (m.cache_valid && m.cached_X.cols() == t.X.cols() && m.cached_X == t.X && m.cached_veq == t.state.v_eq) {
    state::put(out, "mechanics.cached_U", m.cached_U);
    state::put(out, "mechanics.cached_V", m.cached_V);
  }
}

void Mechanics::load_state(const tv::Tissue& t, const StateMap& in) {
  ensure_topology(t);
  Impl& m = *impl_;
  if (state::get(in, "mechanics.rk_dt", rk_dt_) && !(rk_dt_ > 0))
    state::bad("mechanics.rk_dt", "must be > 0");
  state::get(in, "mechanics.steps", total_steps_);
  state::get(in, "mechanics.time", total_time_);
  state::get(in, "mechanics.warm_start", m.V, t.num_vertices());
  if (const auto it = in.find("mechanics.friction_order"); it != in.end() && direct_) {
    direct_->set_cell_ids(t.state.id, t.state.parent);
    direct_->restore_ordering(it->second, op_);
  }
  double U = 0;
  if (state::get(in, "mechanics.cached_U", U) &&
      state::get(in, "mechanics.cached_V", m.cached_V, t.num_vertices())) {
    m.cache_valid = true;
    m.cached_U = U;
    m.cached_X = t.X;
    m.cached_veq = t.state.v_eq;
  }
}

void Mechanics::ensure_topology(const tv::Tissue& t) {
  if (topo_owner_ != &t || topo_version_ != t.topology_version || op_.num_vertices() != t.num_vertices())
    topology_changed(t);
  if (static_cast<int>(t.state.v_eq.size()) != t.num_cells())
    throw SimulationError("mechanics: the tissue has " + std::to_string(t.num_cells()) + " cells but " +
                          std::to_string(t.state.v_eq.size()) + " equilibrium volumes");
  for (int j = 0; j < t.num_cells(); ++j)
    if (!(t.state.v_eq[j] > 0) || !std::isfinite(t.state.v_eq[j]))
      throw SimulationError("mechanics: cell " + std::to_string(j) + " has v_eq = " + num(t.state.v_eq[j]) +
                            " (must be > 0)");
}

double Mechanics::energy(const tv::Tissue& t) const {
  Geometry g;
  return model_->energy(t.topo, t.X, t.state.v_eq, g);
}

double Mechanics::energy_and_gradient(const tv::Tissue& t, Eigen::Matrix3Xd& grad) {
  return model_->energy_and_gradient(t.topo, t.X, t.state.v_eq, impl_->g, grad);
}

double Mechanics::velocity(const tv::Tissue& t, const Positions& X, Eigen::Matrix3Xd& V) {
  ensure_topology(t);
  Impl& m = *impl_;
  const double U = model_->energy_and_gradient(t.topo, X, t.state.v_eq, m.g, m.G);
  m.F = -m.G;
  if (!m.F.allFinite()) {
    V.setConstant(3, X.cols(), std::numeric_limits<double>::quiet_NaN());
    return U;
  }
  if (solver_) {
    if (V.cols() != X.cols()) V = m.V.cols() == X.cols() ? m.V : Eigen::Matrix3Xd::Zero(3, X.cols());
    m.solver_iterations += solver_->solve(op_, m.F, V);
    m.V = V;  // warm start of the next solve
  } else {
    m.solver_iterations += direct_->solve(op_, m.F, V);
  }
  return U;
}

double Mechanics::explicit_stability_limit(const tv::Tissue& t, int iterations) {
  ensure_topology(t);
  if (!direct_) {
    direct_ = std::make_unique<DirectFrictionSolver>();
    direct_->set_threads(model_->threads());
    direct_->topology_changed(op_);
  }
  Impl& m = *impl_;
  compute_mechanics_geometry(t.topo, t.X, m.g);
  if (!model_->volume_stiffness(t.topo, t.X, t.state.v_eq, m.g, m.w)) return INFINITY;
  cell_volume_gradients(t.topo, t.X, m.g, m.vol_grad);
  const Compiled& c = t.topo;
  auto apply_H = [&](const Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& y) {
    y.setZero(3, x.cols());
    for (int j = 0; j < c.num_cells; ++j) {
      double s = 0;
      for (int p = c.cellv_ptr[j]; p < c.cellv_ptr[j + 1]; ++p) s += m.vol_grad.col(p).dot(x.col(c.cellv_idx[p]));
      s *= m.w[j];
      for (int p = c.cellv_ptr[j]; p < c.cellv_ptr[j + 1]; ++p) y.col(c.cellv_idx[p]) += s * m.vol_grad.col(p);
    }
  };
  // Power iteration for H x = lambda M x, started from a fixed pseudo-random vector.
  Eigen::Matrix3Xd x(3, t.num_vertices()), y, z, Mx;
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  for (int i = 0; i < x.size(); ++i) {
    s ^= s << 13, s ^= s >> 7, s ^= s << 17;
    x.data()[i] = static_cast<double>(s >> 11) / 9007199254740992.0 - 0.5;
  }
  double lambda = 0;
  for (int it = 0; it < iterations; ++it) {
    apply_H(x, y);
    direct_->solve(op_, y, z);
    const double zn = z.norm();
    if (!(zn > 0)) return INFINITY;
    x = z / zn;
    apply_H(x, y);
    op_.apply(x, Mx);
    const double xMx = (x.array() * Mx.array()).sum();
    if (xMx > 0) lambda = (x.array() * y.array()).sum() / xMx;
  }
  return lambda > 0 ? 2.0 / lambda : INFINITY;
}

namespace {

// First cell containing vertex v (for messages).
int cell_of_vertex(const Compiled& c, int v) {
  for (int j = 0; j < c.num_cells; ++j)
    for (int p = c.cellv_ptr[j]; p < c.cellv_ptr[j + 1]; ++p)
      if (c.cellv_idx[p] == v) return j;
  return -1;
}

// The cell whose vertices moved most (mean displacement) between X0 and X1.
int most_moved_cell(const Compiled& c, const Positions& X0, const Positions& X1) {
  int best = 0;
  double bd = -1;
  for (int j = 0; j < c.num_cells; ++j) {
    double d = 0;
    for (int p = c.cellv_ptr[j]; p < c.cellv_ptr[j + 1]; ++p)
      d += (X1.col(c.cellv_idx[p]) - X0.col(c.cellv_idx[p])).norm();
    d /= std::max(1, c.cellv_ptr[j + 1] - c.cellv_ptr[j]);
    if (!(d <= bd)) {
      bd = d;
      best = j;
    }
  }
  return best;
}

std::string cell_name(const tv::Tissue& t, int j) {
  if (j < 0) return "no cell";
  std::string s = "cell " + std::to_string(j);
  if (j < static_cast<int>(t.state.id.size())) s += " (id " + std::to_string(t.state.id[j]) + ")";
  return s;
}

}  // namespace

StepStats Mechanics::advance(tv::Tissue& t, double duration) {
  ensure_topology(t);
  if (!(duration >= 0) || !std::isfinite(duration))
    throw InvalidInput("mechanics: advance() needs a finite duration >= 0 (got " + num(duration) + ")");
  Impl& m = *impl_;
  const Compiled& c = t.topo;
  StepStats st;
  const long iterations_before = m.solver_iterations;

  // U and V at the current state, reusing the last evaluation when X and v_eq are unchanged.
  double U;
  if (m.cache_valid && m.cached_X.cols() == t.X.cols() && m.cached_X == t.X && m.cached_veq == t.state.v_eq) {
    U = m.cached_U;
    m.k1 = m.cached_V;
  } else {
    m.k1 = m.V;
    U = velocity(t, t.X, m.k1);
    ++st.force_evaluations;
    if (!t.X.allFinite() || !std::isfinite(U))
      throw SimulationError("mechanics: step " + std::to_string(total_steps_) + " (t = " + num(total_time_) +
                            "): the tissue given to the mechanics already has non-finite positions or energy");
  }

  // Checks a trial state (positions Xn, energy Un, geometry in m.g at Xn); returns "" when valid.
  auto problem = [&](const Positions& Xn, double Un, double Uold) -> std::string {
    for (int i = 0; i < Xn.cols(); ++i)
      if (!Xn.col(i).allFinite())
        return "vertex " + std::to_string(i) + " of " + cell_name(t, cell_of_vertex(c, i)) +
               " has a non-finite position";
    int worst = -1;
    double worst_ratio = INFINITY;
    for (int j = 0; j < c.num_cells; ++j) {
      const double r = m.g.cell_volume[j] / t.state.v_eq[j];
      if (!(r >= worst_ratio)) {
        worst_ratio = r;
        worst = j;
      }
    }
    if (!(worst_ratio > 0))
      return cell_name(t, worst) + " is inverted (volume " + num(m.g.cell_volume[worst]) + ")";
    if (worst_ratio < p_.collapse_fraction) {
      // A collapsing cell: now pay for the exact orientation test.
      Geometry full;
      compute_geometry(c, Xn, full);
      const ValidityReport rep = check_geometry(c, Xn, full);
      if (rep.inverted_cells > 0 || rep.degenerate_faces > 0)
        return cell_name(t, worst) + " collapsed to volume " + num(m.g.cell_volume[worst]) +
               " and the exact check fails: " + (rep.problems.empty() ? "" : rep.problems.front());
    }
    if (!std::isfinite(Un)) return "the energy is not finite";
    if (p_.check_energy && Un > Uold + p_.energy_rise_tol * (std::abs(Uold) + 1.0))
      return "the energy rose from " + num(Uold) + " to " + num(Un) + " (by " + num(Un - Uold) + ", " +
             num((Un - Uold) / (std::abs(Uold) + 1.0)) + " relative) in a pure relaxation (v_eq fixed); " +
             cell_name(t, most_moved_cell(c, m.X0, Xn)) + " moved most";
    return "";
  };
  auto fail = [&](const std::string& what, double h) -> SimulationError {
    t.X = m.X0;  // leave the last valid state
    m.cache_valid = false;
    std::string cause;
    const double lim = explicit_stability_limit(t);
    if (p_.integrator == "euler" && h > 0.9 * lim)
      cause = "dt_v = " + num(h) + " exceeds the explicit stability limit ~ " + num(lim) + " for k_v = " +
              num(p_.kv) + " (use integrator = \"implicit\" or \"rk\", or dt < " + num(0.5 * lim) + ")";
    else if (p_.integrator == "euler")
      cause = "dt_v = " + num(h) + " is below the estimated explicit stability limit ~ " + num(lim) +
              ": the tissue is probably tangled or the energy terms are inconsistent";
    else
      cause = "the " + p_.integrator + " integrator could not find a valid step above dt_min = " +
              num(p_.dt_min) + " (explicit stability limit ~ " + num(lim) + ")";
    return SimulationError("mechanics: step " + std::to_string(total_steps_ + 1) + " (t = " +
                           num(total_time_ + h) + "): " + what + "; likely cause: " + cause);
  };

  // Step doubling (euler, implicit): every error_every-th accepted step is sampled; the full step's
  // local error is 2 |X_full - X_half,half| (Richardson, order 1: the two half steps carry half
  // the full step's error), accumulated as mean sample x steps in error_estimate().
  auto sample_due = [&] {
    ++err_steps_;
    return p_.error_every > 0 && total_steps_ % p_.error_every == 0;
  };
  auto record_sample = [&](const Positions& full, const Positions& half2) {
    const double e = 2 * (full - half2).colwise().norm().maxCoeff();
    err_sum_ += std::isfinite(e) ? e : INFINITY;
    ++err_samples_;
  };

  double done = 0;
  const double eps = 1e-12 * std::max(1.0, duration);
  while (duration - done > eps) {
    const double remaining = duration - done;
    m.X0 = t.X;
    if (p_.integrator == "euler") {
      const double h = std::min(p_.dt, remaining);
      t.X = m.X0 + h * m.k1;
      m.k2 = m.k1;
      const double Un = velocity(t, t.X, m.k2);
      ++st.force_evaluations;
      const std::string bad = problem(t.X, Un, U);
      if (!bad.empty()) throw fail(bad, h);
      if (sample_due()) {
        // Two half steps from X0 (one extra force evaluation). The solver's warm start is kept,
        // so the sample does not change the run.
        const Eigen::Matrix3Xd warm = m.V;
        m.Xs = m.X0 + (0.5 * h) * m.k1;
        m.k3 = m.k1;
        velocity(t, m.Xs, m.k3);
        m.Xs += (0.5 * h) * m.k3;
        m.V = warm;
        record_sample(t.X, m.Xs);
      }
      U = Un;
      m.k1.swap(m.k2);
      done += h;
      st.last_dt = h;
    } else if (p_.integrator == "rk") {
      // Bogacki-Shampine 3(2), first same as last; error = max vertex displacement error.
      const double tol = p_.rk_tolerance > 0 ? p_.rk_tolerance : p_.tolerance;
      const bool truncated = remaining < rk_dt_;
      double h = truncated ? remaining : rk_dt_;
      for (;;) {
        if (h < p_.dt_min) throw fail("the adaptive step fell below dt_min", h);
        m.Xs = m.X0 + (0.5 * h) * m.k1;
        m.k2 = m.k1;
        velocity(t, m.Xs, m.k2);
        m.Xs = m.X0 + (0.75 * h) * m.k2;
        m.k3 = m.k2;
        velocity(t, m.Xs, m.k3);
        t.X = m.X0 + h * ((2.0 / 9.0) * m.k1 + (1.0 / 3.0) * m.k2 + (4.0 / 9.0) * m.k3);
        m.k4 = m.k3;
        const double Un = velocity(t, t.X, m.k4);
        st.force_evaluations += 3;
        m.E = h * ((-5.0 / 72.0) * m.k1 + (1.0 / 12.0) * m.k2 + (1.0 / 9.0) * m.k3 - 0.125 * m.k4);
        const double err = m.E.colwise().norm().maxCoeff();
        const double ratio = err / tol;
        const bool finite = std::isfinite(ratio);
        const std::string bad = finite ? problem(t.X, Un, U) : "non-finite stage";
        const double grow = finite && ratio > 0 ? 0.9 * std::pow(ratio, -1.0 / 3.0) : 5.0;
        if (bad.empty() && ratio <= 1.0) {
          err_sum_ += err;
          ++err_samples_;
          U = Un;
          m.k1.swap(m.k4);
          done += h;
          st.last_dt = h;
          // A step cut short to end the call must not shrink the carried step.
          const double next = std::min(p_.dt_max, h * std::clamp(grow, 0.2, 5.0));
          if (!truncated || next < rk_dt_) rk_dt_ = next;
          break;
        }
        ++st.rejected;
        h *= bad.empty() ? std::clamp(grow, 0.1, 0.9) : 0.25;
        rk_dt_ = std::min(rk_dt_, h);
        t.X = m.X0;
      }
    } else {  // implicit
      double h = std::min(p_.dt, remaining);
      for (;;) {
        if (h < p_.dt_min) throw fail("the implicit step fell below dt_min", h);
        // F and the Gauss-Newton volume Hessian at X0.
        model_->energy_and_gradient(c, m.X0, t.state.v_eq, m.g, m.G);
        m.F = -m.G;
        model_->volume_stiffness(c, m.X0, t.state.v_eq, m.g, m.w);
        cell_volume_gradients(c, m.X0, m.g, m.vol_grad);
        if (!m.implicit_ready) {
          m.implicit.topology_changed(op_);
          m.implicit_ready = true;
        }
        if (!m.implicit.solve(op_, m.vol_grad, m.w, h, m.F, m.E))
          throw fail("the linearly implicit system could not be solved", h);
        t.X = m.X0 + m.E;
        // Only the energy at the trial state: the next step's gradient is taken at X0 anyway.
        const double Un = model_->energy(c, t.X, t.state.v_eq, m.g);
        ++st.force_evaluations;
        const std::string bad = problem(t.X, Un, U);
        if (bad.empty()) {
          if (sample_due()) {
            // Two half steps from X0: the first reuses F and H at X0, the second re-evaluates them
            // at the midpoint (one extra gradient, two extra factorisations). Everything this
            // touches (m.g, G, F, w, vol_grad, the implicit system's values, factor and scratch)
            // is rebuilt from scratch before its next use on the main path, so the run is
            // unchanged. A failed half step makes the sample (and the estimate) infinite.
            bool ok = m.implicit.solve(op_, m.vol_grad, m.w, 0.5 * h, m.F, m.k2);
            m.Xs = m.X0 + m.k2;
            if (ok) {
              model_->energy_and_gradient(c, m.Xs, t.state.v_eq, m.g, m.G);
              m.F = -m.G;
              ok = model_->volume_stiffness(c, m.Xs, t.state.v_eq, m.g, m.w);
              cell_volume_gradients(c, m.Xs, m.g, m.vol_grad);
              ok = ok && m.implicit.solve(op_, m.vol_grad, m.w, 0.5 * h, m.F, m.k3);
              if (ok) m.Xs += m.k3;
            }
            if (!ok) m.Xs.setConstant(std::numeric_limits<double>::quiet_NaN());
            record_sample(t.X, m.Xs);
          }
          U = Un;
          done += h;
          st.last_dt = h;
          break;
        }
        ++st.rejected;
        h *= 0.5;
        t.X = m.X0;
      }
    }
    ++st.steps;
    ++total_steps_;
    std::vector<std::pair<int, int>> crossing;
    if (p_.reconnect) crossing = topo::edges_crossing(c, m.X0, t.X, p_.reconnect_level * p_.reconnect->dl_th);
    if (!crossing.empty()) {
      // Edges crossed the level in this step: reconnect them now (Params::reconnect).
      const topo::OpStats ops = topo::reconnect_edges(t, *p_.reconnect, crossing);
      crossing_ops_ += ops;
      ++st.reconnection_passes;
      if (ops.ih + ops.hi > 0) {
        // A new network: its operators, and U and the velocity there. The energy check of the
        // next step compares with this U (a reconnection may change U; the flow after it may not).
        topology_changed(t);
        m.k1.resize(3, 0);
        U = velocity(t, t.X, m.k1);
        ++st.force_evaluations;
        if (!t.X.allFinite() || !std::isfinite(U))
          throw SimulationError("mechanics: step " + std::to_string(total_steps_) + " (t = " +
                                num(total_time_ + done) + "): non-finite energy after a reconnection");
      }
    }
  }
  total_time_ += duration;
  if (p_.integrator == "implicit" && st.steps > 0) {
    U = velocity(t, t.X, m.k1);
    ++st.force_evaluations;
  }
  st.solver_iterations = m.solver_iterations - iterations_before;
  m.cache_valid = true;
  m.cached_X = t.X;
  m.cached_veq = t.state.v_eq;
  m.cached_U = U;
  m.cached_V = m.k1;
  st.energy = U;
  st.max_speed = m.k1.cols() ? m.k1.colwise().norm().maxCoeff() : 0.0;
  return st;
}

topo::OpStats Mechanics::take_reconnection_ops() {
  topo::OpStats out;
  std::swap(out, crossing_ops_);
  return out;
}

ErrorEstimate Mechanics::error_estimate() const {
  ErrorEstimate e;
  e.samples = err_samples_;
  if (p_.integrator == "rk") {
    e.absolute = err_sum_;
    e.method = "rk: sum over accepted steps of the Bogacki-Shampine embedded error (max vertex displacement)";
  } else if (err_samples_ > 0) {  // euler, implicit
    e.absolute = err_sum_ / static_cast<double>(err_samples_) * static_cast<double>(err_steps_);
    e.method = p_.integrator + ": step doubling on every " + std::to_string(p_.error_every) +
               "th step (Richardson, order 1), mean local error x steps (max vertex displacement)";
  } else {
    e.absolute = total_steps_ > 0 ? std::numeric_limits<double>::quiet_NaN() : 0;
    e.method = p_.integrator + ": not estimated (no samples)";
  }
  return e;
}

}  // namespace tv::mech
