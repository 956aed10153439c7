#pragma once
// Transparent huge pages for the heap of the long runs.
//
// The DEM step reads and writes a few dozen per-particle arrays at the scattered indices of the
// agglomerates' members, and the flow solver streams 16 MB fields: with 4 kB pages nearly every
// such access misses the TLB. glibc (>= 2.35) asks the kernel for transparent huge pages on its
// heap and large allocations when the tunable glibc.malloc.hugetlb=1 is set, which it reads only
// at start-up, so the program restarts itself once with it (measured at the t = 39 state of the
// paper's 40 000-particle run: 5-10 % less wall time; README "dnsdem", speed).
//
// Nothing happens when GLIBC_TUNABLES is already set (the user's choice wins), when
// AGGLO_HUGE_PAGES=0, or when the re-execution fails (the run continues with normal pages).
namespace agglo::tools {

// Call first in main(), before any thread or file is opened. Returns only if it did not re-execute.
void restart_with_huge_pages(char** argv);

}  // namespace agglo::tools
