#pragma once
// Sealed HDF5 files: the integrity check of every checkpoint and field file agglo writes (flow
// states, DNS-DEM checkpoints, snapshots).
//
// The file is created with a 512-byte HDF5 user block (HDF5 itself starts at byte 512 and ignores
// the block; h5py, h5dump and ParaView read the file as usual). When the HDF5 part is complete and
// closed, the block receives the seal, a few lines of text:
//   agglo-sealed-hdf5 1
//   crc32 <8 hex digits>      zlib's CRC-32 of every byte after the block
//   length <bytes>            the number of bytes after the block
//   fingerprint <text>        the configuration the file belongs to (may be empty)
// so that any damage anywhere — a zeroed range, a truncated or extended file, a flipped bit in a
// dataset, an attribute or HDF5's own metadata — is found before the file is used. (HDF5's
// Fletcher32 filter would cover raw dataset chunks only: neither attributes nor metadata, nor empty
// datasets, which cannot be chunked.) Check it by hand:
//   python3 -c "import sys,zlib; d=open(sys.argv[1],'rb').read(); print(hex(zlib.crc32(d[512:])))" F
//
// A file that starts with the HDF5 signature at byte 0 was written before files were sealed: it
// reads as `sealed = false` and is not verified. A user block without a valid seal is damage.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include "flow/atomic_file.hpp"
#include "flow/hdf5_handle.hpp"
#include "flow/slab_decomposition.hpp"

namespace agglo::flow {

// The file's content does not match its seal (or the seal is unreadable).
class DamagedFile : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FileSeal {
  bool sealed = false;      // false: written before agglo sealed its files (nothing verified)
  std::string fingerprint;  // of the configuration the file belongs to; empty if none
};

// The fingerprint of a configuration: FNV-1a (64 bit) of its compact JSON text, 16 hex digits.
std::string configuration_fingerprint(const nlohmann::json& configuration);

// Checks the seal of `path`: throws DamagedFile naming the file and what is wrong,
// std::runtime_error if the file cannot be read at all.
FileSeal verify_seal(const std::filesystem::path& path);

// Writes the seal of an HDF5 file that has a 512-byte user block and is closed.
void write_seal(const std::filesystem::path& path, const std::string& fingerprint);

// An HDF5 file being written. HDF5 builds it in memory (its core driver) with room for the user
// block; commit() takes the image, writes the seal and the image under a temporary name
// (flow/atomic_file.hpp) with checked writes, syncs it to disk and renames it over the final name.
// So HDF5 never writes to the disk itself: a full disk is one failed write() of ours, named with
// its cause, and cannot leave a half-closed file inside HDF5 (HDF5 1.10 crashes at exit in
// H5F__close_cb after a failed H5Fclose). Memory: the file's size, twice while committing.
// Destroyed without commit() it leaves nothing behind.
class SealedHdf5Writer {
 public:
  SealedHdf5Writer(std::filesystem::path final_path, std::string fingerprint = "");
  SealedHdf5Writer(const SealedHdf5Writer&) = delete;
  SealedHdf5Writer& operator=(const SealedHdf5Writer&) = delete;
  ~SealedHdf5Writer();

  hid_t id() const { return file_.id; }
  operator hid_t() const { return file_.id; }
  void commit();  // throws FileWriteError naming the final file and the cause

 private:
  TemporaryPath temporary_;
  std::string fingerprint_;
  hdf5::Handle file_;
};

// Writes `path` as a sealed HDF5 file whose content `body` puts into the open file. Any failure
// (of body, a write, the close or the rename) throws FileWriteError "cannot write PATH: <cause>"
// and leaves no file behind; an earlier file of that name stays as it was.
void write_sealed_hdf5(const std::filesystem::path& path, const std::string& fingerprint,
                       const std::function<void(hid_t file)>& body);

// Opens an HDF5 file for reading after verify_seal(); throws DamagedFile or std::runtime_error.
hdf5::Handle open_verified(const std::filesystem::path& path, FileSeal* seal = nullptr);

// ---- the same files on P MPI ranks (docs/mpi.md) ---------------------------------------------

// write_sealed_hdf5 by every rank of `ranks` into one file: on several ranks HDF5 writes the file
// through its MPI-IO driver (H5Pset_fapl_mpio; `body` runs on every rank, its metadata calls
// collective as HDF5 requires, its dataset transfers collective, flow/slab_hdf5.hpp). Rank 0 names
// the temporary file; when every rank has closed it, rank 0 alone seals it — the CRC-32 streamed
// from the file in 1 MiB blocks, never the whole file in memory — syncs it and renames it over
// `path`. The user block, seal and rename are those of the serial file, so the file is the same
// (the datasets, attributes and seal; not necessarily its byte layout). A failure on any rank fails
// every rank: rank 0 throws FileWriteError "cannot write PATH: <first failing rank's cause>", the
// others RootFailed with that message, and no file is left behind. Unlike the serial writer, HDF5
// writes to the disk itself. `root_body`, if given, then runs on rank 0 alone, on the closed file
// reopened with HDF5's default driver, to add what only rank 0 holds (the DNS-DEM checkpoint's
// particles, gathered there) with serial HDF5 calls, before the seal; a failure of it fails every
// rank likewise. One rank: write_sealed_hdf5 above, with `body` then `root_body` on the one file.
void write_sealed_hdf5(const std::filesystem::path& path, const std::string& fingerprint,
                       const SlabDecomposition& ranks, const std::function<void(hid_t file)>& body,
                       const std::function<void(hid_t file)>& root_body = {});

// open_verified on every rank (Ranks::world on several ranks): rank 0 verifies the seal and every
// rank receives the outcome — the same DamagedFile or std::runtime_error, with the same message, on
// every rank — then every rank opens the file through the MPI-IO driver. Ranks::one, or one rank:
// open_verified above.
hdf5::Handle open_verified(const std::filesystem::path& path, FileSeal* seal, Ranks ranks);

}  // namespace agglo::flow
