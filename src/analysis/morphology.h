// Morphology measures of a grown tissue (figures/README.md describes each): protrusions
// (connected regions of the outer surface standing out of the base shape), their length,
// diameter, aspect ratio and number of tips (branching), and the undulation of the surface.
// They turn the paper's morphology diagram (Fig. 8) from pictures into numbers.
#pragma once
#include <Eigen/Core>
#include <vector>

#include "geometry/geometry.h"

namespace tv::analysis {

struct MorphologyParams {
  // The base surface is the sphere of radius R0 about the tissue's centroid, R0 = this quantile
  // of the outer-surface nodes' radial distances (robust to protrusions covering < 1 - q of the
  // surface).
  double base_quantile = 0.3;
  // A node belongs to a protrusion when its height r - R0 exceeds this (model length units;
  // one cell is ~1).
  double height_threshold = 1.0;
  int min_nodes = 3;           // smaller regions are noise, not protrusions
  // A tip is a node that is the highest within `tip_rings` rings of the surface graph and
  // stands at least tip_fraction x the protrusion's length above the base.
  int tip_rings = 2;
  double tip_fraction = 0.5;
};

struct Protrusion {
  int nodes = 0;           // outer faces (≈ cells) in the protrusion
  double length = 0;       // greatest height above the base sphere
  double diameter = 0;     // 2 x mean distance of its shaft nodes (heights 25–75 % of length) from its axis
  double aspect = 0;       // length / diameter: > 1 a tube, < 1 a bump
  int tips = 0;            // local maxima of height (>= 2: branched)
  Eigen::Vector3d axis{0, 0, 0};  // unit direction from the centroid to the protrusion's top
};

struct Morphology {
  int surface_nodes = 0;
  double base_radius = 0;        // R0
  double mean_radius = 0;        // area-weighted mean radial distance of the outer surface
  double undulation = 0;         // RMS of (r - mean r) / mean r over the outer surface (area-weighted)
  double negative_curvature_fraction = 0;  // share of outer-surface area with mean curvature < 0
  std::vector<Protrusion> protrusions;     // by length, longest first
  int branched = 0;              // protrusions with >= 2 tips
  double mean_diameter = 0;      // over protrusions with aspect >= 1 (tubes); 0 if none
  double max_length = 0;
};

// `curvature`: per cell (analysis::mean_curvature), used for the negative-curvature share.
Morphology morphology(const Compiled& c, const Geometry& g, const std::vector<double>& curvature,
                      const MorphologyParams& p = {});

}  // namespace tv::analysis
