#include "tools/output.hpp"

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <optional>
#include <stdexcept>
#include <vector>

#include "agglo_version.hpp"

namespace agglo::tools {

AtomicFile::AtomicFile(std::filesystem::path final_path) : final_(std::move(final_path)) {
  temporary_ = final_;
  temporary_ += ".tmp." + std::to_string(::getpid());
  out_.open(temporary_, std::ios::out | std::ios::trunc);
  if (!out_) throw std::runtime_error("cannot open " + temporary_.string() + " for writing");
  out_.precision(17);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throw std::runtime_error("write error on " + temporary_.string());
  out_.close();
  std::filesystem::rename(temporary_, final_);
  committed_ = true;
}

void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  AtomicFile file(path);
  write(file.stream());
  file.commit();
}

void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& value) {
  write_file_atomically(path, [&](std::ostream& out) { out << value.dump(2) << "\n"; });
}

std::filesystem::path prepare_output_folder(const std::string& out) {
  if (out.empty()) throw UsageError("--out is empty: give the folder to write the results into");
  const std::filesystem::path dir(out);
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw UsageError("--out = " + out + " is an existing file, not a folder");
  std::filesystem::create_directories(dir, ec);
  if (ec) throw UsageError("--out = " + out + ": cannot create the folder (" + ec.message() + ")");
  return dir;
}

namespace {
nlohmann::json option_value_to_json(const po::variable_value& v) {
  const auto& value = v.value();
  if (auto p = boost::any_cast<double>(&value)) return *p;
  if (auto p = boost::any_cast<int>(&value)) return *p;
  if (auto p = boost::any_cast<long>(&value)) return *p;
  if (auto p = boost::any_cast<unsigned>(&value)) return *p;
  if (auto p = boost::any_cast<unsigned long>(&value)) return *p;
  if (auto p = boost::any_cast<unsigned long long>(&value)) return *p;
  if (auto p = boost::any_cast<bool>(&value)) return *p;
  if (auto p = boost::any_cast<std::string>(&value)) return *p;
  if (auto p = boost::any_cast<std::vector<std::string>>(&value)) return *p;
  if (auto p = boost::any_cast<std::vector<double>>(&value)) return *p;
  return "<unprintable>";
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}
}  // namespace

nlohmann::json resolved_configuration(const std::string& command, const CommandLine& cl) {
  nlohmann::json options = nlohmann::json::object();
  for (const auto& [name, v] : cl.values) {
    if (name == "help") continue;
    options[name] = {{"value", option_value_to_json(v)}, {"source", v.defaulted() ? "default" : "given"}};
  }
  return {{"command", command}, {"arguments", cl.arguments}, {"config_files", cl.config_files}, {"options", options}};
}

nlohmann::json run_record(const std::string& command, const CommandLine& cl, std::optional<unsigned long long> seed) {
  nlohmann::json record;
  record["program"] = "agglo";
  record["version"] = kVersion;
  record["git"] = kGitDescribe;
  record["started_utc"] = utc_now();
  record["seed"] = seed ? nlohmann::json(*seed) : nlohmann::json(nullptr);
  record["configuration"] = resolved_configuration(command, cl);
  return record;
}

}  // namespace agglo::tools
