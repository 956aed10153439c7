#include "flow/hdf5_handle.hpp"

#include <cerrno>
#include <cstring>

namespace agglo::flow::hdf5 {

namespace {
struct Causes {
  std::string system;     // "error message = '...'" of a failed system call (sec2 driver)
  std::string innermost;  // the description of the deepest entry
};

herr_t collect(unsigned, const H5E_error2_t* e, void* data) {
  auto& c = *static_cast<Causes*>(data);
  if (e->desc == nullptr) return 0;
  const std::string desc = e->desc;
  if (c.innermost.empty()) c.innermost = desc;
  const std::string key = "error message = '";
  if (const auto at = desc.find(key); at != std::string::npos && c.system.empty()) {
    const auto begin = at + key.size();
    const auto end = desc.find('\'', begin);
    c.system = desc.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
  }
  return 0;
}
}  // namespace

std::string error_cause() {
  Causes c;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &c);
  return c.system.empty() ? c.innermost : c.system;
}

void fail(const std::string& what) {
  const int saved_errno = errno;
  std::string cause = error_cause();
  if (cause.empty() && saved_errno != 0) cause = std::strerror(saved_errno);
  throw std::runtime_error("HDF5: " + what + " failed" + (cause.empty() ? std::string() : " (" + cause + ")"));
}

void check_fits_in_file(hid_t object, std::size_t count, std::size_t value_size, const std::string& name) {
  const hid_t file = H5Iget_file_id(object);
  if (file < 0) fail("H5Iget_file_id");
  hsize_t size = 0;
  const herr_t status = H5Fget_filesize(file, &size);
  H5Fclose(file);
  if (status < 0) fail("H5Fget_filesize");
  if (value_size == 0 || count > size / value_size)
    throw std::runtime_error(name + " claims " + std::to_string(count) + " values of " + std::to_string(value_size) +
                             " bytes, more than the file's " + std::to_string(size) + " bytes hold");
}

void check_stored_type(hid_t dataset, hid_t type, const std::string& name) {
  Handle stored(checked(H5Dget_type(dataset), "H5Dget_type"), H5Tclose);
  if (H5Tequal(stored, type) <= 0) throw std::runtime_error(name + " is not stored with the type agglo writes");
}

void check_single_value(hid_t attribute, const std::string& name) {
  Handle space(checked(H5Aget_space(attribute), "H5Aget_space"), H5Sclose);
  if (H5Sget_simple_extent_npoints(space) != 1) throw std::runtime_error(name + " does not hold one value");
}

}  // namespace agglo::flow::hdf5
