// Builders of initial tissues, deterministic by seed, mean cell volume normalised to 1
// (except `block`, whose cells are unit cubes by construction).
#pragma once
#include <cstdint>

#include "geometry/types.h"

namespace tv {

// nx x ny x nz unit cubes, sharing faces; faces at z = 0 / z = nz are labelled basal/apical
// when nz == 1 (a one-cell-thick block), lateral otherwise. For tests and analytic checks.
PolyTissue build_block(int nx, int ny, int nz);

// A single polyhedron as a one-cell tissue: unit cube, regular prism, truncated octahedron.
PolyTissue build_cube(double a = 1.0);
PolyTissue build_prism(int sides, double radius, double height);
PolyTissue build_truncated_octahedron(double a = 1.0);  // edge length a, volume 8*sqrt(2)*a^3

// How sheet, vesicle and aggregate number their cells and points. Spatial (the default): cells
// along a Morton curve through their centroids, points in the order the cells first use them, so
// that nearby indices are nearby in space (cache reuse; two threads on two halves of the faces
// share only a border: docs/performance.md, "Numbering"). Seeds: in the order of the random
// Voronoi seeds, i.e. no spatial order (the builders before 2026-12-25; tests that were built
// around a particular configuration of those tissues use it). The geometry is the same.
enum class CellOrder { Spatial, Seeds };
// Renumbers t's cells and points as CellOrder::Spatial says (ties keep the old order).
void order_spatially(PolyTissue& t);

// Monolayer sheet of ~n prism-like cells from a relaxed (Lloyd) 2D Voronoi in a disc,
// apical face at the top, basal at the bottom, lateral between.
PolyTissue build_sheet(int n, std::uint64_t seed, CellOrder order = CellOrder::Spatial);
// Spherical vesicle monolayer of n cells: spherical Voronoi of relaxed points, extruded
// between two radii; apical outside, basal facing the (empty) lumen.
PolyTissue build_vesicle(int n, std::uint64_t seed, CellOrder order = CellOrder::Spatial);
// Compacted aggregate of ~n cells: 3D Voronoi of relaxed points in a ball, bounded so that
// every cell is a closed polyhedron.
PolyTissue build_aggregate(int n, std::uint64_t seed, CellOrder order = CellOrder::Spatial);

}  // namespace tv
