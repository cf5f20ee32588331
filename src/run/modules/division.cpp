// [division]: divides the cells the modules before it ask for (growth), at the end of a step.
#include "src/run/module.h"
#include "src/scene/module_params.h"

namespace tv::run {
namespace {

class DivisionModule final : public Module {
 public:
  DivisionModule(const scene::Scene& sc, const Modules& built) : p_(scene::division_params(sc)) {
    for (const auto& m : built) sources_.push_back(m.get());
  }
  std::string name() const override { return "division"; }
  bool change_topology(StepContext& c) override {
    bool changed = false;
    for (const Module* m : sources_)
      for (int cell : m->cells_to_divide(c.T)) changed |= topo::divide_cell(c.T, cell, c.t, p_, c.ops);
    return changed;
  }

 private:
  topo::DivisionParams p_;
  std::vector<const Module*> sources_;
};

}  // namespace

std::unique_ptr<Module> make_division_module(const scene::Scene& sc, const Modules& built) {
  return std::make_unique<DivisionModule>(sc, built);
}

}  // namespace tv::run
