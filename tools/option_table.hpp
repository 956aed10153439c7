#pragma once
// The command line of an option table (flow/option_spec.hpp): Boost options made from the rows
// (type, default and help from the row and the struct's initialisers), the parsed values read back
// into the struct, and the deprecated spellings the rows accept.
#include <boost/program_options.hpp>

#include <algorithm>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "flow/option_spec.hpp"
#include "tools/cli.hpp"

namespace agglo::tools {

namespace option_table_detail {
template <class T>
po::typed_value<T>* boost_value(const flow::OptionValue& value, bool with_default) {
  auto* v = po::value<T>();
  if (with_default) v->default_value(std::get<T>(value));
  return v;
}
}  // namespace option_table_detail

// Adds the rows of `group` to `options`, in table order, with the defaults of `defaults`.
template <class Config>
void add_table_options(po::options_description& options, const flow::OptionTable<Config>& table,
                       const std::string& group, const Config& defaults = Config{}) {
  using namespace option_table_detail;
  for (const auto& row : table) {
    if (row.group != group) continue;
    const flow::OptionValue value = row.cli_default ? *row.cli_default : row.get(defaults);
    const bool d = row.has_default;
    po::value_semantic* semantic = std::visit(
        [&](const auto& x) -> po::value_semantic* { return boost_value<std::decay_t<decltype(x)>>(value, d); }, value);
    options.add_options()(row.name.c_str(), semantic, row.help.c_str());
  }
}

// The groups of the table in the order they first appear.
template <class Config>
std::vector<std::string> table_groups(const flow::OptionTable<Config>& table) {
  std::vector<std::string> groups;
  for (const auto& row : table)
    if (std::find(groups.begin(), groups.end(), row.group) == groups.end()) groups.push_back(row.group);
  return groups;
}

// Sets every member whose option has a value (given or defaulted) from the command line.
template <class Config>
void read_table_options(const flow::OptionTable<Config>& table, const CommandLine& cl, Config& config) {
  const Config defaults{};
  for (const auto& row : table) {
    if (!has(cl, row.name)) continue;
    flow::OptionValue value = row.get(defaults);  // its type is the option's type
    std::visit([&](auto& x) { x = get<std::decay_t<decltype(x)>>(cl, row.name); }, value);
    row.set(config, value);
  }
}

// The same for the rows a restart may change, for the options given now (not defaulted).
template <class Config>
void read_restart_changes(const flow::OptionTable<Config>& table, const CommandLine& cl, Config& config) {
  const Config defaults{};
  for (const auto& row : table) {
    if (!row.restart_may_change || !has(cl, row.name) || cl.values[row.name].defaulted()) continue;
    flow::OptionValue value = row.get(defaults);
    std::visit([&](auto& x) { x = get<std::decay_t<decltype(x)>>(cl, row.name); }, value);
    row.set(config, value);
  }
}

// The deprecated spellings of the table's options.
template <class Config>
std::vector<RenamedOption> table_renames(const flow::OptionTable<Config>& table) {
  std::vector<RenamedOption> renamed;
  for (const auto& row : table)
    for (const auto& old : row.old_names) renamed.push_back({old, row.name});
  return renamed;
}

}  // namespace agglo::tools
