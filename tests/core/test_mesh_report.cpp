// MeshReport on generated meshes of known topology, and the checkSurface gate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_report.hpp"

using namespace eigenquad;

namespace {

MeshReport reportOf(const Mesh& m) {
  auto r = analyzeMesh(m);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : MeshReport{};
}

void expectClosedSurface(const MeshReport& r, long genus) {
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.boundaryLoops, 0u);
  EXPECT_EQ(r.eulerCharacteristic, 2 - 2 * genus);
  EXPECT_EQ(r.genus, genus);
  EXPECT_TRUE(r.closed());
  EXPECT_TRUE(r.manifold());
  EXPECT_TRUE(r.oriented);
  EXPECT_TRUE(r.orientable);
  EXPECT_EQ(r.degenerateFaces, 0u);
  EXPECT_EQ(r.duplicateFaces, 0u);
  EXPECT_TRUE(checkSurface(r, {}).ok());
}

// Möbius strip: a band of n quads whose ends are glued with a half twist.
Mesh makeMoebius(int n) {
  Mesh m;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * pi * i / n;
    for (int s = -1; s <= 1; s += 2) {
      const double w = 0.3 * s;
      m.positions.insert(m.positions.end(), {(1 + w * std::cos(t / 2)) * std::cos(t), (1 + w * std::cos(t / 2)) * std::sin(t),
                                             w * std::sin(t / 2)});
    }
  }
  for (int i = 0; i < n; ++i) {
    int a = 2 * i, b = 2 * i + 1;
    int c = 2 * ((i + 1) % n), d = 2 * ((i + 1) % n) + 1;
    if (i == n - 1) std::swap(c, d);  // the half twist
    m.indices.insert(m.indices.end(), {a, c, d, a, d, b});
  }
  return m;
}

}  // namespace

TEST(MeshReport, IcosphereIsGenusZero) {
  const Mesh m = makeIcosphere(3);
  const MeshReport r = reportOf(m);
  EXPECT_EQ(r.vertices, 642u);
  EXPECT_EQ(r.faces, 1280u);
  EXPECT_EQ(r.edges, 1920u);
  expectClosedSurface(r, 0);
  // An inscribed polyhedron: slightly less than 4 pi, within 1 % at this resolution.
  EXPECT_LT(r.surfaceArea, 4 * 3.14159265358979);
  EXPECT_GT(r.surfaceArea, 0.99 * 4 * 3.14159265358979);
  EXPECT_NEAR(r.bboxDiagonal, std::sqrt(12.0), 1e-9);
}

TEST(MeshReport, BoundingBoxCountsOnlyReferencedFiniteVertices) {
  Mesh m = makeIcosphere(2);  // the box [-1, 1]^3
  const auto nan = static_cast<int32_t>(m.vertexCount() + 1);
  m.positions.insert(m.positions.end(), {50.0, 50.0, 50.0});  // unreferenced
  m.positions.insert(m.positions.end(), {std::nan(""), 0.0, 0.0});
  m.indices.insert(m.indices.end(), {0, 1, nan});  // referenced, not finite
  const BoundingBox box = boundingBox(m);
  EXPECT_NEAR(box.diagonal, std::sqrt(12.0), 1e-9);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(box.min[c], -1.0, 1e-9);
    EXPECT_NEAR(box.max[c], 1.0, 1e-9);
  }
  EXPECT_EQ(boundingBox(Mesh{}).diagonal, 0.0);
}

TEST(MeshReport, TorusIsGenusOne) {
  const MeshReport r = reportOf(makeTorus(24, 12));
  EXPECT_EQ(r.vertices, 288u);
  EXPECT_EQ(r.edges, 3u * 288u);
  expectClosedSurface(r, 1);
}

TEST(MeshReport, GenusSurfaces) {
  for (int g = 0; g <= 3; ++g) {
    SCOPED_TRACE("genus " + std::to_string(g));
    expectClosedSurface(reportOf(makeGenusSurface(g, 3, 2)), g);
  }
}

TEST(MeshReport, DiskHasOneBoundaryLoop) {
  const MeshReport r = reportOf(makeGridDisk(8));
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.boundaryLoops, 1u);
  EXPECT_EQ(r.boundaryEdges, 32u);
  EXPECT_EQ(r.eulerCharacteristic, 1);
  EXPECT_EQ(r.genus, 0);
  EXPECT_TRUE(r.oriented);
  EXPECT_FALSE(r.closed());
  const Status st = checkSurface(r, {});
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::NotClosed);
  EXPECT_NE(st.error().message.find("1 boundary loop"), std::string::npos) << st.error().message;
  SurfaceRequirements open;
  open.closed = false;
  EXPECT_TRUE(checkSurface(r, open).ok());
}

TEST(MeshReport, TwoComponentsAreCountedSeparately) {
  const Mesh m = concatenate(makeTorus(12, 6), makeIcosphere(1), 4.0);
  const MeshReport r = reportOf(m);
  ASSERT_EQ(r.components, 2u);
  EXPECT_EQ(r.perComponent[0].genus, 1);
  EXPECT_EQ(r.perComponent[1].genus, 0);
  EXPECT_EQ(r.perComponent[0].vertices, 72u);
  EXPECT_EQ(r.perComponent[1].vertices, 42u);
  EXPECT_EQ(r.perComponent[1].eulerCharacteristic, 2);
  EXPECT_EQ(r.eulerCharacteristic, 2);
  EXPECT_EQ(r.genus, 1);
  SurfaceRequirements one;
  one.singleComponent = true;
  const Status st = checkSurface(r, one);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("2 components"), std::string::npos);
}

TEST(MeshReport, BowTieIsANonManifoldVertex) {
  const MeshReport r = reportOf(makeBowTie());
  EXPECT_EQ(r.nonManifoldVertices, 1u);
  EXPECT_EQ(r.nonManifoldEdges, 0u);
  ASSERT_EQ(r.nonManifoldVertexSamples.size(), 1u);
  EXPECT_EQ(r.nonManifoldVertexSamples[0], 0);
  EXPECT_FALSE(r.manifold());
  const Status st = checkSurface(r, {});
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::NonManifold);
  EXPECT_NE(st.error().message.find("vertex 0"), std::string::npos) << st.error().message;
}

TEST(MeshReport, FinIsANonManifoldEdge) {
  const MeshReport r = reportOf(makeFin());
  EXPECT_EQ(r.nonManifoldEdges, 1u);
  ASSERT_EQ(r.nonManifoldEdgeSamples.size(), 1u);
  EXPECT_EQ(r.nonManifoldEdgeSamples[0][0], 0);
  EXPECT_EQ(r.nonManifoldEdgeSamples[0][1], 1);
  const Status st = checkSurface(r, {});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("vertices 0-1"), std::string::npos) << st.error().message;
}

TEST(MeshReport, FlippedFaceIsInconsistentButOrientable) {
  Mesh m = makeIcosphere(1);
  std::swap(m.indices[3 * 7 + 1], m.indices[3 * 7 + 2]);
  const MeshReport r = reportOf(m);
  EXPECT_FALSE(r.oriented);
  EXPECT_TRUE(r.orientable);
  EXPECT_EQ(r.inconsistentEdges, 3u);
  EXPECT_EQ(r.genus, 0);
  const Status st = checkSurface(r, {});
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::NotOriented);
}

TEST(MeshReport, MoebiusStripIsNonOrientable) {
  const MeshReport r = reportOf(makeMoebius(12));
  EXPECT_FALSE(r.orientable);
  EXPECT_FALSE(r.oriented);
  EXPECT_EQ(r.boundaryLoops, 1u);
  EXPECT_EQ(r.eulerCharacteristic, 0);
  EXPECT_EQ(r.genus, 1);  // non-orientable genus: 2 - 0 - 1
}

TEST(MeshReport, DegenerateDuplicateAndUnreferenced) {
  Mesh m = makeIcosphere(1);
  const auto n = static_cast<int32_t>(m.vertexCount());
  // A zero-area sliver on three collinear new points, a face with a repeated index,
  // a duplicate of face 0 (reversed), and one vertex no face uses.
  m.positions.insert(m.positions.end(), {5, 0, 0, 6, 0, 0, 7, 0, 0, 9, 9, 9});
  m.indices.insert(m.indices.end(), {n, n + 1, n + 2, 0, 0, 1, m.indices[2], m.indices[1], m.indices[0]});
  const MeshReport r = reportOf(m);
  EXPECT_EQ(r.degenerateFaces, 2u);
  EXPECT_EQ(r.duplicateFaces, 1u);
  EXPECT_EQ(r.unreferencedVertices, 1u);
  EXPECT_EQ(r.components, 2u);
  SurfaceRequirements strict;
  strict.manifold = false;
  strict.closed = false;
  strict.oriented = false;
  strict.noDegenerateFaces = true;
  const Status st = checkSurface(r, strict);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("2 degenerate"), std::string::npos) << st.error().message;
}

TEST(MeshReport, RejectsIndicesOutOfRange) {
  Mesh m = makeIcosphere(0);
  m.indices[5] = 99;
  auto r = analyzeMesh(m);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::IndexOutOfRange);
  EXPECT_NE(r.error().message.find("face 1"), std::string::npos) << r.error().message;
}

TEST(MeshReport, QuadMeshesAreSupported) {
  // A cube made of 6 quads.
  Mesh m;
  m.degree = 4;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  m.indices = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  const MeshReport r = reportOf(m);
  EXPECT_EQ(r.edges, 12u);
  expectClosedSurface(r, 0);
  EXPECT_NEAR(r.surfaceArea, 6.0, 1e-12);
}

TEST(MeshReport, JsonHasTheDocumentedKeys) {
  const auto j = nlohmann::json::parse(reportToJson(reportOf(makeTorus(8, 5))));
  for (const char* key : {"vertices", "faces", "edges", "components", "boundary_loops", "euler_characteristic", "genus",
                          "non_manifold_edges", "non_manifold_vertices", "degenerate_faces", "oriented", "duplicate_faces",
                          "unreferenced_vertices", "bbox_min", "bbox_max", "per_component"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["genus"].get<int>(), 1);
  EXPECT_EQ(j["vertices"].get<int>(), 40);
}

TEST(MeshReport, EmptyMeshIsRejectedByTheGate) {
  const MeshReport r = reportOf(Mesh{});
  EXPECT_EQ(r.faces, 0u);
  const Status st = checkSurface(r, {});
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().code, ErrorCode::Empty);
}

// Clean-up before remeshing (issue 7): repeats of a face and faces with a repeated vertex go,
// the first copy stays, vertices keep their indices.
TEST(MeshReport, RepeatedFacesAreRemovedAndCounted) {
  const Mesh torus = makeTorus(12, 8);
  Mesh m = torus;
  const std::size_t nf = torus.faceCount();
  m.indices.insert(m.indices.end(), {torus.corner(5, 2), torus.corner(5, 1), torus.corner(5, 0)});  // face 5 reversed
  m.indices.insert(m.indices.end(), {torus.corner(7, 0), torus.corner(7, 1), torus.corner(7, 2)});  // face 7 again
  m.indices.insert(m.indices.end(), {3, 3, 4});                                                      // no triangle
  const MeshReport before = analyzeMesh(m).value();
  EXPECT_FALSE(before.manifold());
  EXPECT_EQ(before.duplicateFaces, 2u);
  FaceCleanup c;
  const Mesh clean = removeRepeatedFaces(m, c);
  EXPECT_EQ(c.duplicateFaces, 2u);
  EXPECT_EQ(c.repeatedIndexFaces, 1u);
  EXPECT_EQ(c.removed(), 3u);
  ASSERT_EQ(c.samples.size(), 3u);
  std::vector<int> samples = c.samples;
  std::sort(samples.begin(), samples.end());
  EXPECT_EQ(samples, (std::vector<int>{static_cast<int>(nf), static_cast<int>(nf + 1), static_cast<int>(nf + 2)}));
  EXPECT_EQ(clean.indices, torus.indices);  // the originals kept, in order
  EXPECT_EQ(clean.positions, torus.positions);
  const MeshReport after = analyzeMesh(clean).value();
  EXPECT_TRUE(after.manifold());
  EXPECT_TRUE(after.closed());
  EXPECT_EQ(after.genus, 1);
  FaceCleanup none;
  EXPECT_EQ(removeRepeatedFaces(torus, none).indices, torus.indices);
  EXPECT_EQ(none.removed(), 0u);
}
