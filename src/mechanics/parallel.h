// Threads: a minimal parallel-for over an index range (TBB when built with it and threads > 1,
// otherwise a plain loop, so the one-thread path has no scheduling cost at all), the thread count
// a run asks for (run.threads / --threads, 0 = all cores) and the process-wide TBB limit.
//
// Determinism: every parallel pass in the project writes disjoint slots (one face, one cell, one
// vertex per index) and sums in a fixed serial order, never a parallel reduction, so results are
// bit-identical for any thread count (tests/test_mechanics.cpp, Threads.*).
#pragma once
#include <algorithm>
#include <memory>
#ifdef TV_HAVE_TBB
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#endif

namespace tv::mech {

// 0 (or less): every core this process may use; else `requested`. Without TBB always 1.
inline int resolve_threads(int requested) {
#ifdef TV_HAVE_TBB
  if (requested <= 0) return std::max(1, tbb::info::default_concurrency());
  return requested;
#else
  (void)requested;
  return 1;
#endif
}

// Caps TBB's worker count for its lifetime (tbb::global_control), process-wide.
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads) {
#ifdef TV_HAVE_TBB
    gc_ = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                static_cast<std::size_t>(resolve_threads(threads)));
#else
    (void)threads;
#endif
  }

 private:
#ifdef TV_HAVE_TBB
  std::unique_ptr<tbb::global_control> gc_;
#endif
};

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
