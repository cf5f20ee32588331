#include "src/scene/module_params.h"

#include <algorithm>
#include <filesystem>

#include "src/mechanics/energy_terms.h"
#include "src/mechanics/parallel.h"
#include "src/turing/reaction.h"

namespace tv::scene {

mech::Params mechanics_params(const Scene& sc) {
  mech::Params p = read_section(sc, "mechanics", mech::param_table());
  for (const auto& e : mech::energy_terms()) read_table(sc, "mechanics", e.keys, p);  // registered terms' keys
  p.threads = run_params(sc).threads;  // a run setting, not a model parameter
  const ReconnectionParams r = reconnection_params(sc);
  if (sc.has("reconnection") && r.crossing > 0) {
    p.reconnect = r.topology();
    p.reconnect_level = r.crossing;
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
  p.threads = mech::resolve_threads(run_params(sc).threads);  // a run setting, as for the mechanics
  chem::validate(p);
  return p;
}

std::string run_folder_species(const std::string& dir) {
  const std::string path = dir + "/scene.toml";
  if (!std::filesystem::exists(path)) return "";
  return output_params(Scene::load(path)).species;
}

growth::Params growth_params(const Scene& sc) {
  growth::Params p = read_section(sc, "growth", growth::param_table());
  p.v_th = division_params(sc).v_th;
  growth::validate(p);
  return p;
}

}  // namespace tv::scene
