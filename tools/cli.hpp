#pragma once
// Shared command-line handling for every `agglo` command (DESIGN.md §5):
//  * options come from an INI file given with --config (Boost.Program_options format) and from the
//    command line, which wins;
//  * unknown options, in either place, are errors;
//  * --help prints the command's options with units and defaults;
//  * a bad value throws UsageError, which main() turns into exit status 2 with the message.
#include <boost/program_options.hpp>

#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace agglo::tools {

namespace po = boost::program_options;

// Bad input from the user: main() prints "agglo <command>: <message>" and exits with status 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CommandLine {
  po::variables_map values;
  std::vector<std::string> config_files;  // INI files that were read, in order
  std::vector<std::string> arguments;     // the raw arguments, for the run record
};

// Parses args against `options`. Adds --help and --config FILE itself. Returns std::nullopt after
// printing help (the caller returns 0). Positional arguments are allowed only when `positional`
// is given. Throws UsageError for unknown options, malformed values or a missing config file.
std::optional<CommandLine> parse_command_line(const std::string& command, const std::string& usage,
                                              const std::vector<std::string>& args,
                                              const po::options_description& options,
                                              const po::positional_options_description* positional = nullptr);

// "--name value is bad: <what is allowed>" in one consistent format.
template <class T>
[[noreturn]] void reject(const std::string& option, const T& value, const std::string& allowed) {
  std::ostringstream message;
  message << "--" << option << " = " << value << " is not allowed: " << allowed;
  throw UsageError(message.str());
}

template <class T>
T get(const CommandLine& cl, const std::string& option) {
  return cl.values[option].as<T>();
}

bool has(const CommandLine& cl, const std::string& option);  // given by the user or defaulted

// Value checks at the point of parsing; each names the option and its value in the error.
double require_positive(const CommandLine& cl, const std::string& option);
double require_non_negative(const CommandLine& cl, const std::string& option);
double require_in_range(const CommandLine& cl, const std::string& option, double lo, double hi);
std::string require_one_of(const CommandLine& cl, const std::string& option,
                           const std::vector<std::string>& allowed);

}  // namespace agglo::tools
