// The paper's morphology categories (Okuda et al. 2018, Fig. 8b; rules and their origin: figures/README.md, "Class") from
// the measures of morphology.h: one class per tissue, with the counts that decided it.
//
//   thin_tube / thick_tube  protrusions longer than wide (tubes) are at least as many as the
//                           rounder ones; thin or thick by the tubes' median diameter
//   protrusion              spherical protrusions or branching: protrusions that are not tubes
//                           but stand out (aspect >= bump_aspect, or >= 2 tips)
//   undulation              no such protrusion, but the surface's radial RMS deviation is large
//   none                    a sphere up to cell-scale roughness
#pragma once
#include <string>

#include "src/analysis/morphology.h"

namespace tv::analysis {

struct ClassifyParams {
  // A protrusion at least min_length high (model lengths; a cell is ~1) with length / diameter
  // at or above tube_aspect is a tube; one with aspect at or above bump_aspect, or with >= 2
  // tips, is a rounded (spherical or branched) protrusion; lower or flatter ones are low bumps,
  // part of an undulation. (morphology.h finds protrusions from 1 cell high: one or two cells
  // above the base sphere are the scale of the undulated surfaces of Fig. 7.)
  double tube_aspect = 1.0;
  double bump_aspect = 0.5;
  double min_length = 2.0;
  // Median tube diameter at or above this: thick. 6 ~ the geometric mean of the thin and thick
  // tube diameters measured in figures/fig5 (4.27 and 8.71, results.md), whose ratio the paper
  // puts at ~1.8 (the activator spot size scales like chi^(1/4)).
  double thick_diameter = 6.0;
  // Undulation index (RMS of (r - mean r) / mean r) at or above this: undulated. Between a
  // 1000-cell builder vesicle (1e-4) and 12 sub-threshold bumps 0.9 cells high on it (0.022,
  // tests/test_classify.cpp); the grown tissues of figures/fig8/diagram.csv have 0.028 .. 0.15.
  double undulation_min = 0.015;
};

enum class MorphClass { none, undulation, protrusion, thin_tube, thick_tube };

struct Classification {
  MorphClass cls = MorphClass::none;
  int tubes = 0;             // protrusions with length >= min_length and aspect >= tube_aspect
  int rounded = 0;           // the other ones >= min_length with aspect >= bump_aspect or >= 2 tips
  int low_bumps = 0;         // the rest (lower than min_length, or flat with one tip)
  double tube_diameter = 0;  // median diameter of the tubes (0 without tubes)
  std::string reason;        // one line: the rule that decided
};

// Throws InvalidInput when a parameter is out of range or NaN (named in the message).
void validate(const ClassifyParams& p);
Classification classify(const Morphology& m, const ClassifyParams& p = {});
const char* class_name(MorphClass c);  // "none", "undulation", "protrusion", "thin_tube", "thick_tube"

}  // namespace tv::analysis
