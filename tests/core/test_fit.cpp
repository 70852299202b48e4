// fitToReference on surfaces whose answer is known: quads with their corners on a sphere
// (chords inside it: the fit must move them out and halve the distance), a flat grid on its
// own plane (nothing to fit), an open cap (boundary kept), and the validity guard.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "eigenquad/fit.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/quad_ops.hpp"
#include "eigenquad/quad_quality.hpp"
#include "quad_meshes.hpp"

using namespace eigenquad;
using namespace eigenquad::testing;

namespace {

using Vec3 = std::array<double, 3>;

double length(const Vec3& p) { return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]); }

QuadQuality qualityOf(const Mesh& m, const Mesh& reference) {
  auto r = measureQuadMesh(m, &reference);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : QuadQuality{};
}

// The faces of m whose first corner has z > zMin, vertices renumbered.
Mesh capAbove(const Mesh& m, double zMin) {
  Mesh out;
  out.degree = 4;
  std::map<int32_t, int32_t> local;
  for (std::size_t f = 0; f < m.faceCount(); ++f) {
    bool keep = true;
    for (int k = 0; k < 4; ++k) keep = keep && m.position(m.corner(f, k))[2] > zMin;
    if (!keep) continue;
    for (int k = 0; k < 4; ++k) {
      const int32_t v = m.corner(f, k);
      auto [it, added] = local.emplace(v, static_cast<int32_t>(local.size()));
      if (added) {
        const Vec3 p = m.position(v);
        out.positions.insert(out.positions.end(), p.begin(), p.end());
      }
      out.indices.push_back(it->second);
    }
  }
  return out;
}

Vec3 minus(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 crossed(const Vec3& a, const Vec3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dotted(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// The smallest corner scaled Jacobian of quad f against its principal-axes normal (Verdict's
// definition, written out here independently of the core's).
double smallestScaledJacobian(const Mesh& m, std::size_t f) {
  std::array<Vec3, 4> p;
  for (int k = 0; k < 4; ++k) p[k] = m.position(m.corner(f, k));
  const Vec3 x1 = minus(p[1], p[0]), x1b = minus(p[2], p[3]), x2 = minus(p[3], p[0]), x2b = minus(p[2], p[1]);
  const Vec3 n = crossed({x1[0] + x1b[0], x1[1] + x1b[1], x1[2] + x1b[2]}, {x2[0] + x2b[0], x2[1] + x2b[1], x2[2] + x2b[2]});
  double worst = 1;
  for (int k = 0; k < 4; ++k) {
    const Vec3 next = minus(p[(k + 1) % 4], p[k]), prev = minus(p[(k + 3) % 4], p[k]);
    worst = std::min(worst, dotted(crossed(next, prev), n) / (length(n) * length(next) * length(prev)));
  }
  return worst;
}

}  // namespace

// Corners on the unit sphere make chords that sag inside it by s ~ h^2 / 8: the fit moves every
// vertex outward by a fraction of that, and the farthest input point comes closer. (A least-
// squares fit of one offset c per quad leaves max(s - c, c) with c ~ 0.45 s, the mean sag over
// a quad, so about 0.55 s; the quad sizes vary over the cube's faces and the offsets are kept
// smooth, so the bound asked here is 0.8 s.)
TEST(Fit, QuadsOnASphereMoveOutwardAndComeCloser) {
  const Mesh quads = makeQuadSphere(3);       // 384 quads, corners on the unit sphere
  const Mesh reference = makeIcosphere(5);  // 10 242 vertices on it, 20 480 small chords
  const QuadQuality before = qualityOf(quads, reference);
  FitStats stats;
  auto r = fitToReference(quads, reference, FitOptions{}, &stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->indices, quads.indices);
  const QuadQuality after = qualityOf(*r, reference);
  ASSERT_TRUE(before.inputToOutputMax && after.inputToOutputMax && before.hausdorff && after.hausdorff);
  EXPECT_LT(*after.inputToOutputMax, 0.8 * *before.inputToOutputMax)
      << "before " << *before.inputToOutputMax << ", after " << *after.inputToOutputMax;
  EXPECT_LT(*after.hausdorff, *before.hausdorff);
  EXPECT_LT(*after.rms, *before.rms);
  // Outward, by less than the largest sag (the input's points are where the quads must come).
  const double diag = std::sqrt(12.0) * 0.99;  // the icosphere's bounding box is about [-1,1]^3
  for (std::size_t v = 0; v < r->vertexCount(); ++v) {
    const double radius = length(r->position(v));
    EXPECT_GT(radius, 1.0) << "vertex " << v;
    EXPECT_LT(radius - 1.0, *before.inputToOutputMax * diag * 1.05) << "vertex " << v;
  }
  EXPECT_EQ(stats.rounds, 3);
  EXPECT_LT(stats.rmsAfter, 0.5 * stats.rmsBefore);
  EXPECT_GT(stats.maxOffset, 0.0);
  EXPECT_GE(*after.scaledJacobianMin, std::min(*before.scaledJacobianMin, 0.3));
  EXPECT_TRUE(after.closed && after.oriented && after.manifold);
}

// A reference much coarser than the quads (162 vertices under 1 538 quad vertices): the fit
// must not leave the quads farther from it on either side. Sampling only the reference's
// vertices left most quad vertices with nothing to hold them and the output -> input distance
// grew (a review found 1.98 -> 2.55 % on eight.off).
TEST(Fit, ACoarseReferenceComesNoFartherOnEitherSide) {
  const Mesh reference = makeIcosphere(2);  // 320 flat triangles: the quads' chords of them
  Mesh quads = makeQuadSphere(4);           // 1 536 quads on the unit sphere, outside the icosphere's faces
  const QuadQuality before = qualityOf(quads, reference);
  FitStats stats;
  auto r = fitToReference(quads, reference, FitOptions{}, &stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const QuadQuality after = qualityOf(*r, reference);
  EXPECT_LE(*after.outputToInputMax, *before.outputToInputMax * 1.001)
      << "output -> input " << *before.outputToInputMax << " -> " << *after.outputToInputMax;
  EXPECT_LE(*after.hausdorff, *before.hausdorff * 1.001) << *before.hausdorff << " -> " << *after.hausdorff;
  EXPECT_LT(*after.rms, *before.rms) << *before.rms << " -> " << *after.rms;
  EXPECT_LE(stats.rmsAfter, stats.rmsBefore);
}

// Coordinates of any magnitude give the same fit, scaled (no overflow, no skipped samples).
TEST(Fit, TheScaleOfTheCoordinatesDoesNotMatter) {
  const Mesh quads = makeQuadSphere(3);
  const Mesh reference = makeIcosphere(4);
  auto unit = fitToReference(quads, reference);
  ASSERT_TRUE(unit.ok()) << unit.error().message;
  for (double scale : {1e-80, 1e80, 1e155}) {
    Mesh q = quads, ref = reference;
    for (double& c : q.positions) c *= scale;
    for (double& c : ref.positions) c *= scale;
    FitStats stats;
    auto r = fitToReference(q, ref, FitOptions{}, &stats);
    ASSERT_TRUE(r.ok()) << scale << ": " << r.error().message;
    ASSERT_EQ(r->positions.size(), unit->positions.size());
    double worst = 0;
    for (std::size_t i = 0; i < r->positions.size(); ++i) worst = std::max(worst, std::abs(r->positions[i] / scale - unit->positions[i]));
    // The same fit up to rounding, which may tip a decision (a round kept or undone, a quad at
    // its guard's bound) and move a vertex by a fraction of a step; a skipped or overflowing
    // fit would be off by the offsets themselves (about 1e-2 here) or NaN.
    EXPECT_LT(worst, 1e-4) << "scale " << scale;
    EXPECT_GT(stats.rmsBefore, 0.0) << "scale " << scale;
  }
}

// A planar grid on the plane it lies in: nothing to fit, nothing moves.
TEST(Fit, AFlatGridOnItsPlaneStaysWhereItIs) {
  const Mesh quads = makeQuadGrid(8);
  const Mesh reference = makeGridDisk(5);
  FitStats stats;
  auto r = fitToReference(quads, reference, FitOptions{}, &stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (std::size_t i = 0; i < quads.positions.size(); ++i) EXPECT_NEAR(r->positions[i], quads.positions[i], 1e-12) << i;
  EXPECT_LT(stats.rmsBefore, 1e-12);
  EXPECT_LT(stats.maxOffset, 1e-12);
}

// An open cap of the quad sphere: the boundary loop stays exactly, the inside moves out.
TEST(Fit, BoundaryVerticesOfAnOpenMeshStay) {
  const Mesh quads = capAbove(makeQuadSphere(3), 0.3);
  ASSERT_GT(quads.faceCount(), 50u);
  const Mesh reference = makeIcosphere(5);
  auto r = fitToReference(quads, reference);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const std::vector<bool> border = boundaryVertices(quads);
  int boundary = 0, movedOut = 0, inside = 0;
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    if (border[v]) {
      ++boundary;
      EXPECT_EQ(r->position(v), quads.position(v)) << "boundary vertex " << v;
    } else {
      ++inside;
      movedOut += length(r->position(v)) > 1.0 + 1e-6;
    }
  }
  EXPECT_GT(boundary, 8);
  EXPECT_GT(movedOut, inside / 2);
}

// A guard that allows no quad to lose shape below 0.99: every quad ends at or above
// min(its value before, 0.99), and the guard had to step in (the sphere's cube corners).
TEST(Fit, NoQuadFallsBelowTheGuard) {
  const Mesh quads = makeQuadSphere(2);
  const Mesh reference = makeIcosphere(4);
  FitOptions o;
  o.minScaledJacobian = 0.99;
  o.maxOffset = 2;
  FitStats stats;
  auto r = fitToReference(quads, reference, o, &stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (std::size_t f = 0; f < quads.faceCount(); ++f)
    EXPECT_GE(smallestScaledJacobian(*r, f), std::min(smallestScaledJacobian(quads, f), 0.99)) << "quad " << f;
  EXPECT_GT(stats.limitedVertices, 0);
  // With the default guard the same fit changes no quad's validity either.
  auto plain = fitToReference(quads, reference);
  ASSERT_TRUE(plain.ok());
  for (std::size_t f = 0; f < quads.faceCount(); ++f) EXPECT_GT(smallestScaledJacobian(*plain, f), 0.0) << "quad " << f;
}

// Bad options and inputs are errors with a sentence naming what is wrong.
TEST(Fit, OptionsAndInputsAreChecked) {
  const Mesh quads = makeQuadSphere(1);
  const Mesh reference = makeIcosphere(2);
  auto expectError = [&](const FitOptions& o, const Mesh& q, const Mesh& ref, const std::string& text) {
    auto r = fitToReference(q, ref, o);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find(text), std::string::npos) << r.error().message;
  };
  FitOptions o;
  o.rounds = 0;
  expectError(o, quads, reference, "rounds must lie in [1, 20], not 0");
  o.rounds = kMaxFitRounds + 1;
  expectError(o, quads, reference, "not 21");
  o = FitOptions{};
  o.smoothness = std::nan("");
  expectError(o, quads, reference, "smoothness");
  o.smoothness = 0;
  expectError(o, quads, reference, "smoothness");
  o = FitOptions{};
  o.maxOffset = 0;
  expectError(o, quads, reference, "largest offset");
  o.maxOffset = 11;
  expectError(o, quads, reference, "largest offset");
  o = FitOptions{};
  o.minScaledJacobian = 1;
  expectError(o, quads, reference, "scaled Jacobian");
  expectError(FitOptions{}, reference, reference, "the quad mesh must have face degree 4");
  expectError(FitOptions{}, quads, quads, "the reference mesh must have face degree 3");
  expectError(FitOptions{}, Mesh{{}, {}, 4}, reference, "no faces");
  Mesh nan = quads;
  nan.positions[7] = std::nan("");
  expectError(FitOptions{}, nan, reference, "vertex 2 has a non-finite coordinate");
  Mesh point = reference;
  for (double& c : point.positions) c = 1;
  expectError(FitOptions{}, quads, point, "no extent");
}

// A quad mesh with an edge in three quads is not a surface to fit: the same NonManifold error,
// naming the edge, as the relaxation gives.
TEST(Fit, ANonManifoldQuadMeshIsAClearError) {
  Mesh fin;
  fin.degree = 4;
  fin.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, -1, 0, 1, -1, 0, 0, 0, 1, 1, 0, 1};
  fin.indices = {0, 1, 3, 2, 1, 0, 4, 5, 0, 1, 7, 6};  // edge 0-1 in all three
  auto r = fitToReference(fin, makeIcosphere(2));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::NonManifold);
  EXPECT_NE(r.error().message.find("the edge between vertices 0 and 1 is shared by 3 faces"), std::string::npos) << r.error().message;
}
