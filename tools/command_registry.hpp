#pragma once
// The table of `agglo` sub-commands. A command registers itself from its own cmd_*.cpp:
//   AGGLO_COMMAND(predict, "population-balance prediction of n(A,t)", run_predict);
// where run_predict has the signature int(const std::vector<std::string>& args) and receives
// the arguments after the command name.
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace agglo::tools {

using CommandFunction = std::function<int(const std::vector<std::string>& args)>;

struct Command {
  std::string name;
  std::string summary;
  CommandFunction run;
};

const std::map<std::string, Command>& command_table();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string summary, CommandFunction run);
};

}  // namespace agglo::tools

#define AGGLO_COMMAND(name, summary, function) \
  static const ::agglo::tools::CommandRegistrar agglo_command_registrar_##name{#name, summary, function}
