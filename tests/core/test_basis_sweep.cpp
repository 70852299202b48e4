// detail::SweepKernels: the Lanczos basis passes give, in every compilation (baseline, AVX2),
// the bits of the order their header defines, written out here as plain loops, and agree
// with Eigen's products to rounding.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "../../core/src/detail/basis_sweep.hpp"

namespace {

using eigenquad::detail::kSweepRows;
using eigenquad::detail::SweepKernels;
using Index = std::ptrdiff_t;

// The header's order, one scalar at a time.
std::vector<double> referenceDots(const std::vector<double>& V, Index ld, Index n, Index cols, const double* y) {
  std::vector<double> out(static_cast<std::size_t>(cols), 0.0);
  for (Index j = 0; j < cols; ++j)
    for (Index r0 = 0; r0 < n; r0 += kSweepRows) {
      const Index len = std::min(kSweepRows, n - r0);
      double p[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      const Index full = len / 8 * 8;
      for (Index r = 0; r < full; ++r) p[r % 8] += V[static_cast<std::size_t>(j * ld + r0 + r)] * y[r0 + r];
      for (Index r = full; r < len; ++r) p[r - full] += V[static_cast<std::size_t>(j * ld + r0 + r)] * y[r0 + r];
      out[static_cast<std::size_t>(j)] += ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7]));
    }
  return out;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

struct Case {
  Index n, ld, cols;
};

std::vector<const SweepKernels*> compilations() {
  std::vector<const SweepKernels*> k{&eigenquad::detail::baselineSweepKernels()};
  if (const SweepKernels* avx2 = eigenquad::detail::avx2SweepKernels()) k.push_back(avx2);
  return k;
}

std::vector<double> randomVector(std::size_t size, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> v(size);
  for (double& x : v) x = u(rng);
  return v;
}

// Sizes with partial blocks, rows past a multiple of 8, column counts that are not multiples of
// 2 or 4, and a leading dimension above n.
const Case kCases[] = {{1, 1, 1}, {7, 9, 3}, {8, 8, 2}, {255, 255, 5}, {256, 300, 4}, {1037, 1040, 11}, {2 * 256 + 8, 2 * 256 + 8, 1}};

}  // namespace

TEST(BasisSweep, DotsAndCorrectionsGiveTheDefinedOrdersBits) {
  std::mt19937_64 rng(7);
  for (const Case& c : kCases) {
    const std::vector<double> V = randomVector(static_cast<std::size_t>(c.ld * c.cols), rng);
    const std::vector<double> y = randomVector(static_cast<std::size_t>(c.n), rng);
    const std::vector<double> h = randomVector(static_cast<std::size_t>(c.cols), rng);
    std::vector<double> m = randomVector(static_cast<std::size_t>(c.n), rng);
    for (double& x : m) x = 0.5 + std::abs(x);
    // The correction's reference: per row, f - V(r,0) h0 - V(r,1) h1 - ...; then V' (m f), f' (m f).
    std::vector<double> fRef = y;
    for (Index r = 0; r < c.n; ++r)
      for (Index j = 0; j < c.cols; ++j) fRef[r] = fRef[r] - V[static_cast<std::size_t>(j * c.ld + r)] * h[j];
    std::vector<double> mf(static_cast<std::size_t>(c.n));
    for (Index r = 0; r < c.n; ++r) mf[r] = m[r] * fRef[r];
    const std::vector<double> nextRef = referenceDots(V, c.ld, c.n, c.cols, mf.data());
    const double normRef = referenceDots(fRef, c.n, c.n, 1, mf.data())[0];
    const std::vector<double> dotsRef = referenceDots(V, c.ld, c.n, c.cols, y.data());
    // ... and Eigen's products agree to rounding.
    Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>> Vm(V.data(), c.n, c.cols, Eigen::OuterStride<>(c.ld));
    const Eigen::VectorXd dotsEigen = Vm.transpose() * Eigen::Map<const Eigen::VectorXd>(y.data(), c.n);
    for (Index j = 0; j < c.cols; ++j) EXPECT_NEAR(dotsRef[j], dotsEigen[j], 1e-12 * c.n);

    for (const SweepKernels* k : compilations()) {
      SCOPED_TRACE(std::string(k->name) + " n " + std::to_string(c.n) + " cols " + std::to_string(c.cols));
      std::vector<double> dots(static_cast<std::size_t>(c.cols), 42.0);
      k->dots(V.data(), c.ld, c.n, c.cols, y.data(), dots.data());
      EXPECT_TRUE(sameBits(dots, dotsRef));
      std::vector<double> f = y, next(static_cast<std::size_t>(c.cols), 42.0);
      const double norm = k->correct(V.data(), c.ld, c.n, c.cols, h.data(), m.data(), f.data(), next.data());
      EXPECT_TRUE(sameBits(f, fRef));
      EXPECT_TRUE(sameBits(next, nextRef));
      EXPECT_TRUE(sameBits({norm}, {normRef}));
    }
  }
}

TEST(BasisSweep, CombineIsTheBasisTimesQInPlace) {
  std::mt19937_64 rng(11);
  for (const Case& c : kCases) {
    if (c.cols < 2) continue;
    const Index m = c.cols, outCols = c.cols - 1;
    const std::vector<double> V0 = randomVector(static_cast<std::size_t>(c.ld * m), rng);
    const std::vector<double> Q = randomVector(static_cast<std::size_t>(m * m), rng);
    // Column i uses the first used[i] rows of Q (a Hessenberg-like band, the last column all).
    std::vector<Index> used(static_cast<std::size_t>(outCols));
    for (Index i = 0; i < outCols; ++i) used[i] = i + 1 == outCols ? m : std::min(m, i + 2);
    std::vector<double> ref = V0;
    for (Index i = 0; i < outCols; ++i)
      for (Index r = 0; r < c.n; ++r) {
        double s = 0;
        for (Index j = 0; j < used[i]; ++j) s = s + V0[static_cast<std::size_t>(j * c.ld + r)] * Q[static_cast<std::size_t>(i * m + j)];
        ref[static_cast<std::size_t>(i * c.ld + r)] = s;
      }
    for (const SweepKernels* k : compilations()) {
      SCOPED_TRACE(std::string(k->name) + " n " + std::to_string(c.n) + " cols " + std::to_string(m));
      std::vector<double> V = V0;
      k->combine(V.data(), c.ld, c.n, Q.data(), m, used.data(), outCols);
      EXPECT_TRUE(sameBits(V, ref));  // rows past n (ld > n) and the columns past outCols untouched too
      // Eigen's product of the truncated columns, to rounding.
      for (Index i = 0; i < outCols; ++i) {
        Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>> Vm(V0.data(), c.n, used[i], Eigen::OuterStride<>(c.ld));
        const Eigen::VectorXd col = Vm * Eigen::Map<const Eigen::VectorXd>(Q.data() + i * m, used[i]);
        for (Index r = 0; r < c.n; ++r) EXPECT_NEAR(V[static_cast<std::size_t>(i * c.ld + r)], col[r], 1e-12 * m);
      }
    }
  }
}

TEST(BasisSweep, TheCpusBestCompilationIsChosen) {
  const SweepKernels& best = eigenquad::detail::sweepKernels();
  if (eigenquad::detail::avx2SweepKernels()) EXPECT_STREQ(best.name, "avx2");
  else EXPECT_STREQ(best.name, "baseline");
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  EXPECT_EQ(eigenquad::detail::avx2SweepKernels() != nullptr, static_cast<bool>(__builtin_cpu_supports("avx2")));
#endif
}
