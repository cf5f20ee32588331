// [reconnection]: I->H and H->I on short edges and small triangles, at t = k * interval
// (k = 1, 2, ...: the same instants for a fresh and a restarted run).
#include <cmath>

#include "src/run/module.h"
#include "src/scene/module_params.h"

namespace tv::run {
namespace {

class ReconnectionModule final : public Module {
 public:
  explicit ReconnectionModule(const scene::Scene& sc)
      : p_(scene::reconnection_params(sc).topology()), interval_(scene::reconnection_params(sc).interval) {}
  std::string name() const override { return "reconnection"; }
  void start(double t) override { next_k_ = static_cast<long>(std::floor(t / interval_ + 1e-9)) + 1; }
  bool change_topology(StepContext& c) override {
    if (c.t < next_k_ * interval_ - c.eps) return false;
    topo::OpStats s = topo::reconnect_pass(c.T, p_);
    topo::stamp_events(s, c.t);
    c.ops += s;
    ++next_k_;
    return (s.ih + s.hi) > 0;
  }

 private:
  topo::ReconnectionParams p_;
  double interval_;
  long next_k_ = 1;
};

}  // namespace

std::unique_ptr<Module> make_reconnection_module(const scene::Scene& sc, const Modules&) {
  return std::make_unique<ReconnectionModule>(sc);
}

}  // namespace tv::run
