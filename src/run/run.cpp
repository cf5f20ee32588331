#include "src/run/run.h"

#include "src/run/simulation.h"

namespace tv {

RunResult run_scene(scene::Scene& sc, const RunOptions& opt) {
  RunOptions o = opt;
  o.catch_signals = true;
  Simulation sim(sc, o);
  while (sim.step()) {
  }
  RunResult r = sim.finish();
  sc = sim.scene();  // the scene as the stages left it (as before: run_scene applied them to sc)
  return r;
}

}  // namespace tv
