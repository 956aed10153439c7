// libFuzzer target: the readers of a DNS-DEM run folder (model/run_folder.hpp: run.json, counts.csv,
// pdf_*.csv, events.csv, breakages.csv, agglomerates.csv, breakage_by_size.csv, flow_stats.csv) on
// arbitrary bytes. The readers take a file name, so the input is written to a scratch file first;
// each reader checks its own header, so every reader sees every input. Bad input must end in
// std::invalid_argument naming the file; a crash or undefined behaviour is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "model/run_folder.hpp"

namespace {
// In memory (/dev/shm) where the system has it: the file is rewritten for every input, and removed
// when the fuzzer exits.
struct ScratchFile {
  std::string path;
  ScratchFile() {
    const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm") ? std::filesystem::path("/dev/shm")
                                                                                 : std::filesystem::temp_directory_path();
    path = (dir / ("agglo_fuzz_run_folder_" + std::to_string(::getpid()) + ".csv")).string();
  }
  ~ScratchFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

const std::string& scratch_file() {
  static const ScratchFile file;
  return file.path;
}

template <class Read>
void attempt(Read&& read) {
  try {
    read(scratch_file());
  } catch (const std::invalid_argument&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::ofstream out(scratch_file(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  namespace m = agglo::model;
  attempt([](const std::string& f) { m::read_run_json(f); });
  attempt([](const std::string& f) { m::read_counts_csv(f); });
  attempt([](const std::string& f) { m::read_velocity_pdf_csv(f); });
  attempt([](const std::string& f) {
    for (const auto& h : m::read_velocity_pdf_csv(f)) h.normalisation_count();
  });
  attempt([](const std::string& f) { m::read_events_csv(f); });
  attempt([](const std::string& f) { m::read_breakages_csv(f); });
  attempt([](const std::string& f) {
    const auto samples = m::read_agglomerates_csv(f);
    m::mean_number_in_window(samples, 1, 0.0, 1e300);
  });
  attempt([](const std::string& f) { m::read_breakage_by_size_csv(f); });
  attempt([](const std::string& f) { m::read_flow_stats_csv(f); });
  return 0;
}
