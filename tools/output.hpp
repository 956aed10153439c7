#pragma once
// Output that is complete or absent (DESIGN.md §6): every file is written under a temporary name
// in the same folder and renamed over its final name only when it is complete, so a crash or an
// interrupt never leaves a half-written file behind.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "tools/cli.hpp"

namespace agglo::tools {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary file unless commit() succeeded

  std::ofstream& stream() { return out_; }
  void commit();  // flush, close, rename onto the final name; throws std::runtime_error on failure
  const std::filesystem::path& path() const { return final_; }

 private:
  std::filesystem::path final_;
  std::filesystem::path temporary_;
  std::ofstream out_;
  bool committed_ = false;
};

// Writes `path` atomically with the content that `write` puts on the stream.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& value);

// Creates the output folder (and parents). Throws UsageError naming --out if it cannot, or if it
// names an existing file.
std::filesystem::path prepare_output_folder(const std::string& out_option_value);

// The resolved configuration of a command: every option with its final value (command line, config
// file or default) and where it came from, plus program version, command line and config files.
nlohmann::json resolved_configuration(const std::string& command, const CommandLine& cl);

// The record every run writes (run.json or inside summary.json): resolved configuration, version,
// git commit, UTC start time and the random seed (null for deterministic commands).
nlohmann::json run_record(const std::string& command, const CommandLine& cl, std::optional<unsigned long long> seed);

}  // namespace agglo::tools
