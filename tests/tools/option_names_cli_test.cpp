// The shared flow option group (flow/flow_options.hpp, docs/options.md): `agglo flow` and
// `agglo dnsdem` take the flow parameters under the same names; the earlier spellings still work,
// on the command line and in INI files, with a deprecation message on stderr; run.json records the
// current names; and a configuration stored under the earlier names is checked under the new ones.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "dem/dnsdem.hpp"
#include "run_program.hpp"
#include "tools/cli.hpp"
#include "tools/option_table.hpp"
#include "tools/output.hpp"

using agglo::test::fresh_directory;
using agglo::test::read_json;
using agglo::test::run_agglo;
using agglo::test::run_agglo_arguments;

namespace {

const std::vector<std::string> kSharedNames{"--grid",           "--viscosity",      "--dealias",
                                            "--forcing-wavenumber", "--forcing-energy", "--forcing-power",
                                            "--forcing-relaxation-time", "--initial-energy", "--initial-peak",
                                            "--flow-seed"};

bool lists_option(const std::string& help, const std::string& option) {
  return help.find("  " + option + " ") != std::string::npos;
}

void expect_contains(const agglo::test::ProgramResult& r, const std::string& text) {
  EXPECT_NE(r.output.find(text), std::string::npos) << "expected '" << text << "' in: " << r.output;
}

}  // namespace

TEST(SharedOptionNames, FlowAndDnsdemListTheFlowParametersUnderTheSameNames) {
  const auto flow = run_agglo("flow", "--help");
  const auto dnsdem = run_agglo("dnsdem", "--help");
  ASSERT_EQ(flow.status, 0);
  ASSERT_EQ(dnsdem.status, 0);
  for (const auto& name : kSharedNames) {
    EXPECT_TRUE(lists_option(flow.output, name)) << name << " missing in agglo flow --help";
    EXPECT_TRUE(lists_option(dnsdem.output, name)) << name << " missing in agglo dnsdem --help";
  }
  // The deprecated spellings are not offered any more, and no command has a --seed of another meaning.
  for (const std::string old : {"--forcing-band", "--target-energy", "--forcing-relaxation", "--peak-wavenumber",
                                "--dealiasing", "--seed"}) {
    EXPECT_FALSE(lists_option(flow.output, old)) << old;
    EXPECT_FALSE(lists_option(dnsdem.output, old)) << old;
  }
  EXPECT_TRUE(lists_option(dnsdem.output, "--particle-seed"));
}

TEST(SharedOptionNames, EarlierSpellingsWorkWithADeprecationMessage) {
  const auto dir = fresh_directory("option_names_old");
  // Command line: the value reaches the new option (its check names the new name).
  const auto band = run_agglo("dnsdem", "--out", (dir / "a").string(), "--forcing-band", "-1");
  EXPECT_EQ(band.status, 2) << band.output;
  expect_contains(band, "--forcing-band is deprecated; use --forcing-wavenumber");
  expect_contains(band, "--forcing-wavenumber = -1 is not allowed");
  const auto seed = run_agglo("flow", "--out", (dir / "b").string(), "--seed=-3");
  EXPECT_EQ(seed.status, 2) << seed.output;
  expect_contains(seed, "--seed is deprecated; use --flow-seed");
  expect_contains(seed, "--flow-seed = -3 is not allowed");
  // INI file: the message names the file and the line.
  const auto ini = dir / "old.ini";
  std::filesystem::create_directories(dir);
  {
    std::ofstream out(ini);
    out << "# written for an earlier agglo\ntarget-energy = -1\n";
  }
  const auto file = run_agglo("dnsdem", "--out", (dir / "c").string(), "--config", ini.string());
  EXPECT_EQ(file.status, 2) << file.output;
  expect_contains(file, ini.string() + ", line 2: --target-energy is deprecated; use --forcing-energy");
  expect_contains(file, "--forcing-energy = -1 is not allowed");
  std::filesystem::remove_all(dir);
}

TEST(SharedOptionNames, RunJsonRecordsTheCurrentNames) {
  const auto dir = fresh_directory("option_names_record");
  const auto out = dir / "run";
  // A run of a second, given with two earlier spellings.
  const auto r = run_agglo_arguments(
      {"dnsdem", "--out", out.string(), "--quiet", "--grid", "16", "--viscosity", "0.01", "--particles", "200",
       "--radius", "0.03", "--young", "1e8", "--max-impact-speed", "0.5", "--stokes", "2", "--adhesion", "2",
       "--spin-up", "0", "--t-end", "0.01", "--output-interval", "0.005", "--checkpoint-interval", "0.005",
       "--pdf-window", "0:1", "--size-window", "0:1", "--target-energy", "0.2", "--seed", "7"});
  ASSERT_EQ(r.status, 0) << r.output;
  const auto options = read_json(out / "run.json")["configuration"]["options"];
  EXPECT_FALSE(options.contains("target-energy"));
  EXPECT_FALSE(options.contains("seed"));
  EXPECT_EQ(options["forcing-energy"]["value"].get<double>(), 0.2);
  EXPECT_EQ(options["forcing-energy"]["source"], "given");
  EXPECT_EQ(options["particle-seed"]["value"].get<unsigned long long>(), 7u);
  EXPECT_EQ(options["flow-seed"]["source"], "default");
  // The particles were seeded with 7: the record's seed is the particle seed.
  EXPECT_EQ(read_json(out / "run.json")["seed"].get<unsigned long long>(), 7u);
  std::filesystem::remove_all(dir);
}

TEST(SharedOptionNames, AConfigurationStoredUnderEarlierNamesIsCheckedUnderTheCurrentOnes) {
  namespace tl = agglo::tools;
  const auto& table = agglo::dem::DnsDemConfig::options();
  tl::po::options_description options;
  for (const auto& group : tl::table_groups(table)) tl::add_table_options(options, table, group);
  const auto renamed = tl::table_renames(table);
  // As an earlier agglo recorded a run's options.
  const nlohmann::json stored{{"forcing-band", {{"value", 2.5}, {"source", "default"}}},
                              {"target-energy", {{"value", 0.2}, {"source", "given"}}},
                              {"seed", {{"value", 12345}, {"source", "given"}}}};
  const auto current = tl::current_option_names(stored, renamed);
  EXPECT_TRUE(current.contains("forcing-wavenumber"));
  EXPECT_TRUE(current.contains("forcing-energy"));
  EXPECT_TRUE(current.contains("particle-seed"));
  EXPECT_FALSE(current.contains("seed"));
  auto parse = [&](const std::vector<std::string>& args) {
    return *tl::parse_command_line("dnsdem", "", args, options, nullptr, renamed);
  };
  // Restating the stored values (under either spelling) is no change; another value is refused.
  EXPECT_NO_THROW(tl::check_restart_options(parse({"--forcing-energy", "0.2", "--seed", "12345"}), current, {}));
  try {
    tl::check_restart_options(parse({"--target-energy", "0.3"}), current, {});
    ADD_FAILURE() << "a changed --forcing-energy was accepted on a restart";
  } catch (const tl::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--forcing-energy = 0.3 cannot change on a restart"), std::string::npos)
        << e.what();
  }
}
