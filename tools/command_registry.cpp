#include "tools/command_registry.hpp"

#include <stdexcept>

namespace agglo::tools {

namespace {
std::map<std::string, Command>& mutable_table() {
  static std::map<std::string, Command> table;  // function-local: safe during static initialisation
  return table;
}
}  // namespace

const std::map<std::string, Command>& command_table() { return mutable_table(); }

CommandRegistrar::CommandRegistrar(std::string name, std::string summary, CommandFunction run) {
  auto& table = mutable_table();
  if (table.count(name) != 0) throw std::logic_error("agglo command registered twice: " + name);
  table.emplace(name, Command{name, std::move(summary), std::move(run)});
}

}  // namespace agglo::tools
