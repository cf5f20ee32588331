#include "src/run/frames.h"

#include <iostream>

#include "render/movie.h"
#include "src/render_extract.h"

namespace tv {

FrameSpec frame_spec(const scene::Scene& sc) {
  FrameSpec f;
  f.color = sc.text("output.frames", "color");
  int w = 0, h = 0;
  parse_image_size(sc.text("output.frames", "size"), w, h, sc.source() + ": output.frames.size");
  f.options.width = w;
  f.options.height = h;
  f.options.view = sc.text("output.frames", "view") == "internal" ? render::View::Internal : render::View::External;
  return f;
}

std::vector<double> frame_scalar(FrameSpec& spec, const Tissue& t, const Geometry& g,
                                 const std::vector<double>& curvature) {
  const CellFields fields{{"curvature", curvature}};
  const ColorField cf = cell_color_field(t, g, spec.color, fields, "output.frames.color");
  spec.options.scale.kind = cf.kind;
  spec.options.colorbar_label = cf.label;
  return cf.values;
}

void write_frame(const FrameSpec& spec, const Tissue& t, const Geometry& g, const std::vector<double>& scalar,
                 double time, const std::string& path) {
  render::FrameOptions o = spec.options;
  o.time = time;
  render_tissue_png(t, g, scalar, o, path);
}

void make_movie(const std::string& frames_dir, const std::string& out_mp4) {
  if (!render::ffmpeg_available()) {
    std::cerr << "note: ffmpeg is not installed, so no movie was made (apt-get install ffmpeg); the frames are in "
              << frames_dir << "\n";
    return;
  }
  render::make_movie(frames_dir + "/frame_*.png", out_mp4);
}

}  // namespace tv
