#include "model/zeroed_buffer.hpp"

#include <sys/mman.h>

#include <cstdlib>
#include <new>
#include <utility>

namespace agglo::model {

namespace {
constexpr std::size_t mapping_threshold = 1 << 16;  // bytes; below: calloc
}

ZeroedBuffer::ZeroedBuffer(std::size_t size) : size_(size) {
  const std::size_t bytes = (size == 0 ? 1 : size) * sizeof(double);
  if (bytes >= mapping_threshold) {
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    data_ = static_cast<double*>(p);
    mapped_ = true;
  } else {
    data_ = static_cast<double*>(std::calloc(bytes / sizeof(double), sizeof(double)));
    if (!data_) throw std::bad_alloc();
  }
}

ZeroedBuffer::~ZeroedBuffer() { release(); }

ZeroedBuffer::ZeroedBuffer(ZeroedBuffer&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)), mapped_(std::exchange(other.mapped_, false)) {}

ZeroedBuffer& ZeroedBuffer::operator=(ZeroedBuffer&& other) noexcept {
  if (this != &other) {
    release();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
    mapped_ = std::exchange(other.mapped_, false);
  }
  return *this;
}

void ZeroedBuffer::release() {
  if (!data_) return;
  if (mapped_) {
    munmap(data_, (size_ == 0 ? 1 : size_) * sizeof(double));
  } else {
    std::free(data_);
  }
  data_ = nullptr;
}

}  // namespace agglo::model
