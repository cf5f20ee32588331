// The scene loop's coupled step as a benchmark driver (`turingvertex bench coupled`,
// tests/bench/bench_coupled.cpp): a tv::Simulation (src/run/simulation.h) of the bench scene
// without files, stepped one coupling step at a time, so the bench times exactly what a run
// does (mechanics with its threshold reconnections, the shared geometry pass, chemistry,
// growth, divisions, the reconnection pass at its interval, the state check, the modules told
// of topology changes). Each phase's process CPU time (every thread) and wall time are summed.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/run/simulation.h"
#include "src/scene/scene.h"

namespace tv::run {

// The scene every coupled bench runs: the schema's defaults, i.e. the paper's steps (run.dt =
// dt_v = 0.005, one explicit Euler mechanics step with the direct friction solve, GM chemistry
// with Euler dt_m = 5e-4, activator growth, division at v_th, reconnection every time unit).
// The chemistry starts at its means (turing.init = "constant"): the paper's Euler step is
// unstable from the random start (--set turing.init=uniform --set turing.integrator=ros2 for
// that one). Then `sets` ("section.key=value"), then growth.mode = `mode` and run.threads;
// run.t_end is far away (the bench decides how many steps it takes).
scene::Scene coupled_bench_scene(const std::string& mode, const std::vector<std::string>& sets, int threads);

using Phase = PhaseTime;

class CoupledBench {
 public:
  // A Simulation of `sc` from a copy of `start` (no files, quiet): concentrations from
  // turing.init and run.seed, v_eq uniform on [v_th/2, v_th] (tissue.v_eq = "auto" with
  // growth: the same draws whatever growth.mode), the friction factorisation and the initial
  // state check; setup_cpu is that set-up's process CPU time.
  CoupledBench(const Tissue& start, const scene::Scene& sc);
  ~CoupledBench();
  void step();  // one coupling step of run.dt; throws when the run failed
  const Tissue& tissue() const;
  long steps = 0, topology_changes = 0;
  topo::OpStats ops;
  double setup_cpu = 0;
  // the whole step, mechanics, the chemistry ("turing"; with the step's geometry pass), growth,
  // and the topology operations with the state check and the modules' updates
  Phase total, mechanics, chemistry, growth, topology;

 private:
  std::unique_ptr<Simulation> sim_;
};

}  // namespace tv::run
