// Linear stability of the continuum Gierer-Meinhardt system (paper Appendix B, Fig 9a), per
// unit gamma, at the uniform state rho_A = rho_I = rho_u:
//   d/dt (a, i) = (J - q diag(d_A, d_I)) (a, i),  J = [[1, -1], [2, -1]],  q = k^2
// (J does not depend on rho_u). On the cell network q is an eigenvalue of the area-weighted
// Laplacian (uniform volumes), with d_A = chi phi, d_I = phi (docs/model.md §4).
#pragma once
#include <array>

namespace tv::continuum {

// Largest real part of the eigenvalues of J - q diag(dA, dI).
double gm_growth_rate(double q, double dA, double dI);
// The eigenvalue pair (real parts and imaginary magnitude) and the eigenvector of the
// largest-real-part eigenvalue when it is real (for seeding a pure mode).
struct Mode {
  double sigma = 0;                // largest real part
  double imag = 0;                 // |imaginary part| (0 for a real eigenvalue)
  std::array<double, 2> vec{1, 0};  // eigenvector (activator, inhibitor) when imag == 0
};
Mode gm_mode(double q, double dA, double dI);

// Unstable band: sigma > 0 exactly for q_lo < k^2 < q_hi (det < 0); returns {k_lo, k_hi},
// or {0, 0} when there is no band: det = 1 - (dI - dA) q + dA dI q^2.
std::array<double, 2> gm_unstable_band(double dA, double dI);
// The most unstable wavenumber (maximiser of sigma over k > 0, golden-section search).
double gm_k_max(double dA, double dI);

}  // namespace tv::continuum
