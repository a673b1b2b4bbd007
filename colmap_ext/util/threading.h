#pragma once
// ParallelFor over [0, n) in contiguous chunks on std::threads (per-point
// work that needs no shared state), ParallelForEach for items of uneven
// cost, ThreadTeam for many short loops in a row, and the thread-count
// convention.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace deepaat {

inline int ResolveNumThreads(int num_threads) {
  if (num_threads > 0) return num_threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

// The threads ParallelFor uses for n items: one per 256 items at most.
inline size_t ParallelForThreads(size_t n, int num_threads) {
  return std::min<size_t>(static_cast<size_t>(ResolveNumThreads(num_threads)), (n + 255) / 256);
}

// fn(begin, end) on disjoint chunks; runs inline for small n or one thread.
template <typename Fn>
void ParallelFor(size_t n, int num_threads, Fn&& fn) {
  const size_t threads = ParallelForThreads(n, num_threads);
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

// A fixed team of threads, the caller among them, for loops too short to
// start threads for each (the network's forward pass runs ~80 kernels of
// a few ms; starting two threads costs ~0.1 ms each time). Its ParallelFor
// splits exactly as the free ParallelFor does, so results do not depend on
// which one ran. One caller at a time; a team of one runs everything inline.
class ThreadTeam {
 public:
  explicit ThreadTeam(int num_threads) : size_(ResolveNumThreads(num_threads)) {
    for (int w = 1; w < size_; ++w) workers_.emplace_back([this, w] { Work(w); });
  }
  ~ThreadTeam() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& worker : workers_) worker.join();
  }
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  int size() const { return size_; }

  // task(i) for i in [0, num_tasks) (at most size()), task(0) on the caller.
  // task must not throw.
  void Run(int num_tasks, const std::function<void(int)>& task) {
    num_tasks = std::min(num_tasks, size_);
    if (num_tasks <= 1) {
      if (num_tasks == 1) task(0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = &task;
      num_tasks_ = num_tasks;
      pending_ = num_tasks - 1;
      ++generation_;
    }
    wake_.notify_all();
    task(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
  }

  // fn(begin, end) on the chunks of the free ParallelFor(n, size(), fn).
  template <typename Fn>
  void ParallelFor(size_t n, Fn&& fn) {
    ParallelForChunks(n, [&fn](int, size_t begin, size_t end) { fn(begin, end); });
  }
  // The same with each chunk's index (< size()), for per-chunk partial sums
  // added in a fixed order.
  template <typename Fn>
  void ParallelForChunks(size_t n, Fn&& fn) {
    const size_t threads = ParallelForThreads(n, size_);
    if (threads <= 1) {
      fn(0, size_t{0}, n);
      return;
    }
    const size_t chunk = (n + threads - 1) / threads;
    const int num_chunks = static_cast<int>((n + chunk - 1) / chunk);
    Run(num_chunks, [&](int c) { fn(c, c * chunk, std::min(n, (c + 1) * chunk)); });
  }

 private:
  void Work(int index) {
    uint64_t seen = 0;
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      if (index >= num_tasks_) continue;
      const std::function<void(int)>* task = task_;
      lock.unlock();
      (*task)(index);
      lock.lock();
      if (--pending_ == 0) done_.notify_one();
    }
  }

  const int size_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* task_ = nullptr;
  int num_tasks_ = 0, pending_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace deepaat
