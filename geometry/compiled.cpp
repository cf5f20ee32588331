#include "geometry/compiled.h"

#include "geometry/edge_key.h"

#include <algorithm>
#include <map>
#include <tuple>
#include <unordered_map>

namespace tv {

void append_cell_vertices(Compiled& c, int j, std::vector<int>& stamp) {
  for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
    const int f = c.cell_face[p];
    for (int q = c.face_ptr[f]; q < c.face_ptr[f + 1]; ++q) {
      const int v = c.face_vtx[q];
      if (stamp[v] != j) {
        stamp[v] = j;
        c.cellv_idx.push_back(v);
      }
    }
  }
}

namespace {

// Cell -> distinct vertices (first occurrence over the cell's faces in order) and N_i.
void finish_cell_vertices(Compiled& c) {
  const int nc = c.num_cells, nv = c.num_vertices;
  c.cellv_ptr.assign(nc + 1, 0);
  c.cellv_idx.clear();
  c.vertex_cell_count.assign(nv, 0);
  std::vector<int> stamp(nv, -1);
  for (int j = 0; j < nc; ++j) {
    const std::size_t b = c.cellv_idx.size();
    append_cell_vertices(c, j, stamp);
    for (std::size_t q = b; q < c.cellv_idx.size(); ++q) ++c.vertex_cell_count[c.cellv_idx[q]];
    c.cellv_ptr[j + 1] = static_cast<int>(c.cellv_idx.size());
  }
}

void finish_edges_and_interior(Compiled& c, const std::vector<std::uint64_t>& keys) {
  c.edge_a.resize(keys.size());
  c.edge_b.resize(keys.size());
  for (std::size_t e = 0; e < keys.size(); ++e) {
    std::tie(c.edge_a[e], c.edge_b[e]) = edge_key_ends(keys[e]);
  }
  c.interior_faces.clear();
  for (int f = 0; f < c.num_faces; ++f)
    if (c.face_cell1[f] >= 0) c.interior_faces.push_back(f);
}

}  // namespace

void finish_compiled(Compiled& c) {
  finish_cell_vertices(c);
  std::vector<std::uint64_t> keys;
  keys.reserve(c.face_vtx.size());
  for (int f = 0; f < c.num_faces; ++f) {
    const int b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
    for (int k = 0; k < n; ++k) {
      keys.push_back(undirected_edge_key(c.face_vtx[b + k], c.face_vtx[b + (k + 1) % n]));
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  finish_edges_and_interior(c, keys);
}

void finish_compiled(Compiled& c, const std::vector<std::uint64_t>& sorted_edge_keys) {
  finish_cell_vertices(c);
  finish_edges_and_interior(c, sorted_edge_keys);
}

void finish_edges(Compiled& c, const std::vector<std::uint64_t>& sorted_edge_keys) {
  finish_edges_and_interior(c, sorted_edge_keys);
}

Compiled compile_polys(const PolyTissue& t) {
  Compiled c;
  c.num_vertices = static_cast<int>(t.points.size());
  c.num_cells = static_cast<int>(t.cells.size());
  c.face_ptr.push_back(0);
  c.cell_ptr.push_back(0);
  std::map<std::vector<int>, int> by_set;  // sorted vertex set -> face index
  for (int j = 0; j < c.num_cells; ++j) {
    for (std::size_t k = 0; k < t.cells[j].size(); ++k) {
      const auto& loop = t.cells[j][k];
      std::vector<int> key = loop;
      std::sort(key.begin(), key.end());
      auto it = by_set.find(key);
      if (it == by_set.end()) {
        const int f = c.num_faces++;
        by_set.emplace(std::move(key), f);
        c.face_vtx.insert(c.face_vtx.end(), loop.begin(), loop.end());
        c.face_ptr.push_back(static_cast<int>(c.face_vtx.size()));
        c.face_cell0.push_back(j);
        c.face_cell1.push_back(-1);
        c.face_kind.push_back(t.kinds.empty() ? FaceKind::Unknown : t.kinds[j][k]);
        c.cell_face.push_back(f);
        c.cell_face_sign.push_back(1);
      } else {
        const int f = it->second;
        c.face_cell1[f] = j;
        c.cell_face.push_back(f);
        c.cell_face_sign.push_back(-1);
      }
    }
    c.cell_ptr.push_back(static_cast<int>(c.cell_face.size()));
  }
  finish_compiled(c);
  return c;
}

}  // namespace tv
