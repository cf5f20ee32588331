// Morphology measures of a grown tissue (figures/README.md describes each): protrusions
// (connected regions of the outer surface standing out of the base shape), their length,
// diameter, aspect ratio and number of tips (branching), and the undulation of the surface.
// They turn the paper's morphology diagram (Fig. 8) from pictures into numbers.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "geometry/geometry.h"

namespace tv::analysis {

struct MorphologyParams {
  // The base surface is the least-squares sphere through the outer-surface nodes whose distance
  // from its centre is at or below this quantile (refitted a few times from the tissue centroid):
  // robust while protrusions cover less than 1 - q of the surface.
  double base_quantile = 0.5;
  // A node belongs to a protrusion when its height r - R0 exceeds this (model length units;
  // one cell is ~1).
  double height_threshold = 1.0;
  int min_nodes = 3;           // smaller regions are noise, not protrusions
  // Regions flooded from different peaks that meet at a saddle of height s: a peak less than
  // tip_prominence above s is noise (merged, not a tip); if s >= branch_fraction x the lower
  // peak's height the two share a stalk (one branched protrusion, both tips); otherwise they are
  // separate protrusions.
  double tip_prominence = 0.5;
  double branch_fraction = 0.5;
};

struct Protrusion {
  int nodes = 0;           // outer faces (≈ cells) in the protrusion
  double length = 0;       // greatest height above the base sphere
  double diameter = 0;     // 2 x mean distance of its shaft nodes (heights 25–75 % of length) from its axis
  double aspect = 0;       // length / diameter: > 1 a tube, < 1 a bump
  int tips = 0;            // peaks sharing its stalk (>= 2: branched)
  Eigen::Vector3d axis{0, 0, 0};  // unit direction from the centroid to the protrusion's top
};

struct Morphology {
  int surface_nodes = 0;
  double base_radius = 0;        // R0, the base sphere's radius
  double mean_radius = 0;        // area-weighted mean radial distance of the outer surface
  double undulation = 0;         // RMS of (r - mean r) / mean r over the outer surface (area-weighted)
  double negative_curvature_fraction = 0;  // share of outer-surface area with mean curvature < 0
  std::vector<Protrusion> protrusions;     // by length, longest first
  int branched = 0;              // protrusions with >= 2 tips
  double mean_diameter = 0;      // over protrusions with aspect >= 1 (tubes); 0 if none
  double max_length = 0;
};

// `curvature`: per cell (analysis::mean_curvature), used for the negative-curvature share.
// Throws InvalidInput when a parameter is out of range or NaN (named in the message).
void validate(const MorphologyParams& p);

Morphology morphology(const Compiled& c, const Geometry& g, const std::vector<double>& curvature,
                      const MorphologyParams& p = {});

}  // namespace tv::analysis

namespace tv::analysis {

// Whether the tissue has a closed outer surface, which the measures above assume (a protrusion
// stands out of a closed base shape). Open: the outer surface (the apical faces, or without
// labels the largest connected surface component) has edges in only one of its faces (a sheet
// with apical labels), or it is the two sides of one monolayer (an unlabelled sheet: most of its
// cells have two outer faces facing opposite ways, n1 . n2 < -0.5).
struct OuterSurface {
  bool closed = true;
  int faces = 0;               // outer-surface faces
  int boundary_edges = 0;      // edges of the outer surface that lie in only one of its faces
  double two_sided = 0;        // share of the outer surface's cells with two opposite outer faces
  std::string reason;          // why it is open ("" when closed)
};
OuterSurface outer_surface_closure(const Compiled& c, const Geometry& g);

}  // namespace tv::analysis
