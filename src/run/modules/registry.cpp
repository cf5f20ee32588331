// The scene modules, in step order: one line per module (src/run/module.h).
#include "src/run/module.h"

namespace tv::run {

#define TV_MODULES(X) X(mechanics) X(turing) X(growth) X(division) X(reconnection)

#define TV_DECLARE(name) std::unique_ptr<Module> make_##name##_module(const scene::Scene&, const Modules&);
TV_MODULES(TV_DECLARE)
#undef TV_DECLARE

const std::vector<ModuleEntry>& module_registry() {
#define TV_ENTRY(name) ModuleEntry{#name, &make_##name##_module},
  static const std::vector<ModuleEntry> entries = {TV_MODULES(TV_ENTRY)};
#undef TV_ENTRY
  return entries;
}

Modules build_modules(const scene::Scene& sc) {
  Modules ms;
  for (const ModuleEntry& e : module_registry())
    if (sc.has(e.section))
      if (auto m = e.make(sc, ms)) ms.push_back(std::move(m));
  return ms;
}

}  // namespace tv::run
