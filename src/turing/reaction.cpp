#include "src/turing/reaction.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>

#include "geometry/types.h"

namespace tv::chem {
namespace {

// Gierer-Meinhardt in the paper's chi, phi, gamma form (Eqs 9-10), in concentrations:
//   R_A = gamma (rho_A^2 / rho_I - rho_A),  R_I = gamma (rho_A^2 / rho_u - rho_I),
// so v R_A = gamma (m_A^2/m_I - m_A) and v R_I = gamma (m_A^2/(rho_u v) - m_I).
class GiererMeinhardt final : public ReactionLaw {
 public:
  explicit GiererMeinhardt(const Params& p) : g_(p.gamma), chi_(p.chi), phi_(p.phi), rho_u_(p.rho_u) {}
  std::string name() const override { return "gierer-meinhardt"; }
  std::vector<std::string> species() const override { return {"A", "I"}; }
  std::vector<double> transport() const override { return {g_ * chi_ * phi_, g_ * phi_}; }
  void rates(const double* r, double* out) const override {
    out[0] = g_ * (r[0] * r[0] / r[1] - r[0]);
    out[1] = g_ * (r[0] * r[0] / rho_u_ - r[1]);
  }
  void jacobian(const double* r, double* J) const override {
    J[0] = g_ * (2 * r[0] / r[1] - 1);
    J[1] = -g_ * r[0] * r[0] / (r[1] * r[1]);
    J[2] = 2 * g_ * r[0] / rho_u_;
    J[3] = -g_;
  }
  std::string domain_problem(const double* r) const override {
    if (!(r[1] > 0)) {
      std::ostringstream s;
      s << "the inhibitor is exhausted (rho_I = " << r[1] << "), so m_A^2/m_I is singular";
      return s.str();
    }
    return {};
  }
  std::vector<double> uniform_steady_state() const override { return {rho_u_, rho_u_}; }
  // (0, 0) attracts every cell whose inhibitor outgrows its activator: a tissue whose activator
  // falls everywhere far below rho_u has collapsed (no pattern can form from there).
  PlausibleRange plausible_range(const std::vector<double>& init_max, double factor,
                                 double collapse_fraction) const override {
    PlausibleRange r = ReactionLaw::plausible_range(init_max, factor, collapse_fraction);
    r.collapse_species = 0;
    r.collapse_level = collapse_fraction * rho_u_;
    r.trivial_state = "the trivial state (rho_A, rho_I) = (0, 0)";
    return r;
  }

 private:
  double g_, chi_, phi_, rho_u_;
};

// Schnakenberg (activator A = u, substrate I = v, named A/I so that spot analysis and
// rendering treat both laws alike):
//   R_A = gamma (a - rho_A + rho_A^2 rho_I),  R_I = gamma (b - rho_A^2 rho_I),
// transport mu_A = gamma chi phi, mu_I = gamma phi (chi = d_u/d_v < 1 for Turing patterns).
// Uniform steady state (a + b, b / (a + b)^2).
class Schnakenberg final : public ReactionLaw {
 public:
  explicit Schnakenberg(const Params& p)
      : g_(p.gamma),
        chi_(p.chi),
        phi_(p.phi),
        a_(p.law_param("schnakenberg_a")),
        b_(p.law_param("schnakenberg_b")) {}
  std::string name() const override { return "schnakenberg"; }
  std::vector<std::string> species() const override { return {"A", "I"}; }
  std::vector<double> transport() const override { return {g_ * chi_ * phi_, g_ * phi_}; }
  void rates(const double* r, double* out) const override {
    const double a2i = r[0] * r[0] * r[1];
    out[0] = g_ * (a_ - r[0] + a2i);
    out[1] = g_ * (b_ - a2i);
  }
  void jacobian(const double* r, double* J) const override {
    J[0] = g_ * (-1 + 2 * r[0] * r[1]);
    J[1] = g_ * r[0] * r[0];
    J[2] = -2 * g_ * r[0] * r[1];
    J[3] = -g_ * r[0] * r[0];
  }
  std::vector<double> uniform_steady_state() const override {
    const double s = a_ + b_;
    return {s, b_ / (s * s)};
  }

 private:
  double g_, chi_, phi_, a_, b_;
};

// Pure transport (reactions off): species are the keys of init_mean, mu_M = p.mu[M] (default 1).
class Diffusion final : public ReactionLaw {
 public:
  explicit Diffusion(const Params& p) {
    for (const auto& [name, mean] : p.init_mean) {
      (void)mean;
      names_.push_back(name);
      auto it = p.mu.find(name);
      mu_.push_back(it == p.mu.end() ? 1.0 : it->second);
    }
  }
  std::string name() const override { return "diffusion"; }
  std::vector<std::string> species() const override { return names_; }
  std::vector<double> transport() const override { return mu_; }
  void rates(const double*, double* out) const override {
    for (std::size_t i = 0; i < names_.size(); ++i) out[i] = 0;
  }
  void jacobian(const double*, double* J) const override {
    for (std::size_t i = 0; i < names_.size() * names_.size(); ++i) J[i] = 0;
  }

 private:
  std::vector<std::string> names_;
  std::vector<double> mu_;
};

}  // namespace

PlausibleRange ReactionLaw::plausible_range(const std::vector<double>& init_max, double factor,
                                            double collapse_fraction) const {
  (void)collapse_fraction;
  const auto ss = uniform_steady_state();
  PlausibleRange r;
  const int n = num_species();
  r.hi.resize(n);
  for (int s = 0; s < n; ++s) {
    double ref = s < static_cast<int>(init_max.size()) ? init_max[s] : 0;
    if (s < static_cast<int>(ss.size())) ref = std::max(ref, ss[s]);
    r.hi[s] = ref > 0 ? factor * ref : std::numeric_limits<double>::infinity();  // nothing to scale by
  }
  return r;
}

// The built-in laws (their classes above); a law in its own file defines law_<name>() there.
ReactionEntry law_gierer_meinhardt() {
  return {"gierer-meinhardt", {}, [](const Params& p) { return std::make_unique<GiererMeinhardt>(p); }};
}
ReactionEntry law_schnakenberg() {
  return {
      "schnakenberg",
      {law_key("schnakenberg_a", 0.1, param::positive(), "1", "schnakenberg: feed a of the activator [E]"),
       law_key("schnakenberg_b", 0.9, param::positive(), "1", "schnakenberg: feed b of the substrate [E]")},
      [](const Params& p) { return std::make_unique<Schnakenberg>(p); }};
}
ReactionEntry law_diffusion() {
  return {"diffusion", {}, [](const Params& p) { return std::make_unique<Diffusion>(p); }};
}

// The registered laws: one name per law in this list (each defines ReactionEntry law_<name>()).
#define TV_REACTION_LAWS(X) X(gierer_meinhardt) X(schnakenberg) X(diffusion) X(brusselator)

#define TV_DECLARE_LAW(n) ReactionEntry law_##n();
TV_REACTION_LAWS(TV_DECLARE_LAW)
#undef TV_DECLARE_LAW

namespace {

struct Registry {
  std::vector<ReactionEntry> entries;  // sorted by name
  int generation = 0;
  void add(ReactionEntry e) {
    auto it = std::find_if(entries.begin(), entries.end(),
                           [&](const ReactionEntry& x) { return x.name == e.name; });
    if (it != entries.end())
      *it = std::move(e);
    else
      entries.push_back(std::move(e));
    std::sort(entries.begin(), entries.end(),
              [](const ReactionEntry& a, const ReactionEntry& b) { return a.name < b.name; });
    ++generation;
  }
};

Registry& registry() {
  static Registry r = [] {
    Registry x;
#define TV_ADD_LAW(n) x.add(law_##n());
    TV_REACTION_LAWS(TV_ADD_LAW)
#undef TV_ADD_LAW
    return x;
  }();
  return r;
}

}  // namespace

param::Key<Params> law_key(const char* name, double def, param::Range r, const char* unit, const char* doc) {
  const std::string key = name;
  param::Key<Params> k{key, param::Value::Real, r, unit, doc, {}, {}, nullptr, nullptr, nullptr};
  k.get = [def, key](const Params& p) {
    auto it = p.law.find(key);
    return param::shortest(it == p.law.end() ? def : it->second);
  };
  k.set = [key](Params& p, const param::Value& v) {
    p.law[key] = v.kind == param::Value::Integer ? static_cast<double>(v.integer) : v.real;
  };
  k.problem = [def, key, r](const Params& p) {
    auto it = p.law.find(key);
    return r.contains(it == p.law.end() ? def : it->second) ? std::string() : "must be " + r.text();
  };
  return k;
}

double Params::law_param(const std::string& key) const {
  if (auto it = law.find(key); it != law.end()) return it->second;
  for (const auto& e : registry().entries)
    for (const auto& k : e.keys)
      if (k.name == key) return std::strtod(k.get(*this).c_str(), nullptr);
  throw InvalidInput("turing." + key + ": no registered reaction law has this parameter");
}

void register_reaction(ReactionEntry entry) { registry().add(std::move(entry)); }
void register_reaction(const std::string& name, ReactionFactory factory) {
  register_reaction(ReactionEntry{name, {}, std::move(factory)});
}

const std::vector<ReactionEntry>& reaction_entries() { return registry().entries; }
int reaction_generation() { return registry().generation; }

std::vector<std::string> reaction_names() {
  std::vector<std::string> names;
  for (const auto& e : registry().entries) names.push_back(e.name);
  return names;
}

std::unique_ptr<ReactionLaw> make_reaction(const Params& p) {
  for (const auto& e : registry().entries)
    if (e.name == p.model) return e.make(p);
  std::string known;
  for (const auto& n : reaction_names()) known += (known.empty() ? "" : ", ") + ("\"" + n + "\"");
  throw InvalidInput("turing.model: unknown reaction law \"" + p.model + "\" (known: " + known + ")");
}

}  // namespace tv::chem
