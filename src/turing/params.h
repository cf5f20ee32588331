// Parameters of the discrete Turing module (docs/model.md §4, scene section [turing]).
#pragma once
#include <map>
#include <string>

namespace tv::chem {

struct Params {
  // Reaction law by name: "gierer-meinhardt" (species A, I), "schnakenberg" (species A, I),
  // "diffusion" (pure transport, species = the keys of init_mean, mu from `mu`).
  std::string model = "gierer-meinhardt";
  double chi = 0.1;    // mu_A / mu_I
  double gamma = 1;    // reaction rate
  double phi = 10;     // inhibitor transport / gamma
  double rho_u = 1;    // reference concentration (GM)
  double schnakenberg_a = 0.1, schnakenberg_b = 0.9;  // Schnakenberg feed constants
  std::map<std::string, double> mu;  // "diffusion" model: transport rate per species (default 1)

  double dt = 5e-4;               // chemistry step Delta t_m
  std::string dt_unit = "time";   // "time", or "1/gamma": the step is dt / gamma (docs/model.md §4 note)
  // "euler" (paper) | "imex" (IMEX Euler) | "imex2" (IMEX BDF2) | "split" (Strang splitting:
  // reactions per cell with step control, transport by backward Euler) | "ros2" (adaptive
  // Rosenbrock on the whole system; for stiff reactions, gamma >= 100)
  std::string integrator = "euler";
  double step_tolerance = 1e-4;      // ros2: local error per step, relative to |m| + v
  double reaction_tolerance = 1e-6;  // split: local error per reaction substep, relative to |m| + v
  // Linear solver of the implicit transport (imex, imex2): "cholesky" (sparse LDL^T, refactored
  // when the geometry changes) or "cg" (Jacobi-preconditioned conjugate gradients, warm-started,
  // matrix-free; cheaper when the geometry moves every call). Both conserve total m to round-off.
  // Default cg: ~30x cheaper than refactoring when the geometry moves every call (tv_bench).
  std::string linear_solver = "cg";
  double tolerance = 1e-10;       // cg: stop at |r| <= max(tolerance |r_0|, 1e-14 |rhs|) (2-norms)

  // Run guards (docs/turing.md "Guards"): a tripped guard throws tv::SimulationError.
  double guard_factor = 100;       // no concentration above factor x max(steady state, initial max)
  double guard_collapse = 1e-3;    // GM: max_j rho_A below this x rho_u is a collapse onto (0, 0)
  double guard_step_change = 0.5;  // fixed-step methods: |change per step| <= this x (|rho| + scale)
  int error_every = 16;  // fixed-step methods: a step-doubling error sample every k-th step (0: off)
  bool guards = true;    // false only for numerics studies that probe failures (not a scene key)

  std::map<std::string, double> init_mean{{"A", 0.5}, {"I", 0.1}};
  std::string init = "uniform";   // "uniform" on [0, 2 mean] | "constant" (= mean) | "csv"
  std::string init_csv;           // per-cell concentrations: header `id,<species>...` (see docs/turing.md)

  // The step actually used (dt_unit applied).
  double step() const { return dt_unit == "1/gamma" ? dt / gamma : dt; }
};

// Throws tv::InvalidInput naming the key, e.g. "turing.chi must be > 0 (got -1)".
void validate(const Params& p);

}  // namespace tv::chem
