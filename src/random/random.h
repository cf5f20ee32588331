// Portable random variates: std::mt19937_64 is specified bit-for-bit by the standard, but
// std::uniform_real_distribution / std::normal_distribution are implementation-defined.
// These mappings are ours, so a seed gives the same run on every compiler and library.
// Which stream a consumer draws from: geometry/random_stream.h (one stream per purpose, derived
// from the run's seed; docs/random.md). Streams: the set of streams of one run, checkpointed.
#pragma once
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "geometry/random_stream.h"
#include "src/module_state.h"

namespace tv::rnd {

// Uniform on [0, 1): the top 53 bits of one draw.
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Uniform on [lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

// Standard normal by Box-Muller (two draws per variate; the sine partner is discarded so
// the stream position depends only on the number of variates drawn).
inline double standard_normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]: log is finite
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

// The streams of one run: each purpose's stream is made from (seed, purpose) on first use and
// lives on; a checkpoint keeps the state of every stream made so far (keys "rng.<purpose>",
// the std::mt19937_64 stream text), and a restart continues each where it stopped.
class Streams {
 public:
  explicit Streams(std::uint64_t seed) : seed_(seed) {}
  std::uint64_t seed() const { return seed_; }
  std::mt19937_64& get(const std::string& purpose) {
    auto it = streams_.find(purpose);
    if (it == streams_.end()) it = streams_.emplace(purpose, stream(seed_, purpose)).first;
    return it->second;
  }
  void save_state(StateMap& out) const {
    for (auto it = out.begin(); it != out.end();)
      it = it->first.rfind("rng.", 0) == 0 ? out.erase(it) : std::next(it);
    for (const auto& [purpose, g] : streams_) {
      std::ostringstream s;
      s << g;
      out["rng." + purpose] = s.str();
    }
  }
  // Throws InvalidInput when a stream's text is not a std::mt19937_64 state.
  void load_state(const StateMap& in) {
    streams_.clear();
    for (const auto& [key, text] : in) {
      if (key.rfind("rng.", 0) != 0) continue;
      std::istringstream s(text);
      std::mt19937_64 g;
      std::string rest;
      if (!(s >> g) || (s >> rest)) state::bad(key, "not a std::mt19937_64 state (312 words and a position)");
      streams_.emplace(key.substr(4), g);
    }
  }

 private:
  std::uint64_t seed_;
  std::map<std::string, std::mt19937_64> streams_;
};

}  // namespace tv::rnd
