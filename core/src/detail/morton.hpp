// Points in the order of a Morton (Z-order) curve through their bounding box: points near each
// other on the curve are near each other in space, so arrays kept in this order are read with
// few cache misses by a walk over a surface. Used for the optimizer's work mesh (its faces'
// centres) and the pipeline's faces when they come scattered (pipeline.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace eigenquad::detail {

// x's low 21 bits spread to every third bit (bit i to bit 3i).
inline uint64_t spreadBits(uint64_t x) {
  x &= 0x1FFFFF;
  x = (x | x << 32) & 0x1F00000000FFFFull;
  x = (x | x << 16) & 0x1F0000FF0000FFull;
  x = (x | x << 8) & 0x100F00F00F00F00Full;
  x = (x | x << 4) & 0x10C30C30C30C30C3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

// The indices of `count` points (point(i) -> const double* to 3 coordinates) sorted by their
// key: 10 bits an axis of the point's place in the box [lo, hi] (clamped; 0 on an axis the box
// is flat in or beyond doubles), interleaved, ties by index. Fewer than 2^32 points.
template <class Point>
std::vector<uint32_t> mortonOrder(std::size_t count, const double lo[3], const double hi[3], Point&& point) {
  std::vector<uint64_t> keys(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double* p = point(i);
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double unit = hi[a] > lo[a] ? (p[a] - lo[a]) / (hi[a] - lo[a]) : 0.0;  // NaN for a box beyond doubles
      key |= spreadBits(std::isfinite(unit) ? static_cast<uint64_t>(std::clamp(unit, 0.0, 1.0) * 1023.0) : 0u) << a;
    }
    keys[i] = key << 32 | i;
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint32_t> order(count);
  for (std::size_t r = 0; r < count; ++r) order[r] = static_cast<uint32_t>(keys[r] & 0xFFFFFFFFu);
  return order;
}

}  // namespace eigenquad::detail
