#include "src/analysis/morphology.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "src/analysis/analysis.h"

namespace tv::analysis {

void validate(const MorphologyParams& p) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InvalidInput("morphology: " + what);
  };
  need(p.base_quantile >= 0 && p.base_quantile <= 1, "base_quantile (--base-quantile) must be in [0, 1]");
  need(std::isfinite(p.height_threshold) && p.height_threshold > 0,
       "height threshold (--height) must be finite and > 0");
  need(p.min_nodes >= 1, "min_nodes must be >= 1");
  need(std::isfinite(p.tip_prominence) && p.tip_prominence >= 0, "tip_prominence must be finite and >= 0");
  need(p.branch_fraction >= 0 && p.branch_fraction <= 1, "branch_fraction must be in [0, 1]");
}

namespace {

// The tissue's centroid: volume-weighted cell centroids.
Eigen::Vector3d tissue_centre(const Compiled& c, const Geometry& g) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double vol = 0;
  for (int j = 0; j < c.num_cells; ++j) {
    centre += g.cell_volume[j] * g.cell_centroid.col(j);
    vol += g.cell_volume[j];
  }
  centre /= vol;
  if (!centre.allFinite() || !(vol > 0))
    throw InvalidInput("morphology: the tissue's volume-weighted centre is not finite (total volume " +
                       std::to_string(vol) + ")");
  return centre;
}

// The surface nodes (outer-face centres) with their distance r from `centre` and their area.
struct Nodes {
  std::vector<Eigen::Vector3d> x;
  std::vector<double> r, area;
  int n = 0;
};

// Base sphere: a least-squares sphere through the lower part of the surface (the nodes with r at
// or below the base_quantile of r), refitted from the tissue centroid four times, so that
// protrusions on one side neither pull the centre towards them nor raise the radius. Moves
// `centre` to the sphere's, updates nodes.r, returns the radius.
double fit_base_sphere(Nodes& nd, Eigen::Vector3d& centre, double base_quantile) {
  const int n = nd.n;
  auto quantile = [&](double qq) {
    std::vector<double> sorted = nd.r;
    std::sort(sorted.begin(), sorted.end());
    const double q = std::clamp(qq, 0.0, 1.0) * (n - 1);
    const int lo = static_cast<int>(std::floor(q));
    return sorted[lo] + (q - lo) * (sorted[std::min(lo + 1, n - 1)] - sorted[lo]);
  };
  double R0 = quantile(base_quantile);
  for (int it = 0; it < 4 && n >= 4; ++it) {
    const double thr = quantile(base_quantile);
    Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Atb = Eigen::Vector4d::Zero();
    for (int i = 0; i < n; ++i) {
      if (nd.r[i] > thr) continue;
      const Eigen::Vector4d row(2 * nd.x[i].x(), 2 * nd.x[i].y(), 2 * nd.x[i].z(), 1.0);
      AtA += row * row.transpose();
      Atb += row * nd.x[i].squaredNorm();
    }
    const Eigen::Vector4d sol = AtA.ldlt().solve(Atb);
    const Eigen::Vector3d cn = sol.head<3>();
    const double R2 = sol[3] + cn.squaredNorm();
    if (!sol.allFinite() || !(R2 > 0)) break;  // degenerate (e.g. a flat sheet): keep the centroid
    centre = cn;
    R0 = std::sqrt(R2);
    for (int i = 0; i < n; ++i) nd.r[i] = (nd.x[i] - centre).norm();
  }
  return R0;
}

// Area-weighted mean radius, undulation (s.d. / mean) and negative-curvature share.
void radius_statistics(const Compiled& c, const std::vector<int>& faces, const Nodes& nd,
                       const std::vector<double>& curvature, Morphology& out) {
  const int n = nd.n;
  const double atot = std::accumulate(nd.area.begin(), nd.area.end(), 0.0);
  double mr = 0, neg = 0;
  for (int i = 0; i < n; ++i) {
    mr += nd.area[i] * nd.r[i];
    const int cell = c.face_cell0[faces[i]];
    if (cell >= 0 && cell < static_cast<int>(curvature.size()) && curvature[cell] < 0) neg += nd.area[i];
  }
  mr /= atot;
  double var = 0;
  for (int i = 0; i < n; ++i) var += nd.area[i] * (nd.r[i] - mr) * (nd.r[i] - mr);
  out.mean_radius = mr;
  out.undulation = std::sqrt(var / atot) / mr;
  out.negative_curvature_fraction = neg / atot;
}

// The flood's union-find forest over the nodes in `order` (highest first).
struct Flood {
  std::vector<int> parent;  // -1: not flooded
  std::vector<int> peak, tips;
  int find(int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
};

// Protrusions: a flood from the highest node down over the nodes with height > threshold
// (union-find). A node with no flooded neighbour starts a region (its peak is a tip). Where
// regions meet at a node of height s (a saddle):
//  - a region whose peak stands less than tip_prominence above s is noise: it merges, and its
//    peak is not a tip;
//  - regions whose lower peak p has s >= branch_fraction * p share a stalk: they merge into one
//    branched protrusion and keep their tips;
//  - otherwise they stay separate protrusions (each keeps flooding the nodes that touch only
//    it) and the saddle node goes with the highest peak.
Flood flood(const std::vector<double>& h, const std::vector<std::vector<int>>& nb,
            const std::vector<int>& order, const MorphologyParams& p) {
  const int n = static_cast<int>(h.size());
  Flood f{std::vector<int>(n, -1), std::vector<int>(n, -1), std::vector<int>(n, 0)};
  for (int i : order) {
    std::vector<int> roots;
    for (int k : nb[i])
      if (f.parent[k] >= 0) {
        const int rk = f.find(k);
        if (std::find(roots.begin(), roots.end(), rk) == roots.end()) roots.push_back(rk);
      }
    if (roots.empty()) {
      f.parent[i] = i;
      f.peak[i] = i;
      f.tips[i] = 1;
      continue;
    }
    std::vector<int> open = roots;
    const int main = open[0];
    f.parent[i] = main;
    for (std::size_t q = 1; q < open.size(); ++q) {
      const int other = open[q];
      const double po = h[f.peak[other]];
      if (po - h[i] < p.tip_prominence) {  // a noise peak: merge, not a tip
        f.parent[other] = main;
      } else if (h[i] >= p.branch_fraction * po) {  // a shared stalk: branched
        f.tips[main] += f.tips[other];
        f.parent[other] = main;
      }  // else: separate protrusions; the saddle node goes with the highest peak
    }
  }
  return f;
}

// One flooded region as a protrusion: its peak's height, tips, axis and shaft diameter (the
// distance from the axis line through the centroid, over the middle half of its height).
Protrusion protrusion(const std::vector<int>& comp, int top, int tips, const std::vector<double>& h,
                      const Nodes& nd, const Eigen::Vector3d& centre) {
  Protrusion pr;
  pr.nodes = static_cast<int>(comp.size());
  pr.length = h[top];
  pr.tips = tips;
  pr.axis = (nd.x[top] - centre).normalized();
  double dsum = 0;
  int dn = 0;
  for (int m : comp) {
    if (h[m] < 0.25 * pr.length || h[m] > 0.75 * pr.length) continue;
    const Eigen::Vector3d d = nd.x[m] - centre;
    dsum += (d - d.dot(pr.axis) * pr.axis).norm();
    ++dn;
  }
  if (dn == 0)
    for (int m : comp) {
      const Eigen::Vector3d d = nd.x[m] - centre;
      dsum += (d - d.dot(pr.axis) * pr.axis).norm();
      ++dn;
    }
  pr.diameter = 2 * dsum / dn;
  pr.aspect = pr.diameter > 0 ? pr.length / pr.diameter : 0;
  return pr;
}

// The protrusions (longest first) and their summary: branched count, max length, mean tube diameter.
void protrusions(const Nodes& nd, const Eigen::Vector3d& centre, const std::vector<std::vector<int>>& nb,
                 const MorphologyParams& p, Morphology& out) {
  const int n = nd.n;
  std::vector<double> h(n);
  for (int i = 0; i < n; ++i) h[i] = nd.r[i] - out.base_radius;
  std::vector<int> order;
  for (int i = 0; i < n; ++i)
    if (h[i] > p.height_threshold) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return h[a] > h[b] || (h[a] == h[b] && a < b); });
  Flood f = flood(h, nb, order, p);
  std::map<int, std::vector<int>> regions;
  for (int i : order) regions[f.find(i)].push_back(i);
  for (const auto& [root, comp] : regions)
    if (static_cast<int>(comp.size()) >= p.min_nodes)
      out.protrusions.push_back(protrusion(comp, f.peak[root], f.tips[root], h, nd, centre));
  std::sort(out.protrusions.begin(), out.protrusions.end(),
            [](const Protrusion& a, const Protrusion& b) { return a.length > b.length; });
  double dsum = 0;
  int tubes = 0;
  for (const auto& pr : out.protrusions) {
    out.branched += pr.tips >= 2;
    out.max_length = std::max(out.max_length, pr.length);
    if (pr.aspect >= 1) {
      dsum += pr.diameter;
      ++tubes;
    }
  }
  out.mean_diameter = tubes ? dsum / tubes : 0;
}

}  // namespace

Morphology morphology(const Compiled& c, const Geometry& g, const std::vector<double>& curvature,
                      const MorphologyParams& p) {
  validate(p);  // a NaN quantile used to index out of the sorted radii
  Morphology out;
  const std::vector<int> faces = outer_surface_faces(c, g);
  const int n = static_cast<int>(faces.size());
  out.surface_nodes = n;
  if (n == 0) return out;
  Eigen::Vector3d centre = tissue_centre(c, g);
  // nodes: outer-face centres; graph: faces sharing an edge
  Nodes nd{std::vector<Eigen::Vector3d>(n), std::vector<double>(n), std::vector<double>(n), n};
  for (int i = 0; i < n; ++i) {
    nd.x[i] = g.face_centre.col(faces[i]);
    nd.r[i] = (nd.x[i] - centre).norm();
    nd.area[i] = g.face_area[faces[i]];
  }
  const std::vector<std::vector<int>> nb = face_edge_neighbours(c, faces);
  out.base_radius = fit_base_sphere(nd, centre, p.base_quantile);
  radius_statistics(c, faces, nd, curvature, out);
  protrusions(nd, centre, nb, p, out);
  return out;
}

}  // namespace tv::analysis

namespace tv::analysis {

OuterSurface outer_surface_closure(const Compiled& c, const Geometry& g) {
  OuterSurface out;
  const std::vector<int> faces = outer_surface_faces(c, g);
  out.faces = static_cast<int>(faces.size());
  if (faces.empty()) {
    out.closed = false;
    out.reason = "the tissue has no surface faces";
    return out;
  }
  // Edges used by exactly one outer face: the rim of an open surface.
  std::map<std::pair<int, int>, int> uses;
  for (int f : faces) {
    const int b = c.face_ptr[f], k = c.face_ptr[f + 1] - b;
    for (int q = 0; q < k; ++q) {
      int a = c.face_vtx[b + q], d = c.face_vtx[b + (q + 1) % k];
      if (a > d) std::swap(a, d);
      ++uses[{a, d}];
    }
  }
  for (const auto& [e, n] : uses) out.boundary_edges += n == 1;
  // Cells whose outer faces include two facing opposite ways: both sides of a monolayer.
  std::map<int, std::vector<Eigen::Vector3d>> normals;
  for (int f : faces) {
    const double a = g.face_area[f];
    if (a > 0) normals[c.face_cell0[f]].push_back(g.face_vector.col(f) / a);
  }
  int two_sided = 0;
  for (const auto& [cell, ns] : normals) {
    bool opposite = false;
    for (std::size_t i = 0; i < ns.size() && !opposite; ++i)
      for (std::size_t j = i + 1; j < ns.size() && !opposite; ++j) opposite = ns[i].dot(ns[j]) < -0.5;
    two_sided += opposite;
  }
  out.two_sided = normals.empty() ? 0.0 : static_cast<double>(two_sided) / normals.size();
  if (out.boundary_edges > 0) {
    out.closed = false;
    out.reason = "its outer surface is open (" + std::to_string(out.boundary_edges) +
                 " rim edges): a sheet or open monolayer";
  } else if (out.two_sided > 0.5) {
    out.closed = false;
    out.reason = "its outer surface is both sides of one monolayer (" +
                 std::to_string(static_cast<int>(std::lround(100 * out.two_sided))) +
                 "% of its cells face out on two opposite sides): a sheet";
  }
  return out;
}

}  // namespace tv::analysis
