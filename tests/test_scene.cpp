// Scene parsing: defaults, overrides, stages, and every bad-key case named with its line.
#include <gtest/gtest.h>

#include <algorithm>

#include "geometry/types.h"
#include "src/mechanics/energy_terms.h"
#include "src/scene/module_params.h"
#include "src/scene/scene.h"

using tv::scene::Scene;

namespace {
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    Scene::parse(text, "bad.toml", sets);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, DefaultsFollowModelMd) {
  const Scene s = Scene::parse("[mechanics]\n[turing]\n[growth]\n[division]\n[reconnection]\n", "s.toml");
  EXPECT_DOUBLE_EQ(s.real("mechanics", "kv"), 10);
  EXPECT_DOUBLE_EQ(s.real("mechanics", "kappa_s"), 0.2);
  EXPECT_DOUBLE_EQ(s.real("mechanics", "eta_c"), 0.25);
  EXPECT_DOUBLE_EQ(s.real("mechanics", "dt"), 0.005);
  EXPECT_DOUBLE_EQ(s.real("mechanics", "tolerance"), 1e-5);
  EXPECT_DOUBLE_EQ(s.real("turing", "phi"), 10);
  EXPECT_DOUBLE_EQ(s.real("turing", "dt"), 5e-4);
  EXPECT_DOUBLE_EQ(s.real("turing", "mean_A"), 0.5);
  EXPECT_DOUBLE_EQ(s.real("turing", "mean_I"), 0.1);
  EXPECT_DOUBLE_EQ(s.real("growth", "tau_cycle"), 50);
  EXPECT_DOUBLE_EQ(s.real("growth", "hill"), 10);
  EXPECT_DOUBLE_EQ(s.real("growth", "rho_sw"), 0.5);
  EXPECT_DOUBLE_EQ(s.real("division", "v_th"), 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.real("reconnection", "dl_th"), 0.05);
  EXPECT_DOUBLE_EQ(s.real("reconnection", "interval"), 1.0);
}

TEST(Scene, AbsentSectionsAreOff) {
  const Scene s = Scene::parse("[turing]\nchi = 0.05\n", "s.toml");
  EXPECT_TRUE(s.has("turing"));
  EXPECT_FALSE(s.has("mechanics"));
  EXPECT_FALSE(s.has("growth"));
  EXPECT_FALSE(s.has("reconnection"));
  EXPECT_DOUBLE_EQ(s.real("turing", "chi"), 0.05);
}

TEST(Scene, OverridesAndResolvedTextRoundTrip) {
  Scene s = Scene::parse("[turing]\nchi = 0.05\n[run]\nt_end = 3\n", "s.toml",
                         {"turing.gamma=100", "run.name=abc", "turing.integrator=imex"});
  EXPECT_DOUBLE_EQ(s.real("turing", "gamma"), 100);
  EXPECT_EQ(s.text("run", "name"), "abc");
  const Scene again = Scene::parse(s.resolved_toml(), "resolved.toml");
  EXPECT_DOUBLE_EQ(again.real("turing", "gamma"), 100);
  EXPECT_DOUBLE_EQ(again.real("turing", "chi"), 0.05);
  EXPECT_DOUBLE_EQ(again.real("run", "t_end"), 3);
  EXPECT_EQ(again.text("turing", "integrator"), "imex");
}

TEST(Scene, Stages) {
  const Scene s = Scene::parse(
      "[growth]\nmode = \"constant\"\n[turing]\n"
      "[[stage]]\nt = 230\nactions = [\"arrest_growth\", \"randomise\"]\n"
      "[[stage]]\nt = 10\n[stage.set]\n\"turing.gamma\" = 100\n",
      "s.toml");
  ASSERT_EQ(s.stages().size(), 2u);
  EXPECT_DOUBLE_EQ(s.stages()[0].t, 230);
  EXPECT_EQ(s.stages()[0].actions.size(), 2u);
  EXPECT_DOUBLE_EQ(s.stages()[1].set.at("turing.gamma").real, 100);
  const Scene again = Scene::parse(s.resolved_toml(), "resolved.toml");
  ASSERT_EQ(again.stages().size(), 2u);
  EXPECT_DOUBLE_EQ(again.stages()[1].set.at("turing.gamma").real, 100);
}

TEST(Scene, DefaultSceneParses) {
  const Scene s = Scene::parse(Scene::default_text(), "<default>");
  EXPECT_TRUE(s.has("turing"));
  EXPECT_FALSE(s.has("mechanics"));  // a pattern-only scene: no friction solver is built
  EXPECT_EQ(s.text("tissue", "kind"), "sheet");
}

TEST(Scene, BadKeysNameKeyAndLine) {
  EXPECT_EQ(error_of("[turing]\nchi = 0.1\ngamm = 3\n"), "bad.toml:3: unknown key 'gamm' in [turing]");
  EXPECT_EQ(error_of("[tissue]\n[mechanicz]\n"), "bad.toml:2: unknown section [mechanicz]");
  EXPECT_EQ(error_of("[turing]\nchi = \"big\"\n"), "bad.toml:2: turing.chi must be a number");
  EXPECT_NE(error_of("[turing]\nchi = -1\n").find("bad.toml:2: turing.chi = -1 is out of range"), std::string::npos);
  EXPECT_NE(error_of("[mechanics]\n\nsolver = \"magic\"\n").find("bad.toml:3: mechanics.solver = \"magic\" is not one of"),
            std::string::npos);
  EXPECT_EQ(error_of("[tissue]\ncells = 2.5\n"), "bad.toml:2: tissue.cells must be an integer");
  EXPECT_EQ(error_of("[output]\nvtu = 1\n"), "bad.toml:2: output.vtu must be true or false");
  EXPECT_NE(error_of("[tissue]\nkind = \"mesh\"\n").find("tissue.path is required"), std::string::npos);
  EXPECT_NE(error_of("[[stage]]\nactions = [\"dance\"]\nt = 1\n").find("bad.toml:2: unknown stage action"),
            std::string::npos);
  EXPECT_NE(error_of("[[stage]]\nactions = []\n").find("[[stage]] needs t"), std::string::npos);
  EXPECT_NE(error_of("[turing]\n[[stage]]\nt = 1\n[stage.set]\n\"growth.mode\" = \"arrested\"\n").find("no [growth] section"),
            std::string::npos);
  EXPECT_NE(error_of("", {"turing.nope=1"}).find("unknown key 'turing.nope'"), std::string::npos);
  EXPECT_NE(error_of("[turing]\n", {"turing.chi=-3"}).find("turing.chi = -3 is out of range"), std::string::npos);
  EXPECT_NE(error_of("[turing\nchi=1\n").find("bad.toml:1"), std::string::npos);  // TOML syntax error with its line
  EXPECT_THROW(Scene::parse("[turing\n", "x.toml"), tv::ReadError);
  EXPECT_THROW(Scene::parse("[turing]\nchi = -1\n", "x.toml"), tv::InvalidInput);
}

// The schema's defaults are the modules' Params{} values (one place): an empty section gives
// Params{} back field by field, for every key the scene maps.
TEST(Scene, DefaultsAreTheModulesParams) {
  const Scene s = Scene::parse("[mechanics]\n[turing]\n[growth]\n[division]\n", "s.toml");
  const tv::chem::Params t = tv::scene::turing_params(s), t0{};
  EXPECT_EQ(t.model, t0.model);
  EXPECT_EQ(t.chi, t0.chi);
  EXPECT_EQ(t.gamma, t0.gamma);
  EXPECT_EQ(t.phi, t0.phi);
  EXPECT_EQ(t.rho_u, t0.rho_u);
  EXPECT_EQ(t.dt, t0.dt);
  EXPECT_EQ(t.dt_unit, t0.dt_unit);
  EXPECT_EQ(t.integrator, t0.integrator);
  EXPECT_EQ(t.step_tolerance, t0.step_tolerance);
  EXPECT_EQ(t.reaction_tolerance, t0.reaction_tolerance);
  EXPECT_EQ(t.tolerance, t0.tolerance);  // was 1e-6 in the schema and 1e-10 in params.h
  EXPECT_EQ(t.linear_solver, t0.linear_solver);
  EXPECT_EQ(t.init, t0.init);
  EXPECT_EQ(t.init_csv, t0.init_csv);
  EXPECT_EQ(t.init_mean, t0.init_mean);
  EXPECT_EQ(t.guard_factor, t0.guard_factor);
  EXPECT_EQ(t.guard_collapse, t0.guard_collapse);
  EXPECT_EQ(t.guard_step_change, t0.guard_step_change);
  EXPECT_EQ(t.error_every, t0.error_every);
  const tv::mech::Params m = tv::scene::mechanics_params(s), m0{};
  EXPECT_EQ(m.kv, m0.kv);
  EXPECT_EQ(m.kappa_s, m0.kappa_s);
  EXPECT_EQ(m.eta_c, m0.eta_c);
  EXPECT_EQ(m.dt, m0.dt);
  EXPECT_EQ(m.solver, m0.solver);
  EXPECT_EQ(m.integrator, m0.integrator);
  EXPECT_EQ(m.tolerance, m0.tolerance);
  EXPECT_EQ(m.energy_rise_tol, m0.energy_rise_tol);
  EXPECT_EQ(m.error_every, m0.error_every);
  const tv::growth::Params g = tv::scene::growth_params(s), g0{};
  EXPECT_EQ(g.mode, g0.mode);
  EXPECT_EQ(g.tau_cycle, g0.tau_cycle);
  EXPECT_DOUBLE_EQ(g.tau_sd, g0.tau_sd);  // tau_sd_frac x tau_cycle: one rounding
  EXPECT_EQ(g.hill, g0.hill);
  EXPECT_EQ(g.rho_sw, g0.rho_sw);
  EXPECT_EQ(g.v_ref, g0.v_ref);
  EXPECT_EQ(g.v_th, g0.v_th);
  // and --keys prints those same defaults
  EXPECT_NE(tv::scene::schema_reference().find("tolerance = 1e-10"), std::string::npos);
}

// A registered energy term's own keys are [mechanics] scene keys (src/mechanics/energy_terms.h):
// mechanics.line_tension selects the line-tension term of src/mechanics/line_tension.cpp.
TEST(Scene, EnergyTermKeysSelectTheTerm) {
  auto line_tension_of = [](const std::string& text) {
    const tv::mech::Params p = tv::scene::mechanics_params(Scene::parse(text, "s.toml"));
    const auto model = tv::mech::make_model(p);
    for (const auto& term : model->terms())
      if (term->name() == "line_tension") return tv::mech::term_param(p, "line_tension");
    return -1.0;  // no such term in the model
  };
  EXPECT_EQ(line_tension_of("[mechanics]\n"), -1.0);  // default 0: the term is off
  EXPECT_EQ(line_tension_of("[mechanics]\nline_tension = 0.25\n"), 0.25);
  EXPECT_NE(error_of("[mechanics]\nline_tension = -1\n").find("line_tension"), std::string::npos);
  // a --set override reaches it too
  const Scene s = Scene::parse("[mechanics]\n", "s.toml", {"mechanics.line_tension=0.5"});
  EXPECT_EQ(tv::mech::term_param(tv::scene::mechanics_params(s), "line_tension"), 0.5);
}

namespace {
// One section's table against `run --keys` (schema_reference()) and a scene's empty section:
// every key is listed with the default of Params{}, and reading the section back gives each key
// the default again. `only` = the section's listing holds exactly the table's keys ([turing] also
// lists the registered laws' keys).
template <class P>
void expect_table_is_the_schema(const char* section, const tv::param::Table<P>& t, const P& read,
                                bool only = true) {
  SCOPED_TRACE(section);
  const std::string ref = tv::scene::schema_reference();
  const auto at = ref.find("\n[" + std::string(section) + "]\n");
  ASSERT_NE(at, std::string::npos) << "run --keys lists no [" << section << "]";
  const auto end = ref.find("\n[", at + 1);
  const std::string block = ref.substr(at, end == std::string::npos ? std::string::npos : end - at);
  const P defaults{};
  for (const auto& k : t) {
    const std::string def = k.get(defaults);
    EXPECT_NE(block.find("\n  " + k.name + " = " + (def.empty() ? "(unset)" : def) + "   "),
              std::string::npos)
        << "run --keys does not list " << section << "." << k.name << " = " << def;
    EXPECT_EQ(k.get(read), def) << section << "." << k.name << ": the scene's default reads back differently";
    EXPECT_EQ(k.problem(defaults), "")
        << section << "." << k.name << ": the default is outside its own range";
  }
  const auto lines =
      static_cast<std::size_t>(std::count(block.begin(), block.end(), '\n')) - 2;  // minus "\n[section]\n"
  if (only)
    EXPECT_EQ(lines, t.size()) << "run --keys lists keys of [" << section << "] that its table lacks";
  else
    EXPECT_GE(lines, t.size());
}
}  // namespace

// Every section's keys are its table's: `run --keys` lists each with Params{}'s default, and an
// empty section of a scene gives Params{} back (src/param_table.h: each key declared once).
TEST(Scene, EverySectionIsItsTable) {
  using namespace tv::scene;
  const Scene s = Scene::parse(
      "[mechanics]\n[turing]\n[growth]\n[division]\n[reconnection]\n[output.frames]\n", "s.toml");
  expect_table_is_the_schema("run", run_table(), run_params(s));
  expect_table_is_the_schema("tissue", tissue_table(), tissue_params(s));
  expect_table_is_the_schema("mechanics", tv::mech::param_table(), mechanics_params(s),
                             false);  // [mechanics] also lists the registered energy terms' keys
  expect_table_is_the_schema("turing", tv::chem::param_table(), turing_params(s), false);
  expect_table_is_the_schema("growth", tv::growth::param_table(), growth_params(s));
  expect_table_is_the_schema("division", division_table(), division_params(s));
  expect_table_is_the_schema("reconnection", reconnection_table(), reconnection_params(s));
  expect_table_is_the_schema("output", output_table(), output_params(s));
  expect_table_is_the_schema("output.frames", frames_table(), frames_params(s));
  // the sections with a default that only a scene section sets: read from a scene without them
  const Scene bare = Scene::parse("", "bare.toml");
  EXPECT_EQ(division_params(bare).v_th, tv::topo::DivisionParams{}.v_th);
  EXPECT_EQ(growth_params(bare).v_th, tv::topo::DivisionParams{}.v_th);
  EXPECT_EQ(growth_params(bare).v_ref, tv::growth::Params{}.v_ref);
}

// A table's ranges reach the scene (one declaration): a value the module would refuse is refused
// at parse time with the file line, e.g. mechanics.kv = 0 (once accepted by the schema's [0, inf)).
TEST(Scene, TableRangesAreTheSchemas) {
  EXPECT_EQ(error_of("[mechanics]\nkv = 0\n"),
            "bad.toml:2: mechanics.kv = 0 is out of range: must be finite and > 0");
  EXPECT_EQ(error_of("[growth]\nhill = 0\n"),
            "bad.toml:2: growth.hill = 0 is out of range: must be finite and in (0, 1000]");
  EXPECT_EQ(error_of("[tissue]\nv_eq = \"big\"\n"),
            "bad.toml:2: tissue.v_eq = \"big\" is not one of auto|one|volume|cycle|keep");
}
