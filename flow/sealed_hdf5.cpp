#include "flow/sealed_hdf5.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <optional>
#include <sstream>
#include <vector>

#include "flow/mpi_runtime.hpp"

#ifdef AGGLO_HAVE_MPI
#include <mpi.h>
#ifndef H5_HAVE_PARALLEL
#error "AGGLO_MPI needs the parallel HDF5 library (libhdf5-openmpi-dev): cmake/AggloDependencies.cmake"
#endif
#endif

namespace agglo::flow {

namespace {
constexpr std::size_t kBlock = 512;  // the HDF5 user block holding the seal
constexpr const char* kMagic = "agglo-sealed-hdf5 1\n";
constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

// A file descriptor closed on every path.
struct Descriptor {
  int fd;
  explicit Descriptor(int f) : fd(f) {}
  Descriptor(const Descriptor&) = delete;
  Descriptor& operator=(const Descriptor&) = delete;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

// CRC-32 of the bytes after the block; `length` receives their number.
std::uint32_t content_crc(int fd, const std::filesystem::path& path, std::uint64_t& length) {
  std::vector<unsigned char> buffer(1 << 20);
  uLong crc = crc32_z(0L, Z_NULL, 0);
  length = 0;
  off_t offset = static_cast<off_t>(kBlock);
  for (;;) {
    const ssize_t n = ::pread(fd, buffer.data(), buffer.size(), offset);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(file_error_message(path, errno, "read"));
    }
    if (n == 0) break;
    crc = crc32_z(crc, buffer.data(), static_cast<z_size_t>(n));
    offset += n;
    length += static_cast<std::uint64_t>(n);
  }
  return static_cast<std::uint32_t>(crc);
}

std::string seal_text(std::uint32_t crc, std::uint64_t length, const std::string& fingerprint) {
  char line[64];
  std::snprintf(line, sizeof line, "crc32 %08" PRIx32 "\nlength %" PRIu64 "\n", crc, length);
  return std::string(kMagic) + line + "fingerprint " + fingerprint + "\n";
}
void check_fingerprint(const std::string& fingerprint) {
  if (fingerprint.find('\n') != std::string::npos || fingerprint.size() > 256)
    throw std::invalid_argument("a file fingerprint is one line of at most 256 characters");
}

// Seals `path`; messages name `name` (the final name of a temporary file).
void seal(const std::filesystem::path& path, const std::filesystem::path& name, const std::string& fingerprint) {
  check_fingerprint(fingerprint);
  Descriptor file(::open(path.c_str(), O_RDWR | O_CLOEXEC));
  if (file.fd < 0) throw FileWriteError(file_error_message(name, errno));
  std::uint64_t length = 0;
  const std::uint32_t crc = content_crc(file.fd, name, length);
  std::string block = seal_text(crc, length, fingerprint);
  block.resize(kBlock, '\0');
  std::size_t done = 0;
  while (done < block.size()) {
    const ssize_t n = ::pwrite(file.fd, block.data() + done, block.size() - done, static_cast<off_t>(done));
    if (n < 0) {
      if (errno == EINTR) continue;
      throw FileWriteError(file_error_message(name, errno));
    }
    done += static_cast<std::size_t>(n);
  }
  const int fd = file.fd;
  file.fd = -1;
  if (::close(fd) != 0) throw FileWriteError(file_error_message(name, errno));
}
}  // namespace

std::string configuration_fingerprint(const nlohmann::json& configuration) {
  std::uint64_t hash = 14695981039346656037ull;
  for (const unsigned char c : configuration.dump()) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  char text[24];
  std::snprintf(text, sizeof text, "%016" PRIx64, hash);
  return text;
}

void write_seal(const std::filesystem::path& path, const std::string& fingerprint) { seal(path, path, fingerprint); }

FileSeal verify_seal(const std::filesystem::path& path) {
  Descriptor file(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (file.fd < 0) throw std::runtime_error(file_error_message(path, errno, "read"));
  char block[kBlock] = {};
  ssize_t got = 0;
  do {
    got = ::pread(file.fd, block, kBlock, 0);
  } while (got < 0 && errno == EINTR);
  if (got < 0) throw std::runtime_error(file_error_message(path, errno, "read"));
  if (got >= 8 && std::memcmp(block, kHdf5Signature, 8) == 0) return FileSeal{};
  const std::size_t magic = std::strlen(kMagic);
  if (static_cast<std::size_t>(got) < kBlock || std::memcmp(block, kMagic, magic) != 0)
    throw DamagedFile(path.string() + " is damaged: its first block holds neither the HDF5 signature nor an agglo seal");
  const std::string text(block + magic, ::strnlen(block + magic, kBlock - magic));
  std::istringstream in(text);
  std::string key, crc_text, fingerprint;
  std::uint64_t length = 0;
  in >> key >> crc_text;
  if (key != "crc32" || crc_text.size() != 8) throw DamagedFile(path.string() + " is damaged: its seal is unreadable");
  in >> key >> length;
  if (key != "length" || !in) throw DamagedFile(path.string() + " is damaged: its seal is unreadable");
  in >> key;
  if (key != "fingerprint") throw DamagedFile(path.string() + " is damaged: its seal is unreadable");
  in.get();  // the space after "fingerprint"
  std::getline(in, fingerprint);
  std::uint64_t actual = 0;
  const std::uint32_t crc = content_crc(file.fd, path, actual);
  if (actual != length) {
    std::ostringstream m;
    m << path.string() << " is damaged: it holds " << actual + kBlock << " bytes, its seal says " << length + kBlock
      << " (truncated or appended to)";
    throw DamagedFile(m.str());
  }
  char expected[16];
  std::snprintf(expected, sizeof expected, "%08" PRIx32, crc);
  if (crc_text != expected)
    throw DamagedFile(path.string() + " is damaged: its content does not match its checksum (crc32 " + expected +
                      ", the seal says " + crc_text + ")");
  return FileSeal{true, fingerprint};
}

SealedHdf5Writer::SealedHdf5Writer(std::filesystem::path final_path, std::string fingerprint)
    : temporary_(std::move(final_path)), fingerprint_(std::move(fingerprint)), file_(-1, H5Fclose) {
  check_fingerprint(fingerprint_);
  hdf5::Handle create(hdf5::checked(H5Pcreate(H5P_FILE_CREATE), "H5Pcreate"), H5Pclose);
  hdf5::check(H5Pset_userblock(create, kBlock), "H5Pset_userblock");
  hdf5::Handle access(hdf5::checked(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate"), H5Pclose);
  // In memory: HDF5 never writes to the disk, so no failed HDF5 write or close can leave a file
  // half-closed inside the library (HDF5 1.10 then crashes at exit in H5F__close_cb).
  hdf5::check(H5Pset_fapl_core(access, std::size_t{1} << 22, /*backing_store=*/0), "H5Pset_fapl_core");
  // Closing the file closes every object still open in it (error paths), so no id outlives it.
  hdf5::check(H5Pset_fclose_degree(access, H5F_CLOSE_STRONG), "H5Pset_fclose_degree");
  file_.id = hdf5::checked(H5Fcreate(temporary_.path().c_str(), H5F_ACC_TRUNC, create, access),
                           "creating " + temporary_.path().string() + " in memory");
}

SealedHdf5Writer::~SealedHdf5Writer() = default;

void SealedHdf5Writer::commit() {
  const auto& name = temporary_.final_path();
  // The image of the HDF5 part (it starts at the superblock; its base address is the user block's end).
  std::vector<unsigned char> image;
  try {
    hdf5::check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "H5Fflush");
    const ssize_t size = H5Fget_file_image(file_, nullptr, 0);
    if (size <= 0) hdf5::fail("H5Fget_file_image");
    image.resize(static_cast<std::size_t>(size));
    if (H5Fget_file_image(file_, image.data(), image.size()) != size) hdf5::fail("H5Fget_file_image");
    file_.close("closing the file");
  } catch (const std::exception& e) {
    throw FileWriteError("cannot write " + name.string() + ": " + e.what());
  }
  const uLong crc = crc32_z(crc32_z(0L, Z_NULL, 0), image.data(), image.size());
  std::string block = seal_text(static_cast<std::uint32_t>(crc), image.size(), fingerprint_);
  block.resize(kBlock, '\0');

  Descriptor file(::open(temporary_.path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
  if (file.fd < 0) throw FileWriteError(file_error_message(name, errno));
  auto write_all = [&](const unsigned char* data, std::size_t size) {
    while (size > 0) {
      const ssize_t n = ::write(file.fd, data, size);
      if (n < 0) {
        if (errno == EINTR) continue;
        throw FileWriteError(file_error_message(name, errno));
      }
      data += n;
      size -= static_cast<std::size_t>(n);
    }
  };
  write_all(reinterpret_cast<const unsigned char*>(block.data()), block.size());
  write_all(image.data(), image.size());
  if (::fsync(file.fd) != 0) throw FileWriteError(file_error_message(name, errno));
  const int fd = file.fd;
  file.fd = -1;
  if (::close(fd) != 0) throw FileWriteError(file_error_message(name, errno));
  temporary_.commit();
}

void write_sealed_hdf5(const std::filesystem::path& path, const std::string& fingerprint,
                       const std::function<void(hid_t file)>& body) {
  hdf5::QuietErrors quiet;
  try {
    SealedHdf5Writer file(path, fingerprint);
    body(file);
    file.commit();
  } catch (const FileWriteError&) {
    throw;
  } catch (const std::exception& e) {
    throw FileWriteError("cannot write " + path.string() + ": " + e.what());
  }
}

hdf5::Handle open_verified(const std::filesystem::path& path, FileSeal* seal) {
  const FileSeal s = verify_seal(path);
  if (seal != nullptr) *seal = s;
  hdf5::QuietErrors quiet;
  return hdf5::Handle(hdf5::checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "opening " + path.string()),
                      H5Fclose);
}

#ifdef AGGLO_HAVE_MPI
namespace {
std::string write_error(const std::filesystem::path& path, const std::exception& e) {
  if (dynamic_cast<const FileWriteError*>(&e) != nullptr) return e.what();
  return "cannot write " + path.string() + ": " + e.what();
}

// Every rank's part of a collective step done: returns, or throws the first failing rank's message
// on every rank (rank 0 FileWriteError, the others RootFailed).
void agree(const std::string& local_error) {
  const std::string error = mpi::first_error(local_error);
  if (error.empty()) return;
  if (mpi::is_root()) throw FileWriteError(error);
  throw RootFailed(error, false);
}

// The property lists of a file every rank opens through the MPI-IO driver.
hdf5::Handle mpio_access() {
  hdf5::Handle access(hdf5::checked(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate"), H5Pclose);
  hdf5::check(H5Pset_fapl_mpio(access, *static_cast<MPI_Comm*>(mpi::world_comm()), MPI_INFO_NULL),
              "H5Pset_fapl_mpio");
  // The metadata cache flushed by one collective write (HDF5 1.10); reads stay independent.
  hdf5::check(H5Pset_coll_metadata_write(access, true), "H5Pset_coll_metadata_write");
  return access;
}
}  // namespace

void write_sealed_hdf5(const std::filesystem::path& path, const std::string& fingerprint,
                       const SlabDecomposition& ranks, const std::function<void(hid_t file)>& body,
                       const std::function<void(hid_t file)>& root_body) {
  if (!ranks.distributed()) {
    write_sealed_hdf5(path, fingerprint, [&](hid_t file) {
      body(file);
      if (root_body) root_body(file);
    });
    return;
  }
  check_fingerprint(fingerprint);
  hdf5::QuietErrors quiet;
  std::optional<TemporaryPath> temporary;  // rank 0's: removed unless renamed
  std::string name;
  std::string error;
  if (ranks.root()) {
    temporary.emplace(path);
    name = temporary->path().string();
  }
  ranks.broadcast(name);
  hdf5::Handle file(-1, H5Fclose);
  try {
    hdf5::Handle create(hdf5::checked(H5Pcreate(H5P_FILE_CREATE), "H5Pcreate"), H5Pclose);
    hdf5::check(H5Pset_userblock(create, kBlock), "H5Pset_userblock");
    hdf5::Handle access = mpio_access();
    file.id = hdf5::checked(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, create, access), "creating " + name);
  } catch (const std::exception& e) {
    error = write_error(path, e);
  }
  agree(error);
  try {
    body(file);
  } catch (const std::exception& e) {
    error = write_error(path, e);
  }
  try {
    file.close("closing the file");  // collective: every rank closes, failed or not
  } catch (const std::exception& e) {
    if (error.empty()) error = write_error(path, e);
  }
  agree(error);  // every rank has closed the file
  if (root_body && ranks.root()) {
    try {
      hdf5::Handle serial(hdf5::checked(H5Fopen(name.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "reopening " + name), H5Fclose);
      root_body(serial);
      serial.close("closing the file");
    } catch (const std::exception& e) {
      error = write_error(path, e);
    }
  }
  agree(error);
  ranks.on_root([&] {
    seal(temporary->path(), path, fingerprint);
    temporary->commit(/*sync_to_disk=*/true);
  });
}

hdf5::Handle open_verified(const std::filesystem::path& path, FileSeal* seal, Ranks ranks) {
  if (ranks == Ranks::one || mpi::world_size() == 1) return open_verified(path, seal);
  int outcome = 0;  // 0 verified, 1 damaged, 2 unreadable
  std::string message;
  FileSeal s;
  if (mpi::is_root()) {
    try {
      s = verify_seal(path);
    } catch (const DamagedFile& e) {
      outcome = 1;
      message = e.what();
    } catch (const std::exception& e) {
      outcome = 2;
      message = e.what();
    }
  }
  mpi::broadcast(outcome);
  mpi::broadcast(message);
  if (outcome == 1) throw DamagedFile(message);
  if (outcome == 2) throw std::runtime_error(message);
  int sealed = s.sealed ? 1 : 0;
  mpi::broadcast(sealed);
  s.sealed = sealed != 0;
  mpi::broadcast(s.fingerprint);
  if (seal != nullptr) *seal = s;
  hdf5::QuietErrors quiet;
  hid_t file = -1;
  try {
    hdf5::Handle access = mpio_access();
    file = hdf5::checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, access), "opening " + path.string());
  } catch (const std::exception& e) {
    message = e.what();
  }
  hdf5::Handle handle(file, H5Fclose);
  message = mpi::first_error(message);
  if (!message.empty()) throw std::runtime_error(message);
  return handle;
}
#else
void write_sealed_hdf5(const std::filesystem::path& path, const std::string& fingerprint, const SlabDecomposition&,
                       const std::function<void(hid_t file)>& body, const std::function<void(hid_t file)>& root_body) {
  write_sealed_hdf5(path, fingerprint, [&](hid_t file) {
    body(file);
    if (root_body) root_body(file);
  });
}
hdf5::Handle open_verified(const std::filesystem::path& path, FileSeal* seal, Ranks) {
  return open_verified(path, seal);
}
#endif

}  // namespace agglo::flow
