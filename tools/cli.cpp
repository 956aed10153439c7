#include "tools/cli.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace agglo::tools {
namespace {

// Boost prints a default double with 17 digits ("(=9.9999999999999995e-07)") and opens every
// nested group with a blank line: rewrite each "(=number)" in its shortest round-trip form
// ("(=1e-06)", the description column kept) and keep at most one blank line in a row, none at
// the start or the end.
std::string tidy_help(const std::string& text) {
  std::string out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t open = text.find("(=", pos);
    const std::size_t close = open == std::string::npos ? std::string::npos : text.find(')', open);
    if (close == std::string::npos) {
      out += text.substr(pos);
      break;
    }
    out += text.substr(pos, open + 2 - pos);
    const std::string value = text.substr(open + 2, close - open - 2);
    char* end = nullptr;
    const double x = std::strtod(value.c_str(), &end);
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);
    const bool number = !value.empty() && end == value.c_str() + value.size() && result.ec == std::errc();
    const std::string shown = number ? std::string(buffer, result.ptr) : value;
    out += shown;
    pos = close;
    // Keep the description column: pad by what the shorter value saved, if spaces follow.
    if (close + 1 < text.size() && text[close + 1] == ' ' && shown.size() < value.size()) {
      out += ')' + std::string(value.size() - shown.size(), ' ');
      pos = close + 1;
    }
  }
  std::string lines;
  std::size_t blank = 0;
  for (std::size_t start = 0; start < out.size();) {
    const std::size_t eol = std::min(out.find('\n', start), out.size());
    const std::string line = out.substr(start, eol - start);
    start = eol + 1;
    if (line.find_first_not_of(' ') == std::string::npos) {
      if (!lines.empty() && ++blank == 1) lines += '\n';
      continue;
    }
    blank = 0;
    lines += line + '\n';
  }
  while (lines.size() >= 2 && lines.ends_with("\n\n")) lines.pop_back();
  return lines;
}

}  // namespace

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
      std::ostringstream help;
      help << "Usage: agglo " << command << " " << usage << "\n\n" << all;
      std::cout << tidy_help(help.str());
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
