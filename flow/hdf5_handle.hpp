#pragma once
// Small RAII and error helpers for the HDF5 C API, shared by every HDF5 writer and reader in agglo
// (flow/field_io.cpp, flow/sealed_hdf5.cpp, dem/dnsdem_checkpoint.cpp): ids are closed on every
// path, failures become std::runtime_error naming the operation and, for a failed write, the
// cause HDF5 recorded ("No space left on device"), and HDF5's own error-stack printing is muted
// while we report our own.
#include <hdf5.h>

#include <stdexcept>
#include <string>

namespace agglo::flow::hdf5 {

// The innermost cause on HDF5's error stack: the system's message of a failed read or write
// ("No space left on device"), else HDF5's own description; empty if the stack is empty.
std::string error_cause();

// "HDF5: <what> failed (<cause>)".
[[noreturn]] void fail(const std::string& what);

// An HDF5 id with the function that closes it. The destructor closes without checking (it runs on
// error paths); writers call close() to check the result.
struct Handle {
  hid_t id = -1;
  herr_t (*close_function)(hid_t) = nullptr;
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close_function(c) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id(other.id), close_function(other.close_function) { other.id = -1; }
  ~Handle() {
    if (id >= 0 && close_function != nullptr) close_function(id);
  }
  // Closes now; throws naming `what` if HDF5 reports a failure (a write it could not complete).
  void close(const std::string& what) {
    const hid_t i = id;
    id = -1;
    if (i >= 0 && close_function != nullptr && close_function(i) < 0) fail(what);
  }
  operator hid_t() const { return id; }
};

inline hid_t checked(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}

inline void check(herr_t status, const std::string& what) {
  if (status < 0) fail(what);
}

// Refuses an object (dataset or attribute) of `count` values of `value_size` bytes that its file
// cannot hold — a damaged or forged size — before anything is allocated for it.
void check_fits_in_file(hid_t object, std::size_t count, std::size_t value_size, const std::string& name);

// Refuses a dataset not stored as `type` (the type agglo writes it with): a damaged type would make
// HDF5 convert, slowly or into garbage.
void check_stored_type(hid_t dataset, hid_t type, const std::string& name);

// Refuses an attribute that holds other than one value (before it is read into one variable).
void check_single_value(hid_t attribute, const std::string& name);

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
