// The scene loop: builds only the modules a scene names, steps them, writes the run folder.
#pragma once
#include <string>

#include "src/scene/scene.h"

namespace tv {

struct Tissue;

struct RunOptions {
  std::string out_dir;         // --out (empty: output.dir or runs/<run.name>)
  bool quiet = false;          // no progress on stderr
  bool overwrite = false;      // allow writing into a non-empty explicit --out folder
  std::string scene_text;      // the scene text as given (kept in checkpoints)
  bool write_files = true;     // false: no run folder, nothing written (Simulation, Python out=None)
  bool catch_signals = false;  // SIGINT/SIGTERM stop the run at a step boundary (run_scene sets it)
  // Start from a copy of this tissue instead of the scene's [tissue] (bench coupled: one load
  // for both growth modes). Not kept: it may go once the Simulation is built.
  const Tissue* tissue = nullptr;
  bool time_phases = false;  // Simulation::step_times() sums each phase of the coupling steps
  // The binary's `--version` text, written into summary.json as "version" (the CLI sets it; empty:
  // no such key, e.g. the Python module)
  std::string version;
};

struct RunResult {
  int exit_code = 0;
  std::string dir;
  std::string error;  // empty on success
};

// Runs the scene to run.t_end. Never throws for simulation failures: a blow-up is reported
// in summary.json and on stderr, and nothing after the last good output is written.
RunResult run_scene(scene::Scene& sc, const RunOptions& opt);

}  // namespace tv
