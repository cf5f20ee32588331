#include "src/run/frames.h"

#include <iostream>

#include "render/movie.h"

namespace tv {

FrameSpec frame_spec(const scene::Scene& sc) {
  FrameSpec f;
  f.color = sc.text("output.frames", "color");
  f.view = sc.text("output.frames", "view");
  f.size = sc.text("output.frames", "size");
  frame_options(f);  // validates the size and view now, not at the first frame
  return f;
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
