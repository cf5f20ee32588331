// Scene parsing: defaults, overrides, stages, and every bad-key case named with its line.
#include <gtest/gtest.h>

#include "geometry/types.h"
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
