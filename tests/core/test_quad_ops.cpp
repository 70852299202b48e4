// catmullClark and relaxQuadMesh on quad meshes of known shape: a cube (closed, genus 0), a
// flat grid (boundary), a subdivided cube on the unit sphere (curved reference).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <thread>
#include <utility>
#include <vector>

#include "eigenquad/generate.hpp"
#include "eigenquad/quad_ops.hpp"
#include "eigenquad/quad_quality.hpp"
#include "../../core/src/detail/quad_shape.hpp"
#include "../../core/src/detail/triangle_grid.hpp"
#include "quad_meshes.hpp"

using namespace eigenquad;
using namespace eigenquad::testing;

namespace {

using Vec3 = std::array<double, 3>;

QuadQuality qualityOf(const Mesh& m, const Mesh* reference = nullptr) {
  auto r = measureQuadMesh(m, reference);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : QuadQuality{};
}

Mesh subdivided(const Mesh& m, int levels) {
  auto r = catmullClark(m, levels);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : Mesh{};
}

double signedVolume(const Mesh& m) {
  double v = 0;
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 1; k + 1 < m.degree; ++k) {
      const Vec3 a = m.position(m.corner(f, 0)), b = m.position(m.corner(f, k)), c = m.position(m.corner(f, k + 1));
      v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
    }
  return v;
}

double norm(const Vec3& p) { return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]); }

// Deterministic jitter in [-1, 1].
double jitter(unsigned& state) {
  state = state * 1664525u + 1013904223u;
  return (state >> 8) / double(1u << 24) * 2.0 - 1.0;
}

// n x n grid with every interior vertex moved by up to `amount` grid spacings in x and y.
Mesh makeJitteredGrid(int n, double amount, unsigned seed) {
  Mesh m = makeQuadGrid(n);
  const std::vector<bool> border = boundaryVertices(m);
  for (std::size_t v = 0; v < m.vertexCount(); ++v)
    if (!border[v]) {
      m.positions[3 * v] += amount / n * jitter(seed);
      m.positions[3 * v + 1] += amount / n * jitter(seed);
    }
  return m;
}

}  // namespace

TEST(QuadOpsCatmullClark, CubeLevelOneAndTwoCounts) {
  const Mesh one = subdivided(makeQuadCube(), 1);
  EXPECT_EQ(one.degree, 4);
  EXPECT_EQ(one.faceCount(), 24u);
  EXPECT_EQ(one.vertexCount(), 26u);
  const QuadQuality q = qualityOf(one);
  EXPECT_TRUE(q.pureQuad);
  EXPECT_TRUE(q.closed);
  EXPECT_TRUE(q.manifold);
  EXPECT_TRUE(q.oriented);
  EXPECT_EQ(q.genus, 0);
  // 8 valence-3 corners stay extraordinary, the 12 edge and 6 face points are regular.
  EXPECT_EQ(q.valenceHistogram, (std::map<int, std::size_t>{{3, 8}, {4, 18}}));

  const Mesh two = subdivided(makeQuadCube(), 2);
  EXPECT_EQ(two.faceCount(), 96u);
  EXPECT_EQ(two.vertexCount(), 98u);
  const QuadQuality q2 = qualityOf(two);
  EXPECT_TRUE(q2.closed && q2.manifold && q2.oriented);
  EXPECT_EQ(q2.genus, 0);
  EXPECT_EQ(q2.irregularVertices, 8u);
}

TEST(QuadOpsCatmullClark, CubeLevelOneKnownPositions) {
  const Mesh one = subdivided(makeQuadCube(), 1);
  // Corner (-1,-1,-1): Q = mean of 3 face centres = -1/3, R = mean of 3 edge midpoints = -2/3,
  // S = -1, n = 3: (Q + 2R + 0 S) / 3 = -5/9 in each coordinate.
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(one.positions[a], -5.0 / 9.0, 1e-14);
  // Edge points follow the vertices, in sorted edge order: the first is edge 0-1 from
  // (-1,-1,-1) to (1,-1,-1) between the face centres (0,0,-1) and (0,-1,0): (0, -3/4, -3/4).
  const Vec3 e0 = one.position(8);
  EXPECT_NEAR(e0[0], 0.0, 1e-14);
  EXPECT_NEAR(e0[1], -0.75, 1e-14);
  EXPECT_NEAR(e0[2], -0.75, 1e-14);
  // A face point sits at the face centre; the face z = -1 (face 0) is vertex 8 + 12 + 0.
  const Vec3 f0 = one.position(8 + 12);
  EXPECT_NEAR(f0[0], 0.0, 1e-14);
  EXPECT_NEAR(f0[1], 0.0, 1e-14);
  EXPECT_NEAR(f0[2], -1.0, 1e-14);
}

TEST(QuadOpsCatmullClark, ConvergesInsideTheCubeBetweenTwoSpheres) {
  const Mesh cube = makeQuadCube();
  std::vector<Mesh> levels;
  for (int l = 0; l <= 5; ++l) levels.push_back(subdivided(cube, l));
  const Mesh& m3 = levels[3];
  double rMin = 1e9, rMax = 0;
  for (std::size_t v = 0; v < m3.vertexCount(); ++v) {
    const Vec3 p = m3.position(v);
    for (int a = 0; a < 3; ++a) EXPECT_LE(std::abs(p[a]), 1.0 + 1e-12);  // convex combinations of the cube
    rMin = std::min(rMin, norm(p));
    rMax = std::max(rMax, norm(p));
  }
  // Level 3 of this cube lies between radii 0.849 and 0.874 (the limit: 0.8397 to 0.8661).
  EXPECT_GT(rMin, 0.84);
  EXPECT_LT(rMax, 0.88);
  // Vertex i keeps index i from one level to the next; its moves shrink geometrically.
  double previous = 1e9;
  for (int l = 1; l + 1 < static_cast<int>(levels.size()); ++l) {
    double moved = 0;
    for (std::size_t v = 0; v < levels[l].vertexCount(); ++v) {
      const Vec3 a = levels[l].position(v), b = levels[l + 1].position(v);
      moved = std::max(moved, norm({a[0] - b[0], a[1] - b[1], a[2] - b[2]}));
    }
    EXPECT_LT(moved, 0.6 * previous) << "level " << l;
    previous = moved;
  }
  EXPECT_LT(previous, 0.01);
}

TEST(QuadOpsCatmullClark, OrientationAndVolumeSignKept) {
  Mesh cube = makeQuadCube();
  const Mesh m = subdivided(cube, 3);
  EXPECT_TRUE(qualityOf(m).oriented);
  const double v = signedVolume(m);
  EXPECT_GT(v, 4.0 / 3.0 * 3.14159 * 0.75 * 0.75 * 0.75);
  EXPECT_LT(v, 8.0);
  // Reversed input stays reversed: negative volume.
  for (std::size_t f = 0; f < cube.faceCount(); ++f) std::swap(cube.indices[4 * f + 1], cube.indices[4 * f + 3]);
  EXPECT_NEAR(signedVolume(subdivided(cube, 3)), -v, 1e-12);
}

TEST(QuadOpsCatmullClark, FlatGridKeepsStraightBorderInItsPlane) {
  Mesh grid = makeQuadGrid(3);
  const std::vector<bool> inputBorder = boundaryVertices(grid);
  // Lift the interior so the surface is not planar; the border must not notice.
  for (std::size_t v = 0; v < grid.vertexCount(); ++v)
    if (!inputBorder[v]) grid.positions[3 * v + 2] = 0.5;
  const Mesh m = subdivided(grid, 2);
  EXPECT_EQ(m.faceCount(), 9u * 16u);
  const QuadQuality q = qualityOf(m);
  EXPECT_FALSE(q.closed);
  EXPECT_TRUE(q.oriented);
  EXPECT_EQ(q.boundaryVertices, 4u * 3u * 4u);
  const std::vector<bool> border = boundaryVertices(m);
  std::size_t borderCount = 0;
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    if (!border[v]) continue;
    ++borderCount;
    const Vec3 p = m.position(v);
    EXPECT_NEAR(p[2], 0.0, 1e-14) << "vertex " << v;
    const bool onSide = std::abs(p[0]) < 1e-14 || std::abs(p[0] - 1) < 1e-14 || std::abs(p[1]) < 1e-14 ||
                        std::abs(p[1] - 1) < 1e-14;
    EXPECT_TRUE(onSide) << "vertex " << v << " at (" << p[0] << ", " << p[1] << ")";
  }
  EXPECT_EQ(borderCount, 48u);
  // The four corners (valence 2) stay exactly where they were.
  for (int32_t c : {0, 3, 12, 15}) {
    EXPECT_EQ(m.position(c), grid.position(c));
  }
  // The interior did move up.
  double zMax = 0;
  for (std::size_t v = 0; v < m.vertexCount(); ++v) zMax = std::max(zMax, m.positions[3 * v + 2]);
  EXPECT_GT(zMax, 0.2);
}

TEST(QuadOpsCatmullClark, LevelZeroIsTheInput) {
  const Mesh cube = makeQuadCube();
  const Mesh m = subdivided(cube, 0);
  EXPECT_EQ(m.positions, cube.positions);
  EXPECT_EQ(m.indices, cube.indices);
}

TEST(QuadOpsCatmullClark, Errors) {
  auto expectError = [](const Result<Mesh>& r, ErrorCode code, const std::string& text) {
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, code);
    EXPECT_NE(r.error().message.find(text), std::string::npos) << r.error().message;
  };
  expectError(catmullClark(makeIcosphere(0), 1), ErrorCode::InvalidArgument, "degree 4, got 3");
  expectError(catmullClark(makeQuadCube(), 7), ErrorCode::InvalidArgument, "not 7");
  expectError(catmullClark(makeQuadCube(), -1), ErrorCode::InvalidArgument, "not -1");
  Mesh bad = makeQuadCube();
  bad.indices[5] = 8;
  expectError(catmullClark(bad, 1), ErrorCode::InvalidArgument, "face 1 references vertex 8");
  Mesh fin = makeQuadGrid(1);  // one quad, then two more on its edge 0-1: three quads share it
  fin.positions.insert(fin.positions.end(), {0, 0, 1, 0, 1, 1, 0, 0, -1, 0, 1, -1});
  fin.indices.insert(fin.indices.end(), {0, 1, 5, 4, 1, 0, 6, 7});
  expectError(catmullClark(fin, 1), ErrorCode::NonManifold, "shared by 3 faces");
  const Mesh big = makeQuadGrid(111);  // 12321 quads * 4^6 = 50466816 > 50 million
  expectError(catmullClark(big, 6), ErrorCode::InvalidArgument, "50466816");
  EXPECT_EQ(subdivided(big, 1).faceCount(), 4u * 12321u);
}

TEST(QuadOpsRelax, JitteredPlanarGridBecomesMoreRegularAndStaysFlat) {
  const Mesh grid = makeJitteredGrid(10, 0.3, 7u);
  const Mesh reference = makeGridDisk(4);
  const QuadQuality before = qualityOf(grid);
  ASSERT_GT(*before.scaledJacobianMin, 0.0);
  auto r = relaxQuadMesh(grid, reference, {}, RelaxOptions{20, true, 0.5});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const QuadQuality after = qualityOf(*r);
  EXPECT_LT(*after.angleMeanDeviationDeg, 0.5 * *before.angleMeanDeviationDeg);
  EXPECT_LT(after.edgeLengthVariation, before.edgeLengthVariation);
  EXPECT_GT(*after.scaledJacobianMin, 0.0);
  EXPECT_EQ(r->indices, grid.indices);
  const std::vector<bool> border = boundaryVertices(grid);
  for (std::size_t v = 0; v < grid.vertexCount(); ++v) {
    EXPECT_NEAR(r->positions[3 * v + 2], 0.0, 1e-12);
    for (int a = 0; a < 3; ++a) EXPECT_TRUE(std::isfinite(r->positions[3 * v + a]));
    if (border[v]) EXPECT_EQ(r->position(v), grid.position(v)) << "boundary vertex " << v << " moved";
  }
}

TEST(QuadOpsRelax, FixedVerticesDoNotMove) {
  const Mesh grid = makeJitteredGrid(8, 0.3, 11u);
  std::vector<char> fixed(grid.vertexCount(), 0);
  const std::vector<int> pinned = {10, 20, 30, 40};
  for (int v : pinned) fixed[v] = 1;
  auto r = relaxQuadMesh(grid, makeGridDisk(2), fixed, RelaxOptions{15, false, 0.7});
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (int v : pinned) EXPECT_EQ(r->position(v), grid.position(v)) << "fixed vertex " << v << " moved";
  // Something else did move.
  std::size_t moved = 0;
  for (std::size_t v = 0; v < grid.vertexCount(); ++v) moved += r->position(v) != grid.position(v);
  EXPECT_GT(moved, 20u);
}

TEST(QuadOpsRelax, SphereStaysOnTheSphereWithoutInvertedQuads) {
  const Mesh quads = makeQuadSphere(3);
  const Mesh reference = makeIcosphere(4);
  const QuadQuality before = qualityOf(quads, &reference);
  auto r = relaxQuadMesh(quads, reference, {}, RelaxOptions{20, true, 0.5});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const QuadQuality after = qualityOf(*r, &reference);
  ASSERT_TRUE(after.hausdorff && after.scaledJacobianMin);
  EXPECT_LT(*after.hausdorff, 0.01);
  EXPECT_LT(*after.hausdorff, *before.hausdorff * 1.5 + 1e-3);
  EXPECT_GT(*after.scaledJacobianMin, 0.0);
  EXPECT_TRUE(after.closed && after.oriented);
  EXPECT_LE(*after.angleMeanDeviationDeg, *before.angleMeanDeviationDeg + 1e-9);
  std::size_t moved = 0;
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    const Vec3 p = r->position(v);
    EXPECT_GT(norm(p), 0.99);
    EXPECT_LT(norm(p), 1.0 + 1e-9);
    moved += p != quads.position(v);
  }
  EXPECT_GT(moved, quads.vertexCount() / 2);
  // fixExtraordinary: the 8 valence-3 cube corners (vertices 0..7) stay.
  for (std::size_t v = 0; v < 8; ++v) EXPECT_EQ(r->position(v), quads.position(v));
  // Without it they move too.
  auto free = relaxQuadMesh(quads, reference, {}, RelaxOptions{5, false, 0.5});
  ASSERT_TRUE(free.ok()) << free.error().message;
  EXPECT_GT(*qualityOf(*free).scaledJacobianMin, 0.0);
}

// Two threads move the two halves of the mesh at once, then the seam between them: the same
// moves in the same order as on one thread, so the same positions to the bit. (A move that read
// or wrote what the other half's thread is writing would make the result depend on timing.)
TEST(QuadOpsRelax, TwoThreadsGiveTheResultOfOne) {
  Mesh quads = makeQuadSphere(5);  // 6 146 vertices
  ASSERT_GE(quads.vertexCount(), 4096u);
  for (std::size_t v = 0; v < quads.vertexCount(); ++v)  // uneven, so that every vertex moves
    for (int a = 0; a < 3; ++a) quads.positions[3 * v + a] *= 1 + 0.02 * std::sin(7.0 * v + 3.0 * a);
  const Mesh reference = makeIcosphere(4);
  Mesh results[2];
  for (int threads : {1, 2}) {
    RelaxOptions opts{30, false, 1.8};
    opts.threads = threads;
    auto r = relaxQuadMesh(quads, reference, {}, opts);
    ASSERT_TRUE(r.ok()) << r.error().message;
    results[threads - 1] = std::move(*r);
  }
  std::size_t moved = 0;
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    moved += results[0].position(v) != quads.position(v);
    ASSERT_EQ(results[0].position(v), results[1].position(v)) << "vertex " << v;
  }
  EXPECT_GT(moved, quads.vertexCount() * 9 / 10);
  // The automatic choice is one of the two.
  auto automatic = relaxQuadMesh(quads, reference, {}, RelaxOptions{30, false, 1.8});
  ASSERT_TRUE(automatic.ok());
  EXPECT_EQ(automatic->positions, results[0].positions);
}

// Testing each vertex's copy of its last triangle first (RelaxOptions::copyLastTriangles) gives
// the positions the reference's own triangles give, to the bit, while vertices travel across many
// triangles (a copy not renewed when its vertex moves on would answer with the old triangle).
TEST(QuadOpsRelax, CopiesOfTheLastTrianglesGiveTheSameResult) {
  Mesh quads = makeQuadSphere(4);
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {  // pushed sideways by up to ~0.05, back on the sphere
    double* p = &quads.positions[3 * v];
    for (int a = 0; a < 3; ++a) p[a] += 0.05 * std::sin(5.0 * static_cast<double>(v) + 2.0 * a);
    const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int a = 0; a < 3; ++a) p[a] /= len;
  }
  const Mesh reference = makeIcosphere(6);  // edges ~0.015: the vertices cross several triangles
  Mesh results[2];
  for (int copies : {0, 1}) {
    RelaxOptions opts{40, false, 1.8};
    opts.copyLastTriangles = copies != 0;
    auto r = relaxQuadMesh(quads, reference, {}, opts);
    ASSERT_TRUE(r.ok()) << r.error().message;
    results[copies] = std::move(*r);
  }
  double farthest = 0;
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    ASSERT_EQ(results[0].position(v), results[1].position(v)) << "vertex " << v;
    const Vec3 start = quads.position(v), end = results[1].position(v);
    farthest = std::max(farthest, norm(Vec3{end[0] - start[0], end[1] - start[1], end[2] - start[2]}));
  }
  EXPECT_GT(farthest, 0.06) << "the vertices hardly moved: the comparison says little";
}

namespace {
// A quad sphere whose vertices moved unevenly and back onto the unit sphere.
Mesh unevenQuadSphere(int level) {
  Mesh quads = makeQuadSphere(level);
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    double* p = &quads.positions[3 * v];
    for (int a = 0; a < 3; ++a) p[a] += 0.03 * std::sin(5.0 * static_cast<double>(v) + 2.0 * a);
    const double len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int a = 0; a < 3; ++a) p[a] /= len;
  }
  return quads;
}

// Brute force: the triangle nearest p.
int32_t nearestTriangle(const std::vector<std::array<Vec3, 3>>& triangles, const Vec3& p) {
  int32_t best = 0;
  double bestD = 1e300;
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const double d = detail::dist2(p, detail::closestOnTriangle(p, triangles[f][0], triangles[f][1], triangles[f][2]));
    if (d < bestD) bestD = d, best = static_cast<int32_t>(f);
  }
  return best;
}
}  // namespace

// RelaxOptions::startFaces say where each vertex's first search begins: a local descent from
// that face instead of the grid's global answer (the two can differ where a point lies inside
// the surface, each face under it being a local minimum). With the faces at the vertices, the
// faces RelaxStats::lastFaces reports, or faces far off (face 0 for all: the grid answers once
// the descent ends farther away than the vertex was), every vertex ends on the reference face
// lastFaces names, and the relaxation is the hint-less one up to those first choices.
TEST(QuadOpsRelax, StartFacesOnlyChangeWhereTheSearchBegins) {
  const Mesh quads = unevenQuadSphere(4);
  const Mesh reference = makeIcosphere(5);
  const std::vector<std::array<Vec3, 3>> triangles = detail::trianglesOf(reference);
  auto onItsFace = [&](const Mesh& m, const RelaxStats& stats, const char* what) {
    ASSERT_EQ(stats.lastFaces.size(), m.vertexCount()) << what;
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
      const int32_t f = stats.lastFaces[v];
      ASSERT_TRUE(f >= 0 && static_cast<std::size_t>(f) < triangles.size()) << what << ", vertex " << v;
      const Vec3 p = m.position(v);
      ASSERT_LT(detail::dist2(p, detail::closestOnTriangle(p, triangles[f][0], triangles[f][1], triangles[f][2])), 1e-24) << what << ", vertex " << v;
    }
  };
  RelaxOptions opts{20, false, 1.8};
  RelaxStats plainStats;
  auto plain = relaxQuadMesh(quads, reference, {}, opts, &plainStats);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  onItsFace(*plain, plainStats, "no hints");
  const double plainAngle = *qualityOf(*plain).angleMeanDeviationDeg;
  std::vector<int32_t> atStart(quads.vertexCount()), farOff(quads.vertexCount(), 0);
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) atStart[v] = nearestTriangle(triangles, quads.position(v));
  const std::pair<const char*, const std::vector<int32_t>*> hints[] = {
      {"faces at the vertices", &atStart}, {"last faces", &plainStats.lastFaces}, {"face 0", &farOff}};
  for (const auto& [what, faces] : hints) {
    RelaxOptions hinted = opts;
    hinted.startFaces = faces;
    RelaxStats stats;
    auto r = relaxQuadMesh(quads, reference, {}, hinted, &stats);
    ASSERT_TRUE(r.ok()) << r.error().message;
    onItsFace(*r, stats, what);
    double farthest = 0;
    for (std::size_t v = 0; v < quads.vertexCount(); ++v)
      for (int a = 0; a < 3; ++a) farthest = std::max(farthest, std::abs(r->position(v)[a] - plain->position(v)[a]));
    EXPECT_LT(farthest, 0.01) << what;
    EXPECT_NEAR(*qualityOf(*r).angleMeanDeviationDeg, plainAngle, 0.01 * plainAngle) << what;
    // Faces at or near the vertices spare the first iteration's grid searches; faces far off do not.
    if (faces != &farOff) EXPECT_LT(stats.gridSearches * 2, plainStats.gridSearches) << what;
    else EXPECT_GE(stats.gridSearches, plainStats.gridSearches / 2) << what;
  }
  EXPECT_GE(plainStats.gridSearches, static_cast<long>(quads.vertexCount())) << "every vertex's first projection";
}

TEST(QuadOpsRelax, AggressiveStepsNeverInvert) {
  const Mesh grid = makeJitteredGrid(12, 0.35, 3u);
  ASSERT_GT(*qualityOf(grid).scaledJacobianMin, 0.0);
  auto r = relaxQuadMesh(grid, makeGridDisk(3), {}, RelaxOptions{50, false, 1.0});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GT(*qualityOf(*r).scaledJacobianMin, 0.0);
}

// Four quads around vertex 0 at (x, y) in the plane z = 0 (its edge neighbours (1,0), (0,1),
// (-3,0), (0,-3)), the star the guard and untangling tests move, and the plane they lie on.
namespace {

Mesh fourQuadStar(double x, double y) {
  Mesh m;
  m.degree = 4;
  m.positions = {x, y, 0,  1, 0, 0,  0, 1, 0,  -3, 0, 0,  0, -3, 0,  3, 0.5, 0,  -3, 1, 0,  -3, -3, 0,  1, -3, 0};
  m.indices = {0, 1, 5, 2,  0, 2, 6, 3,  0, 3, 7, 4,  0, 4, 8, 1};
  return m;
}

Mesh planeAtZ0() {
  Mesh plane;
  plane.positions = {-5, -5, 0, 5, -5, 0, 5, 5, 0, -5, 5, 0};
  plane.indices = {0, 1, 2, 0, 2, 3};
  return plane;
}

}  // namespace

TEST(QuadOpsRelax, MoveThatWouldInvertAQuadIsRejected) {
  // One free vertex v = (0,0) with edge neighbours (1,0), (0,1), (-3,0), (0,-3): their centroid
  // (-0.5,-0.5) lies outside the kernel of v's star, as the quad (v, (1,0), (3,0.5), (0,1))
  // would fold at (1,0). A full step (step 1) must be refused; a half step is fine.
  const Mesh m = fourQuadStar(0, 0);
  const Mesh plane = planeAtZ0();
  ASSERT_GT(*qualityOf(m).scaledJacobianMin, 0.0);
  RelaxOptions exact{1, true, 1.0};
  exact.untangle = false;  // the repair pass would move v: this test is about the guard
  auto full = relaxQuadMesh(m, plane, {}, exact);
  ASSERT_TRUE(full.ok()) << full.error().message;
  EXPECT_EQ(full->position(0), m.position(0));
  EXPECT_GT(*qualityOf(*full).scaledJacobianMin, 0.0);
  exact.step = 0.5;
  auto half = relaxQuadMesh(m, plane, {}, exact);
  ASSERT_TRUE(half.ok()) << half.error().message;
  EXPECT_NEAR(half->position(0)[0], -0.25, 1e-12);
  EXPECT_NEAR(half->position(0)[1], -0.25, 1e-12);
  EXPECT_GT(*qualityOf(*half).scaledJacobianMin, 0.0);
}

// The repair pass: the same star with v pushed outside its kernel (a folded quad) is untangled,
// and without the pass the fold stays.
TEST(QuadOpsRelax, UntangleRepairsAFoldedQuad) {
  const Mesh m = fourQuadStar(2.5, 0.8);
  const Mesh plane = planeAtZ0();
  ASSERT_LE(*qualityOf(m).scaledJacobianMin, 0.0);
  RelaxOptions none{0, false, 0.5};
  none.untangle = false;
  auto kept = relaxQuadMesh(m, plane, {}, none);
  ASSERT_TRUE(kept.ok());
  EXPECT_LE(*qualityOf(*kept).scaledJacobianMin, 0.0);
  RelaxOptions repair{0, false, 0.5};
  auto fixedMesh = relaxQuadMesh(m, plane, {}, repair);
  ASSERT_TRUE(fixedMesh.ok());
  EXPECT_GT(*qualityOf(*fixedMesh).scaledJacobianMin, 0.0);
  EXPECT_DOUBLE_EQ(fixedMesh->position(0)[2], 0.0);  // still on the plane
}

// repairIterations: more iterations only while a quad is inverted; stops once none is, or
// after two rounds that do not raise the smallest scaled Jacobian; none when nothing is inverted.
TEST(QuadOpsRelax, RepairIterationsRunOnlyWhileAQuadIsInverted) {
  const Mesh m = fourQuadStar(2.5, 0.8);
  const Mesh plane = planeAtZ0();
  RelaxOptions repair{0, false, 0.5};
  repair.repairIterations = 60;
  RelaxStats stats;
  stats.extraIterations = -1;
  // The untangling after the (zero) asked-for iterations undoes the fold: no repair needed.
  auto fixedMesh = relaxQuadMesh(m, plane, {}, repair, &stats);
  ASSERT_TRUE(fixedMesh.ok());
  EXPECT_GT(*qualityOf(*fixedMesh).scaledJacobianMin, 0.0);
  EXPECT_EQ(stats.extraIterations, 0);
  // Nothing can move: two rounds without progress end it, the fold stays.
  auto stuck = relaxQuadMesh(m, plane, std::vector<char>(m.vertexCount(), 1), repair, &stats);
  ASSERT_TRUE(stuck.ok());
  EXPECT_LE(*qualityOf(*stuck).scaledJacobianMin, 0.0);
  EXPECT_EQ(stats.extraIterations, 40);
  // Nothing inverted: no extra iterations.
  const Mesh grid = makeQuadGrid(3);
  auto plain = relaxQuadMesh(grid, makeGridDisk(2), {}, repair, &stats);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(stats.extraIterations, 0);
  repair.repairIterations = -1;
  EXPECT_FALSE(relaxQuadMesh(grid, makeGridDisk(2), {}, repair).ok());
}

TEST(QuadOpsRelax, Errors) {
  const Mesh grid = makeQuadGrid(3);
  const Mesh reference = makeGridDisk(2);
  auto expectError = [](const Result<Mesh>& r, const std::string& text) {
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find(text), std::string::npos) << r.error().message;
  };
  expectError(relaxQuadMesh(grid, reference, std::vector<char>(3, 0), {}), "has 3 entries but the quad mesh has 16");
  expectError(relaxQuadMesh(grid, grid, {}, {}), "the reference mesh must have face degree 3");
  expectError(relaxQuadMesh(reference, reference, {}, {}), "the quad mesh must have face degree 4");
  expectError(relaxQuadMesh(grid, reference, {}, RelaxOptions{-1, true, 0.5}), "not -1");
  expectError(relaxQuadMesh(grid, reference, {}, RelaxOptions{10, true, 0.0}), "step");
  expectError(relaxQuadMesh(grid, reference, {}, RelaxOptions{10, true, std::nan("")}), "step");
  expectError(relaxQuadMesh(grid, reference, {}, RelaxOptions{10, true, 2.0}), "step");
  RelaxOptions threads;
  threads.threads = 3;
  expectError(relaxQuadMesh(grid, reference, {}, threads), "threads must be 0 (automatic), 1 or 2, not 3");
}

namespace {
std::vector<std::array<detail::Vec3, 3>> trianglesOfMesh(const Mesh& m) {
  std::vector<std::array<detail::Vec3, 3>> t(m.faceCount());
  for (std::size_t f = 0; f < t.size(); ++f)
    for (int k = 0; k < 3; ++k) t[f][k] = m.position(m.corner(f, k));
  return t;
}
}  // namespace

// The relaxation's local projection: on a convex surface the distance from a point outside it
// has one local minimum over the surface, so the descent from the triangle a point moved away
// from (by up to a few triangles, across edges and corners) must find the grid's global answer.
// (From inside, a point can project into several faces: local minima the descent may stop at.)
TEST(QuadOpsRelax, SurfaceWalkFindsTheClosestPointOnAConvexSurface) {
  const Mesh sphere = makeIcosphere(3);  // 1280 triangles
  detail::TriangleGrid grid(trianglesOfMesh(sphere));
  detail::SurfaceWalk walk(grid.triangles(), sphere.indices);
  std::uint64_t state = 12345;
  auto uniform = [&]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  int moved = 0, corners = 0;
  for (int i = 0; i < 500; ++i) {
    const std::size_t start = static_cast<std::size_t>(uniform() * sphere.faceCount());
    // A point inside triangle `start`, moved by up to ~3 triangle sizes and off the surface.
    detail::Vec3 p{0, 0, 0};
    double w[3] = {uniform() + 0.1, uniform() + 0.1, uniform() + 0.1};
    const double ws = w[0] + w[1] + w[2];
    for (int k = 0; k < 3; ++k) p = detail::add(p, detail::scale(sphere.position(sphere.corner(start, k)), w[k] / ws));
    for (int a = 0; a < 3; ++a) p[a] += (uniform() - 0.5) * 0.3;
    p = detail::scale(p, (1.0 + 0.03 * uniform()) / detail::norm(p));  // outside: the vertices are on the unit sphere
    const detail::TriangleGrid::Hit global = grid.closest(p);
    const detail::TriangleGrid::Hit local = walk.descend(p, start);
    EXPECT_NEAR(std::sqrt(local.distance2), std::sqrt(global.distance2), 1e-12) << "query " << i;
    EXPECT_LT(detail::dist2(local.point, global.point), 1e-20) << "query " << i;
    moved += local.triangle != start;
    int feature = 0;
    detail::closestOnTriangle(p, sphere.position(sphere.corner(start, 0)), sphere.position(sphere.corner(start, 1)),
                              sphere.position(sphere.corner(start, 2)), &feature);
    corners += feature >= detail::kCorner;
  }
  EXPECT_GT(moved, 400);   // most queries left their start triangle
  EXPECT_GT(corners, 20);  // and some went around a corner
}

// Two parallel sheets closer to each other than a point moves: the descent stays on the sheet
// it started from, where the global search jumps to the other one.
TEST(QuadOpsRelax, SurfaceWalkStaysOnItsSheet) {
  Mesh sheets = concatenate(makeGridDisk(4), makeGridDisk(4), 0.0);
  for (std::size_t v = sheets.vertexCount() / 2; v < sheets.vertexCount(); ++v) sheets.positions[3 * v + 2] = 0.01;
  detail::TriangleGrid grid(trianglesOfMesh(sheets));
  detail::SurfaceWalk walk(grid.triangles(), sheets.indices);
  const detail::Vec3 p{0.6, 0.4, 0.008};  // nearer the upper sheet
  const detail::TriangleGrid::Hit global = grid.closest(p);
  EXPECT_NEAR(global.point[2], 0.01, 1e-12);
  const detail::TriangleGrid::Hit local = walk.descend(p, 0);  // triangle 0 is on the lower sheet
  EXPECT_NEAR(local.point[2], 0.0, 1e-12);
  EXPECT_NEAR(local.point[0], 0.6, 1e-12);
  EXPECT_NEAR(local.point[1], 0.4, 1e-12);
}

// A grid over triangles whose extent overflows doubles, or is NaN (outside the precondition,
// but what a caller's overflowed arithmetic would hand it), is built and answers; it hung in
// its cell-size loop before.
TEST(TriangleGrid, ExtentsBeyondDoublesNeitherHangNorIndexOutOfRange) {
  for (double big : {1e155, 1e308, std::nan("")}) {
    std::vector<std::array<detail::Vec3, 3>> tris{{detail::Vec3{-big, 0, 0}, detail::Vec3{big, 0, 0}, detail::Vec3{0, big, 0}},
                                                  {detail::Vec3{0, 0, 0}, detail::Vec3{1, 0, 0}, detail::Vec3{0, 1, 0}}};
    detail::TriangleGrid grid(tris);
    const auto hit = grid.closest(detail::Vec3{0.2, 0.2, 1});
    EXPECT_EQ(hit.triangle, 1u) << big;
    EXPECT_DOUBLE_EQ(hit.distance2, 1.0) << big;
  }
}

// Snapping on a smooth sphere, where the far input points are the chords' middles and there is
// no tip or rim to pull a corner onto: whatever its rounds do, the result is no farther from
// the input than the quads it was given (the best of the rounds is kept).
TEST(QuadOpsSnap, NeverLeavesTheQuadsFartherFromTheInput) {
  const Mesh quads = makeQuadSphere(2);
  const Mesh reference = makeIcosphere(3);
  SnapOptions o;
  o.tolerance = 0.002;
  o.relax.iterations = 20;
  o.relax.step = 1.8;
  SnapStats stats;
  auto r = snapToFeatures(quads, reference, o, &stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const QuadQuality before = qualityOf(quads, &reference), after = qualityOf(*r, &reference);
  EXPECT_LE(*after.inputToOutputMax, *before.inputToOutputMax);
  EXPECT_GE(stats.rounds, 1);
  EXPECT_GT(*after.scaledJacobianMin, 0.0);
  // The last round's result, whose distance no round start measured, is compared too (it was
  // kept unmeasured once: review, session 15): few rounds, so that one ends the loop.
  for (int rounds : {1, 2})
    for (double tolerance : {0.001, 0.002}) {
      const Mesh q = makeQuadSphere(3);
      const Mesh ref4 = makeIcosphere(4);
      SnapOptions few = o;
      few.rounds = rounds;
      few.tolerance = tolerance;
      auto s = snapToFeatures(q, ref4, few);
      ASSERT_TRUE(s.ok()) << s.error().message;
      EXPECT_LE(*qualityOf(*s, &ref4).inputToOutputMax, *qualityOf(q, &ref4).inputToOutputMax)
          << rounds << " rounds, tolerance " << tolerance;
    }
  // With the diagonal alignment a remesh runs next (SnapOptions::alignedDiagonals), the same
  // holds as the alignment leaves both (Remesh.SnappingNeverLeavesTheResultFartherFromTheInput
  // has the cases where comparing unaligned fans did not).
  for (int level : {2, 3})
    for (double tolerance : {0.001, 0.002, 0.004}) {
      const Mesh q = makeQuadSphere(level);
      o.tolerance = tolerance;
      o.alignedDiagonals = true;
      auto s = snapToFeatures(q, reference, o);
      ASSERT_TRUE(s.ok()) << s.error().message;
      auto alignedBefore = alignDiagonals(q, reference), alignedAfter = alignDiagonals(*s, reference);
      ASSERT_TRUE(alignedBefore.ok() && alignedAfter.ok());
      EXPECT_LE(*qualityOf(*alignedAfter, &reference).inputToOutputMax, *qualityOf(*alignedBefore, &reference).inputToOutputMax)
          << "level " << level << ", tolerance " << tolerance;
    }
}

// Each round's relaxation starts its projections from the faces the previous one ended on,
// the first from the caller's (SnapOptions::relax.startFaces): only the first round without
// them needs a grid search per vertex, none with good ones, and the result is the one without
// hints up to where the searches began. The reference has enough vertices for the rounds'
// nearest-point queries to run on two threads.
TEST(QuadOpsSnap, RoundsStartFromTheFacesTheLastOneEndedOn) {
  const Mesh quads = unevenQuadSphere(4);
  Mesh reference = makeIcosphere(5);  // with tips for the corners to snap onto
  ASSERT_GE(reference.vertexCount(), 4096u);
  for (std::size_t v = 0; v < reference.vertexCount(); v += 211)
    for (int a = 0; a < 3; ++a) reference.positions[3 * v + a] *= 1.04;
  const std::vector<std::array<Vec3, 3>> triangles = detail::trianglesOf(reference);
  std::vector<int32_t> atStart(quads.vertexCount());
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) atStart[v] = nearestTriangle(triangles, quads.position(v));
  SnapOptions o;
  o.tolerance = 0.001;
  o.relax.iterations = 5;
  o.relax.step = 1.8;
  SnapStats plain, hinted;
  auto a = snapToFeatures(quads, reference, o, &plain);
  ASSERT_TRUE(a.ok()) << a.error().message;
  o.relax.startFaces = &atStart;
  auto b = snapToFeatures(quads, reference, o, &hinted);
  ASSERT_TRUE(b.ok()) << b.error().message;
  const auto nv = static_cast<long>(quads.vertexCount());
  ASSERT_GE(plain.relaxations, 2) << "too few rounds to see where the later ones start";
  EXPECT_GT(plain.snapped, 0);
  EXPECT_GE(plain.gridSearches, nv / 2) << "the first round has no faces to start from";
  EXPECT_LT(plain.gridSearches, nv + nv / 2) << "later rounds searched the grid again";
  EXPECT_LT(hinted.gridSearches, nv / 10);
  EXPECT_EQ(hinted.relaxations, plain.relaxations);
  // Where a projection lands on an edge, the two searches may name either triangle, and the
  // rounding that follows can tip a corner's snap the other way: the same meshes but for a
  // few vertices and their neighbours, equally near the input.
  EXPECT_NEAR(hinted.snapped, plain.snapped, 0.02 * plain.snapped);
  std::size_t moved = 0;
  for (std::size_t v = 0; v < quads.vertexCount(); ++v)
    if (detail::dist2(a->position(v), b->position(v)) > 1e-12) ++moved;
  EXPECT_LT(moved, quads.vertexCount() / 8);  // 96 of 1538 when written
  EXPECT_NEAR(*qualityOf(*b, &reference).inputToOutputMax, *qualityOf(*a, &reference).inputToOutputMax, 0.02 * *qualityOf(*a, &reference).inputToOutputMax);
}

// Diagonal alignment: a quad folded over a ridge along its 1-3 diagonal cuts under the ridge
// along 0-2; it is rotated to start at its corner 1, and its fan then lies on the reference.
TEST(QuadOpsDiagonals, AQuadFoldedOverARidgeStartsAtTheRidge) {
  const double h = 0.5;
  Mesh quad;
  quad.degree = 4;
  quad.positions = {1, 0, 0,  0, 1, h,  -1, 0, 0,  0, -1, h};
  quad.indices = {0, 1, 2, 3};
  Mesh roof;  // the two sides of the ridge from corner 1 to corner 3, a vertex at its middle
  roof.positions = quad.positions;
  roof.positions.insert(roof.positions.end(), {0, 0, h});
  roof.indices = {0, 1, 4,  0, 4, 3,  2, 4, 1,  2, 3, 4};
  // The ridge's middle lies 0.45 from the fan along 0-2 (a sixth of the bounding-box diagonal).
  const QuadQuality before = qualityOf(quad, &roof);
  ASSERT_TRUE(before.inputToOutputMax);
  EXPECT_GT(*before.inputToOutputMax, 0.1);
  DiagonalStats stats;
  auto r = alignDiagonals(quad, roof, &stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(stats.rotated, 1);
  EXPECT_EQ(r->indices, (std::vector<int32_t>{1, 2, 3, 0}));
  EXPECT_EQ(r->positions, quad.positions);
  const QuadQuality after = qualityOf(*r, &roof);
  EXPECT_LT(*after.inputToOutputMax, 1e-9);
  // Already at the ridge: nothing to do.
  DiagonalStats again;
  auto twice = alignDiagonals(*r, roof, &again);
  ASSERT_TRUE(twice.ok());
  EXPECT_EQ(again.rotated, 0);
  EXPECT_EQ(twice->indices, r->indices);
}

// On a smooth surface both diagonals sag alike: the quads that turn (by small margins) leave the
// input no farther, each keeps its vertices in its cyclic order (the same orientation), and a
// flat grid keeps its order.
TEST(QuadOpsDiagonals, SmoothAndFlatMeshesKeepTheirShapeAndOrientation) {
  const Mesh quads = makeQuadSphere(3);
  const Mesh reference = makeIcosphere(4);
  DiagonalStats stats;
  auto r = alignDiagonals(quads, reference, &stats);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(sameFacesUpToRotation(*r, quads));
  EXPECT_EQ(r->positions, quads.positions);
  const QuadQuality before = qualityOf(quads, &reference), after = qualityOf(*r, &reference);
  EXPECT_TRUE(after.oriented && after.closed);
  EXPECT_LE(*after.inputToOutputMax, *before.inputToOutputMax * 1.01);
  const Mesh grid = makeQuadGrid(6);
  DiagonalStats flat;
  auto g = alignDiagonals(grid, makeGridDisk(3), &flat);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(flat.rotated, 0);
  EXPECT_EQ(g->indices, grid.indices);
  auto bad = alignDiagonals(reference, reference);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("the quad mesh must have face degree 4"), std::string::npos) << bad.error().message;
}

// A prepared reference (ReferenceSurface) gives the relaxation, the snapping and the diagonal
// alignment the results they compute from the mesh itself, to the bit; shared by threads (a
// relaxation on two threads, twice at once).
TEST(ReferenceSurface, StagesGiveTheResultsOfTheMeshItself) {
  Mesh quads = makeQuadSphere(5);
  for (std::size_t v = 0; v < quads.vertexCount(); ++v)
    for (int a = 0; a < 3; ++a) quads.positions[3 * v + a] *= 1 + 0.02 * std::sin(7.0 * v + 3.0 * a);
  const Mesh reference = makeIcosphere(4);
  auto surface = ReferenceSurface::build(reference);
  ASSERT_TRUE(surface.ok()) << surface.error().message;
  EXPECT_EQ(&surface.value()->mesh(), &reference);
  const RelaxOptions ro{30, false, 1.8};
  auto fromMesh = relaxQuadMesh(quads, reference, {}, ro);
  ASSERT_TRUE(fromMesh.ok());
  Mesh fromSurface[2];
  std::thread other([&] { fromSurface[1] = *relaxQuadMesh(quads, *surface.value(), {}, ro); });
  fromSurface[0] = *relaxQuadMesh(quads, *surface.value(), {}, ro);
  other.join();
  EXPECT_EQ(fromSurface[0].positions, fromMesh->positions);
  EXPECT_EQ(fromSurface[1].positions, fromMesh->positions);
  auto aligned = alignDiagonals(*fromMesh, reference), alignedS = alignDiagonals(*fromMesh, *surface.value());
  ASSERT_TRUE(aligned.ok() && alignedS.ok());
  EXPECT_EQ(aligned->indices, alignedS->indices);
  SnapOptions so;
  so.tolerance = 0.001;
  so.relax.iterations = 5;
  so.alignedDiagonals = true;
  SnapStats a, b;
  auto snapped = snapToFeatures(*fromMesh, reference, so, &a), snappedS = snapToFeatures(*fromMesh, *surface.value(), so, &b);
  ASSERT_TRUE(snapped.ok() && snappedS.ok());
  EXPECT_EQ(snapped->positions, snappedS->positions);
  EXPECT_EQ(a.rounds, b.rounds);
  EXPECT_EQ(a.snapped, b.snapped);
}

TEST(ReferenceSurface, BadReferencesAreErrorsThatNameIt) {
  const Mesh quads = makeQuadSphere(2);
  auto r = ReferenceSurface::build(quads);  // faces of degree 4
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(r.error().message.find("the reference mesh"), std::string::npos) << r.error().message;
  Mesh nan = makeIcosphere(1);
  nan.positions[4] = std::nan("");
  EXPECT_FALSE(ReferenceSurface::build(nan).ok());
  EXPECT_FALSE(ReferenceSurface::build(std::shared_ptr<const Mesh>{}).ok());
  // Through the stages' own overloads, as before.
  auto relaxed = relaxQuadMesh(quads, quads, {}, RelaxOptions{});
  ASSERT_FALSE(relaxed.ok());
  EXPECT_NE(relaxed.error().message.find("the reference mesh"), std::string::npos) << relaxed.error().message;
}

// The orthogonality iterations (RelaxOptions::orthogonalIterations) pull corner angles towards
// 90 degrees beyond what umbrella steps reach: a grid on a trapezoid, bilinear in its indices,
// is a fixed point of the umbrella steps (the boundary held, every interior vertex already at
// its neighbours' centroid), its lines meeting at up to ~30 degrees off square; orthogonality
// steps bend them towards right angles, in the plane, without inverting a quad.
TEST(QuadOpsOrthogonalize, RightAnglesBeyondTheUmbrellaFixedPoint) {
  const int n = 12;
  Mesh grid = makeQuadGrid(n);
  for (std::size_t v = 0; v < grid.vertexCount(); ++v) grid.positions[3 * v + 1] *= 0.35 + 0.65 * grid.positions[3 * v];
  const Mesh reference = makeGridDisk(2);
  auto longer = relaxQuadMesh(grid, reference, {}, RelaxOptions{30, false, 1.0});
  RelaxOptions orthogonal{0, false, 1.0};
  orthogonal.orthogonalIterations = 60;
  auto squared = relaxQuadMesh(grid, reference, {}, orthogonal);
  ASSERT_TRUE(longer.ok() && squared.ok());
  const double start = *qualityOf(grid).angleMeanDeviationDeg;
  const double moreUmbrella = *qualityOf(*longer).angleMeanDeviationDeg;
  const QuadQuality after = qualityOf(*squared);
  std::printf("mean |angle - 90|: bilinear %.3f, 30 umbrella steps %.3f, 60 orthogonality steps %.3f\n", start, moreUmbrella, *after.angleMeanDeviationDeg);
  EXPECT_GT(moreUmbrella, 0.99 * start) << "not an umbrella fixed point: the comparison says little";
  // 0.64 x with the gradient right; 0.75 x with one corner's sign wrong (a step that still
  // lowers the energy, by less).
  EXPECT_LT(*after.angleMeanDeviationDeg, 0.7 * start);
  EXPECT_GT(*after.scaledJacobianMin, 0.0);
  EXPECT_EQ(squared->indices, grid.indices);
  const std::vector<bool> border = boundaryVertices(grid);
  for (std::size_t v = 0; v < grid.vertexCount(); ++v) {
    EXPECT_NEAR(squared->positions[3 * v + 2], 0.0, 1e-12);
    if (border[v]) EXPECT_EQ(squared->position(v), grid.position(v)) << "boundary vertex " << v << " moved";
  }
}

// Orthogonality steps on two threads give the one-thread result to the bit (the halves, then
// the seam, as the umbrella steps), keep fixed vertices where they are, and never invert a
// quad on a curved reference.
TEST(QuadOpsOrthogonalize, TwoThreadsGiveTheResultOfOneAndFixedVerticesStay) {
  Mesh quads = makeQuadSphere(5);  // 6 146 vertices
  ASSERT_GE(quads.vertexCount(), 4096u);
  for (std::size_t v = 0; v < quads.vertexCount(); ++v)
    for (int a = 0; a < 3; ++a) quads.positions[3 * v + a] *= 1 + 0.02 * std::sin(7.0 * v + 3.0 * a);
  const Mesh reference = makeIcosphere(4);
  std::vector<char> fixed(quads.vertexCount(), 0);
  for (std::size_t v = 0; v < quads.vertexCount(); v += 97) fixed[v] = 1;
  Mesh results[2];
  for (int threads : {1, 2}) {
    RelaxOptions opts{0, false, 1.0};
    opts.orthogonalIterations = 10;
    opts.threads = threads;
    auto r = relaxQuadMesh(quads, reference, fixed, opts);
    ASSERT_TRUE(r.ok()) << r.error().message;
    results[threads - 1] = std::move(*r);
  }
  std::size_t moved = 0;
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    ASSERT_EQ(results[0].position(v), results[1].position(v)) << "vertex " << v;
    if (fixed[v]) EXPECT_EQ(results[1].position(v), quads.position(v)) << "fixed vertex " << v << " moved";
    moved += results[1].position(v) != quads.position(v);
  }
  EXPECT_GT(moved, quads.vertexCount() * 9 / 10);
  EXPECT_GT(*qualityOf(results[1]).scaledJacobianMin, 0.0);
  EXPECT_LT(*qualityOf(results[1]).angleMeanDeviationDeg, *qualityOf(quads).angleMeanDeviationDeg);
}

TEST(QuadOpsOrthogonalize, OptionsAreChecked) {
  const Mesh quads = makeQuadSphere(2);
  const Mesh reference = makeIcosphere(3);
  for (int iterations : {-1, 100001}) {
    RelaxOptions o;
    o.orthogonalIterations = iterations;
    auto r = relaxQuadMesh(quads, reference, {}, o);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("orthogonality iterations"), std::string::npos) << r.error().message;
  }
  for (double weight : {-0.1, 10.5, std::nan("")}) {
    RelaxOptions o;
    o.orthogonalIterations = 1;
    o.orthogonalWeight = weight;
    auto r = relaxQuadMesh(quads, reference, {}, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("spacing weight"), std::string::npos) << r.error().message;
  }
}

// The orthogonality energy's gradient (detail::cornerCosineEnergy) against central differences,
// on random stars of 3 to 6 quads: each of the three corner terms has its own sign pattern, and
// a wrong sign still gives a descent direction often enough to pass the tests above.
TEST(QuadOpsOrthogonalize, CornerEnergyGradientMatchesDifferences) {
  unsigned state = 5u;
  for (int trial = 0; trial < 40; ++trial) {
    const int quads = 3 + trial % 4;
    std::vector<detail::StarQuad> star;
    for (int i = 0; i < quads; ++i) {
      detail::StarQuad s;
      const double t = 2 * 3.14159265358979323846 * i / quads;
      s.a = {std::cos(t) + 0.3 * jitter(state), std::sin(t) + 0.3 * jitter(state), 0.2 * jitter(state)};
      s.o = {1.4 * std::cos(t + 1.0) + 0.3 * jitter(state), 1.4 * std::sin(t + 1.0) + 0.3 * jitter(state), 0.2 * jitter(state)};
      s.b = {std::cos(t + 2.0) + 0.3 * jitter(state), std::sin(t + 2.0) + 0.3 * jitter(state), 0.2 * jitter(state)};
      for (int k = 0; k < 3; ++k) s.ao[k] = s.o[k] - s.a[k], s.ob[k] = s.b[k] - s.o[k];
      s.iao = 1 / norm(s.ao);
      s.iob = 1 / norm(s.ob);
      star.push_back(s);
    }
    const Vec3 p{0.1 * jitter(state), 0.1 * jitter(state), 0.1 * jitter(state)};
    Vec3 g{};
    const double e = detail::cornerCosineEnergy(star, p, &g);
    ASSERT_TRUE(std::isfinite(e));
    EXPECT_EQ(detail::cornerCosineEnergy(star, p, nullptr), e);
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      Vec3 up = p, down = p;
      up[k] += h;
      down[k] -= h;
      const double numeric = (detail::cornerCosineEnergy(star, up, nullptr) - detail::cornerCosineEnergy(star, down, nullptr)) / (2 * h);
      EXPECT_NEAR(g[k], numeric, 1e-6 * (1 + std::abs(numeric))) << "trial " << trial << ", coordinate " << k;
    }
  }
  // On a corner: infinite, so the step is refused.
  std::vector<detail::StarQuad> one(1);
  one[0].a = {1, 0, 0};
  one[0].o = {1, 1, 0};
  one[0].b = {0, 1, 0};
  one[0].ao = {0, 1, 0};
  one[0].ob = {-1, 0, 0};
  one[0].iao = one[0].iob = 1;
  EXPECT_TRUE(std::isinf(detail::cornerCosineEnergy(one, Vec3{1, 0, 0}, nullptr)));
  EXPECT_NEAR(detail::cornerCosineEnergy(one, Vec3{0, 0, 0}, nullptr), 0.0, 1e-15);  // a unit square
}
