// 64-bit keys of vertex pairs (edges), the one definition every room uses: the first vertex in
// the high 32 bits, the second in the low 32 bits. Vertex ids are non-negative ints.
#pragma once
#include <cstdint>
#include <utility>

namespace tv {

// Directed edge a -> b.
inline std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}
// Undirected edge {a, b}: the key of min(a, b) -> max(a, b).
inline std::uint64_t undirected_edge_key(int a, int b) { return a < b ? edge_key(a, b) : edge_key(b, a); }
// The two ends of a key, (first, second).
inline std::pair<int, int> edge_key_ends(std::uint64_t key) {
  return {static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu)};
}
// The key of the reversed edge b -> a.
inline std::uint64_t reversed_edge_key(std::uint64_t key) { return (key << 32) | (key >> 32); }

}  // namespace tv
