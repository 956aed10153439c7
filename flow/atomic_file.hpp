#pragma once
// Files that are complete or absent (docs/design.md §6); the one owner of writing files in agglo
// (flow/, dem/ and tools/ through tools/output.hpp). A file is built under a temporary name beside
// its final name (NAME.tmp.<pid>); every write and the final close are checked, and only a
// complete file is renamed over NAME. A failure removes the temporary file and throws
// FileWriteError naming the file and the cause: "cannot write run/flow_stats.csv: No space left
// on device".
#include <filesystem>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <string>

namespace agglo::flow {

class FileWriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "cannot <action> PATH: <strerror(error)>".
std::string file_error_message(const std::filesystem::path& path, int error, const std::string& action = "write");

// The temporary name of a file being built: removed on destruction unless commit() renamed it over
// the final name.
class TemporaryPath {
 public:
  explicit TemporaryPath(std::filesystem::path final_path);
  TemporaryPath(const TemporaryPath&) = delete;
  TemporaryPath& operator=(const TemporaryPath&) = delete;
  ~TemporaryPath();

  const std::filesystem::path& path() const { return temporary_; }
  const std::filesystem::path& final_path() const { return final_; }
  // fsync (when asked) and rename over the final name; throws FileWriteError.
  void commit(bool sync_to_disk = false);

 private:
  std::filesystem::path final_;
  std::filesystem::path temporary_;
  bool committed_ = false;
};

// A text file written through a stream. Write errors are remembered and reported by commit().
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path final_path);  // throws FileWriteError
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary file unless commit() succeeded

  std::ostream& stream();
  // Writes out the buffer, closes (checked) and renames over the final name; throws FileWriteError.
  void commit();
  const std::filesystem::path& path() const { return temporary_.final_path(); }

 private:
  class Buffer;
  TemporaryPath temporary_;
  std::unique_ptr<Buffer> buffer_;
  std::unique_ptr<std::ostream> stream_;
};

void write_text_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace agglo::flow
