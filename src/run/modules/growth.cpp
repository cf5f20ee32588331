// [growth]: the cells' equilibrium volumes grow (src/growth); cells at v_th ask to divide.
#include "src/growth/growth.h"

#include "src/run/module.h"
#include "src/scene/module_params.h"

namespace tv::run {
namespace {

class GrowthModule final : public Module {
 public:
  explicit GrowthModule(const scene::Scene& sc) : g_(scene::growth_params(sc)) {}
  std::string name() const override { return "growth"; }
  void advance(StepContext& c, double h) override {
    g_.advance(c.T, c.geometry(kCellGeometry), h, c.streams.get("growth.noise"));
  }
  // every stage: its actions may have changed growth.mode even without `set` entries
  void stage(StepContext&, const scene::Scene& sc, const scene::Stage&, std::size_t) override {
    g_.set_params(scene::growth_params(sc));
  }
  std::vector<int> cells_to_divide(const Tissue& T) const override { return g_.cells_to_divide(T); }

 private:
  growth::Growth g_;
};

}  // namespace

std::unique_ptr<Module> make_growth_module(const scene::Scene& sc, const Modules&) {
  return std::make_unique<GrowthModule>(sc);
}

}  // namespace tv::run
