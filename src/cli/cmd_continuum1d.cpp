// turingvertex continuum1d: the paper's Fig 9 1D continuum Gierer-Meinhardt runs.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "geometry/io.h"
#include "geometry/types.h"
#include "src/cli.h"
#include "src/continuum/continuum1d.h"

namespace {

int run_continuum1d(const std::vector<std::string>& args) {
  CLI::App app{
      "1D continuum Gierer-Meinhardt on 0 <= x <= L with rho = rho_u at both ends (paper Fig 9).\n"
      "Prints the final dominant wavenumber k = 2 pi * (activator peaks) / L, a peak being an interior\n"
      "local maximum of A above (min A + max A)/2; so 1 + sin 4x on [0, 2 pi] reads k = 4.",
      "turingvertex continuum1d"};
  tv::continuum::Params1D p;
  std::string out, init = p.init;
  bool quiet = false;
  app.add_option("--length", p.length, "initial domain length L0 (default 2 pi)");
  app.add_option("--dA", p.dA, "D_A / gamma (default 0.01)");
  app.add_option("--dI", p.dI, "D_I / gamma (default 0.1)");
  app.add_option("--gamma", p.gamma, "reaction rate gamma (default 1)");
  app.add_option("--rho-u", p.rho_u, "reference concentration = boundary value (default 1)");
  app.add_option("--points", p.points, "grid points including both ends (default 401)");
  app.add_option("--dt", p.dt, "time step (default 0.01)");
  app.add_option("--t-end", p.t_end, "end time (default 300)");
  app.add_option("--init", init, "random (rho_u (1 + noise U(-1,1)), default) | sin (rho_u (1 + sin(k0 x)))");
  app.add_option("--k0", p.k0, "wavenumber of the sin start (default 4)");
  app.add_option("--noise", p.noise, "amplitude of the random start (default 0.1)");
  app.add_option("--seed", p.seed, "seed of the random start (default 1)");
  app.add_option("--grow-to", p.grow_to, "final domain length L1 (default: no growth), e.g. 12.566 for 4 pi");
  app.add_option("--grow-time", p.grow_time, "duration of the linear growth L0 -> L1 from t = 0");
  app.add_option("-o,--output", out, "write the final profile as CSV x,A,I");
  app.add_flag("--quiet", quiet, "print only the wavenumber");
  if (int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  p.init = init;
  const auto r = tv::continuum::run_continuum1d(p);
  if (!out.empty()) {
    std::ostringstream s;
    s.precision(17);
    s << "x,A,I\n";
    for (std::size_t i = 0; i < r.x.size(); ++i) s << r.x[i] << ',' << r.A[i] << ',' << r.I[i] << '\n';
    tv::write_file_atomic(out, s.str());
  }
  if (quiet)
    std::printf("%.6g\n", r.k);
  else
    std::printf("k = %.6g (%d activator peaks on L = %.6g at t = %.6g, %ld steps)\n", r.k, r.peaks, r.length, r.t,
                r.steps);
  return 0;
}

const tv::cli::Registrar reg("continuum1d", "the paper's 1D continuum GM runs (Fig 9): dominant wavenumber + profile",
                             run_continuum1d);

}  // namespace
