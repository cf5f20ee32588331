// [turing]: reaction-diffusion of the cell species (src/turing).
#include "src/turing/turing.h"

#include "src/run/module.h"
#include "src/scene/module_params.h"

namespace tv::run {
namespace {

class TuringModule final : public Module {
 public:
  explicit TuringModule(const scene::Scene& sc) : c_(scene::turing_params(sc)) {}
  std::string name() const override { return "turing"; }
  bool coupled() const override { return false; }  // takes any interval with its own steps
  void initialise(Tissue& T, const InitContext& init) override {
    // a new experiment on a checkpointed tissue keeps its amounts when the species agree
    const bool keep =
        init.from_checkpoint && T.state.species == c_.params_species() && T.state.m.cols() == T.num_cells();
    if (!keep) c_.initialise(T, init.seed);
  }
  void topology_changed(const Tissue&) override { c_.geometry_changed(); }
  void save_state(const Tissue& T, StateMap& out) const override { c_.save_state(T, out); }
  void load_state(const Tissue& T, const StateMap& in, double t) override {
    c_.set_time(t);
    c_.load_state(T, in);
  }
  // turing.geometry = "linear": the volumes and areas at the step's start, before the mechanics
  // moves the vertices (the cache holds them already unless the topology just changed).
  void begin_step(StepContext& c) override {
    have_start_ = false;
    if (c_.params().geometry != chem::GeometryInTime::Linear) return;
    start_ = chem::StartGeometry::of(c.T, c.geometry(kFaceGeometry | kCellGeometry));
    have_start_ = true;
  }
  void advance(StepContext& c, double h) override {
    c_.advance(c.T, c.geometry(kFaceGeometry | kCellGeometry), h, have_start_ ? &start_ : nullptr);
    have_start_ = false;
  }
  void stage(StepContext& c, const scene::Scene& sc, const scene::Stage& st, std::size_t k) override {
    for (const auto& a : st.actions)
      if (a == "randomise")
        c_.randomise(c.T, c.geometry(kCellGeometry), c.streams.get("stage." + std::to_string(k) + ".randomise"));
    if (!st.set.empty()) c_.set_params(scene::turing_params(sc));
  }
  void report(ModuleReport& r) const override {
    r.chemistry_steps = c_.total_steps();
    r.chemistry_rejected = c_.rejected_steps();
    r.chemistry_solver_iterations = c_.solver_iterations();
    r.chemistry_factorizations = c_.factorizations();
    r.chemistry_linear_intervals = c_.linear_calls();
    r.chemistry_end_intervals = c_.end_calls();
    r.error.chemistry = true;
    r.error.chem = c_.error_estimate();
  }

 private:
  chem::Turing c_;
  chem::StartGeometry start_;
  bool have_start_ = false;
};

}  // namespace

std::unique_ptr<Module> make_turing_module(const scene::Scene& sc, const Modules&) {
  return std::make_unique<TuringModule>(sc);
}

}  // namespace tv::run
