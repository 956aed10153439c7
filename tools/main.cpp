// agglo: growth and breakage of adhesive agglomerates in turbulence.
// Dispatches `agglo <command> [options]` to the commands registered in command_registry.hpp.
#include <exception>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "agglo_version.hpp"
#include "flow/mpi_runtime.hpp"
#include "flow/slab_decomposition.hpp"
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
// The commands that run on several MPI ranks (docs/mpi.md); every other one is refused there.
bool runs_on_ranks(const std::string& name) { return name == "flow" || name == "dnsdem"; }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  // The two commands that run for hours; the others start faster without the second exec.
  if (name == "dnsdem" || name == "flow") agglo::tools::restart_with_huge_pages(argv);
  agglo::flow::mpi::Session mpi(argc, argv);  // MPI_Init only under an MPI launcher
  const bool root = agglo::flow::mpi::is_root();
  const int ranks = agglo::flow::mpi::world_size();
  if (ranks > 1 && !runs_on_ranks(name)) {
    if (root)
      std::cerr << "agglo " << name << ": " << name << " on more than one rank is not supported yet (" << ranks
                << " MPI ranks): run it as one process; agglo flow and agglo dnsdem run on several ranks\n";
    return 2;
  }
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
    if (root) std::cerr << "agglo " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const agglo::flow::RootFailed& e) {
    // The root reported it; this rank ends with the same status.
    if (e.usage()) agglo::tools::discard_rejected_output();
    return e.usage() ? 2 : 1;
  } catch (const agglo::tools::InterruptedBeforeOutput& e) {
    agglo::tools::discard_rejected_output();  // nothing to continue from
    if (root) std::cerr << "agglo " << name << ": " << e.what() << "\n";
    return 130;
  } catch (const std::invalid_argument& e) {
    // Parameter checks inside the libraries throw invalid_argument naming the parameter.
    agglo::tools::discard_rejected_output();
    if (root) std::cerr << "agglo " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "agglo " << name << ": error: " << e.what();
    if (ranks > 1) std::cerr << " (MPI rank " << agglo::flow::mpi::world_rank() << ")";
    std::cerr << "\n";
    // Seen by this rank alone, perhaps: the others would wait for it forever.
    agglo::flow::mpi::abort_job(1);
    return 1;
  }
}
