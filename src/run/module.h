// The scene modules behind one interface (issue 12): each is built from its scene section (a
// scene without the section builds nothing for it), advances over a coupling step, is told of
// topology changes, saves and loads its restart state (src/module_state.h), takes a stage's new
// settings in place, and contributes to the series and the summary. The run loop
// (src/run/simulation.cpp) only talks to this interface. Adding a module = one file in
// src/run/modules/ + one line in src/run/modules/registry.cpp.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/module_state.h"
#include "src/random/random.h"
#include "src/run/report.h"
#include "src/scene/scene.h"

namespace tv::run {

// What a module sees during a coupling step. geometry() is the tissue's cache (geometry/
// geometry_cache.h): computed once per state, on first use after the positions or the topology
// changed, and shared by the modules, the state check and the outputs.
class StepContext {
 public:
  StepContext(Tissue& tissue, rnd::Streams& rng, topo::OpStats& op_stats)
      : T(tissue), streams(rng), ops(op_stats) {}
  Tissue& T;
  rnd::Streams& streams;
  topo::OpStats& ops;  // topology operations since the last output
  double t = 0;        // model time: the step's start in advance(), its end in change_topology()
  double eps = 0;      // the run's time tolerance (1e-12 max(1, t_end))
  // Set by a module whose advance() changed the network (mechanics reconnecting an edge that
  // crossed the threshold inside its steps): the loop tells the other modules before they advance.
  bool topology_changed = false;
  // What the caller reads (geometry.h's bits): the cache runs a pass only when it lacks them for
  // this state; the mechanics hands it its faces and cells (Mechanics::advance).
  const Geometry& geometry(unsigned what = kAllGeometry) { return T.geometry(what); }
};

// How a fresh run starts (no checkpoint continued).
struct InitContext {
  std::uint64_t seed = 0;
  bool from_checkpoint = false;  // tissue.restart = "new": the tissue (and its state) came from one
};

// What modules contribute to the series and summary.json.
struct ModuleReport {
  long chemistry_steps = 0, chemistry_rejected = 0, chemistry_solver_iterations = 0,
       chemistry_factorizations = 0;
  long chemistry_linear_intervals = 0, chemistry_end_intervals = 0;  // turing.geometry = "linear"
  RunErrorEstimate error;  // summary.json "error_estimate", the progress line
};

class Module {
 public:
  virtual ~Module() = default;
  virtual std::string name() const = 0;  // its scene section
  // True when the module needs the coupling step run.dt (all but a chemistry-only scene).
  virtual bool coupled() const { return true; }
  // A fresh run: the module's part of the cell state (e.g. the chemistry's initial amounts).
  virtual void initialise(Tissue&, const InitContext&) {}
  // The topology (or everything derived from it) changed; also called once before the run.
  virtual void topology_changed(const Tissue&) {}
  // Restart state (src/module_state.h); load_state() after topology_changed(), t = the clock.
  virtual void save_state(const Tissue&, StateMap&) const {}
  virtual void load_state(const Tissue&, const StateMap&, double /*t*/) {}
  // The run starts (fresh or restarted) at model time t.
  virtual void start(double /*t*/) {}
  // Before any module advances over [c.t, c.t + h]: what a module needs of the step's start state
  // (the chemistry's start geometry for turing.geometry = "linear").
  virtual void begin_step(StepContext&) {}
  // Over [c.t, c.t + h], in module order (mechanics first: the others see its positions).
  virtual void advance(StepContext&, double /*h*/) {}
  // After the step (c.t its end): topology operations; returns true when the topology changed.
  virtual bool change_topology(StepContext&) { return false; }
  // A stage: the scene holds its settings already; k is the stage's index.
  virtual void stage(StepContext&, const scene::Scene&, const scene::Stage&, std::size_t /*k*/) {}
  virtual void report(ModuleReport&) const {}
  // The series' "energy" column (mechanics); empty when the module has no energy.
  virtual std::optional<double> energy(const Tissue&) const { return std::nullopt; }
  // Cells (compiled indices, ascending) this module wants divided now (growth: v_eq >= v_th).
  virtual std::vector<int> cells_to_divide(const Tissue&) const { return {}; }
};

using Modules = std::vector<std::unique_ptr<Module>>;

// The modules a scene names, in step order (mechanics, turing, growth, division, reconnection).
Modules build_modules(const scene::Scene& sc);

// The registry's entries (src/run/modules/registry.cpp): a section and its builder; `built` holds
// the modules built before it (division asks them which cells to divide).
using ModuleMaker = std::unique_ptr<Module> (*)(const scene::Scene& sc, const Modules& built);
struct ModuleEntry {
  const char* section;
  ModuleMaker make;
};
const std::vector<ModuleEntry>& module_registry();

}  // namespace tv::run
