#include "src/mechanics/integrators.h"
#include "src/mechanics/parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/mechanics/mechanics.h"

namespace tv::mech {

bool StepEnv::sample_due() {
  ++err.steps;
  return p.error_every > 0 && total_steps % p.error_every == 0;
}

void StepEnv::record_sample(const Positions& full, const Positions& half2) {
  const double e = 2 * (full - half2).colwise().norm().maxCoeff();
  err.sum += std::isfinite(e) ? e : INFINITY;
  ++err.samples;
}

ErrorEstimate Integrator::estimate(const ErrorSums& e, long total_steps, int error_every) const {
  ErrorEstimate out;
  out.samples = e.samples;
  if (e.samples > 0) {
    out.absolute = e.sum / static_cast<double>(e.samples) * static_cast<double>(e.steps);
    out.method = std::string(name()) + ": step doubling on every " + std::to_string(error_every) +
                 "th step (Richardson, order 1), mean local error x steps (max vertex displacement)";
  } else {
    out.absolute = total_steps > 0 ? std::numeric_limits<double>::quiet_NaN() : 0;
    out.method = std::string(name()) + ": not estimated (no samples)";
  }
  return out;
}

namespace {

// Explicit Euler with dt_v (the paper's; the reference).
class EulerIntegrator final : public Integrator {
 public:
  IntegratorKind kind() const override { return IntegratorKind::Euler; }
  const char* name() const override { return "euler"; }
  double step(StepEnv& env, double remaining, double& U) override {
    StepScratch& m = env.m;
    tv::Tissue& t = env.t;
    const double h = std::min(env.p.dt, remaining);
    axpy_columns(t.X, m.X0, h, m.k1, env.model.threads());
    // The last step of a call whose end velocity will not be used: the energy (and m.g) only.
    const bool skip_velocity =
        env.may_skip_last_velocity && !(env.duration - (env.done + h) > env.end_tolerance);
    // k2: velocity()'s start (a warm start), or, when only the energy is taken, what k1 stays
    // after the swap below
    if (env.velocity_reads_start || skip_velocity) copy_columns(m.k2, m.k1, env.model.threads());
    const double Un =
        skip_velocity ? env.model.energy(t.topo, t.X, t.state.v_eq, m.g) : env.velocity(t.X, m.k2);
    ++env.st.force_evaluations;
    const std::string bad = env.problem(t.X, Un, U);
    if (!bad.empty()) throw env.fail(bad, h);
    if (env.sample_due()) {
      // Two half steps from X0 (one extra force evaluation). The solver's warm start is kept,
      // so the sample does not change the run.
      const Eigen::Matrix3Xd warm = env.warm_start;
      m.Xs = m.X0 + (0.5 * h) * m.k1;
      m.k3 = m.k1;
      env.velocity(m.Xs, m.k3);
      m.Xs += (0.5 * h) * m.k3;
      env.warm_start = warm;
      env.record_sample(t.X, m.Xs);
    }
    U = Un;
    m.k1.swap(m.k2);
    env.velocity_skipped = skip_velocity;
    return h;
  }
};

// Bogacki-Shampine 3(2), first same as last; error = max vertex displacement error per step
// against rk_tolerance (or tolerance); the step is carried between calls (env.adaptive_dt).
class RkIntegrator final : public Integrator {
 public:
  IntegratorKind kind() const override { return IntegratorKind::Rk; }
  const char* name() const override { return "rk"; }
  double step(StepEnv& env, double remaining, double& U) override {
    const Params& p = env.p;
    StepScratch& m = env.m;
    tv::Tissue& t = env.t;
    double& carried = env.adaptive_dt;
    const double tol = p.rk_tolerance > 0 ? p.rk_tolerance : p.tolerance;
    const bool truncated = remaining < carried;
    double h = truncated ? remaining : carried;
    for (;;) {
      if (h < p.dt_min) throw env.fail("the adaptive step fell below dt_min", h);
      const double Un = stages(env, h);
      const double err = m.E.colwise().norm().maxCoeff();
      const double ratio = err / tol;
      const bool finite = std::isfinite(ratio);
      const std::string bad = finite ? env.problem(t.X, Un, U) : "non-finite stage";
      const double grow = finite && ratio > 0 ? 0.9 * std::pow(ratio, -1.0 / 3.0) : 5.0;
      if (bad.empty() && ratio <= 1.0) {
        env.err.sum += err;
        ++env.err.samples;
        U = Un;
        m.k1.swap(m.k4);
        // A step cut short to end the call must not shrink the carried step.
        const double next = std::min(p.dt_max, h * std::clamp(grow, 0.2, 5.0));
        if (!truncated || next < carried) carried = next;
        return h;
      }
      ++env.st.rejected;
      h *= bad.empty() ? std::clamp(grow, 0.1, 0.9) : 0.25;
      carried = std::min(carried, h);
      t.X = m.X0;
    }
  }
  ErrorEstimate estimate(const ErrorSums& e, long, int) const override {
    ErrorEstimate out;
    out.samples = e.samples;
    out.absolute = e.sum;
    out.method =
        "rk: sum over accepted steps of the Bogacki-Shampine embedded error (max vertex displacement)";
    return out;
  }

 private:
  // The three new stages of a step of size h from X0 (k1 given): t.X = the third-order
  // solution, m.k4 its velocity, m.E the embedded error; returns U at t.X.
  static double stages(StepEnv& env, double h) {
    StepScratch& m = env.m;
    m.Xs = m.X0 + (0.5 * h) * m.k1;
    m.k2 = m.k1;
    env.velocity(m.Xs, m.k2);
    m.Xs = m.X0 + (0.75 * h) * m.k2;
    m.k3 = m.k2;
    env.velocity(m.Xs, m.k3);
    env.t.X = m.X0 + h * ((2.0 / 9.0) * m.k1 + (1.0 / 3.0) * m.k2 + (4.0 / 9.0) * m.k3);
    m.k4 = m.k3;
    const double Un = env.velocity(env.t.X, m.k4);
    env.st.force_evaluations += 3;
    m.E = h * ((-5.0 / 72.0) * m.k1 + (1.0 / 12.0) * m.k2 + (1.0 / 9.0) * m.k3 - 0.125 * m.k4);
    return Un;
  }
};

// Linearly implicit Euler (M/h + H) dX = F with H the Gauss-Newton volume Hessian, solved in
// the Woodbury form (implicit.h); a step that raises the energy or inverts a cell is halved.
class ImplicitIntegrator final : public Integrator {
 public:
  IntegratorKind kind() const override { return IntegratorKind::Implicit; }
  const char* name() const override { return "implicit"; }
  bool velocity_is_lazy() const override { return true; }
  void invalidate() override { ready_ = false; }
  double step(StepEnv& env, double remaining, double& U) override {
    StepScratch& m = env.m;
    tv::Tissue& t = env.t;
    double h = std::min(env.p.dt, remaining);
    for (;;) {
      if (h < env.p.dt_min) throw env.fail("the implicit step fell below dt_min", h);
      // F and the Gauss-Newton volume Hessian at X0.
      linearise(env, m.X0);
      if (!ready_) {
        system_.topology_changed(env.op);
        ready_ = true;
      }
      if (!system_.solve(env.op, m.vol_grad, m.w, h, m.F, m.E))
        throw env.fail("the linearly implicit system could not be solved", h);
      t.X = m.X0 + m.E;
      // Only the energy at the trial state: the next step's gradient is taken at X0 anyway.
      const double Un = env.model.energy(t.topo, t.X, t.state.v_eq, m.g);
      ++env.st.force_evaluations;
      const std::string bad = env.problem(t.X, Un, U);
      if (bad.empty()) {
        if (env.sample_due()) sample(env, h);
        U = Un;
        return h;
      }
      ++env.st.rejected;
      h *= 0.5;
      t.X = m.X0;
    }
  }

 private:
  LinearlyImplicitSystem system_;
  bool ready_ = false;

  // F = -grad U, the volume weights w and the cell volume gradients at X (geometry into m.g);
  // returns whether the terms have a volume stiffness.
  static bool linearise(StepEnv& env, const Positions& X) {
    StepScratch& m = env.m;
    const tv::Tissue& t = env.t;
    EnergyModel& model = env.model;
    model.energy_and_gradient(t.topo, X, t.state.v_eq, m.g, m.G);
    m.F = -m.G;
    const bool ok = model.volume_stiffness(t.topo, X, t.state.v_eq, m.g, m.w);
    cell_volume_gradients(t.topo, X, m.g, m.vol_grad);
    return ok;
  }
  // Two half steps from X0: the first reuses F and H at X0, the second re-evaluates them at the
  // midpoint (one extra gradient, two extra factorisations). Everything this touches (m.g, G,
  // F, w, vol_grad, the implicit system's values, factor and scratch) is rebuilt from scratch
  // before its next use on the main path, so the run is unchanged. A failed half step makes
  // the sample (and the estimate) infinite.
  void sample(StepEnv& env, double h) {
    StepScratch& m = env.m;
    bool ok = system_.solve(env.op, m.vol_grad, m.w, 0.5 * h, m.F, m.k2);
    m.Xs = m.X0 + m.k2;
    if (ok) {
      ok = linearise(env, m.Xs);
      ok = ok && system_.solve(env.op, m.vol_grad, m.w, 0.5 * h, m.F, m.k3);
      if (ok) m.Xs += m.k3;
    }
    if (!ok) m.Xs.setConstant(std::numeric_limits<double>::quiet_NaN());
    env.record_sample(env.t.X, m.Xs);
  }
};

}  // namespace

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::Rk:
      return std::make_unique<RkIntegrator>();
    case IntegratorKind::Implicit:
      return std::make_unique<ImplicitIntegrator>();
    case IntegratorKind::Euler:
      break;
  }
  return std::make_unique<EulerIntegrator>();
}

}  // namespace tv::mech
