#include "eigenquad/platform.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace eigenquad {

void configureAllocator() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);  // glibc's maximum on 64-bit
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  mallopt(M_TOP_PAD, 64 * 1024 * 1024);
#endif
}

}  // namespace eigenquad
