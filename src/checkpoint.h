// Checkpoints: the exact restart state of a run, as text with hexadecimal floats (%a), so
// every double round-trips bit for bit. Written atomically and durably: a temporary file in the
// same folder (never the final name), fsync, rename onto the final name, fsync of the folder;
// a kill -9 at any moment leaves either the old file or the new one (and maybe a stray
// "<name>.tmp.<pid>").
//
// Format 2 (current): the module restart state and every random stream's state are "extra"
// lines (src/module_state.h, keys "mechanics.*", "turing.*", "rng.<purpose>"). Format 1 (before
// independent streams) had one "rng" line, the single stream every consumer shared; it is still
// read (its tissue and state are valid for restart = "new", check, analyze, render), but a run
// refuses to "continue" it, since its random stream cannot be continued under the new scheme.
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
  int format = 2;         // checkpoint format read (1: one shared stream in rng_state)
  std::string rng_state;  // format 1 only: the shared std::mt19937_64 state as its stream text
  std::map<std::string, std::string> extra;  // module and stream state (src/module_state.h)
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
