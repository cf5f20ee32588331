// frames/frame_NNNN.png ([output.frames]) and, at a run's good end, movie.mp4 (output.frames.movie).
#include "src/run/frames.h"

#include <filesystem>

#include "src/run/observer.h"

namespace tv::run {
namespace {

class FramesObserver final : public Observer {
 public:
  FramesObserver(std::string dir, FrameSpec spec, bool movie)
      : dir_(std::move(dir)), spec_(std::move(spec)), movie_(movie) {}
  void write(const Output& o) override {
    std::vector<double> scalar = frame_scalar(spec_, o.T, o.g, o.curvature());
    std::error_code ec;
    std::filesystem::create_directories(dir_ + "/frames", ec);
    write_frame(spec_, o.T, o.g, scalar, o.t, dir_ + "/frames/" + numbered("frame", o.n, ".png"));
  }
  void finish(bool ok, const topo::OpStats&) override {
    if (movie_ && ok) make_movie(dir_ + "/frames", dir_ + "/movie.mp4", spec_.fps);
  }

 private:
  std::string dir_;
  FrameSpec spec_;
  bool movie_;
};

// Called by make_frames_observer (registry.cpp) when the scene has [output.frames].
std::unique_ptr<Observer> make_rendered_frames(const ObserverSetup& s) {
  return std::make_unique<FramesObserver>(s.dir, frame_spec(s.sc), s.sc.boolean("output.frames", "movie"));
}

// Linking this file (the tvframes object library) makes frames available to the run.
[[maybe_unused]] const bool registered = (frames_observer_maker() = &make_rendered_frames, true);

}  // namespace

}  // namespace tv::run
