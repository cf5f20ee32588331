// Topology changes of the cell network (docs/model.md §5-§6): Okuda's reversible reconnection
// (I->H: a short edge becomes a triangle; H->I: a small triangle becomes an edge) and cell
// division by a plane. Every operation computes new polygon loops for the few cells it
// touches, checks them (combinatorial vetoes, then exact-predicate geometry), and only then
// hands them to CellNetwork::replace_cells; a refused operation leaves the tissue untouched
// and is counted with its reason. Plain header: no CGAL.
//
// Virtual cells: the outside (and a vesicle's lumen) are not cells of the map, they are the
// free faces. Each connected component of the free-face surface is one virtual cell (for a
// connected tissue each boundary component bounds its own region of space).
#pragma once
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "geometry/tissue.h"

namespace tv::topo {

// Debug builds run the full map checker after every topology change (the foundation issue's
// rule); Release builds rely on the local exact-predicate checks, which always run.
#ifdef NDEBUG
inline constexpr bool kCheckMapByDefault = false;
#else
inline constexpr bool kCheckMapByDefault = true;
#endif

struct ReconnectionParams {
  double dl_th = 0.05;  // Δl_th: I->H when an edge is shorter, H->I when a triangle's longest edge is
  // [E] The new edge of H->I and the longest edge of the new triangle of I->H are
  // new_length_factor * dl_th: a little above the trigger so that an operation is not undone
  // by the next pass before the mechanics moved anything (hysteresis). 1.0 is docs/model.md's value.
  double new_length_factor = 1.05;
  // An I->H refused by the exact checks (a fan tetrahedron inverted, a face folded) is tried again
  // with the new triangle scaled by 1/2, 1/4, ... this many times (docs/topology.md, "I->H in a
  // crowded site"); 0: no retry.
  int ih_shrink_tries = 3;
  // Run the full map checker (CellNetwork::check, O(map)) after every operation and undo the
  // operation when it fails. On in debug builds; the local checks always run.
  bool check_map = kCheckMapByDefault;
  // Record every I->H / H->I attempt as an OpEvent in the OpStats (scene key reconnection.log,
  // topology_ops.csv: docs/outputs.md).
  bool log_ops = false;
};

// One reconnection attempt (ReconnectionParams::log_ops): what was tried where, and how it ended.
struct OpEvent {
  double t = std::numeric_limits<double>::quiet_NaN();  // model time, stamped by the caller
  const char* op = "";  // "ih" (I->H of an edge), "sliver" (its sliver H->I), "hi" (H->I of a triangle)
  std::string outcome;  // "ok", "deferred" or the refusal reason
  int v[3] = {-1, -1, -1};  // vertex indices at that moment (an edge: v[0], v[1])
  double length = 0;        // the edge's length, or the triangle's longest edge
  Vec3 at = Vec3::Zero();   // the edge's midpoint, or the triangle's centroid
};

struct OpStats {
  long ih = 0, hi = 0, divisions = 0;
  long sliver = 0;  // of hi: sliver H->I of a short edge I->H refused (docs/topology.md)
  std::map<std::string, long> rejected;  // by reason
  long deferred = 0;  // candidates skipped because a neighbour changed earlier in the same pass
  std::vector<OpEvent> events;  // with ReconnectionParams::log_ops, in the order tried
  long rejected_total() const;
  void reject(const std::string& reason) { ++rejected[reason]; }
  OpStats& operator+=(const OpStats& o);
};

// One pass: every edge shorter than dl_th (I->H), then every triangle whose longest edge is
// shorter than dl_th (H->I). A candidate touching a cell already changed in this pass is
// deferred to the next pass. Recompiles t when anything changed. Returns counts.
OpStats reconnect_pass(Tissue& t, const ReconnectionParams& p);

// Sets the time of the events that have none yet (NaN) to t.
void stamp_events(OpStats& s, double t);

// Reconnection between the fixed passes (docs/topology.md, "Reconnection at threshold
// crossings"): the edges of `c` that, from X0 to X1, fell below a level of the ladder
// level, level/2, level/4, ... that they were not below at X0 (crossed it, or, already short
// and refused, halved again). Depends on the two states only, so a restarted run finds the
// same edges at the same steps.
std::vector<std::pair<int, int>> edges_crossing(const Compiled& c, const Positions& X0, const Positions& X1,
                                                double level);
// A pass restricted to `edges` (vertex pairs; each shorter than dl_th gets what a pass gives
// it) and to the triangles holding one of them (H->I when every edge is shorter than dl_th).
OpStats reconnect_edges(Tissue& t, const ReconnectionParams& p, const std::vector<std::pair<int, int>>& edges);

struct DivisionParams {
  double v_th = 4.0 / 3.0;  // daughters get v_eq = v_th / 2
  // [E] A cut leaving a daughter with less than this fraction of the mother's volume is
  // refused (a plane grazing a vertex or a face would otherwise make a sliver cell).
  double min_volume_fraction = 0.05;
  bool check_map = kCheckMapByDefault;  // as in ReconnectionParams
};

// Divides `cell` (index) at time `now` through its volume centroid, normal to its longest
// axis (division_normal). Returns false (and counts the reason) if refused.
bool divide_cell(Tissue& t, int cell, double now, const DivisionParams& p, OpStats& stats);

// ---- Lower-level pieces (each recompiles t on success and compacts vertex ids) ----

// I->H on the edge between vertices edge_a and edge_b.
bool edge_to_triangle(Tissue& t, int edge_a, int edge_b, const ReconnectionParams& p, OpStats& stats);
// H->I on the triangular face `face` (compiled face index).
bool triangle_to_edge(Tissue& t, int face, const ReconnectionParams& p, OpStats& stats);
// A short edge as a pass treats it: I->H; when that is refused as caps_share_face or
// side_face_triangle, the sliver H->I of a triangular face holding the edge (the new edge at
// the short edge's midpoint). Counts like a pass; true when the topology changed.
bool resolve_short_edge(Tissue& t, int edge_a, int edge_b, const ReconnectionParams& p, OpStats& stats);

// Divides `cell` by the plane through `point` with normal `normal`.
// Degenerate planes, the stated rule ([E], a symbolic perturbation): a vertex exactly on the
// plane (exact predicate) counts as on the + side (in front of `normal`), i.e. the plane is
// moved by an infinitesimal toward -. The new vertex on a cut edge is placed at the
// intersection, kept at least 1e-3 of the edge's length from both ends so that it never
// coincides with an old vertex. So every septum vertex is new, on an old edge, and the
// network stays generic. A plane containing a face thus leaves that face whole on the +
// side; one missing the cell (all on one side) is refused.
// The + daughter keeps index `cell`, the - daughter gets the last index.
bool divide_cell_by_plane(Tissue& t, int cell, const Vec3& point, const Vec3& normal, double now,
                          const DivisionParams& p, OpStats& stats);

// The division plane of docs/model.md §5: volume centroid of the cell, and the principal axis of
// the covariance of its vertices; for a monolayer cell (it has Apical and Basal faces) the
// apico-basal axis is projected out first.
Vec3 cell_volume_centroid(const Tissue& t, int cell);
Vec3 division_normal(const Tissue& t, int cell);

// Removes vertex ids no face uses (H->I leaves one behind) by moving the highest ids into
// the holes. Requires t.topo to be current; recompiles when anything moved.
// Returns the number of ids removed.
int compact_vertices(Tissue& t);

}  // namespace tv::topo
