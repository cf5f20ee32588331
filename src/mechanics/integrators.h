// The mechanics' time integrators as strategies (docs/mechanics.md "Integrators"): one class per
// `mechanics.integrator` value, chosen once when the Mechanics is built or set_params changes
// the integrator (no string compares in the step loop). Each takes one accepted step at a time;
// what they share (the trial-state checks, the failure message, the step-doubling sampler, the
// force evaluation) comes from the Mechanics through a StepEnv.
#pragma once
#include <functional>
#include <memory>
#include <string>

#include "geometry/tissue.h"
#include "src/mechanics/energy.h"
#include "src/mechanics/friction.h"
#include "src/mechanics/implicit.h"

namespace tv::mech {

struct Params;
struct StepStats;
struct ErrorEstimate;

enum class IntegratorKind { Euler, Rk, Implicit };
// The kind named by `integrator` ("euler" | "rk" | "implicit"; validate() has checked it).
template <class Name>
IntegratorKind integrator_kind(const Name& integrator) {
  if (integrator == "rk") return IntegratorKind::Rk;
  if (integrator == "implicit") return IntegratorKind::Implicit;
  return IntegratorKind::Euler;
}

// Work arrays of the step loop, kept between calls (no allocation per step).
struct StepScratch {
  Geometry g;
  Eigen::Matrix3Xd G, F, X0, k1, k2, k3, k4, Xs, E;
  Eigen::Matrix3Xd vol_grad;
  Eigen::VectorXd w;
};

// The error accumulators of error_estimate() (docs/mechanics.md "Error estimate").
struct ErrorSums {
  double sum = 0;    // euler/implicit: sum of sampled local errors; rk: sum of accepted local errors
  long samples = 0;  // euler/implicit samples / rk accepted steps
  long steps = 0;    // euler/implicit steps the samples stand for
};

// What an integrator's step reads and writes in the Mechanics.
struct StepEnv {
  tv::Tissue& t;
  const Params& p;
  EnergyModel& model;  // non-const: its evaluation scratch
  const FrictionOperator& op;
  StepScratch& m;
  Eigen::Matrix3Xd& warm_start;  // the iterative friction solver's warm start (velocity() updates it)
  StepStats& st;
  ErrorSums& err;
  double& adaptive_dt;      // the rk step carried between calls (checkpoint key mechanics.rk_dt)
  const long& total_steps;  // accepted steps before this one (since the Mechanics was built)
  // Velocity V (warm start on entry) at X; returns U there (one friction solve).
  std::function<double(const Positions& X, Eigen::Matrix3Xd& V)> velocity;
  // "" when the trial state (Xn, energy Un; geometry in m.g at Xn) is valid, else why not.
  std::function<std::string(const Positions& Xn, double Un, double Uold)> problem;
  // Restores t.X = m.X0 and returns the error to throw (message with the likely cause).
  std::function<SimulationError(const std::string& what, double h)> fail;
  // euler: the call's last step may take only the energy (and m.g) at its end state, not the
  // velocity, because the caller expects v_eq to change before the next call needs it (growth);
  // the step then sets velocity_skipped and leaves m.k1 stale. The numbers are the same either way.
  bool may_skip_last_velocity = false;
  bool velocity_skipped = false;
  // velocity() reads V on entry (the iterative solver's warm start); the direct solver only
  // writes it, so the euler step need not copy its start velocity in
  bool velocity_reads_start = true;
  // advance()'s loop: the call's duration, the time done before this step, and its end test
  // (the call ends when duration - (done + h) <= end_tolerance)
  double duration = 0, done = 0, end_tolerance = 0;

  // Step doubling (euler, implicit): is this step sampled? (every error_every-th accepted step)
  bool sample_due();
  // Records the sample: the full step's local error 2 |X_full - X_half,half| (Richardson, order 1).
  void record_sample(const Positions& full, const Positions& half2);
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual IntegratorKind kind() const = 0;
  virtual const char* name() const = 0;
  // One accepted step from t.X (= m.X0), at most `remaining` long. On entry U and m.k1 are the
  // energy and velocity at m.X0; on exit U is the energy at the new t.X, and m.k1 its velocity
  // unless velocity_is_lazy(). Returns the step taken. Throws env.fail(...) when no step works.
  virtual double step(StepEnv& env, double remaining, double& U) = 0;
  // True when step() leaves m.k1 stale (the caller evaluates it once at the end of advance()).
  virtual bool velocity_is_lazy() const { return false; }
  // The topology or the energy terms changed: per-topology data must be rebuilt.
  virtual void invalidate() {}
  // error_estimate() from the accumulated sums.
  virtual ErrorEstimate estimate(const ErrorSums& e, long total_steps, int error_every) const;
};

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind);

}  // namespace tv::mech
