// The Brusselator (Prigogine & Lefever 1968) as a reaction law of the Turing module, species
// A (= u, the activator) and I (= v, the substrate), in concentrations:
//   R_A = gamma (a - (b + 1) rho_A + rho_A^2 rho_I),   R_I = gamma (b rho_A - rho_A^2 rho_I),
// transport mu_A = gamma chi phi, mu_I = gamma phi as for the other laws (chi = D_u / D_v).
// Uniform steady state (a, b / a). In the continuum it is Turing-unstable for
// b > (1 + a sqrt(chi))^2 and oscillates (Hopf) for b > 1 + a^2; the defaults a = 2, b = 3.5
// with chi = 0.1 lie between the two (2.66 < 3.5 < 5). Scene keys: turing.brusselator_a, _b.
#include <memory>

#include "src/turing/reaction.h"

namespace tv::chem {
namespace {

class Brusselator final : public ReactionLaw {
 public:
  explicit Brusselator(const Params& p)
      : g_(p.gamma),
        chi_(p.chi),
        phi_(p.phi),
        a_(p.law_param("brusselator_a")),
        b_(p.law_param("brusselator_b")) {}
  std::string name() const override { return "brusselator"; }
  std::vector<std::string> species() const override { return {"A", "I"}; }
  std::vector<double> transport() const override { return {g_ * chi_ * phi_, g_ * phi_}; }
  void rates(const double* r, double* out) const override {
    const double a2i = r[0] * r[0] * r[1];
    out[0] = g_ * (a_ - (b_ + 1) * r[0] + a2i);
    out[1] = g_ * (b_ * r[0] - a2i);
  }
  void jacobian(const double* r, double* J) const override {
    J[0] = g_ * (-(b_ + 1) + 2 * r[0] * r[1]);
    J[1] = g_ * r[0] * r[0];
    J[2] = g_ * (b_ - 2 * r[0] * r[1]);
    J[3] = -g_ * r[0] * r[0];
  }
  std::vector<double> uniform_steady_state() const override { return {a_, b_ / a_}; }

 private:
  double g_, chi_, phi_, a_, b_;
};

}  // namespace

ReactionEntry law_brusselator() {
  return {"brusselator",
          {law_key("brusselator_a", 2.0, param::positive(), "N/L^3",
                   "brusselator: feed a (steady rho_A = a) [E]"),
           law_key("brusselator_b", 3.5, param::positive(), "1",
                   "brusselator: conversion b (steady rho_I = b/a) [E]")},
          [](const Params& p) { return std::make_unique<Brusselator>(p); }};
}

}  // namespace tv::chem
