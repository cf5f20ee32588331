// From a tissue to the renderer's plain mesh: which faces a view shows, their fan triangles
// (face centre + edges, as the geometry pass triangulates them), outward shading normals,
// the cell outlines, and the per-cell scalar fields a frame can be coloured by.
#pragma once
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"
#include "render/frame.h"
#include "render/render_mesh.h"

namespace tv {

// The render mesh of a view. External: the tissue-surface faces only. Internal: cells whose
// centroid lies on the positive side of the clip plane (opt.clip, defaulting to the framing
// centre and the direction towards the camera) are cut away; the faces drawn are the surface
// faces of the kept cells plus the faces each kept cell shares with a removed one (its cut side).
// cell_scalar: #C values (NaN = no value). The framing sphere (camera distance, depth range) is
// the whole tissue's; the automatic crop fits what the view shows. Throws InvalidInput on size
// mismatches.
render::RenderMesh extract_render_mesh(const Compiled& c, const Positions& X, const Geometry& g,
                                       const std::vector<double>& cell_scalar, const render::FrameOptions& opt);

// A colour field: per-cell values, the colour map that suits it, and the colour bar label.
struct ColorField {
  std::vector<double> values;
  render::ColorMapKind kind = render::ColorMapKind::WhiteRed;
  std::string label;
};

// The field named `name`: "activator" (species A: concentration m/v), "inhibitor" (species I),
// "curvature" (a field named curvature if given, else analysis::mean_curvature), "id" (stable ids,
// categorical), "parent", "volume", a species name, or any of `fields` by name (species also
// match fields "<S>", "conc_<S>", "rho_<S>"). Throws InvalidInput naming `source`, the field and
// what is available when the tissue has no such field.
ColorField cell_color_field(const Tissue& t, const Geometry& g, const std::string& name, const CellFields& fields = {},
                            const std::string& source = "tissue");

// The names cell_color_field accepts for this tissue (for messages and --help).
std::vector<std::string> available_color_fields(const Tissue& t, const CellFields& fields = {});

// The colour field `auto` stands for: `species` when the tissue carries it ("A" as "activator";
// e.g. a run's output.species), else activator (species A), else the tissue's first species,
// else id.
std::string auto_color_field(const Tissue& t, const CellFields& fields = {}, const std::string& species = "");

// "WIDTHxHEIGHT" -> width, height. Throws InvalidInput naming `what` (e.g. "--size",
// "output.frames.size") for a malformed or non-positive size.
void parse_image_size(const std::string& text, int& width, int& height, const std::string& what = "size");

// The run loop's frame writer: extract, draw (one OSMesa renderer per thread), write PNG.
// An unset colour range is taken from all cells (not only the visible ones), so frames of one
// view share a meaning only when the caller fixes opt.scale.lo/hi.
void render_tissue_png(const Tissue& t, const Geometry& g, const std::vector<double>& cell_scalar,
                       const render::FrameOptions& opt, const std::string& path);

}  // namespace tv
