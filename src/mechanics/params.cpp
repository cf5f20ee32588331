// The [mechanics] parameter table and validate() (src/mechanics/mechanics.h).
#include <string>

#include "src/mechanics/energy_terms.h"
#include "src/mechanics/mechanics.h"

namespace tv::mech {

const param::Table<Params>& param_table() {
  using namespace param;
  static const Table<Params> t = {
      real<Params>("kv", &Params::kv, positive(), "1/L^3", "volume elasticity k_v [T]"),
      real<Params>("kappa_s", &Params::kappa_s, at_least(0), "1/L^2", "surface energy kappa_s [P]"),
      real<Params>("eta_c", &Params::eta_c, positive(), "T", "friction per cell eta_c [P]"),
      real<Params>("dt", &Params::dt, positive(), "T", "mechanics step dt_v [T]"),
      text_choice<Params>("solver", &Params::solver, {"direct", "iterative"}, "friction solve"),
      text_choice<Params>("ordering", &Params::ordering, {"nd", "amd"},
                          "direct friction solve: fill-reducing ordering of its cell matrix when one is taken "
                          "afresh (nd: METIS nested dissection; amd: approximate minimum degree) [E]"),
      text_choice<Params>("integrator", &Params::integrator, {"euler", "rk", "implicit"}, "time integrator"),
      real<Params>("energy_rise_tol", &Params::energy_rise_tol, at_least(0), "1",
                   "a step raising U by more than this x (|U| + 1) with v_eq fixed stops the run (a gradient "
                   "flow must not rise)"),
      real<Params>("tolerance", &Params::tolerance, positive(), "1",
                   "E_th (iterative) / error tolerance (rk)"),
      integer<Params>("error_every", &Params::error_every, between(0, 1e9), "1",
                      "euler, implicit: step-doubling error sample every k-th step (0: off; summary.json "
                      "error_estimate)"),
  };
  return t;
}

namespace {
void require(bool ok, const std::string& key, const std::string& what, const std::string& got) {
  if (!ok) throw InvalidInput(key + " must be " + what + " (got " + got + ")");
}
}  // namespace

void validate(const Params& p) {
  param::check(param_table(), p, "mechanics");
  // settings that are not scene keys
  const auto s = [](double x) { return param::shortest(x); };
  require(param::at_least(0).contains(p.rk_tolerance), "mechanics.rk_tolerance", ">= 0", s(p.rk_tolerance));
  require(param::positive().contains(p.dt_min), "mechanics.dt_min", "> 0", s(p.dt_min));
  require(param::positive().contains(p.dt_max), "mechanics.dt_max", "> 0", s(p.dt_max));
  require(p.collapse_fraction > 0 && p.collapse_fraction < 1, "mechanics.collapse_fraction", "in (0, 1)",
          s(p.collapse_fraction));
  require(p.max_iterations >= 1, "mechanics.max_iterations", ">= 1", std::to_string(p.max_iterations));
  require(p.threads >= 0, "run.threads", ">= 0", std::to_string(p.threads));
  // the registered energy terms' own keys (src/mechanics/energy_terms.h)
  std::size_t known = 0;  // the keys of p.terms that some registered term declares
  for (const auto& e : energy_terms())
    for (const auto& k : e.keys) {
      known += p.terms.count(k.name);
      if (const std::string why = k.problem(p); !why.empty())
        throw InvalidInput("mechanics." + k.name + " " + why + " (got " + k.get(p) + ")");
    }
  if (known != p.terms.size())
    throw InvalidInput("mechanics: a parameter of Params::terms belongs to no registered energy term (" +
                       std::to_string(p.terms.size() - known) + " unknown)");
}

}  // namespace tv::mech
