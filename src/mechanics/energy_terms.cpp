#include "src/mechanics/energy_terms.h"

#include <cstdlib>

#include "geometry/types.h"

namespace tv::mech {

// The built-in terms (classes in energy.h; their coefficients are the core keys kv, kappa_s).
EnergyTermEntry term_volume_elasticity() {
  return {"volume_elasticity", {}, [](const Params& p) { return std::make_unique<VolumeElasticity>(p.kv); }};
}
EnergyTermEntry term_surface_tension() {
  return {"surface_tension", {}, [](const Params& p) -> std::unique_ptr<EnergyTerm> {
            if (p.kappa_s == 0) return nullptr;
            return std::make_unique<SurfaceTension>(p.kappa_s);
          }};
}

// The registered terms: one name per term in this list (each defines EnergyTermEntry term_<name>()).
#define TV_ENERGY_TERMS(X) X(volume_elasticity) X(surface_tension) X(line_tension)

#define TV_DECLARE_TERM(n) EnergyTermEntry term_##n();
TV_ENERGY_TERMS(TV_DECLARE_TERM)
#undef TV_DECLARE_TERM

const std::vector<EnergyTermEntry>& energy_terms() {
  static const std::vector<EnergyTermEntry> entries = {
#define TV_ADD_TERM(n) term_##n(),
      TV_ENERGY_TERMS(TV_ADD_TERM)
#undef TV_ADD_TERM
  };
  return entries;
}

param::Key<Params> term_key(const char* name, double def, param::Range r, const char* unit, const char* doc) {
  const std::string key = name;
  param::Key<Params> k{key, param::Value::Real, r, unit, doc, {}, {}, nullptr, nullptr, nullptr};
  k.get = [def, key](const Params& p) {
    auto it = p.terms.find(key);
    return param::shortest(it == p.terms.end() ? def : it->second);
  };
  k.set = [key](Params& p, const param::Value& v) {
    p.terms[key] = v.kind == param::Value::Integer ? static_cast<double>(v.integer) : v.real;
  };
  k.problem = [def, key, r](const Params& p) {
    auto it = p.terms.find(key);
    return r.contains(it == p.terms.end() ? def : it->second) ? std::string() : "must be " + r.text();
  };
  return k;
}

double term_param(const Params& p, const std::string& name) {
  if (auto it = p.terms.find(name); it != p.terms.end()) return it->second;
  for (const auto& e : energy_terms())
    for (const auto& k : e.keys)
      if (k.name == name) return std::strtod(k.get(p).c_str(), nullptr);
  throw InvalidInput("mechanics." + name + ": no registered energy term has this parameter");
}

}  // namespace tv::mech
