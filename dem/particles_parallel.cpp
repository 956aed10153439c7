#include "dem/particles_parallel.hpp"

#include <stdexcept>
#include <string>

namespace agglo::dem {

ThreadPool::ThreadPool(int threads) : threads_(threads) {
  if (threads < 1) {
    throw std::invalid_argument("threads = " + std::to_string(threads) + " is not allowed: must be >= 1");
  }
  for (int w = 1; w < threads_; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  start_.notify_all();
  for (auto& t : workers_) t.join();
}

namespace {
void range_of(std::size_t count, int parts, int part, std::size_t& begin, std::size_t& end) {
  const std::size_t n = static_cast<std::size_t>(parts);
  const std::size_t p = static_cast<std::size_t>(part);
  begin = count * p / n;
  end = count * (p + 1) / n;
}
}  // namespace

void ThreadPool::worker_loop(int worker) {
  unsigned long long seen = 0;
  for (;;) {
    const std::function<void(std::size_t, std::size_t)>* body = nullptr;
    std::size_t count = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
      body = body_;
      count = count_;
    }
    std::size_t begin = 0, end = 0;
    range_of(count, threads_, worker, begin, end);
    try {
      if (begin < end) (*body)(begin, end);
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
  if (count == 0) return;
  if (threads_ == 1 || count < serial_below) {
    body(0, count);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    count_ = count;
    remaining_ = threads_ - 1;
    error_ = nullptr;
    ++generation_;
  }
  start_.notify_all();
  std::exception_ptr own_error;
  std::size_t begin = 0, end = 0;
  range_of(count, threads_, 0, begin, end);
  try {
    if (begin < end) body(begin, end);
  } catch (...) {
    own_error = std::current_exception();
  }
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return remaining_ == 0; });
  body_ = nullptr;
  if (own_error) std::rethrow_exception(own_error);
  if (error_) std::rethrow_exception(error_);
}

}  // namespace agglo::dem
