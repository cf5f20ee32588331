// Reaction laws of the discrete Turing module, chosen by name. A law gives its species,
// each species' transport rate mu_M, and per cell the reaction part v_j R_M(rho_j) of
// dm_Mj/dt (docs/model.md §4). The transport code never looks inside a law: a new law is a
// new class plus one register_reaction call.
#pragma once
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "src/turing/params.h"

namespace tv::chem {

// What a run's guards accept (ReactionLaw::plausible_range).
struct PlausibleRange {
  std::vector<double> hi;     // per species: a concentration above hi[M] in any cell is implausible
  int collapse_species = -1;  // -1: no collapse test
  double collapse_level = 0;  // max over cells of that species must stay above this
  std::string trivial_state;  // for messages, e.g. "(rho_A, rho_I) = (0, 0)"
};

class ReactionLaw {
 public:
  virtual ~ReactionLaw() = default;
  virtual std::string name() const = 0;
  virtual std::vector<std::string> species() const = 0;
  // Transport rate mu_M per species (same order as species()).
  virtual std::vector<double> transport() const = 0;
  // R_M(rho) for one cell (concentration rate; the module multiplies by v_j).
  virtual void rates(const double* rho, double* out) const = 0;
  // dR_M/drho_N at rho, row-major n x n: used by the stability estimate.
  virtual void jacobian(const double* rho, double* J) const = 0;
  // Empty when the state is inside the law's domain; otherwise why not (e.g. the
  // inhibitor of Gierer-Meinhardt is exhausted so m_A^2/m_I is singular).
  virtual std::string domain_problem(const double* rho) const {
    (void)rho;
    return {};
  }
  // A uniform steady state, if the law has one (empty otherwise).
  virtual std::vector<double> uniform_steady_state() const { return {}; }
  // The range a run's concentrations may plausibly reach (the run guards, docs/turing.md):
  // init_max[M] = the largest initial concentration of species M. The default: no cell above
  // factor x max(steady state, init_max) per species, no collapse test. A law with a trivial
  // attractor (Gierer-Meinhardt's (0, 0)) also names the species whose maximum over all cells
  // must stay above collapse_fraction x its steady state.
  virtual PlausibleRange plausible_range(const std::vector<double>& init_max, double factor,
                                         double collapse_fraction) const;
  int num_species() const { return static_cast<int>(species().size()); }
};

using ReactionFactory = std::function<std::unique_ptr<ReactionLaw>(const Params&)>;

// A law as registered: its name (the scene's turing.model), its own scene keys (in [turing],
// each a real bound to Params::law, e.g. "brusselator_a"; read with Params::law_param) and
// its factory. A new law is one file defining `ReactionEntry law_<name>()` plus its name in
// TV_REACTION_LAWS (src/turing/reaction.cpp).
struct ReactionEntry {
  std::string name;
  param::Table<Params> keys;
  ReactionFactory make;
};

// One of a law's own keys: a real stored in Params::law[name] (default `def`).
param::Key<Params> law_key(const char* name, double def, param::Range r, const char* unit, const char* doc);

// Adds a law (replacing any law of that name); its keys become [turing] scene keys.
void register_reaction(ReactionEntry entry);
void register_reaction(const std::string& name, ReactionFactory factory);  // a law without keys
// Names of the registered laws, sorted.
std::vector<std::string> reaction_names();
// The registered laws (sorted by name), and a counter that changes with every registration.
const std::vector<ReactionEntry>& reaction_entries();
int reaction_generation();
// Builds the law p.model; throws tv::InvalidInput listing the known names.
std::unique_ptr<ReactionLaw> make_reaction(const Params& p);

}  // namespace tv::chem
