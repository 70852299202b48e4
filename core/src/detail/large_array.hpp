// Sizing of large arrays that are about to be filled once (the Morse-Smale complex's
// subdivision, labels and temporaries; the hierarchy's labels).
//
// On Linux a range of 4 MiB or more is advised for transparent huge pages before its first
// touch: the first touch of a 4 KiB page costs a fraction of a microsecond on bare metal but
// 10-15 us on the development VM, where page faults were over half of the complex's time at
// 1M vertices (~600 MB touched, ~400 MB of it the complex itself). With THP in "madvise" or
// "always" mode the kernel then maps 2 MiB pages (about 300 MB in 60 ms instead of 1 s there);
// with "never" the advice is ignored. Elsewhere (WebAssembly, other systems) a plain resize.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__) && !defined(__EMSCRIPTEN__)
#include <sys/mman.h>
#endif

namespace eigenquad::detail {

// reserve(n), with the huge-page advice when the storage is new and large.
template <class T>
void reserveLarge(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  v.reserve(n);
#if defined(__linux__) && !defined(__EMSCRIPTEN__) && defined(MADV_HUGEPAGE)
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  if (n * sizeof(T) >= 2 * kHuge) {
    const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
    const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t last = (begin + n * sizeof(T)) & ~(kHuge - 1);
    if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  }
#endif
}

// assign(n, value) into storage advised as above.
template <class T>
void assignLarge(std::vector<T>& v, std::size_t n, const T& value = T()) {
  v.clear();
  reserveLarge(v, n);
  v.assign(n, value);
}

// A new vector of n copies of value, advised as above.
template <class T>
std::vector<T> largeVector(std::size_t n, const T& value = T()) {
  std::vector<T> v;
  assignLarge(v, n, value);
  return v;
}

}  // namespace eigenquad::detail
