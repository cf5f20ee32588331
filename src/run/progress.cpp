#include "src/run/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace tv {

std::string human_duration(double s) {
  char b[32];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 90)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 90 * 60)
    std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else if (s < 48 * 3600)
    std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  else
    std::snprintf(b, sizeof b, "%.1f d", s / 86400);
  return b;
}

Progress::Progress(const ProgressOptions& opt, double t0, double t_end)
    : opt_(opt), t0_(t0), t_end_(t_end), start_(std::chrono::steady_clock::now()) {
  terminal_ = opt.terminal ? *opt.terminal : (opt.out && ::isatty(::fileno(opt.out)));
}

std::string Progress::line(const ProgressSample& s, double wall) const {
  const double frac = t_end_ > t0_ ? std::clamp((s.t - t0_) / (t_end_ - t0_), 0.0, 1.0) : 1.0;
  const double done = t_end_ > 0 ? std::clamp(s.t / t_end_, 0.0, 1.0) : 1.0;
  char b[256];
  int n =
      std::snprintf(b, sizeof b, "t = %.4g / %.4g (%.0f%%)  cells %d  steps/s %.3g  elapsed %s", s.t, t_end_,
                    100 * done, s.cells, wall > 0 ? s.steps / wall : 0.0, human_duration(wall).c_str());
  // Time left from the model-time rate so far (steps may change size; model time is what ends).
  const std::string left = frac > 0 ? human_duration(wall * (1 - frac) / frac) : "?";
  n += std::snprintf(b + n, sizeof b - n, "  left ~%s", left.c_str());
  if (s.error_estimate) std::snprintf(b + n, sizeof b - n, "  error %.2g", *s.error_estimate);
  return b;
}

void Progress::update(const ProgressSample& s) {
  update(s, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
}

void Progress::update(const ProgressSample& s, double wall) {
  if (opt_.quiet || !opt_.out) return;
  last_ = s;
  last_printed_ = false;
  const double interval = terminal_ ? 0.1 : opt_.every_s;
  if (wall - last_print_ < interval) return;
  last_print_ = wall;
  last_printed_ = true;
  if (terminal_) {
    std::fprintf(opt_.out, "\r  %s   ", line(s, wall).c_str());
    pending_live_ = true;
  } else {
    std::fprintf(opt_.out, "progress: %s\n", line(s, wall).c_str());
  }
  std::fflush(opt_.out);
  ++lines_;
}

void Progress::finish() {
  finish(std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
}

void Progress::finish(double wall) {
  if (opt_.quiet || !opt_.out) return;
  if (terminal_) {
    if (last_) std::fprintf(opt_.out, "\r  %s   ", line(*last_, wall).c_str());
    if (last_ || pending_live_) std::fprintf(opt_.out, "\n");
  } else if (last_ && !last_printed_) {
    std::fprintf(opt_.out, "progress: %s\n", line(*last_, wall).c_str());
    ++lines_;
  }
  pending_live_ = false;
  last_.reset();
  std::fflush(opt_.out);
}

}  // namespace tv
