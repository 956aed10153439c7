// libFuzzer target: the INI reader of `--config FILE` (tools/cli.hpp read_ini and store_ini) on
// arbitrary bytes, against options of every value type the commands declare. Bad input must end in
// UsageError naming the file and line; any other exception, a crash or undefined behaviour is a finding.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "tools/cli.hpp"

namespace {
namespace po = agglo::tools::po;

// The keys of validation/cases/*.ini (the seed corpus) with the types their commands give them.
const po::options_description& options() {
  static const po::options_description d = [] {
    po::options_description o("fuzz");
    for (const char* name : {"viscosity", "t-end", "spin-up", "radius", "stokes", "adhesion", "young", "dt", "dt-fluid",
                             "dt-particle", "dt-collision", "tau-c", "max-impact-speed", "output-interval",
                             "checkpoint-interval", "target-energy", "stats-interval", "initial-energy", "tg-velocity"})
      o.add_options()(name, po::value<double>(), "");
    for (const char* name : {"grid", "threads", "pdf-bins", "keep-checkpoints"}) o.add_options()(name, po::value<int>(), "");
    for (const char* name : {"forcing", "pdf-window", "size-window", "initial", "dealias", "out", "section.key"})
      o.add_options()(name, po::value<std::string>(), "");
    o.add_options()("particles", po::value<unsigned long long>(), "")("seed", po::value<unsigned long long>(), "")(
        "flow-seed", po::value<long long>(), "")("max-size", po::value<long>()->default_value(1024), "")(
        "quiet", po::bool_switch(), "")("runs", po::value<std::vector<std::string>>()->composing(), "");
    return o;
  }();
  return d;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    po::variables_map values;
    agglo::tools::store_ini(agglo::tools::read_ini(in, "fuzz.ini"), "fuzz.ini", options(), values);
    po::notify(values);
  } catch (const agglo::tools::UsageError&) {
  }
  return 0;
}
