// The run's outputs, in the order they are written at each output: one line per observer
// (src/run/observer.h). A maker returns nullptr when the scene does not ask for its output.
#include "src/analysis/analysis.h"
#include "src/run/observer.h"

namespace tv::run {

#define TV_OBSERVERS(X) X(series) X(cells) X(adjacency) X(topology_ops) X(vtu) X(checkpoint) X(frames)

#define TV_DECLARE(name) std::unique_ptr<Observer> make_##name##_observer(const ObserverSetup&);
TV_OBSERVERS(TV_DECLARE)
#undef TV_DECLARE

std::vector<std::unique_ptr<Observer>> build_observers(const ObserverSetup& s) {
  std::vector<std::unique_ptr<Observer>> out;
#define TV_BUILD(name) \
  if (auto o = make_##name##_observer(s)) out.push_back(std::move(o));
  TV_OBSERVERS(TV_BUILD)
#undef TV_BUILD
  return out;
}

ObserverMaker& frames_observer_maker() {
  static ObserverMaker maker = nullptr;
  return maker;
}

std::unique_ptr<Observer> make_frames_observer(const ObserverSetup& s) {
  if (!s.sc.has("output.frames")) return nullptr;
  if (!frames_observer_maker())
    throw InvalidInput(s.sc.source() +
                       ": [output.frames] asks for frames, but this program was built without the renderer "
                       "(CMake option TV_RENDER=OFF); remove [output.frames] or rebuild with -DTV_RENDER=ON");
  return frames_observer_maker()(s);
}

const Eigen::MatrixXd& Output::conc() const {
  if (!conc_) {
    const int nc = T.num_cells(), ns = static_cast<int>(T.state.species.size());
    conc_.emplace(ns, nc);
    for (int k = 0; k < ns; ++k)
      for (int j = 0; j < nc; ++j) (*conc_)(k, j) = T.state.m(k, j) / g.cell_volume[j];
  }
  return *conc_;
}

const std::vector<double>& Output::curvature() const {
  if (!curv_) curv_ = analysis::mean_curvature(T.topo, T.X, g);
  return *curv_;
}

}  // namespace tv::run
