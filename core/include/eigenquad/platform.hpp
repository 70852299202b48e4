// eigenquad/platform.hpp: process-level settings for the native executables.
#pragma once

#include <cstddef>

#include "eigenquad/result.hpp"

namespace eigenquad {

// The eigensolver allocates and frees Krylov bases of #V x ncv doubles (tens of MB) again
// and again; with glibc's defaults each one is a fresh mmap whose pages fault in on first
// touch (measured: 14 % of a k = 60 solve on 37k vertices). This keeps such blocks in the
// heap and stops trimming it. Call once at the start of main(); a no-op off glibc (and in
// WebAssembly, whose heap never shrinks).
void configureAllocator();

// The first touch of a 4 KiB page costs 8-15 us on a virtual machine like the development one
// (a 200 MB buffer: 0.44 s to fault in), and a fresh CLI process touches a few hundred MB
// (bunny00's remesh: 31 000 page faults, ~0.25 s of its 0.9 s). glibc's malloc asks for
// transparent huge pages (2 MiB) only when its tunable glibc.malloc.hugetlb=1 is set, which is
// read from the environment at program start. So on Linux with glibc, when the kernel's THP
// mode is "madvise" (under "always" large mappings get huge pages anyway, under "never"
// nothing would) and GLIBC_TUNABLES does not set that tunable, this runs the program again
// (execv of /proc/self/exe, the same arguments) with it added; the results are the same
// (bunny00: 705 page faults, 0.66 s). EIGENQUAD_HUGE_PAGES=0 in the environment turns it off.
// Returns when it does not run the program again (or cannot: it then carries on as it is).
// Call first in main(), before anything is read.
void preferHugePages(char** argv);

// Whether this process's malloc was asked for transparent huge pages (preferHugePages, or the
// caller's own GLIBC_TUNABLES), for the reports next to their timings.
bool hugePagesRequested();

// Caps the process's address space at `bytes` (the soft RLIMIT_AS; the hard limit is left
// alone), so that an allocation beyond it fails with std::bad_alloc instead of the machine
// swapping or the kernel's OOM killer ending the process. The address space counts
// everything mapped, the executable and its libraries included (about 20 MB for the CLI
// before it reads anything), so a cap is the whole process's budget, not the mesh's.
// RLIMIT_AS rather than RLIMIT_DATA: the latter leaves out file mappings and, before Linux
// 4.7, glibc's mmap'd blocks. Unsupported where there is no setrlimit; InvalidArgument when
// `bytes` is above the hard limit. Not usable under AddressSanitizer, whose shadow memory
// needs terabytes of address space.
Status limitAddressSpace(std::size_t bytes);

// Puts back the address-space limit the process had before limitAddressSpace (a no-op if it
// was not called): the CLI does this first when it catches std::bad_alloc, so that reporting
// the failure cannot fail for lack of memory too.
void restoreAddressSpace();

}  // namespace eigenquad
