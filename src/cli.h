// Command registry of the turingvertex binary. Each src/cli/cmd_*.cpp registers one
// command with a static Registrar; main() dispatches on argv[1].
#pragma once
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace tv::cli {

// A command gets its own arguments (argv[2..]) and returns the process exit code:
// 0 success, 1 input understood but invalid, 2 input unreadable or unparsable.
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
#include <cstdlib>

namespace tv::cli {
// Parses args with CLI11 (which wants them reversed). Returns -1 to go on, or an exit code
// (0 after --help, 2 after a usage error, with CLI11's message).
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
