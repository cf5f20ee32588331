// Hand-made configurations for the topology tests (test-only header).
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <vector>

#include "geometry/builders.h"
#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "geometry/validity.h"

namespace tvtest {
using tv::FaceKind;
using tv::PolyTissue;
using tv::Vec3;

// Orients every face loop of every (convex) cell outward: a loop whose Newell normal points
// toward the cell's vertex mean is reversed.
inline void orient_outward(PolyTissue& t) {
  for (auto& cell : t.cells) {
    Vec3 c = Vec3::Zero();
    int n = 0;
    for (auto& l : cell)
      for (int v : l) c += t.points[v], ++n;
    c /= n;
    for (auto& l : cell) {
      Vec3 N = Vec3::Zero(), m = Vec3::Zero();
      for (std::size_t i = 0; i < l.size(); ++i) {
        N += t.points[l[i]].cross(t.points[l[(i + 1) % l.size()]]);
        m += t.points[l[i]];
      }
      m /= static_cast<double>(l.size());
      if (N.dot(m - c) < 0) std::reverse(l.begin(), l.end());
    }
  }
}

// docs/model.md §6's minimal configuration: edge a=(0,0,h) - b=(0,0,-h), three wedge side cells
// S_i around it, cap T (a tetrahedron above a) and cap B (below b).
// Vertex ids: a=0, b=1, x_i = 2+i (top rim), y_i = 5+i (bottom rim). Cells: S0,S1,S2, T=3, B=4.
// with_caps = false drops T and B (both caps are then the outside).
inline PolyTissue five_cell(double h, bool with_caps = true, double R = 1.0, double H = 1.0) {
  PolyTissue t;
  t.points = {Vec3(0, 0, h), Vec3(0, 0, -h)};
  for (int z : {1, -1})
    for (int i = 0; i < 3; ++i) {
      const double th = 2 * M_PI * i / 3 + 0.3;
      t.points.emplace_back(R * std::cos(th), R * std::sin(th), z * H);
    }
  auto x = [](int i) { return 2 + (i % 3); };
  auto y = [](int i) { return 5 + (i % 3); };
  for (int i = 0; i < 3; ++i)
    t.cells.push_back({{0, x(i), y(i), 1},
                       {0, x(i + 1), y(i + 1), 1},
                       {0, x(i), x(i + 1)},
                       {1, y(i), y(i + 1)},
                       {x(i), x(i + 1), y(i + 1), y(i)}});
  if (with_caps) {
    t.cells.push_back({{0, x(0), x(1)}, {0, x(1), x(2)}, {0, x(2), x(0)}, {x(0), x(1), x(2)}});
    t.cells.push_back({{1, y(0), y(1)}, {1, y(1), y(2)}, {1, y(2), y(0)}, {y(0), y(1), y(2)}});
  }
  orient_outward(t);
  return t;
}

// Four triangular-section prisms (a one-layer sheet): a central triangle A = (P0 P1 P2) and
// B, C, D across its edges, separated by rays P_i -> Q_i. Top faces apical, bottom basal.
// The apical edge P0-P1 (ids 0 and 1 on top) has caps D (at P0) and C (at P1), which share
// the lateral face along P2-Q2: the "caps already share a face" veto.
inline PolyTissue triangle_sheet() {
  PolyTissue t;
  std::vector<Eigen::Vector2d> P, Q;
  for (int i = 0; i < 3; ++i) {
    const double th = 2 * M_PI * i / 3;
    P.emplace_back(0.5 * std::cos(th), 0.5 * std::sin(th));
    Q.emplace_back(2.0 * std::cos(th), 2.0 * std::sin(th));
  }
  // ids: top P 0..2, top Q 3..5, bottom P 6..8, bottom Q 9..11
  for (double z : {1.0, 0.0}) {
    for (auto& p : P) t.points.emplace_back(p.x(), p.y(), z);
    for (auto& q : Q) t.points.emplace_back(q.x(), q.y(), z);
  }
  auto prism = [&](std::vector<int> top) {
    std::vector<std::vector<int>> faces;
    std::vector<int> bot;
    for (int v : top) bot.push_back(v + 6);
    faces.push_back(top);
    faces.push_back(bot);
    for (std::size_t i = 0; i < top.size(); ++i) {
      const int j = static_cast<int>((i + 1) % top.size());
      faces.push_back({top[i], top[j], bot[j], bot[i]});
    }
    std::vector<FaceKind> k(faces.size(), FaceKind::Lateral);
    k[0] = FaceKind::Apical;
    k[1] = FaceKind::Basal;
    t.cells.push_back(faces);
    t.kinds.push_back(k);
  };
  prism({0, 1, 2});     // A
  prism({0, 3, 4, 1});  // B across P0-P1
  prism({1, 4, 5, 2});  // C across P1-P2
  prism({2, 5, 3, 0});  // D across P2-P0
  orient_outward(t);
  return t;
}

// Two of build_cube()'s cubes, the second shifted by d (in units of the cube's edge), sharing
// the vertices where they meet: d = (1, 1, 1) touches at a corner, (1, 1, 0) along an edge.
inline PolyTissue two_cubes(const Vec3& d_units) {
  PolyTissue p = tv::build_cube();
  p.kinds.clear();
  const std::size_t n = p.points.size();
  Vec3 size = Vec3::Zero();
  for (const Vec3& x : p.points) size = size.cwiseMax(x - p.points[0]);
  const Vec3 d = d_units.cwiseProduct(size);
  std::vector<int> id(n);
  for (std::size_t v = 0; v < n; ++v) {
    id[v] = -1;
    for (std::size_t u = 0; u < n; ++u)
      if ((p.points[u] - (p.points[v] + d)).norm() < 1e-12) id[v] = static_cast<int>(u);
    if (id[v] < 0) {
      id[v] = static_cast<int>(p.points.size());
      p.points.push_back(p.points[v] + d);
    }
  }
  std::vector<std::vector<int>> cell = p.cells[0];
  for (auto& l : cell)
    for (int& v : l) v = id[v];
  p.cells.push_back(cell);
  return p;
}

inline PolyTissue tetrahedron() {
  PolyTissue t;
  t.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  t.cells.push_back({{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}});
  orient_outward(t);
  return t;
}

// Per cell: sorted (neighbour cell or -1 for the surface, face size). Two tissues with the same
// signature have the same cells around the same faces.
inline std::vector<std::vector<std::pair<int, int>>> signature(const tv::Compiled& c) {
  std::vector<std::vector<std::pair<int, int>>> s(c.num_cells);
  for (int j = 0; j < c.num_cells; ++j) {
    for (int p = c.cell_ptr[j]; p < c.cell_ptr[j + 1]; ++p) {
      const int f = c.cell_face[p];
      const int o = c.face_cell0[f] == j ? c.face_cell1[f] : c.face_cell0[f];
      s[j].emplace_back(o, c.face_size(f));
    }
    std::sort(s[j].begin(), s[j].end());
  }
  return s;
}

// Number of distinct neighbours of vertex v along edges.
inline int vertex_degree(const tv::Compiled& c, int v) {
  std::set<int> n;
  for (int e = 0; e < c.num_edges(); ++e) {
    if (c.edge_a[e] == v) n.insert(c.edge_b[e]);
    if (c.edge_b[e] == v) n.insert(c.edge_a[e]);
  }
  return static_cast<int>(n.size());
}

inline ::testing::AssertionResult valid(const tv::Tissue& t) {
  const tv::ValidityReport r = tv::check_tissue(t);
  if (r.valid) return ::testing::AssertionSuccess();
  auto f = ::testing::AssertionFailure();
  for (const auto& p : r.problems) f << p << "; ";
  return f;
}

inline tv::Geometry geom(const tv::Tissue& t) {
  tv::Geometry g;
  tv::compute_geometry(t.topo, t.X, g);
  return g;
}

}  // namespace tvtest
