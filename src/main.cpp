// turingvertex: 3D vertex model + discrete Turing patterning (Okuda et al. 2018).
#include <cstdio>
#include <exception>
#include <iostream>

#include "geometry/types.h"
#include "src/cli.h"
#include "src/run/setup.h"

namespace tv::cli {
std::map<std::string, Entry>& registry() {
  static std::map<std::string, Entry> r;
  return r;
}
}  // namespace tv::cli


// LeakSanitizer (sanitizer builds): Mesa's OSMesa keeps per-process state allocated in
// OSMesaMakeCurrent and never frees it. Suppress leaks reported from inside Mesa only.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\nleak:libLLVM\nleak:libglapi.so\nleak:libgallium\n";
}

static void usage() {
  std::cout << "turingvertex - Turing patterning on a 3D vertex model (Okuda et al. 2018)\n\n"
               "usage: turingvertex COMMAND [options]   (COMMAND --help for its options)\n"
               "       turingvertex --version\n\ncommands:\n";
  for (const auto& [name, e] : tv::cli::registry())
    std::printf("  %-12s %s\n", name.c_str(), e.summary.c_str());
}

int main(int argc, char** argv) {
  tv::run::keep_freed_memory();  // before the first allocation that matters (src/run/setup.h)
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    usage();
    return argc < 2 ? 2 : 0;
  }
  if (std::string(argv[1]) == "--version") {
    std::cout << "turingvertex " << tv::version_string() << " (commit " << tv::git_commit() << ")\n";
    return 0;
  }
  auto& reg = tv::cli::registry();
  auto it = reg.find(argv[1]);
  if (it == reg.end()) {
#ifdef TV_NO_RENDER
    if (std::string(argv[1]) == "render") {
      std::cerr << "turingvertex: this program was built without the renderer (CMake option TV_RENDER=OFF)\n";
      return 2;
    }
#endif
    std::cerr << "turingvertex: unknown command '" << argv[1] << "' (see turingvertex --help)\n";
    return 2;
  }
  std::vector<std::string> args(argv + 2, argv + argc);
  try {
    return it->second.run(args);
  } catch (const tv::ReadError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const tv::WriteError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 3;
  } catch (const tv::InvalidInput& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const tv::SimulationError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
