#pragma once
// For the checkpoint fuzz targets: HDF5 ids our readers left open. HDF5 itself leaks memory on some
// malformed files (inside H5Fopen, with no id returned: lsan.supp suppresses those); an id left
// open by our code is found here instead, by counting the ids of each kind against the count
// before the first input (predefined datatypes are ids too).
#include <hdf5.h>

#include <array>

namespace agglo::fuzz {

inline std::array<hsize_t, 6> open_hdf5_ids() {
  const std::array<H5I_type_t, 6> types{H5I_FILE, H5I_GROUP, H5I_DATATYPE, H5I_DATASPACE, H5I_DATASET, H5I_ATTR};
  std::array<hsize_t, 6> counts{};
  for (std::size_t k = 0; k < types.size(); ++k) H5Inmembers(types[k], &counts[k]);
  return counts;
}

// The ids open before the first input; check() traps (a finding) if more are open after one.
class Hdf5IdBaseline {
 public:
  Hdf5IdBaseline() : baseline_(open_hdf5_ids()) {}
  void check() const {
    const auto now = open_hdf5_ids();
    for (std::size_t k = 0; k < now.size(); ++k)
      if (now[k] > baseline_[k]) __builtin_trap();
  }

 private:
  std::array<hsize_t, 6> baseline_;
};

}  // namespace agglo::fuzz
