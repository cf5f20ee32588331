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
  FaceKind kind = FaceKind::Unknown;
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

}  // namespace

struct CellNetwork::Impl {
  CMap map;
  std::vector<Dart> cell_dart;  // one dart of each 3-cell, by cell index
  std::string source = "tissue";
  // Every 3-free face (tissue surface), by its sorted vertex ids: kept up to date by build and
  // replace_cells so that a topology change costs O(patch), not a scan of the whole map.
  std::unordered_map<std::string, Dart> free_faces;

  static std::string face_key(const CMap& m, DartC d) {
    std::vector<int> key = loop_of(m, d);
    std::sort(key.begin(), key.end());
    return std::string(reinterpret_cast<const char*>(key.data()), key.size() * sizeof(int));
  }

  // Makes the faces of one cell and 2-sews them. Returns the first dart of each face.
  std::vector<Dart> make_cell(int cell, const std::vector<std::vector<int>>& loops,
                              const std::vector<FaceKind>* kinds) {
    std::vector<Dart> firsts;
    firsts.reserve(loops.size());
    std::unordered_map<std::uint64_t, Dart> directed;
    directed.reserve(loops.size() * 6);
    for (std::size_t k = 0; k < loops.size(); ++k) {
      const auto& loop = loops[k];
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

  // Appends to r the ways the free-face index disagrees with the map (CellNetwork::check).
  void check_free_face_index(MapReport& r) const;

  static std::vector<int> loop_of(const CMap& m, DartC d0) {
    std::vector<int> l;
    DartC d = d0;
    do {
      l.push_back(m.info(d).v);
      d = m.beta<1>(d);
    } while (d != d0);
    return l;
  }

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

std::vector<std::pair<int, int>> CellNetwork::replace_cells(
    const std::vector<int>& remove, const std::vector<std::vector<std::vector<int>>>& add,
    const std::vector<std::vector<FaceKind>>& add_kinds) {
  Impl& I = *impl_;
  CMap& m = I.map;
  std::vector<int> rem = remove;
  std::sort(rem.begin(), rem.end());
  rem.erase(std::unique(rem.begin(), rem.end()), rem.end());
  for (int c : rem)
    if (c < 0 || c >= num_cells()) throw InvalidInput(I.source + ": no cell " + std::to_string(c));
  // Validate the new cells before touching the map, so that a refused call leaves it intact
  // (the topology operations rely on this to undo cleanly).
  if (!add_kinds.empty() && add_kinds.size() != add.size())
    throw InvalidInput(I.source + ": replace_cells: face kinds do not match the new cells");
  for (std::size_t k = 0; k < add.size(); ++k) {
    const std::string who = I.source + ": replace_cells: new cell " + std::to_string(k);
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
      if (!directed.count(reversed_edge_key(key)))
        throw InvalidInput(who + " is not closed");
  }
  // Faces that will be open once the cells are removed: the neighbours' faces that face them
  // (and the index's free faces of the remaining cells). The removed cells' own free faces
  // leave the index.
  std::vector<Dart> newly_free;
  std::vector<std::string> removed_free;
  {
    const auto mark = m.get_new_mark();
    for (int c : rem)
      for (Dart d0 : I.darts_of(c)) {
        if (m.is_marked(d0, mark)) continue;
        Dart d = d0;
        do {
          m.mark(d, mark);
          d = m.beta<1>(d);
        } while (d != d0);
        if (m.is_free<3>(d0)) {
          removed_free.push_back(Impl::face_key(m, d0));
        } else {
          Dart p = m.beta<3>(d0);
          if (!std::binary_search(rem.begin(), rem.end(), m.info(p).cell)) newly_free.push_back(p);
        }
      }
    for (int c : rem)
      for (Dart d : I.darts_of(c)) m.unmark(d, mark);
    m.free_mark(mark);
  }
  // Check the sewing before anything changes: a face is shared by at most two cells, and two
  // cells sharing it see it with opposite orientations.
  {
    auto key_of = [](std::vector<int> l) {
      std::sort(l.begin(), l.end());
      return std::string(reinterpret_cast<const char*>(l.data()), l.size() * sizeof(int));
    };
    std::unordered_map<std::string, std::vector<std::vector<int>>> claims;
    for (Dart p : newly_free) claims[Impl::face_key(m, p)].push_back(Impl::loop_of(m, p));
    std::vector<std::string> new_keys;
    for (const auto& cell : add)
      for (const auto& loop : cell) new_keys.push_back(key_of(loop));
    for (const auto& k : new_keys) {
      if (claims.count(k)) continue;
      auto it = I.free_faces.find(k);
      if (it != I.free_faces.end() && !std::binary_search(rem.begin(), rem.end(), m.info(it->second).cell))
        claims[k].push_back(Impl::loop_of(m, it->second));
    }
    std::size_t q = 0;
    for (const auto& cell : add)
      for (const auto& loop : cell) claims[new_keys[q++]].push_back(loop);
    for (const auto& [k, loops] : claims) {
      if (loops.size() > 2)
        throw InvalidInput(I.source + ": replace_cells: the face " + loop_str(loops.back()) +
                           " would be claimed by three or more cells");
      if (loops.size() == 2) {
        const auto& A = loops[0];
        const auto& B = loops[1];
        bool opposite = false;
        for (std::size_t i = 0; i < B.size() && A.size() == B.size(); ++i)
          if (B[i] == A[1] && B[(i + 1) % B.size()] == A[0]) opposite = true;
        if (!opposite)
          throw InvalidInput(I.source + ": replace_cells: the face " + loop_str(A) +
                             " does not have opposite orientations in its two cells");
      }
    }
  }
  for (const auto& k : removed_free) I.free_faces.erase(k);
  for (int c : rem) {
    for (Dart d : I.darts_of(c))
      if (!m.is_free<3>(d)) m.unsew<3>(d);
    for (Dart d : I.darts_of(c)) m.erase_dart(d);
    I.cell_dart[c] = nullptr;
  }
  for (Dart p : newly_free) I.free_faces[Impl::face_key(m, p)] = p;
  // indices for the new cells
  std::vector<int> idx;
  for (std::size_t k = 0; k < add.size(); ++k)
    idx.push_back(k < rem.size() ? rem[k] : static_cast<int>(I.cell_dart.size() + (k - rem.size())));
  if (add.size() > rem.size()) I.cell_dart.resize(I.cell_dart.size() + add.size() - rem.size(), nullptr);
  // open faces of the remaining cells that a new face may match, from the persistent index
  std::unordered_map<std::string, std::pair<int, Dart>> open;
  for (const auto& cell : add)
    for (const auto& loop : cell) {
      std::vector<int> key = loop;
      std::sort(key.begin(), key.end());
      std::string k(reinterpret_cast<const char*>(key.data()), key.size() * sizeof(int));
      auto it = I.free_faces.find(k);
      if (it != I.free_faces.end()) open.emplace(std::move(k), std::make_pair(m.info(it->second).cell, it->second));
    }
  std::vector<std::pair<int, Dart>> faces;
  for (std::size_t k = 0; k < add.size(); ++k) {
    auto firsts = I.make_cell(idx[k], add[k], add_kinds.empty() ? nullptr : &add_kinds[k]);
    I.cell_dart[idx[k]] = firsts.front();
    for (Dart d : firsts) faces.emplace_back(idx[k], d);
  }
  I.sew_shared(faces, &open);
  for (const auto& [cell, d] : faces) {
    if (m.is_free<3>(d)) I.free_faces[Impl::face_key(m, d)] = d;
    else I.free_faces.erase(Impl::face_key(m, d));  // it closed an old surface face (or a new one)
  }
  // fill holes left when fewer cells were added than removed
  std::vector<std::pair<int, int>> moves;
  for (std::size_t k = add.size(); k < rem.size(); ++k) {
    const int hole = rem[k];
    int last = static_cast<int>(I.cell_dart.size()) - 1;
    while (last >= 0 && I.cell_dart[last] == nullptr) {
      I.cell_dart.pop_back();
      --last;
    }
    if (hole < last) {
      for (Dart d : I.darts_of(last)) m.info(d).cell = hole;
      I.cell_dart[hole] = I.cell_dart[last];
      I.cell_dart.pop_back();
      moves.emplace_back(last, hole);
    }
  }
  while (!I.cell_dart.empty() && I.cell_dart.back() == nullptr) I.cell_dart.pop_back();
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

// The persistent index of free faces matches the map.
void CellNetwork::Impl::check_free_face_index(MapReport& r) const {
  const CMap& m = map;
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
      auto f = free_faces.find(face_key(m, it));
      if (f == free_faces.end()) r.problems.push_back("free-face index misses a surface face");
    }
  }
  m.free_mark(mark);  // (CGAL unmarks all darts when a mark is freed)
  if (free_loops != free_faces.size())
    r.problems.push_back("free-face index holds " + std::to_string(free_faces.size()) +
                         " faces, the map has " + std::to_string(free_loops));
  for (const auto& [k, d] : free_faces)
    if (!m.is_free<3>(d) || face_key(m, d) != k) {
      r.problems.push_back("free-face index entry is stale");
      break;
    }
}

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
  impl_->check_free_face_index(r);
  if (r.problems.size() > 50) {
    const auto n = r.problems.size();
    r.problems.resize(50);
    r.problems.push_back("... and " + std::to_string(n - 50) + " more problems");
  }
  return r;
}

}  // namespace tv
