// What a run says about its own accuracy: the error-estimate block of summary.json and the
// final progress line (docs/turing.md "Error estimate", docs/mechanics.md).
#pragma once
#include <string>

#include "src/mechanics/mechanics.h"
#include "src/turing/turing.h"

namespace tv {

struct RunErrorEstimate {
  bool chemistry = false, mechanics = false;
  chem::ErrorEstimate chem;
  mech::ErrorEstimate mech;
};

// Collects the modules' estimates (nullptr: module off). mech_carried: the estimate of mechanics
// modules replaced by stages earlier in the run (added to the current one).
RunErrorEstimate collect_error_estimate(const chem::Turing* turing, const mech::Mechanics* mechanics,
                                        double mech_carried);
// "error_estimate": {...} (no trailing comma), for summary.json.
std::string error_estimate_json(const RunErrorEstimate& e);
// One line for stderr: "done: t = 100 / 100, CPU 1.2 s; error estimate: chemistry 3e-3 (0.1% of max rho) ..."
std::string final_progress_line(const RunErrorEstimate& e, double t, double t_end, double cpu_s, bool failed);

}  // namespace tv
