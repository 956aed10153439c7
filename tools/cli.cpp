#include "tools/cli.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace agglo::tools {

std::optional<CommandLine> parse_command_line(const std::string& command, const std::string& usage,
                                              const std::vector<std::string>& args,
                                              const po::options_description& options,
                                              const po::positional_options_description* positional) {
  po::options_description generic("General options");
  generic.add_options()("help,h", "print this help and exit")(
      "config", po::value<std::vector<std::string>>()->composing(),
      "INI file of options (key = value, [section] names prefix keys with 'section.'); "
      "the command line wins over the file");
  po::options_description all;
  all.add(options).add(generic);

  CommandLine cl;
  cl.arguments = args;
  try {
    auto parser = po::command_line_parser(args).options(all);
    if (positional != nullptr) parser.positional(*positional);
    po::store(parser.run(), cl.values);

    if (cl.values.count("help")) {
      std::cout << "Usage: agglo " << command << " " << usage << "\n\n" << all << "\n";
      return std::nullopt;
    }
    if (cl.values.count("config")) {
      for (const auto& file : cl.values["config"].as<std::vector<std::string>>()) {
        if (!std::filesystem::is_regular_file(file))
          throw UsageError("--config = " + file + ": no such file");
        std::ifstream in(file);
        if (!in) throw UsageError("--config = " + file + ": cannot be read");
        // Values already stored from the command line are kept: po::store never overwrites.
        po::store(po::parse_config_file(in, options, /*allow_unregistered=*/false), cl.values);
        cl.config_files.push_back(file);
      }
    }
    po::notify(cl.values);
  } catch (const po::unknown_option& e) {
    throw UsageError("unknown option '" + e.get_option_name() + "' (see agglo " + command + " --help)");
  } catch (const po::invalid_option_value& e) {
    throw UsageError(std::string(e.what()) + " (see agglo " + command + " --help)");
  } catch (const po::error& e) {
    throw UsageError(std::string(e.what()) + " (see agglo " + command + " --help)");
  }
  return cl;
}

bool has(const CommandLine& cl, const std::string& option) { return cl.values.count(option) > 0; }

namespace {
double as_number(const CommandLine& cl, const std::string& option) {
  const auto& v = cl.values[option];
  if (v.empty()) throw UsageError("--" + option + " is required");
  try {
    return v.as<double>();
  } catch (const boost::bad_any_cast&) {
  }
  try {
    return static_cast<double>(v.as<int>());
  } catch (const boost::bad_any_cast&) {
  }
  return static_cast<double>(v.as<long>());
}
}  // namespace

double require_positive(const CommandLine& cl, const std::string& option) {
  const double x = as_number(cl, option);
  if (!(x > 0.0) || !std::isfinite(x)) reject(option, x, "must be a finite number > 0");
  return x;
}

double require_non_negative(const CommandLine& cl, const std::string& option) {
  const double x = as_number(cl, option);
  if (!(x >= 0.0) || !std::isfinite(x)) reject(option, x, "must be a finite number >= 0");
  return x;
}

double require_in_range(const CommandLine& cl, const std::string& option, double lo, double hi) {
  const double x = as_number(cl, option);
  if (!(x >= lo && x <= hi)) {
    std::ostringstream allowed;
    allowed << "must lie in [" << lo << ", " << hi << "]";
    reject(option, x, allowed.str());
  }
  return x;
}

std::string require_one_of(const CommandLine& cl, const std::string& option,
                           const std::vector<std::string>& allowed) {
  const auto value = cl.values[option].as<std::string>();
  for (const auto& a : allowed)
    if (a == value) return value;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : "|") + a;
  reject(option, value, "must be one of " + list);
}

}  // namespace agglo::tools
