// Integrity of the DNS-DEM checkpoints (dem/dnsdem_checkpoint.cpp, flow/sealed_hdf5.hpp): a damaged
// checkpoint is refused and the older intact one named, a checkpoint of another configuration is
// refused, and checkpoint/latest cannot lead outside the checkpoint folder.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/dnsdem.hpp"
#include "flow/sealed_hdf5.hpp"

using agglo::dem::DnsDemConfig;
using agglo::dem::DnsDemRun;

namespace {

DnsDemConfig tiny() {
  DnsDemConfig c;
  c.grid = 16;
  c.viscosity = 0.01;
  c.spin_up = 0.5;
  c.particles = 500;
  c.radius = 0.03;
  c.young = 1e8;
  c.t_end = 0.02;
  c.checkpoint_interval = 0.01;
  c.output_interval = 0.01;
  c.pdf_window = {0.0, 10.0};
  c.size_window = {0.0, 10.0};
  c.max_impact_speed = 0.5;
  return c;
}

std::filesystem::path scratch(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("agglo_ckpt_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

// Inverts the stored bytes of an HDF5 dataset (up to 8 KB), as a disk or a copy might damage them.
void damage_dataset(const std::filesystem::path& file, const char* dataset) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  ASSERT_GE(d, 0);
  const haddr_t offset = H5Dget_offset(d);
  const hsize_t size = H5Dget_storage_size(d);
  H5Dclose(d);
  H5Fclose(f);
  ASSERT_GT(size, 0u);
  std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
  std::vector<char> bytes(std::min<hsize_t>(size, 8192));
  io.seekg(static_cast<std::streamoff>(offset));
  io.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  for (auto& b : bytes) b = static_cast<char>(~b);
  io.seekp(static_cast<std::streamoff>(offset));
  io.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string invalid_argument_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(DnsDemCheckpoint, ADamagedCheckpointIsRefusedNamingTheOlderIntactOne) {
  auto run = DnsDemRun::start(tiny());
  const auto dir = scratch("damaged") / "checkpoint";
  const auto older = run->write_checkpoint(dir, "{}");
  run->step();
  const auto newer = run->write_checkpoint(dir, "{}");
  ASSERT_NE(older, newer);
  const std::string fingerprint = run->config().fingerprint();
  EXPECT_EQ(DnsDemRun::restart_checkpoint(dir, fingerprint), newer);
  EXPECT_EQ(DnsDemRun::checkpoint_fingerprint(newer), fingerprint);

  damage_dataset(newer, "/dem/contact_force");
  EXPECT_THROW(DnsDemRun::restore(newer, std::nullopt, std::nullopt), agglo::flow::DamagedFile);
  const std::string m = invalid_argument_of([&] { DnsDemRun::restart_checkpoint(dir, fingerprint); });
  EXPECT_NE(m.find("--restart"), std::string::npos) << m;
  EXPECT_NE(m.find("damaged"), std::string::npos) << m;
  EXPECT_NE(m.find(older.filename().string() + " is intact"), std::string::npos) << m;
  // The older checkpoint damaged too: none to offer.
  damage_dataset(older, "/dem/position");
  const std::string none = invalid_argument_of([&] { DnsDemRun::restart_checkpoint(dir, fingerprint); });
  EXPECT_NE(none.find("no older intact checkpoint"), std::string::npos) << none;
  std::filesystem::remove_all(dir.parent_path());
}

TEST(DnsDemCheckpoint, ACheckpointOfAnotherConfigurationIsRefused) {
  auto run = DnsDemRun::start(tiny());
  const auto dir = scratch("foreign") / "checkpoint";
  run->write_checkpoint(dir, "{}");
  DnsDemConfig other = tiny();
  other.surface_energy = 0.5;
  ASSERT_NE(other.fingerprint(), run->config().fingerprint());
  const std::string m = invalid_argument_of([&] { DnsDemRun::restart_checkpoint(dir, other.fingerprint()); });
  EXPECT_NE(m.find("another configuration"), std::string::npos) << m;
  // What a restart may change leaves the fingerprint as it is.
  DnsDemConfig longer = tiny();
  longer.t_end = 5.0;
  longer.threads = 2;
  EXPECT_EQ(longer.fingerprint(), tiny().fingerprint());
  std::filesystem::remove_all(dir.parent_path());
}

TEST(DnsDemCheckpoint, TheLatestPointerNamesAFileOfTheFolderOnly) {
  auto run = DnsDemRun::start(tiny());
  const auto root = scratch("pointer");
  const auto dir = root / "run" / "checkpoint";
  const auto file = run->write_checkpoint(dir, "{}");
  // A checkpoint outside the run folder, and pointers that lead to it.
  std::filesystem::copy_file(file, root / "other.h5");
  for (const std::string& target :
       std::vector<std::string>{"../../other.h5", (root / "other.h5").string(), "checkpoint_0.h5/../../../other.h5"}) {
    std::ofstream(dir / "latest") << target << "\n";
    const std::string m = invalid_argument_of([&] { DnsDemRun::latest_checkpoint(dir); });
    EXPECT_NE(m.find("not a checkpoint file of this folder"), std::string::npos) << target << ": " << m;
  }
  std::ofstream(dir / "latest") << file.filename().string() << "\n";
  EXPECT_EQ(DnsDemRun::latest_checkpoint(dir), file);
  std::filesystem::remove_all(root);
}

}  // namespace
