// Deterministic parallel loops: ParallelFor(n, threads, fn) calls fn(i) for
// every i in [0, n) on up to 'threads' threads. Each index is independent, so
// as long as fn(i) draws randomness only from a generator derived from i
// (Rng::Fork), results do not depend on the thread count (DESIGN.md).
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_PARALLEL_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_PARALLEL_H_

#include <algorithm>
#include <atomic>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace sightline {

// 'threads' <= 0 means all hardware threads. The first exception thrown by
// any fn(i) is rethrown after all threads finished.
inline void ParallelFor(int n, int threads, const std::function<void(int)>& fn) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, n);
  if (threads <= 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  auto worker = [&]() {
    while (!failed.load(std::memory_order_relaxed)) {
      const int i = next.fetch_add(1, std::memory_order_relaxed);
      if (i >= n) return;
      try {
        fn(i);
      } catch (...) {
        if (!failed.exchange(true)) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_PARALLEL_H_
