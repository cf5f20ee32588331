// Cell division by a plane (docs/model.md §5) as a loop rewrite: classify the cell's vertices
// with exact predicates, put a new vertex on every cut edge (the faces of the neighbours
// around that edge gain it too), split the cut faces, close each daughter with the septum.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

#include "geometry/edge_key.h"
#include "geometry/geometry.h"
#include "geometry/topology_detail.h"
#include "geometry/validity.h"

namespace tv::topo {
namespace {
using namespace detail;

// Inserts the new vertex of every cut edge between its two ends.
Loop insert_cut_vertices(const Loop& l, const std::unordered_map<std::uint64_t, int>& cut) {
  Loop m;
  const int n = static_cast<int>(l.size());
  for (int i = 0; i < n; ++i) {
    m.push_back(l[i]);
    auto it = cut.find(undirected_edge_key(l[i], l[(i + 1) % n]));
    if (it != cut.end()) m.push_back(it->second);
  }
  return m;
}

// Cells around edge u-w, found by walking from `cell` through the faces holding the edge.
void cells_around_edge(const Compiled& c, int cell, int u, int w, std::set<int>& out) {
  std::vector<int> todo{cell};
  std::set<int> seen{cell};
  while (!todo.empty()) {
    const int j = todo.back();
    todo.pop_back();
    for (int q = c.cell_ptr[j]; q < c.cell_ptr[j + 1]; ++q) {
      const int f = c.cell_face[q];
      if (!face_has_edge(c, f, u, w)) continue;
      const int o = c.face_cell0[f] == j ? c.face_cell1[f] : c.face_cell0[f];
      if (o >= 0 && seen.insert(o).second) todo.push_back(o);
    }
  }
  seen.erase(cell);
  out.insert(seen.begin(), seen.end());
}

}  // namespace

Vec3 cell_volume_centroid(const Tissue& t, int cell) {
  double v;
  Vec3 ctr;
  loops_volume(cell_faces(t.topo, cell).loops, t.X, v, ctr);
  return ctr;
}

Vec3 division_normal(const Tissue& t, int cell) {
  const Compiled& c = t.topo;
  const int b = c.cellv_ptr[cell], e = c.cellv_ptr[cell + 1];
  Vec3 mean = Vec3::Zero();
  for (int q = b; q < e; ++q) mean += t.X.col(c.cellv_idx[q]);
  mean /= (e - b);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (int q = b; q < e; ++q) {
    const Vec3 d = t.X.col(c.cellv_idx[q]) - mean;
    C += d * d.transpose();
  }
  // apico-basal axis from the labelled faces (monolayer); aggregates have none
  const auto [ap, ba] = apical_basal_faces(c, cell);
  if (ap >= 0 && ba >= 0) {
    Vec3 ab = face_centre(c, t.X, ap) - face_centre(c, t.X, ba);
    if (ab.norm() > 0) {
      ab.normalize();
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - ab * ab.transpose();
      C = P * C * P;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  return es.eigenvectors().col(2);  // largest eigenvalue: the longest axis
}

namespace {

// The cut of the mother: a new vertex (id nv0 + k, position new_pos[k]) on every edge whose
// ends lie on opposite sides.
struct Cut {
  std::unordered_map<int, int> side;              // vertex -> +1 / -1
  std::unordered_map<std::uint64_t, int> vertex;  // undirected edge -> its new vertex
  std::vector<Vec3> new_pos;
  std::vector<std::pair<int, int>> edges;
};

// Sides by the exact predicate, on-plane counting as + (symbolic perturbation). False when the
// plane misses the cell (all vertices on one side).
bool classify_sides(const CellFaces& mother, const Positions& X, const Vec3& point, const Vec3& normal,
                    Cut& cut) {
  int plus = 0, minus = 0;
  for (const Loop& l : mother.loops)
    for (int v : l)
      if (!cut.side.count(v)) {
        const int s = exact_side_of_plane(point, normal, X.col(v)) >= 0 ? 1 : -1;
        cut.side[v] = s;
        (s > 0 ? plus : minus)++;
      }
  return plus != 0 && minus != 0;
}

// The new vertex of each cut edge: at the intersection, clamped to >= 1e-3 of the edge from both ends.
void place_cut_vertices(const CellFaces& mother, const Positions& X, const Vec3& point, const Vec3& normal,
                        int nv0, Cut& cut) {
  const double tmin = 1e-3;
  for (const Loop& l : mother.loops)
    for (std::size_t i = 0; i < l.size(); ++i) {
      const int u = l[i], w = l[(i + 1) % l.size()];
      if (cut.side[u] == cut.side[w] || cut.vertex.count(undirected_edge_key(u, w))) continue;
      const Vec3 xu = X.col(u), xw = X.col(w);
      const double du = normal.dot(xu - point), dw = normal.dot(xw - point);
      double s = (du != dw) ? du / (du - dw) : 0.5;
      if (!std::isfinite(s)) s = 0.5;
      s = std::clamp(s, tmin, 1.0 - tmin);
      cut.vertex[undirected_edge_key(u, w)] = nv0 + static_cast<int>(cut.new_pos.size());
      cut.new_pos.push_back(xu + s * (xw - xu));
      cut.edges.emplace_back(u, w);
    }
}

// The daughters' loops and kinds; the mother's cut faces as (+ piece, - piece) in her orientation.
struct Daughters {
  std::vector<Loop> plus, minus;
  std::vector<FaceKind> kplus, kminus;
  bool labelled = false;
  std::unordered_map<int, std::pair<Loop, Loop>> split_faces;
};

// The mother's faces: split the cut ones, give each piece to the daughter on its side. "" or
// the refusal reason.
std::string split_mother(const CellFaces& mother, Cut& cut, int nv0, Daughters& D) {
  for (std::size_t k = 0; k < mother.loops.size(); ++k) {
    const FaceKind kind = mother.kinds[k];
    D.labelled |= kind == FaceKind::Apical || kind == FaceKind::Basal;
    const Loop m = insert_cut_vertices(mother.loops[k], cut.vertex);
    const int n = static_cast<int>(m.size());
    auto sd = [&](int v) { return v >= nv0 ? 0 : cut.side[v]; };
    std::vector<int> zeros;
    bool has_p = false, has_m = false;
    for (int i = 0; i < n; ++i) {
      const int s = sd(m[i]);
      if (s == 0) zeros.push_back(i);
      has_p |= s > 0;
      has_m |= s < 0;
    }
    if (zeros.empty()) {
      (has_p ? D.plus : D.minus).push_back(m);
      (has_p ? D.kplus : D.kminus).push_back(kind);
      continue;
    }
    if (zeros.size() != 2) return "face_cut_more_than_twice";
    // the piece after zeros[0] up to zeros[1], and the other one
    Loop first, second;
    for (int i = zeros[0]; i != zeros[1]; i = (i + 1) % n) first.push_back(m[i]);
    first.push_back(m[zeros[1]]);
    for (int i = zeros[1]; i != zeros[0]; i = (i + 1) % n) second.push_back(m[i]);
    second.push_back(m[zeros[0]]);
    const bool first_plus = sd(first[1]) > 0;
    D.split_faces[mother.faces[k]] =
        first_plus ? std::make_pair(first, second) : std::make_pair(second, first);
    (first_plus ? D.plus : D.minus).push_back(first);
    (first_plus ? D.kplus : D.kminus).push_back(kind);
    (first_plus ? D.minus : D.plus).push_back(second);
    (first_plus ? D.kminus : D.kplus).push_back(kind);
  }
  return "";
}

// The septum: the + daughter's open boundary, reversed, must be one simple loop; it closes both
// daughters. "" or the refusal reason.
std::string close_with_septum(Daughters& D) {
  std::unordered_map<std::uint64_t, char> directed;
  for (const Loop& l : D.plus)
    for (std::size_t i = 0; i < l.size(); ++i) directed[edge_key(l[i], l[(i + 1) % l.size()])] = 1;
  std::unordered_map<int, int> next;  // septum direction for the + daughter
  for (const auto& [key, one] : directed) {
    const auto [a, b] = edge_key_ends(key);
    if (directed.count(edge_key(b, a))) continue;
    if (!next.emplace(b, a).second) return "septum_not_simple";
  }
  if (next.size() < 3) return "septum_not_simple";
  Loop septum{next.begin()->first};
  while (septum.size() <= next.size()) {
    auto it = next.find(septum.back());
    if (it == next.end()) return "septum_not_simple";
    if (it->second == septum.front()) break;
    septum.push_back(it->second);
  }
  if (septum.size() != next.size()) return "septum_not_simple";
  const FaceKind septum_kind = D.labelled ? FaceKind::Lateral : FaceKind::Unknown;
  D.plus.push_back(septum);
  D.kplus.push_back(septum_kind);
  D.minus.push_back(Loop(septum.rbegin(), septum.rend()));
  D.kminus.push_back(septum_kind);
  return "";
}

// The patch: the mother (becoming the + daughter) and the neighbours around the cut edges,
// which gain the new vertices, then the - daughter appended.
struct DivisionPatch {
  std::vector<int> remove;
  std::vector<std::vector<Loop>> add, old_loops;
  std::vector<std::vector<FaceKind>> add_kinds, old_kinds;
};

DivisionPatch division_patch(const Compiled& c, int cell, const CellFaces& mother, const Daughters& D,
                             const Cut& cut) {
  DivisionPatch P;
  std::set<int> neigh;
  for (auto [u, w] : cut.edges) cells_around_edge(c, cell, u, w, neigh);
  P.remove.push_back(cell);
  P.remove.insert(P.remove.end(), neigh.begin(), neigh.end());
  std::sort(P.remove.begin(), P.remove.end());
  for (int j : P.remove) {
    if (j == cell) {
      P.add.push_back(D.plus);
      P.add_kinds.push_back(D.kplus);
      P.old_loops.push_back(mother.loops);
      P.old_kinds.push_back(mother.kinds);
      continue;
    }
    CellFaces cf = cell_faces(c, j);
    std::vector<Loop> l2;
    std::vector<FaceKind> k2;
    for (std::size_t k = 0; k < cf.loops.size(); ++k) {
      auto sp = D.split_faces.find(cf.faces[k]);
      if (sp == D.split_faces.end()) {
        l2.push_back(insert_cut_vertices(cf.loops[k], cut.vertex));
        k2.push_back(cf.kinds[k]);
      } else {  // the face shared with the mother is split the same way, seen from this side
        l2.emplace_back(sp->second.first.rbegin(), sp->second.first.rend());
        l2.emplace_back(sp->second.second.rbegin(), sp->second.second.rend());
        k2.push_back(cf.kinds[k]);
        k2.push_back(cf.kinds[k]);
      }
    }
    P.add.push_back(std::move(l2));
    P.add_kinds.push_back(std::move(k2));
    P.old_loops.push_back(std::move(cf.loops));
    P.old_kinds.push_back(std::move(cf.kinds));
  }
  P.add.push_back(D.minus);
  P.add_kinds.push_back(D.kminus);
  return P;
}

// Per-cell state: both daughters (`cell`, the + one, and the appended - one) are new cells of
// the mother's lineage; molecules split by volume fraction `frac` of the + daughter.
void daughters_state(Tissue& t, int cell, double frac, double now, const DivisionParams& p) {
  CellState& st = t.state;
  const int dn = t.net.num_cells() - 1;  // the - daughter, appended
  st.resize(dn + 1);
  const std::int64_t mother_id = st.id[cell];
  for (int j : {cell, dn}) {
    st.id[j] = st.next_id++;
    st.parent[j] = mother_id;
    st.birth_t[j] = now;
    st.v_eq[j] = 0.5 * p.v_th;
    st.lambda_ref[j] = st.lambda_ref[cell];
  }
  if (st.m.rows()) {
    const Eigen::VectorXd total = st.m.col(cell);
    st.m.col(cell) = frac * total;
    st.m.col(dn) = total - st.m.col(cell);
  }
}

}  // namespace

bool divide_cell_by_plane(Tissue& t, int cell, const Vec3& point, const Vec3& normal, double now,
                          const DivisionParams& p, OpStats& stats) {
  const Compiled& c = t.topo;
  auto refuse = [&](const std::string& why) {
    stats.reject("div_" + why);
    return false;
  };
  if (cell < 0 || cell >= c.num_cells) return refuse("no_such_cell");
  if (!(normal.norm() > 0) || !normal.allFinite() || !point.allFinite()) return refuse("bad_plane");
  const CellFaces mother = cell_faces(c, cell);
  Cut cut;
  if (!classify_sides(mother, t.X, point, normal, cut)) return refuse("plane_misses_cell");
  const int nv0 = static_cast<int>(t.X.cols());
  place_cut_vertices(mother, t.X, point, normal, nv0, cut);
  Daughters D;
  if (const std::string why = split_mother(mother, cut, nv0, D); !why.empty()) return refuse(why);
  if (const std::string why = close_with_septum(D); !why.empty()) return refuse(why);
  const DivisionPatch P = division_patch(c, cell, mother, D, cut);

  t.X.conservativeResize(3, nv0 + static_cast<Eigen::Index>(cut.new_pos.size()));
  for (std::size_t k = 0; k < cut.new_pos.size(); ++k)
    t.X.col(nv0 + static_cast<Eigen::Index>(k)) = cut.new_pos[k];
  auto undo = [&](const std::string& why) {
    t.X.conservativeResize(3, nv0);
    return refuse(why);
  };
  double vp, vn;
  Vec3 cp, cn;
  loops_volume(D.plus, t.X, vp, cp);
  loops_volume(D.minus, t.X, vn, cn);
  if (!(std::min(vp, vn) >= p.min_volume_fraction * (vp + vn))) return undo("daughter_too_small");
  const std::string why = check_patch(P.add, t.X);
  if (!why.empty()) return undo(why);
  const std::string why2 =
      apply_patch(t, P.remove, P.add, P.add_kinds, P.old_loops, P.old_kinds, p.check_map);
  if (!why2.empty()) return undo(why2);
  daughters_state(t, cell, vp / (vp + vn), now, p);
  ++stats.divisions;
  t.recompile();
  return true;
}

bool divide_cell(Tissue& t, int cell, double now, const DivisionParams& p, OpStats& stats) {
  if (cell < 0 || cell >= t.topo.num_cells) {
    stats.reject("div_no_such_cell");
    return false;
  }
  return divide_cell_by_plane(t, cell, cell_volume_centroid(t, cell), division_normal(t, cell), now, p, stats);
}

}  // namespace tv::topo
