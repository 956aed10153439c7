// agglo: growth and breakage of adhesive agglomerates in turbulence.
// Dispatches `agglo <command> [options]` to the commands registered in command_registry.hpp.
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "agglo_version.hpp"
#include "tools/cli.hpp"
#include "tools/command_registry.hpp"
#include "tools/huge_pages.hpp"
#include "tools/output.hpp"

namespace {
void print_usage(std::ostream& out) {
  out << "agglo " << agglo::kVersion << " (" << agglo::kGitDescribe << ")\n"
      << "Usage: agglo <command> [--config FILE] [--option value ...]\n\nCommands:\n";
  for (const auto& [name, command] : agglo::tools::command_table())
    out << "  " << name << std::string(name.size() < 12 ? 12 - name.size() : 1, ' ') << command.summary << "\n";
  out << "\n`agglo <command> --help` lists a command's options with units and defaults.\n";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  // The two commands that run for hours; the others start faster without the second exec.
  if (name == "dnsdem" || name == "flow") agglo::tools::restart_with_huge_pages(argv);
  if (name == "--help" || name == "-h" || name == "help") {
    print_usage(std::cout);
    return 0;
  }
  if (name == "--version") {
    std::cout << "agglo " << agglo::kVersion << " (" << agglo::kGitDescribe << ")\n";
    return 0;
  }
  const auto& table = agglo::tools::command_table();
  const auto found = table.find(name);
  if (found == table.end()) {
    std::cerr << "agglo: unknown command '" << name << "'\n\n";
    print_usage(std::cerr);
    return 2;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  try {
    return found->second.run(args);
  } catch (const agglo::tools::UsageError& e) {
    agglo::tools::discard_rejected_output();  // a rejected run leaves nothing behind
    std::cerr << "agglo " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const agglo::tools::InterruptedBeforeOutput& e) {
    agglo::tools::discard_rejected_output();  // nothing to continue from
    std::cerr << "agglo " << name << ": " << e.what() << "\n";
    return 130;
  } catch (const std::invalid_argument& e) {
    // Parameter checks inside the libraries throw invalid_argument naming the parameter.
    agglo::tools::discard_rejected_output();
    std::cerr << "agglo " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agglo " << name << ": error: " << e.what() << "\n";
    return 1;
  }
}
