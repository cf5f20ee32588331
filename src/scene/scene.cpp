#include "src/scene/scene.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "geometry/types.h"
#include "src/growth/growth.h"
#include "src/mechanics/energy_terms.h"
#include "src/mechanics/mechanics.h"
#include "src/scene/sections.h"
#include "src/turing/params.h"
#include "src/turing/reaction.h"

namespace tv::scene {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct KeySpec {
  KeySpec(std::string s, std::string k, Value::Kind kd, std::string d, double l, double h, std::string c,
          std::string doc_, bool open = false, std::string al = "")
      : section(std::move(s)),
        key(std::move(k)),
        kind(kd),
        def(std::move(d)),
        lo(l),
        hi(h),
        choices(std::move(c)),
        doc(std::move(doc_)),
        open_lo(open),
        aliases(std::move(al)) {}
  std::string section;
  std::string key;
  Value::Kind kind;
  std::string def;  // default as text ("" = no default: optional)
  double lo, hi;    // range for numbers (inclusive), ignored otherwise
  std::string choices;  // "a|b|c" for text keys with a fixed set, or ""
  std::string doc;
  bool open_lo = false;  // the range excludes lo ("> 0")
  std::string aliases;   // "a|b": older names still accepted (docs/model.md says which are deprecated)
};

// A module's parameter table (src/param_table.h) as schema entries of `section`.
template <class P>
void add_table(std::vector<KeySpec>& out, const char* section, const param::Table<P>& t) {
  static const P defaults{};
  for (const auto& k : t) {
    std::string choices, aliases;
    for (const auto& c : k.choices) choices += (choices.empty() ? "" : "|") + c;
    for (const auto& c : k.aliases) aliases += (aliases.empty() ? "" : "|") + c;
    out.push_back({section, k.name, k.kind, k.get(defaults), k.range.lo, k.range.hi, choices, k.doc,
                   k.range.open_lo, aliases});
  }
}

// turing.model's choices: the registered reaction laws (src/turing/reaction.h).
std::string law_choices() {
  std::string c;
  for (const auto& n : chem::reaction_names()) c += (c.empty() ? "" : "|") + n;
  return c;
}

// Every key of every section, in section order: each section's table (src/param_table.h) with
// the defaults of its Params{} (tests/test_scene.cpp checks both ways). [turing] holds the keys of
// every registered reaction law too.
std::vector<KeySpec> build_schema() {
  std::vector<KeySpec> keys;
  add_table(keys, "run", run_table());
  add_table(keys, "tissue", tissue_table());
  add_table(keys, "mechanics", mech::param_table());
  for (const auto& e : mech::energy_terms()) add_table(keys, "mechanics", e.keys);  // registered terms' keys
  add_table(keys, "turing", chem::param_table());
  for (auto& k : keys)
    if (k.section == "turing" && k.key == "model") k.choices = law_choices();
  for (const auto& e : chem::reaction_entries()) add_table(keys, "turing", e.keys);
  add_table(keys, "growth", growth::param_table());
  add_table(keys, "division", division_table());
  add_table(keys, "reconnection", reconnection_table());
  add_table(keys, "output", output_table());
  add_table(keys, "output.frames", frames_table());
  return keys;
}

// Rebuilt when a reaction law is registered (its keys and name join [turing]).
const std::vector<KeySpec>& schema() {
  static std::vector<KeySpec> keys;
  static int generation = -1;
  if (generation != chem::reaction_generation()) {
    keys = build_schema();
    generation = chem::reaction_generation();
  }
  return keys;
}

const char* kSectionOrder[] = {"run", "tissue", "mechanics", "turing", "growth", "division", "reconnection",
                               "output", "output.frames"};

// turing.mean_<species>: the initial mean of any species a law has (mean_A, mean_I are declared).
std::optional<KeySpec> find_key(const std::string& section, const std::string& key) {
  for (const auto& k : schema())
    if (section == k.section && key == k.key) return k;
  if (section == "turing" && key.size() > 5 && key.rfind("mean_", 0) == 0)
    return KeySpec("turing", key, Value::Real, "", 0, kInf, "",
                   "initial mean concentration of species " + key.substr(5));
  return std::nullopt;
}
bool known_section(const std::string& s) {
  for (const char* n : kSectionOrder)
    if (s == n) return true;
  return false;
}

std::string where(const std::string& source, const toml::node& n) {
  const auto& src = n.source();
  return source + ":" + std::to_string(src.begin.line);
}

Value parse_default(const KeySpec& k) {
  Value v;
  v.kind = k.kind;
  switch (k.kind) {
    case Value::Real:
      v.real = std::strtod(k.def.c_str(), nullptr);
      break;
    case Value::Integer:
      v.integer = std::strtol(k.def.c_str(), nullptr, 10);
      break;
    case Value::Text: v.text = k.def; break;
    case Value::Boolean:
      v.boolean = k.def == "true";
      break;
  }
  return v;
}

// Converts and range-checks a TOML node against the schema; `loc` names the file line.
Value convert(const KeySpec& k, const toml::node& n, const std::string& loc) {
  const std::string name = k.section + "." + k.key;
  Value v;
  v.kind = k.kind;
  switch (k.kind) {
    case Value::Real:
      if (auto d = n.value_exact<double>()) v.real = *d;
      else if (auto i = n.value_exact<int64_t>()) v.real = static_cast<double>(*i);
      else throw InvalidInput(loc + ": " + name + " must be a number");
      if (!std::isfinite(v.real) || (k.open_lo ? !(v.real > k.lo) : v.real < k.lo) || v.real > k.hi) {
        std::ostringstream s;
        s << loc << ": " << name << " = " << v.real << " is out of range: ";
        if (k.open_lo && k.hi == kInf)
          s << "must be finite and > " << k.lo;
        else
          s << "must be finite and in " << (k.open_lo ? "(" : "[") << k.lo << ", " << k.hi << "]";
        throw InvalidInput(s.str());
      }
      break;
    case Value::Integer:
      if (auto i = n.value_exact<int64_t>()) v.integer = static_cast<long>(*i);
      else throw InvalidInput(loc + ": " + name + " must be an integer");
      if (v.integer < k.lo || static_cast<double>(v.integer) > k.hi) {
        std::ostringstream s;
        s << loc << ": " << name << " = " << v.integer << " is out of range [" << k.lo << ", " << k.hi << "]";
        throw InvalidInput(s.str());
      }
      break;
    case Value::Text:
      if (auto t = n.value_exact<std::string>()) v.text = *t;
      else throw InvalidInput(loc + ": " + name + " must be a string");
      if (!k.choices.empty()) {
        const std::string c = "|" + k.choices + "|" + k.aliases + "|";
        if (c.find("|" + v.text + "|") == std::string::npos)
          throw InvalidInput(loc + ": " + name + " = \"" + v.text + "\" is not one of " + k.choices);
      }
      break;
    case Value::Boolean:
      if (auto b = n.value_exact<bool>()) v.boolean = *b;
      else throw InvalidInput(loc + ": " + name + " must be true or false");
      break;
  }
  return v;
}

void fill_section(std::map<std::string, Value>& sec, const std::string& section) {
  for (const auto& k : schema())
    if (section == k.section && (!k.def.empty() || k.kind == Value::Text) && !sec.count(k.key))
      sec[k.key] = parse_default(k);
}

void read_table(const toml::table& tbl, const std::string& section, const std::string& source,
                std::map<std::string, Value>& out) {
  for (const auto& [key, node] : tbl) {
    const std::string k(key.str());
    if (node.is_table() && known_section(section + "." + k)) continue;  // nested section, read separately
    const auto spec = find_key(section, k);
    if (!spec) throw InvalidInput(where(source, node) + ": unknown key '" + k + "' in [" + section + "]");
    out[k] = convert(*spec, node, where(source, node));
  }
}

}  // namespace

// Limits that involve several keys: the run loop advances its clock by run.dt and writes an
// output every output.every, with a time tolerance of 1e-12 max(1, t_end). A step at or below
// that tolerance never advances the clock (the run would never end), and more outputs than
// kMaxOutputs overflow the output counter and the %04d file names.
static void check_time_limits(const Scene& s, const std::string& where) {
  constexpr double kMaxOutputs = 1e7;
  const double t_end = s.real("run", "t_end");
  const double tiny = 1e-10 * std::max(1.0, t_end);  // 100x the run loop's time tolerance
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) throw InvalidInput(where + ": " + what);
  };
  auto step = [&](const std::string& sec, const std::string& key) {
    if (!s.has(sec)) return;
    const double v = s.real(sec, key);
    std::ostringstream m;
    m << sec << "." << key << " = " << v << " is too small for run.t_end = " << t_end
      << ": a step must exceed 1e-10 max(1, t_end) = " << tiny << " or the clock cannot advance";
    need(v > tiny, m.str());
  };
  step("run", "dt");
  step("mechanics", "dt");
  if (s.has("turing") && s.text("turing", "dt_units") == "time") step("turing", "dt");
  step("reconnection", "interval");
  const double every = s.real("output", "every");
  std::ostringstream m;
  m << "output.every = " << every << " with run.t_end = " << t_end << " asks for " << t_end / every
    << " outputs (at most " << kMaxOutputs << ")";
  need(t_end / every <= kMaxOutputs, m.str());
}

std::string Scene::default_text() {
  return R"(# The built-in default scene: Fig 3a of Okuda et al. 2018 at small scale.
# A ~200-cell monolayer sheet, no growth and no mechanics (the tissue is fixed), chi = 0.1:
# random initial concentrations settle into activator spots.
[run]
name = "default"
t_end = 100.0
seed = 1

[tissue]
kind = "sheet"
cells = 200

[turing]
chi = 0.1
gamma = 1.0
# ros2 (adaptive Rosenbrock): accurate from the paper's random start (rho_I uniform on [0, 0.2]),
# where a fixed explicit reaction step is far past its limit (IMEX at dt = 0.01 gave garbage).
# dt is its largest step; step_tolerance its local error (figures/numerics/README_chemistry.md).
integrator = "ros2"
dt = 1.0
step_tolerance = 1e-4

[output]
every = 10.0

[output.frames]
color = "activator"
view = "external"
size = "800x600"
# one colour scale for every frame: the random start lies in [0, 1], the spots reach
# rho_A 2.8-3.1 (seeds 1-20, figures/default/seed_table.md), so the range covers both
range = "fixed"
range_min = 0.0
range_max = 3.2
)";
}

Scene Scene::load(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream f(path);
  if (!f) throw ReadError(path + ": cannot open scene file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse(ss.str(), path, overrides);
}

namespace {

// [[stage]] actions: what apply_stage_settings (src/run/setup.cpp) and the modules act on.
void read_stage_actions(const toml::node& sn, const std::string& loc, Stage& stg) {
  const toml::array* a = sn.as_array();
  if (!a) throw InvalidInput(loc + ": stage.actions must be an array of strings");
  for (const auto& an : *a) {
    auto txt = an.value<std::string>();
    const std::string ok = "|arrest_growth|constant_growth|activator_growth|randomise|";
    if (!txt || ok.find("|" + *txt + "|") == std::string::npos)
      throw InvalidInput(loc +
                         ": unknown stage action (known: arrest_growth, constant_growth, "
                         "activator_growth, randomise)");
    stg.actions.push_back(*txt);
  }
}

// [[stage]] set: "section.key" = value, checked against the schema.
void read_stage_set(const toml::node& sn, const std::string& loc, const std::string& source, Stage& stg) {
  const toml::table* t = sn.as_table();
  if (!t) throw InvalidInput(loc + ": stage.set must be a table of \"section.key\" = value");
  for (const auto& [qk, qn] : *t) {
    const std::string q(qk.str());
    const auto dot = q.rfind('.');
    const auto spec = dot == std::string::npos ? std::nullopt : find_key(q.substr(0, dot), q.substr(dot + 1));
    if (!spec) throw InvalidInput(where(source, qn) + ": stage.set: unknown key '" + q + "'");
    stg.set[q] = convert(*spec, qn, where(source, qn));
  }
}

// One [[stage]] table.
Stage read_stage(const toml::node& el, const std::string& source) {
  const toml::table* st = el.as_table();
  if (!st) throw InvalidInput(where(source, el) + ": each [[stage]] must be a table");
  Stage stg;
  stg.line = static_cast<int>(el.source().begin.line);
  bool has_t = false;
  for (const auto& [sk, sn] : *st) {
    const std::string k(sk.str());
    const std::string loc = where(source, sn);
    if (k == "t") {
      auto d = sn.value<double>();
      if (!d || !std::isfinite(*d) || *d < 0) throw InvalidInput(loc + ": stage.t must be a time >= 0");
      stg.t = *d;
      has_t = true;
    } else if (k == "actions") {
      read_stage_actions(sn, loc, stg);
    } else if (k == "set") {
      read_stage_set(sn, loc, source, stg);
    } else {
      throw InvalidInput(loc + ": unknown key '" + k + "' in [[stage]] (known: t, actions, set)");
    }
  }
  if (!has_t) throw InvalidInput(source + ":" + std::to_string(stg.line) + ": [[stage]] needs t");
  return stg;
}

using Sections = std::map<std::string, std::map<std::string, Value>>;

// One top-level section (and its nested sections: output.frames).
void read_section(const std::string& sec, const toml::node& node, const std::string& source, Sections& out) {
  if (!known_section(sec)) throw InvalidInput(where(source, node) + ": unknown section [" + sec + "]");
  const toml::table* tbl = node.as_table();
  if (!tbl) throw InvalidInput(where(source, node) + ": [" + sec + "] must be a table");
  read_table(*tbl, sec, source, out[sec]);
  for (const auto& [sub, subnode] : *tbl) {
    const std::string name = sec + "." + std::string(sub.str());
    if (subnode.is_table() && known_section(name)) read_table(*subnode.as_table(), name, source, out[name]);
  }
}

// One --set override "section.key=value" (a bare word is a string).
void apply_override(const std::string& o, Sections& out) {
  const auto eq = o.find('=');
  if (eq == std::string::npos) throw InvalidInput("--set " + o + ": expected section.key=value");
  const std::string q = o.substr(0, eq), val = o.substr(eq + 1);
  const auto dot = q.rfind('.');
  const auto spec = dot == std::string::npos ? std::nullopt : find_key(q.substr(0, dot), q.substr(dot + 1));
  if (!spec) throw InvalidInput("--set " + o + ": unknown key '" + q + "'");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + val);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", val}};  // bare word: a string
  }
  if (spec->kind == Value::Text && !parsed["v"].is_string()) parsed = toml::table{{"v", val}};
  out[spec->section][spec->key] = convert(*spec, *parsed.get("v"), "--set " + o);
}

// Checks that involve several keys (after the defaults are filled in).
void check_cross_keys(const Scene& s, const std::string& source) {
  const std::string kind = s.text("tissue", "kind");
  if (kind == "checkpoint" && s.real("tissue", "scale") != 1)
    throw InvalidInput(source +
                       ": tissue.scale applies to a new tissue, not to kind = \"checkpoint\" (it continues "
                       "in the checkpoint's own units)");
  if (kind == "checkpoint" && s.text("tissue", "order") != "auto")
    throw InvalidInput(source + ": tissue.order applies to a new tissue, not to kind = \"checkpoint\" (it keeps its "
                       "run's numbering)");
  if ((kind == "mesh" || kind == "checkpoint") && s.text("tissue", "path").empty())
    throw InvalidInput(source + ": tissue.path is required for tissue.kind = \"" + kind + "\"");
  for (const auto& st : s.stages())
    for (const auto& [q, v] : st.set) {
      const std::string sec = q.substr(0, q.rfind('.'));
      if (!s.has(sec))
        throw InvalidInput(source + ":" + std::to_string(st.line) + ": stage sets " + q +
                           " but the scene has no [" + sec + "] section");
    }
  check_time_limits(s, source);
}

}  // namespace

Scene Scene::parse(const std::string& text, const std::string& source, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ReadError(source + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  Scene s;
  s.source_ = source;
  for (const auto& [key, node] : root) {
    const std::string sec(key.str());
    if (sec != "stage") {
      read_section(sec, node, source, s.sections_);
      continue;
    }
    const toml::array* arr = node.as_array();
    if (!arr) throw InvalidInput(where(source, node) + ": 'stage' must be an array of tables ([[stage]])");
    for (const auto& el : *arr) s.stages_.push_back(read_stage(el, source));
  }
  for (const auto& o : overrides) apply_override(o, s.sections_);
  // run and output always exist; every present section gets its defaults
  s.sections_["run"];
  s.sections_["output"];
  if (s.sections_.count("tissue") == 0) s.sections_["tissue"];
  for (auto& [name, sec] : s.sections_) fill_section(sec, name);
  check_cross_keys(s, source);
  return s;
}

namespace {
const Value& get(const std::map<std::string, std::map<std::string, Value>>& secs, const std::string& section,
                 const std::string& key) {
  auto s = secs.find(section);
  if (s == secs.end()) throw InvalidInput("scene has no [" + section + "] section (needed for " + key + ")");
  auto k = s->second.find(key);
  if (k == s->second.end()) throw InvalidInput("scene key " + section + "." + key + " is not set");
  return k->second;
}
}  // namespace

double Scene::real(const std::string& section, const std::string& key) const {
  const Value& v = get(sections_, section, key);
  return v.kind == Value::Integer ? static_cast<double>(v.integer) : v.real;
}
long Scene::integer(const std::string& section, const std::string& key) const {
  return get(sections_, section, key).integer;
}
const std::string& Scene::text(const std::string& section, const std::string& key) const {
  return get(sections_, section, key).text;
}
bool Scene::boolean(const std::string& section, const std::string& key) const {
  return get(sections_, section, key).boolean;
}
const Value& Scene::value(const std::string& section, const std::string& key) const {
  return get(sections_, section, key);
}
const std::map<std::string, Value>& Scene::section(const std::string& name) const {
  static const std::map<std::string, Value> none;
  const auto s = sections_.find(name);
  return s == sections_.end() ? none : s->second;
}

void Scene::apply(const Stage& st) {
  for (const auto& [q, v] : st.set) {
    const auto dot = q.rfind('.');
    sections_[q.substr(0, dot)][q.substr(dot + 1)] = v;
  }
  if (!st.set.empty()) check_time_limits(*this, source_ + ":" + std::to_string(st.line) + ": [[stage]] set");
}

std::vector<std::string> Scene::sections() const {
  std::vector<std::string> out;
  for (const char* n : kSectionOrder)
    if (sections_.count(n)) out.emplace_back(n);
  return out;
}

std::string Scene::resolved_toml() const {
  std::ostringstream o;
  o.precision(17);
  o << "# resolved scene: defaults filled in, --set applied (source: " << source_ << ")\n";
  for (const auto& name : sections()) {
    o << "\n[" << name << "]\n";
    for (const auto& [k, v] : sections_.at(name)) {
      o << k << " = ";
      switch (v.kind) {
        case Value::Real: {
          std::ostringstream num;
          num.precision(17);
          num << v.real;
          std::string t = num.str();
          if (t.find_first_of(".eEn") == std::string::npos) t += ".0";
          o << t;
          break;
        }
        case Value::Integer: o << v.integer; break;
        case Value::Text: o << toml::value<std::string>(v.text); break;
        case Value::Boolean: o << (v.boolean ? "true" : "false"); break;
      }
      o << "\n";
    }
  }
  for (const auto& st : stages_) {
    o << "\n[[stage]]\nt = " << st.t << "\n";
    if (!st.actions.empty()) {
      o << "actions = [";
      for (std::size_t i = 0; i < st.actions.size(); ++i) o << (i ? ", " : "") << '"' << st.actions[i] << '"';
      o << "]\n";
    }
    if (!st.set.empty()) {
      o << "[stage.set]\n";
      for (const auto& [q, v] : st.set) {
        o << '"' << q << "\" = ";
        if (v.kind == Value::Real) o << v.real;
        else if (v.kind == Value::Integer) o << v.integer;
        else if (v.kind == Value::Boolean) o << (v.boolean ? "true" : "false");
        else o << toml::value<std::string>(v.text);
        o << "\n";
      }
    }
  }
  return o.str();
}

std::string schema_reference() {
  std::ostringstream o;
  std::string last;
  for (const auto& k : schema()) {
    if (last != k.section) {
      o << "\n[" << k.section << "]\n";
      last = k.section;
    }
    o << "  " << k.key << " = " << (!k.def.empty() ? k.def : "(unset)");
    if (!k.choices.empty()) o << "   (" << k.choices << ")";
    o << "   " << k.doc << "\n";
  }
  return o.str();
}

}  // namespace tv::scene
