// [mechanics]: the vertex model's overdamped motion (src/mechanics). A stage that changes
// settings updates the parameters in place: caches, factorisations and the adaptive step live on.
#include "src/mechanics/mechanics.h"

#include "src/run/module.h"
#include "src/scene/module_params.h"

namespace tv::run {
namespace {

class MechanicsModule final : public Module {
 public:
  explicit MechanicsModule(const scene::Scene& sc) : m_(scene::mechanics_params(sc)) {}
  std::string name() const override { return "mechanics"; }
  void topology_changed(const Tissue& T) override { m_.topology_changed(T); }
  void save_state(const Tissue& T, StateMap& out) const override { m_.save_state(T, out); }
  void load_state(const Tissue& T, const StateMap& in, double) override { m_.load_state(T, in); }
  void advance(StepContext& c, double h) override {
    m_.advance(c.T, h);
    const topo::OpStats s = m_.take_reconnection_ops();  // reconnections at threshold crossings
    c.ops += s;
    if (s.ih + s.hi > 0) c.topology_changed = true;
  }
  void stage(StepContext& c, const scene::Scene& sc, const scene::Stage& st, std::size_t) override {
    if (!st.set.empty()) m_.set_params(scene::mechanics_params(sc), c.T);
  }
  std::optional<double> energy(const Tissue& T) const override { return m_.energy(T); }
  void report(ModuleReport& r) const override {
    r.error.mechanics = true;
    r.error.mech = m_.error_estimate();
  }

 private:
  mech::Mechanics m_;
};

}  // namespace

std::unique_ptr<Module> make_mechanics_module(const scene::Scene& sc, const Modules&) {
  return std::make_unique<MechanicsModule>(sc);
}

}  // namespace tv::run
