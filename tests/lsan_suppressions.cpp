// LeakSanitizer: Mesa's OSMesa keeps per-process state allocated in OSMesaMakeCurrent and never
// frees it (reported from inside libOSMesa.so, not from our code). Only Mesa's own libraries are
// suppressed; every leak in turingvertex code is still reported.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\nleak:libLLVM\nleak:libglapi.so\nleak:libgallium\n";
}
