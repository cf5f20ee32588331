#include "src/analysis/classify.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "geometry/types.h"

namespace tv::analysis {

void validate(const ClassifyParams& p) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InvalidInput("classify: " + what);
  };
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  need(pos(p.tube_aspect), "tube_aspect must be finite and > 0");
  need(std::isfinite(p.min_length) && p.min_length >= 0, "min_length must be finite and >= 0");
  need(std::isfinite(p.bump_aspect) && p.bump_aspect >= 0 && p.bump_aspect <= p.tube_aspect,
       "bump_aspect must be in [0, tube_aspect]");
  need(pos(p.thick_diameter), "thick_diameter must be finite and > 0");
  need(pos(p.undulation_min), "undulation_min must be finite and > 0");
}

const char* class_name(MorphClass c) {
  switch (c) {
    case MorphClass::none:
      return "none";
    case MorphClass::undulation:
      return "undulation";
    case MorphClass::protrusion:
      return "protrusion";
    case MorphClass::thin_tube:
      return "thin_tube";
    case MorphClass::thick_tube:
      return "thick_tube";
  }
  return "?";
}

Classification classify(const Morphology& m, const ClassifyParams& p) {
  validate(p);
  Classification c;
  std::vector<double> diam;
  for (const auto& pr : m.protrusions) {
    if (pr.length < p.min_length) {
      ++c.low_bumps;
    } else if (pr.aspect >= p.tube_aspect) {
      ++c.tubes;
      diam.push_back(pr.diameter);
    } else if (pr.aspect >= p.bump_aspect || pr.tips >= 2) {
      ++c.rounded;
    } else {
      ++c.low_bumps;
    }
  }
  char buf[256];
  if (c.tubes > 0 && c.tubes >= c.rounded) {
    std::sort(diam.begin(), diam.end());
    const std::size_t n = diam.size();
    c.tube_diameter = n % 2 ? diam[n / 2] : 0.5 * (diam[n / 2 - 1] + diam[n / 2]);
    c.cls = c.tube_diameter >= p.thick_diameter ? MorphClass::thick_tube : MorphClass::thin_tube;
    std::snprintf(buf, sizeof buf,
                  "%d tube(s) >= %d rounded protrusion(s); median tube diameter %.3g %s %.3g", c.tubes,
                  c.rounded, c.tube_diameter, c.cls == MorphClass::thick_tube ? ">=" : "<", p.thick_diameter);
  } else if (c.rounded > 0) {
    c.cls = MorphClass::protrusion;
    std::snprintf(buf, sizeof buf, "%d rounded or branched protrusion(s) > %d tube(s)", c.rounded, c.tubes);
  } else if (m.undulation >= p.undulation_min) {
    c.cls = MorphClass::undulation;
    std::snprintf(buf, sizeof buf,
                  "no protrusion >= %.3g high and aspect >= %.3g; undulation %.3g >= %.3g (%d low bump(s))",
                  p.min_length, p.bump_aspect, m.undulation, p.undulation_min, c.low_bumps);
  } else {
    c.cls = MorphClass::none;
    std::snprintf(buf, sizeof buf, "no protrusion >= %.3g high and aspect >= %.3g; undulation %.3g < %.3g",
                  p.min_length, p.bump_aspect, m.undulation, p.undulation_min);
  }
  c.reason = buf;
  return c;
}

}  // namespace tv::analysis
