// Shared pieces of the topology operations: loops of a cell, vertex->face index, virtual
// cells (surface components), the local patch check and the apply-or-undo step.
#include <cmath>
#include <algorithm>
#include <numeric>
#include <set>
#include <unordered_map>

#include "geometry/edge_key.h"
#include "geometry/geometry.h"
#include "geometry/topology_detail.h"
#include "geometry/validity.h"

namespace tv::topo {

long OpStats::rejected_total() const {
  long n = 0;
  for (const auto& [k, v] : rejected) n += v;
  return n;
}

OpStats& OpStats::operator+=(const OpStats& o) {
  ih += o.ih;
  hi += o.hi;
  sliver += o.sliver;
  divisions += o.divisions;
  deferred += o.deferred;
  for (const auto& [k, v] : o.rejected) rejected[k] += v;
  events.insert(events.end(), o.events.begin(), o.events.end());
  return *this;
}

void stamp_events(OpStats& s, double t) {
  for (OpEvent& e : s.events)
    if (std::isnan(e.t)) e.t = t;
}

namespace detail {

CellFaces cell_faces(const Compiled& c, int cell) {
  CellFaces out;
  for (int p = c.cell_ptr[cell]; p < c.cell_ptr[cell + 1]; ++p) {
    const int f = c.cell_face[p];
    Loop l(c.face_vtx.begin() + c.face_ptr[f], c.face_vtx.begin() + c.face_ptr[f + 1]);
    if (c.cell_face_sign[p] < 0) std::reverse(l.begin(), l.end());
    out.loops.push_back(std::move(l));
    out.faces.push_back(f);
    out.kinds.push_back(c.face_kind[f]);
  }
  return out;
}

void VertexFaces::build(const Compiled& c) {
  const int nv = c.num_vertices;
  ptr.assign(nv + 1, 0);
  for (int v : c.face_vtx) ++ptr[v + 1];
  std::partial_sum(ptr.begin(), ptr.end(), ptr.begin());
  idx.resize(c.face_vtx.size());
  std::vector<int> fill(ptr.begin(), ptr.end() - 1);
  for (int f = 0; f < c.num_faces; ++f)
    for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q) idx[fill[c.face_vtx[q]]++] = f;
}

int position_in_face(const Compiled& c, int f, int v) {
  for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q)
    if (c.face_vtx[q] == v) return q - c.face_ptr[f];
  return -1;
}

bool face_has_edge(const Compiled& c, int f, int u, int w) {
  const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
  for (int k = 0; k < n; ++k) {
    const int x = c.face_vtx[b + k], y = c.face_vtx[b + (k + 1) % n];
    if ((x == u && y == w) || (x == w && y == u)) return true;
  }
  return false;
}

std::vector<int> surface_components(const Compiled& c) {
  VertexFaces vf;
  vf.build(c);
  return surface_components(c, vf);
}

std::vector<int> surface_components(const Compiled& c, const VertexFaces& vf) {
  std::vector<int> parent(c.num_faces);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  // Two free faces are joined when they share an edge: for each edge (a, w) of a free face f,
  // the later free faces at a that also hold a-w. The partition is that of joining every pair of
  // free faces with a common edge, and the ids below depend on the partition only (numbered in
  // increasing face order), so the result is that of any other way to find the same pairs (it
  // was a sort of all free-face edges: ~3x slower at 8000 cells, docs/performance.md).
  for (int f = 0; f < c.num_faces; ++f) {
    if (c.face_cell1[f] >= 0) continue;
    const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
    for (int k = 0; k < n; ++k) {
      const int a = c.face_vtx[b + k], w = c.face_vtx[b + (k + 1 == n ? 0 : k + 1)];
      for (const int* it = vf.begin(a); it != vf.end(a); ++it) {
        const int g = *it;
        if (g <= f || c.face_cell1[g] >= 0 || !face_has_edge(c, g, a, w)) continue;
        const int rf = find(f), rg = find(g);
        if (rf != rg) parent[rg] = rf;
      }
    }
  }
  std::vector<int> comp(c.num_faces, -1), id_of_root(c.num_faces, -1);
  int next = 0;
  for (int f = 0; f < c.num_faces; ++f) {
    if (c.face_cell1[f] >= 0) continue;
    const int r = find(f);
    if (id_of_root[r] < 0) id_of_root[r] = next++;
    comp[f] = id_of_root[r];
  }
  return comp;
}

std::string check_patch(const std::vector<std::vector<Loop>>& cells, const Positions& X) {
  for (const auto& loops : cells) {
    if (loops.size() < 4) return "cell_too_few_faces";
    std::unordered_map<std::uint64_t, int> directed;  // directed edge -> face index in the cell
    std::set<int> verts;
    for (std::size_t k = 0; k < loops.size(); ++k) {
      const Loop& l = loops[k];
      if (l.size() < 3) return "face_too_few_vertices";
      Loop s = l;
      std::sort(s.begin(), s.end());
      if (std::adjacent_find(s.begin(), s.end()) != s.end()) return "face_repeats_vertex";
      for (std::size_t i = 0; i < l.size(); ++i) {
        if (!directed.emplace(edge_key(l[i], l[(i + 1) % l.size()]), static_cast<int>(k)).second)
          return "cell_not_closed";
        verts.insert(l[i]);
      }
    }
    std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> shared;  // face pair -> shared edges
    for (const auto& [key, fa] : directed) {
      const auto [a, b] = edge_key_ends(key);
      auto it = directed.find(reversed_edge_key(key));
      if (it == directed.end()) return "cell_not_closed";
      if (a < b) shared[{std::min(fa, it->second), std::max(fa, it->second)}].emplace_back(a, b);
    }
    // Two faces may share a chain of edges only when it is one old edge subdivided: its inner
    // vertices lie in these two faces only (a neighbour's edge that gained a division vertex,
    // around an edge of more than three cells). Anything else is the "two faces share two
    // or more edges" veto.
    std::map<int, int> faces_at;
    for (const Loop& l : loops)
      for (int v : l) ++faces_at[v];
    for (const auto& [pair, edges] : shared) {
      if (edges.size() < 2) continue;
      std::map<int, int> ends;
      for (auto [a, b] : edges) ++ends[a], ++ends[b];
      bool chain = ends.size() == edges.size() + 1;
      for (auto [v, n] : ends)
        if (n == 2 && faces_at[v] != 2) chain = false;
      if (!chain) return "faces_share_two_edges";
    }
    const long chi = static_cast<long>(verts.size()) - static_cast<long>(directed.size() / 2) +
                     static_cast<long>(loops.size());
    if (chi != 2) return "cell_not_sphere";
  }
  for (const auto& loops : cells) {
    double vol;
    Vec3 ctr;
    loops_volume(loops, X, vol, ctr);
    if (!(vol > 0) || !ctr.allFinite()) return "nonpositive_volume";
    const char* fan = nullptr;  // the centroid's first failing fan test
    for (const Loop& l : loops) {
      const int n = static_cast<int>(l.size());
      const Vec3 rc = length_weighted_centre(n, [&](int k) { return Vec3(X.col(l[k])); });
      Vec3 N = Vec3::Zero();
      for (int k = 0; k < n; ++k) N += (X.col(l[k]) - rc).cross(X.col(l[(k + 1) % n]) - rc);
      for (int k = 0; k < n; ++k) {
        const Vec3 ra = X.col(l[k]), rb = X.col(l[(k + 1) % n]);
        if (!fan) {
          if (exact_orientation(ctr, rc, ra, rb) <= 0) {
            fan = "inverted_fan_tetrahedron";
          } else {
            // [E] margin: refuse a nearly flat fan tetrahedron too (relative volume < 1e-9), so
            // that the global checker (same formula, other summation order) cannot see it inverted
            const Vec3 u = rc - ctr, v = ra - ctr, w = rb - ctr;
            if (!(u.dot(v.cross(w)) > 1e-9 * u.norm() * v.norm() * w.norm())) fan = "flat_fan_tetrahedron";
          }
        }
        // a folded face refuses whatever the point (the first failure is the reason)
        if (exact_orientation(rc, ra, rb, Vec3(rc + N)) <= 0) return fan ? fan : "folded_face";
      }
    }
    if (!fan) continue;
    // Not star-shaped from its centroid: accepted when it is from the centre of its kernel
    // (tv::kernel_centre) with the same margin, and that kernel is not a sliver (a ball of
    // 1e-6 of the cell's size fits), so that the state check's own kernel point, from the
    // geometry pass's face centres, passes too.
    const std::vector<FanTriangle> tris = loop_fan_triangles(loops, X);
    Vec3 p;
    double r = 0;
    if (!(kernel_centre(tris, p, r) && r > 1e-6 * std::cbrt(vol) && sees_all_fan_triangles(tris, p, 1e-9)))
      return fan;
  }
  return "";
}

std::string apply_patch(Tissue& t, const std::vector<int>& remove_sorted,
                        const std::vector<std::vector<Loop>>& add,
                        const std::vector<std::vector<FaceKind>>& add_kinds,
                        const std::vector<std::vector<Loop>>& old_loops,
                        const std::vector<std::vector<FaceKind>>& old_kinds, bool check_map,
                        std::vector<std::pair<int, int>>* moves) {
  std::vector<std::pair<int, int>> mv;
  try {
    mv = t.net.replace_cells(remove_sorted, add, add_kinds);
  } catch (const InvalidInput&) {
    // replace_cells validates before it touches the map (see network.cpp): nothing to undo.
    return "map_refused";
  }
  if (check_map && (test_fail_map_check || !t.net.check().ok())) {
    // undo: the new cells sit at remove_sorted, then at the indices appended after them
    std::vector<int> now = remove_sorted;
    const int extra = static_cast<int>(add.size()) - static_cast<int>(remove_sorted.size());
    for (int k = 0; k < extra; ++k) now.push_back(t.net.num_cells() - extra + k);
    t.net.replace_cells(now, old_loops, old_kinds);
    return "map_invalid_after";
  }
  if (moves) *moves = std::move(mv);
  return "";
}

}  // namespace detail
}  // namespace tv::topo
