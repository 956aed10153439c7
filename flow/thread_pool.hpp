#pragma once
// A small persistent thread pool: the DEM force loops (dem/) and FFTW's parallel loops
// (flow/spectral_grid.cpp) run on it. Work is split into disjoint index ranges
// (one per thread, or fixed-size chunks taken as threads become free); callers write results into
// per-index slots (never shared accumulators), so every result is bit-identical for any thread count. std::thread only: no build change, no OpenMP runtime.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace agglo::flow {

class ThreadPool {
 public:
  // threads = 1 runs everything on the calling thread. threads must be >= 1. If the system cannot
  // start all threads, the ones started are joined and std::runtime_error says why.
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

  // The same with ranges of `chunk` indices handed out as threads become free, for loops whose
  // iterations differ widely in cost (clusters of one to hundreds of particles). The ranges are
  // still disjoint and cover [0, count), so per-index results do not depend on the thread count.
  void parallel_for_dynamic(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body,
                            std::size_t chunk, std::size_t serial_below = 256);

 private:
  void worker_loop(int worker);
  void stop_workers();  // wakes and joins every worker
  // chunk 0: one contiguous range per thread.
  void run(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body, std::size_t chunk,
           std::size_t serial_below);
  void run_share(int part, std::size_t count, std::size_t chunk, const std::function<void(std::size_t, std::size_t)>& body);

  int threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_;
  std::condition_variable done_;
  const std::function<void(std::size_t, std::size_t)>* body_ = nullptr;
  std::size_t count_ = 0;
  std::size_t chunk_ = 0;  // 0: one contiguous range per thread
  std::atomic<std::size_t> next_{0};
  unsigned long long generation_ = 0;
  int remaining_ = 0;
  bool stopping_ = false;
  std::exception_ptr error_;
};

}  // namespace agglo::flow
