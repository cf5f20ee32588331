// Command registry of the turingvertex binary. Each src/cli/cmd_*.cpp registers one
// command with a static Registrar; main() dispatches on argv[1].
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace tv {
// Defined in the source generated at build time from CMakeLists.txt's project version and the
// git commit (cmake/version.cmake); the commit is "unknown" outside a git checkout. Only the
// program compiles it.
const char* version_string();
const char* git_commit();
}  // namespace tv

namespace tv::cli {

// A command gets its own arguments (argv[2..]) and returns the process exit code:
// 0 success, 1 input understood but invalid (or a run that failed), 2 input unreadable or
// unparsable, 3 output that cannot be written (tv::WriteError, caught in main()).
using Command = std::function<int(const std::vector<std::string>& args)>;

struct Entry {
  std::string summary;
  Command run;
};

std::map<std::string, Entry>& registry();

struct Registrar {
  Registrar(const std::string& name, const std::string& summary, Command run) {
    registry()[name] = Entry{summary, std::move(run)};
  }
};

}  // namespace tv::cli

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace tv::cli {
// Parses args with CLI11 (which wants them reversed). Returns -1 to go on, or an exit code
// (0 after --help, 2 after a usage error, with CLI11's message).
// A check for numeric options that also refuses NaN and infinities (CLI11's Range lets NaN
// through, and CLI::PositiveNumber accepts "inf"): a finite number in [lo, hi], or in (lo, hi]
// with `lo_open`. A refusal is a usage error (exit 2) naming the option and the range.
inline CLI::Validator finite_in(double lo, double hi, bool lo_open = false) {
  std::ostringstream d;
  d << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
  const std::string range = d.str();
  return CLI::Validator(
      [lo, hi, lo_open, range](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || *end) return "'" + s + "' is not a number";
        if (!std::isfinite(v)) return "'" + s + "' is not finite";
        if ((lo_open ? !(v > lo) : v < lo) || v > hi) return s + " is out of range " + range;
        return {};
      },
      "FINITE in " + range);
}

inline int parse(CLI::App& app, std::vector<std::string> args) {
  std::reverse(args.begin(), args.end());
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return -1;
}
}  // namespace tv::cli
