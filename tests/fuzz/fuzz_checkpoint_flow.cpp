// libFuzzer target: the reader of flow-state files (flow/field_io.hpp), i.e. the checkpoints and
// field files of `agglo flow` as `agglo flow --restart`, `--initial FILE` and `agglo dnsdem
// --flow-field` read them. The input is written to a file and read. An input that starts with a
// seal gets a fresh one when its size is even, so that mutations reach the HDF5 reader instead of
// stopping at the checksum; odd-sized inputs are read as they are (the seal check itself).
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "flow/field_io.hpp"
#include "flow/sealed_hdf5.hpp"
#include "hdf5_ids.hpp"

namespace {
const std::filesystem::path& input_file() {
  static const std::filesystem::path file =
      (std::filesystem::is_directory("/dev/shm") ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path()) /
      ("agglo_fuzz_flow_" + std::to_string(::getpid()) + ".h5");
  return file;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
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
    agglo::flow::is_flow_state_file(file);
    agglo::flow::FlowFileRun run;
    const auto state = agglo::flow::read_flow_state(file, &run);
    // What a reader may rely on: the arrays have the size the grid says.
    const std::size_t cells = static_cast<std::size_t>(state.n) * state.n * (state.n / 2 + 1);
    for (int c = 0; c < 3; ++c) {
      if (state.velocity_hat[c].size() != cells) __builtin_trap();
      if (state.has_history && state.history[c].size() != cells) __builtin_trap();
    }
  } catch (const std::exception&) {
  }
  ids.check();
  return 0;
}
