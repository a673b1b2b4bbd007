#pragma once
// ParallelFor over [0, n) in contiguous chunks on std::threads (per-point
// work that needs no shared state), ParallelForEach for items of uneven
// cost, and the thread-count convention.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace deepaat {

inline int ResolveNumThreads(int num_threads) {
  if (num_threads > 0) return num_threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

// fn(begin, end) on disjoint chunks; runs inline for small n or one thread.
template <typename Fn>
void ParallelFor(size_t n, int num_threads, Fn&& fn) {
  const size_t threads =
      std::min<size_t>(static_cast<size_t>(ResolveNumThreads(num_threads)), (n + 255) / 256);
  if (threads <= 1) {
    fn(size_t{0}, n);
    return;
  }
  std::vector<std::thread> workers;
  const size_t chunk = (n + threads - 1) / threads;
  for (size_t begin = 0; begin < n; begin += chunk) {
    workers.emplace_back([&fn, begin, end = std::min(n, begin + chunk)] { fn(begin, end); });
  }
  for (std::thread& worker : workers) worker.join();
}

// fn(i) for every i in [0, n), handed out one at a time to num_threads
// workers, the calling thread among them: for items of uneven cost (image
// pairs, clusters). fn must not throw.
template <typename Fn>
void ParallelForEach(size_t n, int num_threads, Fn&& fn) {
  const size_t threads = std::min<size_t>(static_cast<size_t>(ResolveNumThreads(num_threads)), n);
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < n; i = next++) fn(i);
  };
  std::vector<std::thread> workers;
  for (size_t w = 1; w < threads; ++w) workers.emplace_back(work);
  work();
  for (std::thread& worker : workers) worker.join();
}

}  // namespace deepaat
