// The paper's 1D continuum Gierer-Meinhardt runs (Appendix B, Fig 9b-d):
//   dA/dt = gamma (dA_g A_xx + A^2/I - A) - (L'/L) A
//   dI/dt = gamma (dI_g I_xx + A^2/rho_u - I) - (L'/L) I
// on 0 <= x <= L(t), Dirichlet A = I = rho_u at both ends (dA_g = D_A/gamma, dI_g = D_I/gamma).
// Optional uniform domain growth L: L0 -> L1 linearly over grow_time; solved on the fixed
// coordinate xi = x / L in [0, 1], so growth adds the dilution term -(L'/L) rho.
// Time stepper: semi-implicit (IMEX) Euler, implicit in diffusion and linear decay, explicit
// in the production terms; one tridiagonal (Thomas) solve per species per step.
#pragma once
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace tv::continuum {

struct Params1D {
  double length = 2 * M_PI;   // L0
  double dA = 0.01, dI = 0.1;  // D_A / gamma, D_I / gamma
  double gamma = 1, rho_u = 1;
  int points = 401;            // grid points including both ends
  double dt = 0.01;
  double t_end = 300;
  std::string init = "random";  // "random": rho = rho_u (1 + noise U(-1,1)) per species | "sin": rho_u (1 + sin(k0 x))
  double k0 = 4, noise = 0.1;
  std::uint64_t seed = 1;
  double grow_to = 0;           // L1 (0: no growth)
  double grow_time = 0;         // duration of the growth (from t = 0)
};

void validate(const Params1D& p);  // throws tv::InvalidInput naming the option

struct Result1D {
  std::vector<double> x, A, I;  // final profile
  double length = 0, t = 0;
  int peaks = 0;                // interior maxima of A above its mid-range
  double k = 0;                 // dominant wavenumber 2 pi peaks / L
  long steps = 0;
};

// Counts interior local maxima of a above (min + max) / 2 (a plateau counts once).
int count_peaks(const std::vector<double>& a);

Result1D run_continuum1d(const Params1D& p);

}  // namespace tv::continuum
