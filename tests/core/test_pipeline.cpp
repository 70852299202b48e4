// The pipeline recomputes a stage only when its parameters or an upstream result change.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "eigenquad/generate.hpp"
#include "eigenquad/pipeline.hpp"
#include "eigenquad/remesh.hpp"

using namespace eigenquad;

namespace {

std::vector<std::string> stages(const Pipeline& p) {
  std::vector<std::string> out;
  for (const auto& e : p.log()) out.push_back(e.stage);
  return out;
}

}  // namespace

TEST(Pipeline, CachesEachStageByItsParameters) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeTorus(30, 15)).ok());
  EigenParams params;
  params.k = 10;
  auto a = p.eigenbasis(params);
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = p.eigenbasis(params);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a.value().get(), b.value().get());  // the same immutable result
  EXPECT_EQ(stages(p), (std::vector<std::string>{"mesh", "operators", "eigenbasis"}));

  params.k = 12;  // new solve, same operators
  ASSERT_TRUE(p.eigenbasis(params).ok());
  EXPECT_EQ(stages(p), (std::vector<std::string>{"mesh", "operators", "eigenbasis", "eigenbasis"}));

  params.laplacian = LaplacianKind::IntrinsicDelaunay;  // new operators and solve
  ASSERT_TRUE(p.eigenbasis(params).ok());
  EXPECT_EQ(p.log().size(), 6u);
  EXPECT_EQ(a.value()->count(), 10);  // an earlier result is untouched

  ASSERT_TRUE(p.setMesh(makeIcosphere(2)).ok());  // new mesh: everything stale
  p.clearLog();
  ASSERT_TRUE(p.eigenbasis(params).ok());
  EXPECT_EQ(stages(p), (std::vector<std::string>{"operators", "eigenbasis"}));
}

TEST(Pipeline, PassesTheSolverThreadsOnAndCachesByThem) {
  // Batch users running several CLI processes at once ask for one thread each (--threads 1).
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeTorus(40, 20)).ok());  // 800 vertices: the sparse solver
  EigenParams params;
  params.k = 24;
  params.threads = 1;
  auto one = p.eigenbasis(params);
  ASSERT_TRUE(one.ok()) << one.error().message;
  EXPECT_EQ(one.value()->threads, 1);
  params.threads = 2;
  auto two = p.eigenbasis(params);
  ASSERT_TRUE(two.ok()) << two.error().message;
  EXPECT_NE(one.value().get(), two.value().get());  // a new solve
  EXPECT_EQ(two.value()->threads, 2);
  for (int j = 1; j < 24; ++j) EXPECT_NEAR(two.value()->values[j], one.value()->values[j], 1e-9 * one.value()->values[j]);
}

TEST(Pipeline, FailuresCacheNothing) {
  Pipeline p;
  EXPECT_FALSE(p.eigenbasis({}).ok());  // no mesh
  ASSERT_TRUE(p.setMesh(makeIcosphere(3)).ok());
  EigenParams params;
  params.k = 30;
  int calls = 0;
  auto cancelled = p.eigenbasis(params, [&](const SolverProgress&) { return ++calls < 2; });
  ASSERT_FALSE(cancelled.ok());
  EXPECT_EQ(cancelled.error().code, ErrorCode::Cancelled);
  auto ok = p.eigenbasis(params);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok.value()->count(), 30);
}

TEST(Pipeline, NewThresholdsReuseTheComplex) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeGenusSurface(2, 6, 3)).ok());
  EigenParams params;
  params.k = 16;
  auto c = p.complex(params, 15);
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_NE(p.hierarchy(), nullptr);
  const std::size_t steps = p.hierarchy()->cancellations.size();
  p.clearLog();
  for (std::size_t s = 0; s <= steps; ++s) {
    auto level = p.level(s);
    ASSERT_TRUE(level.ok()) << level.error().message;
    EXPECT_TRUE(validateSimplified(*level, *c.value()).ok());
  }
  for (const auto& e : p.log()) EXPECT_EQ(e.stage, "level");  // no eigensolve, no extraction
  auto again = p.complex(params, 15);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().get(), c.value().get());
  auto missing = p.complex(params, 40);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("0..15"), std::string::npos) << missing.error().message;
}

// OptimizeOptions::keepSnapshots only adds copies: the base complex is the same with or
// without it, and the snapshots are consistent with its statistics (sliver merging forced with
// ratio 1, so that the merge snapshot differs from the plain one on some fields).
TEST(Pipeline, OptimizeSnapshotsChangeNothing) {
  int merges = 0;
  for (const Mesh& mesh : {makeGenusSurface(2, 6, 2), makeIcosphere(4)}) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(mesh).ok());
    for (int field = 6; field <= 18; field += 3) {
      EigenParams ep;
      ep.k = 20;
      ASSERT_TRUE(p.complex(ep, field).ok());
      const std::size_t steps = autoSteps(*p.hierarchy()).steps;
      OptimizeOptions plain;
      plain.sliverRatio = 1.0;
      OptimizeOptions kept = plain;
      kept.keepSnapshots = true;
      auto a = p.optimized(steps, plain);
      if (!a) continue;  // too coarse for this field
      const auto first = a.value();
      auto b = p.optimized(steps, kept);
      ASSERT_TRUE(b.ok()) << b.error().message;
      const OptimizedComplex& x = *first;
      const OptimizedComplex& y = *b.value();
      ASSERT_NE(&x, &y) << "a new option is a new result";
      EXPECT_FALSE(x.snapshots.kept);
      EXPECT_TRUE(x.snapshots.beforeRerouting.empty() && x.snapshots.afterMerging.empty() && x.snapshots.mergedAway.empty());
      EXPECT_EQ(x.positions, y.positions);
      EXPECT_EQ(x.triangles, y.triangles);
      EXPECT_EQ(x.cellOfTriangle, y.cellOfTriangle);
      ASSERT_EQ(x.arcs.size(), y.arcs.size());
      for (std::size_t i = 0; i < x.arcs.size(); ++i) EXPECT_EQ(x.arcs[i].nodes, y.arcs[i].nodes) << "arc " << i;
      EXPECT_EQ(x.cells.size(), y.cells.size());
      EXPECT_EQ(x.stats.mergedSlivers, y.stats.mergedSlivers);
      EXPECT_EQ(x.stats.lengthAfter, y.stats.lengthAfter);

      const OptimizeSnapshots& s = y.snapshots;
      EXPECT_TRUE(s.kept);
      const std::size_t nodes = y.positions.size() / 3;
      double before = 0;
      for (const BaseArc& arc : s.beforeRerouting) {
        before += arc.length;
        for (int32_t n : arc.nodes) ASSERT_LT(static_cast<std::size_t>(n), nodes);
      }
      EXPECT_NEAR(before, y.stats.lengthBefore, 1e-9 * before);
      EXPECT_EQ(s.beforeRerouting.size(), y.arcs.size() + 2 * static_cast<std::size_t>(y.stats.mergedSlivers))
          << "a merge removes two arcs";
      EXPECT_EQ(s.afterMerging.size(), y.arcs.size());
      EXPECT_EQ(s.mergedAway.size(), static_cast<std::size_t>(y.stats.mergedSlivers));
      for (std::size_t i = 0; i < y.arcs.size(); ++i) {
        EXPECT_EQ(s.afterMerging[i].saddle, y.arcs[i].saddle);
        EXPECT_EQ(s.afterMerging[i].nodes.front(), y.arcs[i].nodes.front());
        EXPECT_EQ(s.afterMerging[i].nodes.back(), y.arcs[i].nodes.back());
      }
      // Without a merge nothing is straightened after the snapshot.
      if (y.stats.mergedSlivers == 0)
        for (std::size_t i = 0; i < y.arcs.size(); ++i) EXPECT_EQ(s.afterMerging[i].nodes, y.arcs[i].nodes);
      merges += y.stats.mergedSlivers;
    }
  }
  EXPECT_GT(merges, 0) << "no merge at ratio 1: the merge snapshot was not exercised";
}

// A torus with one zero-area triangle: edge ab of face 0 (a, b, c) split at its midpoint m on
// that side only: faces (a, m, c), (m, b, c) and the sliver (a, b, m); the face across ab stays.
namespace {
Mesh torusWithSliver() {
  Mesh m = makeTorus(40, 20);
  const int32_t a = m.corner(0, 0), b = m.corner(0, 1), c = m.corner(0, 2);
  const auto mid = static_cast<int32_t>(m.vertexCount());
  for (int k = 0; k < 3; ++k) m.positions.push_back(0.5 * (m.position(a)[k] + m.position(b)[k]));
  m.indices[1] = mid;
  m.indices.insert(m.indices.end(), {mid, b, c, a, b, mid});
  return m;
}
}  // namespace

TEST(Pipeline, AZeroAreaFaceGetsTheIntrinsicLaplacianAndSaysSo) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(torusWithSliver()).ok());
  EXPECT_EQ(p.report()->degenerateFaces, 1u);
  EXPECT_TRUE(p.report()->closed());
  EXPECT_TRUE(p.report()->manifold());
  auto op = p.operators(LaplacianKind::Cotan);
  ASSERT_TRUE(op.ok()) << op.error().message;
  EXPECT_EQ(op.value()->kind, LaplacianKind::IntrinsicDelaunay);
  EXPECT_EQ(op.value()->negativeWeightsAfter, 0u);
  ASSERT_FALSE(p.log().empty());
  EXPECT_NE(p.log().back().detail.find("zero area"), std::string::npos) << p.log().back().detail;
  EXPECT_NE(p.log().back().detail.find("intrinsic Delaunay instead of cotan"), std::string::npos);
  const std::size_t logged = p.log().size();
  ASSERT_TRUE(p.operators(LaplacianKind::Cotan).ok());
  EXPECT_EQ(p.log().size(), logged) << "the fallback is cached under the kind that was asked for";
  // The eigenfields are finite, so the rest of the method runs on them.
  EigenParams e;
  e.k = 8;
  auto basis = p.eigenbasis(e);
  ASSERT_TRUE(basis.ok()) << basis.error().message;
  EXPECT_TRUE(basis.value()->vectors.allFinite());
  // A plain cotan build still names the face.
  auto plain = buildOperators(*p.mesh(), LaplacianKind::Cotan);
  ASSERT_FALSE(plain.ok());
  EXPECT_EQ(plain.error().code, ErrorCode::BadFace);
}

// The reference surface: built once per mesh and kept (prepared on a second thread or not, the
// same kind of answer), rebuilt after a new mesh; one a caller holds keeps its own mesh alive.
TEST(Pipeline, KeepsTheReferenceSurfaceWithTheMesh) {
  Pipeline p;
  EXPECT_FALSE(p.referenceSurface().ok());  // no mesh yet
  ASSERT_TRUE(p.setMesh(makeTorus(30, 15)).ok());
  p.prepareReferenceSurface();
  p.prepareReferenceSurface();  // a second call while the first build runs changes nothing
  auto a = p.referenceSurface();
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = p.referenceSurface();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a.value().get(), b.value().get());
  EXPECT_EQ(&a.value()->mesh(), p.mesh().get());
  p.prepareReferenceSurface();  // already there: nothing to do
  EXPECT_EQ(p.referenceSurface().value().get(), a.value().get());
  ASSERT_TRUE(p.setMesh(makeIcosphere(2)).ok());
  auto c = p.referenceSurface();  // not prepared: built here
  ASSERT_TRUE(c.ok());
  EXPECT_NE(c.value().get(), a.value().get());
  EXPECT_EQ(c.value()->mesh().vertexCount(), p.mesh()->vertexCount());
  EXPECT_EQ(a.value()->mesh().vertexCount(), makeTorus(30, 15).vertexCount());  // still the torus
  // A new mesh while a prepared build may still run: that build is waited for and dropped.
  ASSERT_TRUE(p.setMesh(makeTorus(20, 10)).ok());
  p.prepareReferenceSurface();
  ASSERT_TRUE(p.setMesh(makeTorus(24, 12)).ok());
  auto d = p.referenceSurface();
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(&d.value()->mesh(), p.mesh().get());
  EXPECT_EQ(d.value()->mesh().vertexCount(), makeTorus(24, 12).vertexCount());
}

// The target search's cell counts of many fields (extracted on two threads, none kept) are
// what each field's own complex and level give; a field whose level fails says why and the
// others are unaffected; one log entry for all; a range outside the basis is an error.
TEST(Pipeline, FieldCellsAreEachFieldsOwnComplexAtItsLevel) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeTorus(40, 20)).ok());
  EigenParams ep;
  ep.k = 30;
  auto stepsOf = [](const PersistenceHierarchy& h) -> Result<std::size_t> { return autoSteps(h).steps; };
  p.clearLog();
  auto all = p.fieldCells(ep, 3, 29, stepsOf);
  ASSERT_TRUE(all.ok()) << all.error().message;
  ASSERT_EQ(all->size(), 27u);
  std::size_t complexes = 0;
  for (const auto& e : p.log()) {
    EXPECT_NE(e.stage, "complex");
    complexes += e.stage == "complexes";
  }
  EXPECT_EQ(complexes, 1u);
  EXPECT_EQ(p.hierarchy(), nullptr) << "no complex is kept";
  int counted = 0;
  for (const Pipeline::FieldCells& f : *all) {
    ASSERT_TRUE(p.complex(ep, f.field).ok());
    const std::size_t own = cellsAtLevel(*p.hierarchy(), autoSteps(*p.hierarchy()).steps);
    EXPECT_FALSE(f.error) << "field " << f.field << ": " << f.error->message;
    EXPECT_EQ(f.cells, own) << "field " << f.field;
    counted += own > 0;
  }
  EXPECT_GT(counted, 20);
  // A failing level: odd fields refused, even ones counted as before.
  auto evenOnly = [](const PersistenceHierarchy& h) -> Result<std::size_t> {
    if (h.cancellations.size() % 2 == 1) return Error{ErrorCode::InvalidArgument, "odd"};
    return autoSteps(h).steps;
  };
  auto some = p.fieldCells(ep, 3, 29, evenOnly);
  ASSERT_TRUE(some.ok());
  int refused = 0;
  for (std::size_t i = 0; i < some->size(); ++i) {
    const auto &f = (*some)[i], &g = (*all)[i];
    EXPECT_EQ(f.field, g.field);
    if (f.error) {
      EXPECT_EQ(f.error->message, "odd");
      ++refused;
    } else {
      EXPECT_EQ(f.cells, g.cells) << "field " << f.field;
    }
  }
  EXPECT_GT(refused, 0);
  EXPECT_LT(refused, 27);
  auto outside = p.fieldCells(ep, 3, 40, stepsOf);
  ASSERT_FALSE(outside.ok());
  EXPECT_EQ(outside.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(outside.error().message.find("3..40"), std::string::npos) << outside.error().message;
  auto none = p.fieldCells(ep, 5, 4, stepsOf);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

namespace {
// m with its faces in a shuffled order (a fixed seed), each face's corners kept.
Mesh shuffledFaces(const Mesh& m) {
  std::vector<std::size_t> order(m.faceCount());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937 random(7);
  std::shuffle(order.begin(), order.end(), random);
  Mesh out = m;
  for (std::size_t f = 0; f < order.size(); ++f)
    for (int k = 0; k < 3; ++k) out.indices[3 * f + k] = m.corner(order[f], k);
  return out;
}
}  // namespace

// Faces that come scattered (the faces around a vertex far apart in the numbering) are
// renumbered along a Morton curve, vertices and corners kept, faceOrder() naming each face's
// given number; faces in a local order, or a mesh with a degenerate face, keep theirs. The
// renumbered mesh remeshes into the same layout as the ordered one.
TEST(Pipeline, ScatteredFacesAreRenumberedAlongACurve) {
  const Mesh torus = makeTorus(80, 40);
  ASSERT_GT(torus.faceCount(), 4096u);
  Pipeline ordered;
  ASSERT_TRUE(ordered.setMesh(torus).ok());
  EXPECT_TRUE(ordered.faceOrder().empty()) << "the generated torus comes in rings";
  EXPECT_EQ(ordered.mesh()->indices, torus.indices);
  EXPECT_EQ(ordered.log().back().detail.find("renumbered"), std::string::npos);

  const Mesh shuffled = shuffledFaces(torus);
  Pipeline p;
  ASSERT_TRUE(p.setMesh(shuffled).ok());
  const std::vector<int32_t>& order = p.faceOrder();
  ASSERT_EQ(order.size(), shuffled.faceCount());
  std::vector<int32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t f = 0; f < sorted.size(); ++f) ASSERT_EQ(sorted[f], static_cast<int32_t>(f)) << "not a permutation";
  const Mesh& m = *p.mesh();
  EXPECT_EQ(m.positions, shuffled.positions);
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(m.corner(f, k), shuffled.corner(static_cast<std::size_t>(order[f]), k)) << "face " << f;
  EXPECT_NE(p.log().back().detail.find("renumbered along a Morton curve"), std::string::npos) << p.log().back().detail;
  // Consecutive faces now lie near each other: their centres a few edges apart, not across the torus.
  auto medianGap = [&](const Mesh& x) {
    std::vector<double> gaps;
    for (std::size_t f = 0; f + 1 < x.faceCount(); ++f) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) {
        const double ca = (x.position(x.corner(f, 0))[a] + x.position(x.corner(f, 1))[a] + x.position(x.corner(f, 2))[a]) / 3;
        const double cb = (x.position(x.corner(f + 1, 0))[a] + x.position(x.corner(f + 1, 1))[a] + x.position(x.corner(f + 1, 2))[a]) / 3;
        d2 += (cb - ca) * (cb - ca);
      }
      gaps.push_back(std::sqrt(d2));
    }
    std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
    return gaps[gaps.size() / 2];
  };
  EXPECT_LT(medianGap(m), 0.1 * medianGap(shuffled));
  // Set again, the renumbered mesh counts as ordered.
  Pipeline again;
  ASSERT_TRUE(again.setMesh(m).ok());
  EXPECT_TRUE(again.faceOrder().empty());

  // The same layout: the same quads and irregular vertices; the angles within 3 % (the
  // relaxation's floating-point sums run in another order).
  RemeshParams params;
  params.field = 8;
  params.d = 4;
  auto a = remesh(ordered, params);
  auto b = remesh(p, params);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_TRUE(b->valid);
  EXPECT_EQ(b->quality.faces, a->quality.faces);
  EXPECT_EQ(b->quality.irregularVertices, a->quality.irregularVertices);
  ASSERT_TRUE(a->quality.angleMeanDeviationDeg && b->quality.angleMeanDeviationDeg);
  EXPECT_NEAR(*b->quality.angleMeanDeviationDeg, *a->quality.angleMeanDeviationDeg, 0.03 * *a->quality.angleMeanDeviationDeg);

  // A degenerate face: the numbers stay (the operators' log names the face by its number).
  Pipeline degenerate;
  ASSERT_TRUE(degenerate.setMesh(shuffledFaces(torusWithSliver())).ok());
  EXPECT_EQ(degenerate.report()->degenerateFaces, 1u);
  EXPECT_TRUE(degenerate.faceOrder().empty());
}
