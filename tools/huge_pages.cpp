#include "tools/huge_pages.hpp"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace agglo::tools {

void restart_with_huge_pages(char** argv) {
  if (std::getenv("GLIBC_TUNABLES") != nullptr) return;
  const char* wanted = std::getenv("AGGLO_HUGE_PAGES");
  if (wanted != nullptr && std::strcmp(wanted, "0") == 0) return;
  if (setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1) != 0) return;
  execv("/proc/self/exe", argv);
  // Only reached if execv failed: go on as we are, and do not pass the setting to child processes.
  unsetenv("GLIBC_TUNABLES");
}

}  // namespace agglo::tools
