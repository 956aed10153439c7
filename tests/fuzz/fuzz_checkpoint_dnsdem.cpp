// libFuzzer target: the reader of DNS-DEM checkpoints (dem/dnsdem_checkpoint.cpp) as `agglo dnsdem
// --restart` uses it: the fingerprint, the stored run record and the full restore (configuration,
// flow state, particles, contacts, events, statistics) of a file. An input that starts with a seal
// gets a fresh one when its size is even, so that mutations reach the HDF5 reader instead of
// stopping at the checksum; odd-sized inputs are read as they are (the seal check itself).
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "dem/dnsdem.hpp"
#include "flow/sealed_hdf5.hpp"
#include "hdf5_ids.hpp"

namespace {
const std::filesystem::path& input_file() {
  static const std::filesystem::path file =
      (std::filesystem::is_directory("/dev/shm") ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path()) /
      ("agglo_fuzz_dnsdem_" + std::to_string(::getpid()) + ".h5");
  return file;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using agglo::dem::DnsDemRun;
  static const agglo::fuzz::Hdf5IdBaseline ids;
  const auto& file = input_file();
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  static const char magic[] = "agglo-sealed-hdf5 1\n";
  try {
    if (size % 2 == 0 && size > 512 && std::memcmp(data, magic, sizeof magic - 1) == 0)
      agglo::flow::write_seal(file, "fuzz");
    DnsDemRun::checkpoint_fingerprint(file);
    DnsDemRun::stored_record(file);
    // One thread whatever the file says (a restart may set --threads).
    DnsDemRun::RestartChanges changes;
    changes.threads = 1;
    const auto run = DnsDemRun::restore(file, changes);
    run->summary();
  } catch (const std::exception&) {
  }
  ids.check();
  return 0;
}
