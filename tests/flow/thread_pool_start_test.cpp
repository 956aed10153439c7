// A ThreadPool that cannot start all its threads (flow/thread_pool.hpp) joins those it started
// and says why, instead of hanging in the destruction of its condition variables; and a spectral
// grid whose FFT threads cannot start says so when it is made, instead of hanging in its first
// transform (FFTW's own threads wait forever for one the system refused).
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include "flow/spectral_grid.hpp"
#include "flow/thread_pool.hpp"

namespace {

// The process's current address-space size in bytes (/proc/self/statm, first field in pages).
long long address_space_now() {
  std::ifstream in("/proc/self/statm");
  long long pages = 0;
  in >> pages;
  return pages * ::sysconf(_SC_PAGESIZE);
}

// Runs `make` in a child process under an address-space limit that leaves room for a few thread
// stacks only; `make` must throw std::runtime_error naming "threads = <threads>" and --threads.
void expect_refused_in_child(int threads, const std::function<void()>& make) {
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer's shadow memory and an address-space limit do not mix (ASan documents
  // RLIMIT_AS as unsupported); the uninstrumented pass of the suite runs this test.
  GTEST_SKIP() << "address-space limits are not supported under AddressSanitizer";
#endif
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::alarm(30);  // a hang ends the child with SIGALRM, which the parent reports
    rlimit limit{};
    limit.rlim_cur = limit.rlim_max = static_cast<rlim_t>(address_space_now() + (256ll << 20));
    if (::setrlimit(RLIMIT_AS, &limit) != 0) std::_Exit(3);
    try {
      make();
      std::_Exit(4);  // every thread started: the limit did not bite
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      const std::string count = "threads = " + std::to_string(threads);
      std::_Exit(m.find(count) != std::string::npos && m.find("--threads") != std::string::npos ? 0 : 5);
    } catch (...) {
      std::_Exit(6);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child ended with signal " << WTERMSIG(status) << " (14: it hung)";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "3: setrlimit failed, 4: no thread failed to start, 5: the message does "
                                       "not name the threads, 6: another exception";
}

TEST(ThreadPool, SpectralGridWhoseFftThreadsCannotStartIsRefusedBeforeAnyTransform) {
  expect_refused_in_child(200, [] {
    agglo::flow::GridOptions options;
    options.n = 16;
    options.threads = 200;
    const agglo::flow::SpectralGrid grid(options);
    auto real = grid.make_real();
    auto spectral = grid.make_spectral();
    grid.forward(real, spectral);  // FFTW's own threads would hang here
  });
}

TEST(ThreadPool, ThreadsThatCannotStartAreReportedAndTheStartedOnesJoined) {
  expect_refused_in_child(400, [] { agglo::flow::ThreadPool pool(400); });
  // And a pool that can start its threads still works after such a failure in another process.
  agglo::flow::ThreadPool pool(3);
  std::vector<int> hits(1000, 0);
  pool.parallel_for(hits.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) hits[i] += 1;
  }, 1);
  for (int h : hits) EXPECT_EQ(h, 1);
}

}  // namespace
