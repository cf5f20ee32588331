// Progress of a long run on stderr, wherever stderr goes. On a terminal: one live line redrawn
// with '\r' (at most ~10 times a second). Elsewhere (a log file, nohup, SLURM, a notebook): a plain
// line every `every_s` seconds of wall time, which log files keep:
//   progress: t = 12.5 / 100 (12%)  cells 412  steps/s 85.3  elapsed 31 s  left ~3.6 min  error 2.1e-05
// (`error` only when an estimate is given). quiet silences both.
#pragma once
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

namespace tv {

struct ProgressOptions {
  bool quiet = false;
  double every_s = 30;           // plain lines: seconds between lines (0: at every update)
  std::optional<bool> terminal;  // unset: isatty(fileno(out))
  std::FILE* out = stderr;
};

// One progress sample: model time, cells, the run's step count, and optionally an estimate of the
// numerical error (printed as given).
struct ProgressSample {
  double t = 0;
  int cells = 0;
  long steps = 0;
  std::optional<double> error_estimate;
};

class Progress {
 public:
  // t0: the model time the run starts from (a restart's checkpoint time), t_end: its end.
  Progress(const ProgressOptions& opt, double t0, double t_end);
  // Reports a sample taken now (wall clock), or at `wall_s` seconds after construction (tests).
  void update(const ProgressSample& s);
  void update(const ProgressSample& s, double wall_s);
  // The run ended (normally or not): ends the live line; the plain form prints a last line.
  void finish();
  void finish(double wall_s);
  // The line a sample gives (without "\r" or "\n"): what both forms print.
  std::string line(const ProgressSample& s, double wall_s) const;
  bool terminal() const { return terminal_; }
  int lines_printed() const { return lines_; }

 private:
  ProgressOptions opt_;
  bool terminal_ = false;
  double t0_, t_end_;
  std::chrono::steady_clock::time_point start_;
  double last_print_ = -1e300;
  bool pending_live_ = false;  // a live line is on screen without its newline
  std::optional<ProgressSample> last_;
  bool last_printed_ = false;  // the last sample's line is out already
  int lines_ = 0;
};

// "42 s", "3.6 min", "2.1 h": a duration for people.
std::string human_duration(double seconds);

}  // namespace tv
