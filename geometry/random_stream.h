// Independent random streams: one per consumer of randomness, derived from the run's seed and
// a purpose string, so that no two consumers ever see the same numbers.
//
// Scheme (docs/random.md): the stream for (seed, purpose) is a std::mt19937_64 whose whole
// 312-word state is filled by std::seed_seq from the five 32-bit words
//   { seed_lo, seed_hi, h_lo, h_hi, kSchemeVersion },  h = FNV-1a 64 of the purpose's bytes.
// std::seed_seq and std::mt19937_64 are specified bit for bit by the standard, so a (seed,
// purpose) gives the same numbers on every compiler and library. Distinct (seed, purpose)
// pairs give distinct seed_seq inputs (unless two purposes' 64-bit hashes collide; the
// purposes in use are checked in tests/test_random.cpp), and seed_seq's mixing spreads them
// over the full state (mt19937_64(seed)'s own 64-bit linear initialisation is not used).
//
// Purposes in use (a new consumer gets a new purpose; never reuse one):
//   builder.sheet, builder.vesicle, builder.aggregate   cell positions (geometry/builders.cpp)
//   turing.init        initial concentrations, turing.init = "uniform" (Turing::initialise)
//   tissue.v_eq        initial v_eq drawn on [v_th/2, v_th] (tissue.v_eq = "cycle", run.cpp)
//   growth.noise       white noise of the growth rates (run.cpp -> Growth::advance)
//   stage.<k>.randomise  the "randomise" action of stage k (0-based index in the scene)
//   continuum1d        random start of the 1-D continuum solver
//   study.mechanics.perturb, study.chemistry.perturb, study.chemistry.growth   study commands
// This header is dependency-free so that geometry/ (which may not include src/) can use it.
#pragma once
#include <cstdint>
#include <random>
#include <string_view>

namespace tv::rnd {

// Bumped if the derivation ever changes (then every seed's streams change with it).
inline constexpr std::uint32_t kSchemeVersion = 1;

// FNV-1a, 64 bit, of the purpose's bytes.
inline std::uint64_t purpose_hash(std::string_view purpose) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : purpose) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  return h;
}

// The stream of `purpose` under `seed` (see the scheme above).
inline std::mt19937_64 stream(std::uint64_t seed, std::string_view purpose) {
  const std::uint64_t h = purpose_hash(purpose);
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(h), static_cast<std::uint32_t>(h >> 32), kSchemeVersion};
  return std::mt19937_64(seq);
}

}  // namespace tv::rnd
