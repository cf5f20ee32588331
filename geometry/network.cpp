// CGAL combinatorial map behind CellNetwork. The only translation unit of the network that
// includes CGAL's map headers.
#include "geometry/network.h"

#include "geometry/edge_key.h"

#include <CGAL/Combinatorial_map.h>

#include <algorithm>
#include <array>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

namespace tv {
namespace {

struct DartInfo {
  int v = -1;     // origin vertex id (index into Positions)
  int cell = -1;  // cell index
  int loop = -1;  // index of the dart's face loop in its cell's loop list (CellLoops)
  FaceKind kind = FaceKind::Unknown;
};

// One cell's face loops in the order compile() meets them (CGAL's walk over the 3-cell's darts
// from its first dart), each from the dart met first, with its kind and the loop on the other
// side (cell, loop index; -1 on the tissue surface). Kept current by build and replace_cells,
// so that a compile walks only the cells a topology change made.
struct CellLoops {
  std::vector<int> ptr{0}, vtx;  // loop k = vtx[ptr[k] .. ptr[k+1])
  std::vector<FaceKind> kind;
  std::vector<int> partner_cell, partner_loop;
  int size() const { return static_cast<int>(kind.size()); }
};

struct Items {
  template <class Refs>
  struct Dart_wrapper {
    typedef DartInfo Dart_info;
  };
};

using CMap = CGAL::Combinatorial_map<3, Items>;
using Dart = CMap::Dart_handle;
using DartC = CMap::Dart_const_handle;

std::string loop_str(const std::vector<int>& l) {
  std::ostringstream s;
  s << "(";
  for (std::size_t i = 0; i < l.size(); ++i) s << (i ? " " : "") << l[i];
  s << ")";
  return s.str();
}

bool same_compiled(const Compiled& a, const Compiled& b) {
  return a.num_vertices == b.num_vertices && a.num_faces == b.num_faces && a.num_cells == b.num_cells &&
         a.face_ptr == b.face_ptr && a.face_vtx == b.face_vtx && a.face_cell0 == b.face_cell0 &&
         a.face_cell1 == b.face_cell1 && a.face_kind == b.face_kind && a.cell_ptr == b.cell_ptr &&
         a.cell_face == b.cell_face && a.cell_face_sign == b.cell_face_sign && a.cellv_ptr == b.cellv_ptr &&
         a.cellv_idx == b.cellv_idx && a.vertex_cell_count == b.vertex_cell_count && a.edge_a == b.edge_a &&
         a.edge_b == b.edge_b && a.interior_faces == b.interior_faces;
}

// The vertex ids of the face loop of d0, from d0.
std::vector<int> loop_vertices(const CMap& m, DartC d0) {
  std::vector<int> l;
  DartC d = d0;
  do {
    l.push_back(m.info(d).v);
    d = m.beta<1>(d);
  } while (d != d0);
  return l;
}

// A face's key in the free-face index: its sorted vertex ids as bytes.
std::string face_key_of(const CMap& m, DartC d) {
  std::vector<int> key = loop_vertices(m, d);
  std::sort(key.begin(), key.end());
  return std::string(reinterpret_cast<const char*>(key.data()), key.size() * sizeof(int));
}

// check(): the persistent index of free faces matches the map.
void check_free_face_index(const CMap& m, const std::unordered_map<std::string, Dart>& free_faces,
                           MapReport& r) {
  std::size_t free_loops = 0;
  const auto mark = m.get_new_mark();
  for (auto it = m.darts().begin(); it != m.darts().end(); ++it) {
    if (m.is_marked(it, mark)) continue;
    DartC d = it;
    do {
      m.mark(d, mark);
      d = m.beta<1>(d);
    } while (d != DartC(it));
    if (m.is_free<3>(it)) {
      ++free_loops;
      auto f = free_faces.find(face_key_of(m, it));
      if (f == free_faces.end()) r.problems.push_back("free-face index misses a surface face");
    }
  }
  m.free_mark(mark);  // (CGAL unmarks all darts when a mark is freed)
  if (free_loops != free_faces.size())
    r.problems.push_back("free-face index holds " + std::to_string(free_faces.size()) +
                         " faces, the map has " + std::to_string(free_loops));
  for (const auto& [k, d] : free_faces)
    if (!m.is_free<3>(d) || face_key_of(m, d) != k) {
      r.problems.push_back("free-face index entry is stale");
      break;
    }
}

}  // namespace

struct CellNetwork::Impl {
  CMap map;
  std::vector<Dart> cell_dart;  // one dart of each 3-cell, by cell index
  std::string source = "tissue";
  // Every 3-free face (tissue surface), by its sorted vertex ids: kept up to date by build and
  // replace_cells so that a topology change costs O(patch), not a scan of the whole map.
  std::unordered_map<std::string, Dart> free_faces;
  std::vector<CellLoops> loops;  // by cell index
  // Every undirected edge of the loops (geometry/edge_key.h) with the number of cell loops using
  // it, and the keys in ascending order: the compiled edge list without a sort per compile.
  std::unordered_map<std::uint64_t, int> edge_uses;
  std::vector<std::uint64_t> edge_keys;
  // update_compiled: the cells changed since the last one (replace_cells marks them), and what
  // it produced then (the patch applies only to that object, in that state).
  std::vector<int> changed;
  bool changed_all = true;  // moves, or no update_compiled yet: compile everything
  const Compiled* compiled = nullptr;
  int compiled_cells = -1, compiled_faces = -1;
  std::size_t compiled_corners = 0;
  Compiled scratch;  // the patch's output buffers (swapped with the caller's)
  long patches = 0;

  void patch_compiled(Compiled& c, int min_vertices);
  // The cells replace_cells touches: those removed or made, and the cells sharing a face with them.
  void mark_with_partners(const std::vector<int>& cells) {
    for (int j : cells) {
      changed.push_back(j);
      if (j >= static_cast<int>(loops.size())) continue;
      for (int o : loops[j].partner_cell)
        if (o >= 0) changed.push_back(o);
    }
  }

  // Walks cell j's darts as compile() does and records its loops (partners not yet linked);
  // every dart gets its loop index. Returns the first dart of each loop.
  std::vector<Dart> cache_cell(int j) {
    CellLoops& L = loops[j];
    L = CellLoops{};
    std::vector<Dart> firsts;
    const auto mark = map.get_new_mark();
    for (auto it = map.darts_of_cell<3>(cell_dart[j]).begin(), end = map.darts_of_cell<3>(cell_dart[j]).end();
         it != end; ++it) {
      Dart d0 = it;
      if (map.is_marked(d0, mark)) continue;
      const int k = L.size();
      Dart d = d0;
      do {
        map.mark(d, mark);
        map.info(d).loop = k;
        L.vtx.push_back(map.info(d).v);
        d = map.beta<1>(d);
      } while (d != d0);
      L.ptr.push_back(static_cast<int>(L.vtx.size()));
      L.kind.push_back(map.info(d0).kind);
      firsts.push_back(d0);
    }
    for (Dart d0 : firsts) {
      Dart d = d0;
      do {
        map.unmark(d, mark);
        d = map.beta<1>(d);
      } while (d != d0);
    }
    map.free_mark(mark);
    L.partner_cell.assign(firsts.size(), -1);
    L.partner_loop.assign(firsts.size(), -1);
    return firsts;
  }

  // Links cell j's loops (first darts `firsts`) with the loops 3-sewn to them, both ways.
  void link_cell(int j, const std::vector<Dart>& firsts) {
    for (std::size_t k = 0; k < firsts.size(); ++k) {
      if (map.is_free<3>(firsts[k])) continue;
      const DartInfo& o = map.info(map.beta<3>(firsts[k]));
      loops[j].partner_cell[k] = o.cell;
      loops[j].partner_loop[k] = o.loop;
      loops[o.cell].partner_cell[o.loop] = j;
      loops[o.cell].partner_loop[o.loop] = static_cast<int>(k);
    }
  }

  // Adds (+1) or removes (-1) cell j's loop edges from the edge counts; `touched` collects the keys.
  void count_edges(int j, int delta, std::vector<std::uint64_t>& touched) {
    const CellLoops& L = loops[j];
    for (int k = 0; k < L.size(); ++k) {
      const int b = L.ptr[k], n = L.ptr[k + 1] - b;
      for (int i = 0; i < n; ++i) {
        const std::uint64_t key = undirected_edge_key(L.vtx[b + i], L.vtx[b + (i + 1) % n]);
        edge_uses[key] += delta;
        touched.push_back(key);
      }
    }
  }

  // Brings edge_keys up to date with edge_uses for the keys `touched` (one merge, no sort of all).
  void update_edge_keys(std::vector<std::uint64_t>& touched) {
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    std::vector<std::uint64_t> added, gone;
    for (std::uint64_t key : touched) {
      auto it = edge_uses.find(key);
      const bool now = it != edge_uses.end() && it->second > 0;
      if (it != edge_uses.end() && it->second <= 0) edge_uses.erase(it);
      const bool before = std::binary_search(edge_keys.begin(), edge_keys.end(), key);
      if (now && !before) added.push_back(key);
      if (!now && before) gone.push_back(key);
    }
    if (added.empty() && gone.empty()) return;
    std::vector<std::uint64_t> out;
    out.reserve(edge_keys.size() + added.size());
    auto a = added.begin();
    auto g = gone.begin();
    for (std::uint64_t key : edge_keys) {
      while (a != added.end() && *a < key) out.push_back(*a++);
      if (g != gone.end() && *g == key) {
        ++g;
        continue;
      }
      out.push_back(key);
    }
    out.insert(out.end(), a, added.end());
    edge_keys = std::move(out);
  }

  // The steps of replace_cells (defined below it).
  void validate_new_cells(const std::vector<std::vector<std::vector<int>>>& add,
                          const std::vector<std::vector<FaceKind>>& add_kinds) const;
  void faces_opened_by_removal(const std::vector<int>& rem, std::vector<Dart>& newly_free,
                               std::vector<std::string>& removed_free);
  void check_sewing(const std::vector<int>& rem, const std::vector<Dart>& newly_free,
                    const std::vector<std::vector<std::vector<int>>>& add) const;
  void remove_cells(const std::vector<int>& rem, const std::vector<Dart>& newly_free,
                    const std::vector<std::string>& removed_free, std::vector<std::uint64_t>& touched);
  void add_cells(const std::vector<int>& idx, const std::vector<std::vector<std::vector<int>>>& add,
                 const std::vector<std::vector<FaceKind>>& add_kinds, std::vector<std::uint64_t>& touched);
  std::vector<std::pair<int, int>> fill_holes(const std::vector<int>& rem, std::size_t n_added);

  // The loop caches and edge keys of every cell, from the map (after build).
  void cache_all() {
    loops.assign(cell_dart.size(), CellLoops{});
    std::vector<std::vector<Dart>> firsts(cell_dart.size());
    for (std::size_t j = 0; j < cell_dart.size(); ++j) firsts[j] = cache_cell(static_cast<int>(j));
    for (std::size_t j = 0; j < cell_dart.size(); ++j) link_cell(static_cast<int>(j), firsts[j]);
    edge_uses.clear();
    edge_keys.clear();
    std::vector<std::uint64_t> touched;
    for (std::size_t j = 0; j < cell_dart.size(); ++j) count_edges(static_cast<int>(j), 1, touched);
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    edge_keys = std::move(touched);
  }

  static std::string face_key(const CMap& m, DartC d) { return face_key_of(m, d); }

  // Makes the faces of one cell and 2-sews them. Returns the first dart of each face.
  std::vector<Dart> make_cell(int cell, const std::vector<std::vector<int>>& cell_loops,
                              const std::vector<FaceKind>* kinds) {
    std::vector<Dart> firsts;
    firsts.reserve(cell_loops.size());
    std::unordered_map<std::uint64_t, Dart> directed;
    directed.reserve(cell_loops.size() * 6);
    for (std::size_t k = 0; k < cell_loops.size(); ++k) {
      const auto& loop = cell_loops[k];
      const int n = static_cast<int>(loop.size());
      Dart d0 = map.make_combinatorial_polygon(static_cast<unsigned>(n));
      firsts.push_back(d0);
      Dart d = d0;
      for (int i = 0; i < n; ++i, d = map.beta<1>(d)) {
        auto& info = map.info(d);
        info.v = loop[i];
        info.cell = cell;
        info.kind = kinds ? (*kinds)[k] : FaceKind::Unknown;
        const auto key = edge_key(loop[i], loop[(i + 1) % n]);
        if (!directed.emplace(key, d).second) {
          throw InvalidInput(source + ": cell " + std::to_string(cell) + ": edge " +
                             std::to_string(loop[i]) + "-" + std::to_string(loop[(i + 1) % n]) +
                             " is used twice in the same direction (faces not consistently "
                             "oriented, or the edge is non-manifold within the cell)");
        }
      }
    }
    for (auto& [key, d] : directed) {
      const auto [a, b] = edge_key_ends(key);
      auto it = directed.find(edge_key(b, a));
      if (it == directed.end()) {
        throw InvalidInput(source + ": cell " + std::to_string(cell) + " is not closed: edge " +
                           std::to_string(a) + "-" + std::to_string(b) +
                           " belongs to only one of its faces");
      }
      if (map.is_free<2>(d)) map.sew<2>(d, it->second);
    }
    return firsts;
  }

  // Collects the darts of one 3-cell.
  std::vector<Dart> darts_of(int cell) {
    std::vector<Dart> out;
    for (auto it = map.darts_of_cell<3>(cell_dart[cell]).begin(),
              end = map.darts_of_cell<3>(cell_dart[cell]).end();
         it != end; ++it)
      out.push_back(it);
    return out;
  }

  // 3-sews face dart `a` (origin v0, next v1) to the matching dart of the reversed loop at `b`.
  bool sew_faces(Dart a, Dart b) {
    const int v0 = map.info(a).v, v1 = map.info(map.beta<1>(a)).v;
    Dart d = b;
    do {
      if (map.info(d).v == v1 && map.info(map.beta<1>(d)).v == v0) {
        if (!map.is_sewable<3>(a, d)) return false;
        map.sew<3>(a, d);
        return true;
      }
      d = map.beta<1>(d);
    } while (d != b);
    return false;
  }

  static std::vector<int> loop_of(const CMap& m, DartC d0) { return loop_vertices(m, d0); }

  void sew_shared(const std::vector<std::pair<int, Dart>>& faces,
                  std::unordered_map<std::string, std::pair<int, Dart>>* open_index) {
    std::unordered_map<std::string, std::pair<int, Dart>> local;
    auto& index = open_index ? *open_index : local;
    for (const auto& [cell, d] : faces) {
      std::vector<int> key = loop_of(map, d);
      const std::vector<int> loop = key;
      std::sort(key.begin(), key.end());
      std::string k(reinterpret_cast<const char*>(key.data()), key.size() * sizeof(int));
      auto it = index.find(k);
      if (it == index.end()) {
        index.emplace(std::move(k), std::make_pair(cell, d));
        continue;
      }
      const int other = it->second.first;
      if (other == cell)
        throw InvalidInput(source + ": cell " + std::to_string(cell) + " has the face " +
                           loop_str(loop) + " twice (duplicate face)");
      if (other < 0)
        throw InvalidInput(source + ": face " + loop_str(loop) +
                           " is claimed by three or more cells (cell " + std::to_string(cell) +
                           " and two others)");
      if (!sew_faces(d, it->second.second))
        throw InvalidInput(source + ": the face " + loop_str(loop) + " shared by cells " +
                           std::to_string(other) + " and " + std::to_string(cell) +
                           " does not have opposite orientation in the two cells");
      it->second.first = -1;  // taken by two cells now
    }
  }
};

CellNetwork::CellNetwork() : impl_(std::make_unique<Impl>()) {}
CellNetwork::~CellNetwork() = default;
CellNetwork::CellNetwork(CellNetwork&&) noexcept = default;
CellNetwork& CellNetwork::operator=(CellNetwork&&) noexcept = default;
CellNetwork::CellNetwork(const CellNetwork& o) : impl_(std::make_unique<Impl>()) { *this = o; }
CellNetwork& CellNetwork::operator=(const CellNetwork& o) {
  if (this == &o) return *this;
  // Copying a CGAL map invalidates handles: rebuild from the other's polygon lists instead.
  const Compiled c = o.compile();
  *this = build(o.polygons(Positions::Zero(3, c.num_vertices)), o.impl_->source);
  return *this;
}

CellNetwork CellNetwork::build(const PolyTissue& t, const std::string& source) {
  CellNetwork net;
  Impl& I = *net.impl_;
  I.source = source;
  const int nv = static_cast<int>(t.points.size());
  if (t.cells.empty()) throw InvalidInput(source + ": the tissue has no cells");
  if (!t.kinds.empty() && t.kinds.size() != t.cells.size())
    throw InvalidInput(source + ": face kinds do not match the cells");
  for (std::size_t j = 0; j < t.cells.size(); ++j) {
    if (t.cells[j].size() < 4)
      throw InvalidInput(source + ": cell " + std::to_string(j) + " has " +
                         std::to_string(t.cells[j].size()) +
                         " faces; a closed polyhedron needs at least 4");
    for (const auto& loop : t.cells[j]) {
      if (loop.size() < 3)
        throw InvalidInput(source + ": cell " + std::to_string(j) + " has a degenerate face " +
                           loop_str(loop) + " with fewer than 3 vertices");
      std::vector<int> s = loop;
      std::sort(s.begin(), s.end());
      if (std::adjacent_find(s.begin(), s.end()) != s.end())
        throw InvalidInput(source + ": cell " + std::to_string(j) + " has a degenerate face " +
                           loop_str(loop) + " that repeats a vertex");
      for (int v : loop)
        if (v < 0 || v >= nv)
          throw InvalidInput(source + ": cell " + std::to_string(j) + " refers to vertex " +
                             std::to_string(v) + " of " + std::to_string(nv));
    }
  }
  std::vector<std::pair<int, Dart>> faces;
  I.cell_dart.resize(t.cells.size());
  for (std::size_t j = 0; j < t.cells.size(); ++j) {
    auto firsts = I.make_cell(static_cast<int>(j), t.cells[j], t.kinds.empty() ? nullptr : &t.kinds[j]);
    I.cell_dart[j] = firsts.front();
    for (Dart d : firsts) faces.emplace_back(static_cast<int>(j), d);
  }
  I.sew_shared(faces, nullptr);
  for (const auto& [cell, d] : faces)
    if (I.map.is_free<3>(d)) I.free_faces.emplace(Impl::face_key(I.map, d), d);
  I.cache_all();
  return net;
}

int CellNetwork::num_cells() const { return static_cast<int>(impl_->cell_dart.size()); }
std::size_t CellNetwork::num_darts() const { return impl_->map.number_of_darts(); }

std::array<std::size_t, 4> CellNetwork::cell_counts() const {
  const CMap& m = impl_->map;
  std::array<std::size_t, 4> n{};
  for (auto it = m.one_dart_per_cell<0>().begin(); it != m.one_dart_per_cell<0>().end(); ++it) ++n[0];
  for (auto it = m.one_dart_per_cell<1>().begin(); it != m.one_dart_per_cell<1>().end(); ++it) ++n[1];
  for (auto it = m.one_dart_per_cell<2>().begin(); it != m.one_dart_per_cell<2>().end(); ++it) ++n[2];
  for (auto it = m.one_dart_per_cell<3>().begin(); it != m.one_dart_per_cell<3>().end(); ++it) ++n[3];
  return n;
}

Compiled CellNetwork::compile() const {
  Compiled c;
  compile_into(c);
  return c;
}

void CellNetwork::compile_into(Compiled& c, int min_vertices) const {
  const Impl& I = *impl_;
  const int nc = num_cells();
  c.num_cells = nc;
  c.num_faces = 0;
  c.face_ptr.assign(1, 0);
  c.cell_ptr.assign(1, 0);
  c.face_vtx.clear();
  c.face_cell0.clear();
  c.face_cell1.clear();
  c.face_kind.clear();
  c.cell_face.clear();
  c.cell_face_sign.clear();
  // the face of each cell's loop k, at base[j] + k: owned (the first cell to meet it, as in
  // compile_from_map's walk) by the lower of its two cells
  std::vector<int> base(nc + 1, 0);
  for (int j = 0; j < nc; ++j) base[j + 1] = base[j] + I.loops[j].size();
  std::vector<int> face_of(base[nc], -1);
  int maxv = -1;
  for (int j = 0; j < nc; ++j) {
    const CellLoops& L = I.loops[j];
    for (int k = 0; k < L.size(); ++k) {
      const int o = L.partner_cell[k];
      if (o >= 0 && o < j) {
        const int f = face_of[base[o] + L.partner_loop[k]];
        c.face_cell1[f] = j;
        c.cell_face.push_back(f);
        c.cell_face_sign.push_back(-1);
        continue;
      }
      const int f = c.num_faces++;
      face_of[base[j] + k] = f;
      for (int q = L.ptr[k]; q < L.ptr[k + 1]; ++q) maxv = std::max(maxv, L.vtx[q]);
      c.face_vtx.insert(c.face_vtx.end(), L.vtx.begin() + L.ptr[k], L.vtx.begin() + L.ptr[k + 1]);
      c.face_ptr.push_back(static_cast<int>(c.face_vtx.size()));
      c.face_cell0.push_back(j);
      c.face_cell1.push_back(-1);
      c.face_kind.push_back(L.kind[k]);
      c.cell_face.push_back(f);
      c.cell_face_sign.push_back(1);
    }
    c.cell_ptr.push_back(static_cast<int>(c.cell_face.size()));
  }
  c.num_vertices = std::max(maxv + 1, min_vertices);
  finish_compiled(c, I.edge_keys);
}

void CellNetwork::update_compiled(Compiled& out, int min_vertices) {
  Impl& I = *impl_;
  const bool patchable = !I.changed_all && I.compiled == &out && out.num_cells == I.compiled_cells &&
                         out.num_faces == I.compiled_faces && out.face_vtx.size() == I.compiled_corners &&
                         num_cells() >= out.num_cells;
  if (patchable) {
    I.patch_compiled(out, min_vertices);
    ++I.patches;
  } else {
    compile_into(out, min_vertices);
  }
  I.changed.clear();
  I.changed_all = false;
  I.compiled = &out;
  I.compiled_cells = out.num_cells;
  I.compiled_faces = out.num_faces;
  I.compiled_corners = out.face_vtx.size();
}

long CellNetwork::patched_compiles() const { return impl_->patches; }

namespace {
// Empties the patch's output (keeping its buffers) for nc cells.
void start_patch(Compiled& n, int nc) {
  n.num_cells = nc;
  n.num_faces = 0;
  n.face_ptr.assign(1, 0);
  n.cell_ptr.assign(1, 0);
  n.cellv_ptr.assign(1, 0);
  for (auto* v : {&n.face_vtx, &n.face_cell0, &n.face_cell1, &n.cell_face, &n.cellv_idx}) v->clear();
  n.face_kind.clear();
  n.cell_face_sign.clear();
}

// The end of a patch: edges (from the kept keys), the vertex count, each cell's distinct
// vertices (copied for the unchanged cells, whose faces are the same; rebuilt for the changed
// ones, whose faces owned by later cells exist only now) and N_i (the old counts, minus the
// changed cells' old vertices, plus their new ones).
void finish_patched_vertices(Compiled& old, Compiled& n, const std::vector<char>& is_changed,
                             const std::vector<std::uint64_t>& edge_keys, int min_vertices) {
  const int nc = n.num_cells, nc_old = old.num_cells;
  finish_edges(n, edge_keys);
  const int maxv = n.edge_b.empty() ? -1 : *std::max_element(n.edge_b.begin(), n.edge_b.end());
  n.num_vertices = std::max(maxv + 1, min_vertices);
  n.vertex_cell_count = std::move(old.vertex_cell_count);
  n.vertex_cell_count.resize(std::max<std::size_t>(n.vertex_cell_count.size(), n.num_vertices), 0);
  for (int c = 0; c < nc_old; ++c)
    if (is_changed[c])
      for (int q = old.cellv_ptr[c]; q < old.cellv_ptr[c + 1]; ++q) --n.vertex_cell_count[old.cellv_idx[q]];
  std::vector<int> stamp(n.num_vertices, -1);
  for (int c = 0; c < nc; ++c) {
    if (is_changed[c]) {
      const std::size_t b = n.cellv_idx.size();
      append_cell_vertices(n, c, stamp);
      for (std::size_t q = b; q < n.cellv_idx.size(); ++q) ++n.vertex_cell_count[n.cellv_idx[q]];
    } else {  // a run of unchanged cells: their vertex lists as before
      int e = c;
      while (e < nc && !is_changed[e]) ++e;
      const int dv = static_cast<int>(n.cellv_idx.size()) - old.cellv_ptr[c];
      n.cellv_idx.insert(n.cellv_idx.end(), old.cellv_idx.begin() + old.cellv_ptr[c],
                         old.cellv_idx.begin() + old.cellv_ptr[e]);
      for (int i = c; i < e - 1; ++i) n.cellv_ptr.push_back(old.cellv_ptr[i + 1] + dv);
      c = e - 1;
    }
    n.cellv_ptr.push_back(static_cast<int>(n.cellv_idx.size()));
  }
  n.vertex_cell_count.resize(n.num_vertices);
}

}  // namespace

// The patch: old = the compiled form before the changes, n = the one being built. A cell not
// in `changed` has the same loops and the same partners as before, so its faces (those it owns:
// no partner or a higher one) are the same, in the same order, only shifted; its rows are
// copied block-wise and its face references renumbered. A changed cell is compiled from its
// loops as compile_into does.
void CellNetwork::Impl::patch_compiled(Compiled& old, int min_vertices) {
  const int nc = static_cast<int>(cell_dart.size()), nc_old = old.num_cells;
  std::sort(changed.begin(), changed.end());
  changed.erase(std::unique(changed.begin(), changed.end()), changed.end());
  std::vector<char> is_changed(nc, 0);
  for (int j : changed) is_changed[j] = 1;
  for (int j = nc_old; j < nc; ++j) is_changed[j] = 1;
  // the first face each old cell owns (face_cell0 is non-decreasing)
  auto old_first_face = [&old](int j) {
    return static_cast<int>(std::lower_bound(old.face_cell0.begin(), old.face_cell0.end(), j) -
                            old.face_cell0.begin());
  };
  Compiled& n = scratch;
  start_patch(n, nc);
  std::vector<int> shift(nc, 0);  // unchanged cell: new face number - old, for the faces it owns
  std::vector<int> loop_face;     // changed cell: the face of each loop, from loop_base[j]
  std::unordered_map<int, int> loop_base;
  auto face_of_loop = [&](int o, int k) {  // o < the cell asking: already numbered
    if (is_changed[o]) return loop_face[loop_base.at(o) + k];
    return old.cell_face[old.cell_ptr[o] + k] + shift[o];
  };
  int j = 0;
  while (j < nc) {
    if (!is_changed[j]) {  // a run [j, e) of unchanged cells: blocks copied
      int e = j;
      while (e < nc && !is_changed[e]) ++e;
      const int f0 = old_first_face(j), f1 = old_first_face(e);
      const int df = n.num_faces - f0, dq = static_cast<int>(n.face_vtx.size()) - old.face_ptr[f0];
      for (int f = f0; f < f1; ++f) n.face_ptr.push_back(old.face_ptr[f + 1] + dq);
      n.face_vtx.insert(n.face_vtx.end(), old.face_vtx.begin() + old.face_ptr[f0],
                        old.face_vtx.begin() + old.face_ptr[f1]);
      n.face_cell0.insert(n.face_cell0.end(), old.face_cell0.begin() + f0, old.face_cell0.begin() + f1);
      n.face_cell1.insert(n.face_cell1.end(), old.face_cell1.begin() + f0, old.face_cell1.begin() + f1);
      n.face_kind.insert(n.face_kind.end(), old.face_kind.begin() + f0, old.face_kind.begin() + f1);
      n.num_faces += f1 - f0;
      for (int i = j; i < e; ++i) {
        shift[i] = df;
        // From the old compiled form where it decides (sequential reads; the cell's own loops,
        // one heap block each, only where it does not): an unchanged cell has the same faces in
        // the same order; a face it owned stays owned (its partner keeps a higher index or is a
        // new cell); a face owned by an unchanged cell o < i is still o's, now f + shift[o].
        const int ob = old.cell_ptr[i];
        for (int p = ob; p < old.cell_ptr[i + 1]; ++p) {
          const int f = old.cell_face[p];
          if (old.cell_face_sign[p] > 0) {
            n.cell_face.push_back(f + df);
            n.cell_face_sign.push_back(1);
            continue;
          }
          if (const int o = old.face_cell0[f]; !is_changed[o]) {
            n.cell_face.push_back(f + shift[o]);
            n.cell_face_sign.push_back(-1);
            continue;
          }
          const CellLoops& L = loops[i];  // the owner changed: its loops give the face
          const int k = p - ob;
          const int o = L.partner_cell[k];
          const bool owned = !(o >= 0 && o < i);
          n.cell_face.push_back(owned ? f + df : face_of_loop(o, L.partner_loop[k]));
          n.cell_face_sign.push_back(owned ? 1 : -1);
        }
        n.cell_ptr.push_back(static_cast<int>(n.cell_face.size()));
      }
      j = e;
      continue;
    }
    const CellLoops& L = loops[j];  // a changed cell: as compile_into
    loop_base[j] = static_cast<int>(loop_face.size());
    for (int k = 0; k < L.size(); ++k) {
      const int o = L.partner_cell[k];
      if (o >= 0 && o < j) {
        const int f = face_of_loop(o, L.partner_loop[k]);
        n.face_cell1[f] = j;
        loop_face.push_back(f);
        n.cell_face.push_back(f);
        n.cell_face_sign.push_back(-1);
        continue;
      }
      const int f = n.num_faces++;
      loop_face.push_back(f);
      n.face_vtx.insert(n.face_vtx.end(), L.vtx.begin() + L.ptr[k], L.vtx.begin() + L.ptr[k + 1]);
      n.face_ptr.push_back(static_cast<int>(n.face_vtx.size()));
      n.face_cell0.push_back(j);
      n.face_cell1.push_back(o);  // the higher partner, or -1 on the surface
      n.face_kind.push_back(L.kind[k]);
      n.cell_face.push_back(f);
      n.cell_face_sign.push_back(1);
    }
    n.cell_ptr.push_back(static_cast<int>(n.cell_face.size()));
    ++j;
  }
  finish_patched_vertices(old, n, is_changed, edge_keys, min_vertices);
  std::swap(old, n);
}

Compiled CellNetwork::compile_from_map() const {
  const CMap& m = impl_->map;
  Compiled c;
  c.num_cells = num_cells();
  int maxv = -1;
  c.face_ptr.push_back(0);
  c.cell_ptr.push_back(0);
  const auto mark = m.get_new_mark();
  std::unordered_map<const void*, int> partner_face;  // dart of a not-yet-visited loop -> face
  partner_face.reserve(m.number_of_darts() / 4);
  for (int j = 0; j < c.num_cells; ++j) {
    for (auto it = m.darts_of_cell<3>(impl_->cell_dart[j]).begin(),
              end = m.darts_of_cell<3>(impl_->cell_dart[j]).end();
         it != end; ++it) {
      DartC d0 = it;
      if (m.is_marked(d0, mark)) continue;
      // walk the loop once: mark it, look for a face number left by the partner cell
      int f = -1;
      DartC d = d0;
      do {
        m.mark(d, mark);
        if (f < 0) {
          auto pf = partner_face.find(&*d);
          if (pf != partner_face.end()) f = pf->second;
        }
        d = m.beta<1>(d);
      } while (d != d0);
      if (f >= 0) {
        c.face_cell1[f] = j;
        c.cell_face.push_back(f);
        c.cell_face_sign.push_back(-1);
        continue;
      }
      f = c.num_faces++;
      d = d0;
      do {
        c.face_vtx.push_back(m.info(d).v);
        maxv = std::max(maxv, m.info(d).v);
        d = m.beta<1>(d);
      } while (d != d0);
      c.face_ptr.push_back(static_cast<int>(c.face_vtx.size()));
      c.face_cell0.push_back(j);
      c.face_cell1.push_back(-1);
      c.face_kind.push_back(m.info(d0).kind);
      c.cell_face.push_back(f);
      c.cell_face_sign.push_back(1);
      if (!m.is_free<3>(d0)) partner_face.emplace(&*m.beta<3>(d0), f);
    }
    c.cell_ptr.push_back(static_cast<int>(c.cell_face.size()));
  }
  m.free_mark(mark);
  c.num_vertices = maxv + 1;
  finish_compiled(c);
  return c;
}

PolyTissue CellNetwork::polygons(const Positions& X) const {
  const Compiled c = compile();
  PolyTissue t;
  t.points.resize(X.cols());
  for (int v = 0; v < X.cols(); ++v) t.points[v] = X.col(v);
  t.cells.resize(c.num_cells);
  t.kinds.resize(c.num_cells);
  for (int j = 0; j < c.num_cells; ++j)
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const int f = c.cell_face[p];
      std::vector<int> l(c.face_vtx.begin() + c.face_ptr[f], c.face_vtx.begin() + c.face_ptr[f + 1]);
      if (c.cell_face_sign[p] < 0) std::reverse(l.begin(), l.end());
      t.cells[j].push_back(std::move(l));
      t.kinds[j].push_back(c.face_kind[f]);
    }
  return t;
}

// replace_cells, step 1: the new cells are refused before the map is touched (the topology
// operations rely on a refused call leaving it intact to undo cleanly).
void CellNetwork::Impl::validate_new_cells(const std::vector<std::vector<std::vector<int>>>& add,
                                           const std::vector<std::vector<FaceKind>>& add_kinds) const {
  if (!add_kinds.empty() && add_kinds.size() != add.size())
    throw InvalidInput(source + ": replace_cells: face kinds do not match the new cells");
  for (std::size_t k = 0; k < add.size(); ++k) {
    const std::string who = source + ": replace_cells: new cell " + std::to_string(k);
    if (add[k].size() < 4) throw InvalidInput(who + " has fewer than 4 faces");
    if (!add_kinds.empty() && add_kinds[k].size() != add[k].size())
      throw InvalidInput(who + ": face kinds do not match its faces");
    std::unordered_map<std::uint64_t, int> directed;
    for (const auto& loop : add[k]) {
      if (loop.size() < 3) throw InvalidInput(who + " has a face " + loop_str(loop) + " with fewer than 3 vertices");
      std::vector<int> s = loop;
      std::sort(s.begin(), s.end());
      if (s.front() < 0 || std::adjacent_find(s.begin(), s.end()) != s.end())
        throw InvalidInput(who + " has a degenerate face " + loop_str(loop));
      for (std::size_t i = 0; i < loop.size(); ++i)
        if (!directed.emplace(edge_key(loop[i], loop[(i + 1) % loop.size()]), 1).second)
          throw InvalidInput(who + ": edge used twice in the same direction");
    }
    for (const auto& [key, one] : directed)
      if (!directed.count(reversed_edge_key(key))) throw InvalidInput(who + " is not closed");
  }
}

// Step 2: the faces that will be open once the cells `rem` (sorted) are removed: the
// neighbours' faces that face them; and the keys of the removed cells' own free faces.
void CellNetwork::Impl::faces_opened_by_removal(const std::vector<int>& rem, std::vector<Dart>& newly_free,
                                                std::vector<std::string>& removed_free) {
  const auto mark = map.get_new_mark();
  for (int c : rem)
    for (Dart d0 : darts_of(c)) {
      if (map.is_marked(d0, mark)) continue;
      Dart d = d0;
      do {
        map.mark(d, mark);
        d = map.beta<1>(d);
      } while (d != d0);
      if (map.is_free<3>(d0)) {
        removed_free.push_back(face_key(map, d0));
      } else {
        Dart p = map.beta<3>(d0);
        if (!std::binary_search(rem.begin(), rem.end(), map.info(p).cell)) newly_free.push_back(p);
      }
    }
  for (int c : rem)
    for (Dart d : darts_of(c)) map.unmark(d, mark);
  map.free_mark(mark);
}

// Step 3: before anything changes, a face is shared by at most two cells, and two cells
// sharing it see it with opposite orientations.
void CellNetwork::Impl::check_sewing(const std::vector<int>& rem, const std::vector<Dart>& newly_free,
                                     const std::vector<std::vector<std::vector<int>>>& add) const {
  auto key_of = [](std::vector<int> l) {
    std::sort(l.begin(), l.end());
    return std::string(reinterpret_cast<const char*>(l.data()), l.size() * sizeof(int));
  };
  std::unordered_map<std::string, std::vector<std::vector<int>>> claims;
  for (Dart p : newly_free) claims[face_key(map, p)].push_back(loop_of(map, p));
  std::vector<std::string> new_keys;
  for (const auto& cell : add)
    for (const auto& loop : cell) new_keys.push_back(key_of(loop));
  for (const auto& k : new_keys) {
    if (claims.count(k)) continue;
    auto it = free_faces.find(k);
    if (it != free_faces.end() && !std::binary_search(rem.begin(), rem.end(), map.info(it->second).cell))
      claims[k].push_back(loop_of(map, it->second));
  }
  std::size_t q = 0;
  for (const auto& cell : add)
    for (const auto& loop : cell) claims[new_keys[q++]].push_back(loop);
  for (const auto& [k, loops_k] : claims) {
    if (loops_k.size() > 2)
      throw InvalidInput(source + ": replace_cells: the face " + loop_str(loops_k.back()) +
                         " would be claimed by three or more cells");
    if (loops_k.size() == 2) {
      const auto& A = loops_k[0];
      const auto& B = loops_k[1];
      bool opposite = false;
      for (std::size_t i = 0; i < B.size() && A.size() == B.size(); ++i)
        if (B[i] == A[1] && B[(i + 1) % B.size()] == A[0]) opposite = true;
      if (!opposite)
        throw InvalidInput(source + ": replace_cells: the face " + loop_str(A) +
                           " does not have opposite orientations in its two cells");
    }
  }
}

// Step 4: erases the cells `rem` from the map, the free-face index and the loop caches (their
// edges leave the counts, keys into `touched`; their neighbours' loops open).
void CellNetwork::Impl::remove_cells(const std::vector<int>& rem, const std::vector<Dart>& newly_free,
                                     const std::vector<std::string>& removed_free,
                                     std::vector<std::uint64_t>& touched) {
  for (int c : rem) {
    count_edges(c, -1, touched);
    const CellLoops& L = loops[c];
    for (int k = 0; k < L.size(); ++k) {
      const int o = L.partner_cell[k];
      if (o < 0 || std::binary_search(rem.begin(), rem.end(), o)) continue;
      loops[o].partner_cell[L.partner_loop[k]] = -1;
      loops[o].partner_loop[L.partner_loop[k]] = -1;
    }
    loops[c] = CellLoops{};
  }
  for (const auto& k : removed_free) free_faces.erase(k);
  for (int c : rem) {
    for (Dart d : darts_of(c))
      if (!map.is_free<3>(d)) map.unsew<3>(d);
    for (Dart d : darts_of(c)) map.erase_dart(d);
    cell_dart[c] = nullptr;
  }
  for (Dart p : newly_free) free_faces[face_key(map, p)] = p;
}

// Step 5: makes the new cells at `idx`, sews them to each other and to the open faces of the
// remaining cells, and brings the free-face index and the loop caches up to date.
void CellNetwork::Impl::add_cells(const std::vector<int>& idx, const std::vector<std::vector<std::vector<int>>>& add,
                                  const std::vector<std::vector<FaceKind>>& add_kinds,
                                  std::vector<std::uint64_t>& touched) {
  // open faces of the remaining cells that a new face may match, from the persistent index
  std::unordered_map<std::string, std::pair<int, Dart>> open;
  for (const auto& cell : add)
    for (const auto& loop : cell) {
      std::vector<int> key = loop;
      std::sort(key.begin(), key.end());
      std::string k(reinterpret_cast<const char*>(key.data()), key.size() * sizeof(int));
      auto it = free_faces.find(k);
      if (it != free_faces.end()) open.emplace(std::move(k), std::make_pair(map.info(it->second).cell, it->second));
    }
  std::vector<std::pair<int, Dart>> faces;
  for (std::size_t k = 0; k < add.size(); ++k) {
    auto firsts = make_cell(idx[k], add[k], add_kinds.empty() ? nullptr : &add_kinds[k]);
    cell_dart[idx[k]] = firsts.front();
    for (Dart d : firsts) faces.emplace_back(idx[k], d);
  }
  sew_shared(faces, &open);
  for (const auto& [cell, d] : faces) {
    if (map.is_free<3>(d)) free_faces[face_key(map, d)] = d;
    else free_faces.erase(face_key(map, d));  // it closed an old surface face (or a new one)
  }
  std::vector<std::vector<Dart>> firsts(add.size());
  for (std::size_t k = 0; k < add.size(); ++k) firsts[k] = cache_cell(idx[k]);
  for (std::size_t k = 0; k < add.size(); ++k) link_cell(idx[k], firsts[k]);
  for (std::size_t k = 0; k < add.size(); ++k) count_edges(idx[k], 1, touched);
}

// Step 6: when fewer cells were added than removed, the highest cells move into the holes
// rem[n_added ..]. Returns the moves (old index -> new index).
std::vector<std::pair<int, int>> CellNetwork::Impl::fill_holes(const std::vector<int>& rem, std::size_t n_added) {
  std::vector<std::pair<int, int>> moves;
  for (std::size_t k = n_added; k < rem.size(); ++k) {
    const int hole = rem[k];
    int last = static_cast<int>(cell_dart.size()) - 1;
    while (last >= 0 && cell_dart[last] == nullptr) {
      cell_dart.pop_back();
      --last;
    }
    if (hole < last) {
      for (Dart d : darts_of(last)) map.info(d).cell = hole;
      cell_dart[hole] = cell_dart[last];
      loops[hole] = std::move(loops[last]);
      const CellLoops& L = loops[hole];
      for (int q = 0; q < L.size(); ++q)
        if (L.partner_cell[q] >= 0) loops[L.partner_cell[q]].partner_cell[L.partner_loop[q]] = hole;
      cell_dart.pop_back();
      moves.emplace_back(last, hole);
    }
  }
  while (!cell_dart.empty() && cell_dart.back() == nullptr) cell_dart.pop_back();
  loops.resize(cell_dart.size());
  return moves;
}

std::vector<std::pair<int, int>> CellNetwork::replace_cells(
    const std::vector<int>& remove, const std::vector<std::vector<std::vector<int>>>& add,
    const std::vector<std::vector<FaceKind>>& add_kinds) {
  Impl& I = *impl_;
  std::vector<int> rem = remove;
  std::sort(rem.begin(), rem.end());
  rem.erase(std::unique(rem.begin(), rem.end()), rem.end());
  for (int c : rem)
    if (c < 0 || c >= num_cells()) throw InvalidInput(I.source + ": no cell " + std::to_string(c));
  I.validate_new_cells(add, add_kinds);
  std::vector<Dart> newly_free;
  std::vector<std::string> removed_free;
  I.faces_opened_by_removal(rem, newly_free, removed_free);
  I.check_sewing(rem, newly_free, add);
  std::vector<std::uint64_t> touched;  // edge keys whose counts change
  I.mark_with_partners(rem);
  I.remove_cells(rem, newly_free, removed_free, touched);
  // indices for the new cells: the removed ones in order, then new ones at the end
  std::vector<int> idx;
  for (std::size_t k = 0; k < add.size(); ++k)
    idx.push_back(k < rem.size() ? rem[k] : static_cast<int>(I.cell_dart.size() + (k - rem.size())));
  if (add.size() > rem.size()) I.cell_dart.resize(I.cell_dart.size() + add.size() - rem.size(), nullptr);
  I.loops.resize(I.cell_dart.size());
  I.add_cells(idx, add, add_kinds, touched);
  I.mark_with_partners(idx);
  std::vector<std::pair<int, int>> moves = I.fill_holes(rem, add.size());
  if (!moves.empty() || add.size() < rem.size()) I.changed_all = true;
  I.update_edge_keys(touched);
  return moves;
}

namespace {
// One volume of the map (the darts of the 3-cell at `it`, carrying cell index c): one cell
// index throughout, sewn darts agreeing on their vertex, and Euler characteristic 2 from its
// own vertices, edges and faces.
void check_volume(const CMap& m, DartC it, int c, MapReport& r) {
  std::vector<int> verts;  // sorted and made unique below (sets cost a malloc per element)
  std::vector<std::pair<int, int>> edges;
  std::size_t loops = 0, darts = 0;
  const auto mark = m.get_new_mark();
  for (auto d = m.darts_of_cell<3>(it).begin(); d != m.darts_of_cell<3>(it).end(); ++d) {
    ++darts;
    if (m.info(d).cell != c)
      r.problems.push_back("cell " + std::to_string(c) + ": mixed cell indices in one volume");
    const int a = m.info(d).v, b = m.info(m.beta<1>(d)).v;
    verts.push_back(a);
    edges.emplace_back(std::min(a, b), std::max(a, b));
    if (!m.is_marked(d, mark)) {
      ++loops;
      DartC e = d;
      do {
        m.mark(e, mark);
        e = m.beta<1>(e);
      } while (e != DartC(d));
    }
    if (!m.is_free<2>(d) && m.info(m.beta<2>(d)).v != b)
      r.problems.push_back("cell " + std::to_string(c) + ": 2-sewn darts disagree on a vertex");
    if (!m.is_free<3>(d) && m.info(m.beta<3>(d)).v != b)
      r.problems.push_back("cell " + std::to_string(c) + ": 3-sewn darts disagree on a vertex");
  }
  for (auto d = m.darts_of_cell<3>(it).begin(); d != m.darts_of_cell<3>(it).end(); ++d) m.unmark(d, mark);
  m.free_mark(mark);
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const long chi =
      static_cast<long>(verts.size()) - static_cast<long>(edges.size()) + static_cast<long>(loops);
  if (chi != 2)
    r.problems.push_back("cell " + std::to_string(c) + " has Euler characteristic " + std::to_string(chi) +
                         " (V-E+F over " + std::to_string(darts) + " darts), not 2");
}
}  // namespace


MapReport CellNetwork::check() const {
  const CMap& m = impl_->map;
  MapReport r;
  r.cgal_valid = m.is_valid();
  if (!r.cgal_valid) r.problems.push_back("CGAL is_valid() failed");
  // every dart 2-sewn (closed cells), dart cell index consistent within each 3-orbit
  std::size_t open_darts = 0;
  for (auto it = m.darts().begin(); it != m.darts().end(); ++it)
    if (m.is_free<2>(it)) ++open_darts;
  if (open_darts) r.problems.push_back(std::to_string(open_darts) + " darts are 2-free (open cells)");
  std::vector<int> orbits_of_cell(num_cells(), 0);
  for (auto it = m.one_dart_per_cell<3>().begin(); it != m.one_dart_per_cell<3>().end(); ++it) {
    const int c = m.info(it).cell;
    if (c < 0 || c >= num_cells()) {
      r.problems.push_back("a volume carries no valid cell index");
      continue;
    }
    ++orbits_of_cell[c];
    check_volume(m, it, c, r);
  }
  for (int c = 0; c < num_cells(); ++c)
    if (orbits_of_cell[c] != 1)
      r.problems.push_back("cell " + std::to_string(c) + " is made of " + std::to_string(orbits_of_cell[c]) +
                           " disconnected volumes");
  check_free_face_index(m, impl_->free_faces, r);
  // the per-cell loop caches behind compile() agree with a walk over the map
  if (r.problems.empty() && !same_compiled(compile(), compile_from_map()))
    r.problems.push_back("the compiled form from the per-cell loop caches differs from a walk over the map");
  if (r.problems.size() > 50) {
    const auto n = r.problems.size();
    r.problems.resize(50);
    r.problems.push_back("... and " + std::to_string(n - 50) + " more problems");
  }
  return r;
}

}  // namespace tv
