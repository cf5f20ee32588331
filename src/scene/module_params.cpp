#include "src/scene/module_params.h"

namespace tv::scene {

mech::Params mechanics_params(const Scene& sc) {
  mech::Params p;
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
  p.model = sc.text("turing", "model");
  p.chi = sc.real("turing", "chi");
  p.gamma = sc.real("turing", "gamma");
  p.phi = sc.real("turing", "phi");
  p.rho_u = sc.real("turing", "rho_u");
  p.dt = sc.real("turing", "dt");
  p.dt_unit = sc.text("turing", "dt_units") == "gamma" ? "1/gamma" : "time";
  p.integrator = sc.text("turing", "integrator");
  p.reaction_tolerance = sc.real("turing", "reaction_tolerance");
  p.step_tolerance = sc.real("turing", "step_tolerance");
  p.tolerance = sc.real("turing", "tolerance");
  p.linear_solver = sc.text("turing", "linear_solver");
  p.init = sc.text("turing", "init");
  p.init_csv = sc.text("turing", "init_csv");
  p.init_mean = {{"A", sc.real("turing", "mean_A")}, {"I", sc.real("turing", "mean_I")}};
  p.guard_factor = sc.real("turing", "guard_factor");
  p.guard_collapse = sc.real("turing", "guard_collapse");
  p.guard_step_change = sc.real("turing", "guard_step_change");
  p.error_every = static_cast<int>(sc.integer("turing", "error_every"));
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
  if (sc.has("division")) p.v_th = sc.real("division", "v_th");
  growth::validate(p);
  return p;
}

}  // namespace tv::scene
