// Okuda's reversible network reconnection (docs/model.md §6): I->H and H->I as loop rewrites.
//
// I->H on edge (a, b): side faces F_i (they contain a-b) lose b and a becomes p_i; in every
// other face a ... u, a, w ... becomes u, p(u), p(w), w where p(x) is the p of the side face
// holding edge a-x (likewise for b); the caps T (at a) and B (at b) gain the triangle
// (p_1 p_2 p_3). H->I is the inverse rewrite. The ids of a and b are reused for two of the
// new vertices (H->I reuses two triangle vertices and leaves one id free, compacted later).
#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <tuple>
#include <unordered_map>

#include "geometry/geometry.h"
#include "geometry/topology_detail.h"

namespace tv::topo {
namespace {
using namespace detail;

// What one pass knows: the compiled form at the start of the pass (stale for dirty cells only),
// the vertex->face index and the virtual cells of that compiled form.
struct Context {
  const Compiled& c;
  VertexFaces vf;
  std::vector<int> comp;
  std::vector<char> dirty;  // cell changed in this pass: its compiled loops are stale
  explicit Context(const Compiled& cc) : c(cc) {
    vf.build(c);
    comp = surface_components(c, vf);
    dirty.assign(c.num_cells, 0);
  }
  std::pair<int, int> slots(int f) const { return face_slots(c, comp, f); }
  bool face_has_slot(int f, int s) const {
    auto [x, y] = slots(f);
    return x == s || y == s;
  }
  // faces containing edge u-w
  std::vector<int> faces_of_edge(int u, int w) const {
    std::vector<int> out;
    for (const int* it = vf.begin(u); it != vf.end(u); ++it)
      if (face_has_edge(c, *it, u, w)) out.push_back(*it);
    return out;
  }
  // distinct neighbours of v along edges
  std::set<int> neighbours(int v) const {
    std::set<int> out;
    for (const int* it = vf.begin(v); it != vf.end(v); ++it) {
      const int f = *it, b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
      const int k = position_in_face(c, f, v);
      out.insert(c.face_vtx[b + (k + 1) % n]);
      out.insert(c.face_vtx[b + (k + n - 1) % n]);
    }
    return out;
  }
  std::set<int> slots_at_vertex(int v) const {
    std::set<int> out;
    for (const int* it = vf.begin(v); it != vf.end(v); ++it) {
      auto [x, y] = slots(*it);
      out.insert(x);
      out.insert(y);
    }
    return out;
  }
};

struct Patch {
  std::vector<int> cells;  // sorted real cells
  std::vector<std::vector<Loop>> loops, old_loops;
  std::vector<std::vector<FaceKind>> kinds, old_kinds;
};

// Reason for refusing when the slots around a site hold more than one virtual cell.
std::string virtual_veto(const std::vector<int>& slots, bool caps_both_virtual) {
  std::set<int> distinct;
  int n = 0;
  for (int s : slots)
    if (is_virtual(s)) {
      ++n;
      distinct.insert(s);
    }
  if (distinct.size() >= 2) return "two_virtual_cells";
  if (caps_both_virtual) return "caps_both_virtual";
  if (n >= 2) return "virtual_cell_twice";
  return "";
}

// Positions to restore on failure: old columns of reused ids and the old column count.
struct PositionUndo {
  Positions* X;
  Eigen::Index cols;
  std::vector<std::pair<int, Vec3>> saved;
  void save(int v) { saved.emplace_back(v, X->col(v)); }
  void restore() {
    for (auto& [v, p] : saved) X->col(v) = p;
    X->conservativeResize(3, cols);
  }
};

bool any_dirty(const Context& ctx, const std::vector<int>& cells) {
  for (int s : cells)
    if (s >= 0 && ctx.dirty[s]) return true;
  return false;
}

std::string finish(Tissue& t, Context& ctx, Patch& P, PositionUndo& undo, bool check_map) {
  std::string why = check_patch(P.loops, t.X);
  if (why.empty())
    why = apply_patch(t, P.cells, P.loops, P.kinds, P.old_loops, P.old_kinds, check_map);
  if (!why.empty()) {
    undo.restore();
    return why;
  }
  for (int s : P.cells) ctx.dirty[s] = 1;
  return "";
}

// The site of an I->H on edge (a, b): the faces around the edge, the slots around it (ring)
// and the caps T (at a) and B (at b).
struct IHSite {
  std::vector<int> E;
  std::set<int> ring;
  int T = 0, B = 0;
  std::vector<int> involved;  // ring, T, B
};

// The I->H vetoes, in their order (no_such_edge .. deferred): "" when the site is fit.
std::string ih_site_checks(const Context& ctx, int a, int b, IHSite& S) {
  const Compiled& c = ctx.c;
  if (a == b || a < 0 || b < 0 || a >= c.num_vertices || b >= c.num_vertices) return "no_such_edge";
  S.E = ctx.faces_of_edge(a, b);
  if (S.E.empty()) return "no_such_edge";
  for (int f : S.E) {
    auto [x, y] = ctx.slots(f);
    S.ring.insert(x);
    S.ring.insert(y);
  }
  std::vector<int> caps_a, caps_b;
  for (int s : ctx.slots_at_vertex(a))
    if (!S.ring.count(s)) caps_a.push_back(s);
  for (int s : ctx.slots_at_vertex(b))
    if (!S.ring.count(s)) caps_b.push_back(s);
  {
    std::vector<int> all(S.ring.begin(), S.ring.end());
    all.insert(all.end(), caps_a.begin(), caps_a.end());
    all.insert(all.end(), caps_b.begin(), caps_b.end());
    const bool both = caps_a.size() == 1 && caps_b.size() == 1 && is_virtual(caps_a[0]) && is_virtual(caps_b[0]);
    const std::string v = virtual_veto(all, both);
    if (!v.empty()) return v;
  }
  if (S.E.size() != 3 || S.ring.size() != 3 || caps_a.size() != 1 || caps_b.size() != 1 ||
      ctx.neighbours(a).size() != 4 || ctx.neighbours(b).size() != 4)
    return "not_3_valent";
  S.T = caps_a[0], S.B = caps_b[0];
  if (S.T == S.B) return "caps_same_cell";
  if (!is_virtual(S.T) && !is_virtual(S.B))
    for (int q = c.cell_ptr[S.T]; q < c.cell_ptr[S.T + 1]; ++q) {
      auto [x, y] = ctx.slots(c.cell_face[q]);
      if (x == S.B || y == S.B) return "caps_share_face";
    }
  for (int f : S.E)
    if (c.face_size(f) < 4) return "side_face_triangle";
  S.involved.assign(S.ring.begin(), S.ring.end());
  S.involved.push_back(S.T);
  S.involved.push_back(S.B);
  if (any_dirty(ctx, S.involved)) return "deferred";
  return "";
}

// The new vertices of an I->H: p_i for side face E[i] (ids a, b and a new one), and which p
// each neighbour x of a (y of b) goes with.
struct IHVertices {
  int pid[3];
  std::unordered_map<int, int> p_of_face, p_of_x, p_of_y;
};

// Places the p's (p_i = m + r (d_i - mean d), model.md §6; X grows by one column). "" or the
// reason; X is untouched on a refusal.
std::string ih_place(Tissue& t, const Context& ctx, int a, int b, const IHSite& S,
                     const ReconnectionParams& p, IHVertices& V) {
  const Compiled& c = ctx.c;
  const int nv0 = static_cast<int>(t.X.cols());
  V.pid[0] = a, V.pid[1] = b, V.pid[2] = nv0;
  const Vec3 xa = t.X.col(a), xb = t.X.col(b);
  const Vec3 mid = 0.5 * (xa + xb);
  Vec3 e = xb - xa;
  if (!(e.norm() > 0)) e = Vec3::UnitZ();  // zero-length edge: any axis; directions still from the faces
  e.normalize();
  Vec3 d[3];
  for (int i = 0; i < 3; ++i) {
    const int f = S.E[i];
    V.p_of_face[f] = V.pid[i];
    Vec3 r = face_centre(c, t.X, f) - mid;
    r -= r.dot(e) * e;
    if (!(r.norm() > 1e-300)) return "degenerate_placement";
    d[i] = r.normalized();
    const int n = c.face_size(f), base = c.face_ptr[f];
    const int ka = position_in_face(c, f, a), kb = position_in_face(c, f, b);
    const int a_prev = c.face_vtx[base + (ka + n - 1) % n], a_next = c.face_vtx[base + (ka + 1) % n];
    const int b_prev = c.face_vtx[base + (kb + n - 1) % n], b_next = c.face_vtx[base + (kb + 1) % n];
    V.p_of_x[a_prev == b ? a_next : a_prev] = V.pid[i];
    V.p_of_y[b_prev == a ? b_next : b_prev] = V.pid[i];
  }
  if (V.p_of_x.size() != 3 || V.p_of_y.size() != 3) return "faces_share_two_edges";
  const Vec3 dm = (d[0] + d[1] + d[2]) / 3.0;
  double longest = 0;
  for (int i = 0; i < 3; ++i) longest = std::max(longest, (d[i] - d[(i + 1) % 3]).norm());
  if (!(longest > 1e-12)) return "degenerate_placement";
  const double r = p.new_length_factor * p.dl_th / longest;
  t.X.conservativeResize(3, nv0 + 1);
  for (int i = 0; i < 3; ++i)
    t.X.col(V.pid[i]) = mid + r * (d[i] - dm);  // centroid of the p's = old midpoint
  return "";
}

// One cell's loops after the I->H: side faces lose b and a becomes their p; elsewhere
// u, a, w becomes u, p(u), p(w), w (likewise for b). Sets `bad` when a neighbour has no p.
std::vector<Loop> ih_rewrite(const CellFaces& cf, int a, int b, const IHVertices& V, std::string& bad) {
  std::vector<Loop> out;
  for (std::size_t k = 0; k < cf.loops.size(); ++k) {
    const Loop& l = cf.loops[k];
    const int n = static_cast<int>(l.size());
    auto pf = V.p_of_face.find(cf.faces[k]);
    Loop m;
    if (pf != V.p_of_face.end()) {
      for (int v : l)
        if (v == a)
          m.push_back(pf->second);
        else if (v != b)
          m.push_back(v);
    } else {
      for (int i = 0; i < n; ++i) {
        const int v = l[i];
        if (v != a && v != b) {
          m.push_back(v);
          continue;
        }
        const auto& map = v == a ? V.p_of_x : V.p_of_y;
        auto u = map.find(l[(i + n - 1) % n]), w = map.find(l[(i + 1) % n]);
        if (u == map.end() || w == map.end()) {
          bad = "inconsistent_neighbourhood";
          return out;
        }
        m.push_back(u->second);
        m.push_back(w->second);
      }
    }
    out.push_back(std::move(m));
  }
  return out;
}

// The new triangle, oriented from a real cap (the reverse of that cap's directed p-p edges),
// added to both caps' loops. "" or inconsistent_neighbourhood.
std::string ih_add_triangle(const Context& ctx, const IHSite& S, const IHVertices& V, Patch& P) {
  const std::set<int> pset(V.pid, V.pid + 3);
  const int cap = is_virtual(S.T) ? S.B : S.T;
  const int cap_k = static_cast<int>(std::find(P.cells.begin(), P.cells.end(), cap) - P.cells.begin());
  std::unordered_map<int, int> next;  // triangle direction for `cap`
  FaceKind tri_kind = FaceKind::Unknown;
  {
    const CellFaces cf = cell_faces(ctx.c, cap);
    for (std::size_t k = 0; k < P.loops[cap_k].size(); ++k) {
      const Loop& l = P.loops[cap_k][k];
      for (std::size_t i = 0; i < l.size(); ++i) {
        const int u = l[i], w = l[(i + 1) % l.size()];
        if (pset.count(u) && pset.count(w)) {
          next[w] = u;
          tri_kind = cf.kinds[k];
        }
      }
    }
  }
  if (next.size() != 3) return "inconsistent_neighbourhood";
  // With a virtual cap the triangle is a free face of that surface: it takes the kind of that
  // surface's faces at the edge's end (Apical outside, Basal at a lumen; in the compiled form of
  // before, where a = V.pid[0] is T's end and b = V.pid[1] B's), not the kind of the real cap's
  // faces (Lateral), which left a Lateral island in the outer surface (docs/topology.md).
  if (is_virtual(S.T) || is_virtual(S.B)) {
    const int virt = is_virtual(S.T) ? S.T : S.B, end = is_virtual(S.T) ? V.pid[0] : V.pid[1];
    for (const int* it = ctx.vf.begin(end); it != ctx.vf.end(end); ++it)
      if (ctx.face_has_slot(*it, virt)) {
        tri_kind = ctx.c.face_kind[*it];
        break;
      }
  }
  Loop tri{V.pid[0], next[V.pid[0]], next[next[V.pid[0]]]};
  if (next[tri[2]] != tri[0]) return "inconsistent_neighbourhood";
  P.loops[cap_k].push_back(tri);
  P.kinds[cap_k].push_back(tri_kind);
  const int other = cap == S.T ? S.B : S.T;
  if (!is_virtual(other)) {
    const int k = static_cast<int>(std::find(P.cells.begin(), P.cells.end(), other) - P.cells.begin());
    P.loops[k].push_back(Loop(tri.rbegin(), tri.rend()));
    P.kinds[k].push_back(tri_kind);
  }
  return "";
}

// I->H on edge (a, b). Returns "" on success, else the reason (tissue unchanged).
std::string try_edge_to_triangle_sized(Tissue& t, Context& ctx, int a, int b, const IHSite& S,
                                      const ReconnectionParams& p) {
  // new vertices: p for each side face; reuse the ids of a and b
  PositionUndo undo{&t.X, t.X.cols(), {}};
  undo.save(a);
  undo.save(b);
  IHVertices V;
  if (const std::string why = ih_place(t, ctx, a, b, S, p, V); !why.empty()) {
    undo.restore();
    return why;
  }
  Patch P;
  for (int s : S.involved)
    if (!is_virtual(s)) P.cells.push_back(s);
  std::sort(P.cells.begin(), P.cells.end());
  std::string bad;
  for (int s : P.cells) {
    CellFaces cf = cell_faces(ctx.c, s);
    P.old_loops.push_back(cf.loops);
    P.old_kinds.push_back(cf.kinds);
    P.loops.push_back(ih_rewrite(cf, a, b, V, bad));
    P.kinds.push_back(cf.kinds);
    if (!bad.empty()) {
      undo.restore();
      return bad;
    }
  }
  if (const std::string why = ih_add_triangle(ctx, S, V, P); !why.empty()) {
    undo.restore();
    return why;
  }
  return finish(t, ctx, P, undo, p.check_map);
}

bool why_is_geometric(const std::string& why);

std::string try_edge_to_triangle(Tissue& t, Context& ctx, int a, int b, const ReconnectionParams& p) {
  IHSite S;
  if (const std::string why = ih_site_checks(ctx, a, b, S); !why.empty()) return why;
  std::string why = try_edge_to_triangle_sized(t, ctx, a, b, S, p);
  // Refused by the exact checks (a fan tetrahedron inverted, a face folded): the new triangle
  // did not fit among the neighbours, as when a small face shrinks with all its edges below
  // dl_th. Try smaller triangles (docs/topology.md, "I->H in a crowded site").
  ReconnectionParams q = p;
  for (int k = 0; k < p.ih_shrink_tries && why_is_geometric(why); ++k) {
    q.new_length_factor *= 0.5;
    why = try_edge_to_triangle_sized(t, ctx, a, b, S, q);
  }
  return why;
}

// The site of an H->I on triangle f = (P3[0], P3[1], P3[2]), outward from slot T, B beyond it:
// the side slot of each triangle edge (P3[k], P3[k+1]) and the faces around that edge.
struct HISite {
  int T = 0, B = 0;
  int P3[3] = {0, 0, 0};
  std::vector<int> side = std::vector<int>(3);
  std::vector<std::vector<int>> edge_faces = std::vector<std::vector<int>>(3);
};

// The H->I vetoes, in their order (no_such_face .. deferred): "" when the site is fit.
std::string hi_site_checks(const Context& ctx, int f, HISite& S) {
  const Compiled& c = ctx.c;
  if (f < 0 || f >= c.num_faces) return "no_such_face";
  if (c.face_size(f) != 3) return "not_a_triangle";
  std::tie(S.T, S.B) = ctx.slots(f);  // the loop is outward from T
  const int* pv = c.face_vtx.data() + c.face_ptr[f];
  for (int k = 0; k < 3; ++k) S.P3[k] = pv[k];
  std::vector<int> all_slots{S.T, S.B};
  bool valence_ok = true;
  for (int k = 0; k < 3; ++k) {
    S.edge_faces[k] = ctx.faces_of_edge(S.P3[k], S.P3[(k + 1) % 3]);
    std::set<int> s;
    for (int g : S.edge_faces[k]) {
      auto [x, y] = ctx.slots(g);
      s.insert(x);
      s.insert(y);
    }
    s.erase(S.T);
    s.erase(S.B);
    if (S.edge_faces[k].size() != 3 || s.size() != 1) valence_ok = false;
    for (int x : s) all_slots.push_back(x);
    S.side[k] = s.empty() ? S.T : *s.begin();
  }
  for (int k = 0; k < 3; ++k)
    for (int x : ctx.slots_at_vertex(S.P3[k])) all_slots.push_back(x);
  {
    // H->I has one virtual-cell veto only: two different virtual cells at the site. A virtual
    // cell in two roles needs no veto of its own (there is no "hi_virtual_cell_twice"): once
    // the checks below pass, every triangle edge has exactly 3 faces and one side slot other
    // than T and B, and every vertex P_k has exactly 4 slots, among them T, B, side[k-1] and
    // side[k] (each a slot of a face at P_k; the side slots differ from T and B by
    // construction). With side[k-1] != side[k] (side_cells_not_distinct) these are the 4 slots,
    // all distinct, so each slot of the site, virtual or not, has exactly one role. (This code
    // used to run the shared virtual_veto on the deduplicated slots, where its
    // "virtual_cell_twice" branch, n >= 2 with one distinct virtual cell, could never fire.)
    std::set<int> virt;
    for (int x : all_slots)
      if (is_virtual(x)) virt.insert(x);
    if (virt.size() >= 2) return "two_virtual_cells";
  }
  if (!valence_ok) return "not_3_valent";
  for (int k = 0; k < 3; ++k) {
    if (ctx.neighbours(S.P3[k]).size() != 4) return "not_3_valent";
    if (ctx.slots_at_vertex(S.P3[k]).size() != 4) return "not_3_valent";
  }
  if (S.side[0] == S.side[1] || S.side[1] == S.side[2] || S.side[0] == S.side[2])
    return "side_cells_not_distinct";
  for (int k = 0; k < 3; ++k)
    for (int g : S.edge_faces[k])
      if (g != f && c.face_size(g) < 4) return "side_face_triangle";
  if (any_dirty(ctx, {S.T, S.B, S.side[0], S.side[1], S.side[2]})) return "deferred";
  return "";
}

// One cell's loops after the H->I (the triangle f dropped): a face T|S or B|S holding two
// triangle vertices gets A or Bv for its p-p edge; a face F_k between two side cells, holding
// one, gets the new edge for it. Sets `bad` on any other pattern.
std::pair<std::vector<Loop>, std::vector<FaceKind>> hi_rewrite(const Context& ctx, const CellFaces& cf, int f,
                                                               int T, int A, int Bv,
                                                               const std::set<int>& pset,
                                                               const std::unordered_map<int, int>& on_T_side,
                                                               std::string& bad) {
  std::vector<Loop> out;
  std::vector<FaceKind> kinds;
  for (std::size_t k = 0; k < cf.loops.size(); ++k) {
    if (cf.faces[k] == f) continue;  // the triangle goes
    const Loop& l = cf.loops[k];
    const int n = static_cast<int>(l.size());
    int count = 0;
    for (int v : l) count += pset.count(v);
    Loop m;
    if (count == 0) {
      m = l;
    } else if (count == 2) {  // T|S or B|S face: its p-p edge becomes A or Bv
      int first = -1;
      for (int i = 0; i < n; ++i)
        if (pset.count(l[i]) && pset.count(l[(i + 1) % n])) first = i;
      if (first < 0) {
        bad = "inconsistent_neighbourhood";
      } else {
        const int rep = ctx.face_has_slot(cf.faces[k], T) ? A : Bv;
        for (int i = 0; i < n; ++i)
          if (i == first)
            m.push_back(rep);
          else if (i != (first + 1) % n)
            m.push_back(l[i]);
      }
    } else if (count == 1) {  // F_k between two side cells: p_k becomes the new edge
      for (int i = 0; i < n; ++i) {
        const int v = l[i];
        if (!pset.count(v)) {
          m.push_back(v);
          continue;
        }
        const int u = l[(i + n - 1) % n];
        if (on_T_side.count(u)) {
          m.push_back(A);
          m.push_back(Bv);
        } else {
          m.push_back(Bv);
          m.push_back(A);
        }
      }
    } else {
      bad = "inconsistent_neighbourhood";
    }
    out.push_back(std::move(m));
    kinds.push_back(cf.kinds[k]);
  }
  return {std::move(out), std::move(kinds)};
}

// H->I on triangle `f`. Returns "" on success, else the reason.
// `at`: where the new edge's midpoint goes (default: the triangle's centroid); `dir`: the new
// edge's direction from T's side to B's side (default: the triangle's unit normal).
std::string try_triangle_to_edge(Tissue& t, Context& ctx, int f, const ReconnectionParams& p,
                                 const Vec3* at = nullptr, const Vec3* dir = nullptr) {
  HISite S;
  if (const std::string why = hi_site_checks(ctx, f, S); !why.empty()) return why;
  const int* P3 = S.P3;
  const std::vector<int> involved{S.T, S.B, S.side[0], S.side[1], S.side[2]};

  // new edge A (T side) - Bv (B side), reusing two triangle ids
  const int A = P3[0], Bv = P3[1];
  PositionUndo undo{&t.X, t.X.cols(), {}};
  undo.save(A);
  undo.save(Bv);
  const Vec3 q0 = t.X.col(P3[0]), q1 = t.X.col(P3[1]), q2 = t.X.col(P3[2]);
  const Vec3 ctr = at ? *at : (q0 + q1 + q2) / 3.0;
  Vec3 n = dir ? *dir : (q1 - q0).cross(q2 - q0);  // outward from T
  if (!(n.norm() > 0)) return "degenerate_placement";
  n.normalize();
  const double half = 0.5 * p.new_length_factor * p.dl_th;
  // x_k: the neighbour of P3[k] across T's side (an edge lying in a face of T); y_k: B's side
  std::unordered_map<int, int> on_T_side;  // vertex -> 1 when it is some x_k
  const std::set<int> pset(P3, P3 + 3);
  for (int k = 0; k < 3; ++k)
    for (int u : ctx.neighbours(P3[k])) {
      if (pset.count(u)) continue;
      for (int g : ctx.faces_of_edge(P3[k], u))
        if (ctx.face_has_slot(g, S.T)) on_T_side[u] = 1;
    }
  Patch P;
  for (int s : involved)
    if (!is_virtual(s)) P.cells.push_back(s);
  std::sort(P.cells.begin(), P.cells.end());
  std::string bad;
  for (int s : P.cells) {
    CellFaces cf = cell_faces(ctx.c, s);
    auto [loops, kinds] = hi_rewrite(ctx, cf, f, S.T, A, Bv, pset, on_T_side, bad);
    P.old_loops.push_back(cf.loops);
    P.old_kinds.push_back(cf.kinds);
    P.loops.push_back(std::move(loops));
    P.kinds.push_back(std::move(kinds));
  }
  if (!bad.empty()) return bad;
  undo.save(P3[2]);
  t.X.col(A) = ctr - half * n;
  t.X.col(Bv) = ctr + half * n;
  t.X.col(P3[2]) = ctr;  // unused from now on (compacted away); keep it finite and harmless
  return finish(t, ctx, P, undo, p.check_map);
}

// True for the refusals of the exact checks of a new configuration (check_patch), after which
// another placement may pass; false for the site's combinatorial vetoes.
bool why_is_geometric(const std::string& why) {
  return why == "inverted_fan_tetrahedron" || why == "nonpositive_volume" || why == "folded_face" ||
         why == "flat_fan_tetrahedron";
}

// The unit direction from cell T's vertex mean to cell B's (T, B: the triangle f's slots, both
// real cells), false when either is virtual or the direction is degenerate.
bool cell_direction(const Compiled& c, const Positions& X, int f, Vec3& d) {
  const int T = c.face_cell0[f], B = c.face_cell1[f];
  if (T < 0 || B < 0) return false;
  auto mean_of = [&](int j) {
    Vec3 m = Vec3::Zero();
    for (int q = c.cellv_ptr[j]; q < c.cellv_ptr[j + 1]; ++q) m += X.col(c.cellv_idx[q]);
    return Vec3(m / static_cast<double>(c.cellv_ptr[j + 1] - c.cellv_ptr[j]));
  };
  d = mean_of(B) - mean_of(T);
  if (!(d.norm() > 0)) return false;
  d.normalize();
  return true;
}

// The H->I of a triangular face holding the short edge a-b (docs/topology.md, "Sliver H->I"):
// a sliver (a-b its only edge shorter than dl_th) becomes an edge placed at the midpoint of
// a-b; a small triangle (every edge short) gets the ordinary H->I at its centroid. Smallest
// triangle first. nullopt: no such triangle; "" done (sliver: whether it was a sliver); else
// the last refusal reason.
std::optional<std::string> try_sliver(Tissue& t, Context& ctx, int a, int b, const ReconnectionParams& p,
                                      bool& sliver) {
  const Compiled& c = ctx.c;
  if (a == b || a < 0 || b < 0 || a >= c.num_vertices || b >= c.num_vertices) return std::nullopt;
  const double th2 = p.dl_th * p.dl_th;
  std::vector<std::tuple<double, int, bool>> tris;  // (area, face, every edge short)
  for (int f : ctx.faces_of_edge(a, b)) {
    if (c.face_size(f) != 3) continue;
    const int* v = c.face_vtx.data() + c.face_ptr[f];
    int n_short = 0;  // edges shorter than dl_th (a-b is one)
    for (int k = 0; k < 3; ++k) n_short += (t.X.col(v[k]) - t.X.col(v[(k + 1) % 3])).squaredNorm() < th2;
    // small (every edge short): the ordinary H->I; a sliver: a-b is its only short edge. A
    // triangle with two short edges is neither (the triangle an I->H just made is one: its
    // longest edge is new_length_factor dl_th, the others may be shorter) and stays.
    if (n_short == 2) continue;
    const Vec3 q0 = t.X.col(v[0]), q1 = t.X.col(v[1]), q2 = t.X.col(v[2]);
    tris.emplace_back(0.5 * (q1 - q0).cross(q2 - q0).norm(), f, n_short == 3);
  }
  if (tris.empty()) return std::nullopt;
  std::sort(tris.begin(), tris.end());
  const Vec3 mid = 0.5 * (t.X.col(a) + t.X.col(b));
  std::string why;
  for (const auto& [area, f, small] : tris) {
    // a small triangle (every edge short): the ordinary H->I, at its centroid
    why = try_triangle_to_edge(t, ctx, f, p, small ? nullptr : &mid);
    sliver = !small;
    if (why.empty() || why == "deferred") return why;
    // A needle's normal is ill-conditioned (set by the short edge's direction, which the
    // mechanics turns; docs/topology.md "Sliver H->I"): refused by the exact checks, the
    // sliver is tried once more with the new edge along the direction between its two cells.
    Vec3 d;
    if (!small && why_is_geometric(why) && cell_direction(ctx.c, t.X, f, d)) {
      const std::string why2 = try_triangle_to_edge(t, ctx, f, p, &mid, &d);
      if (why2.empty() || why2 == "deferred") return why2;
    }
  }
  return why;
}

// With p.log_ops: the event of an attempt on edge a-b, or on triangle f, from the state before it.
OpEvent edge_event(const Positions& X, int a, int b) {
  OpEvent e;
  e.v[0] = a, e.v[1] = b;
  e.length = (X.col(a) - X.col(b)).norm();
  e.at = 0.5 * (X.col(a) + X.col(b));
  return e;
}

OpEvent triangle_event(const Compiled& c, const Positions& X, int f) {
  OpEvent e;
  const int* v = c.face_vtx.data() + c.face_ptr[f];
  for (int k = 0; k < 3; ++k) {
    e.v[k] = v[k];
    e.length = std::max(e.length, (X.col(v[k]) - X.col(v[(k + 1) % 3])).norm());
    e.at += X.col(v[k]) / 3.0;
  }
  return e;
}

void log_event(OpStats& s, const ReconnectionParams& p, OpEvent e, const char* op, const std::string& why) {
  if (!p.log_ops) return;
  e.op = op;
  e.outcome = why.empty() ? "ok" : why;
  s.events.push_back(std::move(e));
}

// I->H of a short edge, else (refused as caps_share_face or side_face_triangle: the edge is
// the second half of a rearrangement whose first half made a triangle) its sliver H->I.
// Counts into s; returns true when the topology changed.
bool short_edge(Tissue& t, Context& ctx, int a, int b, const ReconnectionParams& p, OpStats& s) {
  const OpEvent before = p.log_ops ? edge_event(t.X, a, b) : OpEvent{};
  const std::string why = try_edge_to_triangle(t, ctx, a, b, p);
  log_event(s, p, before, "ih", why);
  if (why.empty()) {
    ++s.ih;
    return true;
  }
  if (why == "caps_share_face" || why == "side_face_triangle") {
    bool sliver = false;
    const std::optional<std::string> w2 = try_sliver(t, ctx, a, b, p, sliver);
    if (w2) log_event(s, p, before, "sliver", *w2);
    if (w2 && w2->empty()) {
      ++s.hi;
      s.sliver += sliver;
      return true;
    }
    if (w2 && *w2 == "deferred") {
      ++s.deferred;
      return false;
    }
    if (w2) s.reject("sliver_" + *w2);
  }
  if (why == "deferred")
    ++s.deferred;
  else
    s.reject("ih_" + why);
  return false;
}

void finish_standalone(Tissue& t) {
  t.recompile();
  compact_vertices(t);
}

}  // namespace

bool edge_to_triangle(Tissue& t, int edge_a, int edge_b, const ReconnectionParams& p, OpStats& stats) {
  Context ctx(t.topo);
  const bool exists = p.log_ops && edge_a >= 0 && edge_b >= 0 && edge_a < t.X.cols() && edge_b < t.X.cols();
  const OpEvent before = exists ? edge_event(t.X, edge_a, edge_b) : OpEvent{};
  const std::string why = try_edge_to_triangle(t, ctx, edge_a, edge_b, p);
  log_event(stats, p, before, "ih", why);
  if (!why.empty()) {
    stats.reject("ih_" + why);
    return false;
  }
  ++stats.ih;
  finish_standalone(t);
  return true;
}

bool triangle_to_edge(Tissue& t, int face, const ReconnectionParams& p, OpStats& stats) {
  Context ctx(t.topo);
  const bool exists = p.log_ops && face >= 0 && face < t.topo.num_faces && t.topo.face_size(face) == 3;
  const OpEvent before = exists ? triangle_event(t.topo, t.X, face) : OpEvent{};
  const std::string why = try_triangle_to_edge(t, ctx, face, p);
  log_event(stats, p, before, "hi", why);
  if (!why.empty()) {
    stats.reject("hi_" + why);
    return false;
  }
  ++stats.hi;
  finish_standalone(t);
  return true;
}

bool resolve_short_edge(Tissue& t, int edge_a, int edge_b, const ReconnectionParams& p, OpStats& stats) {
  Context ctx(t.topo);
  if (!short_edge(t, ctx, edge_a, edge_b, p, stats)) return false;
  finish_standalone(t);
  return true;
}

namespace {
using EdgeSet = std::set<std::pair<int, int>>;  // (smaller id, larger id)
bool in_set(const EdgeSet* only, int a, int b) {
  return !only || only->count({std::min(a, b), std::max(a, b)});
}

// A pass over every edge and triangle, or (only != null) over the listed edges and the
// triangles holding one of them.
OpStats pass(Tissue& t, const ReconnectionParams& p, const EdgeSet* only) {
  OpStats s;
  const double th2 = p.dl_th * p.dl_th;
  auto count = [&s](const std::string& why, long& done, const char* prefix) {
    if (why.empty()) ++done;
    else if (why == "deferred") ++s.deferred;
    else s.reject(prefix + why);
  };
  // The vertex->face index and the virtual cells cost a walk over the compiled form: build
  // them only once a candidate shows up (most passes have none).
  std::vector<char> dirty;
  {
    std::optional<Context> ctx;
    const Compiled& c = t.topo;
    for (int e = 0; e < c.num_edges(); ++e) {
      const int a = c.edge_a[e], b = c.edge_b[e];
      if ((t.X.col(a) - t.X.col(b)).squaredNorm() >= th2 || !in_set(only, a, b)) continue;
      if (!ctx) ctx.emplace(c);
      short_edge(t, *ctx, a, b, p, s);
    }
    if (ctx) dirty = std::move(ctx->dirty);
  }
  // the triangle phase sees the new triangles (and the edges of sliver H->I), not their cells
  if (s.ih + s.hi > 0) t.recompile();
  const long hi_edge_phase = s.hi;
  {
    std::optional<Context> ctx;
    const Compiled& c = t.topo;
    for (int f = 0; f < c.num_faces; ++f) {
      if (c.face_size(f) != 3) continue;
      const int* v = c.face_vtx.data() + c.face_ptr[f];
      double l2 = 0;
      for (int k = 0; k < 3; ++k) l2 = std::max(l2, (t.X.col(v[k]) - t.X.col(v[(k + 1) % 3])).squaredNorm());
      if (l2 >= th2) continue;
      if (only && !in_set(only, v[0], v[1]) && !in_set(only, v[1], v[2]) && !in_set(only, v[2], v[0]))
        continue;
      if (!ctx) {
        ctx.emplace(c);
        if (!dirty.empty()) ctx->dirty = dirty;
      }
      const OpEvent before = p.log_ops ? triangle_event(c, t.X, f) : OpEvent{};
      const std::string why = try_triangle_to_edge(t, *ctx, f, p);
      log_event(s, p, before, "hi", why);
      count(why, s.hi, "hi_");
    }
  }
  if (s.hi > hi_edge_phase) t.recompile();
  if (s.hi > 0) compact_vertices(t);  // each H->I left one vertex id unused
  return s;
}
}  // namespace

OpStats reconnect_pass(Tissue& t, const ReconnectionParams& p) { return pass(t, p, nullptr); }

OpStats reconnect_edges(Tissue& t, const ReconnectionParams& p,
                        const std::vector<std::pair<int, int>>& edges) {
  EdgeSet only;
  for (auto [a, b] : edges) only.insert({std::min(a, b), std::max(a, b)});
  return pass(t, p, &only);
}

std::vector<std::pair<int, int>> edges_crossing(const Compiled& c, const Positions& X0, const Positions& X1,
                                                double level) {
  std::vector<std::pair<int, int>> out;
  if (X0.cols() != X1.cols() || X1.cols() < c.num_vertices) return out;
  const double th2 = level * level;
  // level 0: l >= dl_th; level k >= 1: dl_th / 2^(k-1) > l >= dl_th / 2^k (a zero length: the top)
  auto level_of = [th2](double l2) {
    int k = 0;
    for (double b = th2; l2 < b && k < 64; b *= 0.25) ++k;
    return k;
  };
  for (int e = 0; e < c.num_edges(); ++e) {
    const int a = c.edge_a[e], b = c.edge_b[e];
    const double l2 = (X1.col(a) - X1.col(b)).squaredNorm();
    if (l2 >= th2) continue;
    if (level_of(l2) > level_of((X0.col(a) - X0.col(b)).squaredNorm())) out.emplace_back(a, b);
  }
  return out;
}

int compact_vertices(Tissue& t) {
  const Compiled& c = t.topo;
  const int nv = static_cast<int>(t.X.cols());
  std::vector<char> used(nv, 0);
  for (int v : c.face_vtx) used[v] = 1;
  std::vector<int> holes;
  for (int v = 0; v < nv; ++v)
    if (!used[v]) holes.push_back(v);
  if (holes.empty()) return 0;
  // move the highest used ids into the lowest holes
  std::unordered_map<int, int> relabel;
  int last = nv - 1;
  for (int h : holes) {
    while (last > h && !used[last]) --last;
    if (last <= h) break;
    relabel[last] = h;
    --last;
  }
  const int new_nv = nv - static_cast<int>(holes.size());
  if (!relabel.empty()) {
    std::vector<char> touched(c.num_cells, 0);
    for (int j = 0; j < c.num_cells; ++j)
      for (int q = c.cellv_ptr[j]; q < c.cellv_ptr[j + 1]; ++q)
        if (relabel.count(c.cellv_idx[q])) touched[j] = 1;
    std::vector<int> cells;
    std::vector<std::vector<Loop>> loops;
    std::vector<std::vector<FaceKind>> kinds;
    for (int j = 0; j < c.num_cells; ++j) {
      if (!touched[j]) continue;
      CellFaces cf = cell_faces(c, j);
      for (Loop& l : cf.loops)
        for (int& v : l) {
          auto it = relabel.find(v);
          if (it != relabel.end()) v = it->second;
        }
      cells.push_back(j);
      loops.push_back(std::move(cf.loops));
      kinds.push_back(std::move(cf.kinds));
    }
    t.net.replace_cells(cells, loops, kinds);
    for (auto [from, to] : relabel) t.X.col(to) = t.X.col(from);
  }
  t.X.conservativeResize(3, new_nv);
  t.recompile();
  return static_cast<int>(holes.size());
}

}  // namespace tv::topo
