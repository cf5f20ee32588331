// The run loop (issue 12): modules (src/run/module.h) stepped between events (outputs, stages,
// t_end), outputs written by observers (src/run/observer.h). docs/run.md.
#include "src/run/simulation.h"

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "geometry/geometry.h"
#include "geometry/io.h"
#include "src/checkpoint.h"
#include "src/json.h"
#include "src/mechanics/parallel.h"
#include "src/random/random.h"
#include "src/run/module.h"
#include "src/run/observer.h"
#include "src/run/progress.h"
#include "src/run/report.h"
#include "src/run/setup.h"
#include "src/run/state_check.h"
#include "src/scene/module_params.h"

namespace tv {
namespace fs = std::filesystem;
using run::fmt17;
namespace {

// SIGINT / SIGTERM: the run stops at the next step boundary with status "interrupted" (exit
// code 128 + signal: 130 for SIGINT, 143 for SIGTERM), naming the last checkpoint written.
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) { g_signal = sig; }

struct StopSignals {
  using Handler = void (*)(int);
  Handler old_int, old_term;
  StopSignals() {
    g_signal = 0;
    old_int = std::signal(SIGINT, on_stop_signal);
    old_term = std::signal(SIGTERM, on_stop_signal);
  }
  ~StopSignals() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
};

using steady = std::chrono::steady_clock;

// Adds the CPU and wall time of its scope to a phase (none when the phase is null).
class PhaseTimer {
 public:
  explicit PhaseTimer(PhaseTime* p) : p_(p) {
    if (p_) {
      cpu0_ = run::process_cpu_seconds();
      wall0_ = steady::now();
    }
  }
  ~PhaseTimer() {
    if (!p_) return;
    p_->cpu += run::process_cpu_seconds() - cpu0_;
    p_->wall += std::chrono::duration<double>(steady::now() - wall0_).count();
  }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  PhaseTime* p_;
  double cpu0_ = 0;
  steady::time_point wall0_;
};

}  // namespace

struct Simulation::State final : run::RunAccess {
  State(scene::Scene s, RunOptions o)
      : sc(std::move(s)), opt(std::move(o)), streams(static_cast<std::uint64_t>(sc.integer("run", "seed"))) {}

  scene::Scene sc;
  RunOptions opt;
  steady::time_point wall0 = steady::now();
  std::string dir;  // "" when no files are written
  Tissue T;
  std::vector<std::string> warnings;
  RunClock clk;
  // one stream per purpose, derived from run.seed (geometry/random_stream.h, docs/random.md)
  rnd::Streams streams;
  run::Modules modules;
  std::vector<std::unique_ptr<run::Observer>> observers;
  std::vector<bool> stage_done;
  double t_end = 0, every = 0, dt_couple = 0, eps = 0;
  long stop_cells = 0;  // run.stop_cells: the run ends once the tissue has this many cells (0 = off)
  bool coupled = false, restarted = false;
  topo::OpStats interval_ops, total_ops;
  std::optional<Progress> progress;
  std::optional<run::StateCheck> state_check;  // no invalid state is written (state_check.h)
  // run.threads: TBB's worker limit while this run exists (results do not depend on it)
  std::unique_ptr<mech::ThreadLimit> thread_limit;
  std::string last_checkpoint;  // file name of the last checkpoint written by this run
  int last_output = -1;         // the last output written (every guard passed up to it)
  double last_output_t = 0;
  long steps = 0;
  int out_n = 0;
  std::string error;
  int exit_code = 0;
  bool ended = false, finished = false;
  std::optional<StopSignals> signals;
  RunResult result;
  StepTimes times;  // filled when opt.time_phases
  PhaseTime* phase(PhaseTime& p) { return opt.time_phases ? &p : nullptr; }

  void setup();
  void restart_from(const Checkpoint& cp);
  void start_fresh(bool from_checkpoint);
  void begin();
  void coupling_step(double t_next);
  void run_stages();
  double next_event() const;
  bool size_reached() const { return stop_cells > 0 && T.num_cells() >= stop_cells; }
  // Also at the step where the run reaches run.stop_cells: its last state is an output.
  bool output_due() const { return clk.t >= out_n * every - eps || clk.t >= t_end - eps || size_reached(); }
  bool at_end() const { return !(clk.t < t_end - eps) || size_reached(); }
  void write_outputs(int n);
  void fail(const std::exception& e);
  void end_loop();
  run::ModuleReport report() const;
  RunClock checkpoint_clock(int next_output) const;
  void write_run_checkpoint(const std::string& path, int next_output, bool as_last) override;
  std::string summary_json(const std::string& status, double cpu_s, const RunErrorEstimate& err) const;
};

void Simulation::State::setup() {
  thread_limit = std::make_unique<mech::ThreadLimit>(static_cast<int>(sc.integer("run", "threads")));
  if (opt.scene_text.empty()) opt.scene_text = sc.resolved_toml();
  if (opt.write_files) {
    dir = run::prepare_dir(sc, opt);
    write_file_atomic(dir + "/scene.toml", sc.resolved_toml());
  }
  std::optional<Checkpoint> cp;
  if (opt.tissue) {
    T = *opt.tissue;
    opt.tissue = nullptr;  // the caller's tissue need not outlive the set-up
  } else {
    T = run::make_tissue(sc, cp);
  }
  warnings = run::tissue_warnings(sc, T);
  // tissue.restart = "new": a new experiment on a checkpointed tissue (clock from 0, stages and
  // RNG afresh, concentrations kept); "continue": the checkpoint's run goes on bit-identically.
  const bool fresh_from_checkpoint = cp && scene::tissue_params(sc).restart == scene::Restart::New;
  if (fresh_from_checkpoint) cp.reset();
  restarted = cp.has_value();
  t_end = sc.real("run", "t_end");
  every = sc.real("output", "every");
  stop_cells = sc.integer("run", "stop_cells");
  eps = 1e-12 * std::max(1.0, t_end);
  // A restarted run re-applies the stages already passed (their settings, not their actions),
  // so the scene is in the state it had when the checkpoint was written.
  stage_done.assign(sc.stages().size(), false);
  if (cp) {
    for (std::size_t k = 0; k < sc.stages().size(); ++k)
      if (sc.stages()[k].t <= cp->clock.t + 1e-12 * std::max(1.0, cp->clock.t)) {
        run::apply_stage_settings(sc, sc.stages()[k]);
        stage_done[k] = true;
      }
  }
  modules = run::build_modules(sc);  // only those the scene names
  if (cp)
    restart_from(*cp);
  else
    start_fresh(fresh_from_checkpoint);
  for (const auto& m : modules) coupled |= m->coupled();
  for (const auto& m : modules) m->start(clk.t);
  if (opt.write_files) {
    observers = run::build_observers({sc, dir, T});
    for (const auto& o : observers) o->begin();
  }
  dt_couple = sc.real("run", "dt");
  ProgressOptions popt;
  popt.quiet = opt.quiet;
  popt.every_s = sc.real("run", "progress_every");
  progress.emplace(popt, clk.t, t_end);
  std::optional<topo::ReconnectionParams> repair;
  if (sc.has("reconnection")) repair = scene::reconnection_params(sc).topology();
  state_check.emplace(repair);
  out_n = clk.next_output;
}

void Simulation::State::restart_from(const Checkpoint& cp) {
  clk = cp.clock;
  if (clk.format < 2)
    throw InvalidInput(
        sc.text("tissue", "path") +
        ": a format-1 checkpoint (one random stream shared by every consumer) cannot be continued "
        "under independent streams; use tissue.restart = \"new\" (a new experiment on its tissue), "
        "or rerun from the start");
  // The outputs are numbered NNNN = t / output.every: a continued run with another output.every
  // would find every output from the checkpoint's next one up to its own t due at once (once, a
  // restart at t = 190 with every 0.5 instead of 10 wrote 9 GB), or renumber the run's outputs.
  if (clk.next_output > 0) {
    const double old_every = clk.next_output_t / clk.next_output;
    if (std::abs(old_every - every) > 1e-9 * std::max(old_every, every)) {
      std::ostringstream m;
      m.precision(12);
      m << sc.text("tissue", "path") << ": written by a run with output.every = " << old_every
        << " (its next output " << clk.next_output << " due at t = " << clk.next_output_t
        << "); this scene has output.every = " << every
        << ", which would renumber the run's outputs. Continue it with output.every = " << old_every
        << ", or start a new experiment on its tissue with tissue.restart = \"new\"";
      throw InvalidInput(m.str());
    }
  }
  try {
    streams.load_state(clk.extra);
    for (const auto& m : modules) m->topology_changed(T);
    for (const auto& m : modules) m->load_state(T, clk.extra, clk.t);
  } catch (const InvalidInput& e) {
    throw InvalidInput(sc.text("tissue", "path") + ": " + e.what());
  }
}

void Simulation::State::start_fresh(bool from_checkpoint) {
  for (const auto& m : modules)
    m->initialise(T, {static_cast<std::uint64_t>(sc.integer("run", "seed")), from_checkpoint});
  using scene::InitialVeq;
  InitialVeq v_eq = scene::tissue_params(sc).v_eq;
  if (v_eq == InitialVeq::Auto)
    v_eq = sc.has("growth") ? InitialVeq::Cycle : (from_checkpoint ? InitialVeq::Keep : InitialVeq::One);
  const Geometry& g0 = T.geometry(kCellGeometry);
  const double v_th = scene::division_params(sc).v_th;  // the tables' defaults without the sections
  const double v_ref = scene::read_section(sc, "growth", growth::param_table()).v_ref;
  for (int j = 0; j < T.num_cells(); ++j) {
    if (v_eq == InitialVeq::One)
      T.state.v_eq[j] = v_ref;
    else if (v_eq == InitialVeq::Volume)
      T.state.v_eq[j] = g0.cell_volume[j];
    else if (v_eq == InitialVeq::Keep)
      continue;
    else
      T.state.v_eq[j] = v_th / 2 + rnd::uniform01(streams.get("tissue.v_eq")) * v_th / 2;
  }
  for (const auto& m : modules) m->topology_changed(T);
}

// The initial state check, the initial outputs (a fresh run) and the first progress line.
void Simulation::State::begin() {
  if (opt.catch_signals) signals.emplace();
  try {
    state_check->initial(T, clk.t);
    if (!restarted) {
      clk.next_output = 0;
      write_outputs(out_n++);
    }
    progress->update({clk.t, T.num_cells(), steps, std::nullopt});  // a log shows the run has started
  } catch (const std::exception& e) {
    fail(e);
  }
}

// The next event: an output, a stage, the end.
double Simulation::State::next_event() const {
  double t = std::min(t_end, out_n * every);
  for (std::size_t k = 0; k < sc.stages().size(); ++k)
    if (!stage_done[k]) t = std::min(t, std::max(sc.stages()[k].t, clk.t));
  return t;
}

// The modules over [clk.t, t_next], then the topology operations and the state check.
void Simulation::State::coupling_step(double t_next) {
  const PhaseTimer whole(phase(times.step));
  const double h = t_next - clk.t;
  run::StepContext c(T, streams, interval_ops);
  c.t = clk.t;
  c.eps = eps;
  bool topology_changed = false;
  for (const auto& m : modules) m->begin_step(c);
  for (const auto& m : modules) {
    {
      const PhaseTimer pt(opt.time_phases ? &times.advance[m->name()] : nullptr);
      m->advance(c, h);
    }
    if (c.topology_changed) {  // changed inside the step: the modules after it must know now
      const PhaseTimer pt(phase(times.topology));
      c.topology_changed = false;
      topology_changed = true;
      for (const auto& o : modules)
        if (o != m) o->topology_changed(T);
    }
  }
  clk.t = t_next;
  ++steps;
  ++clk.step;
  c.t = clk.t;
  {
    const PhaseTimer pt(phase(times.topology));
    for (const auto& m : modules) topology_changed |= m->change_topology(c);
    topology_changed |= state_check->after_step(T, clk.t, output_due(), interval_ops);
    topo::stamp_events(interval_ops, clk.t);  // the state check's repairs (reconnection.log)
    if (topology_changed)
      for (const auto& m : modules) m->topology_changed(T);
  }
  ++times.steps;
  times.topology_changes += topology_changed;
  if (!T.X.allFinite())
    throw SimulationError("non-finite vertex position at t = " + fmt17(clk.t) + " (step " +
                          std::to_string(clk.step) + ")");
}

// The stages due now: their settings into the scene, then each module takes them.
void Simulation::State::run_stages() {
  for (std::size_t k = 0; k < sc.stages().size(); ++k) {
    if (stage_done[k] || sc.stages()[k].t > clk.t + eps) continue;
    const scene::Stage& stg = sc.stages()[k];
    run::apply_stage_settings(sc, stg);
    run::StepContext c(T, streams, interval_ops);
    c.t = clk.t;
    c.eps = eps;
    for (const auto& m : modules) m->stage(c, sc, stg, k);
    stage_done[k] = true;
  }
}

void Simulation::State::write_outputs(int n) {
  const topo::OpStats ops = interval_ops;
  total_ops += interval_ops;
  total_ops.events.clear();  // the events go to topology_ops.csv per output, the totals keep counts
  interval_ops = topo::OpStats{};
  if (!observers.empty()) {
    run::Output o(n, clk.t, T, T.geometry(), *this);
    for (const auto& m : modules)
      if (auto e = m->energy(T)) o.energy = e;
    o.ops = ops;
    o.wall_s = std::chrono::duration<double>(steady::now() - wall0).count();
    for (const auto& obs : observers) obs->write(o);
  }
  last_output = n;
  last_output_t = clk.t;
}

// Any exception inside the loop (a blow-up, growth refusing a value mid-run, an output that
// cannot be written) ends the run "failed" with its message, and summary.json is still written.
// Exit codes as main() gives them: 3 a write failure, 2 unreadable input, else 1.
void Simulation::State::fail(const std::exception& e) {
  error = e.what();
  exit_code = dynamic_cast<const WriteError*>(&e) ? 3 : dynamic_cast<const ReadError*>(&e) ? 2 : 1;
  ended = true;
  progress->finish();
  std::cerr << "error: " << error << "\n  (the last trustworthy output: "
            << (last_output < 0 ? std::string("none")
                                : "number " + std::to_string(last_output) + " at t = " + fmt17(last_output_t))
            << ", in " << (dir.empty() ? std::string("no run folder") : dir) << ")\n";
}

void Simulation::State::end_loop() {
  ended = true;
  progress->finish();
}

run::ModuleReport Simulation::State::report() const {
  run::ModuleReport r;
  for (const auto& m : modules) m->report(r);
  return r;
}

RunClock Simulation::State::checkpoint_clock(int next_output) const {
  RunClock c = clk;
  c.next_output = next_output;
  c.next_output_t = next_output * every;
  streams.save_state(c.extra);
  for (const auto& m : modules) m->save_state(T, c.extra);
  return c;
}

void Simulation::State::write_run_checkpoint(const std::string& path, int next_output, bool as_last) {
  clk = checkpoint_clock(next_output);
  write_checkpoint(path, T, clk, opt.scene_text);
  if (as_last) last_checkpoint = fs::path(path).filename().string();
}

std::string Simulation::State::summary_json(const std::string& status, double cpu_s,
                                            const RunErrorEstimate& err) const {
  const double wall = std::chrono::duration<double>(steady::now() - wall0).count();
  const run::ModuleReport r = report();
  std::ostringstream s;
  s << "{\n  \"status\": " << json::str(status) << ",\n  \"error\": " << json::str(error)
    << ",\n  \"last_checkpoint\": " << json::str(last_checkpoint) << ",\n  \"t\": " << json::num(clk.t)
    << ",\n  \"t_end\": " << json::num(t_end)
    << (opt.version.empty() ? std::string() : ",\n  \"version\": " + json::str(opt.version)) << ",\n  \"stop\": "
    << (size_reached() ? "{\"cells\": " + std::to_string(T.num_cells()) + ", \"t\": " + json::num(clk.t) + "}"
                       : std::string("null"))
    << ",\n  \"steps\": " << steps << ",\n  \"chemistry_steps\": " << r.chemistry_steps
    << ",\n  \"chemistry_rejected\": " << r.chemistry_rejected
    << ",\n  \"chemistry_solver_iterations\": " << r.chemistry_solver_iterations
    << ",\n  \"chemistry_factorizations\": " << r.chemistry_factorizations
    << ",\n  \"chemistry_linear_intervals\": " << r.chemistry_linear_intervals
    << ",\n  \"chemistry_end_intervals\": " << r.chemistry_end_intervals
    << ",\n  \"geometry_passes\": " << T.geometry_cache.passes()
    << ",\n  \"geometry_adopted\": " << T.geometry_cache.adopted()
    << ",\n  \"cpu_s\": " << json::num(cpu_s) << ",\n  " << error_estimate_json(err)
    << ",\n  \"last_good_output\": "
    << (last_output < 0
            ? std::string("null")
            : "{\"index\": " + std::to_string(last_output) + ", \"t\": " + json::num(last_output_t) + "}")
    << ",\n  \"peak_rss_mb\": " << json::num(run::peak_rss_mb()) << ",\n  \"outputs\": " << out_n
    << ",\n  \"cells\": " << T.num_cells() << ",\n  \"vertices\": " << T.X.cols()
    << ",\n  \"modules\": " << json::list(sc.sections()) << ",\n  \"wall_s\": " << json::num(wall)
    << ",\n  \"ih\": " << total_ops.ih << ",\n  \"hi\": " << total_ops.hi
    << ",\n  \"sliver\": " << total_ops.sliver << ",\n  \"divisions\": " << total_ops.divisions
    << ",\n  \"state_check\": " << state_check->json() << ",\n  \"rejected_by_reason\": {";
  bool first = true;
  for (const auto& [k, v] : total_ops.rejected) {
    s << (first ? "" : ", ") << json::str(k) << ": " << v;
    first = false;
  }
  s << "},\n  \"warnings\": " << json::list(warnings) << "\n}\n";
  return s.str();
}

// ---- the public class ----

Simulation::Simulation(scene::Scene sc, RunOptions opt)
    : s_(std::make_unique<State>(std::move(sc), std::move(opt))) {
  try {
    s_->setup();
    s_->begin();
  } catch (const std::exception& e) {
    // An error before the first step (an unreadable tissue, a refused setting) still leaves a
    // summary.json in a run folder this run prepared, so a sweep or a script sees why it failed;
    // a folder the run did not prepare (refused --out) is left untouched. The error propagates.
    if (!s_->dir.empty()) {
      std::ostringstream j;
      j << "{\n  \"status\": \"failed\",\n  \"error\": " << json::str(e.what())
        << ",\n  \"failed_in\": \"setup\",\n  \"last_checkpoint\": \"\",\n  \"t\": null,\n  \"outputs\": 0,\n"
        << "  \"last_good_output\": null\n}\n";
      try {
        write_file_atomic(s_->dir + "/summary.json", j.str());
      } catch (const std::exception&) {  // the original error matters more than this one
      }
    }
    throw;
  }
}

Simulation::~Simulation() = default;

bool Simulation::step() {
  State& s = *s_;
  if (s.ended) return false;
  try {
    if (s.at_end() || g_signal) {  // the end, or SIGINT / SIGTERM: stop at this boundary
      s.end_loop();
      return false;
    }
    double t_next = s.next_event();
    if (s.coupled && s.clk.t + s.dt_couple < t_next) {
      t_next = s.clk.t + s.dt_couple;
      // snap onto the coming event instead of leaving a sliver step (keeps output times exact)
      const double event = s.next_event();
      if (event - t_next < 1e-6 * s.dt_couple) t_next = event;
    }
    if (t_next - s.clk.t > s.eps) s.coupling_step(t_next);
    s.run_stages();
    if (s.output_due()) s.write_outputs(s.out_n++);
    const run::ModuleReport r = s.report();  // the chemistry's running error estimate, on the progress line
    std::optional<double> err_now;
    if (r.error.chemistry) err_now = r.error.chem.absolute;
    s.progress->update({s.clk.t, s.T.num_cells(), s.steps, err_now});
  } catch (const std::exception& e) {
    s.fail(e);
    return false;
  }
  if (s.at_end()) {
    s.end_loop();
    return false;
  }
  return true;
}

bool Simulation::advance_to(double t) {
  while (s_->clk.t < t - s_->eps)
    if (!step()) return false;
  return !s_->ended;
}

double Simulation::time() const { return s_->clk.t; }
double Simulation::t_end() const { return s_->t_end; }
const Tissue& Simulation::tissue() const { return s_->T; }
const scene::Scene& Simulation::scene() const { return s_->sc; }
const std::string& Simulation::dir() const { return s_->dir; }
const std::string& Simulation::error() const { return s_->error; }

std::string Simulation::status() const {
  const State& s = *s_;
  if (!s.error.empty()) return "failed";
  if (g_signal && s.opt.catch_signals) return "interrupted";
  if (!s.ended) return "running";
  return s.at_end() ? "ok" : "stopped";
}

namespace {
int species_row(const Tissue& T, const std::string& species) {
  const auto& names = T.state.species;
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == species) return static_cast<int>(k);
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  throw InvalidInput("concentration: unknown species '" + species +
                     "' (the tissue has: " + (known.empty() ? std::string("none") : known) + ")");
}
}  // namespace

std::vector<double> Simulation::concentration(const std::string& species) const {
  const Tissue& T = s_->T;
  const int k = species_row(T, species);
  const Geometry& g = T.geometry(kCellGeometry);
  std::vector<double> c(T.num_cells());
  for (int j = 0; j < T.num_cells(); ++j) c[j] = T.state.m(k, j) / g.cell_volume[j];
  return c;
}

void Simulation::set_concentration(const std::string& species, const std::vector<double>& c) {
  Tissue& T = s_->T;
  const int k = species_row(T, species);
  if (static_cast<int>(c.size()) != T.num_cells())
    throw InvalidInput("set_concentration('" + species + "'): " + std::to_string(c.size()) + " values for " +
                       std::to_string(T.num_cells()) + " cells");
  for (std::size_t j = 0; j < c.size(); ++j)
    if (!std::isfinite(c[j]) || c[j] < 0)
      throw InvalidInput("set_concentration('" + species + "'): value " + fmt17(c[j]) + " for cell " +
                         std::to_string(j) + " (must be finite and >= 0)");
  const Geometry& g = T.geometry(kCellGeometry);
  for (int j = 0; j < T.num_cells(); ++j) T.state.m(k, j) = c[j] * g.cell_volume[j];
}

topo::OpStats Simulation::operations() const {
  topo::OpStats o = s_->total_ops;
  o += s_->interval_ops;
  return o;
}

const StepTimes& Simulation::step_times() const { return s_->times; }

void Simulation::checkpoint(const std::string& path) const {
  write_checkpoint(path, s_->T, s_->checkpoint_clock(s_->out_n), s_->opt.scene_text);
}

RunResult Simulation::finish() {
  State& s = *s_;
  if (s.finished) return s.result;
  s.finished = true;
  if (!s.ended) s.end_loop();
  const int stop_signal = s.opt.catch_signals ? static_cast<int>(g_signal) : 0;
  if (stop_signal && s.error.empty()) {
    s.exit_code = 128 + stop_signal;
    s.progress->finish();
    std::cerr << "interrupted (signal " << stop_signal << ") at t = " << fmt17(s.clk.t)
              << "; last checkpoint: "
              << (s.last_checkpoint.empty() ? "none" : s.dir + "/" + s.last_checkpoint) << "\n";
  }
  topo::stamp_events(s.interval_ops, s.clk.t);  // a state check that threw stamped none
  for (const auto& o : s.observers) o->finish(s.error.empty() && !stop_signal, s.interval_ops);
  const double cpu_s = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  const RunErrorEstimate err = s.report().error;
  if (!s.opt.quiet)  // the last progress line: CPU time beside the run's own error estimate
    std::fprintf(stderr, "%s\n", final_progress_line(err, s.clk.t, s.t_end, cpu_s, !s.error.empty()).c_str());
  const std::string status = !s.error.empty() ? "failed"
                             : stop_signal    ? "interrupted"
                             : !s.at_end()    ? "stopped"  // finish() before t_end (Simulation only)
                                              : "ok";
  if (!s.dir.empty()) write_file_atomic(s.dir + "/summary.json", s.summary_json(status, cpu_s, err));
  s.signals.reset();
  s.result.exit_code = s.exit_code;
  s.result.dir = s.dir;
  s.result.error = s.error;
  return s.result;
}

}  // namespace tv
