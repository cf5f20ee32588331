// Progress on stderr wherever it goes: a live line on a terminal, plain lines every N seconds in a
// log file (tested by running the binary with stderr to a file), nothing with --quiet; and a run's
// frames, which share one colour range and camera.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "render/camera.h"
#include "render/renderer.h"
#include "src/run/progress.h"
#include "tests/test_files.h"

namespace fs = std::filesystem;
using namespace tv;

namespace {

fs::path tmp_dir() {
  const fs::path d = fs::temp_directory_path() / ("tv_test_progress_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

using tv::test::slurp;

// What a Progress wrote to a temporary file.
std::string captured(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[512];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, f)) s.append(buf, n);
  std::fclose(f);
  return s;
}

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(Progress, PlainLinesEveryIntervalWithRateTimeLeftAndError) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressOptions o;
  o.out = f;
  o.terminal = false;
  o.every_s = 10;
  Progress p(o, 0.0, 100.0);
  EXPECT_FALSE(p.terminal());
  // Samples at wall 1, 5, 12, 15 s: lines at 1 and 12 (10 s apart), then finish adds the last.
  p.update({10, 200, 20, std::nullopt}, 1.0);
  p.update({20, 200, 40, std::nullopt}, 5.0);
  p.update({25, 210, 60, 2.5e-5}, 12.0);
  p.update({30, 220, 75, std::nullopt}, 15.0);
  p.finish(15.0);
  EXPECT_EQ(p.lines_printed(), 3);
  const std::string out = captured(f);
  EXPECT_EQ(count(out, "progress: "), 3) << out;
  EXPECT_EQ(count(out, "\r"), 0) << out;
  // The line at wall 12 s: t = 25 of 100 -> 25 %, 60 steps / 12 s = 5 steps/s, time left from
  // the model-time rate: 12 s * 75 / 25 = 36 s; the error estimate as given.
  EXPECT_NE(
      out.find(
          "progress: t = 25 / 100 (25%)  cells 210  steps/s 5  elapsed 12 s  left ~36 s  error 2.5e-05\n"),
      std::string::npos)
      << out;
  // The last line: wall 15 s at t = 30: 15 * 70 / 30 = 35 s left; no error given.
  EXPECT_NE(out.find("t = 30 / 100 (30%)  cells 220  steps/s 5  elapsed 15 s  left ~35 s\n"),
            std::string::npos)
      << out;
}

TEST(Progress, LiveLineOnATerminalAndNothingWhenQuiet) {
  std::FILE* f = std::tmpfile();
  ProgressOptions o;
  o.out = f;
  o.terminal = true;
  Progress p(o, 50.0, 150.0);  // a restart from t = 50: time left from the part run so far
  p.update({100, 10, 5, std::nullopt}, 2.0);
  p.update({101, 10, 6, std::nullopt}, 2.01);  // within 0.1 s of the last redraw: skipped
  p.finish(4.0);
  const std::string out = captured(f);
  EXPECT_EQ(out.find("progress:"), std::string::npos) << out;
  EXPECT_EQ(count(out, "\r"), 2) << out;  // the redraw and the final redraw
  EXPECT_EQ(out.back(), '\n');
  EXPECT_NE(out.find("left ~2 s"), std::string::npos) << out;  // 2 s for 50 of 100 units left

  std::FILE* q = std::tmpfile();
  o.out = q;
  o.quiet = true;
  for (bool term : {true, false}) {
    o.terminal = term;
    Progress s(o, 0, 1);
    s.update({0.5, 1, 1, 1e-3}, 100.0);
    s.finish(200.0);
  }
  EXPECT_EQ(captured(q), "");
  EXPECT_EQ(human_duration(42), "42 s");
  EXPECT_EQ(human_duration(216), "3.6 min");
  EXPECT_EQ(human_duration(3 * 3600), "3.0 h");
}

namespace {
const char* kScene = R"(
[run]
t_end = 3
seed = 2
[tissue]
kind = "sheet"
cells = 40
[turing]
integrator = "ros2"
dt = 0.05
[output]
every = 1
cells = false
adjacency = false
vtu = false
checkpoint = false
[output.frames]
size = "200x150"
)";

int run_binary(const std::string& args, const fs::path& err) {
  const std::string cmd = std::string(TV_BINARY) + " run " + args + " > /dev/null 2> " + err.string();
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST(Progress, RunWithStderrToAFilePrintsPlainLines) {
  const fs::path d = tmp_dir();
  const fs::path scene = d / "s.toml", plain = d / "plain.toml", err = d / "err.txt";
  std::ofstream(scene) << kScene;
  const std::string text = kScene;
  std::ofstream(plain) << text.substr(0, text.find("[output.frames]"));  // no frames: no OpenGL start-up
  // A tiny interval: a line at every step (3 steps of 1 time unit), none of them a '\r' redraw.
  ASSERT_EQ(run_binary(scene.string() + " --out " + (d / "a").string() + " --progress-every 0", err), 0)
      << slurp(err);
  const std::string log = slurp(err);
  EXPECT_GE(count(log, "progress: t = "), 3) << log;
  EXPECT_NE(log.find("progress: t = 3 / 3 (100%)  cells "), std::string::npos) << log;
  EXPECT_NE(log.find("left ~0 s"), std::string::npos) << log;
  EXPECT_EQ(log.find('\r'), std::string::npos) << log;
  // The default interval (30 s) leaves the first line and the last; --quiet silences them.
  ASSERT_EQ(run_binary(plain.string() + " --out " + (d / "b").string(), err), 0);
  EXPECT_EQ(count(slurp(err), "progress: "), 2) << slurp(err);
  ASSERT_EQ(run_binary(plain.string() + " --out " + (d / "c").string() + " --quiet", err), 0);
  EXPECT_EQ(slurp(err).find("progress"), std::string::npos) << slurp(err);

  // The run's frames: the pattern changes between t = 0 and t = 3, but the colour bar and its
  // tick labels (range fixed from the first frame) have the same pixels.
  const render::Image f0 = render::read_png((d / "a/frames/frame_0000.png").string());
  const render::Image f3 = render::read_png((d / "a/frames/frame_0003.png").string());
  render::FrameOptions o;
  o.width = 200, o.height = 150;
  const render::FrameLayout L = render::frame_layout(o);
  bool scene_differs = false, bar_same = true;
  const int below_time = L.text_pad + render::text_metrics(L.text_px).height();
  for (int y = below_time; y < f0.height; ++y)
    for (int x = 0; x < f0.width; ++x) {
      const bool same = std::equal(f0.at(x, y), f0.at(x, y) + 3, f3.at(x, y));
      if (x < L.bar_x0)
        scene_differs |= !same;  // the scene ends at bar_x0
      else
        bar_same &= same;
    }
  EXPECT_TRUE(scene_differs) << "the concentrations did not change: the test shows nothing";
  EXPECT_TRUE(bar_same);
  fs::remove_all(d);
}
