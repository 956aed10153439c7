#pragma once
// A per-size table phi(k), k = 0..max_size (index = number of primary particles, entry 0 is 0),
// either given in full or computed on first use: values(up_to) computes the missing entries up to
// max(up_to, twice what was there) from a generator and keeps them. The kernels' basis vectors
// (model/kernel.hpp) are such tables, so a population balance whose distribution occupies small
// sizes never computes, or even touches the memory of, the entries of the large ones — however
// large the largest tracked size is (model/aggregation.hpp). Thread-safe: entries once computed
// never change or move; growth is serialised by a mutex.
#include <atomic>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

namespace agglo::model {

class SizeTable {
 public:
  // Fills values[k] for first <= k <= last (first >= 1); may throw std::invalid_argument for a
  // value that is not allowed (the table then stays as it was).
  using Generator = std::function<void(std::size_t first, std::size_t last, double* values)>;

  SizeTable(std::size_t max_size, Generator generate);
  explicit SizeTable(std::vector<double> values);  // given in full: max_size = values.size() - 1 >= 1
  SizeTable(const SizeTable&) = delete;
  SizeTable& operator=(const SizeTable&) = delete;

  std::size_t max_size() const { return max_size_; }
  // Entries 0..up_to (up_to <= max_size), computed if needed.
  std::span<const double> values(std::size_t up_to) const;
  std::span<const double> values() const { return values(max_size_); }
  double operator[](std::size_t k) const { return values(k)[k]; }
  // Entries computed so far (0..computed()-1).
  std::size_t computed() const { return ready_.load(std::memory_order_acquire); }

 private:
  std::size_t max_size_ = 0;
  Generator generate_;
  std::vector<double> given_;
  std::unique_ptr<double[]> lazy_;
  double* data_ = nullptr;
  mutable std::atomic<std::size_t> ready_{0};
  mutable std::mutex grow_;
};

using SizeTablePtr = std::shared_ptr<const SizeTable>;

}  // namespace agglo::model
