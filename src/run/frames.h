// Frames of a run ([output.frames]): the scene's table read into the renderer's FrameSpec,
// and the movie made from the frames.
#pragma once
#include <string>

#include "src/render_extract.h"
#include "src/scene/scene.h"

namespace tv {

// Reads [output.frames] (color, view, size). Throws InvalidInput naming the key.
FrameSpec frame_spec(const scene::Scene& sc);

// frames_dir/frame_*.png -> out_mp4 when ffmpeg is installed; otherwise says so on stderr.
void make_movie(const std::string& frames_dir, const std::string& out_mp4);

}  // namespace tv
