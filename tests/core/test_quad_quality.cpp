// measureQuadMesh on quad meshes of known shape: cube, torus grid, flat grid, a dart, and
// distances against a triangulated torus and a scaled copy of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>

#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/reference_surface.hpp"
#include "quad_meshes.hpp"

using namespace eigenquad;
using eigenquad::testing::makeQuadGrid;

namespace {

QuadQuality qualityOf(const Mesh& m, const Mesh* reference = nullptr) {
  auto r = measureQuadMesh(m, reference);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : QuadQuality{};
}

// Unit cube, vertex x + 2y + 4z at (x, y, z), faces counter-clockwise seen from outside.
Mesh makeQuadCube() {
  Mesh m;
  m.degree = 4;
  for (int v = 0; v < 8; ++v) m.positions.insert(m.positions.end(), {double(v & 1), double((v >> 1) & 1), double((v >> 2) & 1)});
  m.indices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  return m;
}

// The makeTorus vertices joined as nu x nv quads (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1).
Mesh makeQuadTorus(int nu, int nv) {
  Mesh m = makeTorus(nu, nv);
  m.degree = 4;
  m.indices.clear();
  auto id = [&](int i, int j) { return static_cast<int32_t>((i % nu) * nv + j % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
  return m;
}

// The makeTorus triangles scaled by s about the centre, and the Hausdorff distance of
// makeQuadTorus (same nu x nv) from them as a fraction of their bounding-box diagonal: scaling
// moves a point p by (s-1) p, whose normal part (s-1) (R cos v + r) is largest on the outer
// equator, (s-1)(R + r) with R = 1, r = 0.4.
struct ScaledTorus {
  Mesh tris;
  double diag = 0;
  double hausdorff = 0;
};
ScaledTorus scaledTorus(int nu, int nv, double s) {
  ScaledTorus t{makeTorus(nu, nv)};
  for (double& x : t.tris.positions) x *= s;
  t.diag = analyzeMesh(t.tris)->bboxDiagonal;
  t.hausdorff = (s - 1) * 1.4 / t.diag;
  return t;
}

}  // namespace

TEST(QuadQuality, CubeIsPerfectButHasEightValenceThreeVertices) {
  const QuadQuality q = qualityOf(makeQuadCube());
  EXPECT_EQ(q.faces, 6u);
  EXPECT_TRUE(q.pureQuad);
  EXPECT_TRUE(q.closed);
  EXPECT_TRUE(q.manifold);
  EXPECT_TRUE(q.oriented);
  EXPECT_EQ(q.genus, 0);
  EXPECT_EQ(q.valenceHistogram, (std::map<int, std::size_t>{{3, 8}}));
  EXPECT_EQ(q.irregularVertices, 8u);
  EXPECT_EQ(q.valence2Vertices, 0u);
  EXPECT_EQ(q.boundaryVertices, 0u);
  ASSERT_TRUE(q.angleMinDeg && q.angleMaxDeg && q.angleMeanDeviationDeg);
  EXPECT_NEAR(*q.angleMinDeg, 90.0, 1e-12);
  EXPECT_NEAR(*q.angleMaxDeg, 90.0, 1e-12);
  EXPECT_NEAR(*q.angleMeanDeviationDeg, 0.0, 1e-12);
  ASSERT_TRUE(q.scaledJacobianMin && q.scaledJacobianBelow03);
  EXPECT_NEAR(*q.scaledJacobianMin, 1.0, 1e-12);
  EXPECT_EQ(*q.scaledJacobianBelow03, 0.0);
  EXPECT_NEAR(q.edgeLengthVariation, 0.0, 1e-12);
  EXPECT_FALSE(q.hausdorff);
  EXPECT_FALSE(q.rms);
}

TEST(QuadQuality, SelfCrossingQuadIsBad) {
  Mesh m = makeQuadCube();
  // Swapping two corners of face 0 makes a bow-tie: its corner normals cancel, so no corner
  // has a positive scaled Jacobian.
  std::swap(m.indices[1], m.indices[2]);
  const QuadQuality q = qualityOf(m);
  ASSERT_TRUE(q.scaledJacobianMin);
  EXPECT_LE(*q.scaledJacobianMin, 0.0);  // folded, so the mesh is not valid
  EXPECT_GT(*q.scaledJacobianBelow03, 0.0);
}

// A symmetric planar bowtie: the average of its corner normals is zero, which would call it
// flat (0); its principal axes are parallel, so every corner counts as folded (-1).
TEST(QuadQuality, SymmetricBowtieIsFolded) {
  Mesh m = makeQuadGrid(2);
  // Quad 0 is (0,0) (0.5,0) (0.5,0.5) (0,0.5); reorder its corners into a bowtie.
  const int32_t a = m.indices[0], b = m.indices[1], c = m.indices[2], d = m.indices[3];
  m.indices[0] = a;
  m.indices[1] = c;
  m.indices[2] = b;
  m.indices[3] = d;  // (0,0) (0.5,0.5) (0.5,0) (0,0.5): its diagonals are the square's sides
  const QuadQuality q = qualityOf(m);
  ASSERT_TRUE(q.scaledJacobianMin);
  EXPECT_DOUBLE_EQ(*q.scaledJacobianMin, -1.0);
}

TEST(QuadQuality, TorusGridIsRegularGenusOne) {
  const int nu = 24, nv = 12;
  const QuadQuality q = qualityOf(makeQuadTorus(nu, nv));
  EXPECT_EQ(q.faces, std::size_t(nu * nv));
  EXPECT_TRUE(q.pureQuad);
  EXPECT_TRUE(q.closed);
  EXPECT_TRUE(q.manifold);
  EXPECT_TRUE(q.oriented);
  EXPECT_EQ(q.genus, 1);
  EXPECT_EQ(q.irregularVertices, 0u);
  EXPECT_EQ(q.valence2Vertices, 0u);
  EXPECT_EQ(q.valenceHistogram, (std::map<int, std::size_t>{{4, std::size_t(nu * nv)}}));
  // Isosceles trapezoids: convex, corner angles close to but not exactly 90.
  EXPECT_GT(*q.scaledJacobianMin, 0.9);
  EXPECT_LE(*q.scaledJacobianMin, 1.0);
  EXPECT_GT(*q.angleMeanDeviationDeg, 0.0);
  EXPECT_LT(*q.angleMeanDeviationDeg, 10.0);
  EXPECT_GT(q.edgeLengthVariation, 0.0);  // outer edges are longer than inner ones
}

TEST(QuadQuality, FlatGridBoundaryRule) {
  const int n = 5;
  const QuadQuality q = qualityOf(makeQuadGrid(n));
  EXPECT_EQ(q.faces, std::size_t(n * n));
  EXPECT_FALSE(q.closed);
  EXPECT_TRUE(q.manifold);
  EXPECT_TRUE(q.oriented);
  EXPECT_EQ(q.genus, 0);
  EXPECT_EQ(q.valenceHistogram,
            (std::map<int, std::size_t>{{2, 4}, {3, std::size_t(4 * (n - 1))}, {4, std::size_t((n - 1) * (n - 1))}}));
  EXPECT_EQ(q.boundaryVertices, std::size_t(4 * n));
  EXPECT_EQ(q.valence2Vertices, 4u);
  // Boundary vertices are regular at valence 3, so only the 4 corners are irregular.
  EXPECT_EQ(q.irregularVertices, 4u);
  EXPECT_DOUBLE_EQ(*q.angleMinDeg, 90.0);
  EXPECT_DOUBLE_EQ(*q.angleMaxDeg, 90.0);
  EXPECT_DOUBLE_EQ(*q.angleMeanDeviationDeg, 0.0);
  EXPECT_DOUBLE_EQ(*q.scaledJacobianMin, 1.0);
  EXPECT_NEAR(q.edgeLengthVariation, 0.0, 1e-12);
}

TEST(QuadQuality, NonConvexQuadHasNegativeScaledJacobian) {
  const int n = 3;
  Mesh m = makeQuadGrid(n);
  // Pull interior vertex (1,1) inside the triangle of quad (0,0)'s other three corners: a dart.
  const int v = 1 * (n + 1) + 1;
  m.positions[3 * v] = 0.05;
  m.positions[3 * v + 1] = 0.05;
  const QuadQuality q = qualityOf(m);
  ASSERT_TRUE(q.scaledJacobianMin);
  EXPECT_LT(*q.scaledJacobianMin, 0.0);
  EXPECT_GE(*q.scaledJacobianBelow03, 1.0 / (n * n));
  EXPECT_LT(*q.scaledJacobianBelow03, 1.0);
  // Unperturbed, the same grid is perfect: the test above is not vacuous.
  EXPECT_DOUBLE_EQ(*qualityOf(makeQuadGrid(n)).scaledJacobianMin, 1.0);
}

TEST(QuadQuality, DistanceToItsOwnTriangulationIsZero) {
  const int nu = 32, nv = 16;
  const Mesh quads = makeQuadTorus(nu, nv);
  const Mesh tris = makeTorus(nu, nv);
  const QuadQuality q = qualityOf(quads, &tris);
  ASSERT_TRUE(q.hausdorff && q.rms);
  EXPECT_LT(*q.hausdorff, 1e-12);
  EXPECT_LT(*q.rms, 1e-12);
}

TEST(QuadQuality, DistanceToScaledCopyIsTheOffset) {
  const int nu = 32, nv = 16;
  const double s = 1.01;
  const Mesh quads = makeQuadTorus(nu, nv);
  const ScaledTorus torus = scaledTorus(nu, nv, s);
  const QuadQuality q = qualityOf(quads, &torus.tris);
  ASSERT_TRUE(q.hausdorff && q.rms);
  EXPECT_NEAR(*q.hausdorff, torus.hausdorff, 0.05 * torus.hausdorff);
  // RMS over the surface, whose area element is (1 + 0.4 cos v) du dv:
  // (s-1) sqrt(mean (cos v + 0.4)^2 (1 + 0.4 cos v)) = (s-1) sqrt(0.5 + 0.16 + 0.32 * 0.5).
  const double expectedRms = (s - 1) * std::sqrt(0.82) / torus.diag;
  EXPECT_NEAR(*q.rms, expectedRms, 0.10 * expectedRms);
}

namespace {
using Vec3 = std::array<double, 3>;

// Distance from p to the torus of radii 1 and 0.4 about the z axis (makeTorus's surface).
double torusDistance(const Vec3& p) {
  const double rho = std::hypot(p[0], p[1]);
  return std::abs(std::hypot(rho - 1.0, p[2]) - 0.4);
}

struct DenseDistance {
  double surface = 0;   // over 40 x 40 barycentric samples of every triangle
  double vertices = 0;  // over the corners alone
};
// The farthest points of a mesh's faces (split as the report splits them: fanned from corner 0)
// from the torus.
DenseDistance denseTorusDistance(const Mesh& m) {
  DenseDistance out;
  const int n = 40;
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 1; k + 1 < m.degree; ++k) {
      const Vec3 a = m.position(m.corner(f, 0)), b = m.position(m.corner(f, k)), c = m.position(m.corner(f, k + 1));
      for (const Vec3& corner : {a, b, c}) out.vertices = std::max(out.vertices, torusDistance(corner));
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j) {
          const double wa = 1.0 * i / n, wb = 1.0 * j / n, wc = 1 - wa - wb;
          Vec3 p;
          for (int x = 0; x < 3; ++x) p[x] = wa * a[x] + wb * b[x] + wc * c[x];
          out.surface = std::max(out.surface, torusDistance(p));
        }
    }
  return out;
}
}  // namespace

// The one-sided maxima are over the surfaces, not their vertices: a coarse torus whose corners
// all lie on a fine one (within its faceting, ~1e-4) is farther from it in its faces' interiors,
// both as the input (its triangles against fine quads) and as the output (its quads against fine
// triangles). The figures match dense sampling of the exact torus to within the fine mesh's
// faceting, far above what the corners alone give.
TEST(QuadQuality, DistancesAreOverWholeSurfacesNotTheirVertices) {
  const Mesh fineTris = makeTorus(256, 128), fineQuads = makeQuadTorus(256, 128);
  const Mesh coarseTris = makeTorus(12, 6), coarseQuads = makeQuadTorus(12, 6);
  // The fine meshes' distance from the exact torus (the sag of their minor and major circles'
  // chords), plus the search's tolerance (1e-4 of the diagonal) and the dense sampling's step.
  const double pi = 3.14159265358979323846;
  const double faceting = 0.4 * (1 - std::cos(pi / 128)) + 1.4 * (1 - std::cos(pi / 256));
  auto slack = [&](double diag) { return faceting + 1e-4 * diag + 1e-4; };

  const DenseDistance in = denseTorusDistance(coarseTris);
  const QuadQuality asInput = qualityOf(fineQuads, &coarseTris);
  ASSERT_TRUE(asInput.inputToOutputMax);
  const double inDiag = analyzeMesh(coarseTris)->bboxDiagonal;
  EXPECT_NEAR(*asInput.inputToOutputMax * inDiag, in.surface, slack(inDiag));
  // The corners lie on the torus: samples there alone would give the fine mesh's faceting.
  EXPECT_LT(in.vertices, 1e-12);
  EXPECT_GT(in.surface, 20 * slack(inDiag));

  const DenseDistance out = denseTorusDistance(coarseQuads);
  const QuadQuality asOutput = qualityOf(coarseQuads, &fineTris);
  ASSERT_TRUE(asOutput.outputToInputMax && asOutput.rms);
  const double outDiag = analyzeMesh(fineTris)->bboxDiagonal;
  EXPECT_NEAR(*asOutput.outputToInputMax * outDiag, out.surface, slack(outDiag));
  EXPECT_LT(out.vertices, 1e-12);
  EXPECT_GT(out.surface, 20 * slack(outDiag));
}

// Two surfaces with the same vertices that differ between them: a coarse quad torus and its
// quads split along the other diagonal. Every vertex lies on the other surface, so vertex
// samples would give 0 for both the maximum and the RMS; the faces' interiors do not.
TEST(QuadQuality, SameVerticesOtherFacesAreApart) {
  Mesh quads = makeQuadTorus(12, 6);
  for (std::size_t v = 0; v < quads.vertexCount(); ++v)  // non-planar quads (the torus's own are trapezoids)
    for (int a = 0; a < 3; ++a) quads.positions[3 * v + a] *= 1 + 0.05 * std::sin(7.0 * static_cast<double>(v));
  Mesh otherSplit = quads;
  otherSplit.degree = 3;
  otherSplit.indices.clear();
  for (std::size_t f = 0; f < quads.faceCount(); ++f) {
    const int32_t c0 = quads.corner(f, 0), c1 = quads.corner(f, 1), c2 = quads.corner(f, 2), c3 = quads.corner(f, 3);
    otherSplit.indices.insert(otherSplit.indices.end(), {c1, c2, c3, c1, c3, c0});
  }
  const QuadQuality q = qualityOf(quads, &otherSplit);
  ASSERT_TRUE(q.hausdorff && q.rms && q.inputToOutputMax && q.outputToInputMax);
  EXPECT_GT(*q.inputToOutputMax, 1e-3);
  EXPECT_GT(*q.outputToInputMax, 1e-3);
  EXPECT_GT(*q.rms, 0.1 * *q.hausdorff);
  EXPECT_LT(*q.rms, *q.hausdorff);
  // Against its own split the same quads are at 0 (the test above is not about the grid).
  Mesh ownSplit = otherSplit;
  ownSplit.indices.clear();
  for (std::size_t f = 0; f < quads.faceCount(); ++f) {
    const int32_t c0 = quads.corner(f, 0), c1 = quads.corner(f, 1), c2 = quads.corner(f, 2), c3 = quads.corner(f, 3);
    ownSplit.indices.insert(ownSplit.indices.end(), {c0, c1, c2, c0, c2, c3});
  }
  EXPECT_LT(*qualityOf(quads, &ownSplit).hausdorff, 1e-12);
}

// Against a prepared reference (its grid built once, as the remesh and the web page keep it) the
// figures are those against the mesh itself, bit for bit; on a mesh large enough for the two
// one-sided distances to be measured on two threads, and still the right distance.
TEST(QuadQuality, PreparedReferenceGivesTheSameFigures) {
  const int nu = 128, nv = 64;
  const double s = 1.01;
  const Mesh quads = makeQuadTorus(nu, nv);
  const ScaledTorus torus = scaledTorus(nu, nv, s);
  auto surface = ReferenceSurface::build(torus.tris);
  ASSERT_TRUE(surface.ok()) << surface.error().message;
  auto plain = measureQuadMesh(quads, &torus.tris);
  auto prepared = measureQuadMesh(quads, *surface.value());
  ASSERT_TRUE(plain.ok() && prepared.ok());
  ASSERT_TRUE(plain->hausdorff && prepared->hausdorff);
  EXPECT_EQ(*plain->hausdorff, *prepared->hausdorff);
  EXPECT_EQ(*plain->rms, *prepared->rms);
  EXPECT_EQ(*plain->inputToOutputMax, *prepared->inputToOutputMax);
  EXPECT_EQ(*plain->outputToInputMax, *prepared->outputToInputMax);
  EXPECT_EQ(plain->angleMeanDeviationDeg, prepared->angleMeanDeviationDeg);
  EXPECT_NEAR(*prepared->hausdorff, torus.hausdorff, 0.05 * torus.hausdorff);
  // A bad quad mesh is still named as such before the reference is looked at.
  Mesh bad = quads;
  bad.indices[5] = 1 << 30;
  auto err = measureQuadMesh(bad, *surface.value());
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.error().message.find("the quad mesh"), std::string::npos) << err.error().message;
}

TEST(QuadQuality, TriangleMeshIsReportedNotRejected) {
  const Mesh tris = makeTorus(12, 8);
  const QuadQuality q = qualityOf(tris);
  EXPECT_FALSE(q.pureQuad);
  EXPECT_EQ(q.faces, tris.faceCount());
  EXPECT_EQ(q.genus, 1);
  EXPECT_TRUE(q.closed);
  EXPECT_EQ(q.valenceHistogram, (std::map<int, std::size_t>{{6, 96}}));
  EXPECT_EQ(q.irregularVertices, 96u);
  EXPECT_FALSE(q.angleMinDeg);
  EXPECT_FALSE(q.scaledJacobianMin);
  const auto j = nlohmann::json::parse(qualityToJson(q));
  EXPECT_FALSE(j["pure_quad"].get<bool>());
  EXPECT_TRUE(j["angle_min_deg"].is_null());
  EXPECT_TRUE(j["scaled_jacobian_min"].is_null());
}

TEST(QuadQuality, BadInputIsAnError) {
  Mesh pent = makeQuadCube();
  pent.degree = 5;
  pent.indices.resize(10);
  auto r = measureQuadMesh(pent);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(r.error().message.find("degree"), std::string::npos) << r.error().message;

  Mesh bad = makeQuadCube();
  bad.indices[7] = 8;
  r = measureQuadMesh(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(r.error().message.find("face 1 references vertex 8"), std::string::npos) << r.error().message;

  bad.indices[7] = -1;
  EXPECT_FALSE(measureQuadMesh(bad).ok());

  Mesh empty;
  empty.degree = 4;
  EXPECT_FALSE(measureQuadMesh(empty).ok());

  Mesh nan = makeQuadCube();
  nan.positions[4] = std::nan("");
  EXPECT_FALSE(measureQuadMesh(nan).ok());

  const Mesh cube = makeQuadCube();
  r = measureQuadMesh(cube, &cube);  // the reference must be a triangle mesh
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(r.error().message.find("reference"), std::string::npos) << r.error().message;
}

TEST(QuadQuality, JsonHasTheDocumentedKeys) {
  const QuadQuality q = qualityOf(makeQuadCube());
  const auto j = nlohmann::json::parse(qualityToJson(q));
  for (const char* key : {"faces", "pure_quad", "closed", "manifold", "oriented", "genus", "valence_histogram",
                          "irregular_vertices", "valence2_vertices", "angle_mean_deviation_deg", "angle_min_deg",
                          "angle_max_deg", "scaled_jacobian_min", "scaled_jacobian_below_0_3", "edge_length_variation",
                          "hausdorff", "rms", "input_to_output_max", "output_to_input_max"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["faces"], 6);
  EXPECT_EQ(j["valence_histogram"]["3"], 8);
  EXPECT_EQ(j["irregular_vertices"], 8);
  EXPECT_DOUBLE_EQ(j["scaled_jacobian_min"].get<double>(), 1.0);
  EXPECT_TRUE(j["hausdorff"].is_null());
  EXPECT_TRUE(j["rms"].is_null());

  const Mesh quads = makeQuadTorus(16, 8);
  const Mesh tris = makeTorus(16, 8);
  const auto jd = nlohmann::json::parse(qualityToJson(qualityOf(quads, &tris)));
  EXPECT_TRUE(jd["hausdorff"].is_number());
  EXPECT_TRUE(jd["rms"].is_number());
  EXPECT_DOUBLE_EQ(jd["hausdorff"].get<double>(),
                   std::max(jd["input_to_output_max"].get<double>(), jd["output_to_input_max"].get<double>()));
}

// meanAngleDeviationDeg is the report's angle figure alone: the same bits on a relaxed-looking
// sphere of quads and on a jittered one, NaN for a triangle mesh or no faces.
TEST(QuadQuality, MeanAngleDeviationAloneIsTheReportsFigure) {
  Mesh quads = eigenquad::testing::makeQuadSphere(3);
  for (int pass = 0; pass < 2; ++pass) {
    auto q = measureQuadMesh(quads);
    ASSERT_TRUE(q.ok() && q->angleMeanDeviationDeg);
    EXPECT_EQ(meanAngleDeviationDeg(quads), *q->angleMeanDeviationDeg);
    EXPECT_GT(meanAngleDeviationDeg(quads), 0.0);
    for (std::size_t v = 0; v < quads.vertexCount(); ++v) quads.positions[3 * v] *= 1 + 0.1 * std::sin(3.0 * v);
  }
  EXPECT_TRUE(std::isnan(meanAngleDeviationDeg(makeIcosphere(1))));
  Mesh empty;
  empty.degree = 4;
  EXPECT_TRUE(std::isnan(meanAngleDeviationDeg(empty)));
}
