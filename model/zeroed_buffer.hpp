#pragma once
// A zero-initialised array of doubles whose memory the operating system provides lazily: large
// arrays are anonymous mappings (zero pages on first touch, never memset), small ones calloc. So
// creating a work array for the largest tracked size N costs (nearly) nothing until entries are
// used: the population-balance solver's work arrays cost memory traffic only over the sizes
// actually occupied (model/aggregation.hpp).
#include <cstddef>
#include <span>

namespace agglo::model {

class ZeroedBuffer {
 public:
  ZeroedBuffer() = default;
  explicit ZeroedBuffer(std::size_t size);
  ~ZeroedBuffer();
  ZeroedBuffer(ZeroedBuffer&& other) noexcept;
  ZeroedBuffer& operator=(ZeroedBuffer&& other) noexcept;
  ZeroedBuffer(const ZeroedBuffer&) = delete;
  ZeroedBuffer& operator=(const ZeroedBuffer&) = delete;

  double* data() { return data_; }
  const double* data() const { return data_; }
  std::size_t size() const { return size_; }
  double& operator[](std::size_t i) { return data_[i]; }
  double operator[](std::size_t i) const { return data_[i]; }
  std::span<double> span() { return {data_, size_}; }
  std::span<const double> span() const { return {data_, size_}; }
  operator std::span<double>() { return span(); }
  operator std::span<const double>() const { return span(); }

 private:
  void release();
  double* data_ = nullptr;
  std::size_t size_ = 0;
  bool mapped_ = false;
};

}  // namespace agglo::model
