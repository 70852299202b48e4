#include "detail/basis_sweep.hpp"

#include <algorithm>
#include <vector>

// The kernels are written once (the inline functions below) and compiled twice on x86-64: for
// the baseline and, with target("avx2"), for CPUs that have it. Every operation's order is fixed
// by the code (and this file is compiled without floating-point contraction, see
// core/CMakeLists.txt), so the two compilations give the same bits.
#if defined(__x86_64__) && !defined(__EMSCRIPTEN__) && (defined(__GNUC__) || defined(__clang__))
#define EQ_SWEEP_AVX2 1
#else
#define EQ_SWEEP_AVX2 0
#endif
#if defined(__GNUC__) || defined(__clang__)
#define EQ_INLINE inline __attribute__((always_inline))
#else
#define EQ_INLINE inline
#endif

// The helpers taking and returning V4 are always inlined, so the AVX-vs-SSE argument ABI GCC
// warns about never applies.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace eigenquad::detail {
namespace {

using Index = std::ptrdiff_t;

// Four doubles, element-wise arithmetic (GCC/Clang vector extension): one AVX register, two
// SSE2 or WebAssembly SIMD registers. Lane l of the pair (lo, hi) is the partial sum of rows
// r with r mod 8 = l (lo) or l + 4 (hi).
typedef double V4 __attribute__((vector_size(32)));

EQ_INLINE V4 load(const double* p) {
  V4 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

EQ_INLINE double addLanes(const V4& lo, const V4& hi) { return ((lo[0] + lo[1]) + (lo[2] + lo[3])) + ((hi[0] + hi[1]) + (hi[2] + hi[3])); }

// The rows past the last multiple of 8 go to lanes 0, 1, ... in order.
EQ_INLINE void tail(const double* a, const double* y, Index r, Index len, V4& lo, V4& hi) {
  for (int l = 0; r < len; ++r, ++l) {
    if (l < 4) lo[l] += a[r] * y[r];
    else hi[l - 4] += a[r] * y[r];
  }
}

// out[k] += sum_r col_k[r] y[r] over r < len for K columns (K <= 4).
template <int K>
EQ_INLINE void dots(const double* const* cols, const double* y, Index len, double* out) {
  V4 lo[K], hi[K];
  for (int k = 0; k < K; ++k) lo[k] = hi[k] = V4{0, 0, 0, 0};
  Index r = 0;
  for (; r + 8 <= len; r += 8) {
    const V4 y0 = load(y + r), y1 = load(y + r + 4);
    for (int k = 0; k < K; ++k) {
      lo[k] += load(cols[k] + r) * y0;
      hi[k] += load(cols[k] + r + 4) * y1;
    }
  }
  for (int k = 0; k < K; ++k) {
    tail(cols[k], y, r, len, lo[k], hi[k]);
    out[k] += addLanes(lo[k], hi[k]);
  }
}

// out[j] += V(rows of this block, j)' y for every column.
EQ_INLINE void blockDots(const double* V, Index ld, Index cols, const double* y, Index len, double* out) {
  Index j = 0;
  for (; j + 4 <= cols; j += 4) {
    const double* c[4] = {V + j * ld, V + (j + 1) * ld, V + (j + 2) * ld, V + (j + 3) * ld};
    dots<4>(c, y, len, out + j);
  }
  for (; j < cols; ++j) {
    const double* c[1] = {V + j * ld};
    dots<1>(c, y, len, out + j);
  }
}

// x[r] -= (Subtract) or += V(r, j) c[j] for j < cols, per row one column after another in
// column order, on one block of rows (V and x point at its first row).
template <bool Subtract, class T>
EQ_INLINE T step(const T& x, const T& v, double c) {
  return Subtract ? x - v * c : x + v * c;
}
template <bool Subtract>
EQ_INLINE void columnsInto(const double* V, Index ld, Index cols, const double* c, Index len, double* x) {
  Index j = 0;
  for (; j + 4 <= cols; j += 4) {
    const double* a = V + j * ld;
    const double* b = a + ld;
    const double* e = b + ld;
    const double* g = e + ld;
    const double c0 = c[j], c1 = c[j + 1], c2 = c[j + 2], c3 = c[j + 3];
    Index r = 0;
    for (; r + 4 <= len; r += 4) {
      V4 y = step<Subtract>(load(x + r), load(a + r), c0);
      y = step<Subtract>(step<Subtract>(step<Subtract>(y, load(b + r), c1), load(e + r), c2), load(g + r), c3);
      __builtin_memcpy(x + r, &y, sizeof y);
    }
    for (; r < len; ++r)
      x[r] = step<Subtract>(step<Subtract>(step<Subtract>(step<Subtract>(x[r], a[r], c0), b[r], c1), e[r], c2), g[r], c3);
  }
  for (; j < cols; ++j) {
    const double* a = V + j * ld;
    for (Index r = 0; r < len; ++r) x[r] = step<Subtract>(x[r], a[r], c[j]);
  }
}

// V(:, i) = sum_{j < used[i]} V(:, j) Q(j, i) on one block of rows, into out (len x outCols).
EQ_INLINE void blockCombine(const double* V, Index ld, const double* Q, Index ldq, const Index* used, Index outCols, Index len,
                            double* out) {
  for (Index i = 0; i < outCols; ++i) {
    double* o = out + i * len;
    std::fill(o, o + len, 0.0);
    columnsInto<false>(V, ld, used[i], Q + i * ldq, len, o);
  }
}

EQ_INLINE void dotsImpl(const double* V, Index ld, Index n, Index cols, const double* y, double* out) {
  std::fill(out, out + cols, 0.0);
  for (Index r0 = 0; r0 < n; r0 += kSweepRows) blockDots(V + r0, ld, cols, y + r0, std::min(kSweepRows, n - r0), out);
}

EQ_INLINE double correctImpl(const double* V, Index ld, Index n, Index cols, const double* h, const double* m, double* f, double* next) {
  std::fill(next, next + cols, 0.0);
  double norm2 = 0;
  double mf[kSweepRows];
  for (Index r0 = 0; r0 < n; r0 += kSweepRows) {
    const Index len = std::min(kSweepRows, n - r0);
    double* fb = f + r0;
    columnsInto<true>(V + r0, ld, cols, h, len, fb);  // f -= V h; the block of V stays in cache for the products below
    for (Index r = 0; r < len; ++r) mf[r] = m[r0 + r] * fb[r];
    blockDots(V + r0, ld, cols, mf, len, next);
    const double* fc[1] = {fb};
    dots<1>(fc, mf, len, &norm2);
  }
  return norm2;
}

// Blocks of half the sweep's rows: the block of V and its buffer of results both stay in L2.
constexpr Index kCombineRows = kSweepRows / 2;

EQ_INLINE void combineImpl(double* V, Index ld, Index n, const double* Q, Index ldq, const Index* used, Index outCols,
                           double* buffer) {
  for (Index r0 = 0; r0 < n; r0 += kCombineRows) {
    const Index len = std::min(kCombineRows, n - r0);
    blockCombine(V + r0, ld, Q, ldq, used, outCols, len, buffer);
    for (Index i = 0; i < outCols; ++i) std::copy(buffer + i * len, buffer + (i + 1) * len, V + r0 + i * ld);
  }
}

void dotsBaseline(const double* V, Index ld, Index n, Index cols, const double* y, double* out) { dotsImpl(V, ld, n, cols, y, out); }
double correctBaseline(const double* V, Index ld, Index n, Index cols, const double* h, const double* m, double* f, double* next) {
  return correctImpl(V, ld, n, cols, h, m, f, next);
}
void combineBaseline(double* V, Index ld, Index n, const double* Q, Index ldq, const Index* used, Index outCols) {
  std::vector<double> buffer(static_cast<std::size_t>(kCombineRows * outCols));
  combineImpl(V, ld, n, Q, ldq, used, outCols, buffer.data());
}

#if EQ_SWEEP_AVX2
__attribute__((target("avx2"))) void dotsAvx2(const double* V, Index ld, Index n, Index cols, const double* y, double* out) {
  dotsImpl(V, ld, n, cols, y, out);
}
__attribute__((target("avx2"))) double correctAvx2(const double* V, Index ld, Index n, Index cols, const double* h, const double* m,
                                                   double* f, double* next) {
  return correctImpl(V, ld, n, cols, h, m, f, next);
}
__attribute__((target("avx2"))) void combineAvx2Into(double* V, Index ld, Index n, const double* Q, Index ldq, const Index* used,
                                                     Index outCols, double* buffer) {
  combineImpl(V, ld, n, Q, ldq, used, outCols, buffer);
}
void combineAvx2(double* V, Index ld, Index n, const double* Q, Index ldq, const Index* used, Index outCols) {
  std::vector<double> buffer(static_cast<std::size_t>(kCombineRows * outCols));
  combineAvx2Into(V, ld, n, Q, ldq, used, outCols, buffer.data());
}
#endif

}  // namespace

const SweepKernels& baselineSweepKernels() {
  static const SweepKernels k{"baseline", dotsBaseline, correctBaseline, combineBaseline};
  return k;
}

const SweepKernels* avx2SweepKernels() {
#if EQ_SWEEP_AVX2
  static const SweepKernels k{"avx2", dotsAvx2, correctAvx2, combineAvx2};
  static const bool supported = __builtin_cpu_supports("avx2");
  return supported ? &k : nullptr;
#else
  return nullptr;
#endif
}

const SweepKernels& sweepKernels() {
  static const SweepKernels& best = avx2SweepKernels() ? *avx2SweepKernels() : baselineSweepKernels();
  return best;
}

}  // namespace eigenquad::detail
