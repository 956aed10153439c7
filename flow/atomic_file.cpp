#include "flow/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <streambuf>
#include <vector>

namespace agglo::flow {

std::string file_error_message(const std::filesystem::path& path, int error, const std::string& action) {
  return "cannot " + action + " " + path.string() + ": " + std::strerror(error);
}

TemporaryPath::TemporaryPath(std::filesystem::path final_path) : final_(std::move(final_path)) {
  temporary_ = final_;
  temporary_ += ".tmp." + std::to_string(::getpid());
}

TemporaryPath::~TemporaryPath() {
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
  }
}

void TemporaryPath::commit(bool sync_to_disk) {
  if (sync_to_disk) {
    const int fd = ::open(temporary_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw FileWriteError(file_error_message(final_, errno));
    const int synced = ::fsync(fd);
    const int error = errno;
    ::close(fd);
    if (synced != 0) throw FileWriteError(file_error_message(final_, error));
  }
  if (::rename(temporary_.c_str(), final_.c_str()) != 0)
    throw FileWriteError(file_error_message(final_, errno, "rename " + temporary_.string() + " to"));
  committed_ = true;
}

// A stream buffer over a file descriptor that keeps the first write error (errno).
class AtomicFile::Buffer : public std::streambuf {
 public:
  explicit Buffer(int fd) : fd_(fd), data_(1 << 16) { setp(data_.data(), data_.data() + data_.size()); }
  ~Buffer() override {
    if (fd_ >= 0) ::close(fd_);
  }
  int error() const { return error_; }
  // Writes out what is buffered and closes the descriptor; returns the first error (0: none).
  int finish() {
    drain();
    if (fd_ >= 0) {
      if (::close(fd_) != 0 && error_ == 0) error_ = errno;
      fd_ = -1;
    }
    return error_;
  }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  bool drain() {
    const char* p = pbase();
    std::size_t left = static_cast<std::size_t>(pptr() - pbase());
    while (left > 0 && error_ == 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
      } else {
        p += n;
        left -= static_cast<std::size_t>(n);
      }
    }
    setp(data_.data(), data_.data() + data_.size());
    return error_ == 0;
  }

  int fd_;
  int error_ = 0;
  std::vector<char> data_;
};

AtomicFile::AtomicFile(std::filesystem::path final_path) : temporary_(std::move(final_path)) {
  const int fd = ::open(temporary_.path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw FileWriteError(file_error_message(temporary_.final_path(), errno));
  buffer_ = std::make_unique<Buffer>(fd);
  stream_ = std::make_unique<std::ostream>(buffer_.get());
  stream_->precision(17);
}

AtomicFile::~AtomicFile() = default;

std::ostream& AtomicFile::stream() { return *stream_; }

void AtomicFile::commit() {
  stream_->flush();
  if (const int error = buffer_->finish(); error != 0) throw FileWriteError(file_error_message(path(), error));
  temporary_.commit();
}

void write_text_atomically(const std::filesystem::path& path, const std::string& text) {
  AtomicFile file(path);
  file.stream() << text;
  file.commit();
}

}  // namespace agglo::flow
