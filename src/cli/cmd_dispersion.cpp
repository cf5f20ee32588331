// turingvertex dispersion: sigma(k) of the continuum Gierer-Meinhardt system at rho = rho_u.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "geometry/types.h"
#include "src/cli.h"
#include "src/continuum/dispersion.h"

namespace {

int run_dispersion(const std::vector<std::string>& args) {
  CLI::App app{
      "Prints CSV `k,sigma`: the growth rate per unit gamma of the mode k of the continuum\n"
      "Gierer-Meinhardt system linearised at rho_A = rho_I = rho_u (largest real part of the\n"
      "eigenvalues of [[1, -1], [2, -1]] - k^2 diag(dA, dI)); the unstable band and k_max go to stderr.",
      "turingvertex dispersion"};
  double dA = 0.01, dI = 0.1, kmax = 10;
  int points = 201;
  bool quiet = false;
  app.add_option("--dA", dA, "activator diffusion / gamma (the network's chi*phi)")->required();
  app.add_option("--dI", dI, "inhibitor diffusion / gamma (the network's phi)")->required();
  app.add_option("--kmax", kmax, "largest k printed (default 10)");
  app.add_option("--points", points, "number of k values, evenly spaced on [0, kmax] (default 201)");
  app.add_flag("--quiet", quiet, "no summary on stderr");
  if (int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  if (!(dA > 0) || !std::isfinite(dA)) throw tv::InvalidInput("dispersion: --dA must be > 0");
  if (!(dI > 0) || !std::isfinite(dI)) throw tv::InvalidInput("dispersion: --dI must be > 0");
  if (!(kmax > 0) || !std::isfinite(kmax)) throw tv::InvalidInput("dispersion: --kmax must be > 0");
  if (points < 2 || points > 10000000) throw tv::InvalidInput("dispersion: --points must be in [2, 10^7]");
  std::printf("k,sigma\n");
  for (int i = 0; i < points; ++i) {
    const double k = kmax * i / (points - 1);
    std::printf("%.17g,%.17g\n", k, tv::continuum::gm_growth_rate(k * k, dA, dI));
  }
  if (!quiet) {
    const auto band = tv::continuum::gm_unstable_band(dA, dI);
    if (band[1] > 0)
      std::fprintf(stderr, "unstable band %.6g < k < %.6g, k_max = %.6g (sigma = %.6g per unit gamma)\n", band[0],
                   band[1], tv::continuum::gm_k_max(dA, dI),
                   tv::continuum::gm_growth_rate(std::pow(tv::continuum::gm_k_max(dA, dI), 2), dA, dI));
    else
      std::fprintf(stderr, "no unstable band: the uniform state is linearly stable for every k > 0\n");
  }
  return 0;
}

const tv::cli::Registrar reg("dispersion", "dispersion relation sigma(k) of the continuum GM system (CSV k,sigma)",
                             run_dispersion);

}  // namespace
