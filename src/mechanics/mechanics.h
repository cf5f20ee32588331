// The mechanics module: energy terms + viscous friction + a time integrator + blow-up
// detection (docs/model.md §3). The scene loop calls topology_changed() after each recompile and
// advance() once per mechanics interval; everything runs on the compiled flat form.
#pragma once
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/mechanics/energy.h"
#include "src/mechanics/friction.h"
#include "src/mechanics/integrators.h"
#include "src/module_state.h"
#include "src/param_table.h"

namespace tv::mech {

// The defaults are the member initialisers; the scene keys are param_table() (below).
struct Params {
  double kv = 10, kappa_s = 0.2, eta_c = 0.25, dt = 0.005;
  // The registered energy terms' own keys by name (src/mechanics/energy_terms.h; unset: default).
  std::map<std::string, double> terms;
  std::string solver = "direct";     // "direct" | "iterative"
  std::string ordering = "nd";       // direct solve's fresh ordering: "nd" (METIS) | "amd"
  double fresh_order_fill = 1.2;     // direct solve: a fresh ordering at the next change once the factor's
                                     // nonzeros per cell exceed this x the last fresh one (C++ API only)
  std::string integrator = "euler";  // "euler" | "rk" (adaptive) | "implicit" (stiff)
  double tolerance = 1e-5;           // E_th for iterative; error tolerance for rk (unless rk_tolerance > 0)
  double rk_tolerance = 0;           // > 0: the rk error tolerance (max vertex displacement error per step)
  double dt_min = 1e-9;              // rk / implicit give up below this step
  double dt_max = 0.5;               // rk never steps beyond this
  int max_iterations = 200000;       // iterative solver cap per solve
  double energy_rise_tol = 1e-9;     // relative: U_new > U_old (1 + tol) + tol is "energy rising"
  bool check_energy = true;          // v_eq is fixed during advance(): a gradient flow, U must not rise
  double collapse_fraction = 0.05;   // v_j < fraction * v_eq,j triggers the exact inversion check
  int threads = 1;                   // geometry / gradient / solve threads (TBB), 0 = all cores (run.threads)
  int error_every = 16;              // euler, implicit: a step-doubling error sample every k-th step (0: off)
  // Reconnection at threshold crossings (scene: [reconnection] on_crossing, docs/topology.md):
  // when set, after every accepted step in which an edge crossed dl_th (or, already short,
  // halved again: topo::edge_crossed_threshold) a reconnection pass runs at once, inside the
  // step sequence, instead of waiting for the next fixed pass. The energy check restarts from
  // the new network. The passes' counts: take_reconnection_ops().
  std::optional<topo::ReconnectionParams> reconnect;
  double reconnect_level = 1;  // the ladder starts at reconnect_level * dl_th (in (0, 1])
};

// The mechanics' estimate of its own discretisation error (docs/mechanics.md).
struct ErrorEstimate {
  double absolute = 0;  // estimated global error of the vertex positions (max over vertices, length units)
  long samples = 0;     // euler, implicit: step-doubling samples; rk: accepted steps summed
  std::string method;
};

// The [mechanics] keys (src/mechanics/params.cpp): each declared once, bound to its Params field.
const param::Table<Params>& param_table();

// Throws tv::InvalidInput naming the key, e.g. "mechanics.kv must be > 0 (got -1)".
void validate(const Params& p);

struct StepStats {
  long steps = 0;           // accepted steps
  long rejected = 0;        // rejected rk / implicit attempts
  long reconnection_passes = 0;  // passes at threshold crossings (Params::reconnect)
  long force_evaluations = 0;
  long solver_iterations = 0;  // iterative solver: total iterations (direct: one per solve)
  double max_speed = 0;        // max vertex speed |rdot_i| at the end of the call (NaN: not evaluated,
                               // the euler step skipped the end velocity because v_eq keeps changing)
  double energy = 0;        // U at the end of the call
  double last_dt = 0;       // the last step taken
};

class Mechanics {
 public:
  explicit Mechanics(const Params& p);
  ~Mechanics();
  const Params& params() const { return p_; }
  // New parameters between stages, in place: the energy model is rebuilt only when its terms
  // changed, the friction operator and solvers only when friction or solver settings changed;
  // the adaptive step (clamped to [dt_min, dt_max]), warm start, counters and error estimate
  // carry over. Validated (throws tv::InvalidInput).
  void set_params(const Params& p, const tv::Tissue& t);

  // Rebuilds everything that depends on topology (friction operator and factor, corner maps).
  void topology_changed(const tv::Tissue& t);
  // Moves t.X over `duration` with v_eq = t.state.v_eq fixed. Throws tv::SimulationError on
  // blow-up, leaving t.X at the last valid state (the start of the failed step).
  StepStats advance(tv::Tissue& t, double duration);
  double energy(const tv::Tissue& t) const;
  // True while the friction factor's refresh after a reconnection at a call's end is left for
  // its first use or the next topology change (settle_factor; for tests and diagnostics).
  bool friction_refresh_pending() const { return factor_pending_; }
  // Energy and dU/dX (3 x #V) at t.X.
  double energy_and_gradient(const tv::Tissue& t, Eigen::Matrix3Xd& grad);
  // Vertex velocities rdot (3 x #V) at X: one friction solve of M rdot = -grad U.
  double velocity(const tv::Tissue& t, const Positions& X, Eigen::Matrix3Xd& V);
  // Estimate of the explicit Euler stability limit 2 / lambda_max(M^-1 H_GN) at t.X
  // (power iteration; H_GN is the Gauss-Newton part of the volume term's Hessian).
  double explicit_stability_limit(const tv::Tissue& t, int iterations = 30);
  const EnergyModel& model() const { return *model_; }
  EnergyModel& model() { return *model_; }
  const FrictionOperator& friction() const { return op_; }
  // Accumulated since construction: rk the sum of the accepted steps' embedded error estimates;
  // euler and implicit step doubling on every error_every-th step (Richardson, order 1), mean x steps.
  ErrorEstimate error_estimate() const;
  // The operations of the passes at threshold crossings since the last call (then reset), and
  // whether any of them changed the topology (the caller tells the other modules).
  topo::OpStats take_reconnection_ops();

  // Restart state (src/module_state.h): the rk step carried between calls, the iterative
  // solver's warm start, the evaluation cached for the state the tissue is in (when still
  // valid: same positions and v_eq, no topology change since), and the step/time counters.
  // load_state() after topology_changed(t), before the next advance().
  void save_state(const tv::Tissue& t, StateMap& out) const;
  void load_state(const tv::Tissue& t, const StateMap& in);

 private:
  struct Impl;
  // direct_, made when missing (with the model's threads), set to p_.ordering.
  DirectFrictionSolver& direct_solver();
  // The direct factor's refresh left for later by topology_changed(t, true): done before the
  // factor is next used (a solve, the stability estimate, save_state's elimination order), or
  // merged into the next topology change's. The factor is a cache of op_, so when it is made
  // does not change it (bit for bit the full factorisation in the kept order either way).
  void settle_factor(const tv::Tissue& t) const;
  mutable bool factor_pending_ = false;
  void topology_changed(const tv::Tissue& t, bool defer_factor);
  Params p_;
  std::unique_ptr<EnergyModel> model_;
  FrictionOperator op_;
  std::unique_ptr<FrictionSolver> solver_;
  std::unique_ptr<DirectFrictionSolver> direct_;  // also used by the implicit integrator
  std::unique_ptr<Integrator> integrator_;        // chosen once from p_.integrator (integrators.h)
  std::unique_ptr<Impl> impl_;
  std::uint64_t topo_version_ = ~0ull;
  const void* topo_owner_ = nullptr;
  double rk_dt_ = 0;  // the adaptive step carried between calls
  long total_steps_ = 0;
  double total_time_ = 0;
  ErrorSums err_;
  topo::OpStats crossing_ops_;  // since the last take_reconnection_ops()
  void ensure_topology(const tv::Tissue& t);
  double start_state(const tv::Tissue& t, StepStats& st);
  std::string trial_problem(const tv::Tissue& t, const Positions& Xn, double Un, double Uold) const;
  SimulationError step_failure(tv::Tissue& t, const std::string& what, double h);
  // True when a reconnection changed the topology (then U and m.k1 are re-evaluated; with
  // energy_only, U and the geometry only: the call ends here and its end velocity will not be used).
  bool reconnect_crossings(tv::Tissue& t, StepStats& st, double done, double& U, bool energy_only);
  void complete_cache(const tv::Tissue& t) const;
  // velocity() on the current topology (no ensure_topology): U, and the velocity into V.
  double evaluate_velocity(const tv::Tissue& t, const Positions& X, Eigen::Matrix3Xd& V) const;
};

// The model Params describe: every registered energy term that is on (energy_terms.h).
std::unique_ptr<EnergyModel> make_model(const Params& p);

}  // namespace tv::mech
