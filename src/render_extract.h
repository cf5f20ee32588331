// From a tissue to the renderer's plain mesh: which faces a view shows, their fan triangles
// (face centre + edges, as the geometry pass triangulates them), outward shading normals,
// the cell outlines, and the per-cell scalar fields a frame can be coloured by.
#pragma once
#include <limits>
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

// "WIDTHxHEIGHT" -> width, height. Throws InvalidInput naming `what` (e.g. "--size",
// "output.frames.size") for a malformed or non-positive size.
void parse_image_size(const std::string& text, int& width, int& height, const std::string& what = "size");

// A scene's [output.frames] table: colour field, view, size ("800x600"), optional fixed range.
struct FrameSpec {
  std::string color = "activator";
  std::string view = "external";  // external | internal
  std::string size = "800x600";
  double range_lo = std::numeric_limits<double>::quiet_NaN();  // NaN: each frame's own range
  double range_hi = std::numeric_limits<double>::quiet_NaN();
};

// Frame options for a spec (size, view, colour map of the field, label). Throws InvalidInput
// naming the output.frames key that is wrong.
render::FrameOptions frame_options(const FrameSpec& spec);

// One frame of a run: colours by spec.color (cell_color_field), draws "t = time", writes path.
// Throws InvalidInput for an unknown field (e.g. activator in a scene without [turing]).
void write_run_frame(const Tissue& t, const Geometry& g, const FrameSpec& spec, double time, const std::string& path);

// The run loop's frame writer: extract, draw (one OSMesa renderer per thread), write PNG.
// An unset colour range is taken from all cells (not only the visible ones), so frames of one
// view share a meaning only when the caller fixes opt.scale.lo/hi.
void render_tissue_png(const Tissue& t, const Geometry& g, const std::vector<double>& cell_scalar,
                       const render::FrameOptions& opt, const std::string& path);

}  // namespace tv
