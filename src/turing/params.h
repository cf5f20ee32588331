// Parameters of the discrete Turing module (docs/model.md §4, scene section [turing]). The
// defaults are the member initialisers below; param_table() declares each scene key once
// (range, unit, doc, choices) and is what the schema, `run --keys` and validate() read.
#pragma once
#include <algorithm>
#include <map>
#include <string>

#include "src/param_table.h"

namespace tv::chem {

// "euler" (paper) | "imex" (IMEX Euler) | "imex2" (IMEX BDF2) | "split" (Strang splitting:
// reactions per cell with step control, transport by backward Euler) | "ros2" (adaptive
// Rosenbrock on the whole system; for stiff reactions, gamma >= 100)
// | "ros3p", "ros34pw2" (adaptive Rosenbrock of order 3 with an embedded order-2 estimate, the
// same linear solves as ros2; docs/turing.md) | "rodas4" (order 4, embedded order 3, 6 stages)
enum class Integrator { Euler, Imex, Imex2, Split, Ros2, Ros3p, Ros34pw2, Rodas4 };
// The adaptive Rosenbrock integrators (step_tolerance, dt the largest step, the checkpointed step).
inline bool is_rosenbrock(Integrator i) {
  return i == Integrator::Ros2 || i == Integrator::Ros3p || i == Integrator::Ros34pw2 || i == Integrator::Rodas4;
}
// Linear solver of the implicit steps: "iterative" (imex, imex2, split: Jacobi-preconditioned
// conjugate gradients, warm-started, matrix-free; ros2: BiCGSTAB, falling back to sparse LU when
// it stalls) or "direct" (imex, imex2, split: sparse LDL^T refactored when the geometry changes;
// ros2: sparse LU). The old names "cg" (= iterative) and "cholesky" (= direct) are still accepted.
enum class LinearSolver { Iterative, Direct };
enum class InitKind { Uniform, Constant, Csv };  // uniform on [0, 2 mean] | = mean | a CSV
enum class DtUnit { Time, Gamma };               // dt in model time, or in units of 1/gamma
// The geometry the chemistry sees within a coupling interval: "end" (the positions after the
// interval's mechanics, held fixed: the volumes and areas jump at each interval's start) or
// "linear" (cell volumes and face areas linear in time from the interval's start to its end;
// ros3p, ros34pw2, rodas4 with their non-autonomous terms; docs/turing.md "Geometry in time").
enum class GeometryInTime { End, Linear };

}  // namespace tv::chem

namespace tv::param {
template <>
struct ChoiceNames<chem::Integrator> {
  static constexpr const char* names[] = {"euler", "imex", "imex2", "split", "ros2", "ros3p", "ros34pw2", "rodas4"};
  static constexpr std::pair<const char*, chem::Integrator> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<chem::LinearSolver> {
  static constexpr const char* names[] = {"iterative", "direct"};
  static constexpr std::pair<const char*, chem::LinearSolver> aliases[] = {
      {"cg", chem::LinearSolver::Iterative}, {"cholesky", chem::LinearSolver::Direct}};  // deprecated
};
template <>
struct ChoiceNames<chem::InitKind> {
  static constexpr const char* names[] = {"uniform", "constant", "csv"};
  static constexpr std::pair<const char*, chem::InitKind> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<chem::GeometryInTime> {
  static constexpr const char* names[] = {"end", "linear"};
  static constexpr std::pair<const char*, chem::GeometryInTime> aliases[] = {{nullptr, {}}};
};
template <>
struct ChoiceNames<chem::DtUnit> {
  static constexpr const char* names[] = {"time", "gamma"};
  static constexpr std::pair<const char*, chem::DtUnit> aliases[] = {{"1/gamma", chem::DtUnit::Gamma}};
};
}  // namespace tv::param

namespace tv::chem {

struct Params {
  // Reaction law by name: any law registered in src/turing/reaction.h (its scene keys are its
  // own table, ReactionEntry::keys, stored in `law`). Built in: "gierer-meinhardt" (species A, I),
  // "schnakenberg" (A, I), "diffusion" (pure transport, species = the keys of init_mean, mu from `mu`).
  std::string model = "gierer-meinhardt";
  double chi = 0.1;                   // mu_A / mu_I
  double gamma = 1;                   // reaction rate
  double phi = 10;                    // inhibitor transport / gamma
  double rho_u = 1;                   // reference concentration (GM)
  std::map<std::string, double> law;  // the law's own parameters by key name (unset: its default)
  std::map<std::string, double> mu;   // "diffusion" model: transport rate per species (default 1)

  double dt = 5e-4;                              // chemistry step Delta t_m
  param::Choice<DtUnit> dt_unit = DtUnit::Time;  // Gamma: the step is dt / gamma (docs/model.md §4)
  param::Choice<Integrator> integrator = Integrator::Euler;
  double step_tolerance = 1e-4;      // ros2: local error per step, relative to |m| + v
  double reaction_tolerance = 1e-6;  // split: local error per reaction substep, relative to |m| + v
  // ros2, ros3p, ros34pw2 with the iterative solver: each stage solve stops at |r| <= this |rhs|;
  // 0: 0.1 step_tolerance within [1e-12, 1e-6] (stage_solve_tolerance())
  double linear_tolerance = 0;
  param::Choice<GeometryInTime> geometry = GeometryInTime::End;
  // Default iterative: ~30x cheaper than refactoring when the geometry moves every call (tv_bench).
  // Both conserve total m to round-off.
  param::Choice<LinearSolver> linear_solver = LinearSolver::Iterative;
  double tolerance = 1e-10;  // iterative: stop at |r| <= max(tolerance |r_0|, 1e-14 |rhs|) (2-norms)

  // Run guards (docs/turing.md "Guards"): a tripped guard throws tv::SimulationError.
  double guard_factor = 100;       // no concentration above factor x max(steady state, initial max)
  double guard_collapse = 1e-3;    // GM: max_j rho_A below this x rho_u is a collapse onto (0, 0)
  double guard_step_change = 0.5;  // fixed-step methods: |change per step| <= this x (|rho| + scale)
  int error_every = 16;  // fixed-step methods: a step-doubling error sample every k-th step (0: off)
  bool guards = true;    // false only for numerics studies that probe failures (not a scene key)
  int threads = 1;       // TBB threads for the per-cell and transport passes (run.threads; not a
                         // [turing] key); results do not depend on it

  // Initial mean per species: scene keys mean_<species> (mean_A, mean_I declared in the table;
  // any other species' mean_<name> is accepted for the laws that have it).
  std::map<std::string, double> init_mean{{"A", 0.5}, {"I", 0.1}};
  param::Choice<InitKind> init = InitKind::Uniform;
  std::string init_csv;  // per-cell concentrations: header `id,<species>...` (see docs/turing.md)

  // The step actually used (dt_unit applied).
  double step() const { return dt_unit == DtUnit::Gamma ? dt / gamma : dt; }
  // The stage solves' relative residual actually used (linear_tolerance, or its default).
  double stage_solve_tolerance() const {
    return linear_tolerance > 0 ? linear_tolerance : std::clamp(0.1 * step_tolerance, 1e-12, 1e-6);
  }
  // The law's parameter `key` (its registered default when unset).
  double law_param(const std::string& key) const;
};

// The [turing] keys (mean_A, mean_I included; a law's own keys are in its ReactionEntry).
const param::Table<Params>& param_table();

// Throws tv::InvalidInput naming the key, e.g. "turing.chi must be > 0 (got -1)".
void validate(const Params& p);

}  // namespace tv::chem
