// The pieces of a run's set-up (src/run/simulation.cpp): the run folder, the initial tissue,
// its warnings, a stage's settings.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "geometry/tissue.h"
#include "src/checkpoint.h"
#include "src/run/run.h"
#include "src/scene/scene.h"

namespace tv::run {

// Picks the run folder and makes sure nothing already there is overwritten by accident.
std::string prepare_dir(const scene::Scene& sc, const RunOptions& opt);
// The tissue the scene describes; a checkpoint's clock and state go to `cp`.
Tissue make_tissue(const scene::Scene& sc, std::optional<Checkpoint>& cp);
// Warnings about the initial tissue, printed and kept for summary.json: cells far from v_ref in
// volume (wrong units), cells that share no face (a tissue that is not joined).
std::vector<std::string> tissue_warnings(const scene::Scene& sc, const Tissue& T);
// A stage's `set` entries and its growth-mode actions, written into the scene.
void apply_stage_settings(scene::Scene& sc, const scene::Stage& st);
double peak_rss_mb();
// Process CPU time in seconds (every thread, so a threaded step shows CPU > wall).
double process_cpu_seconds();
// glibc's allocator (no-op elsewhere): blocks up to 32 MB from the heap instead of mmap, and freed
// heap memory kept instead of returned to the system. Without it every topology change
// reallocates the per-face and per-corner arrays whose sizes changed (Eigen resizes by free and
// malloc) and glibc serves them with fresh mmap'd pages, so each is page-faulted in again: ~1.3 ms
// of a 34 ms coupled step with growth at 8000 cells (docs/performance.md "Allocator"). The
// numbers are the same bits either way; the process keeps its peak heap.
void keep_freed_memory();

}  // namespace tv::run
