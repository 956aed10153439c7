#pragma once
// Options as data (docs/architecture-tools.md): a command family's options are one table of
// OptionSpec rows, each naming the option, its --help group and text (with the unit), the member of
// the configuration struct it sets, its check and whether a restart may change it. From the table:
//  * tools/option_table.hpp makes the Boost options (defaults from the struct's own initialisers)
//    and reads the command line and INI files into the struct; deprecated spellings (`formerly`)
//    are accepted with a message on stderr;
//  * stored_json / from_stored_json keep the configuration in checkpoints and fingerprints, each
//    value under its row's stored key;
//  * check_options validates it, in table order ("--name = value is not allowed: ...");
//  * restart_options lists what a restart may change.
// It lives in flow/, the lowest layer that dem/ and tools/ share, and needs nothing but the
// standard library and nlohmann-json. A table is built once (a function-local static).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "flow/reject.hpp"

namespace agglo::flow {

// A value as the command line carries it: the Boost type of the option, and what run.json records.
using OptionValue = std::variant<double, int, unsigned long long, long long, std::string>;

// A check of one value: empty if allowed, else what is allowed ("must be a finite number > 0").
template <class T>
using ValueCheck = std::function<std::optional<std::string>(const T&)>;

inline ValueCheck<double> positive() {
  return [](const double& v) -> std::optional<std::string> {
    if (!(v > 0.0) || !std::isfinite(v)) return "must be a finite number > 0";
    return std::nullopt;
  };
}
inline ValueCheck<double> non_negative() {
  return [](const double& v) -> std::optional<std::string> {
    if (!(v >= 0.0) || !std::isfinite(v)) return "must be a finite number >= 0";
    return std::nullopt;
  };
}
// Any other rule: `ok` and the text of what is allowed.
template <class T>
ValueCheck<T> allowed_if(std::function<bool(const T&)> ok, std::string allowed) {
  return [ok = std::move(ok), allowed = std::move(allowed)](const T& v) -> std::optional<std::string> {
    if (ok(v)) return std::nullopt;
    return allowed;
  };
}
template <class T>
ValueCheck<T> at_least(T lowest) {
  return allowed_if<T>([lowest](const T& v) { return v >= lowest; }, "must be >= " + std::to_string(lowest));
}

template <class Config>
struct OptionSpec {
  std::string name;        // command-line and INI name
  std::string group;       // --help section
  std::string help;        // what it is, with its unit
  std::string stored_key;  // key of the stored configuration (default: name with '_' for '-')
  std::vector<std::string> old_names;      // deprecated spellings, accepted for one release
  bool restart_may_change = false;
  bool has_default = true;                 // false: absent unless given (no Boost default)
  std::optional<OptionValue> cli_default;  // the command line's default, where it differs from the struct's
  std::optional<nlohmann::json> stored_default;  // the stored value of a configuration written before the option
  std::function<OptionValue(const Config&)> get;
  std::function<void(Config&, const OptionValue&)> set;  // throws std::invalid_argument for malformed text
  std::function<nlohmann::json(const Config&)> to_json;
  std::function<void(Config&, const nlohmann::json&)> from_json;
  std::function<void(const Config&)> check;  // throws std::invalid_argument naming --name

  OptionSpec& may_change_on_restart() {
    restart_may_change = true;
    return *this;
  }
  OptionSpec& stored_as(std::string key) {
    stored_key = std::move(key);
    return *this;
  }
  OptionSpec& formerly(std::vector<std::string> names) {
    old_names = std::move(names);
    return *this;
  }
  OptionSpec& stored_before_it_existed(nlohmann::json value) {
    stored_default = std::move(value);
    return *this;
  }
  OptionSpec& command_line_default(OptionValue value) {
    cli_default = std::move(value);
    return *this;
  }
};

template <class Config>
using OptionTable = std::vector<OptionSpec<Config>>;

// ---- rows: one maker per kind of member ----------------------------------------------------

namespace option_detail {
inline std::string stored_name(std::string name) {
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}
template <class Config, class T, class Cli>
OptionSpec<Config> basic(std::string name, std::string group, std::string help, T Config::*member, ValueCheck<T> check) {
  OptionSpec<Config> s;
  s.stored_key = stored_name(name);
  s.name = std::move(name);
  s.group = std::move(group);
  s.help = std::move(help);
  s.get = [member](const Config& c) { return OptionValue(static_cast<Cli>(c.*member)); };
  s.set = [member](Config& c, const OptionValue& v) { c.*member = static_cast<T>(std::get<Cli>(v)); };
  s.to_json = [member](const Config& c) { return nlohmann::json(c.*member); };
  s.from_json = [member](Config& c, const nlohmann::json& j) { c.*member = j.get<T>(); };
  if (check)
    s.check = [member, check, option = "--" + s.name](const Config& c) {
      if (auto allowed = check(c.*member)) reject_value(option, c.*member, *allowed);
    };
  return s;
}
}  // namespace option_detail

template <class Config>
OptionSpec<Config> real_option(std::string name, std::string group, std::string help, double Config::*member,
                               ValueCheck<double> check = {}) {
  return option_detail::basic<Config, double, double>(std::move(name), std::move(group), std::move(help), member,
                                                      std::move(check));
}
template <class Config>
OptionSpec<Config> int_option(std::string name, std::string group, std::string help, int Config::*member,
                              ValueCheck<int> check = {}) {
  return option_detail::basic<Config, int, int>(std::move(name), std::move(group), std::move(help), member,
                                                std::move(check));
}
template <class Config>
OptionSpec<Config> int64_option(std::string name, std::string group, std::string help, long long Config::*member,
                                ValueCheck<long long> check = {}) {
  return option_detail::basic<Config, long long, long long>(std::move(name), std::move(group), std::move(help), member,
                                                            std::move(check));
}
template <class Config>
OptionSpec<Config> count_option(std::string name, std::string group, std::string help, std::uint64_t Config::*member,
                                ValueCheck<std::uint64_t> check = {}) {
  return option_detail::basic<Config, std::uint64_t, unsigned long long>(std::move(name), std::move(group),
                                                                         std::move(help), member, std::move(check));
}
template <class Config>
OptionSpec<Config> text_option(std::string name, std::string group, std::string help, std::string Config::*member,
                               ValueCheck<std::string> check = {}) {
  return option_detail::basic<Config, std::string, std::string>(std::move(name), std::move(group), std::move(help),
                                                                member, std::move(check));
}
// One of `choices` ("must be a|b").
template <class Config>
OptionSpec<Config> choice_option(std::string name, std::string group, std::string help, std::string Config::*member,
                                 std::vector<std::string> choices) {
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : "|") + c;
  return text_option<Config>(std::move(name), std::move(group), std::move(help), member,
                             allowed_if<std::string>(
                                 [choices](const std::string& v) {
                                   return std::find(choices.begin(), choices.end(), v) != choices.end();
                                 },
                                 "must be " + list));
}
// A real number that is not given unless the user gives it (NaN in the struct, null when stored).
template <class Config>
OptionSpec<Config> optional_real_option(std::string name, std::string group, std::string help, double Config::*member,
                                        ValueCheck<double> check = {}) {
  auto s = real_option<Config>(std::move(name), std::move(group), std::move(help), member);
  s.has_default = false;
  s.to_json = [member](const Config& c) {
    return std::isnan(c.*member) ? nlohmann::json(nullptr) : nlohmann::json(c.*member);
  };
  s.from_json = [member](Config& c, const nlohmann::json& j) {
    c.*member = j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
  };
  if (check)
    s.check = [member, check, option = "--" + s.name](const Config& c) {
      if (std::isnan(c.*member)) return;
      if (auto allowed = check(c.*member)) reject_value(option, c.*member, *allowed);
    };
  return s;
}
// on|off on the command line, a bool in the struct and when stored.
template <class Config>
OptionSpec<Config> on_off_option(std::string name, std::string group, std::string help, bool Config::*member) {
  OptionSpec<Config> s;
  s.stored_key = option_detail::stored_name(name);
  s.name = std::move(name);
  s.group = std::move(group);
  s.help = std::move(help);
  s.get = [member](const Config& c) { return OptionValue(std::string(c.*member ? "on" : "off")); };
  s.set = [member, option = "--" + s.name](Config& c, const OptionValue& v) {
    const auto& text = std::get<std::string>(v);
    if (text != "on" && text != "off") reject_value(option, text, "must be one of on|off");
    c.*member = text == "on";
  };
  s.to_json = [member](const Config& c) { return nlohmann::json(c.*member); };
  s.from_json = [member](Config& c, const nlohmann::json& j) { c.*member = j.get<bool>(); };
  return s;
}
// A comma list on the command line ("a,b"), a list of names in the struct and when stored.
template <class Config>
OptionSpec<Config> list_option(std::string name, std::string group, std::string help,
                               std::vector<std::string> Config::*member) {
  OptionSpec<Config> s;
  s.stored_key = option_detail::stored_name(name);
  s.name = std::move(name);
  s.group = std::move(group);
  s.help = std::move(help);
  s.get = [member](const Config& c) {
    std::string text;
    for (const auto& x : c.*member) text += (text.empty() ? "" : ",") + x;
    return OptionValue(text);
  };
  s.set = [member](Config& c, const OptionValue& v) {
    std::vector<std::string> out;
    std::stringstream items(std::get<std::string>(v));
    std::string item;
    while (std::getline(items, item, ',')) {
      const auto b = item.find_first_not_of(" \t");
      const auto e = item.find_last_not_of(" \t");
      if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
    }
    c.*member = out;
  };
  s.to_json = [member](const Config& c) { return nlohmann::json(c.*member); };
  s.from_json = [member](Config& c, const nlohmann::json& j) { c.*member = j.get<std::vector<std::string>>(); };
  return s;
}

// ---- what the table gives ------------------------------------------------------------------

// The configuration as stored (checkpoints, fingerprints): every row under its stored key.
template <class Config>
nlohmann::json stored_json(const OptionTable<Config>& table, const Config& c) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& row : table) j[row.stored_key] = row.to_json(c);
  return j;
}

// Reads a stored configuration; a key written before its option existed takes the row's
// stored_before_it_existed value, any other missing key throws (nlohmann::json::out_of_range).
template <class Config>
Config from_stored_json(const OptionTable<Config>& table, const nlohmann::json& j) {
  Config c;
  for (const auto& row : table) {
    if (row.stored_default && !j.contains(row.stored_key))
      row.from_json(c, *row.stored_default);
    else
      row.from_json(c, j.at(row.stored_key));
  }
  return c;
}

// Every row's own check, in table order (the first refused value throws).
template <class Config>
void check_options(const OptionTable<Config>& table, const Config& c) {
  for (const auto& row : table)
    if (row.check) row.check(c);
}

// The command-line names a restart may change, in table order.
template <class Config>
std::vector<std::string> restart_options(const OptionTable<Config>& table) {
  std::vector<std::string> names;
  for (const auto& row : table)
    if (row.restart_may_change) names.push_back(row.name);
  return names;
}

// The stored keys of the rows a restart may change.
template <class Config>
std::vector<std::string> restart_stored_keys(const OptionTable<Config>& table) {
  std::vector<std::string> keys;
  for (const auto& row : table)
    if (row.restart_may_change) keys.push_back(row.stored_key);
  return keys;
}

}  // namespace agglo::flow
