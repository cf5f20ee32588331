// The run's outputs as observers (issue 12): series.csv, cells_*.csv, adjacency_*.csv,
// tissue_*.vtu + tissue.pvd, checkpoint_*.tvc, frames/*.png. Each lives in its own file in
// src/run/observers/ and is registered by one line in src/run/observers/registry.cpp; the run
// loop calls write() at every output (t = 0, every, 2 every, ..., t_end) and finish() at the end.
// Adding an output = one file + one registration line. File formats: docs/outputs.md.
#pragma once
#include <Eigen/Core>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"
#include "src/scene/scene.h"

namespace tv::run {

inline std::string fmt17(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// "cells_0003.csv"
inline std::string numbered(const std::string& stem, int n, const std::string& ext) {
  char b[16];
  std::snprintf(b, sizeof b, "%04d", n);
  return stem + "_" + b + ext;
}

// The run's side of an output: what an observer may ask of the run beyond the tissue.
class RunAccess {
 public:
  virtual ~RunAccess() = default;
  // Writes the run's exact restart state to `path` (src/checkpoint.h) and remembers the file
  // as the run's last checkpoint when `as_last` is true.
  virtual void write_run_checkpoint(const std::string& path, int next_output, bool as_last) = 0;
};

// One output: the state at time t, with what several observers share computed once.
class Output {
 public:
  Output(int number, double time, const Tissue& tissue, const Geometry& geometry, RunAccess& access)
      : n(number), t(time), T(tissue), g(geometry), run(access) {}
  int n;     // the output's number (file suffix)
  double t;  // model time
  const Tissue& T;
  const Geometry& g;  // at T
  RunAccess& run;
  std::optional<double> energy;  // the mechanics' energy (series.csv), when it runs
  topo::OpStats ops;             // topology operations since the last output
  double wall_s = 0;             // wall time since the run started
  // Concentrations m / v (species x cells) and the mean curvature per cell, on first use.
  const Eigen::MatrixXd& conc() const;
  const std::vector<double>& curvature() const;

 private:
  mutable std::optional<Eigen::MatrixXd> conc_;
  mutable std::optional<std::vector<double>> curv_;
};

// What observers are built from.
struct ObserverSetup {
  const scene::Scene& sc;
  std::string dir;  // the run folder
  const Tissue& T;  // the initial tissue (species known)
};

class Observer {
 public:
  virtual ~Observer() = default;
  // Once, after every observer is built, before the first output (e.g. open a file).
  virtual void begin() {}
  virtual void write(const Output& o) = 0;
  // The run ended; ok = no error and no stop signal. `pending`: the topology operations since the
  // last output (topology_ops.csv writes them: the attempts that led up to a failure).
  virtual void finish(bool /*ok*/, const topo::OpStats& /*pending*/) {}
};

// The observers a scene asks for, in registration order.
std::vector<std::unique_ptr<Observer>> build_observers(const ObserverSetup& s);

// frames/*.png needs the renderer, which is not part of this library: the frames observer lives
// in tvframes (CMake option TV_RENDER), whose src/run/observers/frames.cpp sets this maker when
// it is linked in. Unset (a program built with TV_RENDER=OFF), a scene with [output.frames] is
// refused with a message saying so.
using ObserverMaker = std::unique_ptr<Observer> (*)(const ObserverSetup&);
ObserverMaker& frames_observer_maker();

}  // namespace tv::run
