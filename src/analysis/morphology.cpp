#include "src/analysis/morphology.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "src/analysis/analysis.h"

namespace tv::analysis {

Morphology morphology(const Compiled& c, const Geometry& g, const std::vector<double>& curvature,
                      const MorphologyParams& p) {
  Morphology out;
  const std::vector<int> faces = outer_surface_faces(c, g);
  const int n = static_cast<int>(faces.size());
  out.surface_nodes = n;
  if (n == 0) return out;

  // tissue centroid (volume-weighted cell centroids)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double vol = 0;
  for (int j = 0; j < c.num_cells; ++j) {
    centre += g.cell_volume[j] * g.cell_centroid.col(j);
    vol += g.cell_volume[j];
  }
  centre /= vol;

  // nodes: outer-face centres; graph: faces sharing an edge
  std::vector<Eigen::Vector3d> x(n);
  std::vector<double> r(n), area(n);
  for (int i = 0; i < n; ++i) {
    x[i] = g.face_centre.col(faces[i]);
    r[i] = (x[i] - centre).norm();
    area[i] = g.face_area[faces[i]];
  }
  const std::vector<std::vector<int>> nb = face_edge_neighbours(c, faces);

  // base radius, mean radius, undulation, negative curvature share
  std::vector<double> sorted = r;
  std::sort(sorted.begin(), sorted.end());
  const double q = std::clamp(p.base_quantile, 0.0, 1.0) * (n - 1);
  const int lo = static_cast<int>(std::floor(q));
  out.base_radius = sorted[lo] + (q - lo) * (sorted[std::min(lo + 1, n - 1)] - sorted[lo]);
  const double atot = std::accumulate(area.begin(), area.end(), 0.0);
  double mr = 0, neg = 0;
  for (int i = 0; i < n; ++i) {
    mr += area[i] * r[i];
    const int cell = c.face_cell0[faces[i]];
    if (cell >= 0 && cell < static_cast<int>(curvature.size()) && curvature[cell] < 0) neg += area[i];
  }
  mr /= atot;
  double var = 0;
  for (int i = 0; i < n; ++i) var += area[i] * (r[i] - mr) * (r[i] - mr);
  out.mean_radius = mr;
  out.undulation = std::sqrt(var / atot) / mr;
  out.negative_curvature_fraction = neg / atot;

  // protrusions: connected components of nodes with height > threshold
  std::vector<double> h(n);
  for (int i = 0; i < n; ++i) h[i] = r[i] - out.base_radius;
  std::vector<int> label(n, -1);
  for (int s = 0; s < n; ++s) {
    if (label[s] >= 0 || h[s] <= p.height_threshold) continue;
    std::vector<int> comp{s};
    label[s] = -2;
    for (std::size_t k = 0; k < comp.size(); ++k)
      for (int m : nb[comp[k]])
        if (label[m] == -1 && h[m] > p.height_threshold) {
          label[m] = -2;
          comp.push_back(m);
        }
    for (int m : comp) label[m] = -3;  // visited
    if (static_cast<int>(comp.size()) < p.min_nodes) continue;
    Protrusion pr;
    pr.nodes = static_cast<int>(comp.size());
    int top = comp[0];
    for (int m : comp)
      if (h[m] > h[top]) top = m;
    pr.length = h[top];
    pr.axis = (x[top] - centre).normalized();
    // shaft diameter: distance from the axis line through the centroid
    double dsum = 0;
    int dn = 0;
    for (int m : comp) {
      if (h[m] < 0.25 * pr.length || h[m] > 0.75 * pr.length) continue;
      const Eigen::Vector3d d = x[m] - centre;
      dsum += (d - d.dot(pr.axis) * pr.axis).norm();
      ++dn;
    }
    if (dn == 0)
      for (int m : comp) {
        const Eigen::Vector3d d = x[m] - centre;
        dsum += (d - d.dot(pr.axis) * pr.axis).norm();
        ++dn;
      }
    pr.diameter = 2 * dsum / dn;
    pr.aspect = pr.diameter > 0 ? pr.length / pr.diameter : 0;
    // tips: highest within tip_rings rings (inside the component), and high enough
    std::unordered_map<int, int> in;
    for (int m : comp) in[m] = 1;
    for (int m : comp) {
      if (h[m] < p.tip_fraction * pr.length) continue;
      bool is_max = true;
      std::vector<int> ring{m}, seen{m};
      for (int k = 0; k < p.tip_rings && is_max; ++k) {
        std::vector<int> next;
        for (int a : ring)
          for (int b : nb[a]) {
            if (std::find(seen.begin(), seen.end(), b) != seen.end()) continue;
            seen.push_back(b);
            next.push_back(b);
            if (h[b] > h[m] || (h[b] == h[m] && b < m)) is_max = false;
          }
        ring.swap(next);
      }
      if (is_max) ++pr.tips;
    }
    out.protrusions.push_back(pr);
  }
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
  return out;
}

}  // namespace tv::analysis
