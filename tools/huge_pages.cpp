#include "tools/huge_pages.hpp"

#include <sys/auxv.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <cstring>
#include <string>

namespace agglo::tools {

namespace {
constexpr const char* kTunable = "glibc.malloc.hugetlb=1";
constexpr const char* kMarker = "AGGLO_HUGE_PAGES_RESTARTED";
}  // namespace

void restart_with_huge_pages(char** argv) {
  // Once only: the marker, not GLIBC_TUNABLES, says that this image is the restarted one (the
  // loader removes GLIBC_TUNABLES from the environment of a setuid or file-capability program).
  if (std::getenv(kMarker) != nullptr) return;
  const char* wanted = std::getenv("AGGLO_HUGE_PAGES");
  if (wanted != nullptr && std::strcmp(wanted, "0") == 0) return;
  if (getauxval(AT_SECURE) != 0) return;
  // Started through an explicit loader (ld-linux.so ./agglo ...), /proc/self/exe is the loader,
  // which would take argv[0] for the program: run as we are.
  char exe[PATH_MAX];
  const ssize_t length = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (length <= 0) return;
  exe[length] = '\0';
  const char* base = std::strrchr(exe, '/');
  base = base != nullptr ? base + 1 : exe;
  if (std::strncmp(base, "ld-", 3) == 0 || std::strncmp(base, "ld.so", 5) == 0) return;
  const char* existing = std::getenv("GLIBC_TUNABLES");
  if (existing != nullptr && std::strstr(existing, "glibc.malloc.hugetlb") != nullptr) return;  // the user's choice
  const std::string tunables = existing != nullptr && *existing != '\0' ? std::string(existing) + ":" + kTunable
                                                                       : std::string(kTunable);
  const std::string previous = existing != nullptr ? existing : "";
  if (setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0 || setenv(kMarker, "1", 1) != 0) return;
  execv(exe, argv);
  // Only reached if execv failed: go on as we are, with the environment as it was.
  if (existing != nullptr) {
    setenv("GLIBC_TUNABLES", previous.c_str(), 1);
  } else {
    unsetenv("GLIBC_TUNABLES");
  }
  unsetenv(kMarker);
}

}  // namespace agglo::tools
