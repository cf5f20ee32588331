// turingvertex run SCENE.toml [--out DIR] [--set section.key=value]...
#include <fstream>
#include <iostream>
#include <sstream>

#include "geometry/types.h"
#include "src/cli.h"
#include "src/run/run.h"
#include "src/scene/scene.h"

namespace {

// What the tags at the end of a key's meaning in `run --keys` say (docs/model.md, "Where each
// value comes from"); tests/test_docs.cpp checks that every tag the schema uses is explained here.
const char* const kTagLegend =
    "Tags after a meaning say where the default comes from (docs/model.md):\n"
    "  [P]  stated in the paper's text (Okuda et al. 2018, Sci. Rep. 8:2386)\n"
    "  [T]  from the paper's Tables 1-2, known through a second-hand transcription of them\n"
    "       (a default to keep as a parameter, not a checked fact)\n"
    "  [D]  derived in docs/model.md from [P]/[T] values\n"
    "  [E]  an engineering choice of this project, not in the paper\n"
    "  (no tag)  a setting of this program: numerical method, run control or files\n"
    "Two tags ([T,P]) mean both sources give the value.\n";

int run_run(const std::vector<std::string>& args) {
  CLI::App app{
      "Run a scene; writes the run folder (files: docs/outputs.md; scene keys: docs/model.md, or --keys). "
      "SCENE may be 'default' for the built-in default scene (Fig 3a's sheet pattern: 200 cells, "
      "chemistry only, t = 100; a few seconds).",
      "turingvertex run"};
  std::string path, out;
  std::vector<std::string> sets;
  bool quiet = false, overwrite = false, keys = false;
  app.add_option("SCENE", path, "scene file (TOML), or 'default'");
  app.add_option("--out", out, "run folder (default: output.dir, or runs/<run.name>)");
  app.add_option("--set", sets, "override a key: section.key=value (repeatable)");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  std::string progress_every;
  app.add_option("--progress-every", progress_every,
                 "seconds between plain progress lines when stderr is not a terminal (log file, nohup, SLURM); "
                 "same as --set run.progress_every=S (default 30)");
  std::string threads;
  app.add_option("--threads", threads,
                 "threads (TBB) for geometry, gradient, chemistry and the friction solve, 0 = all cores; same as "
                 "--set run.threads=N (results do not depend on it)");
  app.add_flag("--overwrite", overwrite, "allow writing into a non-empty --out folder");
  app.add_flag("--keys", keys,
               "list every scene key with its default, choices and meaning, and explain the tags (with SCENE: the "
               "values that scene really gets)");
  if (const int rc = tv::cli::parse(app, args); rc >= 0) return rc;
  // the scene's text: the built-in default scene, or the file at `path`
  auto scene_text = [&] {
    if (path == "default") return tv::scene::Scene::default_text();
    std::ifstream f(path);
    if (!f) throw tv::ReadError(path + ": cannot open scene file");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  if (keys && !path.empty()) {
    std::cout << tv::scene::Scene::parse(scene_text(), path, sets).resolved_toml();
    return 0;
  }
  if (keys) {
    std::cout << kTagLegend << tv::scene::schema_reference();
    return 0;
  }
  if (path.empty()) {
    std::cerr << "error: run needs a SCENE file (or 'default'); see turingvertex run --help\n";
    return 2;
  }
  const std::string text = scene_text();
  if (path == "default") path = "<default scene>";
  if (!progress_every.empty()) sets.push_back("run.progress_every=" + progress_every);
  if (!threads.empty()) sets.push_back("run.threads=" + threads);
  tv::scene::Scene sc = tv::scene::Scene::parse(text, path, sets);
  tv::RunOptions opt;
  opt.out_dir = out;
  opt.quiet = quiet;
  opt.version = std::string(tv::version_string()) + " (commit " + tv::git_commit() + ")";  // as --version
  opt.overwrite = overwrite;
  opt.scene_text = sc.resolved_toml();
  const tv::RunResult r = tv::run_scene(sc, opt);
  if (!quiet && r.exit_code == 0) std::cout << "run folder: " << r.dir << "\n";
  return r.exit_code;
}

const tv::cli::Registrar reg("run", "run a scene and write its run folder", run_run);

}  // namespace
