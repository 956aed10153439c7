#include "model/size_table.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace agglo::model {

SizeTable::SizeTable(std::size_t max_size, Generator generate) : max_size_(max_size), generate_(std::move(generate)) {
  if (max_size_ < 1) throw std::invalid_argument("SizeTable: max_size = 0 is not allowed: need at least one size class");
  if (!generate_) throw std::invalid_argument("SizeTable: no generator");
  lazy_.reset(new double[max_size_ + 1]);  // default-initialised: pages are touched when computed
  data_ = lazy_.get();
  data_[0] = 0.0;
  ready_.store(1, std::memory_order_release);
}

SizeTable::SizeTable(std::vector<double> values) : given_(std::move(values)) {
  if (given_.size() < 2) {
    throw std::invalid_argument("SizeTable: " + std::to_string(given_.size()) +
                                " entries are not allowed: need max_size+1 >= 2");
  }
  max_size_ = given_.size() - 1;
  given_[0] = 0.0;
  data_ = given_.data();
  ready_.store(given_.size(), std::memory_order_release);
}

std::span<const double> SizeTable::values(std::size_t up_to) const {
  if (up_to > max_size_) {
    throw std::invalid_argument("SizeTable: size " + std::to_string(up_to) + " is above max_size " + std::to_string(max_size_));
  }
  if (ready_.load(std::memory_order_acquire) <= up_to) {
    std::lock_guard<std::mutex> lock(grow_);
    const std::size_t ready = ready_.load(std::memory_order_relaxed);
    if (ready <= up_to) {
      const std::size_t last = std::min(max_size_, std::max({up_to, 2 * ready, std::size_t{1023}}));
      generate_(ready, last, data_);
      ready_.store(last + 1, std::memory_order_release);
    }
  }
  return {data_, up_to + 1};
}

}  // namespace agglo::model
