// Frames of a run ([output.frames]): which field, which view, what size; drawn by the renderer.
#pragma once
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/tissue.h"
#include "render/frame.h"
#include "src/scene/scene.h"

namespace tv {

struct FrameSpec {
  std::string color = "activator";
  render::FrameOptions options;
};

// Reads [output.frames] (size "WxH", view, colour range). Throws InvalidInput naming the key.
FrameSpec frame_spec(const scene::Scene& sc);

// The per-cell values of the frame's colour field; `curvature` is the run's analysis value.
std::vector<double> frame_scalar(FrameSpec& spec, const Tissue& t, const Geometry& g,
                                 const std::vector<double>& curvature);

// Draws one frame with a "t = ..." label.
void write_frame(const FrameSpec& spec, const Tissue& t, const Geometry& g, const std::vector<double>& scalar,
                 double time, const std::string& path);

// frames/*.png -> movie.mp4 when ffmpeg is installed; otherwise says so on stderr.
void make_movie(const std::string& frames_dir, const std::string& out_mp4);

}  // namespace tv
