// The polyhedral cell network, held in a 3-dimensional CGAL combinatorial map.
// Each 3-cell is a biological cell, each 2-cell a polygonal face (planarity not required),
// faces shared by two cells are 3-sewn, tissue-surface faces are 3-free.
// Topology lives here; positions live in a flat Positions array indexed by the vertex id
// that every dart carries. CGAL stays inside network.cpp: this header is plain.
#pragma once
#include <memory>
#include <string>
#include <utility>

#include "geometry/compiled.h"

namespace tv {

struct MapReport {
  bool cgal_valid = true;
  std::vector<std::string> problems;  // empty when the map is a valid cell network
  bool ok() const { return cgal_valid && problems.empty(); }
};

class CellNetwork {
 public:
  CellNetwork();
  ~CellNetwork();
  CellNetwork(CellNetwork&&) noexcept;
  CellNetwork& operator=(CellNetwork&&) noexcept;
  CellNetwork(const CellNetwork&);  // deep copy (used to undo a failed operation)
  CellNetwork& operator=(const CellNetwork&);

  // Makes one 3-cell per cell from its outward face loops, 2-sews faces inside each cell
  // along matching edges and 3-sews faces shared by two cells. Throws InvalidInput naming
  // `source` and the offending cell and edge/face (open cell, non-manifold edge, a face
  // claimed by three cells, duplicate face inside a cell).
  static CellNetwork build(const PolyTissue& t, const std::string& source = "tissue");

  // The flat form. Cell c of the result is the 3-cell whose darts carry cell index c; faces are
  // numbered as a walk over the darts of cells 0, 1, ... meets them (compile_from_map). Built
  // from per-cell loop lists that build and replace_cells keep current (a topology change walks
  // only the cells it makes), so a compile costs a pass over flat arrays, no map walk, no sort.
  Compiled compile() const;
  // The same into `out`, reusing its buffers; num_vertices at least min_vertices.
  void compile_into(Compiled& out, int min_vertices = 0) const;
  // Brings `out` up to date after topology changes: when `out` is what the last update_compiled
  // on this network produced (the same object, untouched since), only the cells that
  // replace_cells changed since then, and the cells sharing a face with them, are rebuilt; the
  // others' entries are copied block-wise and renumbered. The result equals compile_into's
  // array for array (same face numbering; test Network.UpdateCompiledEqualsCompile). Anything
  // else (a first call, another object, cells moved into holes) runs compile_into.
  void update_compiled(Compiled& out, int min_vertices = 0);
  // The update_compiled calls that patched (did not compile everything): for tests.
  long patched_compiles() const;
  // The reference: walks every dart of the map (check() compares it with compile()).
  Compiled compile_from_map() const;

  // The cells' face loops back as polygon lists (positions copied from X).
  PolyTissue polygons(const Positions& X) const;

  // The one routine behind every topology change: removes the 3-cells `remove`, then makes
  // the cells `add` (outward loops over vertex ids, with optional kinds) and sews them to each
  // other and to the free faces of the remaining cells. New cells take the removed indices in
  // order, then new indices at the end; when fewer cells are added than removed, the highest
  // cells are moved into the holes. Returns the moves (old index -> new index) so per-cell
  // state can follow. Throws InvalidInput when the new boundaries do not close.
  std::vector<std::pair<int, int>> replace_cells(
      const std::vector<int>& remove, const std::vector<std::vector<std::vector<int>>>& add,
      const std::vector<std::vector<FaceKind>>& add_kinds = {});

  // CGAL's is_valid plus the cell-network invariants: every cell closed and connected with
  // Euler characteristic 2, each face in at most two cells, darts of one vertex share its id.
  MapReport check() const;

  int num_cells() const;
  std::size_t num_darts() const;
  // Number of distinct 0-, 1-, 2-cells of the whole map (vertex, edge, face orbits).
  std::array<std::size_t, 4> cell_counts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tv
