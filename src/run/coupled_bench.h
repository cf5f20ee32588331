// The scene loop's coupled step as a benchmark driver (`turingvertex bench coupled`,
// tests/bench/bench_coupled.cpp): mechanics, geometry, chemistry, growth, divisions, the
// reconnection pass at its interval, the state check between outputs and the modules told of
// topology changes, exactly as src/run/run.cpp takes them, without outputs. Each phase's
// process CPU time (every thread) and wall time are summed.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/scene/scene.h"

namespace tv::mech {
class Mechanics;
}
namespace tv::chem {
class Turing;
}
namespace tv::growth {
class Growth;
}

namespace tv::run {

// Process CPU time in seconds (every thread, so a threaded step shows CPU > wall).
double process_cpu_seconds();

// The scene every coupled bench runs: the schema's defaults, i.e. the paper's steps (run.dt =
// dt_v = 0.005, one explicit Euler mechanics step with the direct friction solve, GM chemistry
// with Euler dt_m = 5e-4, activator growth, division at v_th, reconnection every time unit).
// The chemistry starts at its means (turing.init = "constant"): the paper's Euler step is
// unstable from the random start (--set turing.init=uniform --set turing.integrator=ros2 for
// that one). Then `sets` ("section.key=value"), then growth.mode = `mode` and run.threads.
scene::Scene coupled_bench_scene(const std::string& mode, const std::vector<std::string>& sets, int threads);

struct Phase {
  double cpu = 0, wall = 0;  // seconds, summed over steps
};

class CoupledBench {
 public:
  // Builds the modules of `sc` on a copy of `start`: concentrations from turing.init and
  // run.seed, v_eq uniform on [v_th/2, v_th] (tissue.v_eq = "auto" with growth: the same draws
  // whatever growth.mode), the friction factorisation (setup_cpu), the initial state check.
  CoupledBench(const Tissue& start, const scene::Scene& sc);
  ~CoupledBench();
  void step();  // one coupling step of run.dt
  const Tissue& tissue() const { return T_; }
  long steps = 0, topology_changes = 0;
  topo::OpStats ops;
  double setup_cpu = 0;
  Phase total, mechanics, chemistry, growth, topology;

 private:
  struct Impl;
  Tissue T_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tv::run
