#include "src/mechanics/mechanics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "geometry/validity.h"
#include "src/mechanics/energy_terms.h"
#include "src/mechanics/implicit.h"
#include "src/mechanics/integrators.h"
#include "src/mechanics/parallel.h"

namespace tv::mech {

namespace {
std::string num(double x) {
  char b[64];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}
DirectFrictionSolver::Ordering ordering_of(const std::string& name) {
  return name == "amd" ? DirectFrictionSolver::Ordering::Amd : DirectFrictionSolver::Ordering::NestedDissection;
}
}  // namespace

std::unique_ptr<EnergyModel> make_model(const Params& p) {
  auto m = std::make_unique<EnergyModel>();
  for (const auto& e : energy_terms())
    if (auto term = e.make(p)) m->add(std::move(term));
  m->set_threads(resolve_threads(p.threads));
  return m;
}

// The evaluation cache, the warm start and the step loop's scratch, kept between calls.
struct Mechanics::Impl {
  StepScratch s;
  Eigen::Matrix3Xd V;  // the iterative solver's warm start
  // Cache of the last evaluation (U, V at cached_X with cached_veq).
  bool cache_valid = false;
  Positions cached_X;
  std::vector<double> cached_veq;
  double cached_U = 0;
  Eigen::Matrix3Xd cached_V;
  // False when the last call ended without the velocity (StepEnv::may_skip_last_velocity):
  // cached_U (and X, v_eq) hold, cached_V is computed when it is first needed.
  bool cached_has_V = true;
  // The last call started from another v_eq than the one before it ended with (growth): the
  // next call's end velocity will probably not be used either, so the euler step may skip it.
  bool veq_moves = false;
  long solver_iterations = 0;
  // the geometry cache's stamp on its way in (the model's pass positions, adopt_by_swap), then
  // the cache's old stamp, which the next take_pass_positions hands back to the model: three
  // buffers in rotation, none reallocated while the size stays
  Positions adopt_X;
};

Mechanics::Mechanics(const Params& p) : p_(p), impl_(std::make_unique<Impl>()) {
  validate(p_);
  model_ = make_model(p_);
  if (p_.solver == "iterative")
    solver_ = std::make_unique<IterativeFrictionSolver>(p_.tolerance, p_.max_iterations);
  integrator_ = make_integrator(integrator_kind(p_.integrator));
  rk_dt_ = p_.dt;
}

Mechanics::~Mechanics() = default;

void Mechanics::set_params(const Params& p, const tv::Tissue& t) {
  validate(p);
  const bool model_same =
      p.kv == p_.kv && p.kappa_s == p_.kappa_s && p.terms == p_.terms && p.threads == p_.threads;
  const bool friction_same = p.eta_c == p_.eta_c && p.solver == p_.solver && p.ordering == p_.ordering &&
                             p.integrator == p_.integrator &&
                             p.tolerance == p_.tolerance && p.max_iterations == p_.max_iterations;
  p_ = p;
  rk_dt_ = std::clamp(rk_dt_, p_.dt_min, p_.dt_max);
  if (const IntegratorKind k = integrator_kind(p_.integrator); k != integrator_->kind())
    integrator_ = make_integrator(k);
  if (!model_same) {
    model_ = make_model(p_);
    model_->topology_changed(t.topo);
    impl_->cache_valid = false;  // the cached energy and velocities were for the old terms
    integrator_->invalidate();
  }
  if (!friction_same) {
    if (p_.solver == "iterative")
      solver_ = std::make_unique<IterativeFrictionSolver>(p_.tolerance, p_.max_iterations);
    else
      solver_.reset();
    topology_changed(t);
  }
}

DirectFrictionSolver& Mechanics::direct_solver() {
  if (!direct_) {
    direct_ = std::make_unique<DirectFrictionSolver>();
    direct_->set_threads(model_->threads());
  }
  direct_->set_ordering(ordering_of(p_.ordering));  // a changed key takes effect at the next fresh ordering
  direct_->refresh_fill = p_.fresh_order_fill;
  return *direct_;
}

void Mechanics::topology_changed(const tv::Tissue& t) { topology_changed(t, false); }

void Mechanics::topology_changed(const tv::Tissue& t, bool defer_factor) {
  op_.build(t.topo, p_.eta_c);
  model_->topology_changed(t.topo);
  // the direct solver: the friction solve itself, or the implicit step's and the stability estimate's
  factor_pending_ = false;
  if (!solver_ || integrator_->kind() == IntegratorKind::Implicit) {
    const bool defer = defer_factor && direct_;
    direct_solver();
    factor_pending_ = true;  // the factor's refresh: now, or at its first use (settle_factor)
    if (!defer) settle_factor(t);
  } else {
    direct_.reset();
  }
  if (solver_) solver_->topology_changed(op_);
  impl_->cache_valid = false;
  integrator_->invalidate();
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
  settle_factor(t);  // the order a deferred refresh will find: the same as if it had run at once
  // the direct solver's elimination order depends on the run's history (friction.h)
  if (direct_)
    if (const std::string o = direct_->ordering_state(); !o.empty()) out["mechanics.friction_order"] = o;
  if (solver_ && m.V.cols() == t.num_vertices()) state::put(out, "mechanics.warm_start", m.V);
  if (m.cache_valid && m.cached_X.cols() == t.X.cols() && m.cached_X == t.X && m.cached_veq == t.state.v_eq) {
    if (!m.cached_has_V) complete_cache(t);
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
    direct_->restore_ordering(it->second, op_);  // a full factorisation in the saved order
    factor_pending_ = false;
  }
  double U = 0;
  if (state::get(in, "mechanics.cached_U", U) &&
      state::get(in, "mechanics.cached_V", m.cached_V, t.num_vertices())) {
    m.cache_valid = true;
    m.cached_has_V = true;
    m.cached_U = U;
    m.cached_X = t.X;
    m.cached_veq = t.state.v_eq;
  }
}

// The velocity of the cached state, left out at the end of the last call (velocity()'s own
// evaluation on the unchanged topology; only the evaluation scratch is overwritten).
void Mechanics::complete_cache(const tv::Tissue& t) const {
  evaluate_velocity(t, t.X, impl_->cached_V);
  impl_->cached_has_V = true;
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
  return model_->energy_and_gradient(t.topo, t.X, t.state.v_eq, impl_->s.g, grad);
}

double Mechanics::velocity(const tv::Tissue& t, const Positions& X, Eigen::Matrix3Xd& V) {
  ensure_topology(t);
  return evaluate_velocity(t, X, V);
}

double Mechanics::evaluate_velocity(const tv::Tissue& t, const Positions& X, Eigen::Matrix3Xd& V) const {
  Impl& m = *impl_;
  StepScratch& s = m.s;
  const double U = model_->energy_and_gradient(t.topo, X, t.state.v_eq, s.g, s.G);
  const int thr = model_->threads();
  negate_columns(s.F, s.G, thr);
  if (!all_finite_columns(s.F, thr)) {
    V.setConstant(3, X.cols(), std::numeric_limits<double>::quiet_NaN());
    return U;
  }
  if (solver_) {
    if (V.cols() != X.cols()) V = m.V.cols() == X.cols() ? m.V : Eigen::Matrix3Xd::Zero(3, X.cols());
    m.solver_iterations += solver_->solve(op_, s.F, V);
    m.V = V;  // warm start of the next solve
  } else {
    settle_factor(t);
    m.solver_iterations += direct_->solve(op_, s.F, V);
  }
  return U;
}

void Mechanics::settle_factor(const tv::Tissue& t) const {
  if (!factor_pending_) return;
  factor_pending_ = false;
  direct_->set_cell_ids(t.state.id, t.state.parent);
  direct_->topology_changed(op_);
}

double Mechanics::explicit_stability_limit(const tv::Tissue& t, int iterations) {
  ensure_topology(t);
  settle_factor(t);
  if (!direct_) direct_solver().topology_changed(op_);
  StepScratch& m = impl_->s;
  compute_mechanics_geometry(t.topo, t.X, m.g);
  model_->forget_pass();  // m.g written outside the model
  if (!model_->volume_stiffness(t.topo, t.X, t.state.v_eq, m.g, m.w)) return INFINITY;
  cell_volume_gradients(t.topo, t.X, m.g, m.vol_grad);
  const Compiled& c = t.topo;
  auto apply_H = [&](const Eigen::Matrix3Xd& x, Eigen::Matrix3Xd& y) {
    y.setZero(3, x.cols());
    for (int j = 0; j < c.num_cells; ++j) {
      double s = 0;
      for (int p = c.cellv_ptr[j]; p < c.cellv_ptr[j + 1]; ++p)
        s += m.vol_grad.col(p).dot(x.col(c.cellv_idx[p]));
      s *= m.w[j];
      for (int p = c.cellv_ptr[j]; p < c.cellv_ptr[j + 1]; ++p)
        y.col(c.cellv_idx[p]) += s * m.vol_grad.col(p);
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

std::string Mechanics::trial_problem(const tv::Tissue& t, const Positions& Xn, double Un, double Uold) const {
  const Compiled& c = t.topo;
  const StepScratch& m = impl_->s;
  if (!all_finite_columns(Xn, model_->threads()))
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
}

SimulationError Mechanics::step_failure(tv::Tissue& t, const std::string& what, double h) {
  t.X = impl_->s.X0;  // leave the last valid state
  impl_->cache_valid = false;
  std::string cause;
  const double lim = explicit_stability_limit(t);
  const bool euler = integrator_->kind() == IntegratorKind::Euler;
  if (euler && h > 0.9 * lim)
    cause = "dt_v = " + num(h) + " exceeds the explicit stability limit ~ " + num(lim) +
            " for k_v = " + num(p_.kv) + " (use integrator = \"implicit\" or \"rk\", or dt < " +
            num(0.5 * lim) + ")";
  else if (euler)
    cause = "dt_v = " + num(h) + " is below the estimated explicit stability limit ~ " + num(lim) +
            ": the tissue is probably tangled or the energy terms are inconsistent";
  else
    cause = std::string("the ") + integrator_->name() +
            " integrator could not find a valid step above dt_min = " + num(p_.dt_min) +
            " (explicit stability limit ~ " + num(lim) + ")";
  return SimulationError("mechanics: step " + std::to_string(total_steps_ + 1) +
                         " (t = " + num(total_time_ + h) + "): " + what + "; likely cause: " + cause);
}

// U and V (into k1) at the current state, reusing the last evaluation when X and v_eq are unchanged.
double Mechanics::start_state(const tv::Tissue& t, StepStats& st) {
  Impl& m = *impl_;
  const bool veq_same = m.cached_veq == t.state.v_eq;
  if (m.cache_valid && same_bits_columns(m.cached_X, t.X, model_->threads()) && veq_same) {
    m.veq_moves = false;
    if (!m.cached_has_V) {  // left out at the end of the last call: needed after all
      complete_cache(t);
      ++st.force_evaluations;
    }
    copy_columns(m.s.k1, m.cached_V, model_->threads());
    return m.cached_U;
  }
  // v_eq changed since the last call ended (growth; not the first call): the end velocity of
  // this call will probably be stale too. Only with the direct solver (the iterative solver's
  // warm start would change).
  m.veq_moves = !m.cached_veq.empty() && !veq_same && !solver_;
  m.s.k1 = m.V;
  const double U = velocity(t, t.X, m.s.k1);
  ++st.force_evaluations;
  if (!t.X.allFinite() || !std::isfinite(U))
    throw SimulationError("mechanics: step " + std::to_string(total_steps_) + " (t = " + num(total_time_) +
                          "): the tissue given to the mechanics already has non-finite positions or energy");
  return U;
}

// Reconnection at threshold crossings (Params::reconnect) after an accepted step from X0 to t.X;
// `done`: the time advanced in this call. After a topology change U and k1 are re-evaluated
// (the energy check of the next step compares with this U: a reconnection may change U; the
// flow after it may not). energy_only (the call's last step while v_eq moves, as the euler
// step's skip): U from the forward pass alone, the same bits as velocity()'s; k1 is left stale
// and the next call, or save_state, computes the velocity if it is needed after all.
bool Mechanics::reconnect_crossings(tv::Tissue& t, StepStats& st, double done, double& U, bool energy_only) {
  if (!p_.reconnect) return false;
  StepScratch& m = impl_->s;
  const auto crossing = topo::edges_crossing(t.topo, m.X0, t.X, p_.reconnect_level * p_.reconnect->dl_th);
  if (crossing.empty()) return false;
  topo::OpStats ops = topo::reconnect_edges(t, *p_.reconnect, crossing);
  topo::stamp_events(ops, total_time_ + done);  // reconnection.log: the step's end time
  crossing_ops_ += ops;
  ++st.reconnection_passes;
  if (ops.ih + ops.hi == 0) return false;
  // energy_only: no solve follows in this call, so the friction factor's refresh waits for its
  // first use, usually the next topology change (a division in the same coupling step: one
  // refactorisation for both)
  topology_changed(t, energy_only);
  m.k1.resize(3, 0);
  U = energy_only ? model_->energy(t.topo, t.X, t.state.v_eq, m.g) : velocity(t, t.X, m.k1);
  ++st.force_evaluations;
  if (!t.X.allFinite() || !std::isfinite(U))
    throw SimulationError("mechanics: step " + std::to_string(total_steps_) +
                          " (t = " + num(total_time_ + done) + "): non-finite energy after a reconnection");
  return true;
}

StepStats Mechanics::advance(tv::Tissue& t, double duration) {
  ensure_topology(t);
  if (!(duration >= 0) || !std::isfinite(duration))
    throw InvalidInput("mechanics: advance() needs a finite duration >= 0 (got " + num(duration) + ")");
  Impl& m = *impl_;
  StepStats st;
  const long iterations_before = m.solver_iterations;
  double U = start_state(t, st);
  StepEnv env{
      t,
      p_,
      *model_,
      op_,
      m.s,
      m.V,
      st,
      err_,
      rk_dt_,
      total_steps_,
      [this, &t](const Positions& X, Eigen::Matrix3Xd& V) { return velocity(t, X, V); },
      [this, &t](const Positions& Xn, double Un, double Uold) { return trial_problem(t, Xn, Un, Uold); },
      [this, &t](const std::string& what, double h) { return step_failure(t, what, h); }};
  env.may_skip_last_velocity = m.veq_moves;
  env.velocity_reads_start = solver_ != nullptr;
  double done = 0;
  const double eps = 1e-12 * std::max(1.0, duration);
  env.duration = duration;
  env.end_tolerance = eps;
  while (duration - done > eps) {
    copy_columns(m.s.X0, t.X, model_->threads());
    env.done = done;
    const double h = integrator_->step(env, duration - done, U);
    done += h;
    if (env.velocity_skipped && duration - done > eps) {  // cannot happen (the step's end test is the loop's)
      U = velocity(t, t.X, m.s.k1);
      env.velocity_skipped = false;
    }
    st.last_dt = h;
    ++st.steps;
    ++total_steps_;
    // at the call's end while v_eq moves, the velocity after a reconnection would be thrown away
    // like the euler step's (start_state evaluates it at the new v_eq)
    const bool last = !(duration - done > eps);
    const bool energy_only = env.may_skip_last_velocity && last && !integrator_->velocity_is_lazy();
    if (reconnect_crossings(t, st, done, U, energy_only)) env.velocity_skipped = energy_only;
  }
  total_time_ += duration;
  if (integrator_->velocity_is_lazy() && st.steps > 0) {
    U = velocity(t, t.X, m.s.k1);
    ++st.force_evaluations;
  }
  // The last forward pass is usually at the end state (euler: its energy check; rk: its last
  // stage): the faces and cells go to the tissue's geometry cache, so that the modules advancing
  // next (chemistry, growth) read them instead of running a pass of their own (same bits).
  // Exchanged, not copied (a serial copy of arrays the threads wrote costs a two-thread step
  // ~10 %, docs/performance.md "Numbering"): m.s.g is left stale, so the model forgets the pass
  // and hands over its positions (t.X bit for bit: geometry_is_of compared them) as the stamp.
  if (model_->geometry_is_of(m.s.g, t.topo, t.X)) {
    model_->take_pass_positions(m.adopt_X);
    t.geometry_cache.adopt_by_swap(t.topo, t.topology_version, m.adopt_X, m.s.g, kFaceGeometry | kCellGeometry);
  }
  st.solver_iterations = m.solver_iterations - iterations_before;
  m.cache_valid = true;
  const int thr = model_->threads();
  copy_columns(m.cached_X, t.X, thr);
  m.cached_veq = t.state.v_eq;
  m.cached_U = U;
  m.cached_has_V = !env.velocity_skipped;
  if (m.cached_has_V) copy_columns(m.cached_V, m.s.k1, thr);
  st.energy = U;
  st.max_speed = !m.cached_has_V ? std::numeric_limits<double>::quiet_NaN() : max_column_norm(m.s.k1, thr);
  return st;
}

topo::OpStats Mechanics::take_reconnection_ops() {
  topo::OpStats out;
  std::swap(out, crossing_ops_);
  return out;
}

ErrorEstimate Mechanics::error_estimate() const {
  return integrator_->estimate(err_, total_steps_, p_.error_every);
}

}  // namespace tv::mech
