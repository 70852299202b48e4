// Morse-Smale complexes of eigenfields and analytic fields on generated surfaces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <tuple>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/operators.hpp"

using namespace eigenquad;

namespace {

std::vector<double> eigenfield(const Mesh& m, int j) {
  auto op = buildOperators(m, LaplacianKind::Cotan);
  EXPECT_TRUE(op.ok());
  EigenOptions o;
  o.k = j + 1;
  auto b = computeEigenbasis(*op, o);
  EXPECT_TRUE(b.ok()) << (b.ok() ? "" : b.error().message);
  const Eigen::VectorXd x = b->vectors.col(j);
  return std::vector<double>(x.data(), x.data() + x.size());
}

struct NamedMesh {
  const char* name;
  Mesh mesh;
};

void expectValid(const Mesh& m, const std::vector<double>& f, const std::string& what) {
  SCOPED_TRACE(what);
  auto c = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->minima - c->saddles + c->maxima, c->eulerCharacteristic);
  EXPECT_EQ(c->cells.size(), 2u * c->saddles);
  EXPECT_EQ(c->arcs.size(), 4u * c->saddles);
  EXPECT_TRUE(validateComplex(*c).ok());
}

}  // namespace

TEST(MorseSmale, HeightOnTheSphereHasOneMinimumAndOneMaximum) {
  const Mesh m = makeIcosphere(3);
  std::vector<double> z(m.vertexCount());
  for (std::size_t v = 0; v < z.size(); ++v) z[v] = m.positions[3 * v + 2];
  auto c = extractMorseSmaleComplex(m, z);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->minima, 1);
  EXPECT_EQ(c->maxima, 1);
  EXPECT_EQ(c->saddles, 0);
  EXPECT_EQ(c->cells.size(), 0u);
  EXPECT_TRUE(validateComplex(*c).ok());
}

TEST(MorseSmale, EigenfieldsOnGeneratedSurfaces) {
  std::vector<NamedMesh> cases;
  cases.push_back({"sphere", makeIcosphere(4)});
  cases.push_back({"torus", makeTorus(64, 24)});
  cases.push_back({"genus2", makeGenusSurface(2, 6, 4)});
  cases.push_back({"genus3", makeGenusSurface(3, 5, 4)});
  for (const NamedMesh& c : cases)
    for (int j : {5, 12, 30}) expectValid(c.mesh, eigenfield(c.mesh, j), std::string(c.name) + " field " + std::to_string(j));
}

TEST(MorseSmale, NoisyFieldsStillGiveValidComplexes) {
  const Mesh m = makeTorus(40, 20);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> f(m.vertexCount());
    for (double& x : f) x = u(rng);  // white noise: many critical points, multi-saddles
    expectValid(m, f, "noise " + std::to_string(trial));
  }
}

TEST(MorseSmale, TiesAreBrokenByVertexIndex) {
  // A field with only two distinct values still gets a complex, deterministically.
  const Mesh m = makeIcosphere(2);
  std::vector<double> f(m.vertexCount());
  for (std::size_t v = 0; v < f.size(); ++v) f[v] = m.positions[3 * v] > 0 ? 1.0 : 0.0;
  auto a = extractMorseSmaleComplex(m, f);
  auto b = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(a.ok() && b.ok()) << (a.ok() ? "" : a.error().message);
  ASSERT_EQ(a->criticalPoints.size(), b->criticalPoints.size());
  for (std::size_t i = 0; i < a->criticalPoints.size(); ++i) EXPECT_EQ(a->criticalPoints[i].vertex, b->criticalPoints[i].vertex);
  EXPECT_TRUE(validateComplex(*a).ok());
}

TEST(MorseSmale, CriticalPointsDoNotDependOnFaceOrder) {
  Mesh m = makeGenusSurface(2, 5, 3);
  const std::vector<double> f = eigenfield(m, 9);
  auto a = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(a.ok());
  // Reverse the face order and rotate each face's corners.
  Mesh r = m;
  const std::size_t nf = m.faceCount();
  for (std::size_t i = 0; i < nf; ++i)
    for (int k = 0; k < 3; ++k) r.indices[3 * i + k] = m.indices[3 * (nf - 1 - i) + (k + 1) % 3];
  auto b = extractMorseSmaleComplex(r, f);
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(a->criticalPoints.size(), b->criticalPoints.size());
  for (std::size_t i = 0; i < a->criticalPoints.size(); ++i) {
    EXPECT_EQ(a->criticalPoints[i].vertex, b->criticalPoints[i].vertex);
    EXPECT_EQ(a->criticalPoints[i].type, b->criticalPoints[i].type);
  }
  EXPECT_EQ(a->cells.size(), b->cells.size());
}

TEST(MorseSmale, MonkeySaddleIsSplitIntoTwoSimpleSaddles) {
  // Re((a + ib)^3) in a tangent frame at a valence-6 vertex p, with the frame's first axis
  // towards one neighbour: the six neighbours alternate in sign, a multi-saddle of
  // multiplicity 2 at p.
  const Mesh m = makeIcosphere(3);
  const int pole = 12;  // the first edge midpoint of the icosahedron: valence 6
  std::vector<int> nbrs;
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.corner(f, k) == pole) nbrs.push_back(m.corner(f, (k + 1) % 3));
  ASSERT_EQ(nbrs.size(), 6u);
  const auto P = m.position(pole), Q = m.position(nbrs[0]);
  double u[3], w[3];
  const double d = Q[0] * P[0] + Q[1] * P[1] + Q[2] * P[2];
  for (int k = 0; k < 3; ++k) u[k] = Q[k] - d * P[k];
  const double nu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& x : u) x /= nu;
  w[0] = P[1] * u[2] - P[2] * u[1], w[1] = P[2] * u[0] - P[0] * u[2], w[2] = P[0] * u[1] - P[1] * u[0];
  std::vector<double> f(m.vertexCount());
  for (std::size_t v = 0; v < f.size(); ++v) {
    const auto X = m.position(v);
    const double a = X[0] * u[0] + X[1] * u[1] + X[2] * u[2], b = X[0] * w[0] + X[1] * w[1] + X[2] * w[2];
    const double h = X[0] * P[0] + X[1] * P[1] + X[2] * P[2];
    f[v] = (a * a * a - 3 * a * b * b) + 0.1 * h * (a * a * a - 3 * a * b * b);
  }
  auto c = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_TRUE(validateComplex(*c).ok());
  int atPole = 0;
  for (const CriticalPoint& p : c->criticalPoints)
    if (p.vertex == pole) {
      EXPECT_EQ(p.type, CriticalType::Saddle);
      ++atPole;
    }
  EXPECT_EQ(atPole, 2);  // six sign changes: two simple saddles on one vertex
}

TEST(MorseSmale, BadInputIsRejected) {
  const Mesh sphere = makeIcosphere(2);
  std::vector<double> constant(sphere.vertexCount(), 1.0);
  auto r = extractMorseSmaleComplex(sphere, constant);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("constant"), std::string::npos);
  std::vector<double> nan(sphere.vertexCount(), 0.5);
  nan[3] = std::nan("");
  r = extractMorseSmaleComplex(sphere, nan);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("3"), std::string::npos);
  r = extractMorseSmaleComplex(sphere, std::vector<double>(5, 0.0));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  const Mesh disk = makeGridDisk(6);
  std::vector<double> x(disk.vertexCount());
  for (std::size_t v = 0; v < x.size(); ++v) x[v] = disk.positions[3 * v];
  r = extractMorseSmaleComplex(disk, x);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::NotClosed);
  const Mesh two = concatenate(makeIcosphere(1), makeIcosphere(1));
  r = extractMorseSmaleComplex(two, std::vector<double>(two.vertexCount(), 0.0));
  ASSERT_FALSE(r.ok());
}

TEST(MorseSmale, ValidationCatchesABrokenComplex) {
  const Mesh m = makeTorus(48, 20);
  auto c = extractMorseSmaleComplex(m, eigenfield(m, 8));
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_GT(c->cells.size(), 2u);
  {  // a sub-triangle moved into another cell: that cell is no longer a disk
    MorseSmaleComplex broken = *c;
    const int32_t a = broken.cellOfTriangle[0];
    std::size_t far = 0;
    while (broken.cellOfTriangle[far] == a || broken.subdivision.neighbour(static_cast<int32_t>(far), 0) == 0) ++far;
    broken.cellOfTriangle[far] = a;
    --broken.cells[c->cellOfTriangle[far]].triangles;
    ++broken.cells[a].triangles;
    const Status st = validateComplex(broken);
    ASSERT_FALSE(st.ok());
    EXPECT_EQ(st.error().code, ErrorCode::Internal);
  }
  {  // a lost cell
    MorseSmaleComplex broken = *c;
    broken.cells.pop_back();
    EXPECT_FALSE(validateComplex(broken).ok());
  }
  {  // an ascending arc rerouted through a descending arc's vertex
    MorseSmaleComplex broken = *c;
    const Arc* down = nullptr;
    for (const Arc& a : broken.arcs)
      if (a.kind == ArcKind::Descending && a.nodes.size() > 3) down = &a;
    ASSERT_NE(down, nullptr);
    const int32_t through = down->nodes[2];
    for (Arc& a : broken.arcs)
      if (a.kind == ArcKind::Ascending && a.nodes.size() > 2) {
        a.nodes.insert(a.nodes.begin() + 1, through);
        break;
      }
    const Status st = validateComplex(broken);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.error().message.find("meet"), std::string::npos) << st.error().message;
  }
}

TEST(MorseSmale, LowTorusFieldsHaveTheAnalyticCriticalPoints) {
  // On a torus of revolution the lowest eigenfunctions are g(v) cos(n (u - phi)) around the
  // long circle, n = 1, 1, 2, 2 (each a pair): n maxima, n minima and 2n saddles.
  const Mesh m = makeTorus(72, 24, 1.0, 0.35);
  auto op = buildOperators(m, LaplacianKind::Cotan);
  ASSERT_TRUE(op.ok());
  EigenOptions o;
  o.k = 5;
  auto b = computeEigenbasis(*op, o);
  ASSERT_TRUE(b.ok());
  for (int j = 1; j <= 4; ++j) {
    const int n = (j + 1) / 2;
    const Eigen::VectorXd x = b->vectors.col(j);
    auto c = extractMorseSmaleComplex(m, std::vector<double>(x.data(), x.data() + x.size()));
    ASSERT_TRUE(c.ok()) << c.error().message;
    EXPECT_EQ(c->maxima, n) << "field " << j;
    EXPECT_EQ(c->minima, n) << "field " << j;
    EXPECT_EQ(c->saddles, 2 * n) << "field " << j;
  }
}

// The mesh's topology prepared once (prepareTopology, as the Pipeline keeps it for every field)
// gives the complex that building it in the extraction gives; one of another mesh with the same
// counts (the faces reversed in order and rotated) is not used; subdivideMesh from it is the
// complex's subdivision.
TEST(MorseSmale, PreparedTopologyGivesTheSameComplex) {
  auto same = [](const MorseSmaleComplex& a, const MorseSmaleComplex& b, const std::string& what) {
    ASSERT_EQ(a.criticalPoints.size(), b.criticalPoints.size()) << what;
    for (std::size_t i = 0; i < a.criticalPoints.size(); ++i) {
      const CriticalPoint &x = a.criticalPoints[i], &y = b.criticalPoints[i];
      EXPECT_EQ(std::make_tuple(x.type, x.vertex, x.cell, x.node, x.value), std::make_tuple(y.type, y.vertex, y.cell, y.node, y.value)) << what;
    }
    ASSERT_EQ(a.arcs.size(), b.arcs.size()) << what;
    for (std::size_t i = 0; i < a.arcs.size(); ++i) {
      EXPECT_EQ(a.arcs[i].nodes, b.arcs[i].nodes) << what << " arc " << i;
      EXPECT_EQ(a.arcs[i].vertices, b.arcs[i].vertices) << what << " arc " << i;
    }
    EXPECT_EQ(a.cellOfTriangle, b.cellOfTriangle) << what;
    EXPECT_EQ(a.cells.size(), b.cells.size()) << what;
    EXPECT_EQ(a.subdivision.positions, b.subdivision.positions) << what;
    EXPECT_EQ(a.subdivision.triangles, b.subdivision.triangles) << what;
    EXPECT_EQ(a.subdivision.edgeVertices, b.subdivision.edgeVertices) << what;
    EXPECT_EQ(a.subdivision.faceEdges, b.subdivision.faceEdges) << what;
    EXPECT_EQ(a.subdivision.sideTwin, b.subdivision.sideTwin) << what;
  };
  std::vector<NamedMesh> cases;
  cases.push_back({"sphere", makeIcosphere(3)});
  cases.push_back({"torus", makeTorus(40, 16)});
  cases.push_back({"genus2", makeGenusSurface(2, 5, 3)});
  for (const NamedMesh& c : cases) {
    auto topology = prepareTopology(c.mesh);
    ASSERT_TRUE(topology.ok()) << c.name << ": " << topology.error().message;
    Mesh reversed = c.mesh;  // the same vertices and counts, other faces at each index
    const std::size_t nf = c.mesh.faceCount();
    for (std::size_t i = 0; i < nf; ++i)
      for (int k = 0; k < 3; ++k) reversed.indices[3 * i + k] = c.mesh.indices[3 * (nf - 1 - i) + (k + 1) % 3];
    for (int j : {5, 12}) {
      const std::string what = std::string(c.name) + " field " + std::to_string(j);
      const std::vector<double> f = eigenfield(c.mesh, j);
      auto built = extractMorseSmaleComplex(c.mesh, f);
      auto prepared = extractMorseSmaleComplex(c.mesh, f, topology.value().get());
      ASSERT_TRUE(built.ok() && prepared.ok()) << what;
      EXPECT_FALSE(built->preparedTopology) << what;
      EXPECT_TRUE(prepared->preparedTopology) << what << ": the prepared topology was not used";
      same(*built, *prepared, what);
      auto reversedOwn = extractMorseSmaleComplex(reversed, f);
      auto reversedOther = extractMorseSmaleComplex(reversed, f, topology.value().get());
      ASSERT_TRUE(reversedOwn.ok() && reversedOther.ok()) << what;
      EXPECT_FALSE(reversedOther->preparedTopology) << what << ": another mesh's topology was used";
      same(*reversedOwn, *reversedOther, what + " (another mesh's topology)");
      auto sd = subdivideMesh(c.mesh, topology.value().get());
      ASSERT_TRUE(sd.ok()) << what;
      EXPECT_EQ(sd->positions, built->subdivision.positions) << what;
      EXPECT_EQ(sd->triangles, built->subdivision.triangles) << what;
      EXPECT_EQ(subdivideMesh(reversed, topology.value().get())->triangles, reversedOwn->subdivision.triangles) << what;
    }
  }
  Mesh open = makeIcosphere(2);
  open.indices.resize(open.indices.size() - 3);
  auto bad = prepareTopology(open);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("boundary"), std::string::npos) << bad.error().message;
}
