#include "src/run/report.h"

#include <cmath>
#include <cstdio>

#include "src/json.h"

namespace tv {

RunErrorEstimate collect_error_estimate(const chem::Turing* turing, const mech::Mechanics* mechanics,
                                        double mech_carried) {
  RunErrorEstimate e;
  if (turing) {
    e.chemistry = true;
    e.chem = turing->error_estimate();
  }
  if (mechanics) {
    e.mechanics = true;
    e.mech = mechanics->error_estimate();
    e.mech.absolute += mech_carried;
  }
  return e;
}

std::string error_estimate_json(const RunErrorEstimate& e) {
  std::string s = "\"error_estimate\": {";
  if (e.chemistry) {
    s +=
        "\n    \"chemistry\": " + json::num(e.chem.absolute) +
        ",\n    \"chemistry_relative\": " + json::num(e.chem.relative) +
        ",\n    \"chemistry_samples\": " + std::to_string(e.chem.samples) +
        ",\n    \"chemistry_method\": " + json::str(e.chem.method) +
        ",\n    \"chemistry_units\": \"concentration, max over cells and species (relative: / max rho now)\"";
  }
  if (e.mechanics) {
    s += std::string(e.chemistry ? "," : "") + "\n    \"mechanics\": " + json::num(e.mech.absolute) +
         ",\n    \"mechanics_samples\": " + std::to_string(e.mech.samples) +
         ",\n    \"mechanics_method\": " + json::str(e.mech.method) +
         ",\n    \"mechanics_units\": \"length, max vertex displacement\"";
  }
  s += (e.chemistry || e.mechanics) ? "\n  }" : "}";
  return s;
}

std::string final_progress_line(const RunErrorEstimate& e, double t, double t_end, double cpu_s,
                                bool failed) {
  char b[256];
  std::snprintf(b, sizeof b, "%s: t = %.4g / %.4g, CPU %.1f s", failed ? "failed" : "done", t, t_end, cpu_s);
  std::string s = b;
  if (e.chemistry || e.mechanics) s += "; error estimate:";
  if (e.chemistry) {
    std::snprintf(b, sizeof b, " chemistry %.2g (%.2g of max rho)", e.chem.absolute, e.chem.relative);
    s += b;
  }
  if (e.mechanics) {
    std::snprintf(b, sizeof b, "%s mechanics %.2g (length)", e.chemistry ? "," : "", e.mech.absolute);
    s += b;
  }
  return s;
}

}  // namespace tv
