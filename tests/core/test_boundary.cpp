// Open surfaces (issue 7, boundary.hpp): boundary loops, caps, and the whole method on
// generated surfaces with holes. The output must be a valid pure-quad mesh with exactly the
// input's boundary loops and Euler characteristic, every new boundary vertex on the input's
// boundary polylines, the corners of the input's boundary kept.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "../../core/src/detail/triangle_grid.hpp"
#include "eigenquad/boundary.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/remesh.hpp"
#include "quad_meshes.hpp"

using namespace eigenquad;
using eigenquad::testing::sameFacesUpToRotation;

namespace {

// The faces of `m` whose centroid lies farther than `radius` from every point in `centres`.
Mesh withHoles(const Mesh& m, const std::vector<std::array<double, 3>>& centres, double radius) {
  Mesh out;
  out.positions = m.positions;
  for (std::size_t f = 0; f < m.faceCount(); ++f) {
    std::array<double, 3> c{0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[a] += m.position(m.corner(f, k))[a] / 3;
    bool cut = false;
    for (const auto& p : centres) cut |= detail::dist2(c, p) < radius * radius;
    if (!cut)
      for (int k = 0; k < 3; ++k) out.indices.push_back(m.corner(f, k));
  }
  return splitComponents(out).at(0);  // drops the unreferenced vertices
}

// An open tube of radius 1 and height 2 (two boundary loops, Euler characteristic 0).
Mesh makeTube(int around, int along) {
  Mesh m;
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i < around; ++i) {
      const double t = 2 * 3.14159265358979323846 * i / around;
      m.positions.insert(m.positions.end(), {std::cos(t), std::sin(t), 2.0 * j / along});
    }
  auto id = [&](int i, int j) { return static_cast<int32_t>(j * around + (i % around)); };
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

struct OpenSurface {
  const char* name;
  Mesh mesh;
  std::size_t loops;
  long chi;
};

std::vector<OpenSurface> openSurfaces() {
  return {{"square", makeGridDisk(40), 1, 1},
          {"tube", makeTube(48, 32), 2, 0},
          {"sphere with 3 holes", withHoles(makeIcosphere(5), {{{1, 0, 0}}, {{0, 1, 0}}, {{0, 0, -1}}}, 0.35), 3, -1},
          {"torus with a hole", withHoles(makeTorus(160, 64), {{{1.4, 0, 0}}}, 0.3), 1, -1}};
}

// Distance from p to the nearest boundary edge of `m`.
double distanceToBoundary(const Mesh& m, const std::vector<std::vector<int32_t>>& loops, const std::array<double, 3>& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& loop : loops)
    for (std::size_t i = 0; i < loop.size(); ++i)
      best = std::min(best, std::sqrt(detail::dist2(p, detail::closestOnSegment(p, m.position(loop[i]), m.position(loop[(i + 1) % loop.size()])))));
  return best;
}

double loopLength(const Mesh& m, const std::vector<int32_t>& loop) {
  double s = 0;
  for (std::size_t i = 0; i < loop.size(); ++i) s += std::sqrt(detail::dist2(m.position(loop[i]), m.position(loop[(i + 1) % loop.size()])));
  return s;
}

// Boundary loops of a quad mesh (each edge used once), as vertex cycles.
std::vector<std::vector<int32_t>> quadBoundaryLoops(const Mesh& q) {
  Mesh tri;  // a fan of each quad keeps every boundary edge of the quad mesh (the diagonals are interior)
  tri.positions = q.positions;
  for (std::size_t f = 0; f < q.faceCount(); ++f) {
    tri.indices.insert(tri.indices.end(), {q.corner(f, 0), q.corner(f, 1), q.corner(f, 2)});
    tri.indices.insert(tri.indices.end(), {q.corner(f, 0), q.corner(f, 2), q.corner(f, 3)});
  }
  return boundaryLoops(tri).value();
}

}  // namespace

TEST(Boundary, LoopsFollowTheFacesAndCapsCloseThem) {
  for (const OpenSurface& s : openSurfaces()) {
    auto loops = boundaryLoops(s.mesh);
    ASSERT_TRUE(loops.ok()) << s.name << ": " << loops.error().message;
    ASSERT_EQ(loops->size(), s.loops) << s.name;
    // Each boundary half-edge a -> b is used by a face in that direction.
    for (const auto& loop : *loops) {
      ASSERT_GE(loop.size(), 3u) << s.name;
      const int32_t a = loop[0], b = loop[1];
      bool found = false;
      for (std::size_t f = 0; f < s.mesh.faceCount() && !found; ++f)
        for (int k = 0; k < 3; ++k) found |= s.mesh.corner(f, k) == a && s.mesh.corner(f, (k + 1) % 3) == b;
      EXPECT_TRUE(found) << s.name;
    }
    auto capped = capBoundaries(s.mesh);
    ASSERT_TRUE(capped.ok()) << s.name << ": " << capped.error().message;
    const MeshReport in = analyzeMesh(s.mesh).value(), out = analyzeMesh(capped->mesh).value();
    EXPECT_EQ(in.eulerCharacteristic, s.chi) << s.name;
    EXPECT_TRUE(out.closed()) << s.name;
    EXPECT_TRUE(out.manifold()) << s.name;
    EXPECT_TRUE(out.oriented) << s.name;
    EXPECT_EQ(out.eulerCharacteristic, s.chi + static_cast<long>(s.loops)) << s.name;  // one disk per hole
    EXPECT_EQ(out.degenerateFaces, 0u) << s.name;
    EXPECT_EQ(capped->inputFaces, s.mesh.faceCount());
    ASSERT_EQ(capped->faceLoop.size(), capped->mesh.faceCount());
    for (std::size_t f = 0; f < capped->mesh.faceCount(); ++f) EXPECT_EQ(capped->faceLoop[f] < 0, f < s.mesh.faceCount()) << s.name;
    EXPECT_TRUE(std::equal(s.mesh.indices.begin(), s.mesh.indices.end(), capped->mesh.indices.begin())) << s.name;
  }
  // A closed mesh has no loops and is returned as it is.
  auto closed = capBoundaries(makeIcosphere(2));
  ASSERT_TRUE(closed.ok());
  EXPECT_TRUE(closed->loops.empty());
  EXPECT_EQ(closed->mesh.faceCount(), makeIcosphere(2).faceCount());
}

TEST(Boundary, ABowTieBoundaryVertexIsNamed) {
  // Two triangles meeting at vertex 0 only: vertex 0 starts two boundary edges.
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0};
  m.indices = {0, 1, 2, 0, 3, 4};
  auto loops = boundaryLoops(m);
  ASSERT_FALSE(loops.ok());
  EXPECT_EQ(loops.error().code, ErrorCode::NonManifold);
  EXPECT_NE(loops.error().message.find("vertex 0"), std::string::npos) << loops.error().message;
}

TEST(Boundary, OpenSurfacesGiveValidQuadMeshesWithTheirBoundaries) {
  for (const OpenSurface& s : openSurfaces()) {
    ComponentsOptions o;
    o.target.targetQuads = 1500;
    o.target.lastField = 30;
    auto r = remeshComponents(s.mesh, o);
    ASSERT_TRUE(r.ok()) << s.name << ": " << r.error().message;
    const QuadQuality& q = r->quality;
    EXPECT_TRUE(r->valid) << s.name << ": min scaled Jacobian " << q.scaledJacobianMin.value_or(-1);
    EXPECT_TRUE(q.pureQuad) << s.name;
    EXPECT_FALSE(q.closed) << s.name;
    EXPECT_TRUE(q.manifold) << s.name;
    EXPECT_TRUE(q.oriented) << s.name;
    EXPECT_EQ(q.boundaryLoops, s.loops) << s.name;
    EXPECT_EQ(q.eulerCharacteristic, s.chi) << s.name;
    EXPECT_EQ(q.valence2Vertices, 0u) << s.name;
    EXPECT_GT(q.scaledJacobianMin.value_or(-1), 0) << s.name;
    EXPECT_LT(q.hausdorff.value_or(1), 0.02) << s.name;
    EXPECT_GT(q.faces, 600u) << s.name;
    ASSERT_EQ(r->components.size(), 1u);
    EXPECT_EQ(r->components[0].boundaryLoops, s.loops);

    // Every output boundary vertex lies on the input's boundary, and every input boundary
    // vertex is within one output boundary edge of the output's boundary (the ring's chords
    // cut off at most the input's zigzag between two of its points).
    const auto inLoops = boundaryLoops(s.mesh).value();
    const auto outLoops = quadBoundaryLoops(r->mesh);
    ASSERT_EQ(outLoops.size(), s.loops) << s.name;
    const MeshReport in = analyzeMesh(s.mesh).value();
    double outLength = 0;
    std::size_t outEdges = 0;
    for (const auto& l : outLoops) {
      outLength += loopLength(r->mesh, l);
      outEdges += l.size();
      for (int32_t v : l) EXPECT_LT(distanceToBoundary(s.mesh, inLoops, r->mesh.position(v)), 1e-9 * in.bboxDiagonal) << s.name;
    }
    const double spacing = outLength / static_cast<double>(outEdges);
    double worst = 0;
    for (const auto& l : inLoops)
      for (int32_t v : l) worst = std::max(worst, distanceToBoundary(r->mesh, outLoops, s.mesh.position(v)));
    EXPECT_LT(worst, spacing) << s.name;
  }
}

// Fitting an open surface happens after reopening, against the open input: the same quads, the
// boundary vertices exactly where they were (on the input's loops), the input closer.
TEST(Boundary, FittingAnOpenSurfaceKeepsItsBoundary) {
  const OpenSurface s = openSurfaces()[1];  // the tube: curved, two loops
  ComponentsOptions o;
  o.target.targetQuads = 1500;
  o.target.lastField = 30;
  auto plain = remeshComponents(s.mesh, o);
  ASSERT_TRUE(plain.ok()) << s.name << ": " << plain.error().message;
  o.params.fit = 3;
  auto fitted = remeshComponents(s.mesh, o);
  ASSERT_TRUE(fitted.ok()) << s.name << ": " << fitted.error().message;
  EXPECT_TRUE(fitted->valid) << s.name;
  ASSERT_TRUE(sameFacesUpToRotation(fitted->mesh, plain->mesh)) << s.name;
  ASSERT_EQ(fitted->components.size(), 1u);
  EXPECT_GE(fitted->components[0].fitted.rounds, 1);  // a round that brings the quads no closer ends the fit
  EXPECT_LE(fitted->components[0].fitted.rounds, 3);
  EXPECT_EQ(plain->components[0].fitted.rounds, 0);
  EXPECT_EQ(fitted->quality.boundaryLoops, s.loops);
  int moved = 0;
  for (const auto& loop : quadBoundaryLoops(plain->mesh))
    for (int32_t v : loop) EXPECT_EQ(fitted->mesh.position(v), plain->mesh.position(v)) << s.name << ": boundary vertex " << v;
  for (std::size_t v = 0; v < plain->mesh.vertexCount(); ++v) moved += fitted->mesh.position(v) != plain->mesh.position(v);
  EXPECT_GT(moved, 0);
  EXPECT_LT(*fitted->quality.inputToOutputMax, *plain->quality.inputToOutputMax)
      << s.name << ": " << *plain->quality.inputToOutputMax << " -> " << *fitted->quality.inputToOutputMax;
}

TEST(Boundary, CornersOfTheBoundaryStayCorners) {
  ComponentsOptions o;
  o.target.targetQuads = 1000;
  o.target.lastField = 30;
  const Mesh square = makeGridDisk(30);
  auto r = remeshComponents(square, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (const std::array<double, 3>& corner : {std::array<double, 3>{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}) {
    double best = 1;
    for (std::size_t v = 0; v < r->mesh.vertexCount(); ++v) best = std::min(best, std::sqrt(detail::dist2(r->mesh.position(v), corner)));
    EXPECT_LT(best, 1e-12) << "corner " << corner[0] << " " << corner[1];
  }
}

// The open meshes of the shared set (skipped when ../shared is absent or under the sanitizers).
TEST(Boundary, SharedOpenMeshesAtTwoTargets) {
#ifdef EQ_SANITIZED
  GTEST_SKIP() << "the shared-mesh sweeps are skipped under the sanitizers";
#endif
  const std::filesystem::path dir = EQ_SHARED_MESHES;
  if (!std::filesystem::exists(dir / "holes.off")) GTEST_SKIP() << "no shared meshes at " << dir;
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    auto read = readMeshFile(entry.path().string());
    if (!read) continue;
    const MeshReport report = analyzeMesh(read->mesh).value();
    if (report.closed() || report.components != 1) continue;
    for (long target : {2000L, 10000L}) {
      const std::string name = entry.path().filename().string() + " at " + std::to_string(target);
      ComponentsOptions o;
      o.target.targetQuads = target;
      auto r = remeshComponents(read->mesh, o);
      ASSERT_TRUE(r.ok()) << name << ": " << r.error().message;
      EXPECT_TRUE(r->valid) << name << ": min scaled Jacobian " << r->quality.scaledJacobianMin.value_or(-1);
      EXPECT_EQ(r->quality.boundaryLoops, report.boundaryLoops) << name;
      EXPECT_EQ(r->quality.eulerCharacteristic, report.eulerCharacteristic) << name;
    }
    ++checked;
  }
  EXPECT_GE(checked, 2) << "expected holes.off and mushroom.off";
}
