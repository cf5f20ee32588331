// Checkpoints: the exact restart state of a run, as text with hexadecimal floats (%a), so
// every double round-trips bit for bit. Written atomically (temporary name, then rename).
#pragma once
#include <map>
#include <string>

#include "geometry/tissue.h"

namespace tv {

struct RunClock {
  double t = 0;            // model time
  long step = 0;           // steps taken
  int next_output = 0;     // index of the next output
  double next_output_t = 0;
  std::string rng_state;   // std::mt19937_64 state as its stream text
  std::map<std::string, std::string> extra;  // module state (key -> text), e.g. adaptive step sizes
};

struct Checkpoint {
  Tissue tissue;
  RunClock clock;
  std::string scene;  // the resolved scene text the run was started with
};

void write_checkpoint(const std::string& path, const Tissue& t, const RunClock& clock, const std::string& scene);

// Throws ReadError (cannot read, not a checkpoint, truncated) or InvalidInput (bad network),
// naming the file and the line.
Checkpoint read_checkpoint(const std::string& path);

// True when the file starts with the checkpoint magic line.
bool is_checkpoint(const std::string& path);

}  // namespace tv
