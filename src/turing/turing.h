// The discrete Turing module (docs/model.md §4, Eqs 2, 9, 10) on the compiled cell network:
//   dm_Mj/dt = mu_M sum_k (m_Mk/v_k - m_Mj/v_j) s_jk + v_j R_M(m_j / v_j),
// s_jk = area of the interior faces between cells j and k, v_j = cell volume. The state is
// molecule numbers t.state.m (#species x #cells), so growth of v dilutes concentration.
//
// Integrators (Params::integrator):
//   "euler" - explicit Euler with dt_m, the paper's reference;
//   "imex"  - IMEX Euler: transport implicit, reactions explicit,
//             (V + dt mu_M L) rho_M^{n+1} = m_M^n + dt V R_M(rho^n);
//   "imex2" - IMEX BDF2 (SBDF2), second order, started by one IMEX Euler step per call:
//             (V + (2/3) dt mu_M L) rho^{n+1} = [4 m^n - m^{n-1} + 2 dt (2 F^n - F^{n-1})] / 3, F = V R.
//   "split" - Strang splitting R(dt/2) T(dt) R(dt/2): the reactions cell by cell with an
//             embedded Bogacki-Shampine 3(2) pair and per-cell step control (tolerance
//             reaction_tolerance; steps leaving the law's domain or going negative are
//             rejected), the transport by backward Euler (an M-matrix: positive at any dt).
//             First order in dt (the splitting); stable and positive at any dt; for gamma = 100 from the paper's random start, where the
//             reactions (not the transport) are the stiff part.
//   "ros2"  - Rosenbrock ROS2 on the whole system (transport + reactions, exact Jacobian, one
//             sparse LU per step), second order, L-stable, adaptive: dt is the largest step,
//             step_tolerance the local error (relative to |m| + v). Steps leaving the law's
//             domain or going negative are rejected. The choice for gamma >= 100.
//   "ros3p", "ros34pw2" - Rosenbrock methods of order 3 (Lang & Verwer 2001; Rang & Angermann
//             2005) with an embedded order-2 estimate, the same linear solves, controller and
//             checkpointed step as ros2 (docs/turing.md "Order-3 Rosenbrock methods").
//   "rodas4" - RODAS4 (Hairer & Wanner), order 4 with an embedded order-3 estimate, 6 stages, on
//             the same solves and controller (docs/turing.md "RODAS4").
// L is the area-weighted cell Laplacian (L_jj = sum_k s_jk, L_jk = -s_jk), V = diag(v).
// The SPD systems are factored by a sparse Cholesky (LDL^T), once per geometry: the module
// keeps the factorisation while volumes, areas and topology are bit-identical between calls;
// or (linear_solver = "cg") solved matrix-free by preconditioned conjugate gradients.
#pragma once
#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "src/module_state.h"
#include "src/turing/params.h"
#include "src/turing/reaction.h"

namespace tv::chem {

struct Stats {
  long steps = 0;      // steps taken in this call
  double min_m = 0;    // smallest molecule number after the call (any species, any cell)
  double dt = 0;       // step used (duration / steps)
  double t = 0;        // module time after the call
  long solver_iterations = 0;  // cg iterations in this call (0 for euler / cholesky)
  long reaction_substeps = 0;  // split: accepted per-cell reaction substeps in this call
  long rejected_steps = 0;     // ros2: rejected steps in this call
  long factorizations = 0;     // ros2: sparse LU factorisations in this call
};

// A run's estimate of its own discretisation error (docs/turing.md "Error estimate").
struct ErrorEstimate {
  double absolute = 0;  // estimated global error, max over cells and species, in concentration units
  double relative = 0;  // absolute / the largest concentration of the current state
  long samples = 0;     // fixed-step: step-doubling samples taken; ros2: accepted steps summed
  std::string method;   // how it was estimated
};

// The step limit a fixed-step integrator must respect at a state (Turing::step_limit).
struct StepLimit {
  double limit = 0;        // largest admissible step (infinity: none)
  std::int64_t cell = -1;  // stable id of the cell that sets it (-1: the transport)
  std::string what;        // e.g. "reaction stability limit 2/|lambda| of the reaction Jacobian"
  double lambda = 0;       // the eigenvalue bound that sets it
};

// The geometry at a coupling interval's start that turing.geometry = "linear" interpolates from:
// the cell volumes, and the interior faces as (cell a, cell b, area) in the compiled form's
// interior-face order, with the cells' stable ids and the topology version they belong to.
struct StartGeometry {
  Eigen::VectorXd cell_volume;
  std::vector<int> face_a, face_b;
  std::vector<double> face_s;
  std::vector<std::int64_t> ids;
  std::uint64_t topology_version = 0;
  // From a tissue and its geometry.
  static StartGeometry of(const Tissue& t, const Geometry& g);
};
class Turing {
 public:
  explicit Turing(const Params& p);  // validates p
  ~Turing();
  Turing(Turing&&) noexcept;
  Turing& operator=(Turing&&) noexcept;

  const Params& params() const;
  // Changes parameters between stages (validated; factorisations dropped). The species list
  // must stay the same, so the state carries over.
  void set_params(const Params& p);
  const ReactionLaw& law() const;
  const std::vector<std::string>& params_species() const;  // the law's species, in state order
  int species_index(const std::string& name) const;  // -1 when absent

  // Sets t.state.species and t.state.m from Params::init (m = rho v with the current volumes).
  // "uniform" draws from the run seed's own "turing.init" stream (geometry/random_stream.h),
  // independent of the builders' streams (which made the positions) and of every other consumer.
  void initialise(Tissue& t, std::uint64_t seed);
  void initialise(Tissue& t, const Geometry& g, std::uint64_t seed);
  // The stage action "re-randomise": uniform on [0, 2 mean] per species and cell, m = rho v.
  void randomise(Tissue& t, const Geometry& g, std::mt19937_64& rng);

  // Integrates for `duration` with equal steps of at most the chemistry step, on the geometry g
  // (fixed during the call). Throws tv::SimulationError on blow-up, naming the cell's stable id,
  // the time, the step and the likely cause.
  // With Params::geometry = "linear" and `start` (the cell volumes and face areas at the call's
  // start; g is its end), the volumes and areas are linear in time between the two instead. A
  // start of another topology version with the same cells (a reconnection within the interval)
  // is matched face by face through the cell pairs: a face new at the end starts from area 0, a
  // face gone at the end is left out. A start that does not fit (other cells, a volume <= 0, an
  // end area 0) holds g fixed.
  Stats advance(Tissue& t, const Geometry& g, double duration, const StartGeometry* start = nullptr);
  // Forgets cached factorisations (they are also dropped automatically when volumes, areas or
  // the topology version change).
  void geometry_changed();

  // Largest stable explicit Euler step at the current state: 2 / |lambda_max| of the linearised
  // system (transport + reaction Jacobian), |lambda_max| from power iterations.
  double explicit_stability_limit(const Tissue& t, const Geometry& g) const;
  // The same at the law's uniform steady state (or the current state if the law has none).
  double explicit_stability_limit_at_steady_state(const Tissue& t, const Geometry& g) const;
  // A guaranteed-safe bound 2 / (Gershgorin radius) at the current state (<= the estimate).
  double explicit_stability_bound(const Tissue& t, const Geometry& g) const;

  // The largest step the configured fixed-step integrator can take at the current state:
  // euler 2/(|lambda_T| + |lambda_R|) (transport by Gershgorin, refined by power iteration when
  // the step is near it; reactions by the exact per-cell eigenvalues), imex 2/|lambda_R|,
  // imex2 (4/3)/|lambda_R| (SBDF2's explicit interval on the negative real axis); infinity for
  // split and ros2. advance() refuses a step above it (before the run and before every step).
  StepLimit step_limit(const Tissue& t, const Geometry& g) const;
  // The accumulated error estimate since construction (or reset_error_estimate).
  ErrorEstimate error_estimate() const;
  void reset_error_estimate();

  double time() const;         // module time (sum of advanced durations)
  void set_time(double t);     // e.g. after a checkpoint restart
  long total_steps() const;    // steps since construction (or set_time)
  long rejected_steps() const; // ros2: rejected steps since construction
  long factorizations() const;     // ros2: sparse LU factorisations since construction
  // turing.geometry = "linear": advance calls that interpolated the geometry, and those that held
  // the end geometry fixed instead (no fitting start).
  long linear_calls() const;
  long end_calls() const;
  long solver_iterations() const;  // cg / BiCGSTAB iterations since construction
  // ros2: the step the controller will try next (0 before the first call); part of the exact
  // restart state (the run loop keeps it in checkpoints).
  double adaptive_step() const;
  void set_adaptive_step(double h);
  // Restart state (src/module_state.h): the module time and the ros2 step. Nothing else carries
  // over between advance() calls (imex2 restarts its BDF2 history with one IMEX Euler step per
  // call, CG starts from m / v, factorisations are rebuilt bit-identically from the geometry).
  void save_state(const Tissue& t, StateMap& out) const;
  void load_state(const Tissue& t, const StateMap& in);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The transport part alone, dm/dt = -mu L (m / v), for tests: out has the shape of m.
Eigen::MatrixXd transport_rate(const Compiled& c, const Geometry& g, const Eigen::MatrixXd& m,
                               const std::vector<double>& mu);

}  // namespace tv::chem
