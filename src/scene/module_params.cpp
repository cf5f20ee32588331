#include "src/scene/module_params.h"

#include <algorithm>

#include "src/mechanics/energy_terms.h"
#include "src/turing/reaction.h"

namespace tv::scene {

namespace {
// Every key of `t` the scene's `section` holds (given or defaulted) into p.
template <class P>
void read_table(const Scene& sc, const char* section, const param::Table<P>& t, P& p) {
  for (const auto& k : t)
    if (sc.has_key(section, k.name)) k.set(p, sc.value(section, k.name));
}
}  // namespace

mech::Params mechanics_params(const Scene& sc) {
  mech::Params p;
  for (const auto& e : mech::energy_terms()) read_table(sc, "mechanics", e.keys, p);
  p.kv = sc.real("mechanics", "kv");
  p.kappa_s = sc.real("mechanics", "kappa_s");
  p.eta_c = sc.real("mechanics", "eta_c");
  p.dt = sc.real("mechanics", "dt");
  p.solver = sc.text("mechanics", "solver");
  p.integrator = sc.text("mechanics", "integrator");
  p.tolerance = sc.real("mechanics", "tolerance");
  p.energy_rise_tol = sc.real("mechanics", "energy_rise_tol");
  p.error_every = static_cast<int>(sc.integer("mechanics", "error_every"));
  p.threads = static_cast<int>(sc.integer("run", "threads"));  // a run setting, not a model parameter
  if (sc.has("reconnection") && sc.real("reconnection", "crossing") > 0) {
    p.reconnect = topo::ReconnectionParams{sc.real("reconnection", "dl_th")};
    p.reconnect_level = sc.real("reconnection", "crossing");
  }
  mech::validate(p);
  return p;
}

chem::Params turing_params(const Scene& sc) {
  chem::Params p;
  p.init_mean.clear();
  read_table(sc, "turing", chem::param_table(), p);
  for (const auto& e : chem::reaction_entries())
    if (e.name == p.model) read_table(sc, "turing", e.keys, p);
  // mean_<species> of species other than the declared A and I
  for (const auto& [key, v] : sc.section("turing"))
    if (key.rfind("mean_", 0) == 0 && key != "mean_A" && key != "mean_I") p.init_mean[key.substr(5)] = v.real;
  // the declared means (defaulted in every scene) only for a law that has those species
  const auto species = chem::make_reaction(p)->species();
  for (const char* s : {"A", "I"})
    if (std::find(species.begin(), species.end(), s) == species.end()) p.init_mean.erase(s);
  chem::validate(p);
  return p;
}

growth::Params growth_params(const Scene& sc) {
  growth::Params p;
  p.mode = sc.text("growth", "mode");
  p.tau_cycle = sc.real("growth", "tau_cycle");
  p.tau_sd = sc.real("growth", "tau_sd_frac") * p.tau_cycle;
  p.hill = sc.real("growth", "hill");
  p.rho_sw = sc.real("growth", "rho_sw");
  p.v_ref = sc.real("growth", "v_ref");
  p.species = sc.text("growth", "species");
  if (sc.has("division")) p.v_th = sc.real("division", "v_th");
  growth::validate(p);
  return p;
}

}  // namespace tv::scene
