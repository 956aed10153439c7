#pragma once
// Small RAII and error helpers for the HDF5 C API, shared by every HDF5 writer and reader in agglo
// (flow/field_io.cpp, dem/dnsdem_checkpoint.cpp): ids are closed on every path, failures become
// std::runtime_error naming the operation, and HDF5's own error-stack printing is muted while we
// report our own.
#include <hdf5.h>

#include <stdexcept>
#include <string>

namespace agglo::flow::hdf5 {

// An HDF5 id with the function that closes it.
struct Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (id >= 0 && close != nullptr) close(id);
  }
  operator hid_t() const { return id; }
};

inline hid_t checked(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: " + what + " failed");
  return id;
}

inline void check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5: " + what + " failed");
}

// Mutes HDF5's automatic error printing for its lifetime.
class QuietErrors {
 public:
  QuietErrors() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

}  // namespace agglo::flow::hdf5
