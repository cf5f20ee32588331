#include "geometry/tissue.h"

namespace tv {

void CellState::init(int n, double v_eq0) {
  id.resize(n);
  for (int j = 0; j < n; ++j) id[j] = j;
  parent.assign(n, -1);
  birth_t.assign(n, 0.0);
  v_eq.assign(n, v_eq0);
  lambda_ref.assign(n, 0.0);
  m.resize(static_cast<Eigen::Index>(species.size()), n);
  m.setZero();
  next_id = n;
}

void CellState::resize(int n) {
  id.resize(n, -1);
  parent.resize(n, -1);
  birth_t.resize(n, 0.0);
  v_eq.resize(n, 1.0);
  lambda_ref.resize(n, 0.0);
  m.conservativeResize(static_cast<Eigen::Index>(species.size()), n);
}

void CellState::move_cell(int from, int to) {
  id[to] = id[from];
  parent[to] = parent[from];
  birth_t[to] = birth_t[from];
  v_eq[to] = v_eq[from];
  lambda_ref[to] = lambda_ref[from];
  if (m.rows()) m.col(to) = m.col(from);
}

Tissue Tissue::from_polys(const PolyTissue& t, const std::string& source) {
  Tissue T;
  T.net = CellNetwork::build(t, source);
  T.X.resize(3, static_cast<Eigen::Index>(t.points.size()));
  for (std::size_t v = 0; v < t.points.size(); ++v) T.X.col(static_cast<Eigen::Index>(v)) = t.points[v];
  T.recompile();
  T.state.init(T.topo.num_cells);
  return T;
}

void Tissue::recompile() {
  // vertex arrays sized by X (it may hold unused ids at the end, e.g. after an H->I)
  net.update_compiled(topo, static_cast<int>(X.cols()));
  ++topology_version;
}

}  // namespace tv
