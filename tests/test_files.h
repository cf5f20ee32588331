// Small file helpers shared by the tests.
#pragma once
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace tv::test {

// The whole file as bytes ("" when it cannot be read: the caller's expectation then fails).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace tv::test
