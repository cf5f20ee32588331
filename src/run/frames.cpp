#include "src/run/frames.h"

#include <cmath>
#include <iostream>

#include "render/camera.h"
#include "render/movie.h"
#include "render/renderer.h"
#include "src/render_extract.h"
#include "src/scene/module_params.h"

namespace tv {

FrameSpec frame_spec(const scene::Scene& sc) {
  const std::string S = "output.frames";
  const std::string where = sc.source() + ": " + S + ".";
  const scene::FramesParams p = scene::frames_params(sc);
  const std::string species = scene::output_params(sc).species;
  FrameSpec f;
  f.color = p.color;
  if (f.color == "activator" && species != "A") f.color = species;
  int w = 0, h = 0;
  parse_image_size(p.size, w, h, where + "size");
  f.options.width = w;
  f.options.height = h;
  f.options.view = p.view == scene::FrameView::Internal ? render::View::Internal : render::View::External;
  f.cmap = p.cmap;
  if (!f.cmap.empty()) render::parse_colormap(f.cmap, where + "cmap");  // fail before the run starts
  f.range = p.range;
  if (f.range == FrameRange::Fixed) {
    if (!p.range_min || !p.range_max)
      throw InvalidInput(where + "range = \"fixed\" needs range_min and range_max");
    f.options.scale.lo = *p.range_min;
    f.options.scale.hi = *p.range_max;
    if (!(f.options.scale.hi > f.options.scale.lo))
      throw InvalidInput(where + "range_max must be greater than range_min");
  } else if (p.range_min || p.range_max) {
    throw InvalidInput(where + "range_min/range_max are used only with range = \"fixed\" (range is \"" +
                       p.range.name() + "\")");
  }
  f.camera = p.camera;
  f.options.camera.zoom = p.zoom;
  f.fps = p.fps;
  return f;
}

std::vector<double> frame_scalar(FrameSpec& spec, const Tissue& t, const Geometry& g,
                                 const std::vector<double>& curvature) {
  const CellFields fields{{"curvature", curvature}};
  const ColorField cf = cell_color_field(t, g, spec.color, fields, "output.frames.color");
  spec.options.scale.kind = spec.cmap.empty() ? cf.kind : render::parse_colormap(spec.cmap, "output.frames.cmap");
  spec.options.colorbar_label = cf.label;
  return cf.values;
}

void write_frame(FrameSpec& spec, const Tissue& t, const Geometry& g, const std::vector<double>& scalar,
                 double time, const std::string& path) {
  render::FrameOptions o = spec.options;
  o.time = time;
  // An unset range comes from all cells (not only the visible ones).
  o.scale.resolve(scalar.data(), scalar.data() + scalar.size());
  if (spec.range == FrameRange::First) spec.options.scale = o.scale;
  const render::RenderMesh m = extract_render_mesh(t.topo, t.X, g, scalar, o);
  const render::CameraMatrices cam = render::frame_camera(o, m);
  if (spec.camera == FrameCamera::First && !spec.options.fixed_camera) {
    spec.options.fixed_camera = cam;
    // The internal view's cut stays where the first frame had it.
    if (!spec.options.clip.point) spec.options.clip.point = m.frame_centre;
  }
  render::write_image(path, render::thread_renderer().render(m, o));
  spec.last_scale = o.scale;
  spec.last_camera = cam;
  ++spec.frames_written;
}

void make_movie(const std::string& frames_dir, const std::string& out_mp4, double fps) {
  if (!render::ffmpeg_available()) {
    std::cerr << "note: ffmpeg is not installed, so no movie was made (apt-get install ffmpeg); the frames are in "
              << frames_dir << "\n";
    return;
  }
  render::make_movie(frames_dir + "/frame_*.png", out_mp4, fps);
}

}  // namespace tv
