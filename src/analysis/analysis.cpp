#include "src/analysis/analysis.h"

#include "geometry/edge_key.h"

#include <algorithm>
#include <array>
#include <functional>
#include <unordered_map>

namespace tv::analysis {

SpotPlacement spot_placement(const Compiled& c, const std::vector<double>& conc, double threshold) {
  SpotPlacement p;
  const bool labelled =
      std::any_of(c.face_kind.begin(), c.face_kind.end(), [](FaceKind k) { return k != FaceKind::Unknown; });
  for (int j = 0; j < c.num_cells; ++j) {
    bool surface = false, rim = false;
    for (int k = c.cell_ptr[j]; k < c.cell_ptr[j + 1]; ++k) {
      const int f = c.cell_face[k];
      if (!c.is_surface_face(f)) continue;
      surface = true;
      rim = rim || c.face_kind[f] == FaceKind::Lateral;
    }
    ++p.cells;
    p.cells_interior += !surface;
    p.cells_rim += rim;
    if (!(conc[j] > threshold)) continue;
    ++p.active;
    p.interior += !surface;
    p.rim += rim;
  }
  if (!labelled) p.rim = p.cells_rim = -1;
  return p;
}

Spots find_spots(const Compiled& c, const std::vector<double>& conc, double threshold) {
  Spots s;
  const int n = c.num_cells;
  s.label.assign(n, -1);
  std::vector<std::vector<int>> nb(n);
  for (int f : c.interior_faces) {
    nb[c.face_cell0[f]].push_back(c.face_cell1[f]);
    nb[c.face_cell1[f]].push_back(c.face_cell0[f]);
  }
  std::vector<int> stack;
  for (int j = 0; j < n; ++j) {
    if (s.label[j] >= 0 || !(conc[j] > threshold)) continue;
    const int id = s.count++;
    int size = 0;
    stack.push_back(j);
    s.label[j] = id;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      ++size;
      for (int m : nb[k])
        if (s.label[m] < 0 && conc[m] > threshold) {
          s.label[m] = id;
          stack.push_back(m);
        }
    }
    s.sizes.push_back(size);
  }
  std::sort(s.sizes.rbegin(), s.sizes.rend());
  return s;
}

std::vector<std::vector<int>> face_edge_neighbours(const Compiled& c, const std::vector<int>& faces) {
  const int n = static_cast<int>(faces.size());
  std::vector<std::vector<int>> nb(n);
  std::unordered_map<std::uint64_t, int> first;  // undirected edge -> first face (index in faces)
  for (int i = 0; i < n; ++i) {
    const int f = faces[i], b = c.face_ptr[f], k = c.face_ptr[f + 1] - b;
    for (int q = 0; q < k; ++q) {
      auto [it, fresh] = first.emplace(undirected_edge_key(c.face_vtx[b + q], c.face_vtx[b + (q + 1) % k]), i);
      if (!fresh && it->second != i) {
        nb[i].push_back(it->second);
        nb[it->second].push_back(i);
      }
    }
  }
  for (auto& l : nb) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  return nb;
}

namespace {
// Without apical labels (imported meshes, VTU), the outer surface is taken as the connected
// component (faces joined by shared edges) of the tissue surface with the largest area: for a
// vesicle that is the outer sphere, not the lumen's.
std::vector<int> largest_surface_component(const Compiled& c, const Geometry& g,
                                           const std::vector<int>& faces) {
  const int n = static_cast<int>(faces.size());
  const auto nb = face_edge_neighbours(c, faces);
  std::vector<int> comp(n, -1);
  std::vector<double> area;
  for (int s = 0; s < n; ++s) {
    if (comp[s] >= 0) continue;
    const int id = static_cast<int>(area.size());
    area.push_back(0);
    std::vector<int> stack{s};
    comp[s] = id;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      area[id] += g.face_area[faces[i]];
      for (int k : nb[i])
        if (comp[k] < 0) {
          comp[k] = id;
          stack.push_back(k);
        }
    }
  }
  int best = 0;
  for (int k = 1; k < static_cast<int>(area.size()); ++k)
    if (area[k] > area[best]) best = k;
  std::vector<int> out;
  for (int i = 0; i < n; ++i)
    if (comp[i] == best) out.push_back(faces[i]);
  return out;
}

// Surface faces not labelled Apical or Basal that lie inside the apical surface: clusters of them
// (joined by shared edges) that hold no Basal face and whose every other edge borders an Apical
// surface face. Before the fix in docs/topology.md ("Face kinds at the surface"), an I->H with a
// virtual cap gave its new surface triangle the Lateral kind, and the runs of that time keep such
// faces in their checkpoints. A sheet's rim is no island (it borders the basal side).
std::vector<int> apical_islands(const Compiled& c) {
  std::vector<int> surface;
  for (int f = 0; f < c.num_faces; ++f)
    if (c.is_surface_face(f)) surface.push_back(f);
  const std::vector<std::vector<int>> nb = face_edge_neighbours(c, surface);
  const auto kind = [&](int i) { return c.face_kind[surface[i]]; };
  std::vector<char> seen(surface.size(), 0);
  std::vector<int> out;
  for (int s = 0; s < static_cast<int>(surface.size()); ++s) {
    if (seen[s] || kind(s) == FaceKind::Apical || kind(s) == FaceKind::Basal) continue;
    std::vector<int> members{s}, stack{s};
    seen[s] = 1;
    bool island = true;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      for (int h : nb[i]) {
        if (kind(h) == FaceKind::Apical) continue;
        if (kind(h) == FaceKind::Basal) {
          island = false;
        } else if (!seen[h]) {
          seen[h] = 1;
          members.push_back(h);
          stack.push_back(h);
        }
      }
    }
    if (island)
      for (int i : members) out.push_back(surface[i]);
  }
  return out;
}
}  // namespace

std::vector<int> outer_surface_faces(const Compiled& c, const Geometry& g) {
  std::vector<int> outer;
  bool labelled = false;
  for (int f = 0; f < c.num_faces; ++f)
    if (c.is_surface_face(f) && c.face_kind[f] == FaceKind::Apical) labelled = true;
  for (int f = 0; f < c.num_faces; ++f)
    if (c.is_surface_face(f) && (!labelled || c.face_kind[f] == FaceKind::Apical)) outer.push_back(f);
  if (!labelled) return largest_surface_component(c, g, outer);
  const std::vector<int> islands = apical_islands(c);
  if (!islands.empty()) {
    outer.insert(outer.end(), islands.begin(), islands.end());
    std::sort(outer.begin(), outer.end());
  }
  return outer;
}

std::vector<double> mean_curvature(const Compiled& c, const Positions& /*X*/, const Geometry& g) {
  const std::vector<int> outer = outer_surface_faces(c, g);
  const int np = static_cast<int>(outer.size());
  // Dual mesh: one node per outer face (its centre); around each surface vertex whose ring of
  // outer faces is complete, the ring of face centres is fan-triangulated.
  const auto key = edge_key;
  std::unordered_map<std::uint64_t, int> face_of_edge;  // directed edge a->b of an outer loop -> node
  std::unordered_map<int, std::vector<int>> faces_at;   // tissue vertex -> nodes
  auto succ = [&](int node, int v) {
    const int f = outer[node], b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
    for (int k = 0; k < n; ++k)
      if (c.face_vtx[b + k] == v) return c.face_vtx[b + (k + 1) % n];
    return -1;
  };
  for (int i = 0; i < np; ++i) {
    const int f = outer[i], b = c.face_ptr[f], n = c.face_ptr[f + 1] - b;
    for (int k = 0; k < n; ++k) {
      face_of_edge[key(c.face_vtx[b + k], c.face_vtx[b + (k + 1) % n])] = i;
      faces_at[c.face_vtx[b + k]].push_back(i);
    }
  }
  std::vector<std::array<int, 3>> tris;
  for (const auto& [v, nodes] : faces_at) {
    std::vector<int> ring{nodes.front()};
    bool complete = true;
    for (std::size_t step = 0; step <= nodes.size(); ++step) {
      const int nx = succ(ring.back(), v);
      auto it = face_of_edge.find(key(nx, v));
      if (it == face_of_edge.end()) {
        complete = false;  // rim vertex of an open surface
        break;
      }
      if (it->second == ring.front()) break;
      ring.push_back(it->second);
    }
    if (!complete || ring.size() != nodes.size() || ring.size() < 3) continue;
    for (std::size_t k = 1; k + 1 < ring.size(); ++k) tris.push_back({ring[0], ring[k], ring[k + 1]});
  }
  std::vector<Vec3> lap(np, Vec3::Zero());
  std::vector<double> area(np, 0.0);
  std::unordered_map<std::uint64_t, int> edge_count;
  for (const auto& t : tris) {
    const Vec3 a = g.face_centre.col(outer[t[0]]), b = g.face_centre.col(outer[t[1]]),
               d = g.face_centre.col(outer[t[2]]);
    const double A = 0.5 * (b - a).cross(d - a).norm();
    if (!(A > 0)) continue;
    const Vec3 P[3] = {a, b, d};
    for (int k = 0; k < 3; ++k) {
      const int i = k, j = (k + 1) % 3, o = (k + 2) % 3;
      const Vec3 u = P[i] - P[o], w = P[j] - P[o];
      const double cot = u.dot(w) / u.cross(w).norm();  // angle at o, opposite edge i-j
      lap[t[i]] += 0.5 * cot * (P[j] - P[i]);
      lap[t[j]] += 0.5 * cot * (P[i] - P[j]);
      area[t[k]] += A / 3;
      ++edge_count[undirected_edge_key(t[i], t[j])];
    }
  }
  std::vector<char> boundary(np, 0);
  for (const auto& [e, n] : edge_count)
    if (n == 1) boundary[edge_key_ends(e).first] = boundary[edge_key_ends(e).second] = 1;
  std::vector<double> H(c.num_cells, 0.0), w(c.num_cells, 0.0);
  for (int i = 0; i < np; ++i) {
    if (boundary[i] || !(area[i] > 0)) continue;
    const int f = outer[i];
    const Vec3 n = g.face_vector.col(f).normalized();  // outward from the face's only cell
    const double h = -0.5 * (lap[i] / area[i]).dot(n);
    H[c.face_cell0[f]] += g.face_area[f] * h;
    w[c.face_cell0[f]] += g.face_area[f];
  }
  for (int j = 0; j < c.num_cells; ++j)
    if (w[j] > 0) H[j] /= w[j];
  return H;
}

}  // namespace tv::analysis
