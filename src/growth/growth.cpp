#include "src/growth/growth.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "src/random/random.h"

namespace tv::growth {
namespace {
void require(bool ok, const std::string& key, const std::string& what, double got) {
  if (!ok) {
    std::ostringstream s;
    s << "growth." << key << " must be " << what << " (got " << got << ")";
    throw InvalidInput(s.str());
  }
}
}  // namespace

void validate(const Params& p) {
  if (p.mode != "activator" && p.mode != "constant" && p.mode != "arrested")
    throw InvalidInput("growth.mode must be \"activator\", \"constant\" or \"arrested\" (got \"" + p.mode + "\")");
  auto fin = [](double x) { return std::isfinite(x); };
  require(fin(p.tau_cycle) && p.tau_cycle > 0, "tau_cycle", "> 0", p.tau_cycle);
  require(fin(p.tau_sd) && p.tau_sd >= 0, "tau_sd", ">= 0", p.tau_sd);
  require(fin(p.hill) && p.hill > 0, "hill", "> 0", p.hill);
  require(fin(p.rho_sw) && p.rho_sw > 0, "rho_sw", "> 0", p.rho_sw);
  require(fin(p.v_ref) && p.v_ref > 0, "v_ref", "> 0", p.v_ref);
  require(fin(p.v_th) && p.v_th > 0, "v_th", "> 0", p.v_th);
  if (p.mode == "activator" && p.species.empty()) throw InvalidInput("growth.species must name a species");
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
  if (p_.mode == "arrested" || !(dt > 0)) return;
  int species = -1;
  if (p_.mode == "activator") {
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
