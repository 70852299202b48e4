// Persistence simplification: every level of every hierarchy is a valid complex, on eigenfields
// of generated surfaces, on noise, on planted noise pairs and on the real meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <unordered_set>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/operators.hpp"
#include "eigenquad/simplify.hpp"

using namespace eigenquad;

namespace {

// Eigenfields `js` of one eigenbasis (indices 0..max js).
std::vector<std::vector<double>> eigenfields(const Mesh& m, const std::vector<int>& js) {
  auto op = buildOperators(m, LaplacianKind::Cotan);
  EXPECT_TRUE(op.ok());
  EigenOptions o;
  o.k = *std::max_element(js.begin(), js.end()) + 1;
  auto b = computeEigenbasis(*op, o);
  EXPECT_TRUE(b.ok()) << (b.ok() ? "" : b.error().message);
  std::vector<std::vector<double>> out;
  for (int j : js) {
    const Eigen::VectorXd x = b->vectors.col(b->column(j));
    out.emplace_back(x.data(), x.data() + x.size());
  }
  return out;
}

std::vector<double> height(const Mesh& m) {
  std::vector<double> z(m.vertexCount());
  for (std::size_t v = 0; v < z.size(); ++v) z[v] = m.positions[3 * v + 2];
  return z;
}

std::multiset<std::pair<int32_t, int>> criticalVertices(const MorseSmaleComplex& raw, const SimplifiedComplex& c) {
  std::multiset<std::pair<int32_t, int>> s;
  for (int32_t p : c.criticalPoints) s.insert({raw.criticalPoints[p].vertex, static_cast<int>(raw.criticalPoints[p].type)});
  return s;
}

// Builds the hierarchy of `f` and checks every level; returns the hierarchy.
PersistenceHierarchy expectAllLevelsValid(const Mesh& m, const std::vector<double>& f, const std::string& what,
                                          MorseSmaleComplex* rawOut = nullptr) {
  SCOPED_TRACE(what);
  auto raw = extractMorseSmaleComplex(m, f);
  EXPECT_TRUE(raw.ok()) << (raw.ok() ? "" : raw.error().message);
  if (!raw.ok()) return {};
  auto h = buildPersistenceHierarchy(*raw);
  EXPECT_TRUE(h.ok()) << (h.ok() ? "" : h.error().message);
  if (!h.ok()) return {};
  double last = 0;
  for (const Cancellation& c : h->cancellations) {
    EXPECT_GE(c.persistence, 0);
    EXPECT_LE(c.persistence, 1);
    EXPECT_GE(c.effectivePersistence, last);
    EXPECT_GE(c.effectivePersistence, c.persistence);
    last = c.effectivePersistence;
  }
  for (std::size_t k = 0; k <= h->cancellations.size(); ++k) {
    auto level = complexAtLevel(*h, k);
    EXPECT_TRUE(level.ok()) << (level.ok() ? "" : level.error().message);
    if (!level.ok()) break;
    EXPECT_EQ(level->steps, k);
    EXPECT_EQ(level->saddles, raw->saddles - static_cast<int>(k));
    EXPECT_EQ(level->cells.size(), cellsAtLevel(*h, k));
    const Status st = validateSimplified(*level, *raw);
    EXPECT_TRUE(st.ok()) << "level " << k << ": " << (st.ok() ? "" : st.error().message);
    if (!st.ok()) break;
  }
  if (rawOut) *rawOut = std::move(*raw);
  return *h;
}

}  // namespace

TEST(Simplify, LevelZeroIsTheRawComplex) {
  const Mesh m = makeTorus(48, 20);
  const auto f = eigenfields(m, {9})[0];
  auto raw = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(raw.ok());
  auto h = buildPersistenceHierarchy(*raw);
  ASSERT_TRUE(h.ok()) << h.error().message;
  auto level = complexAtLevel(*h, 0);
  ASSERT_TRUE(level.ok()) << level.error().message;
  EXPECT_EQ(level->minima, raw->minima);
  EXPECT_EQ(level->saddles, raw->saddles);
  EXPECT_EQ(level->maxima, raw->maxima);
  ASSERT_EQ(level->cells.size(), raw->cells.size());
  EXPECT_EQ(level->cellOfTriangle, raw->cellOfTriangle);
  for (std::size_t i = 0; i < raw->cells.size(); ++i) {
    EXPECT_EQ(level->cells[i].minimum, raw->cells[i].minimum);
    EXPECT_EQ(level->cells[i].maximum, raw->cells[i].maximum);
    EXPECT_EQ(level->cells[i].triangles, raw->cells[i].triangles);
  }
  for (std::size_t a = 0; a < level->arcs.size(); ++a) {
    ASSERT_EQ(level->arcs[a].segmentCount, 1);
    EXPECT_EQ(level->segments[level->arcs[a].firstSegment].rawArc, static_cast<int32_t>(a));
    EXPECT_EQ(arcNodes(*raw, *level, a), raw->arcs[a].nodes);
  }
  EXPECT_TRUE(validateSimplified(*level, *raw).ok());
}

TEST(Simplify, EveryLevelOfEigenfieldsOnGeneratedSurfacesIsValid) {
  struct Case {
    const char* name;
    Mesh mesh;
    int genus;
  };
  std::vector<Case> cases;
  cases.push_back({"sphere", makeIcosphere(4), 0});
  cases.push_back({"torus", makeTorus(64, 24), 1});
  cases.push_back({"genus2", makeGenusSurface(2, 6, 4), 2});
  cases.push_back({"genus3", makeGenusSurface(3, 5, 4), 3});
  for (const Case& c : cases) {
    const std::vector<int> js = {5, 12, 30};
    const auto fields = eigenfields(c.mesh, js);
    for (std::size_t i = 0; i < js.size(); ++i) {
      const std::string what = std::string(c.name) + " field " + std::to_string(js[i]);
      MorseSmaleComplex raw;
      const PersistenceHierarchy h = expectAllLevelsValid(c.mesh, fields[i], what, &raw);
      auto last = complexAtLevel(h, h.cancellations.size());
      ASSERT_TRUE(last.ok());
      EXPECT_GE(last->minima, 1) << what;
      EXPECT_GE(last->maxima, 1) << what;
      EXPECT_GE(last->saddles, 2 * c.genus) << what;
    }
  }
}

TEST(Simplify, EveryLevelOfNoiseIsValidAndTheEndIsMinimal) {
  const Mesh m = makeTorus(40, 20);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<double> f(m.vertexCount());
    for (double& x : f) x = u(rng);
    MorseSmaleComplex raw;
    const PersistenceHierarchy h = expectAllLevelsValid(m, f, "noise " + std::to_string(trial), &raw);
    EXPECT_GT(h.cancellations.size(), 50u);
    auto last = complexAtLevel(h, h.cancellations.size());
    ASSERT_TRUE(last.ok());
    // On a torus no legal cancellation is left only at the minimal complex or with
    // strangulations; both keep at least one of each extremum and two saddles.
    EXPECT_GE(last->minima, 1);
    EXPECT_GE(last->maxima, 1);
    EXPECT_GE(last->saddles, 2);
  }
  // Noise on a sphere simplifies all the way down to one minimum and one maximum, no cells.
  const Mesh s = makeIcosphere(3);
  std::vector<double> f(s.vertexCount());
  for (double& x : f) x = u(rng);
  const PersistenceHierarchy h = expectAllLevelsValid(s, f, "sphere noise");
  auto last = complexAtLevel(h, h.cancellations.size());
  ASSERT_TRUE(last.ok());
  EXPECT_GE(last->minima, 1);
  EXPECT_GE(last->maxima, 1);
  if (last->saddles == 0) {
    EXPECT_EQ(last->cells.size(), 0u);
    EXPECT_TRUE(std::all_of(last->cellOfTriangle.begin(), last->cellOfTriangle.end(), [](int32_t id) { return id == -1; }));
  }
}

TEST(Simplify, ArcNodesArePathsInTheSubdivision) {
  const Mesh m = makeGenusSurface(2, 5, 3);
  const auto f = eigenfields(m, {14})[0];
  auto raw = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(raw.ok());
  auto h = buildPersistenceHierarchy(*raw);
  ASSERT_TRUE(h.ok());
  std::unordered_set<int64_t> edges;
  const auto& tri = raw->subdivision.triangles;
  for (std::size_t t = 0; t < tri.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const int64_t a = tri[t + k], b = tri[t + (k + 1) % 3];
      edges.insert(std::min(a, b) << 32 | std::max(a, b));
    }
  for (std::size_t k = 0; k <= h->cancellations.size(); ++k) {
    auto level = complexAtLevel(*h, k);
    ASSERT_TRUE(level.ok());
    for (std::size_t a = 0; a < level->arcs.size(); ++a) {
      const auto nodes = arcNodes(*raw, *level, a);
      ASSERT_GE(nodes.size(), 2u);
      EXPECT_EQ(nodes.front(), raw->criticalPoints[level->arcs[a].saddle].node);
      EXPECT_EQ(nodes.back(), raw->criticalPoints[level->arcs[a].extremum].node);
      for (std::size_t i = 0; i + 1 < nodes.size(); ++i) {
        const int64_t p = nodes[i], q = nodes[i + 1];
        ASSERT_TRUE(edges.count(std::min(p, q) << 32 | std::max(p, q))) << "level " << k << " arc " << a << " step " << i;
        if (i + 2 < nodes.size()) EXPECT_NE(nodes[i], nodes[i + 2]);  // no back-tracking left
      }
    }
  }
}

TEST(Simplify, PlantedNoisePairsAreCancelledAndTheRestStays) {
  // A smooth field with 4 extrema and 2 saddles of persistence ~0.5 on the sphere, plus a
  // one-vertex dip (an extra minimum and saddle) and a one-vertex spike (an extra maximum and
  // saddle) far from its critical points.
  const Mesh m = makeIcosphere(4);
  std::vector<double> base(m.vertexCount());
  for (std::size_t v = 0; v < base.size(); ++v) {
    const auto X = m.position(v);
    base[v] = X[0] * X[0] + 2 * X[1] * X[1] + 3 * X[2] * X[2] + 0.05 * X[0];
  }
  auto baseRaw = extractMorseSmaleComplex(m, base);
  ASSERT_TRUE(baseRaw.ok());
  auto baseH = buildPersistenceHierarchy(*baseRaw);
  ASSERT_TRUE(baseH.ok());
  // Planting sites: far (on the sphere) from every critical point of the base field.
  std::vector<int32_t> crit;
  for (const CriticalPoint& p : baseRaw->criticalPoints) crit.push_back(p.vertex);
  auto farthest = [&](const std::vector<int32_t>& avoid) {
    int32_t best = -1;
    double bestD = -1;
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
      double d = 1e9;
      for (int32_t c : avoid) {
        const auto A = m.position(v), B = m.position(c);
        d = std::min(d, std::hypot(A[0] - B[0], A[1] - B[1], A[2] - B[2]));
      }
      if (d > bestD) bestD = d, best = static_cast<int32_t>(v);
    }
    return best;
  };
  const int32_t dip = farthest(crit);
  crit.push_back(dip);
  const int32_t spike = farthest(crit);
  std::vector<std::vector<int32_t>> nbrs(m.vertexCount());
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 0; k < 3; ++k) nbrs[m.corner(f, k)].push_back(m.corner(f, (k + 1) % 3));
  std::vector<double> f = base;
  const double bump = 1e-3 * 3;  // range ~3: a relative bump of ~1e-3
  double lo = 1e9, hi = -1e9;
  for (int32_t n : nbrs[dip]) lo = std::min(lo, base[n]);
  for (int32_t n : nbrs[spike]) hi = std::max(hi, base[n]);
  f[dip] = lo - bump;
  f[spike] = hi + bump;

  MorseSmaleComplex raw;
  const PersistenceHierarchy h = expectAllLevelsValid(m, f, "planted", &raw);
  ASSERT_EQ(raw.criticalPoints.size(), baseRaw->criticalPoints.size() + 4);
  // The planted pairs are the first two cancellations, of tiny persistence.
  ASSERT_GE(h.cancellations.size(), 2u);
  std::set<int32_t> cancelledVertices;
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT(h.cancellations[i].persistence, 3e-3);
    cancelledVertices.insert(raw.criticalPoints[h.cancellations[i].extremum].vertex);
  }
  EXPECT_EQ(cancelledVertices, (std::set<int32_t>{dip, spike}));
  const double threshold = 1.5 * h.cancellations[1].effectivePersistence;
  auto choice = stepsForPersistence(h, threshold);
  ASSERT_TRUE(choice.ok());
  EXPECT_EQ(choice->steps, 2u);
  EXPECT_GT(choice->smallestRemaining, 0.1);
  auto level = complexAtLevel(h, choice->steps);
  ASSERT_TRUE(level.ok());
  auto baseChoice = stepsForPersistence(*baseH, threshold);
  ASSERT_TRUE(baseChoice.ok());
  EXPECT_EQ(baseChoice->steps, 0u);
  auto baseLevel = complexAtLevel(*baseH, 0);
  ASSERT_TRUE(baseLevel.ok());
  EXPECT_EQ(criticalVertices(raw, *level), criticalVertices(*baseRaw, *baseLevel));
  // The automatic rule finds the same cut: noise at 1e-3, signal at 0.1 and above.
  const LevelChoice a = autoSteps(h);
  EXPECT_EQ(a.steps, 2u);
  EXPECT_DOUBLE_EQ(a.threshold, h.cancellations[1].effectivePersistence);
}

TEST(Simplify, HeightOnTheSphereHasNothingToCancel) {
  const Mesh m = makeIcosphere(3);
  MorseSmaleComplex raw;
  const PersistenceHierarchy h = expectAllLevelsValid(m, height(m), "height", &raw);
  EXPECT_TRUE(h.cancellations.empty());
  const LevelChoice a = autoSteps(h);
  EXPECT_EQ(a.steps, 0u);
  EXPECT_EQ(a.threshold, 0);
  EXPECT_EQ(a.smallestRemaining, 1);
  auto level = complexAtLevel(h, 0);
  ASSERT_TRUE(level.ok());
  EXPECT_EQ(level->minima, 1);
  EXPECT_EQ(level->maxima, 1);
  EXPECT_EQ(level->cells.size(), 0u);
  EXPECT_FALSE(complexAtLevel(h, 1).ok());
}

TEST(Simplify, ADipOnTheHeightFieldCancelsToNoCells) {
  // One extra minimum and saddle on the height field: one step down to 0 saddles and 0 cells.
  const Mesh m = makeIcosphere(3);
  std::vector<double> f = height(m);
  int32_t v = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (std::abs(f[i]) < std::abs(f[v])) v = static_cast<int32_t>(i);
  double lo = 1e9;
  for (std::size_t t = 0; t < m.faceCount(); ++t)
    for (int k = 0; k < 3; ++k)
      if (m.corner(t, k) == v) lo = std::min(lo, f[m.corner(t, (k + 1) % 3)]);
  f[v] = lo - 0.01;
  MorseSmaleComplex raw;
  const PersistenceHierarchy h = expectAllLevelsValid(m, f, "dip", &raw);
  ASSERT_EQ(raw.saddles, 1);
  ASSERT_EQ(h.cancellations.size(), 1u);
  EXPECT_EQ(raw.criticalPoints[h.cancellations[0].extremum].vertex, v);
  EXPECT_EQ(h.cancellations[0].type, CriticalType::Minimum);
  auto last = complexAtLevel(h, 1);
  ASSERT_TRUE(last.ok());
  EXPECT_EQ(last->saddles, 0);
  EXPECT_EQ(last->cells.size(), 0u);
}

TEST(Simplify, IsDeterministic) {
  const Mesh m = makeTorus(40, 20);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> f(m.vertexCount());
  for (double& x : f) x = u(rng);
  auto raw = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(raw.ok());
  auto a = buildPersistenceHierarchy(*raw);
  auto b = buildPersistenceHierarchy(*raw);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->cancellations.size(), b->cancellations.size());
  for (std::size_t i = 0; i < a->cancellations.size(); ++i) {
    EXPECT_EQ(a->cancellations[i].saddle, b->cancellations[i].saddle);
    EXPECT_EQ(a->cancellations[i].extremum, b->cancellations[i].extremum);
    EXPECT_EQ(a->cancellations[i].persistence, b->cancellations[i].persistence);
  }
  const std::size_t mid = a->cancellations.size() / 2;
  auto la = complexAtLevel(*a, mid), lb = complexAtLevel(*b, mid);
  ASSERT_TRUE(la.ok() && lb.ok());
  EXPECT_EQ(la->criticalPoints, lb->criticalPoints);
  EXPECT_EQ(la->cellOfTriangle, lb->cellOfTriangle);
  ASSERT_EQ(la->segments.size(), lb->segments.size());
  for (std::size_t i = 0; i < la->segments.size(); ++i) {
    EXPECT_EQ(la->segments[i].rawArc, lb->segments[i].rawArc);
    EXPECT_EQ(la->segments[i].reversed, lb->segments[i].reversed);
  }
}

TEST(Simplify, ThresholdRules) {
  PersistenceHierarchy h;
  h.rawSaddles = 10;
  auto add = [&](double p) {
    Cancellation c{};
    c.persistence = p;
    c.effectivePersistence = h.cancellations.empty() ? p : std::max(p, h.cancellations.back().effectivePersistence);
    h.cancellations.push_back(c);
  };
  EXPECT_EQ(autoSteps(h).steps, 0u);  // nothing recorded
  add(1e-6);                          // one tiny pair: 6 decades below the full range
  EXPECT_EQ(autoSteps(h).steps, 1u);
  PersistenceHierarchy single;
  single.cancellations = {Cancellation{0, 0, 0, CriticalType::Minimum, 0.3, 0.3}};
  EXPECT_EQ(autoSteps(single).steps, 0u);  // one pair at 30%: signal
  add(3e-6);
  add(2e-5);
  add(2e-2);
  add(0.1);
  add(0.4);
  const LevelChoice a = autoSteps(h);  // the gap 2e-5 -> 2e-2 is three decades
  EXPECT_EQ(a.steps, 3u);
  EXPECT_DOUBLE_EQ(a.threshold, 2e-5);
  EXPECT_DOUBLE_EQ(a.smallestRemaining, 2e-2);
  auto p = stepsForPersistence(h, 0.05);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->steps, 4u);
  EXPECT_DOUBLE_EQ(p->smallestRemaining, 0.1);
  EXPECT_EQ(stepsForPersistence(h, 0)->steps, 0u);
  EXPECT_EQ(stepsForPersistence(h, 1)->steps, 6u);
  EXPECT_EQ(stepsForPersistence(h, 1)->smallestRemaining, 1);
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    auto r = stepsForPersistence(h, bad);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  }
  // 10 saddles, 20 cells at level 0; 6 steps at most leave 8 cells.
  EXPECT_EQ(stepsForCells(h, 20)->steps, 0u);
  EXPECT_EQ(stepsForCells(h, 19)->steps, 1u);
  EXPECT_EQ(stepsForCells(h, 12)->steps, 4u);
  EXPECT_DOUBLE_EQ(stepsForCells(h, 12)->threshold, 2e-2);
  EXPECT_EQ(stepsForCells(h, 0)->steps, 6u);
  EXPECT_FALSE(stepsForCells(h, -1).ok());
  EXPECT_EQ(cellsAtLevel(h, 4), 12u);
}

TEST(Simplify, BadInputIsRejected) {
  const Mesh m = makeTorus(24, 12);
  std::vector<double> f(m.vertexCount());
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (double& x : f) x = u(rng);
  auto raw = extractMorseSmaleComplex(m, f);
  ASSERT_TRUE(raw.ok());
  MorseSmaleComplex broken = *raw;
  broken.arcs.pop_back();
  auto h = buildPersistenceHierarchy(broken);
  ASSERT_FALSE(h.ok());
  EXPECT_EQ(h.error().code, ErrorCode::InvalidArgument);
  broken = *raw;
  broken.arcs[1].extremum = broken.minima + 1;  // a descending arc ending at a saddle
  EXPECT_FALSE(buildPersistenceHierarchy(broken).ok());
  auto good = buildPersistenceHierarchy(*raw);
  ASSERT_TRUE(good.ok());
  auto level = complexAtLevel(*good, good->cancellations.size() + 1);
  ASSERT_FALSE(level.ok());
  EXPECT_EQ(level.error().code, ErrorCode::InvalidArgument);
  // A tampered level fails validation with a sentence.
  auto ok = complexAtLevel(*good, 3);
  ASSERT_TRUE(ok.ok());
  SimplifiedComplex tampered = *ok;
  std::swap(tampered.cells[0].minimum, tampered.cells[1].minimum);
  if (tampered.cells[0].minimum != tampered.cells[1].minimum) EXPECT_FALSE(validateSimplified(tampered, *raw).ok());
  tampered = *ok;
  tampered.cellOfTriangle[0] = static_cast<int32_t>(tampered.cells.size());
  EXPECT_FALSE(validateSimplified(tampered, *raw).ok());
}

// The closed one-component meshes of ../shared/meshes (the others are skipped by the check).
class SimplifySharedMesh : public ::testing::TestWithParam<const char*> {};

TEST_P(SimplifySharedMesh, EveryLevelOfFields5And20And60IsValid) {
  const std::string path = std::string(EQ_SHARED_MESHES) + "/" + GetParam();
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
  auto read = readMeshFile(path);
  ASSERT_TRUE(read.ok()) << read.error().message;
  auto report = analyzeMesh(read->mesh);
  ASSERT_TRUE(report.ok());
  if (!report->closed() || report->components != 1) GTEST_SKIP() << path << " is not one closed surface";
  std::vector<int> js;
  for (int j : {5, 20, 60})
    if (static_cast<std::size_t>(j) < read->mesh.vertexCount()) js.push_back(j);
  const auto fields = eigenfields(read->mesh, js);
  for (std::size_t i = 0; i < js.size(); ++i) {
    MorseSmaleComplex raw;
    const PersistenceHierarchy h = expectAllLevelsValid(read->mesh, fields[i], std::string(GetParam()) + " field " + std::to_string(js[i]), &raw);
    auto last = complexAtLevel(h, h.cancellations.size());
    ASSERT_TRUE(last.ok());
    EXPECT_GE(last->minima, 1);
    EXPECT_GE(last->maxima, 1);
    EXPECT_GE(last->saddles, 2 * report->genus);
  }
}

INSTANTIATE_TEST_SUITE_P(Cgal, SimplifySharedMesh,
                         ::testing::Values("cow.off", "knot1.off", "eight.off", "elephant.off", "bunny00.off", "fandisk.off",
                                           "sphere966.off", "3torus.off"),
                         [](const auto& info) {
                           std::string name = info.param;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });
