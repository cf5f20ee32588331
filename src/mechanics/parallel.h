// A minimal parallel-for over an index range: TBB when built with it and threads > 1,
// otherwise a plain loop (so the one-thread path has no scheduling cost at all).
#pragma once
#ifdef TV_HAVE_TBB
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#endif

namespace tv::mech {

template <class Body>
void parallel_range(int n, int threads, Body&& body) {
#ifdef TV_HAVE_TBB
  if (threads > 1 && n > 256) {
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 512),
                      [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
    return;
  }
#else
  (void)threads;
#endif
  body(0, n);
}

}  // namespace tv::mech
