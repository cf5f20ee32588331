#include "src/continuum/dispersion.h"

#include <cmath>

namespace tv::continuum {

Mode gm_mode(double q, double dA, double dI) {
  const double a = 1 - dA * q, b = -1, c = 2, d = -1 - dI * q;
  const double tr = a + d, det = a * d - b * c;
  const double disc = tr * tr - 4 * det;
  Mode m;
  if (disc >= 0) {
    const double lam = 0.5 * (tr + std::sqrt(disc));
    m.sigma = lam;
    // (a - lam) x + b y = 0  ->  (x, y) = (-b, a - lam) = (1, a - lam)
    const double x = -b, y = a - lam, n = std::hypot(x, y);
    m.vec = {x / n, y / n};
  } else {
    m.sigma = 0.5 * tr;
    m.imag = 0.5 * std::sqrt(-disc);
  }
  return m;
}

double gm_growth_rate(double q, double dA, double dI) { return gm_mode(q, dA, dI).sigma; }

std::array<double, 2> gm_unstable_band(double dA, double dI) {
  const double B = dI - dA, A = dA * dI;
  const double disc = B * B - 4 * A;
  if (B <= 0 || disc <= 0) return {0, 0};
  const double s = std::sqrt(disc);
  return {std::sqrt((B - s) / (2 * A)), std::sqrt((B + s) / (2 * A))};
}

double gm_k_max(double dA, double dI) {
  auto band = gm_unstable_band(dA, dI);
  double lo = band[0], hi = band[1];
  if (hi <= 0) return 0;
  const double r = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo);
  double f1 = gm_growth_rate(x1 * x1, dA, dI), f2 = gm_growth_rate(x2 * x2, dA, dI);
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    if (f1 < f2) {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + r * (hi - lo);
      f2 = gm_growth_rate(x2 * x2, dA, dI);
    } else {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - r * (hi - lo);
      f1 = gm_growth_rate(x1 * x1, dA, dI);
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace tv::continuum
