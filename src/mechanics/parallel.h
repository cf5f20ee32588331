// Threads: a minimal parallel-for over an index range (TBB when built with it and threads > 1,
// otherwise a plain loop, so the one-thread path has no scheduling cost at all), the thread count
// a run asks for (run.threads / --threads, 0 = all cores) and the process-wide TBB limit.
//
// Determinism: every parallel pass in the project writes disjoint slots (one face, one cell, one
// vertex per index) and sums in a fixed serial order, never a parallel reduction, so results are
// bit-identical for any thread count (tests/test_mechanics.cpp, Threads.*).
#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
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

namespace detail {
// body(i0, i1) over chunks of [0, n): on TBB, statically partitioned or load-balanced; below 257
// items or with one thread, body(0, n).
template <bool Static, class Body>
void chunks(int n, int threads, Body&& body) {
#ifdef TV_HAVE_TBB
  if (threads > 1 && n > 256) {
    const tbb::blocked_range<int> range(0, n, 512);
    auto run = [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); };
    if constexpr (Static)
      tbb::parallel_for(range, run, tbb::static_partitioner());
    else
      tbb::parallel_for(range, run);
    return;
  }
#else
  (void)threads;
#endif
  body(0, n);
}
}  // namespace detail

// The body over [0, n) in contiguous chunks, one per thread (static partition: a thread gets the
// same chunk of the same n in every pass, so what one pass writes the next reads from the same
// core's cache; with cells, faces and vertices numbered along space, as the builders do, the
// threads share only the chunks' borders). Below 257 items or with one thread: body(0, n).
template <class Body>
void parallel_range(int n, int threads, Body&& body) {
  detail::chunks<true>(n, threads, body);
}

// parallel_range with TBB's load balancing (chunks of 512 taken by whichever thread is free): for
// many small passes over little data (the chemistry's per-cell loops, ~10 per coupling step at a
// few kB per pass), where a thread that wakes late would hold up a static half and there is no
// cache to keep. The same bits as parallel_range (each index's work is the same).
template <class Body>
void parallel_range_balanced(int n, int threads, Body&& body) {
  detail::chunks<false>(n, threads, body);
}

// Whole-array passes over 3 x n matrices (positions, velocities, forces) split as parallel_range,
// so that a step's vector passes run on the threads that own the columns. Elementwise, so the same
// bits for any thread count; the reductions below are exact (and, max), so order-free.
inline void copy_columns(Eigen::Matrix3Xd& dst, const Eigen::Matrix3Xd& src, int threads) {
  if (threads <= 1) {
    dst = src;
    return;
  }
  dst.resize(3, src.cols());
  parallel_range(static_cast<int>(src.cols()), threads,
                 [&](int i0, int i1) { dst.middleCols(i0, i1 - i0) = src.middleCols(i0, i1 - i0); });
}

// dst = -src
inline void negate_columns(Eigen::Matrix3Xd& dst, const Eigen::Matrix3Xd& src, int threads) {
  if (threads <= 1) {
    dst = -src;
    return;
  }
  dst.resize(3, src.cols());
  parallel_range(static_cast<int>(src.cols()), threads,
                 [&](int i0, int i1) { dst.middleCols(i0, i1 - i0) = -src.middleCols(i0, i1 - i0); });
}

// dst = a + s * b
inline void axpy_columns(Eigen::Matrix3Xd& dst, const Eigen::Matrix3Xd& a, double s, const Eigen::Matrix3Xd& b,
                         int threads) {
  if (threads <= 1) {
    dst = a + s * b;
    return;
  }
  dst.resize(3, a.cols());
  parallel_range(static_cast<int>(a.cols()), threads, [&](int i0, int i1) {
    dst.middleCols(i0, i1 - i0) = a.middleCols(i0, i1 - i0) + s * b.middleCols(i0, i1 - i0);
  });
}

// Every double's bits equal (sizes too), as tv::same_bits.
inline bool same_bits_columns(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, int threads) {
  if (a.cols() != b.cols()) return false;
  std::atomic<bool> differ{false};
  parallel_range(static_cast<int>(a.cols()), threads, [&](int i0, int i1) {
    if (i1 > i0 && std::memcmp(a.data() + 3 * static_cast<std::size_t>(i0), b.data() + 3 * static_cast<std::size_t>(i0),
                               sizeof(double) * 3 * static_cast<std::size_t>(i1 - i0)) != 0)
      differ.store(true, std::memory_order_relaxed);
  });
  return !differ.load();
}

inline bool all_finite_columns(const Eigen::Matrix3Xd& a, int threads) {
  std::atomic<bool> bad{false};
  parallel_range(static_cast<int>(a.cols()), threads, [&](int i0, int i1) {
    if (!a.middleCols(i0, i1 - i0).allFinite()) bad.store(true, std::memory_order_relaxed);
  });
  return !bad.load();
}

// The largest column norm (0 for no columns; NaN when a column's norm is NaN).
inline double max_column_norm(const Eigen::Matrix3Xd& a, int threads) {
  std::atomic<bool> nan{false};
  std::atomic<double> best{0.0};
  parallel_range(static_cast<int>(a.cols()), threads, [&](int i0, int i1) {
    double m = 0;
    for (int i = i0; i < i1; ++i) {
      const double x = a.col(i).norm();
      if (std::isnan(x)) nan.store(true, std::memory_order_relaxed);
      m = std::max(m, x);
    }
    double cur = best.load();
    while (m > cur && !best.compare_exchange_weak(cur, m)) {
    }
  });
  return nan.load() ? std::nan("") : best.load();
}

}  // namespace tv::mech
