// Operators and eigenbasis: analytic checks that can fail (paper Sec. 3.2, 4.1).
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <Eigen/SparseCholesky>

#include <cmath>
#include <cstring>
#include <random>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/operators.hpp"
#include "../../core/src/detail/compact_ldlt.hpp"

using namespace eigenquad;

namespace {

constexpr double kPi = 3.14159265358979323846;

Operators operatorsOf(const Mesh& m, LaplacianKind kind = LaplacianKind::Cotan) {
  auto op = buildOperators(m, kind);
  EXPECT_TRUE(op.ok()) << (op.ok() ? "" : op.error().message);
  return op.ok() ? std::move(op.value()) : Operators{};
}

Eigenbasis solve(const Operators& op, int k) {
  EigenOptions o;
  o.k = k;
  auto b = computeEigenbasis(op, o);
  EXPECT_TRUE(b.ok()) << (b.ok() ? "" : b.error().message);
  return b.ok() ? std::move(b.value()) : Eigenbasis{};
}

// Flat torus [0,1)^2 as an N x N periodic grid of right triangles, by edge lengths only.
Result<Operators> flatTorus(int N, LaplacianKind kind = LaplacianKind::Cotan) {
  std::vector<int32_t> tri;
  std::vector<double> len;
  const double h = 1.0 / N;
  auto id = [N](int i, int j) { return static_cast<int32_t>(((i + N) % N) * N + (j + N) % N); };
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      // (i,j) (i+1,j) (i+1,j+1): sides h, h, h*sqrt2; (i,j) (i+1,j+1) (i,j+1): h*sqrt2, h, h.
      tri.insert(tri.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      len.insert(len.end(), {h, h, h * std::sqrt(2.0), h * std::sqrt(2.0), h, h});
    }
  return buildOperatorsFromLengths(tri, static_cast<std::size_t>(N) * N, len, kind);
}

// The flat torus grid's exact discrete spectrum, ascending: its cotan Laplacian is the 5-point
// stencil, with eigenvalues (4/h^2)(sin^2(pi p/N) + sin^2(pi q/N)), here for |p|, |q| <= range.
std::vector<double> flatTorusSpectrum(int N, int range) {
  std::vector<double> values;
  for (int p = -range; p <= range; ++p)
    for (int q = -range; q <= range; ++q) {
      const double s = std::sin(kPi * p / N), t = std::sin(kPi * q / N);
      values.push_back(4.0 * N * N * (s * s + t * t));
    }
  std::sort(values.begin(), values.end());
  return values;
}

// The first `count` computed values are the flat torus's exact ones (|p|, |q| <= 6 covers 70).
void expectFlatTorusValues(const Eigen::VectorXd& values, int N, int count) {
  const std::vector<double> exact = flatTorusSpectrum(N, 6);
  ASSERT_GE(values.size(), count);
  for (int j = 0; j < count; ++j) EXPECT_NEAR(values[j], exact[j], 1e-7 * std::max(1.0, exact[j])) << "index " << j;
}

Mesh jittered(Mesh m, double amount, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amount, amount);
  for (double& x : m.positions) x += u(rng);
  return m;
}

// Every value a band solve returns carries the label of the full solve's value (the labels
// of a window are proven only between its shift and its check; the result is that range).
void expectLabelsOfTheFullSolve(const Eigenbasis& band, const Eigenbasis& full) {
  ASSERT_GT(band.count(), 0);
  for (int i = 0; i < band.count(); ++i) {
    const int j = band.firstIndex + i;
    ASSERT_LT(j, full.count());
    EXPECT_NEAR(band.values[i], full.values[j], 1e-8 * full.values[j]) << "index " << j;
  }
}

// Band mode at index j (width 0: the default) holds j and only labels of the full solve.
// Band j with one thread, and with two (a helper factors at a second shift during the first
// window, whose inertia count then proves the labels): both must carry the full solve's labels.
// Returns the one-thread result.
Eigenbasis expectBandOf(const Operators& op, const Eigenbasis& full, int j, int width = 0) {
  Eigenbasis one;
  for (int threads : {1, 2}) {
    SCOPED_TRACE("band " + std::to_string(j) + ", threads " + std::to_string(threads));
    EigenOptions o;
    o.band = j;
    o.threads = threads;
    if (width > 0) o.bandWidth = width;
    auto band = computeEigenbasis(op, o);
    EXPECT_TRUE(band.ok()) << band.error().message;
    if (!band.ok()) return {};
    EXPECT_EQ(band->threads, threads);
    EXPECT_GE(band->column(j), 0);
    expectLabelsOfTheFullSolve(*band, full);
    EXPECT_LT(band->maxResidual, 1e-8);
    if (threads == 1) one = std::move(band.value());
  }
  return one;
}

}  // namespace

TEST(Operators, LaplacianIsSymmetricPsdWithConstantKernel) {
  for (LaplacianKind kind : {LaplacianKind::Cotan, LaplacianKind::IntrinsicDelaunay, LaplacianKind::Plain, LaplacianKind::Graph}) {
    SCOPED_TRACE(laplacianName(kind));
    const Operators op = operatorsOf(jittered(makeGenusSurface(2, 3, 2), 0.02, 3), kind);
    const Eigen::SparseMatrix<double> asym = op.L - Eigen::SparseMatrix<double>(op.L.transpose());
    EXPECT_LT(asym.norm(), 1e-12 * op.L.norm());
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(op.L.rows());
    EXPECT_LT((op.L * ones).lpNorm<Eigen::Infinity>(), 1e-10 * op.L.diagonal().maxCoeff());
    EXPECT_GT(op.mass.minCoeff(), 0.0);
    // PSD: the Rayleigh quotient of random vectors is >= 0.
    std::mt19937 rng(1);
    std::normal_distribution<double> g;
    for (int t = 0; t < 5; ++t) {
      Eigen::VectorXd x(op.L.rows());
      for (int i = 0; i < x.size(); ++i) x[i] = g(rng);
      EXPECT_GE(x.dot(op.L * x), 0.0);
    }
  }
}

TEST(Operators, MassSumsToArea) {
  const Operators op = operatorsOf(makeIcosphere(3));
  EXPECT_NEAR(op.mass.sum(), op.area, 1e-12 * op.area);
  EXPECT_GT(op.area, 0.99 * 4 * kPi);
}

TEST(Eigenbasis, SphereSpectrumIsSphericalHarmonics) {
  const Operators op = operatorsOf(makeIcosphere(5));  // 10242 vertices
  ASSERT_EQ(op.L.rows(), 10242);
  const Eigenbasis b = solve(op, 25);
  ASSERT_EQ(b.count(), 25);
  int j = 0;
  for (int l = 0; l <= 4; ++l)
    for (int m = 0; m < 2 * l + 1; ++m, ++j) {
      const double exact = l * (l + 1.0);
      if (l == 0)
        EXPECT_NEAR(b.values[j], 0.0, 1e-8);
      else
        EXPECT_NEAR(b.values[j], exact, 0.01 * exact) << "index " << j;
    }
  EXPECT_LT(b.maxResidual, 1e-8);
  // M-orthonormal.
  const Eigen::MatrixXd G = b.vectors.transpose() * op.mass.asDiagonal() * b.vectors;
  EXPECT_LT((G - Eigen::MatrixXd::Identity(25, 25)).lpNorm<Eigen::Infinity>(), 1e-8);
  // The constant vector first.
  const Eigen::VectorXd v0 = b.vectors.col(0);
  EXPECT_LT((v0.array() - v0.mean()).abs().maxCoeff(), 1e-8 * std::abs(v0.mean()));
}

TEST(Eigenbasis, FlatTorusMatchesTheAnalyticSpectrum) {
  const int N = 40;
  auto op = flatTorus(N);
  ASSERT_TRUE(op.ok()) << op.error().message;
  EXPECT_EQ(op->negativeWeightsBefore, 0u);
  const Eigenbasis b = solve(*op, 21);
  // Discrete: exact (flatTorusSpectrum); continuous: 4 pi^2 (p^2 + q^2).
  const std::vector<double> discrete = flatTorusSpectrum(N, 3);
  std::vector<double> continuous;
  for (int p = -3; p <= 3; ++p)
    for (int q = -3; q <= 3; ++q) continuous.push_back(4 * kPi * kPi * (p * p + q * q));
  std::sort(continuous.begin(), continuous.end());
  // Multiplicities 1, 4, 4, 4, 8 (p^2+q^2 = 0, 1, 2, 4, 5): 21 values.
  for (int j = 0; j < 21; ++j) {
    EXPECT_NEAR(b.values[j], discrete[j], 1e-7 * std::max(1.0, discrete[j])) << "index " << j;
    if (j > 0) EXPECT_NEAR(b.values[j], continuous[j], 0.01 * continuous[j]) << "index " << j;
  }
  EXPECT_LT(b.maxResidual, 1e-8);
}

TEST(Eigenbasis, EigenvaluesConvergeUnderRefinement) {
  // lambda = 6 (l = 2) on the unit sphere: the error falls with each subdivision.
  double previous = 1e9;
  for (int s = 2; s <= 5; ++s) {
    const Eigenbasis b = solve(operatorsOf(makeIcosphere(s)), 9);
    const double err = std::abs(b.values[8] - 6.0);
    EXPECT_LT(err, previous / 2.5) << "subdivision " << s;
    previous = err;
  }
}

TEST(Operators, IntrinsicDelaunayRemovesNegativeWeights) {
  const Mesh rough = jittered(makeIcosphere(4), 0.02, 11);
  auto op = buildOperators(rough, LaplacianKind::IntrinsicDelaunay);
  ASSERT_TRUE(op.ok()) << op.error().message;
  EXPECT_GT(op->negativeWeightsBefore, 10u);
  EXPECT_EQ(op->negativeWeightsAfter, 0u);
  EXPECT_GT(op->flips, 0u);
  // Every off-diagonal entry of L is <= 0 (weights >= 0).
  for (int c = 0; c < op->L.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(op->L, c); it; ++it)
      if (it.row() != it.col()) EXPECT_LE(it.value(), 1e-10 * op->L.coeff(c, c));
  EXPECT_NEAR(op->area, operatorsOf(rough).area, 1e-9 * op->area);
}

TEST(Operators, IntrinsicDelaunayKeepsAGoodMeshSpectrum) {
  const Mesh good = makeIcosphere(4);
  const Eigenbasis a = solve(operatorsOf(good, LaplacianKind::Cotan), 16);
  const Eigenbasis b = solve(operatorsOf(good, LaplacianKind::IntrinsicDelaunay), 16);
  for (int j = 1; j < 16; ++j) EXPECT_NEAR(a.values[j], b.values[j], 0.01 * a.values[j]);
}

TEST(Eigenbasis, BandModeMatchesTheFullSolve) {
  const Operators op = operatorsOf(makeGenusSurface(2, 6, 3));
  const Eigenbasis full = solve(op, 45);
  for (int j : {7, 20, 40}) {
    for (int threads : {1, 2}) {
      SCOPED_TRACE("index " + std::to_string(j) + ", threads " + std::to_string(threads));
      EigenOptions o;
      o.band = j;
      o.threads = threads;
      auto band = computeEigenbasis(op, o);
      ASSERT_TRUE(band.ok()) << band.error().message;
      const int c = band->column(j);
      ASSERT_GE(c, 0);
      EXPECT_NEAR(band->values[c], full.values[j], 1e-8 * full.values[j]);
      // The band vector lies in the full solve's eigenspace of lambda_j (up to sign/rotation).
      const Eigen::VectorXd x = band->vectors.col(c);
      double inSpace = 0;
      for (int i = 0; i < full.count(); ++i)
        if (std::abs(full.values[i] - full.values[j]) < 1e-6 * full.values[j]) {
          const double p = full.vectors.col(i).dot(op.mass.cwiseProduct(x));
          inSpace += p * p;
        }
      EXPECT_NEAR(inSpace, 1.0, 1e-6);
      EXPECT_LT(band->maxResidual, 1e-8);
      EXPECT_LT(band->count(), 40);
    }
  }
}

TEST(Eigenbasis, BandModeLabelsAreExactInsideANearlyMultipleEigenspace) {
  // l = 6 (13 nearly equal values, indices 36..48; icosahedral symmetry keeps some exactly
  // equal): every label of the band must match the full solve.
  const Operators op = operatorsOf(makeIcosphere(4));
  const Eigenbasis full = solve(op, 55);
  EigenOptions o;
  o.band = 40;
  o.bandWidth = 6;
  auto band = computeEigenbasis(op, o);
  ASSERT_TRUE(band.ok()) << band.error().message;
  ASSERT_GE(band->column(40), 0);
  expectLabelsOfTheFullSolve(*band, full);
  EXPECT_NEAR(band->values[band->column(40)], 42.0, 0.02 * 42.0);
}

TEST(Eigenbasis, BandModeReachesIndicesAcrossTheGapsBetweenSphereClusters) {
  // Index 80 is the top of l = 8 (~72), 98 and 106 lie in l = 9 (~90) and l = 10 (~110):
  // Weyl's shift for 80 sits in the gap below l = 9, whose copies are all nearer than lambda_80.
  // The shift must leave the window whole; moving it by the window's spacing (~0 inside a
  // cluster) crept towards l = 9 for 16 attempts and gave up.
  const Operators op = operatorsOf(makeIcosphere(4));
  const Eigenbasis full = solve(op, 125);
  for (int j : {80, 98, 106}) expectBandOf(op, full, j);
}

TEST(Eigenbasis, BandModeReturnsOnlyValuesWhoseLabelsTheInertiaProves) {
  // A window of 8 or more around a cluster can miss a copy away from the index asked for; the
  // values past it would carry labels one off (band 1 gave lambda_9 as lambda_6, band 40
  // mislabelled index 33). Only the range between the shift and the check is returned.
  const Operators op = operatorsOf(makeIcosphere(4));
  const Eigenbasis full = solve(op, 60);
  for (int j : {1, 33, 40, 50}) expectBandOf(op, full, j);
}

TEST(Eigenbasis, BandModeShiftsStayInsideTheBracketTheCountsGive) {
  // A window of 1 on the sphere: the shifts bounced between two counts (49 and 64, the ends of
  // l = 7) or crept through a cluster, and ran out of attempts. Each count bounds lambda_j from
  // one side; a new shift outside the bounds, or one that barely moves, bisects them.
  const Operators op = operatorsOf(makeIcosphere(4));
  const Eigenbasis full = solve(op, 75);
  for (int j : {54, 70}) expectBandOf(op, full, j, 1);
}

TEST(Eigenbasis, BandModeGrowsItsWindowToTheIndexTheInertiaCounts) {
  // Index 56 (l = 7, ~56 on the unit sphere): Weyl's shift counts 64 values below it, 8 indices
  // from 56. The window grows to reach it at that shift, so one factorization for the shift and
  // one for the check suffice (a fixed window of 12 at the cluster's edge took 4).
  const Operators op = operatorsOf(makeIcosphere(4));
  const Eigenbasis full = solve(op, 70);
  const Eigenbasis band = expectBandOf(op, full, 56);
  EXPECT_EQ(band.factorizations, 2);
  EXPECT_EQ(band.retries, 0);
}

TEST(Eigenbasis, SmallMeshesUseTheDensePath) {
  const Operators op = operatorsOf(makeIcosphere(2));  // 162 vertices
  const Eigenbasis b = solve(op, 9);
  EXPECT_TRUE(b.dense);
  EXPECT_NEAR(b.values[1], 2.0, 0.05 * 2.0);
  EXPECT_LT(b.maxResidual, 1e-8);
  EigenOptions o;
  o.band = 5;
  auto band = computeEigenbasis(op, o);
  ASSERT_TRUE(band.ok());
  EXPECT_NEAR(band->values[band->column(5)], b.values[5], 1e-9);
}

TEST(Eigenbasis, BadInputGivesClearErrors) {
  // k >= n
  const Operators small = operatorsOf(makeIcosphere(0));
  EigenOptions o;
  o.k = 12;
  auto r = computeEigenbasis(small, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(r.error().message.find("12 vertices"), std::string::npos) << r.error().message;
  // a thread count out of 0 .. kMaxSolverThreads
  for (int threads : {-1, kMaxSolverThreads + 1}) {
    EigenOptions t;
    t.k = 5;
    t.threads = threads;
    r = computeEigenbasis(small, t);
    ASSERT_FALSE(r.ok()) << threads;
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("solver threads"), std::string::npos) << r.error().message;
  }
  // several components
  const Operators two = operatorsOf(concatenate(makeIcosphere(3), makeIcosphere(3), 3.0));
  o.k = 5;
  r = computeEigenbasis(two, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
  EXPECT_NE(r.error().message.find("2 connected components"), std::string::npos) << r.error().message;
  // non-manifold edge
  auto fin = buildOperators(makeFin(), LaplacianKind::Cotan);
  ASSERT_FALSE(fin.ok());
  EXPECT_EQ(fin.error().code, ErrorCode::NonManifold);
  // NaN coordinate
  Mesh nan = makeIcosphere(1);
  nan.positions[7] = std::nan("");
  auto bad = buildOperators(nan, LaplacianKind::Cotan);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::NonFiniteCoordinate);
  EXPECT_NE(bad.error().message.find("vertex 2"), std::string::npos);
}

TEST(Eigenbasis, ZeroAreaTriangleIsAnErrorForCotanAndHandledByIntrinsic) {
  // Move a vertex of the sphere onto the midpoint of an opposite edge: a triangle of zero area.
  Mesh m = makeIcosphere(3);
  const int32_t a = m.indices[0], b = m.indices[1], c = m.indices[2];
  for (int k = 0; k < 3; ++k) m.positions[3 * c + k] = 0.5 * (m.positions[3 * a + k] + m.positions[3 * b + k]);
  auto cot = buildOperators(m, LaplacianKind::Cotan);
  ASSERT_FALSE(cot.ok());
  EXPECT_EQ(cot.error().code, ErrorCode::BadFace);
  EXPECT_NE(cot.error().message.find("face 0"), std::string::npos) << cot.error().message;
  auto op = buildOperators(m, LaplacianKind::IntrinsicDelaunay);
  ASSERT_TRUE(op.ok()) << op.error().message;
  const Eigenbasis eb = solve(*op, 10);
  EXPECT_TRUE(eb.vectors.allFinite());
  EXPECT_LT(eb.maxResidual, 1e-8);
}

TEST(Eigenbasis, ProgressCanCancel) {
  // With two threads the callback runs on the calling thread only; its "stop" ends the worker's
  // half too, and the solve returns Cancelled (no hang, no partial result).
  const Operators op = operatorsOf(makeIcosphere(5));
  for (int threads : {1, 2}) {
    EigenOptions o;
    o.k = 30;
    o.threads = threads;
    int calls = 0;
    o.progress = [&](const SolverProgress& p) { return ++calls < 3; };
    auto r = computeEigenbasis(op, o);
    ASSERT_FALSE(r.ok()) << "threads " << threads;
    EXPECT_EQ(r.error().code, ErrorCode::Cancelled) << "threads " << threads;
    EXPECT_EQ(calls, 3) << "threads " << threads;
  }
}

TEST(Eigenbasis, SlicedFullSolveKeepsExactIndicesThroughMultipleEigenvalues) {
  // k > 40 is solved in slices; the flat torus has exact multiplicities 1,4,4,4,8,4,8,... so
  // slice boundaries must fall in gaps, and every index must match the analytic list.
  const int N = 48;
  auto op = flatTorus(N);
  ASSERT_TRUE(op.ok());
  for (int threads : {1, 2}) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    EigenOptions o;
    o.k = 70;
    o.threads = threads;
    auto b = computeEigenbasis(*op, o);
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(b->threads, threads);
    expectFlatTorusValues(b->values, N, 70);
    EXPECT_LT(b->maxResidual, 1e-8);
    EXPECT_GE(b->factorizations, 3);  // more than one slice
    const Eigen::MatrixXd G = b->vectors.transpose() * op->mass.asDiagonal() * b->vectors;
    EXPECT_LT((G - Eigen::MatrixXd::Identity(70, 70)).lpNorm<Eigen::Infinity>(), 1e-8);
    // The same with a fixed slice width that cuts through clusters.
    o.sliceWidth = 7;
    auto c = computeEigenbasis(*op, o);
    ASSERT_TRUE(c.ok()) << c.error().message;
    expectFlatTorusValues(c->values, N, 70);
  }
}

TEST(Eigenbasis, SlicesTakeWholeClustersInsteadOfLeavingAShortLastWindow) {
  // k = 60 on the flat torus: two slices of 30, but index 29 and 59 lie inside clusters
  // (multiplicities 4 and 8). A slice takes a cluster that ends inside its window whole, and the
  // last slice has room for what is left, so two windows do: 2 Lanczos factorizations + 2
  // inertia checks (cutting the clusters left a third window for 1-2 pairs: 6 factorizations).
  const int N = 48;
  auto op = flatTorus(N);
  ASSERT_TRUE(op.ok());
  // Two threads: the split shift's count, then each half's shift, and one inertia check for the
  // upper half (the lower one is proven by the split's count): 4 too.
  for (int threads : {1, 2}) {
    EigenOptions o;
    o.k = 60;
    o.threads = threads;
    auto b = computeEigenbasis(*op, o);
    ASSERT_TRUE(b.ok()) << b.error().message;
    expectFlatTorusValues(b->values, N, 60);
    EXPECT_EQ(b->factorizations, 4) << "threads " << threads;
    EXPECT_EQ(b->retries, 0) << "threads " << threads;
  }
}

TEST(Eigenbasis, TwoThreadsSplitTheSpectrumAndAgreeWithOne) {
  // Two threads split full mode at a shift whose inertia count proves the split wherever it
  // falls, also inside a cluster of equal eigenvalues: the same values and eigenspaces as one
  // thread, on the sphere (k = 64 ends at a cluster end) and a symmetric torus (k = 30).
  struct Case {
    Operators op;
    int k;
  };
  auto torus = flatTorus(40);
  ASSERT_TRUE(torus.ok());
  std::vector<Case> cases = {{operatorsOf(makeIcosphere(4)), 64}, {*torus, 30}, {operatorsOf(makeGenusSurface(2, 10, 2)), 45}};
  for (const Case& c : cases) {
    EigenOptions o;
    o.k = c.k;
    o.threads = 1;
    auto one = computeEigenbasis(c.op, o);
    o.threads = 2;
    auto two = computeEigenbasis(c.op, o);
    ASSERT_TRUE(one.ok() && two.ok());
    EXPECT_EQ(one->threads, 1);
    ASSERT_EQ(two->threads, 2);
    EXPECT_LT(two->maxResidual, 1e-8);
    for (int j = 1; j < c.k; ++j) EXPECT_NEAR(two->values[j], one->values[j], 1e-9 * one->values[j]) << "index " << j;
    // The spans agree up to the last gap below index k (a cluster cut at k may differ).
    int m = c.k - 1;
    while (m > 0 && one->values[m] - one->values[m - 1] < 1e-6 * one->values[m]) --m;
    const Eigen::MatrixXd C = two->vectors.leftCols(m).transpose() * c.op.mass.asDiagonal() * one->vectors.leftCols(m);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(C);
    EXPECT_GT(svd.singularValues().minCoeff(), 1 - 1e-8) << m << " vectors";
  }
}

TEST(Eigenbasis, TwoThreadsFallBackToOneWhenTheSplitCountIsOutOfRange) {
  // A long thin torus: Weyl's estimate of lambda_10 counts more than k - 2 values below it, so
  // there is no split; the solve goes on with one thread (it returned "cancelled" before: the
  // worker's "no work" stopped the calling thread's solve).
  const Operators op = operatorsOf(makeTorus(200, 8, 1.0, 0.025));
  EigenOptions o;
  o.k = 20;
  o.threads = 1;
  auto one = computeEigenbasis(op, o);
  o.threads = 2;
  auto two = computeEigenbasis(op, o);
  ASSERT_TRUE(one.ok()) << one.error().message;
  ASSERT_TRUE(two.ok()) << two.error().message;
  EXPECT_EQ(two->threads, 1);
  for (int j = 1; j < 20; ++j) EXPECT_NEAR(two->values[j], one->values[j], 1e-9 * one->values[j]) << "index " << j;
}

TEST(Eigenbasis, SlicedAndSingleWindowAgreeOnTheSphere) {
  const Operators op = operatorsOf(makeIcosphere(4));
  EigenOptions o;
  o.k = 64;  // l = 0..7: ends exactly at a cluster end
  auto sliced = computeEigenbasis(op, o);
  o.sliceWidth = 64;
  auto single = computeEigenbasis(op, o);
  ASSERT_TRUE(sliced.ok() && single.ok());
  for (int j = 1; j < 64; ++j) EXPECT_NEAR(sliced->values[j], single->values[j], 1e-9 * single->values[j]) << "index " << j;
  int j = 0;
  for (int l = 0; l <= 7; ++l)
    for (int m = 0; m < 2 * l + 1; ++m, ++j)
      // discretization error at 2562 vertices reaches 2 % for l = 7
      if (l > 0) EXPECT_NEAR(sliced->values[j], l * (l + 1.0), 0.03 * l * (l + 1.0)) << "index " << j;
}

TEST(Eigenbasis, DeflationRepairsMissedCopiesOfMultipleEigenvalues) {
  // The icosphere keeps icosahedral symmetry, so some eigenvalues are exactly multiple; for
  // k = 20 a single Lanczos run misses a copy, which the inertia check catches and a deflated
  // solve (the window's vectors projected out) recovers.
  // (One thread: split in two halves, the windows are shorter and happen to miss nothing.)
  const Operators op = operatorsOf(makeIcosphere(4));
  EigenOptions o;
  o.k = 20;
  o.threads = 1;
  auto b = computeEigenbasis(op, o);
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_GE(b->repairs, 1);
  // Reference: one wide window with a large Krylov space.
  EigenOptions wide;
  wide.k = 20;
  wide.extra = 40;
  wide.ncv = 160;
  auto ref = computeEigenbasis(op, wide);
  ASSERT_TRUE(ref.ok());
  for (int j = 1; j < 20; ++j) EXPECT_NEAR(b->values[j], ref->values[j], 1e-9 * ref->values[j]) << "index " << j;
  const Eigen::MatrixXd G = b->vectors.transpose() * op.mass.asDiagonal() * b->vectors;
  EXPECT_LT((G - Eigen::MatrixXd::Identity(20, 20)).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_LT(b->maxResidual, 1e-8);
}

TEST(Eigenbasis, CompactLdltGivesTheBitsOfEigensSimplicialLdlt) {
  // detail::CompactLdlt replays Eigen's SimplicialLDLT (stored row patterns, 16-bit indices,
  // supernode columns in groups of up to four): the same factor, pivots and solves, every bit,
  // for right-hand sides with exact zeros too (Eigen's solve skips those columns), on an
  // indefinite L - sigma M of a jittered mesh and again after a new analysis of another matrix.
  using SpMat = Eigen::SparseMatrix<double>;
  using Ldlt = Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>>;
  const Operators a = operatorsOf(jittered(makeIcosphere(4), 0.01, 7));
  const Operators b = operatorsOf(makeGenusSurface(2, 10, 2));
  auto shifted = [](const Operators& op, double sigma) {
    SpMat A = op.L;
    for (Eigen::Index i = 0; i < A.rows(); ++i) A.coeffRef(i, i) -= sigma * op.mass[i];
    return A;
  };
  auto bitsDiffer = [](const double* x, const double* y, std::size_t n) {
    long differ = 0;
    for (std::size_t i = 0; i < n; ++i) differ += std::memcmp(x + i, y + i, sizeof(double)) != 0;
    return differ;
  };
  detail::CompactLdlt compact;
  auto expectSame = [&](const SpMat& A, const char* what) {
    Ldlt ldlt(A);
    ASSERT_EQ(ldlt.info(), Eigen::Success) << what;
    ASSERT_TRUE(compact.factorize(A)) << what;
    const auto n = static_cast<std::size_t>(A.rows());
    const SpMat& L = ldlt.matrixL().nestedExpression();
    ASSERT_EQ(compact.values().size(), static_cast<std::size_t>(L.nonZeros())) << what;
    EXPECT_TRUE(std::equal(compact.columnStarts().begin(), compact.columnStarts().end(), L.outerIndexPtr())) << what;
    EXPECT_TRUE(std::equal(compact.rowIndices().begin(), compact.rowIndices().end(), L.innerIndexPtr())) << what;
    EXPECT_EQ(bitsDiffer(compact.values().data(), L.valuePtr(), compact.values().size()), 0) << what;
    EXPECT_EQ(bitsDiffer(compact.vectorD().data(), ldlt.vectorD().data(), n), 0) << what;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<Eigen::VectorXd> rhs;
    rhs.push_back(Eigen::VectorXd::NullaryExpr(A.rows(), [&] { return u(rng); }));
    rhs.push_back(Eigen::VectorXd::Unit(A.rows(), A.rows() / 3));  // mostly zeros
    Eigen::VectorXd half = rhs[0];
    for (Eigen::Index i = 0; i < half.size(); i += 2) half[i] = 0;
    rhs.push_back(half);
    for (const Eigen::VectorXd& r : rhs) {
      const Eigen::VectorXd expected = ldlt.solve(r);
      Eigen::VectorXd got(r.size());
      compact.solve(r.data(), got.data());
      EXPECT_EQ(bitsDiffer(expected.data(), got.data(), n), 0) << what;
    }
  };
  ASSERT_TRUE(compact.analyse(shifted(a, -1e-3)));
  for (double sigma : {-1e-3, 21.0, 57.5})  // definite, then a few and many negative pivots
    expectSame(shifted(a, sigma), "jittered icosphere");
  // Groups of every size occur, in the solve and in the factorization (the test would not
  // exercise them otherwise).
  for (const std::vector<int>& sizes : {compact.groupSizes(), compact.factorizationGroupSizes()}) {
    std::vector<int> count(5, 0);
    for (int g : sizes) ++count[static_cast<std::size_t>(g)];
    for (int g = 1; g <= 4; ++g) EXPECT_GT(count[static_cast<std::size_t>(g)], 0) << "groups of " << g;
  }
  ASSERT_TRUE(compact.analyse(shifted(b, 3.0)));
  expectSame(shifted(b, 3.0), "genus-2 surface");
  // Explicitly stored zeros (an edge of weight 0) are entries as any other.
  SpMat withZeros = shifted(b, 3.0);
  for (Eigen::Index c = 0; c < withZeros.outerSize(); c += 7)
    for (SpMat::InnerIterator it(withZeros, c); it; ++it)
      if (it.row() != c) it.valueRef() = 0.0;
  expectSame(withZeros, "genus-2 surface with zero weights");
  // An exactly zero pivot fails as Eigen's factorization does, and the object factors the next
  // matrix of the pattern as if it had not.
  SpMat singular(3, 3);  // [[1 1 0] [1 1 0] [0 0 1]]: the second of rows 0, 1 gets pivot 1 - 1 = 0
  singular.insert(0, 0) = 1.0;
  singular.insert(1, 0) = 1.0;
  singular.insert(0, 1) = 1.0;
  singular.insert(1, 1) = 1.0;
  singular.insert(2, 2) = 1.0;
  ASSERT_TRUE(compact.analyse(singular));
  EXPECT_FALSE(compact.factorize(singular));
  EXPECT_EQ(Ldlt(singular).info(), Eigen::NumericalIssue);
  SpMat regular = singular;
  regular.coeffRef(0, 0) = 2.0;
  expectSame(regular, "after a zero pivot");
  // Above 65536 rows the indices do not fit: declined.
  SpMat big(70000, 70000);
  big.setIdentity();
  EXPECT_FALSE(compact.analyse(big));
  EXPECT_FALSE(compact.analysed());
}

TEST(Eigenbasis, CompactLdltLeavesEveryResultBitTheSame) {
  // The whole eigensolve with and without the compact LDLT: the same values, vectors and
  // counts, bit for bit, in full mode with one and two threads, band mode, and a window that
  // misses copies of a multiple eigenvalue and is repaired with deflation.
  struct Case {
    Operators op;
    EigenOptions o;
  };
  std::vector<Case> cases;
  const Operators genus = operatorsOf(jittered(makeGenusSurface(2, 10, 2), 0.005, 5));
  for (int threads : {1, 2}) {
    EigenOptions o;
    o.k = 40;
    o.threads = threads;
    cases.push_back({genus, o});
  }
  EigenOptions band;
  band.band = 30;
  cases.push_back({genus, band});
  EigenOptions repair;  // as DeflationRepairsMissedCopiesOfMultipleEigenvalues
  repair.k = 20;
  repair.threads = 1;
  cases.push_back({operatorsOf(makeIcosphere(4)), repair});
  for (Case& c : cases) {
    c.o.compactFactor = true;
    auto on = computeEigenbasis(c.op, c.o);
    c.o.compactFactor = false;
    auto off = computeEigenbasis(c.op, c.o);
    ASSERT_TRUE(on.ok()) << on.error().message;
    ASSERT_TRUE(off.ok()) << off.error().message;
    EXPECT_TRUE(on->compactFactor);
    EXPECT_FALSE(off->compactFactor);
    EXPECT_EQ(on->operations, off->operations);
    EXPECT_EQ(on->factorizations, off->factorizations);
    EXPECT_EQ(on->repairs, off->repairs);
    ASSERT_EQ(on->values.size(), off->values.size());
    ASSERT_EQ(on->vectors.size(), off->vectors.size());
    EXPECT_EQ(std::memcmp(on->values.data(), off->values.data(), sizeof(double) * on->values.size()), 0);
    EXPECT_EQ(std::memcmp(on->vectors.data(), off->vectors.data(), sizeof(double) * on->vectors.size()), 0);
  }
  cases.back().o.compactFactor = true;
  EXPECT_GE(computeEigenbasis(cases.back().op, cases.back().o)->repairs, 1);  // the repair case repairs
}
