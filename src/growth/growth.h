// Cell growth (docs/model.md §5, Eqs 7-8): dv_eq,j/dt = lambda_j v_ref with
//   lambda_j = H(rho_Aj) lambda_ref,j ("activator"),  lambda_ref,j ("constant"),  0 ("arrested"),
//   H(rho) = rho^alpha / (rho_sw^alpha + rho^alpha).
// lambda_ref is white noise around a drift, so v_eq / v_ref is Brownian motion with drift nu and
// diffusion sigma^2; a cell born at v_th/2 first reaches v_th after an inverse-Gaussian time:
//   d = v_th / (2 v_ref), nu = d / tau_cycle, sigma^2 = tau_sd^2 nu^3 / d,
// so the cycle time has mean tau_cycle and s.d. tau_sd. Per step dt: lambda_ref ~ N(nu, sigma^2/dt).
#pragma once
#include <random>
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/param_table.h"

namespace tv::growth {

// growth.mode: lambda_j = H(rho) lambda_ref | lambda_ref | 0
enum class Mode { Activator, Constant, Arrested };

}  // namespace tv::growth

namespace tv::param {
template <>
struct ChoiceNames<growth::Mode> {
  static constexpr const char* names[] = {"activator", "constant", "arrested"};
  static constexpr std::pair<const char*, growth::Mode> aliases[] = {{nullptr, {}}};
};
}  // namespace tv::param

namespace tv::growth {

// The defaults are the member initialisers; the scene keys are param_table() (below).
struct Params {
  param::Choice<Mode> mode = Mode::Activator;
  double tau_cycle = 50;  // mean cell cycle
  double tau_sd = 5;      // s.d. of the cycle (paper: 0.1 tau_cycle; scene key tau_sd_frac)
  double hill = 10;       // Hill coefficient alpha
  double rho_sw = 0.5;    // switching concentration
  double v_ref = 1;       // reference volume
  double v_th = topo::DivisionParams{}.v_th;  // division threshold of v_eq ([division] v_th)
  std::string species = "A";                  // the activator that drives growth in "activator" mode
};

// The [growth] keys (v_th is [division]'s, src/scene/sections.h).
const param::Table<Params>& param_table();

// Throws tv::InvalidInput naming the key, e.g. "growth.tau_cycle must be > 0 (got 0)".
void validate(const Params& p);

// H(rho) = rho^alpha / (rho_sw^alpha + rho^alpha), evaluated without overflow for large alpha.
double hill(double rho, double rho_sw, double alpha);

class Growth {
 public:
  explicit Growth(const Params& p);  // validates p
  const Params& params() const { return p_; }
  void set_params(const Params& p);  // stage changes (e.g. mode -> "arrested")

  double drift() const { return nu_; }         // nu = (v_th / 2 v_ref) / tau_cycle
  double diffusion() const { return sigma2_; }  // sigma^2 = tau_sd^2 nu^3 / d

  // v_eq += lambda v_ref dt for every cell; draws lambda_ref (stored in t.state.lambda_ref) from
  // rng in cell order. "activator" mode needs the species p.species in t.state.species.
  void advance(Tissue& t, const Geometry& g, double dt, std::mt19937_64& rng);
  // Cells (compiled indices) with v_eq >= v_th, ascending.
  std::vector<int> cells_to_divide(const Tissue& t) const;

 private:
  Params p_;
  double nu_ = 0, sigma2_ = 0;
};

}  // namespace tv::growth
