// eigenquad/platform.hpp: process-level settings for the native executables.
#pragma once

namespace eigenquad {

// The eigensolver allocates and frees Krylov bases of #V x ncv doubles (tens of MB) again
// and again; with glibc's defaults each one is a fresh mmap whose pages fault in on first
// touch (measured: 14 % of a k = 60 solve on 37k vertices). This keeps such blocks in the
// heap and stops trimming it. Call once at the start of main(); a no-op off glibc (and in
// WebAssembly, whose heap never shrinks).
void configureAllocator();

}  // namespace eigenquad
