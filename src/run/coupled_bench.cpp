#include "src/run/coupled_bench.h"

#include <time.h>

#include <chrono>
#include <optional>

#include "src/growth/growth.h"
#include "src/json.h"
#include "src/mechanics/mechanics.h"
#include "src/random/random.h"
#include "src/run/state_check.h"
#include "src/scene/module_params.h"
#include "src/turing/turing.h"

namespace tv::run {

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

scene::Scene coupled_bench_scene(const std::string& mode, const std::vector<std::string>& sets, int threads) {
  std::vector<std::string> ov = sets;
  ov.push_back("growth.mode=" + json::str(mode));
  ov.push_back("run.threads=" + std::to_string(threads));
  return scene::Scene::parse(
      "[run]\n[mechanics]\n[turing]\ninit = \"constant\"\n[growth]\n[division]\n[reconnection]\n",
      "bench coupled", ov);
}

struct CoupledBench::Impl {
  rnd::Streams streams;
  mech::Mechanics mech;
  chem::Turing chem;
  growth::Growth growth;
  topo::DivisionParams division;
  topo::ReconnectionParams reconnection;
  double interval, dt, t = 0;
  long next_reconnect_k = 1;
  StateCheck check;
  Geometry g;
  Impl(const scene::Scene& sc)
      : streams(static_cast<std::uint64_t>(sc.integer("run", "seed"))),
        mech(scene::mechanics_params(sc)),
        chem(scene::turing_params(sc)),
        growth(scene::growth_params(sc)),
        division(scene::division_params(sc)),
        reconnection(scene::reconnection_params(sc).topology()),
        interval(scene::reconnection_params(sc).interval),
        dt(sc.real("run", "dt")),
        check(reconnection) {}
};

namespace {
template <class F>
void timed(Phase& ph, F&& f) {
  using clock = std::chrono::steady_clock;
  const double c0 = process_cpu_seconds();
  const auto w0 = clock::now();
  f();
  ph.cpu += process_cpu_seconds() - c0;
  ph.wall += std::chrono::duration<double>(clock::now() - w0).count();
}
}  // namespace

CoupledBench::CoupledBench(const Tissue& start, const scene::Scene& sc)
    : T_(start), impl_(std::make_unique<Impl>(sc)) {
  Impl& m = *impl_;
  m.chem.initialise(T_, static_cast<std::uint64_t>(sc.integer("run", "seed")));
  const double v_th = m.division.v_th;
  for (int j = 0; j < T_.num_cells(); ++j)
    T_.state.v_eq[j] = v_th / 2 + rnd::uniform01(m.streams.get("tissue.v_eq")) * v_th / 2;
  const double c0 = process_cpu_seconds();
  m.mech.topology_changed(T_);
  setup_cpu = process_cpu_seconds() - c0;
  m.check.initial(T_, 0);
}

CoupledBench::~CoupledBench() = default;

void CoupledBench::step() {
  Impl& m = *impl_;
  timed(total, [&] {
    timed(mechanics, [&] { m.mech.advance(T_, m.dt); });
    timed(chemistry, [&] {
      compute_geometry(T_.topo, T_.X, m.g);
      m.chem.advance(T_, m.g, m.dt);
    });
    timed(growth, [&] { m.growth.advance(T_, m.g, m.dt, m.streams.get("growth.noise")); });
    m.t += m.dt;
    timed(topology, [&] {
      bool changed = false;
      for (int cell : m.growth.cells_to_divide(T_))
        changed |= topo::divide_cell(T_, cell, m.t, m.division, ops);
      const double eps = 1e-12 * std::max(1.0, m.t);
      if (m.t >= m.next_reconnect_k * m.interval - eps) {
        const topo::OpStats o = topo::reconnect_pass(T_, m.reconnection);
        ops.ih += o.ih;
        ops.hi += o.hi;
        changed |= (o.ih + o.hi) > 0;
        ++m.next_reconnect_k;
      }
      changed |= m.check.after_step(T_, m.t, false, ops);
      if (changed) {
        ++topology_changes;
        m.mech.topology_changed(T_);
        m.chem.geometry_changed();
      }
    });
  });
  ++steps;
  if (!T_.X.allFinite())
    throw SimulationError("bench coupled: non-finite vertex position at step " + std::to_string(steps));
}

}  // namespace tv::run
