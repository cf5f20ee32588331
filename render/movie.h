// A time series of PNG frames -> MP4 through ffmpeg, when ffmpeg is installed.
#pragma once
#include <string>

namespace tv::render {

// True when an `ffmpeg` executable is on PATH.
bool ffmpeg_available();

// Encodes the frames matching `frames_glob` (a shell glob such as "run/frames/frame_*.png",
// taken in name order) into `out_mp4` (H.264, yuv420p, `fps` frames per second; odd sizes are
// padded to even). Throws std::runtime_error with a clear message when ffmpeg is not installed,
// when no frame matches, or when ffmpeg fails (its last output lines are included).
void make_movie(const std::string& frames_glob, const std::string& out_mp4, double fps = 10.0);

}  // namespace tv::render
