// ThreadPool: both loop forms visit every index exactly once, in ranges that never overlap, for any
// thread count, and hand the first exception of a body back to the caller.
#include "dem/particles_parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

namespace agglo::dem {
namespace {

struct Visits {
  std::vector<std::atomic<int>> count;
  std::mutex mutex;
  std::vector<std::pair<std::size_t, std::size_t>> ranges;
  explicit Visits(std::size_t n) : count(n) {}
  void visit(std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) count[i].fetch_add(1);
    std::lock_guard<std::mutex> lock(mutex);
    ranges.emplace_back(begin, end);
  }
  void expect_each_once() const {
    for (std::size_t i = 0; i < count.size(); ++i) ASSERT_EQ(count[i].load(), 1) << "index " << i;
  }
};

TEST(ThreadPool, StaticRangesCoverEveryIndexOnce) {
  for (const int threads : {1, 2, 3, 5}) {
    ThreadPool pool(threads);
    for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{1000}, std::size_t{4099}}) {
      Visits v(n);
      pool.parallel_for(n, [&](std::size_t b, std::size_t e) { v.visit(b, e); }, 1);
      v.expect_each_once();
      EXPECT_LE(v.ranges.size(), static_cast<std::size_t>(threads)) << "one contiguous range per thread";
    }
  }
}

TEST(ThreadPool, DynamicChunksCoverEveryIndexOnce) {
  for (const int threads : {1, 2, 3, 5}) {
    ThreadPool pool(threads);
    for (const std::size_t chunk : {std::size_t{1}, std::size_t{3}, std::size_t{32}, std::size_t{5000}}) {
      for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{31}, std::size_t{1000}, std::size_t{4099}}) {
        Visits v(n);
        pool.parallel_for_dynamic(n, [&](std::size_t b, std::size_t e) { v.visit(b, e); }, chunk, 1);
        v.expect_each_once();
        if (threads > 1 && n > 0) {
          // Every range but the last one is a whole chunk starting at a multiple of the chunk size.
          for (const auto& [b, e] : v.ranges) {
            EXPECT_EQ(b % chunk, 0u);
            EXPECT_TRUE(e - b == chunk || e == n);
          }
          EXPECT_EQ(v.ranges.size(), (n + chunk - 1) / chunk);
        }
      }
    }
  }
}

TEST(ThreadPool, ExceptionsReachTheCaller) {
  ThreadPool pool(3);
  EXPECT_THROW(pool.parallel_for(300, [](std::size_t b, std::size_t e) {
    if (b <= 250 && 250 < e) throw std::runtime_error("index 250");
  }, 1), std::runtime_error);
  EXPECT_THROW(pool.parallel_for_dynamic(300, [](std::size_t b, std::size_t e) {
    if (b <= 17 && 17 < e) throw std::runtime_error("index 17");
  }, 4, 1), std::runtime_error);
  // The pool still works afterwards.
  Visits v(500);
  pool.parallel_for_dynamic(500, [&](std::size_t b, std::size_t e) { v.visit(b, e); }, 8, 1);
  v.expect_each_once();
}

TEST(ThreadPool, RejectsNoThreads) { EXPECT_THROW(ThreadPool(0), std::invalid_argument); }

}  // namespace
}  // namespace agglo::dem
