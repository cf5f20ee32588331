// The run's state check (issue 11 §5): no state a run writes is invalid.
//
// - Before every output (and once at the start) the whole tissue gets the exact tests of
//   `check` (tv::check_geometry: finite coordinates, no degenerate face, every cell's volume
//   and fan tetrahedra positive, exact predicates).
// - Between outputs, after every coupling step (run.dt), the cells that changed topology
//   since the last step (their vertex list differs, or they are new), the K cells whose
//   vertices moved most since the cell was last checked (the sum over the steps since then of
//   its largest single-vertex displacement per step; K = max(8, ceil(2 % of the cells))) and a
//   round-robin slice of K more get the same per-cell tests. So a cell that hardly moves is
//   still checked at least every ceil(cells / K) steps (50 steps, 2.5 T at run.dt = 0.05), not
//   only at the next output. This is cheap (a copy of X and of the cell->vertex lists per step)
//   and catches a failure near the step it happens instead of at the next output. A full check
//   (an output) or a repair starts the schedule afresh.
// - A failing cell is repaired when the cause is a short edge or triangle that reconnection
//   can take: each edge of the cell shorter than the reconnection threshold Δl_th gets I→H,
//   each triangle of the cell with all edges shorter gets H→I (the operations check their own
//   result exactly). Still failing: [E] a short edge of the cell (< Δl_th) that the mechanics
//   drove through zero length (its faces fold over it) gets its ends put back on a segment of
//   the same length and midpoint (reversed, else along an axis), kept only when every cell at
//   both ends then passes. When the cell still fails, or there
//   is no reconnection module, the run stops: SimulationError naming the cell (index and id),
//   the face, the time and the test.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/topology.h"

namespace tv::run {

struct StateCheckStats {
  long full_checks = 0, step_checks = 0, cells_checked = 0, repairs = 0, unflips = 0;
  double full_cpu_s = 0, step_cpu_s = 0;  // this thread's CPU time in the checks
};

class StateCheck {
 public:
  // repair: the reconnection parameters when the run reconnects (repairs use them), else none.
  explicit StateCheck(std::optional<topo::ReconnectionParams> repair) : repair_(std::move(repair)) {}

  // The whole tissue, without repair (a state the run was given: a builder's, an imported
  // mesh, a checkpoint). Throws SimulationError when invalid. Remembers the state. Reads the
  // tissue's geometry cache (all quantities); the run loop's modules ask for all of them too
  // (run::StepContext::geometry), so the check reuses their pass. It keeps no pointer to T (an
  // earlier require/unrequire on T's cache outlived T in a test: ASan, stack-use-after-scope).
  void initial(const Tissue& T, double t);

  // After a coupling step. full = an output follows: check every cell. Otherwise the cells
  // that changed topology or moved most since the last check. Repairs (counted in ops) or
  // throws SimulationError. Returns true when a repair changed the topology (the caller tells
  // the modules, as after any topology change).
  bool after_step(Tissue& T, double t, bool full, topo::OpStats& ops);

  const StateCheckStats& stats() const { return stats_; }
  // One JSON object with the stats (for summary.json).
  std::string json() const;

  // The cells the next step's check takes (exposed for the tests): changed topology since the
  // snapshot, the k that moved most since their last check, the round-robin slice. Sorted, distinct.
  std::vector<int> cells_to_check(const Tissue& T) const;
  static int moved_most_count(int num_cells);

 private:
  void remember(const Tissue& T);
  std::vector<int> select(const Tissue& T, std::vector<double>* moved_now) const;
  void reset_schedule(int num_cells);
  bool repair_cell(Tissue& T, int cell, topo::OpStats& ops);
  std::optional<topo::ReconnectionParams> repair_;
  StateCheckStats stats_;
  Positions X_;                             // positions at the last check
  std::vector<int> cellv_ptr_, cellv_idx_;  // cell -> vertices at the last check
  Geometry local_;                          // the checked cells' geometry after a topology change
  std::vector<double> drift_;               // per cell: displacement since it was last checked
  int rr_ = 0;                              // the round-robin slice's first cell
};

}  // namespace tv::run
