#include "src/growth/growth.h"

#include <algorithm>
#include <cmath>

#include "src/random/random.h"

namespace tv::growth {
const param::Table<Params>& param_table() {
  using namespace param;
  // tau_sd_frac = tau_sd / tau_cycle (read after tau_cycle: the table's order)
  Key<Params> sd{"tau_sd_frac", Value::Real, between(0, 10), "1", "s.d. of the cycle / tau_cycle [P]", {}, {},
                 nullptr,       nullptr,     nullptr};
  sd.get = [](const Params& p) { return shortest(p.tau_sd / p.tau_cycle); };
  sd.set = [](Params& p, const Value& v) {
    p.tau_sd = (v.kind == Value::Integer ? static_cast<double>(v.integer) : v.real) * p.tau_cycle;
  };
  sd.problem = [](const Params& p) {
    return between(0, 10).contains(p.tau_sd / p.tau_cycle) ? std::string() : "must be in [0, 10] x tau_cycle";
  };
  static const Table<Params> t = {
      choice<Params>("mode", &Params::mode, "growth law"),
      real<Params>("tau_cycle", &Params::tau_cycle, positive(), "T", "mean cell cycle [T]"),
      sd,
      real<Params>("hill", &Params::hill, Range{0, 1000, true}, "1", "Hill coefficient alpha [T]"),
      real<Params>("rho_sw", &Params::rho_sw, positive(), "N/L^3", "switching concentration [T,P]"),
      real<Params>("v_ref", &Params::v_ref, positive(), "L^3", "reference volume [P]"),
      text<Params>("species", &Params::species, "species whose concentration drives mode = activator"),
  };
  return t;
}

void validate(const Params& p) {
  param::check(param_table(), p, "growth");
  if (!param::positive().contains(p.v_th))
    throw InvalidInput("division.v_th must be > 0 (got " + param::shortest(p.v_th) + ")");
  if (p.mode == Mode::Activator && p.species.empty())
    throw InvalidInput("growth.species must name a species");
}

double hill(double rho, double rho_sw, double alpha) {
  if (!(rho > 0)) return 0;
  // 1 / (1 + (rho_sw/rho)^alpha): no overflow of rho^alpha for alpha = 50.
  const double q = std::pow(rho_sw / rho, alpha);
  return std::isfinite(q) ? 1.0 / (1.0 + q) : 0.0;
}

Growth::Growth(const Params& p) { set_params(p); }

void Growth::set_params(const Params& p) {
  validate(p);
  p_ = p;
  const double d = p.v_th / (2 * p.v_ref);
  nu_ = d / p.tau_cycle;
  sigma2_ = p.tau_sd * p.tau_sd * nu_ * nu_ * nu_ / d;
}

void Growth::advance(Tissue& t, const Geometry& g, double dt, std::mt19937_64& rng) {
  const int nc = t.num_cells();
  if (static_cast<int>(t.state.v_eq.size()) != nc)
    throw SimulationError("growth: the cell state has " + std::to_string(t.state.v_eq.size()) +
                          " equilibrium volumes for " + std::to_string(nc) + " cells");
  t.state.lambda_ref.resize(nc);
  if (p_.mode == Mode::Arrested || !(dt > 0)) return;
  int species = -1;
  if (p_.mode == Mode::Activator) {
    auto it = std::find(t.state.species.begin(), t.state.species.end(), p_.species);
    if (it == t.state.species.end())
      throw InvalidInput("growth.mode = \"activator\" needs a species named " + p_.species +
                         " (add a [turing] section, or use growth.mode = \"constant\")");
    species = static_cast<int>(it - t.state.species.begin());
  }
  const double sd = std::sqrt(sigma2_ / dt);
  for (int j = 0; j < nc; ++j) {
    const double lambda_ref = nu_ + sd * rnd::standard_normal(rng);
    t.state.lambda_ref[j] = lambda_ref;
    double lambda = lambda_ref;
    if (species >= 0) lambda *= hill(t.state.m(species, j) / g.cell_volume[j], p_.rho_sw, p_.hill);
    t.state.v_eq[j] += lambda * p_.v_ref * dt;
  }
}

std::vector<int> Growth::cells_to_divide(const Tissue& t) const {
  std::vector<int> out;
  for (int j = 0; j < t.num_cells(); ++j)
    if (t.state.v_eq[j] >= p_.v_th) out.push_back(j);
  return out;
}

}  // namespace tv::growth
