// The restart-state contract of a run's modules. Every module whose next step depends on more
// than the tissue (positions, topology, cell state) implements
//   void save_state(const Tissue& t, StateMap& out) const;   // after a step, at an output
//   void load_state(const Tissue& t, const StateMap& in);    // after construction and
//                                                            // topology_changed(), before a step
// with keys "<module>.<name>" (e.g. "mechanics.rk_dt"). Values are text; doubles are written
// with %a (hexadecimal), so they round-trip bit for bit. A key that is absent means "the state
// a freshly constructed module has" (e.g. no warm start yet); a key that is present but does not
// parse is an error naming the key. The run loop keeps the map in RunClock::extra, which the
// checkpoint writes as "extra <key> <value>" lines. The random streams (src/random/random.h)
// use the same map with keys "rng.<purpose>". Implemented by Mechanics and Turing; Growth has
// no state beyond its stream ("rng.growth.noise"). The keys in use: docs/random.md.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/types.h"

namespace tv {

using StateMap = std::map<std::string, std::string>;

namespace state {

inline std::string hex(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%a", v);
  return b;
}

inline void put(StateMap& m, const std::string& key, double v) { m[key] = hex(v); }
inline void put(StateMap& m, const std::string& key, long v) { m[key] = std::to_string(v); }
// A 3 x n matrix as "n x0 y0 z0 x1 ...".
inline void put(StateMap& m, const std::string& key, const Eigen::Matrix3Xd& a) {
  std::string s = std::to_string(a.cols());
  for (Eigen::Index i = 0; i < a.size(); ++i) s += " " + hex(a.data()[i]);
  m[key] = std::move(s);
}

[[noreturn]] inline void bad(const std::string& key, const std::string& what) {
  throw InvalidInput("restart state '" + key + "': " + what);
}

inline const std::string* find(const StateMap& m, const std::string& key) {
  auto it = m.find(key);
  return it == m.end() ? nullptr : &it->second;
}

// False when absent; throws InvalidInput when present but not a finite number.
inline bool get(const StateMap& m, const std::string& key, double& out) {
  const std::string* s = find(m, key);
  if (!s) return false;
  char* end = nullptr;
  const double v = std::strtod(s->c_str(), &end);
  if (s->empty() || *end || !std::isfinite(v)) bad(key, "not a finite number: '" + *s + "'");
  out = v;
  return true;
}

inline bool get(const StateMap& m, const std::string& key, long& out) {
  const std::string* s = find(m, key);
  if (!s) return false;
  char* end = nullptr;
  const long v = std::strtol(s->c_str(), &end, 10);
  if (s->empty() || *end) bad(key, "not an integer: '" + *s + "'");
  out = v;
  return true;
}

// `cols` is the expected column count (the tissue's vertices).
inline bool get(const StateMap& m, const std::string& key, Eigen::Matrix3Xd& out, Eigen::Index cols) {
  const std::string* s = find(m, key);
  if (!s) return false;
  std::istringstream in(*s);
  long n = -1;
  if (!(in >> n) || n != cols)
    bad(key,
        "expected " + std::to_string(cols) + " columns (the tissue's vertices), found " + std::to_string(n));
  out.resize(3, cols);
  std::string w;
  for (Eigen::Index i = 0; i < out.size(); ++i) {
    if (!(in >> w))
      bad(key, "truncated after " + std::to_string(i) + " of " + std::to_string(out.size()) + " values");
    char* end = nullptr;
    out.data()[i] = std::strtod(w.c_str(), &end);
    if (*end || !std::isfinite(out.data()[i])) bad(key, "not a finite number: '" + w + "'");
  }
  if (in >> w) bad(key, "more values than the " + std::to_string(out.size()) + " expected");
  return true;
}

}  // namespace state
}  // namespace tv
