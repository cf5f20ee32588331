// A run as an object that can be stepped (issue 12): what `turingvertex run` does, in pieces, for
// the Python bindings and for tests. run_scene (src/run/run.h) is: construct, step() until
// false, finish(). Stepping in pieces (advance_to(t1), advance_to(t2), ...) takes exactly the
// steps one run takes, so its outputs are bit-identical to the CLI run of the same scene.
#pragma once
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/run/run.h"
#include "src/scene/scene.h"

namespace tv {

// Process CPU (every thread) and wall seconds, summed over the coupling steps.
struct PhaseTime {
  double cpu = 0, wall = 0;
};
// What RunOptions::time_phases records: the whole coupling step, each module's advance (by its
// name: "mechanics", "turing", "growth", ...; the geometry pass falls to the first module that
// reads it) and "topology": the topology operations after the step, the state check, and the
// modules told of the changes (also those made inside a module's advance).
struct StepTimes {
  PhaseTime step, topology;
  std::map<std::string, PhaseTime> advance;
  long steps = 0, topology_changes = 0;  // coupling steps, and those that changed the topology
};

class Simulation {
 public:
  // Builds the tissue and the modules the scene names, prepares the run folder (none when
  // opt.write_files is false: nothing is written unless checkpoint() is called), writes
  // scene.toml and the initial outputs. Throws for bad input (InvalidInput, ReadError,
  // WriteError); a failure in the initial state check or outputs ends the run "failed" instead
  // (step() then returns false and finish() reports it), as in the CLI.
  Simulation(scene::Scene sc, RunOptions opt);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // One coupling step (run.dt; a chemistry-only scene steps from event to event), then the
  // stages and the output due. False when t_end is reached or the run stopped (an error, or
  // SIGINT/SIGTERM when opt.catch_signals); the error is kept for finish(), never thrown.
  bool step();
  // Steps until time() >= t (or the run ends): whole steps, so it may pass t by less than one
  // step. Returns false when the run has ended.
  bool advance_to(double t);
  double time() const;
  double t_end() const;
  const Tissue& tissue() const;
  const scene::Scene& scene() const;
  // The run folder ("" when no files are written).
  const std::string& dir() const;
  // "running", "ok" (t_end reached), "failed" (error() says why) or "interrupted".
  std::string status() const;
  const std::string& error() const;

  // Per cell, in cell order: m / v of the species. Throws InvalidInput for an unknown species
  // (naming the known ones) or, in set_concentration, a vector whose length is not the cells'.
  std::vector<double> concentration(const std::string& species) const;
  void set_concentration(const std::string& species, const std::vector<double>& c);

  // Every topology operation so far (divisions, I->H, H->I, refusals by reason).
  topo::OpStats operations() const;
  // The phase times of the coupling steps (all zero unless RunOptions::time_phases).
  const StepTimes& step_times() const;

  // Writes the run's exact restart state now (tissue, clock, module state, random streams), as the
  // run's own checkpoints (src/checkpoint.h). A run continued from it takes the same steps.
  void checkpoint(const std::string& path) const;
  // The final outputs: the end of the progress, the movie, summary.json. Once; a second call
  // returns the same result.
  RunResult finish();

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace tv
