// The energy-term registry (docs/mechanics.md "Energy terms"): every term a scene can select,
// by name, with its own [mechanics] scene keys. make_model() builds the model from it, the
// scene schema lists the keys, and the scene -> Params copy reads them (like the reaction laws
// of src/turing/reaction.h). A new term is one file defining `EnergyTermEntry term_<name>()`
// plus its name in TV_ENERGY_TERMS (src/mechanics/energy_terms.cpp).
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/mechanics/energy.h"
#include "src/mechanics/mechanics.h"
#include "src/param_table.h"

namespace tv::mech {

struct EnergyTermEntry {
  std::string name;
  // The term's own scene keys in [mechanics], each a real stored in Params::terms (term_key).
  param::Table<Params> keys;
  // The term for these parameters, or nullptr when it is off (e.g. its coefficient is 0).
  std::function<std::unique_ptr<EnergyTerm>(const Params&)> make;
};

// One of a term's own keys: a real stored in Params::terms[name] (default `def`).
param::Key<Params> term_key(const char* name, double def, param::Range r, const char* unit, const char* doc);
// The value of a term's key `name` in p (its registered default when unset); throws
// tv::InvalidInput when no registered term has the key.
double term_param(const Params& p, const std::string& name);

// The registered terms, in TV_ENERGY_TERMS order (the order in which they are summed).
const std::vector<EnergyTermEntry>& energy_terms();

}  // namespace tv::mech
