// A tissue: the cell network (topology, CGAL map), positions (one home), its compiled flat
// form, and per-cell state (stable ids, lineage, equilibrium volume, molecule numbers).
#pragma once
#include <string>

#include "geometry/geometry_cache.h"
#include "geometry/network.h"

namespace tv {

// Per-cell state, indexed by the compiled cell index; follows cells through topology changes.
struct CellState {
  std::vector<std::int64_t> id;      // stable id, never reused
  std::vector<std::int64_t> parent;  // -1 for initial cells
  std::vector<double> birth_t;       // 0 for initial cells
  std::vector<double> v_eq;          // equilibrium volume
  std::vector<double> lambda_ref;    // reference growth rate (growth module)
  std::vector<std::string> species;  // names of the species rows of m
  Eigen::MatrixXd m;                 // #species x #cells, molecule numbers
  std::int64_t next_id = 0;

  int size() const { return static_cast<int>(id.size()); }
  // Initial state for n cells: ids 0..n-1, no parents, v_eq = v_eq0, no species.
  void init(int n, double v_eq0 = 1.0);
  // Moves cell `from` into slot `to` (used when a topology change fills holes).
  void move_cell(int from, int to);
  void resize(int n);
};

struct Tissue {
  CellNetwork net;
  Positions X;
  Compiled topo;
  CellState state;
  std::uint64_t topology_version = 0;  // bumped by every recompile
  // The geometry of the current state, shared by every module (geometry/geometry_cache.h).
  mutable GeometryCache geometry_cache;

  // Builds the map from polygon lists and compiles; initial cell state with v_eq = 1.
  static Tissue from_polys(const PolyTissue& t, const std::string& source = "tissue");
  // Brings the flat form up to date with the map after a topology change (patched: only the
  // changed cells are rebuilt, CellNetwork::update_compiled).
  void recompile();
  int num_cells() const { return topo.num_cells; }
  int num_vertices() const { return static_cast<int>(X.cols()); }
  PolyTissue polygons() const { return net.polygons(X); }
  // The geometry at the current positions and topology with at least `what` and the quantities
  // required from geometry_cache: one pass per state, however many modules read it. The
  // reference's values change with the next change of X or of the topology.
  const Geometry& geometry(unsigned what = kAllGeometry) const {
    return geometry_cache.get(topo, topology_version, X, what);
  }
};

}  // namespace tv
