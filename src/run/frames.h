// Frames of a run ([output.frames]): which field, which view, what size, and what stays fixed
// from frame to frame (colour range, camera) so that a movie neither flickers nor zooms; drawn
// by the renderer.
#pragma once
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "render/frame.h"
#include "src/scene/scene.h"
#include "src/scene/sections.h"  // FrameRange, FrameCamera

namespace tv {

struct FrameSpec {
  std::string color = "activator";
  std::string cmap;  // output.frames.cmap: a colour map name, or empty for the field's own
  render::FrameOptions options;
  FrameRange range = FrameRange::First;
  FrameCamera camera = FrameCamera::First;
  double fps = 10;
  // What the last frame was drawn with (set by write_frame), for tests and messages.
  render::ColorScale last_scale;
  render::CameraMatrices last_camera;
  int frames_written = 0;
};

// Reads [output.frames] (size "WxH", view, colour map, range, camera, zoom, fps). Throws
// InvalidInput naming the key.
FrameSpec frame_spec(const scene::Scene& sc);

// The per-cell values of the frame's colour field; `curvature` is the run's analysis value.
std::vector<double> frame_scalar(FrameSpec& spec, const Tissue& t, const Geometry& g,
                                 const std::vector<double>& curvature);

// Draws one frame with a "t = ..." label to `path` (PNG or JPEG by its extension). The first
// frame fixes the range (range = first) and the camera (camera = first) for the later ones.
void write_frame(FrameSpec& spec, const Tissue& t, const Geometry& g, const std::vector<double>& scalar,
                 double time, const std::string& path);

// frames/*.png -> movie.mp4 at `fps` when ffmpeg is installed; otherwise says so on stderr.
void make_movie(const std::string& frames_dir, const std::string& out_mp4, double fps = 10.0);

}  // namespace tv
