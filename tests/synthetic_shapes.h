// Synthetic tissue shapes for the morphology measures and the classifier: a builder vesicle whose
// vertices are moved radially by Gaussian bumps (a bump of angular s.d. w and height h; a tall
// narrow one is a tube, two peaks on a wide stalk a branched protrusion) and by an optional ripple
// (low broad bumps at the 12 icosahedral directions: an undulated surface). Topology is the
// builder's; only positions change, so the analysis sees the shape and nothing else.
#pragma once
#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "geometry/builders.h"
#include "geometry/tissue.h"

namespace tv::shapes {

struct Bump {
  Eigen::Vector3d dir;
  double height, width;  // width: angular s.d. (radians)
};

// The vesicle of n cells (seed 3), built once per n.
inline const Tissue& base_vesicle(int n) {
  static std::map<int, Tissue> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, Tissue::from_polys(build_vesicle(n, 3))).first;
  return it->second;
}

// The 12 vertices of an icosahedron (unit vectors).
inline std::vector<Eigen::Vector3d> icosahedron_directions() {
  const double f = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> d;
  for (double a : {-1.0, 1.0})
    for (double b : {-f, f}) {
      d.push_back(Eigen::Vector3d(0, a, b).normalized());
      d.push_back(Eigen::Vector3d(a, b, 0).normalized());
      d.push_back(Eigen::Vector3d(b, 0, a).normalized());
    }
  return d;
}

// Moves every vertex radially by sum_b height_b exp(-theta_b^2 / (2 width_b^2)).
inline Tissue bumped_vesicle(const std::vector<Bump>& bumps, int n = 500) {
  Tissue t = base_vesicle(n);
  const Eigen::Vector3d c = t.X.rowwise().mean();
  for (Eigen::Index i = 0; i < t.X.cols(); ++i) {
    const Eigen::Vector3d d = t.X.col(i) - c;
    const Eigen::Vector3d u = d.normalized();
    double dr = 0;
    for (const auto& b : bumps) {
      const double th = std::acos(std::clamp(u.dot(b.dir.normalized()), -1.0, 1.0));
      dr += b.height * std::exp(-th * th / (2 * b.width * b.width));
    }
    t.X.col(i) = c + d + dr * u;
  }
  return t;
}

// Low broad bumps of the given height and angular width at the 12 icosahedral directions.
inline std::vector<Bump> ripple(double height, double width) {
  std::vector<Bump> b;
  for (const auto& d : icosahedron_directions()) b.push_back({d, height, width});
  return b;
}

}  // namespace tv::shapes
