// Portable random variates: std::mt19937_64 is specified bit-for-bit by the standard, but
// std::uniform_real_distribution / std::normal_distribution are implementation-defined.
// These mappings are ours, so a seed gives the same run on every compiler and library.
#pragma once
#include <cmath>
#include <cstdint>
#include <random>

namespace tv::rnd {

// Uniform on [0, 1): the top 53 bits of one draw.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// Uniform on [lo, hi).
inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform01(rng);
}

// Standard normal by Box-Muller (two draws per variate; the sine partner is discarded so
// the stream position depends only on the number of variates drawn).
inline double standard_normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]: log is finite
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace tv::rnd
