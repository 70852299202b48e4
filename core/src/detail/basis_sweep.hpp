// The Lanczos iteration's passes over its Krylov basis (the re-orthogonalization and the
// restart's change of basis; see the Lanczos specialization in eigenbasis.cpp): products of a
// tall column-major basis V (n rows, leading dimension ld) with small vectors and matrices, in
// one fixed order of operations. Every sum's order is defined below (not left to a BLAS
// kernel's blocking), so the result is the same bits whatever SIMD width runs it: on x86-64
// there is a baseline (SSE2) and an AVX2 compilation of the same code, the CPU's best chosen
// at first use; a WebAssembly build runs the baseline with its 128-bit SIMD. Rows are swept in
// blocks, so each block of V is read from memory once per pass and reused from cache.
//
// The order. Rows go in blocks of kSweepRows, ascending. A product V' y sums, per column and
// per block, rows r into eight partial sums by r mod 8 (ascending r within each), added as
// ((p0 + p1) + (p2 + p3)) + ((p4 + p5) + (p6 + p7)); the blocks' sums are added to the
// column's total in block order. A product V h (or f - V h) adds (subtracts), per row,
// V(r, 0) h0, V(r, 1) h1, ... one after another in column order.
#pragma once

#include <cstddef>

namespace eigenquad::detail {

constexpr std::ptrdiff_t kSweepRows = 256;  // a block of an 80-column basis is 160 KB: in L2

struct SweepKernels {
  const char* name;  // "baseline" or "avx2"
  // out[j] = sum_r V(r, j) y[r], j < cols.
  void (*dots)(const double* V, std::ptrdiff_t ld, std::ptrdiff_t n, std::ptrdiff_t cols, const double* y, double* out);
  // One pass: f -= V h, then next[j] = sum_r V(r, j) (m[r] f[r]) for the new f (V' M f with
  // M = diag(m)); returns sum_r f[r] (m[r] f[r]) = f' M f. `next` must not alias h.
  double (*correct)(const double* V, std::ptrdiff_t ld, std::ptrdiff_t n, std::ptrdiff_t cols, const double* h, const double* m,
                    double* f, double* next);
  // In place, V(:, i) = sum_{j < used[i]} V(:, j) Q(j, i) for i < outCols (Q column-major,
  // leading dimension ldq; used[i] <= the columns of V that hold the input). Every output
  // column reads the old V (a block of rows is combined in a buffer, then written back).
  void (*combine)(double* V, std::ptrdiff_t ld, std::ptrdiff_t n, const double* Q, std::ptrdiff_t ldq, const std::ptrdiff_t* used,
                  std::ptrdiff_t outCols);
};

// The kernels for this CPU (AVX2 where built and supported, else the baseline).
const SweepKernels& sweepKernels();
// The baseline, and the AVX2 compilation or null (not x86-64, or the CPU lacks AVX2): for tests.
const SweepKernels& baselineSweepKernels();
const SweepKernels* avx2SweepKernels();

}  // namespace eigenquad::detail
