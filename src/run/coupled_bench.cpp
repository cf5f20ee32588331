#include "src/run/coupled_bench.h"

#include "src/json.h"
#include "src/run/setup.h"

namespace tv::run {

scene::Scene coupled_bench_scene(const std::string& mode, const std::vector<std::string>& sets, int threads) {
  std::vector<std::string> ov{"run.t_end=1e4"};
  ov.insert(ov.end(), sets.begin(), sets.end());
  ov.push_back("growth.mode=" + json::str(mode));
  ov.push_back("run.threads=" + std::to_string(threads));
  return scene::Scene::parse(
      "[run]\n[mechanics]\n[turing]\ninit = \"constant\"\n[growth]\n[division]\n[reconnection]\n",
      "bench coupled", ov);
}

CoupledBench::CoupledBench(const Tissue& start, const scene::Scene& sc) {
  RunOptions opt;
  opt.quiet = true;
  opt.write_files = false;
  opt.tissue = &start;
  opt.time_phases = true;
  const double c0 = process_cpu_seconds();
  sim_ = std::make_unique<Simulation>(sc, opt);
  setup_cpu = process_cpu_seconds() - c0;
  if (!sim_->error().empty()) throw SimulationError("bench coupled: " + sim_->error());
}

CoupledBench::~CoupledBench() = default;

const Tissue& CoupledBench::tissue() const { return sim_->tissue(); }

void CoupledBench::step() {
  if (!sim_->step() && !sim_->error().empty()) throw SimulationError("bench coupled: " + sim_->error());
  const StepTimes& s = sim_->step_times();
  auto of = [&s](const char* name) {
    auto it = s.advance.find(name);
    return it == s.advance.end() ? Phase{} : it->second;
  };
  total = s.step;
  mechanics = of("mechanics");
  chemistry = of("turing");
  growth = of("growth");
  topology = s.topology;
  steps = s.steps;
  topology_changes = s.topology_changes;
  ops = sim_->operations();
}

}  // namespace tv::run
