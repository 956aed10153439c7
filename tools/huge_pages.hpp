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
// The tunable is appended to a GLIBC_TUNABLES of the user's. Nothing happens when that already
// sets glibc.malloc.hugetlb (the user's choice wins), when AGGLO_HUGE_PAGES=0, for a setuid program,
// when started through an explicit loader, or when the re-execution fails (the run continues with
// normal pages). The restarted image is marked by AGGLO_HUGE_PAGES_RESTARTED=1, which child
// processes inherit with the tunable.
namespace agglo::tools {

// Call first in main(), before any thread or file is opened. Returns only if it did not re-execute.
void restart_with_huge_pages(char** argv);

}  // namespace agglo::tools
