// Files that are complete or absent, and damage that is found (flow/atomic_file.hpp,
// flow/sealed_hdf5.hpp): a write failure names the file and the cause and leaves the earlier file
// as it was; any damage to a sealed file — a zeroed range, a truncated or appended file — is
// refused before the file is used; files written before sealing still read.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "flow/atomic_file.hpp"
#include "flow/field_io.hpp"
#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"
#include "flow/sealed_hdf5.hpp"
#include "flow_test_util.hpp"

namespace agglo::flow {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("agglo_sealed_" + std::to_string(::getpid()) + "_" + name);
}

std::vector<char> bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void write_bytes(const std::filesystem::path& p, const std::vector<char>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

FlowState random_state(int n) {
  NavierStokesSolver s(test::small_grid(n), {0.01, 0.01});
  set_random_field(s, {0.3, 3.0, 5});
  s.step();
  s.step();
  return s.state();
}

// For its lifetime, a file may grow to at most `bytes`; a write beyond fails with EFBIG (SIGXFSZ
// ignored), as on a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    previous_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = saved_;
    limit.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &limit);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_);
  }

 private:
  rlimit saved_{};
  void (*previous_)(int) = nullptr;
};

bool leftovers_beside(const std::filesystem::path& file) {
  for (const auto& e : std::filesystem::directory_iterator(file.parent_path()))
    if (e.path().filename().string().rfind(file.filename().string() + ".tmp.", 0) == 0) return true;
  return false;
}

TEST(SealedFile, AnyDamageIsRefusedBeforeUse) {
  const auto file = temp_path("damaged.h5");
  const FlowState state = random_state(16);
  write_flow_state(file, state, {"{\"run\": 1}", "0123456789abcdef", true});
  FlowFileRun run;
  const FlowState intact = read_flow_state(file, &run);
  EXPECT_TRUE(run.sealed);
  EXPECT_EQ(run.fingerprint, "0123456789abcdef");
  EXPECT_EQ(run.record, "{\"run\": 1}");
  EXPECT_EQ(intact.velocity_hat[0], state.velocity_hat[0]);

  const auto good = bytes_of(file);
  ASSERT_GT(good.size(), 60000u);
  // 8 KB zeroed in the middle (where the field's modes are not zero).
  auto zeroed = good;
  std::fill(zeroed.begin() + 30000, zeroed.begin() + 30000 + 8192, 0);
  ASSERT_NE(zeroed, good);
  write_bytes(file, zeroed);
  EXPECT_THROW(read_flow_state(file), DamagedFile);
  // The last 40 KB zeroed (a full disk under the old writer), the tail cut off, bytes appended.
  auto tail = good;
  std::fill(tail.end() - 40000, tail.end(), 0);
  write_bytes(file, tail);
  EXPECT_THROW(read_flow_state(file), DamagedFile);
  write_bytes(file, std::vector<char>(good.begin(), good.end() - 1000));
  EXPECT_THROW(read_flow_state(file), DamagedFile);
  auto longer = good;
  longer.insert(longer.end(), 100, 'x');
  write_bytes(file, longer);
  EXPECT_THROW(read_flow_state(file), DamagedFile);
  // The seal itself damaged: the HDF5 part would still open, the file is refused.
  auto seal = good;
  std::fill(seal.begin(), seal.begin() + 64, 0);
  write_bytes(file, seal);
  EXPECT_THROW(read_flow_state(file), DamagedFile);
  try {
    verify_seal(file);
  } catch (const DamagedFile& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  write_bytes(file, good);
  EXPECT_NO_THROW(read_flow_state(file));
  std::filesystem::remove(file);
}

TEST(SealedFile, FilesWrittenBeforeSealingStillRead) {
  // A flow state as agglo wrote it before sealing: plain HDF5 from byte 0, no user block.
  const auto sealed = temp_path("sealed.h5");
  const auto plain = temp_path("plain.h5");
  const FlowState state = random_state(16);
  write_flow_state(sealed, state);
  {
    hdf5::QuietErrors quiet;
    hdf5::Handle file(H5Fcreate(plain.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    ASSERT_GE(file.id, 0);
    write_flow_group(file, state);
  }
  FlowFileRun run;
  const FlowState read = read_flow_state(plain, &run);
  EXPECT_FALSE(run.sealed);
  EXPECT_EQ(read.velocity_hat[2], state.velocity_hat[2]);
  EXPECT_FALSE(verify_seal(plain).sealed);
  EXPECT_TRUE(verify_seal(sealed).sealed);
  std::filesystem::remove(sealed);
  std::filesystem::remove(plain);
}

TEST(SealedFile, AFailedWriteNamesTheFileAndTheCauseAndKeepsTheEarlierFile) {
  const auto file = temp_path("full.h5");
  const FlowState small = random_state(16);
  write_flow_state(file, small);
  const auto before = bytes_of(file);
  const FlowState big = random_state(32);  // a file of ~1.7 MB
  {
    FileSizeLimit limit(256 * 1024);
    try {
      write_flow_state(file, big);
      ADD_FAILURE() << "a write past the file size limit succeeded";
    } catch (const FileWriteError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(file.string()), std::string::npos) << m;
      EXPECT_NE(m.find(std::strerror(EFBIG)), std::string::npos) << m;
    }
  }
  EXPECT_EQ(bytes_of(file), before);  // the earlier file is untouched
  EXPECT_FALSE(leftovers_beside(file));
  EXPECT_NO_THROW(read_flow_state(file));
  std::filesystem::remove(file);
}

TEST(AtomicFile, AFailedTextWriteNamesTheFileAndTheCause) {
  const auto file = temp_path("table.csv");
  write_text_atomically(file, "old\n");
  {
    FileSizeLimit limit(4096);
    AtomicFile out(file);
    for (int k = 0; k < 10000; ++k) out.stream() << "0.123456789,0.987654321\n";
    try {
      out.commit();
      ADD_FAILURE() << "a write past the file size limit succeeded";
    } catch (const FileWriteError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(file.string()), std::string::npos) << m;
      EXPECT_NE(m.find(std::strerror(EFBIG)), std::string::npos) << m;
    }
  }
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "old");
  EXPECT_FALSE(leftovers_beside(file));
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace agglo::flow
