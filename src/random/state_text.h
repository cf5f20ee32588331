// Parsing a std::mt19937_64 state as its stream text (the format `os << engine` writes: 312
// state words, then the position index), failing loudly instead of leaving the engine in an
// unspecified state. Used by every reader of saved random streams (checkpoints).
#pragma once
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <optional>
#include <random>
#include <sstream>
#include <string>

namespace tv::rnd {

// The engine whose state `text` holds, or std::nullopt with `*why` set to what is wrong.
inline std::optional<std::mt19937_64> parse_mt19937_64(const std::string& text, std::string* why = nullptr) {
  constexpr std::size_t n = std::mt19937_64::state_size;  // 312 words
  auto fail = [&](const std::string& w) -> std::optional<std::mt19937_64> {
    if (why) *why = w;
    return std::nullopt;
  };
  std::istringstream in(text);
  std::string tok;
  std::size_t count = 0;
  unsigned long long last = 0;
  bool any_nonzero = false;
  while (in >> tok) {
    for (char c : tok)
      if (!std::isdigit(static_cast<unsigned char>(c)))
        return fail("word " + std::to_string(count + 1) + " '" + tok.substr(0, 24) +
                    "' is not an unsigned integer");
    errno = 0;
    last = std::strtoull(tok.c_str(), nullptr, 10);
    if (errno == ERANGE) return fail("word " + std::to_string(count + 1) + " does not fit in 64 bits");
    if (count < n && last != 0) any_nonzero = true;
    ++count;
  }
  if (count != n + 1)
    return fail("an mt19937_64 state has " + std::to_string(n + 1) + " words, found " +
                std::to_string(count));
  if (!any_nonzero) return fail("the state words are all zero (a degenerate generator)");
  if (last > n)
    return fail("position index " + std::to_string(last) + " is past the state (" + std::to_string(n) + ")");
  std::mt19937_64 e;
  std::istringstream again(text);
  again >> e;
  if (again.fail()) return fail("the state text could not be read");
  return e;
}

}  // namespace tv::rnd
