#pragma once
// A small persistent thread pool for the DEM force loops. Work is split into contiguous index
// ranges; callers write results into per-index slots (never shared accumulators), so every result
// is bit-identical for any thread count. std::thread only: no build change, no OpenMP runtime.
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace agglo::dem {

class ThreadPool {
 public:
  // threads = 1 runs everything on the calling thread. threads must be >= 1.
  explicit ThreadPool(int threads = 1);
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  ~ThreadPool();

  int threads() const { return threads_; }

  // Calls body(begin, end) on disjoint ranges covering [0, count). Blocks until all are done.
  // Exceptions thrown by body are rethrown on the calling thread (the first one). Loops shorter
  // than serial_below run on the calling thread (waking the workers costs more than they save).
  void parallel_for(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body,
                    std::size_t serial_below = 256);

 private:
  void worker_loop(int worker);

  int threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  const std::function<void(std::size_t, std::size_t)>* body_ = nullptr;
  std::size_t count_ = 0;
  unsigned long long generation_ = 0;
  int remaining_ = 0;
  bool stopping_ = false;
  std::exception_ptr error_;
};

}  // namespace agglo::dem
