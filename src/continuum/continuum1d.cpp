#include "src/continuum/continuum1d.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "geometry/types.h"
#include "src/random/random.h"

namespace tv::continuum {
namespace {

void require(bool ok, const std::string& key, const std::string& what, double got) {
  if (!ok) {
    std::ostringstream s;
    s << "continuum1d: " << key << " must be " << what << " (got " << got << ")";
    throw InvalidInput(s.str());
  }
}

// Solves the tridiagonal system with constant interior coefficients
//   -c x_{i-1} + d x_i - c x_{i+1} = r_i  for i = 1..n-2, with x_0, x_{n-1} fixed (Dirichlet).
void solve_dirichlet(double c, double d, std::vector<double>& x, std::vector<double>& work) {
  const int n = static_cast<int>(x.size());
  const int m = n - 2;
  if (m <= 0) return;
  std::vector<double>& cp = work;
  cp.resize(m);
  // right-hand sides live in x[1..n-2]; move the boundary terms to them
  x[1] += c * x[0];
  x[n - 2] += c * x[n - 1];
  // Thomas: sub = super = -c, diag = d
  double denom = d;
  cp[0] = -c / denom;
  x[1] /= denom;
  for (int i = 1; i < m; ++i) {
    denom = d + c * cp[i - 1];
    cp[i] = -c / denom;
    x[i + 1] = (x[i + 1] + c * x[i]) / denom;
  }
  for (int i = m - 2; i >= 0; --i) x[i + 1] -= cp[i] * x[i + 2];
}

}  // namespace

void validate(const Params1D& p) {
  auto fin = [](double x) { return std::isfinite(x); };
  require(fin(p.length) && p.length > 0, "--length", "> 0", p.length);
  require(fin(p.dA) && p.dA > 0, "--dA", "> 0", p.dA);
  require(fin(p.dI) && p.dI > 0, "--dI", "> 0", p.dI);
  require(fin(p.gamma) && p.gamma > 0, "--gamma", "> 0", p.gamma);
  require(fin(p.rho_u) && p.rho_u > 0, "--rho-u", "> 0", p.rho_u);
  require(p.points >= 5, "--points", ">= 5", p.points);
  require(fin(p.dt) && p.dt > 0, "--dt", "> 0", p.dt);
  require(fin(p.t_end) && p.t_end >= 0, "--t-end", ">= 0", p.t_end);
  require(fin(p.noise) && p.noise >= 0 && p.noise < 1, "--noise", "in [0, 1)", p.noise);
  require(fin(p.k0), "--k0", "finite", p.k0);
  if (p.init != "random" && p.init != "sin")
    throw InvalidInput("continuum1d: --init must be \"random\" or \"sin\" (got \"" + p.init + "\")");
  require(fin(p.grow_to) && p.grow_to >= 0, "--grow-to", ">= 0", p.grow_to);
  if (p.grow_to > 0) require(fin(p.grow_time) && p.grow_time > 0, "--grow-time", "> 0 with --grow-to", p.grow_time);
  if (p.grow_to > 0) require(p.grow_time <= p.t_end, "--grow-time", "<= --t-end", p.grow_time);
}

int count_peaks(const std::vector<double>& a) {
  if (a.size() < 3) return 0;
  const auto [lo, hi] = std::minmax_element(a.begin(), a.end());
  const double mid = 0.5 * (*lo + *hi);
  if (!(*hi - *lo > 1e-9 * std::max(1.0, std::abs(*hi)))) return 0;  // flat profile: no peaks
  int peaks = 0;
  const std::size_t n = a.size();
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (!(a[i] > a[i - 1]) || a[i] <= mid) continue;
    std::size_t j = i;  // walk a plateau
    while (j + 1 < n && a[j + 1] == a[i]) ++j;
    if (j + 1 < n && a[j + 1] < a[i]) ++peaks;
    i = j;
  }
  return peaks;
}

Result1D run_continuum1d(const Params1D& p) {
  validate(p);
  const int n = p.points;
  const double h = 1.0 / (n - 1);  // grid step in xi
  std::vector<double> A(n), I(n), x(n), work;
  std::mt19937_64 rng = rnd::stream(p.seed, "continuum1d");  // its own stream (docs/random.md)
  for (int i = 0; i < n; ++i) {
    const double xi = i * h, xx = xi * p.length;
    if (p.init == "sin") {
      A[i] = I[i] = p.rho_u * (1 + std::sin(p.k0 * xx));
    } else {
      A[i] = p.rho_u * (1 + p.noise * rnd::uniform(rng, -1, 1));
      I[i] = p.rho_u * (1 + p.noise * rnd::uniform(rng, -1, 1));
    }
  }
  A[0] = I[0] = A[n - 1] = I[n - 1] = p.rho_u;

  auto length_at = [&](double t) {
    if (p.grow_to <= 0) return p.length;
    return p.length + (p.grow_to - p.length) * std::min(1.0, t / p.grow_time);
  };
  const double growth_rate = p.grow_to > 0 ? (p.grow_to - p.length) / p.grow_time : 0.0;  // dL/dt

  const long steps = static_cast<long>(std::ceil(p.t_end / p.dt * (1 - 1e-12)));
  const double dt = steps > 0 ? p.t_end / steps : 0;
  std::vector<double> prodA(n), prodI(n);
  for (long s = 0; s < steps; ++s) {
    const double t = s * dt;
    const double Lmid = length_at(t + 0.5 * dt);
    const double dilution = (p.grow_to > 0 && t < p.grow_time) ? growth_rate / Lmid : 0.0;
    for (int i = 1; i < n - 1; ++i) {
      // A = I = 0 happens exactly at the minima of the 1 + sin(k0 x) start: there A^2/I -> 0
      // along A = I, so an absent activator produces nothing whatever I is.
      const bool singular = A[i] > 0 ? !(I[i] > 0) : I[i] < 0;
      if (singular || !std::isfinite(A[i]) || !std::isfinite(I[i]) || A[i] < 0) {
        std::ostringstream msg;
        msg << "continuum1d blew up at t = " << t << " (step " << s << ") at x = " << i * h * length_at(t)
            << ": A = " << A[i] << ", I = " << I[i] << " (use a smaller --dt)";
        throw SimulationError(msg.str());
      }
      prodA[i] = A[i] > 0 ? A[i] * A[i] / I[i] : 0.0;
      prodI[i] = A[i] * A[i] / p.rho_u;
    }
    // (1 + dt gamma + dt L'/L) rho_i - dt gamma d / (L h)^2 (rho_{i-1} - 2 rho_i + rho_{i+1}) = rho_i + dt gamma prod_i
    const double inv_dx2 = 1.0 / (Lmid * Lmid * h * h);
    for (int spc = 0; spc < 2; ++spc) {
      std::vector<double>& r = spc == 0 ? A : I;
      const std::vector<double>& prod = spc == 0 ? prodA : prodI;
      const double c = dt * p.gamma * (spc == 0 ? p.dA : p.dI) * inv_dx2;
      const double d = 1 + dt * p.gamma + dt * dilution + 2 * c;
      for (int i = 1; i < n - 1; ++i) r[i] += dt * p.gamma * prod[i];
      solve_dirichlet(c, d, r, work);
    }
  }
  Result1D out;
  out.t = steps * dt;
  out.length = length_at(out.t);
  out.steps = steps;
  for (int i = 0; i < n; ++i) x[i] = i * h * out.length;
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(A[i]) || !std::isfinite(I[i]))
      throw SimulationError("continuum1d blew up before t_end (non-finite values); use a smaller --dt");
  out.peaks = count_peaks(A);
  out.k = 2 * M_PI * out.peaks / out.length;
  out.x = std::move(x);
  out.A = std::move(A);
  out.I = std::move(I);
  return out;
}

}  // namespace tv::continuum
