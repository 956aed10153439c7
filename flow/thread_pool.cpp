#include "flow/thread_pool.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <system_error>

namespace agglo::flow {

ThreadPool::ThreadPool(int threads) : threads_(threads) {
  if (threads < 1) {
    throw std::invalid_argument("threads = " + std::to_string(threads) + " is not allowed: must be >= 1");
  }
  try {
    for (int w = 1; w < threads_; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
  } catch (const std::system_error& e) {
    // The destructor does not run for a constructor that throws: join what was started here.
    const std::size_t started = workers_.size();
    stop_workers();
    throw std::runtime_error("threads = " + std::to_string(threads) + ": the system refused to start thread " +
                             std::to_string(started + 2) + " (" + e.code().message() + "); " +
                             std::to_string(started + 1) + " were running. Give fewer threads (--threads), "
                             "or raise the limits on processes and memory (ulimit -u, ulimit -v)");
  }
}

ThreadPool::~ThreadPool() { stop_workers(); }

void ThreadPool::stop_workers() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  start_.notify_all();
  for (auto& t : workers_) t.join();
  workers_.clear();
}

namespace {
void range_of(std::size_t count, int parts, int part, std::size_t& begin, std::size_t& end) {
  const std::size_t n = static_cast<std::size_t>(parts);
  const std::size_t p = static_cast<std::size_t>(part);
  begin = count * p / n;
  end = count * (p + 1) / n;
}
}  // namespace

void ThreadPool::run_share(int part, std::size_t count, std::size_t chunk,
                           const std::function<void(std::size_t, std::size_t)>& body) {
  if (chunk == 0) {
    std::size_t begin = 0, end = 0;
    range_of(count, threads_, part, begin, end);
    if (begin < end) body(begin, end);
    return;
  }
  for (;;) {
    const std::size_t begin = next_.fetch_add(chunk, std::memory_order_relaxed);
    if (begin >= count) return;
    body(begin, std::min(count, begin + chunk));
  }
}

void ThreadPool::worker_loop(int worker) {
  unsigned long long seen = 0;
  for (;;) {
    const std::function<void(std::size_t, std::size_t)>* body = nullptr;
    std::size_t count = 0, chunk = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
      body = body_;
      count = count_;
      chunk = chunk_;
    }
    try {
      run_share(worker, count, chunk, *body);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--remaining_ == 0) done_.notify_one();
    }
  }
}

void ThreadPool::parallel_for(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body,
                              std::size_t serial_below) {
  run(count, body, 0, serial_below);
}

void ThreadPool::parallel_for_dynamic(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body,
                                      std::size_t chunk, std::size_t serial_below) {
  run(count, body, std::max<std::size_t>(chunk, 1), serial_below);
}

void ThreadPool::run(std::size_t count, const std::function<void(std::size_t, std::size_t)>& body, std::size_t chunk,
                     std::size_t serial_below) {
  if (count == 0) return;
  if (threads_ == 1 || count < serial_below) {
    body(0, count);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    count_ = count;
    chunk_ = chunk;
    next_.store(0, std::memory_order_relaxed);
    remaining_ = threads_ - 1;
    error_ = nullptr;
    ++generation_;
  }
  start_.notify_all();
  std::exception_ptr own_error;
  try {
    run_share(0, count, chunk, body);
  } catch (...) {
    own_error = std::current_exception();
  }
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return remaining_ == 0; });
  body_ = nullptr;
  if (own_error) std::rethrow_exception(own_error);
  if (error_) std::rethrow_exception(error_);
}

}  // namespace agglo::flow
