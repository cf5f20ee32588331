#include "render/movie.h"

#include <glob.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace tv::render {

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

bool ffmpeg_available() {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    const std::filesystem::path p = std::filesystem::path(dir) / "ffmpeg";
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0) return true;
  }
  return false;
}

void make_movie(const std::string& frames_glob, const std::string& out_mp4, double fps) {
  if (!ffmpeg_available())
    throw std::runtime_error("make_movie: ffmpeg is not installed (not found on PATH); the PNG frames '" +
                             frames_glob + "' are kept — install ffmpeg (apt-get install ffmpeg) to make " + out_mp4);
  if (!(fps > 0)) throw std::runtime_error("make_movie: fps must be > 0");
  glob_t g{};
  const int rc = ::glob(frames_glob.c_str(), 0, nullptr, &g);
  std::vector<std::string> frames(g.gl_pathv, g.gl_pathv + (rc == 0 ? g.gl_pathc : 0));
  globfree(&g);
  if (frames.empty()) throw std::runtime_error("make_movie: no frame matches '" + frames_glob + "'");
  // A concat list keeps the frames' name order without relying on ffmpeg's own glob support.
  const std::string list = out_mp4 + ".frames.txt";
  {
    FILE* f = std::fopen(list.c_str(), "w");
    if (!f) throw std::runtime_error("make_movie: cannot write '" + list + "'");
    for (const auto& fr : frames) {
      const std::string abs = std::filesystem::absolute(fr).string();
      std::fprintf(f, "file %s\nduration %.9g\n", shell_quote(abs).c_str(), 1.0 / fps);
    }
    // The concat demuxer ignores the last duration unless the last file is repeated.
    std::fprintf(f, "file %s\n", shell_quote(std::filesystem::absolute(frames.back()).string()).c_str());
    std::fclose(f);
  }
  const std::string log = out_mp4 + ".ffmpeg.log";
  std::ostringstream cmd;
  cmd << "ffmpeg -y -hide_banner -loglevel error -f concat -safe 0 -i " << shell_quote(list)
      << " -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white' -r " << fps
      << " -c:v libx264 -pix_fmt yuv420p -movflags +faststart " << shell_quote(out_mp4) << " > " << shell_quote(log)
      << " 2>&1";
  const int status = std::system(cmd.str().c_str());
  std::remove(list.c_str());
  if (status != 0) {
    std::string tail;
    if (FILE* f = std::fopen(log.c_str(), "r")) {
      std::array<char, 512> buf{};
      while (std::fgets(buf.data(), buf.size(), f)) tail += buf.data();
      std::fclose(f);
    }
    if (tail.size() > 1500) tail = tail.substr(tail.size() - 1500);
    throw std::runtime_error("make_movie: ffmpeg failed making '" + out_mp4 + "':\n" + tail);
  }
  std::remove(log.c_str());
}

}  // namespace tv::render
