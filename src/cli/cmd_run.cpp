// turingvertex run SCENE.toml [--out DIR] [--set section.key=value]...
#include <fstream>
#include <iostream>
#include <sstream>

#include "geometry/types.h"
#include "src/cli.h"
#include "src/run/run.h"
#include "src/scene/scene.h"

namespace {

int run_run(const std::vector<std::string>& args) {
  CLI::App app{"Run a scene; writes the run folder (INTERFACE.md). SCENE may be 'default' for the built-in "
               "default scene (Fig 3a's sheet pattern, ~1 minute).",
               "turingvertex run"};
  std::string path, out;
  std::vector<std::string> sets;
  bool quiet = false, overwrite = false, keys = false;
  app.add_option("SCENE", path, "scene file (TOML), or 'default'");
  app.add_option("--out", out, "run folder (default: output.dir, or runs/<run.name>)");
  app.add_option("--set", sets, "override a key: section.key=value (repeatable)");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  app.add_flag("--overwrite", overwrite, "allow writing into a non-empty --out folder");
  app.add_flag(
      "--keys", keys,
      "list every scene key with its default and exit (with SCENE: the values that scene really gets)");
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  if (keys && !path.empty()) {
    std::string text;
    if (path == "default") {
      text = tv::scene::Scene::default_text();
    } else {
      std::ifstream f(path);
      if (!f) throw tv::ReadError(path + ": cannot open scene file");
      std::stringstream ss;
      ss << f.rdbuf();
      text = ss.str();
    }
    std::cout << tv::scene::Scene::parse(text, path, sets).resolved_toml();
    return 0;
  }
  if (keys) {
    std::cout << tv::scene::schema_reference();
    return 0;
  }
  if (path.empty()) {
    std::cerr << "error: run needs a SCENE file (or 'default'); see turingvertex run --help\n";
    return 2;
  }
  std::string text;
  if (path == "default") {
    text = tv::scene::Scene::default_text();
    path = "<default scene>";
  } else {
    std::ifstream f(path);
    if (!f) throw tv::ReadError(path + ": cannot open scene file");
    std::stringstream ss;
    ss << f.rdbuf();
    text = ss.str();
  }
  tv::scene::Scene sc = tv::scene::Scene::parse(text, path, sets);
  tv::RunOptions opt;
  opt.out_dir = out;
  opt.quiet = quiet;
  opt.overwrite = overwrite;
  opt.scene_text = sc.resolved_toml();
  const tv::RunResult r = tv::run_scene(sc, opt);
  if (!quiet && r.exit_code == 0) std::cout << "run folder: " << r.dir << "\n";
  return r.exit_code;
}

const tv::cli::Registrar reg("run", "run a scene and write its run folder", run_run);

}  // namespace
