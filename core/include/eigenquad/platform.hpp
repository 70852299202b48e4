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
