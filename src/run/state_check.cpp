#include "src/run/state_check.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "geometry/geometry.h"
#include "geometry/validity.h"

namespace tv::run {
namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string cell_name(const Tissue& T, int j) {
  std::string s = "cell " + std::to_string(j);
  if (j >= 0 && j < static_cast<int>(T.state.id.size())) s += " (id " + std::to_string(T.state.id[j]) + ")";
  return s;
}

struct Timer {
  double& acc;
  double t0 = thread_cpu_s();
  ~Timer() { acc += thread_cpu_s() - t0; }
};

// The vertex-star invariant (geometry/validity.h), which `check` applies too: combinatorial, no
// repair (the operations keep it; a violation means the topology itself is wrong).
void check_vertex_stars(const Tissue& T, double t, const char* what) {
  const std::vector<std::string> star = vertex_star_problems(T.topo, 1);
  if (!star.empty())
    throw SimulationError("state check at t = " + num(t) + ": " + what +
                          " breaks the vertex-star invariant (docs/topology.md): " + star.front() +
                          " (turingvertex check shows every problem)");
}

}  // namespace

int StateCheck::moved_most_count(int num_cells) {
  return std::min(num_cells, std::max(8, static_cast<int>(std::ceil(0.02 * num_cells))));
}

void StateCheck::remember(const Tissue& T) {
  X_ = T.X;
  cellv_ptr_ = T.topo.cellv_ptr;
  cellv_idx_ = T.topo.cellv_idx;
}

std::vector<int> StateCheck::cells_to_check(const Tissue& T) const { return select(T, nullptr); }

std::vector<int> StateCheck::select(const Tissue& T, std::vector<double>* moved_now) const {
  const Compiled& c = T.topo;
  const int nc = c.num_cells;
  const int old_nc = static_cast<int>(cellv_ptr_.size()) - 1;
  std::vector<int> out;
  std::vector<std::pair<double, int>> moved;  // (displacement since the cell's last check, cell)
  if (moved_now) moved_now->assign(nc, 0.0);
  for (int j = 0; j < nc; ++j) {
    const int b = c.cellv_ptr[j], e = c.cellv_ptr[j + 1];
    bool same =
        j < old_nc && cellv_ptr_[j + 1] - cellv_ptr_[j] == e - b &&
        std::equal(c.cellv_idx.begin() + b, c.cellv_idx.begin() + e, cellv_idx_.begin() + cellv_ptr_[j]);
    if (!same) {  // new cell or new vertex list: a topology change touched it
      out.push_back(j);
      continue;
    }
    double d = 0;
    for (int q = b; q < e; ++q) {
      const int v = c.cellv_idx[q];
      d = std::max(d, (T.X.col(v) - X_.col(v)).squaredNorm());
    }
    d = std::sqrt(d);
    if (moved_now) (*moved_now)[j] = d;
    moved.emplace_back(d + (j < static_cast<int>(drift_.size()) ? drift_[j] : 0.0), j);
  }
  const int k = std::min(static_cast<int>(moved.size()), moved_most_count(nc));
  std::partial_sort(moved.begin(), moved.begin() + k, moved.end(),
                    [](auto& a, auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
  for (int i = 0; i < k; ++i) out.push_back(moved[i].second);
  // the round-robin slice: every cell is checked at least once every ceil(cells / k) steps
  for (int i = 0; i < moved_most_count(nc) && nc > 0; ++i) out.push_back((rr_ + i) % nc);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void StateCheck::reset_schedule(int num_cells) {
  drift_.assign(num_cells, 0.0);
  rr_ = 0;
}

void StateCheck::initial(const Tissue& T, double t) {
  Timer tm{stats_.full_cpu_s};
  const Geometry& g = T.geometry();
  const ValidityReport r = check_geometry(T.topo, T.X, g);
  ++stats_.full_checks;
  stats_.cells_checked += T.topo.num_cells;
  if (!r.valid)
    throw SimulationError("state check at t = " + num(t) + ": the starting tissue is invalid: " +
                          (r.problems.empty() ? std::string("?") : r.problems.front()) +
                          " (turingvertex check shows every problem)");
  check_vertex_stars(T, t, "the starting tissue");
  remember(T);
  reset_schedule(T.topo.num_cells);
}

namespace {

// Repair (1): each short edge of the cell gets I->H (or its sliver H->I), a small triangle of it
// H->I, one at a time (each operation recompiles). True when the topology changed.
bool reconnect_short_elements(Tissue& T, int cell, const topo::ReconnectionParams& rp, topo::OpStats& ops) {
  const double th = rp.dl_th;
  bool changed = false;
  for (int round = 0; round < 16; ++round) {
    const Compiled& c = T.topo;
    int a = -1, b = -1, tri = -1;
    for (int p = c.cell_ptr[cell]; p < c.cell_ptr[cell + 1] && a < 0 && tri < 0; ++p) {
      const int f = c.cell_face[p], fb = c.face_ptr[f], n = c.face_size(f);
      double longest = 0;
      for (int k = 0; k < n; ++k)
        longest =
            std::max(longest, (T.X.col(c.face_vtx[fb + k]) - T.X.col(c.face_vtx[fb + (k + 1) % n])).norm());
      if (n == 3 && longest < th) {
        tri = f;
        break;
      }
      for (int k = 0; k < n; ++k) {
        const int u = c.face_vtx[fb + k], w = c.face_vtx[fb + (k + 1) % n];
        if ((T.X.col(u) - T.X.col(w)).norm() < th) {
          a = u, b = w;
          break;
        }
      }
    }
    bool done = false;
    if (tri >= 0)
      done = topo::triangle_to_edge(T, tri, rp, ops);
    else if (a >= 0)
      done = topo::resolve_short_edge(T, a, b, rp, ops);
    if (!done) break;
    changed = true;
  }
  return changed;
}

// Repair (2), [E] un-flip: a short edge that the mechanics drove through zero length between two
// reconnection passes (its faces fold over it) and that reconnection refuses (e.g.
// caps_share_face): its ends are put back on a segment of the same length and midpoint,
// first reversed (the ends swapped), then along each of the six axes; each end moves by at
// most the edge's length (< Δl_th). Kept only when every cell at both ends then passes.
// Returns the number of edges un-flipped.
int unflip_short_edges(Tissue& T, int cell, double th) {
  int unflips = 0;
  Geometry g;
  compute_geometry(T.topo, T.X, g);
  const Compiled& c = T.topo;
  auto cells_at = [&](int u, int w) {
    std::vector<int> out;
    for (int j = 0; j < c.num_cells; ++j)
      for (int q = c.cellv_ptr[j]; q < c.cellv_ptr[j + 1]; ++q)
        if (c.cellv_idx[q] == u || c.cellv_idx[q] == w) {
          out.push_back(j);
          break;
        }
    return out;
  };
  for (int p = c.cell_ptr[cell]; p < c.cell_ptr[cell + 1] && !cell_problem(c, T.X, g, cell).empty(); ++p) {
    const int f = c.cell_face[p], fb = c.face_ptr[f], n = c.face_size(f);
    for (int k = 0; k < n; ++k) {
      const int u = c.face_vtx[fb + k], w = c.face_vtx[fb + (k + 1) % n];
      if (!((T.X.col(u) - T.X.col(w)).norm() < th)) continue;
      const std::vector<int> around = cells_at(u, w);
      const Vec3 xu = T.X.col(u), xw = T.X.col(w), m = 0.5 * (xu + xw);
      const double len = (xw - xu).norm();
      // candidate directions for u -> w: reversed (the ends swapped), then the six axes
      const Vec3 dirs[7] = {(xu - xw).normalized(), Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(),
                            -Vec3::UnitY(),         Vec3::UnitZ(), -Vec3::UnitZ()};
      bool fixed = false;
      for (const Vec3& d : dirs) {
        if (!d.allFinite()) continue;
        T.X.col(u) = m - 0.5 * len * d;
        T.X.col(w) = m + 0.5 * len * d;
        compute_geometry(c, T.X, g);
        if (check_cells(c, T.X, g, around).valid) {
          fixed = true;
          break;
        }
      }
      if (fixed) {  // next face, while the cell still fails
        ++unflips;
        break;
      }
      T.X.col(u) = xu;
      T.X.col(w) = xw;
      compute_geometry(c, T.X, g);
    }
  }
  return unflips;
}

}  // namespace

bool StateCheck::repair_cell(Tissue& T, int cell, topo::OpStats& ops) {
  if (!repair_) return false;
  bool changed = reconnect_short_elements(T, cell, *repair_, ops);
  if (const int n = unflip_short_edges(T, cell, repair_->dl_th); n > 0) {
    stats_.unflips += n;
    changed = true;
  }
  if (changed) ++stats_.repairs;
  return changed;
}

bool StateCheck::after_step(Tissue& T, double t, bool full, topo::OpStats& ops) {
  Timer tm{full ? stats_.full_cpu_s : stats_.step_cpu_s};
  const Geometry* g = nullptr;
  std::vector<int> cells;
  std::vector<double> moved_now;
  ValidityReport r;
  if (full) {
    g = &T.geometry();
    ++stats_.full_checks;
    stats_.cells_checked += T.topo.num_cells;
    check_vertex_stars(T, t, "the tissue");
    r = check_geometry(T.topo, T.X, *g);
  } else {
    ++stats_.step_checks;
    cells = select(T, &moved_now);
    stats_.cells_checked += static_cast<long>(cells.size());
    for (int j = 0; j < T.X.cols(); ++j)
      if (!T.X.col(j).allFinite())
        throw SimulationError("state check at t = " + num(t) + ": vertex " + std::to_string(j) +
                              " has a non-finite coordinate");
    // The modules' pass when it is current (no topology change since it); after a topology
    // change only the checked cells and their faces are computed (the same values, bit for bit).
    if (T.geometry_cache.current(T.topo, T.topology_version, T.X)) {
      g = &T.geometry();
    } else {
      compute_geometry_of_cells(T.topo, T.X, cells, local_);
      g = &local_;
    }
    r = check_cells(T.topo, T.X, *g, cells);
  }
  bool changed = false;
  if (!r.valid) {
    g = &T.geometry();  // the failing cells are looked for over the whole tissue
    // the failing cells (a full check lists up to 50 problems; the first cell is enough to
    // name, but all are repaired or reported)
    std::vector<int> bad;
    for (int j = 0; j < T.topo.num_cells; ++j)
      if (!cell_problem(T.topo, T.X, *g, j).empty()) bad.push_back(j);
    if (bad.empty() && r.first_cell >= 0) bad.push_back(r.first_cell);  // a degenerate face only
    for (int j : bad) changed |= repair_cell(T, j, ops);
    if (changed) g = &T.geometry();
    const ValidityReport r2 = full || changed ? check_geometry(T.topo, T.X, *g) : r;
    if (!r2.valid) {
      const int j = r2.first_cell;
      std::string what = r2.problems.empty() ? std::string("?") : r2.problems.front();
      throw SimulationError("state check at t = " + num(t) + ": " + cell_name(T, j) +
                            (r2.first_face >= 0 ? ", face " + std::to_string(r2.first_face) : std::string()) +
                            ": " + what + (changed ? " (after a repair by reconnection)" : "") +
                            "; likely cause: the tissue tangled faster than reconnection resolves it "
                            "(use a smaller run.dt or mechanics.dt, or a slower growth)");
    }
  }
  remember(T);
  // The schedule of the checks between outputs: a full check starts it afresh (so a run continued
  // from an output's checkpoint checks the same cells as the unbroken run); otherwise each cell's
  // displacement since its last check grows by this step's, the checked cells' restarts from 0,
  // and the round-robin slice moves on.
  const int nc = T.topo.num_cells;
  if (full || changed) {
    reset_schedule(nc);
  } else {
    drift_.resize(nc, 0.0);
    for (int j = 0; j < nc; ++j) drift_[j] += j < static_cast<int>(moved_now.size()) ? moved_now[j] : 0.0;
    for (int j : cells)
      if (j < nc) drift_[j] = 0.0;
    rr_ = nc > 0 ? (rr_ + moved_most_count(nc)) % nc : 0;
  }
  return changed;
}

std::string StateCheck::json() const {
  return "{\"full_checks\": " + std::to_string(stats_.full_checks) +
         ", \"step_checks\": " + std::to_string(stats_.step_checks) +
         ", \"cells_checked\": " + std::to_string(stats_.cells_checked) +
         ", \"repairs\": " + std::to_string(stats_.repairs) +
         ", \"unflips\": " + std::to_string(stats_.unflips) + ", \"full_cpu_s\": " + num(stats_.full_cpu_s) +
         ", \"step_cpu_s\": " + num(stats_.step_cpu_s) + "}";
}

}  // namespace tv::run
