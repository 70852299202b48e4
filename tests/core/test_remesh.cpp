// The remeshing stages (optimize, parameterize, resample) and the whole method: on generated
// closed surfaces of genus 0-3 the output is a pure-quad, closed, manifold, consistently
// oriented mesh of the input's genus with no valence-2 vertex; with the default relaxation and
// the target search, no quad is inverted. Plus the base complex's invariants, the caching of
// the stages, orientation and the error paths.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <regex>
#include <set>
#include <tuple>

#include "../../core/src/detail/cell_disk.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/optimize.hpp"
#include "eigenquad/pipeline.hpp"
#include "eigenquad/quad_ops.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/quadrangulate.hpp"
#include "eigenquad/remesh.hpp"
#include "quad_meshes.hpp"

using namespace eigenquad;
using eigenquad::testing::sameFacesUpToRotation;

namespace {

struct Surface {
  const char* name;
  Mesh mesh;
};

std::vector<Surface> surfaces() {
  return {{"torus", makeTorus(60, 30)},
          {"genus1", makeGenusSurface(1, 6, 2)},
          {"genus2", makeGenusSurface(2, 6, 2)},
          {"genus3", makeGenusSurface(3, 6, 2)},
          {"sphere", makeIcosphere(4)}};
}

long genusOf(const Mesh& m) { return analyzeMesh(m).value().genus; }

// Signed volume (divergence theorem); quads split along their 0-2 diagonal.
double signedVolume(const Mesh& m) {
  double v = 0;
  auto tri = [&](int32_t a, int32_t b, int32_t c) {
    const auto p = m.position(a), q = m.position(b), r = m.position(c);
    v += (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) + p[2] * (q[0] * r[1] - q[1] * r[0])) / 6;
  };
  for (std::size_t f = 0; f < m.faceCount(); ++f) {
    tri(m.corner(f, 0), m.corner(f, 1), m.corner(f, 2));
    if (m.degree == 4) tri(m.corner(f, 0), m.corner(f, 2), m.corner(f, 3));
  }
  return v;
}

void expectQuadSurface(const QuadQuality& q, long genus, const std::string& what) {
  EXPECT_TRUE(q.pureQuad) << what;
  EXPECT_TRUE(q.closed) << what;
  EXPECT_TRUE(q.manifold) << what;
  EXPECT_TRUE(q.oriented) << what;
  EXPECT_EQ(q.genus, genus) << what;
  EXPECT_EQ(q.valence2Vertices, 0u) << what;
  EXPECT_GT(q.faces, 0u) << what;
}

// The base complex's invariants, merged saddles included: arcs are simple, end at their
// critical points and share no node but their ends; every saddle of valence v is a corner of
// v cells (cells = sum of valences / 2); the Morse relation counts a saddle of valence v as
// v / 2 - 1 simple saddles; each cell's sides are arcs of its corners.
void expectValidBase(const OptimizedComplex& b, long chi, const std::string& what) {
  long saddleIndex = 0, corners = 0;
  for (const auto& cp : b.criticalPoints)
    if (cp.type == CriticalType::Saddle) {
      EXPECT_TRUE(cp.valence == 4 || cp.valence == 6) << what;
      saddleIndex += cp.valence / 2 - 1;
      corners += cp.valence;
    }
  EXPECT_EQ(static_cast<long>(b.cells.size()) * 2, corners) << what;
  EXPECT_EQ(b.minima - saddleIndex + b.maxima, chi) << what;
  std::set<int32_t> critical;
  for (const auto& cp : b.criticalPoints) critical.insert(cp.node);
  std::vector<int> use(b.positions.size() / 3, 0), arcsAt(b.criticalPoints.size(), 0);
  for (const BaseArc& a : b.arcs) {
    ASSERT_GE(a.nodes.size(), 2u) << what;
    EXPECT_EQ(a.nodes.front(), b.criticalPoints[a.saddle].node) << what;
    EXPECT_EQ(a.nodes.back(), b.criticalPoints[a.extremum].node) << what;
    EXPECT_EQ(b.criticalPoints[a.extremum].type, a.kind == ArcKind::Descending ? CriticalType::Minimum : CriticalType::Maximum) << what;
    ++arcsAt[a.saddle];
    for (std::size_t i = 1; i + 1 < a.nodes.size(); ++i) {
      EXPECT_EQ(critical.count(a.nodes[i]), 0u) << what;
      ++use[a.nodes[i]];
    }
  }
  if (!use.empty()) EXPECT_LE(*std::max_element(use.begin(), use.end()), 1) << what;
  for (std::size_t s = 0; s < b.criticalPoints.size(); ++s)
    if (b.criticalPoints[s].type == CriticalType::Saddle) EXPECT_EQ(arcsAt[s], b.criticalPoints[s].valence) << what;
  for (const BaseCell& c : b.cells) {
    EXPECT_EQ(b.arcs[c.sideArc[0]].saddle, c.saddleA) << what;
    EXPECT_EQ(b.arcs[c.sideArc[1]].saddle, c.saddleA) << what;
    EXPECT_EQ(b.arcs[c.sideArc[2]].saddle, c.saddleB) << what;
    EXPECT_EQ(b.arcs[c.sideArc[3]].saddle, c.saddleB) << what;
    EXPECT_EQ(b.arcs[c.sideArc[0]].extremum, c.minimum) << what;
    EXPECT_EQ(b.arcs[c.sideArc[1]].extremum, c.maximum) << what;
  }
}

}  // namespace

// Every eigenfield whose base complex can be built gives a valid quad surface (no relaxation:
// the plain d x d resampling of the paper), and most fields can be built.
TEST(Remesh, EveryFieldGivesAClosedQuadSurfaceOfTheRightGenus) {
  for (const Surface& s : surfaces()) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    const long genus = genusOf(s.mesh);
    int built = 0, tried = 0;
    for (int field = 4; field <= 24; field += 2) {
      EigenParams ep;
      ep.k = 25;
      auto c = p.complex(ep, field);
      ASSERT_TRUE(c.ok()) << c.error().message;
      const LevelChoice choice = autoSteps(*p.hierarchy());
      ++tried;
      auto q = p.quadMesh(choice.steps, 4);
      if (!q) {
        EXPECT_EQ(q.error().code, ErrorCode::Unsupported) << s.name << " field " << field << ": " << q.error().message;
        continue;
      }
      ++built;
      const std::string what = std::string(s.name) + " field " + std::to_string(field);
      auto quality = measureQuadMesh(q.value()->mesh, &s.mesh);
      ASSERT_TRUE(quality.ok());
      expectQuadSurface(*quality, genus, what);
      const std::size_t cells = p.optimized(choice.steps).value()->cells.size();
      // d^2 quads per cell, minus one per collapsed doublet or slit tip.
      EXPECT_LE(quality->faces, cells * 16) << what;
      EXPECT_GE(quality->faces + static_cast<std::size_t>(q.value()->collapsedDoublets) + cells, cells * 16) << what;
      // The input's orientation: the signed volume keeps its sign.
      EXPECT_GT(signedVolume(q.value()->mesh) * signedVolume(s.mesh), 0) << what;
      // Every vertex the grid put on the surface is close to it (the interior points are
      // interpolated on the subdivision's flat triangles).
      EXPECT_LT(*quality->hausdorff, 0.2) << what;
    }
    EXPECT_GE(built * 10, tried * 7) << s.name << ": only " << built << " of " << tried << " fields built";
  }
}

// The product path: choose the field and d for a target, relax; the winner has no inverted quad.
TEST(Remesh, TargetSearchGivesAValidMeshNearTheTarget) {
  for (const Surface& s : surfaces()) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    TargetOptions t;
    t.targetQuads = 800;
    t.lastField = 30;
    auto r = remeshToTarget(p, t, RemeshParams{});
    ASSERT_TRUE(r.ok()) << s.name << ": " << r.error().message;
    const RemeshResult& best = r->best;
    expectQuadSurface(best.quality, genusOf(s.mesh), s.name);
    EXPECT_TRUE(best.valid) << s.name;
    EXPECT_GT(best.quality.scaledJacobianMin.value_or(-1), 0) << s.name;
    EXPECT_NEAR(static_cast<double>(best.quality.faces), 800.0, 0.45 * 800) << s.name;
    EXPECT_LT(*best.quality.hausdorff, 0.1) << s.name;
    bool listed = false;
    for (const auto& x : r->tried) listed = listed || (x.field == best.field && x.remeshed);
    EXPECT_TRUE(listed) << s.name;
    // Layouts of at least kPreferredCells cells come first: a coarser field (larger d) is
    // remeshed only when fewer finer ones are in reach of the target, or none of those is valid.
    const int dPreferred = preferredMaxD(t);
    int finerInReach = 0, coarseRemeshed = 0;
    bool finerValid = false;
    for (const auto& x : r->tried) {
      const bool finer = x.cells > 0 && x.d <= dPreferred;
      if (finer && (x.error.empty() || x.remeshed)) ++finerInReach;
      if (finer && x.remeshed && x.valid) finerValid = true;
      if (!finer && x.remeshed) ++coarseRemeshed;
    }
    if (coarseRemeshed > 0) EXPECT_TRUE(finerInReach < t.candidates || !finerValid) << s.name << ": a coarse field was remeshed first";
    if (finerValid) EXPECT_LE(best.d, dPreferred) << s.name;
    // The winner has the smallest angle / smallest angle + distance / closest distance +
    // 0.5 log2(irregular vertices / fewest) of the valid candidates (distances under 0.5 %
    // counted as 0.5 %, fewer than 8 irregular vertices as 8), recomputed from what `tried` lists.
    double straightest = 1e300, closest = 1e300, fewest = 1e300;
    auto irregular = [](std::size_t n) { return static_cast<double>(std::max<std::size_t>(n, 8)); };
    for (const auto& x : r->tried)
      if (x.remeshed && x.valid) {
        straightest = std::min(straightest, x.angleMeanDeviationDeg), closest = std::min(closest, std::max(x.hausdorff, 0.005));
        fewest = std::min(fewest, irregular(x.irregularVertices));
      }
    auto score = [&](double angle, double hausdorff, std::size_t irr) {
      return angle / std::max(straightest, 1e-6) + std::max(hausdorff, 0.005) / closest + 0.5 * std::log2(irregular(irr) / fewest);
    };
    const double bestScore = score(*best.quality.angleMeanDeviationDeg, *best.quality.hausdorff, best.quality.irregularVertices);
    for (const auto& x : r->tried)
      if (x.remeshed && x.valid)
        EXPECT_LE(bestScore, score(x.angleMeanDeviationDeg, x.hausdorff, x.irregularVertices) + 1e-12) << s.name << ": field " << x.field << " scores lower";
  }
}

// With no last field given the target search's fields reach about N / 64 for N quads (layouts
// down to d ~ 7), never fewer than kMinLastField nor more than kMaxLastField or the mesh has: every
// field of that range is tried, none beyond it.
TEST(Remesh, TargetSearchFieldsScaleWithTheTarget) {
  EXPECT_EQ(autoLastField(800), kMinLastField);
  EXPECT_EQ(autoLastField(4000), 63);
  EXPECT_EQ(autoLastField(10000), 156);
  EXPECT_EQ(autoLastField(50000000), kMaxLastField);
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeTorus(60, 30)).ok());
  for (long quads : {800L, 4000L}) {
    TargetOptions t;
    t.targetQuads = quads;
    t.candidates = 1;
    auto r = remeshToTarget(p, t, RemeshParams{});
    ASSERT_TRUE(r.ok()) << quads << " quads: " << r.error().message;
    std::vector<int> fields;
    for (const auto& x : r->tried) fields.push_back(x.field);
    ASSERT_FALSE(fields.empty());
    EXPECT_EQ(fields.front(), t.firstField) << quads << " quads";
    EXPECT_EQ(fields.back(), autoLastField(quads)) << quads << " quads";
    EXPECT_EQ(fields.size(), static_cast<std::size_t>(autoLastField(quads) - t.firstField + 1)) << quads << " quads";
  }
  Pipeline small;  // 60 vertices: fields up to 58, not 63
  ASSERT_TRUE(small.setMesh(makeTorus(10, 6)).ok());
  TargetOptions t;
  t.targetQuads = 4000;
  t.candidates = 1;
  auto r = remeshToTarget(small, t, RemeshParams{});
  if (r.ok()) {
    ASSERT_FALSE(r->tried.empty());
    EXPECT_EQ(r->tried.back().field, 58);
  } else {
    EXPECT_NE(r.error().message.find("4..58"), std::string::npos) << r.error().message;
  }
  t.lastField = 3;  // below the first field
  auto empty = remeshToTarget(p, t, RemeshParams{});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(empty.error().message.find("4..3"), std::string::npos) << empty.error().message;
}

// The target search's candidates come from two rankings in turn: even with two candidates, the
// finer field whose quad count is nearest the target and the one of most cells among the counts
// in the nearest band of width kTargetBand (of those that did not fail) are both remeshed.
TEST(Remesh, TargetSearchTakesTheNearestAndTheFinestLayout) {
  int differ = 0;
  for (const Surface& s : surfaces()) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    for (long quads : {700, 1500}) {
      TargetOptions t;
      t.targetQuads = quads;
      t.lastField = 30;
      t.candidates = 2;
      auto r = remeshToTarget(p, t, RemeshParams{});
      ASSERT_TRUE(r.ok()) << s.name << ": " << r.error().message;
      const int dPreferred = preferredMaxD(t);
      const TargetResult::Tried* nearest = nullptr;
      const TargetResult::Tried* finest = nullptr;
      auto distanceOf = [&](const TargetResult::Tried& x) {
        return std::abs(static_cast<double>(x.cells) * x.d * x.d - t.targetQuads) / t.targetQuads;
      };
      for (const auto& x : r->tried) {
        if (x.cells == 0 || x.d > dPreferred || distanceOf(x) > t.tolerance || (!x.remeshed && !x.error.empty())) continue;
        if (!nearest || distanceOf(x) < distanceOf(*nearest)) nearest = &x;
        const long band = static_cast<long>(distanceOf(x) / kTargetBand);
        const long finestBand = finest ? static_cast<long>(distanceOf(*finest) / kTargetBand) : 0;
        if (!finest || band < finestBand || (band == finestBand && x.cells > finest->cells) ||
            (band == finestBand && x.cells == finest->cells && distanceOf(x) < distanceOf(*finest)))
          finest = &x;
      }
      ASSERT_TRUE(nearest && finest) << s.name;
      EXPECT_TRUE(nearest->remeshed) << s.name << " at " << quads << " quads: field " << nearest->field << " (nearest count) was not a candidate";
      EXPECT_TRUE(finest->remeshed) << s.name << " at " << quads << " quads: field " << finest->field << " (" << finest->cells << " cells) was not a candidate";
      differ += nearest != finest;
    }
  }
  EXPECT_GT(differ, 1) << "the two rankings agreed on almost every surface: the test says little";
}

// The base complex: arcs share no node but their ends, every cell's four sides are its arcs,
// straightening never lengthens the arcs, 2 cells per saddle.
TEST(Remesh, BaseComplexArcsAreDisjointAndShorter) {
  const Mesh m = makeGenusSurface(2, 6, 2);
  Pipeline p;
  ASSERT_TRUE(p.setMesh(m).ok());
  EigenParams ep;
  ep.band = 14;
  ASSERT_TRUE(p.complex(ep, 14).ok());
  const LevelChoice choice = autoSteps(*p.hierarchy());
  auto o = p.optimized(choice.steps);
  ASSERT_TRUE(o.ok()) << o.error().message;
  const OptimizedComplex& b = *o.value();
  expectValidBase(b, 2 - 2 * 2, "genus2 field 14");
  EXPECT_LE(b.stats.lengthAfter, b.stats.lengthBefore * (1 + 1e-12));
  EXPECT_GT(b.stats.movedArcs, 0);
  // The parameterization puts every patch in the unit square with the corners at its corners.
  auto par = p.parameterization(choice.steps);
  ASSERT_TRUE(par.ok());
  ASSERT_EQ(par.value()->patches.size(), b.cells.size());
  for (std::size_t c = 0; c < b.cells.size(); ++c) {
    const CellPatch& patch = par.value()->patches[c];
    for (double x : patch.uv) {
      EXPECT_GE(x, 0.0);
      EXPECT_LE(x, 1.0);
    }
    for (std::size_t v = 0; v < patch.nodes.size(); ++v)
      if (patch.nodes[v] == b.criticalPoints[b.cells[c].maximum].node) {
        EXPECT_DOUBLE_EQ(patch.uv[2 * v], 1.0);
        EXPECT_DOUBLE_EQ(patch.uv[2 * v + 1], 1.0);
      }
  }
}

// The triangulation each cell is parameterized on (mesh faces far from the arcs merged back
// from their six sub-triangles): it tiles the cell exactly (the same 3D area as the cell's
// sub-triangles), the map is one-to-one (every triangle keeps a positive area in the unit
// square, and the areas there add up to 1), and it has far fewer nodes than the cell's
// sub-triangles have.
TEST(Remesh, ParameterizationTilesEachCellOneToOne) {
  auto area3 = [](const OptimizedComplex& b, int32_t x, int32_t y, int32_t z) {
    const double* p = &b.positions[3 * static_cast<std::size_t>(x)];
    const double* q = &b.positions[3 * static_cast<std::size_t>(y)];
    const double* r = &b.positions[3 * static_cast<std::size_t>(z)];
    const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    return 0.5 * std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  };
  int checkedCells = 0;
  for (const Surface& s : surfaces()) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    for (int field : {6, 12}) {
      EigenParams ep;
      ep.k = 13;
      ASSERT_TRUE(p.complex(ep, field).ok());
      const std::size_t steps = autoSteps(*p.hierarchy()).steps;
      auto o = p.optimized(steps);
      if (!o) continue;  // too coarse for this field
      auto par = p.parameterization(steps);
      ASSERT_TRUE(par.ok()) << s.name << ": " << par.error().message;
      const OptimizedComplex& b = *o.value();
      std::vector<double> cellArea(b.cells.size(), 0.0);
      for (std::size_t t = 0; t < b.triangles.size() / 3; ++t)
        cellArea[b.cellOfTriangle[t]] += area3(b, b.triangles[3 * t], b.triangles[3 * t + 1], b.triangles[3 * t + 2]);
      std::size_t nodes = 0;
      for (std::size_t c = 0; c < b.cells.size(); ++c) {
        const std::string what = std::string(s.name) + " field " + std::to_string(field) + " cell " + std::to_string(c);
        const CellPatch& patch = par.value()->patches[c];
        double area = 0, uvArea = 0, smallest = 1;
        for (std::size_t t = 0; t < patch.triangles.size() / 3; ++t) {
          const int32_t i = patch.triangles[3 * t], j = patch.triangles[3 * t + 1], k = patch.triangles[3 * t + 2];
          area += area3(b, patch.nodes[i], patch.nodes[j], patch.nodes[k]);
          const double* a = &patch.uv[2 * i];
          const double* e = &patch.uv[2 * j];
          const double* f = &patch.uv[2 * k];
          const double signedArea = 0.5 * ((e[0] - a[0]) * (f[1] - a[1]) - (f[0] - a[0]) * (e[1] - a[1]));
          uvArea += signedArea;
          smallest = std::min(smallest, signedArea);
        }
        EXPECT_NEAR(area, cellArea[c], 1e-9 * cellArea[c]) << what;
        EXPECT_GT(smallest, 0) << what;
        EXPECT_NEAR(uvArea, 1.0, 1e-9) << what;
        nodes += patch.nodes.size();
        ++checkedCells;
      }
      // A sub-triangle has half a node on average (6F sub-triangles, 6V = 3F nodes); merged
      // faces leave a sixth of them, plus the nodes along the cells' sides.
      const std::size_t subs = b.triangles.size() / 3;
      std::printf("%s field %d: %zu cells, %zu parameterized nodes for %zu sub-triangles\n", s.name, field, b.cells.size(), nodes, subs);
      EXPECT_LT(static_cast<double>(nodes), 0.3 * static_cast<double>(subs)) << s.name << " field " << field;
    }
  }
  EXPECT_GT(checkedCells, 20);
}

// Two optimizer settings that must give the same base complex, on surfaces of genus 0-3 at
// several fields: the same cell of every sub-triangle, the same arcs, moves and cells. `also`
// checks more on each pair; returns how many pairs were compared.
int expectSameOptimization(const OptimizeOptions& x, const OptimizeOptions& y,
                           const std::function<void(const OptimizedComplex&, const OptimizedComplex&, const std::string&)>& also) {
  int compared = 0;
  for (const Surface& s : surfaces()) {
    Pipeline p;
    EXPECT_TRUE(p.setMesh(s.mesh).ok());
    for (int field : {6, 9, 12, 16}) {
      EigenParams ep;
      ep.k = 17;
      auto complex = p.complex(ep, field);
      if (!complex) {
        ADD_FAILURE() << complex.error().message;
        continue;
      }
      auto level = p.level(autoSteps(*p.hierarchy()).steps);
      if (!level) {
        ADD_FAILURE() << level.error().message;
        continue;
      }
      auto a = optimizeComplex(*complex.value(), level.value(), x);
      auto b = optimizeComplex(*complex.value(), level.value(), y);
      const std::string what = std::string(s.name) + " field " + std::to_string(field);
      EXPECT_EQ(a.ok(), b.ok()) << what;
      if (!a && !b) EXPECT_EQ(a.error().message, b.error().message) << what;
      if (!a || !b) continue;
      EXPECT_EQ(a->cellOfTriangle, b->cellOfTriangle) << what;
      EXPECT_EQ(a->arcs.size(), b->arcs.size()) << what;
      for (std::size_t i = 0; i < std::min(a->arcs.size(), b->arcs.size()); ++i) EXPECT_EQ(a->arcs[i].nodes, b->arcs[i].nodes) << what << " arc " << i;
      EXPECT_EQ(a->stats.movedArcs, b->stats.movedArcs) << what;
      EXPECT_EQ(a->stats.rejectedMoves, b->stats.rejectedMoves) << what;
      EXPECT_EQ(a->cells.size(), b->cells.size()) << what;
      also(*a, *b, what);
      ++compared;
    }
  }
  return compared;
}

// After a refinement the passes reroute the arcs that still share nodes first
// (OptimizeOptions::sharedArcsFirst): on the generated surfaces of genus 1-3, fields that index
// order cannot separate ("arc ... cannot be separated": a neighbour's straightening took the
// room beside a bundle of merged arcs) are built, every field index order builds is built too,
// each gives a valid quad surface, and where no refinement ran the two orders give the same arcs.
TEST(Remesh, SharedArcsFirstSeparateBundlesIndexOrderCannot) {
  OptimizeOptions first, indexOrder;
  indexOrder.sharedArcsFirst = false;
  int builtFirst = 0, builtIndex = 0, unrefined = 0;
  for (const Surface& s : surfaces()) {
    const long genus = genusOf(s.mesh);
    if (genus == 0) continue;
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    for (int field = 4; field <= 16; ++field) {
      EigenParams ep;
      ep.k = 25;
      ASSERT_TRUE(p.complex(ep, field).ok());
      const std::size_t steps = autoSteps(*p.hierarchy()).steps;
      const std::string what = std::string(s.name) + " field " + std::to_string(field);
      auto a = p.optimized(steps, first);
      auto b = p.optimized(steps, indexOrder);
      if (b) {
        EXPECT_TRUE(a.ok()) << what << ": index order builds it, shared arcs first does not: " << a.error().message;
      } else {
        // The failure names the arc, what it shares a node with, where, and the extremum they run into.
        EXPECT_TRUE(std::regex_search(b.error().message,
                                      std::regex("^arc \\d+ cannot be separated from (arc \\d+|a critical point) at subdivision node \\d+ "
                                                 "\\((both run into|one runs into|it runs through it on its way to) the (minimum|maximum) at "
                                                 "subdivision node \\d+, reached by \\d+ arcs")))
            << what << ": " << b.error().message;
      }
      builtFirst += a.ok();
      builtIndex += b.ok();
      if (a && b && a.value()->stats.refinedNodes == 0) {
        ++unrefined;
        ASSERT_EQ(a.value()->arcs.size(), b.value()->arcs.size()) << what;
        for (std::size_t i = 0; i < a.value()->arcs.size(); ++i) EXPECT_EQ(a.value()->arcs[i].nodes, b.value()->arcs[i].nodes) << what << " arc " << i;
      }
      if (!a) continue;
      auto q = p.quadMesh(steps, 4, first);
      ASSERT_TRUE(q.ok()) << what << ": " << q.error().message;
      auto quality = measureQuadMesh(q.value()->mesh, &s.mesh);
      ASSERT_TRUE(quality.ok());
      expectQuadSurface(*quality, genus, what);
    }
  }
  EXPECT_GE(builtFirst, builtIndex + 4) << "shared arcs first built " << builtFirst << " fields, index order " << builtIndex;
  EXPECT_GT(unrefined, 5) << "too few fields without refinement to compare the two orders on";
  std::printf("fields built: shared arcs first %d, index order %d (%d compared without refinement)\n", builtFirst, builtIndex, unrefined);
}

// An icosphere of 2 562 vertices pushed out into limbs: by up to `length` radii where the
// cosine to a direction of `dirs` exceeds `width`, growing as sqrt((cos - width) / span).
Mesh sphereWithLimbs(const std::vector<std::array<double, 3>>& dirs, double length, double width, double span) {
  Mesh m = makeIcosphere(4);
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    double* p = &m.positions[3 * v];
    const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    double grow = 1;
    for (const auto& d : dirs) {
      const double c = (p[0] * d[0] + p[1] * d[1] + p[2] * d[2]) / (r * std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
      if (c > width) grow += length * std::sqrt((c - width) / span);
    }
    for (int a = 0; a < 3; ++a) p[a] *= grow;
  }
  return m;
}

// A sphere with six limbs (an icosphere of 2 562 vertices pushed out by up to `length` radii
// within 32 degrees of six directions): the steepest paths of its eigenfields run along the
// limbs in bundles, as on elephant's trunk and legs.
Mesh limbedSphere(double length) {
  return sphereWithLimbs({{1, 0, 0}, {-0.5, 0.86, 0}, {-0.5, -0.86, 0}, {0, 0, 1}, {0.3, 0.3, -0.9}, {-0.6, 0.2, 0.77}}, length, 0.85, 0.15);
}

// Moves that would take an arc out of its saddle past a neighbouring arc are refused
// (OptimizeOptions::keepSaddleOrder): two generated limbed spheres whose fields then build
// into valid quad surfaces. With such moves allowed, they fail at the end, and the error says
// why from the corners the cell's boundary passes: a cell of two corners (both ascending arcs of
// a saddle into one maximum, nothing between them) and a cell around a slit (a maximum reached
// by one arc). (The old message blamed a too coarse mesh.) The limb directions came from a
// seeded search for such fields.
TEST(Remesh, SaddleOrderKeptAndCellsThatAreNotQuadrilateralsSayWhy) {
  struct Case {
    std::vector<std::array<double, 3>> dirs;
    double length, width;
    int field;
    const char* pattern;
  };
  const std::vector<Case> cases = {
      {{{-0.44706927583415118, -0.1744192059631092, -0.87732947243115356},
        {-0.41127232207039549, -0.78479137536890309, 0.46363517364994017},
        {0.82834149172527249, 0.34830446766738382, 0.43878738688491353},
        {0.57781331005637671, 0.22495818934209602, -0.78455439057443255},
        {0.76306929229886322, 0.21497480407115516, 0.60951709472752302},
        {-0.7788422074245267, -0.59443248457878839, -0.20013704607488136},
        {0.56527520021700617, -0.52374623948166521, -0.63730198858032583},
        {-0.49115264495847738, -0.74339126277860534, -0.45402478982399469}},
       1.5, 0.9, 5,
       "cell [0-9]+ of the base complex has only two corners: both (ascending|descending) arcs of the saddle at subdivision node [0-9]+ "
       "run into the (maximum|minimum) at subdivision node [0-9]+ \\(reached by [0-9]+ arcs\\) with no (minimum|maximum) between them; "
       "choose another field or a larger persistence"},
      {{{-0.55289637168556227, -0.8327630303870529, -0.028483984930358731},
        {0.27271270261158487, -0.74649107500183109, -0.60694221864762021},
        {-0.19143683770665604, -0.98120673611772569, 0.024192522937371504},
        {-0.35743438682858292, -0.38937086065151366, 0.84889987159144664},
        {0.7175604447586672, -0.440659532152745, 0.53937573623650115}},
       3.0, 0.85, 14,
       "cell [0-9]+ of the base complex is not a quadrilateral \\([0-9]+ corners\\): it surrounds the (maximum|minimum) at subdivision "
       "node [0-9]+, reached by a single arc \\(from the saddle at subdivision node [0-9]+\\), a slit inside the cell; choose another field "
       "or a larger persistence"},
  };
  for (const Case& c : cases) {
    const std::string what = "field " + std::to_string(c.field);
    const Mesh mesh = sphereWithLimbs(c.dirs, c.length, c.width, 1 - c.width);
    Pipeline p;
    ASSERT_TRUE(p.setMesh(mesh).ok());
    EigenParams ep;
    ep.k = 32;
    ASSERT_TRUE(p.complex(ep, c.field).ok()) << what;
    const std::size_t steps = autoSteps(*p.hierarchy()).steps;
    OptimizeOptions anyOrder;
    anyOrder.keepSaddleOrder = false;
    auto reordered = p.optimized(steps, anyOrder);
    ASSERT_FALSE(reordered.ok()) << what << ": builds with every move allowed; the case no longer tests the order or the message";
    EXPECT_EQ(reordered.error().code, ErrorCode::Unsupported);
    EXPECT_TRUE(std::regex_match(reordered.error().message, std::regex(c.pattern))) << what << ": " << reordered.error().message;
    auto built = p.optimized(steps, OptimizeOptions{});
    ASSERT_TRUE(built.ok()) << what << ": " << built.error().message;
    EXPECT_EQ(built.value()->stats.cleanupCancellations, 0) << what;
    EXPECT_GT(built.value()->stats.saddleOrderRefusals, 0) << what;
    EXPECT_LE(built.value()->stats.saddleOrderRefusals, built.value()->stats.rejectedMoves) << what;
    auto q = p.quadMesh(steps, 4, OptimizeOptions{});
    ASSERT_TRUE(q.ok()) << what << ": " << q.error().message;
    auto quality = measureQuadMesh(q.value()->mesh, &mesh);
    ASSERT_TRUE(quality.ok());
    expectQuadSurface(*quality, 0, what);
  }
}

// After a refinement, an arc that still shares nodes and whose shortest path was refused
// searches again near its path (OptimizeOptions::corridorRetries): on limbed spheres, fields
// that fail without the retries ("cannot be separated") are built, every field built without
// them is built with them, and each gives a valid quad surface.
TEST(Remesh, CorridorRetriesSeparateBundlesAlongLimbs) {
  OptimizeOptions retries, none;
  none.corridorRetries = false;
  int builtRetries = 0, builtNone = 0, nearPathMoves = 0;
  for (double length : {2.5, 3.0, 3.5, 4.0}) {
    const Mesh mesh = limbedSphere(length);
    Pipeline p;
    ASSERT_TRUE(p.setMesh(mesh).ok());
    for (int field = 4; field <= 8; ++field) {
      EigenParams ep;
      ep.k = 25;
      ASSERT_TRUE(p.complex(ep, field).ok());
      const std::size_t steps = autoSteps(*p.hierarchy()).steps;
      const std::string what = "limbs " + std::to_string(length) + " field " + std::to_string(field);
      auto a = p.optimized(steps, retries);
      auto b = p.optimized(steps, none);
      if (b) {
        EXPECT_TRUE(a.ok()) << what << ": built without retries, not with them: " << a.error().message;
      } else {
        EXPECT_NE(b.error().message.find("cannot be separated"), std::string::npos) << what << ": " << b.error().message;
      }
      builtRetries += a.ok();
      builtNone += b.ok();
      if (b) EXPECT_EQ(b.value()->stats.corridorMoves, 0) << what;
      if (!a) continue;
      nearPathMoves += a.value()->stats.corridorMoves;
      auto q = p.quadMesh(steps, 4, retries);
      ASSERT_TRUE(q.ok()) << what << ": " << q.error().message;
      auto quality = measureQuadMesh(q.value()->mesh, &mesh);
      ASSERT_TRUE(quality.ok());
      expectQuadSurface(*quality, 0, what);
    }
  }
  EXPECT_GE(builtRetries, builtNone + 3) << "with retries " << builtRetries << " fields, without " << builtNone;
  EXPECT_GE(nearPathMoves, builtRetries - builtNone) << "every field the retries rescued needs a move they found";
}

// The optimizer's shortcut for moves between two simple quad cells (relabel only between the
// old and the new path) gives exactly what the general move gives.
TEST(Remesh, QuickMovesGiveTheGeneralMovesResult) {
  OptimizeOptions quick, general;
  general.quickMoves = false;
  int quickTotal = 0;
  const int compared = expectSameOptimization(quick, general, [&](const OptimizedComplex& a, const OptimizedComplex& b, const std::string& what) {
    EXPECT_EQ(b.stats.quickMoves, 0) << what;
    quickTotal += a.stats.quickMoves;
  });
  EXPECT_GT(compared, 10);
  EXPECT_GT(quickTotal, 10) << "the shortcut was hardly taken: the comparison says little";
}

// Skipping the searches of arcs whose cells changed only out of the search's reach
// (OptimizeOptions::reuseSearches) gives the arcs that searching them again gives.
TEST(Remesh, ReusedSearchesGiveTheSearchedResult) {
  OptimizeOptions reuse, search;
  search.reuseSearches = false;
  int fewer = 0;
  const int compared = expectSameOptimization(reuse, search, [&](const OptimizedComplex& a, const OptimizedComplex& b, const std::string& what) {
    EXPECT_EQ(a.stats.passes, b.stats.passes) << what;
    EXPECT_LE(a.stats.searches, b.stats.searches) << what;
    fewer += a.stats.searches < b.stats.searches;
  });
  EXPECT_GT(compared, 10);
  EXPECT_GT(fewer, 3) << "no search was saved: the comparison says little";
}

// Answering "no path" when the search's end has no neighbour that may carry the path
// (OptimizeOptions::checkEntry) gives what running those searches gives.
TEST(Remesh, EntryCheckGivesTheSearchedResult) {
  OptimizeOptions checked, searched;
  searched.checkEntry = false;
  int answered = 0;
  const int compared = expectSameOptimization(checked, searched, [&](const OptimizedComplex& a, const OptimizedComplex& b, const std::string& what) {
    EXPECT_EQ(a.stats.passes, b.stats.passes) << what;
    EXPECT_EQ(a.stats.searches, b.stats.searches) << what;
    EXPECT_EQ(b.stats.unenterable, 0) << what;
    answered += a.stats.unenterable;
  });
  EXPECT_GT(compared, 10);
  EXPECT_GT(answered, 3) << "the check never answered a search: the comparison says little";
}

// Two base complexes are the same, field by field (arcs and snapshots, cells, statistics).
void expectSameComplex(const OptimizedComplex& a, const OptimizedComplex& b, const std::string& what) {
  auto sameArcs = [](const std::vector<BaseArc>& x, const std::vector<BaseArc>& y, const std::string& which) {
    ASSERT_EQ(x.size(), y.size()) << which;
    for (std::size_t i = 0; i < x.size(); ++i) {
      EXPECT_EQ(x[i].nodes, y[i].nodes) << which << " arc " << i;
      EXPECT_EQ(x[i].saddle, y[i].saddle) << which << " arc " << i;
      EXPECT_EQ(x[i].extremum, y[i].extremum) << which << " arc " << i;
      EXPECT_EQ(x[i].length, y[i].length) << which << " arc " << i;
    }
  };
  EXPECT_EQ(a.positions, b.positions) << what;
  EXPECT_EQ(a.triangles, b.triangles) << what;
  EXPECT_EQ(a.adjacency, b.adjacency) << what;
  EXPECT_EQ(a.cellOfTriangle, b.cellOfTriangle) << what;
  EXPECT_EQ(a.arcEdge, b.arcEdge) << what;
  EXPECT_EQ(a.meshFaces, b.meshFaces) << what;
  ASSERT_EQ(a.criticalPoints.size(), b.criticalPoints.size()) << what;
  for (std::size_t c = 0; c < a.criticalPoints.size(); ++c) {
    EXPECT_EQ(a.criticalPoints[c].node, b.criticalPoints[c].node) << what;
    EXPECT_EQ(a.criticalPoints[c].raw, b.criticalPoints[c].raw) << what;
    EXPECT_EQ(a.criticalPoints[c].valence, b.criticalPoints[c].valence) << what;
  }
  sameArcs(a.arcs, b.arcs, what);
  sameArcs(a.snapshots.beforeRerouting, b.snapshots.beforeRerouting, what + " (before rerouting)");
  sameArcs(a.snapshots.afterMerging, b.snapshots.afterMerging, what + " (after merging)");
  EXPECT_EQ(a.snapshots.mergedAway, b.snapshots.mergedAway) << what;
  ASSERT_EQ(a.cells.size(), b.cells.size()) << what;
  for (std::size_t c = 0; c < a.cells.size(); ++c) {
    const BaseCell &x = a.cells[c], &y = b.cells[c];
    EXPECT_EQ(std::make_tuple(x.minimum, x.maximum, x.saddleA, x.saddleB, x.triangles),
              std::make_tuple(y.minimum, y.maximum, y.saddleA, y.saddleB, y.triangles)) << what << " cell " << c;
    for (int k = 0; k < 4; ++k) EXPECT_EQ(x.sideArc[k], y.sideArc[k]) << what << " cell " << c;
  }
  const OptimizeStats &u = a.stats, &v = b.stats;
  EXPECT_EQ(std::make_tuple(u.cleanupCancellations, u.passes, u.movedArcs, u.quickMoves, u.rejectedMoves, u.searches, u.refinedNodes,
                            u.splitEdges, u.mergedSlivers),
            std::make_tuple(v.cleanupCancellations, v.passes, v.movedArcs, v.quickMoves, v.rejectedMoves, v.searches, v.refinedNodes,
                            v.splitEdges, v.mergedSlivers)) << what;
  EXPECT_EQ(u.lengthBefore, v.lengthBefore) << what;
  EXPECT_EQ(u.lengthAfter, v.lengthAfter) << what;
}

// The optimizer's renumbering of the work mesh for memory locality (OptimizeOptions::
// localityOrder) changes where things are kept, not what comes out: the same complex, numbered as
// the subdivision, with or without it.
TEST(Remesh, LocalityOrderGivesTheSubdivisionOrdersResult) {
  OptimizeOptions ordered, plain;
  ordered.keepSnapshots = plain.keepSnapshots = true;  // as the web page asks: they are numbered back too
  plain.localityOrder = false;
  int split = 0, merged = 0;
  const int compared = expectSameOptimization(ordered, plain, [&](const OptimizedComplex& a, const OptimizedComplex& b, const std::string& what) {
    expectSameComplex(a, b, what);
    split += a.stats.splitEdges > 0;
    merged += !a.snapshots.mergedAway.empty();
  });
  EXPECT_GT(compared, 10);
  EXPECT_GT(split, 3) << "no bridge was split: the splits' order was not compared";
  EXPECT_GT(merged, 0) << "no sliver was merged: mergedAway was not compared";
}

// After sliver merging the cells are renumbered from the labels the merges left
// (OptimizeOptions::relabelAfterMerging false): the complex that flooding the work mesh afresh gives.
TEST(Remesh, RenumberedCellsAfterMergingAreTheRelabelledOnes) {
  OptimizeOptions renumbered, relabelled;
  renumbered.keepSnapshots = relabelled.keepSnapshots = true;
  renumbered.sliverRatio = relabelled.sliverRatio = 0.5;  // more merges to compare
  relabelled.relabelAfterMerging = true;
  int merged = 0;
  const int compared = expectSameOptimization(renumbered, relabelled, [&](const OptimizedComplex& a, const OptimizedComplex& b, const std::string& what) {
    expectSameComplex(a, b, what);
    merged += a.stats.mergedSlivers > 0;
  });
  EXPECT_GT(compared, 10);
  EXPECT_GT(merged, 3) << "too few fields with merges: the renumbering was hardly compared";
}

// A refinement splits the bridges only where the arcs that still share nodes search
// (OptimizeOptions::splitBridgesEverywhere false): every field that splitting all of them
// separates is separated too, into a valid quad surface, with fewer splits and searches, and a
// complex as short within 1 %.
TEST(Remesh, RefinementSplitsBridgesOnlyNearCrowdedArcs) {
  OptimizeOptions near, everywhere;
  everywhere.splitBridgesEverywhere = true;
  int refined = 0, fewer = 0;
  for (const Surface& s : surfaces()) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    const long genus = genusOf(s.mesh);
    for (int field = 4; field <= 24; field += 2) {
      EigenParams ep;
      ep.k = 25;
      ASSERT_TRUE(p.complex(ep, field).ok());
      const std::size_t steps = autoSteps(*p.hierarchy()).steps;
      const std::string what = std::string(s.name) + " field " + std::to_string(field);
      auto all = p.optimized(steps, everywhere);
      if (!all || all.value()->stats.refinedNodes == 0) continue;
      auto a = p.optimized(steps, near);
      ASSERT_TRUE(a.ok()) << what << ": splitting every bridge separates the arcs, splitting near them does not: " << a.error().message;
      ++refined;
      const OptimizeStats &u = a.value()->stats, &v = all.value()->stats;
      EXPECT_LE(u.splitEdges, v.splitEdges) << what;
      EXPECT_LE(u.searches, v.searches) << what;
      EXPECT_NEAR(u.lengthAfter, v.lengthAfter, 0.01 * v.lengthAfter) << what;
      fewer += u.splitEdges < v.splitEdges && u.searches < v.searches;
      auto q = p.quadMesh(steps, 4, near);
      ASSERT_TRUE(q.ok()) << what << ": " << q.error().message;
      auto quality = measureQuadMesh(q.value()->mesh, &s.mesh);
      ASSERT_TRUE(quality.ok());
      expectQuadSurface(*quality, genus, what);
    }
  }
  EXPECT_GT(refined, 3) << "too few fields needed a refinement: the two were hardly compared";
  EXPECT_GT(fewer, 2) << "splitting near the crowded arcs saved neither splits nor searches";
  std::printf("refined fields %d, with fewer splits and searches %d\n", refined, fewer);
}

// A work mesh prepared once per mesh (prepareWorkMesh, from subdivideMesh) gives every field's
// optimization the complex that building its own gives; one of another mesh (the same counts,
// vertices moved) or of the other order is not used. subdivideMesh is each complex's subdivision.
TEST(Remesh, PreparedWorkMeshGivesTheBuiltOnesResult) {
  OptimizeOptions options;
  options.keepSnapshots = true;
  int compared = 0, split = 0;
  for (const Surface& s : surfaces()) {
    auto sd = subdivideMesh(s.mesh);
    ASSERT_TRUE(sd.ok()) << s.name << ": " << sd.error().message;
    const std::shared_ptr<const WorkMesh> work = prepareWorkMesh(sd.value());
    EXPECT_GT(workMeshBytes(*work), 300 * s.mesh.faceCount()) << s.name;
    Mesh moved = s.mesh;  // the same topology and counts, other vertex positions
    for (double& x : moved.positions) x *= 1.5;
    const std::shared_ptr<const WorkMesh> other = prepareWorkMesh(subdivideMesh(moved).value());
    Mesh rotated = s.mesh;  // the same node positions (vertices, midpoints, centres), each face's corners rotated
    for (std::size_t f = 0; f < rotated.faceCount(); ++f)
      std::rotate(rotated.indices.begin() + 3 * f, rotated.indices.begin() + 3 * f + 1, rotated.indices.begin() + 3 * f + 3);
    const std::shared_ptr<const WorkMesh> turned = prepareWorkMesh(subdivideMesh(rotated).value());
    const std::shared_ptr<const WorkMesh> unordered = prepareWorkMesh(sd.value(), false);
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    for (int field : {6, 12}) {
      EigenParams ep;
      ep.k = 13;
      auto complex = p.complex(ep, field);
      ASSERT_TRUE(complex.ok()) << complex.error().message;
      const Subdivision& own = complex.value()->subdivision;
      const std::string what = std::string(s.name) + " field " + std::to_string(field);
      EXPECT_EQ(sd->positions, own.positions) << what;
      EXPECT_EQ(sd->triangles, own.triangles) << what;
      EXPECT_EQ(sd->edgeVertices, own.edgeVertices) << what;
      EXPECT_EQ(sd->sideTwin, own.sideTwin) << what;
      auto level = p.level(autoSteps(*p.hierarchy()).steps);
      ASSERT_TRUE(level.ok()) << what;
      auto built = optimizeComplex(*complex.value(), level.value(), options);
      auto prepared = optimizeComplex(*complex.value(), level.value(), options, work.get());
      auto wrongMesh = optimizeComplex(*complex.value(), level.value(), options, other.get());
      auto wrongOrder = optimizeComplex(*complex.value(), level.value(), options, unordered.get());
      auto wrongFaces = optimizeComplex(*complex.value(), level.value(), options, turned.get());
      ASSERT_EQ(built.ok(), prepared.ok()) << what;
      ASSERT_EQ(built.ok(), wrongMesh.ok()) << what;
      ASSERT_EQ(built.ok(), wrongOrder.ok()) << what;
      ASSERT_EQ(built.ok(), wrongFaces.ok()) << what;
      if (!built) continue;
      EXPECT_FALSE(built->stats.preparedWorkMesh) << what;
      EXPECT_TRUE(prepared->stats.preparedWorkMesh) << what << ": the prepared work mesh was not used";
      EXPECT_FALSE(wrongMesh->stats.preparedWorkMesh) << what << ": another mesh's work mesh was used";
      EXPECT_FALSE(wrongOrder->stats.preparedWorkMesh) << what << ": the other order's work mesh was used";
      EXPECT_FALSE(wrongFaces->stats.preparedWorkMesh) << what << ": the rotated faces' work mesh was used";
      expectSameComplex(*built, *prepared, what);
      expectSameComplex(*built, *wrongMesh, what + " (another mesh's work mesh)");
      expectSameComplex(*built, *wrongOrder, what + " (the other order's work mesh)");
      expectSameComplex(*built, *wrongFaces, what + " (the rotated faces' work mesh)");
      split += built->stats.splitEdges > 0;
      ++compared;
    }
  }
  EXPECT_GT(compared, 6);
  EXPECT_GT(split, 2) << "no bridge was split: the copied work mesh's room for splits was not tried";
  // The subdivision of a mesh that is no closed surface: the extraction's error.
  Mesh open = makeIcosphere(2);
  open.indices.resize(open.indices.size() - 3);
  auto bad = subdivideMesh(open);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("boundary"), std::string::npos) << bad.error().message;
}

// The pipeline keeps one topology and one work mesh for every field and level of its mesh: the
// first complex and the first optimization log them, later ones (another level, another field)
// do not build them again; a new mesh does.
TEST(Pipeline, KeepsTheWorkMeshForEveryFieldOfTheMesh) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeGenusSurface(2, 6, 2)).ok());
  EigenParams ep;
  ep.k = 13;
  auto counted = [&](const char* stage) {
    return std::count_if(p.log().begin(), p.log().end(), [&](const StageLogEntry& e) { return e.stage == stage; });
  };
  auto count = [&]() {
    EXPECT_EQ(counted("topology"), counted("work mesh")) << "the topology and the work mesh are built as often";
    return counted("work mesh");
  };
  auto complexUsedTopology = [&](int field) {
    auto c = p.complex(ep, field);
    EXPECT_TRUE(c.ok());
    return c.ok() && c.value()->preparedTopology;
  };
  auto optimizedUsedWorkMesh = [&](std::size_t steps) {
    auto o = p.optimized(steps);
    EXPECT_TRUE(o.ok());
    return o.ok() && o.value()->stats.preparedWorkMesh;
  };
  EXPECT_TRUE(complexUsedTopology(6));
  const std::size_t steps = autoSteps(*p.hierarchy()).steps;
  EXPECT_TRUE(optimizedUsedWorkMesh(steps));
  EXPECT_EQ(count(), 1);
  EXPECT_TRUE(optimizedUsedWorkMesh(steps > 0 ? steps - 1 : steps + 1));
  EXPECT_TRUE(complexUsedTopology(9));
  EXPECT_TRUE(optimizedUsedWorkMesh(autoSteps(*p.hierarchy()).steps));
  EXPECT_EQ(count(), 1) << "the work mesh was built again for another level or field";
  ASSERT_TRUE(p.setMesh(makeTorus(40, 20)).ok());
  ASSERT_TRUE(p.complex(ep, 6).ok());
  ASSERT_TRUE(p.optimized(autoSteps(*p.hierarchy()).steps).ok());
  EXPECT_EQ(count(), 2) << "a new mesh kept the old mesh's work mesh";
}

// traceCell (the optimizer's quick disk test) gives buildCellDisk's answer: on every cell of
// base complexes, and on sets that are not disks or not cells (a cell with a hole punched in
// it, a cell missing a boundary triangle, two neighbouring cells, a scattered subset). And
// buildCellDisk's shortcut (a local vertex per node when no node has two outgoing boundary
// half-edges) gives the union-find's disk on every set, field by field.
TEST(Remesh, QuickCellTraceAgreesWithTheCellDisk) {
  int disks = 0, nonDisks = 0;
  for (const Surface& s : surfaces()) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    EigenParams ep;
    ep.k = 13;
    ASSERT_TRUE(p.complex(ep, 12).ok());
    auto o = p.optimized(autoSteps(*p.hierarchy()).steps);
    if (!o) continue;
    const OptimizedComplex& b = *o.value();
    const std::size_t tris = b.triangles.size() / 3, nodes = b.positions.size() / 3;
    std::vector<int32_t> critical(nodes, -1);
    for (std::size_t c = 0; c < b.criticalPoints.size(); ++c) critical[b.criticalPoints[c].node] = static_cast<int32_t>(c);
    auto isCritical = [&](int32_t n) { return critical[n] >= 0; };
    std::vector<std::vector<int32_t>> members(b.cells.size());
    for (std::size_t t = 0; t < tris; ++t) members[b.cellOfTriangle[t]].push_back(static_cast<int32_t>(t));
    std::vector<std::vector<int32_t>> sets;
    for (std::size_t c = 0; c < members.size(); ++c) {
      const std::vector<int32_t>& m = members[c];
      sets.push_back(m);
      std::vector<int32_t> holed = m, notched = m, scattered;
      holed.erase(holed.begin() + static_cast<std::ptrdiff_t>(m.size() / 2));
      notched.erase(notched.begin());
      for (std::size_t i = 0; i < m.size(); i += 3) scattered.push_back(m[i]);
      sets.push_back(holed);
      sets.push_back(notched);
      sets.push_back(scattered);
      if (c + 1 < members.size()) {
        std::vector<int32_t> two = m;
        two.insert(two.end(), members[c + 1].begin(), members[c + 1].end());
        sets.push_back(two);
      }
    }
    std::vector<int32_t> scratch(tris, -1), nodeCount(nodes, 0), nodeLocal(nodes, -1);
    std::vector<char> inCell(tris, 0);
    for (const std::vector<int32_t>& set : sets) {
      const detail::CellDisk d = detail::buildCellDisk(set, b.triangles.data(), b.adjacency.data(), b.arcEdge.data(), scratch, isCritical);
      const detail::CellDisk f =
          detail::buildCellDisk(set, b.triangles.data(), b.adjacency.data(), b.arcEdge.data(), scratch, isCritical, &nodeLocal);
      ASSERT_EQ(f.disk, d.disk) << s.name << ": the shortcut, a set of " << set.size() << " sub-triangles";
      ASSERT_EQ(f.localNode, d.localNode) << s.name;
      ASSERT_EQ(f.tris, d.tris) << s.name;
      ASSERT_EQ(f.loop, d.loop) << s.name;
      ASSERT_EQ(f.cornerAt, d.cornerAt) << s.name;
      const detail::CellShape q = detail::traceCell(set, b.triangles.data(), b.adjacency.data(), b.arcEdge.data(), inCell, nodeCount, isCritical);
      ASSERT_EQ(q.disk, d.disk) << s.name << ": a set of " << set.size() << " sub-triangles";
      (d.disk ? disks : nonDisks) += 1;
      if (!d.disk) continue;
      std::vector<int32_t> corners;
      for (int32_t at : d.cornerAt) corners.push_back(d.localNode[d.loop[at]]);
      ASSERT_EQ(q.corners.size(), corners.size()) << s.name;
      bool rotation = corners.empty();
      for (std::size_t r = 0; r < corners.size() && !rotation; ++r) {
        bool eq = true;
        for (std::size_t k = 0; k < corners.size(); ++k) eq = eq && corners[(r + k) % corners.size()] == q.corners[k];
        rotation = eq;
      }
      EXPECT_TRUE(rotation) << s.name << ": the corners in another order";
    }
    for (int32_t v : nodeCount) ASSERT_EQ(v, 0);
    for (int32_t v : nodeLocal) ASSERT_EQ(v, -1);
    for (int32_t v : scratch) ASSERT_EQ(v, -1);
    for (char v : inCell) ASSERT_EQ(v, 0);
  }
  EXPECT_GT(disks, 20);
  EXPECT_GT(nonDisks, 20);
}

// Sliver merging (Sec. 5.2) forced with a ratio of 1 (every cell whose saddle diagonal is
// shorter than its extremum diagonal): merges happen, each leaves a valid base complex with a
// saddle of valence 6 and a valid quad surface with a valence-6 vertex there; ratio 0 merges
// nothing and the thinnest cell's ratio is reported either way.
TEST(Remesh, SliverMergingGivesValenceSixSaddlesAndValidMeshes) {
  int merges = 0, fewerSearches = 0, straightened = 0;
  for (const Surface& s : surfaces()) {
    Pipeline p;
    ASSERT_TRUE(p.setMesh(s.mesh).ok());
    const long chi = analyzeMesh(s.mesh).value().eulerCharacteristic;
    for (int field = 6; field <= 24; field += 3) {
      EigenParams ep;
      ep.k = 25;
      ASSERT_TRUE(p.complex(ep, field).ok());
      const std::size_t steps = autoSteps(*p.hierarchy()).steps;
      const std::string what = std::string(s.name) + " field " + std::to_string(field);
      OptimizeOptions off;
      off.sliverRatio = 0;
      auto plain = p.optimized(steps, off);
      if (!plain) continue;  // too coarse for this field: not what this test is about
      EXPECT_EQ(plain.value()->stats.mergedSlivers, 0) << what;
      const std::size_t plainCells = plain.value()->cells.size();
      OptimizeOptions all;
      all.sliverRatio = 1.0;
      auto o = p.optimized(steps, all);
      ASSERT_TRUE(o.ok()) << what << ": " << o.error().message;
      const OptimizedComplex& b = *o.value();
      expectValidBase(b, chi, what);
      EXPECT_GT(b.stats.smallestSliverRatio, 0) << what;
      EXPECT_EQ(b.cells.size() + static_cast<std::size_t>(b.stats.mergedSlivers), plainCells) << what;
      if (b.stats.mergedSlivers == 0) continue;
      merges += b.stats.mergedSlivers;
      // After the merges only the merged saddles' arcs (and any sharing a node) are rerouted:
      // fewer searches than straightening every arc again, as short a complex within 1 %, and
      // shorter than the merges left it (their arcs were straightened).
      OptimizeOptions every = all;
      every.straightenAllAfterMerging = true;
      every.keepSnapshots = true;
      auto full = p.optimized(steps, every);
      ASSERT_TRUE(full.ok()) << what << ": " << full.error().message;
      expectValidBase(*full.value(), chi, what + " (every arc straightened after merging)");
      EXPECT_LE(b.stats.searches, full.value()->stats.searches) << what;
      EXPECT_NEAR(b.stats.lengthAfter, full.value()->stats.lengthAfter, 0.01 * full.value()->stats.lengthAfter) << what;
      double merged = 0;
      for (const BaseArc& a : full.value()->snapshots.afterMerging) merged += a.length;
      EXPECT_LE(b.stats.lengthAfter, merged * (1 + 1e-12)) << what;
      fewerSearches += b.stats.searches < full.value()->stats.searches;
      straightened += b.stats.lengthAfter < merged * (1 - 1e-9);
      auto q = p.quadMesh(steps, 4, all);
      ASSERT_TRUE(q.ok()) << what << ": " << q.error().message;
      auto quality = measureQuadMesh(q.value()->mesh, &s.mesh);
      ASSERT_TRUE(quality.ok());
      expectQuadSurface(*quality, genusOf(s.mesh), what);
      const Mesh& m = q.value()->mesh;
      std::vector<int> valence(m.vertexCount(), 0);
      for (std::size_t f = 0; f < m.faceCount(); ++f)
        for (int k = 0; k < 4; ++k) ++valence[m.corner(f, k)];
      for (std::size_t c = 0; c < b.criticalPoints.size(); ++c)
        if (b.criticalPoints[c].type == CriticalType::Saddle) {
          const int32_t v = q.value()->criticalVertex[c];
          ASSERT_GE(v, 0) << what;
          EXPECT_EQ(valence[v], b.criticalPoints[c].valence) << what << ", saddle " << c;
        }
    }
  }
  EXPECT_GT(merges, 0) << "no sliver was merged on any surface at ratio 1";
  EXPECT_GT(fewerSearches, 0) << "rerouting the merged saddles' arcs searched as often as rerouting every arc";
  EXPECT_GT(straightened, 0) << "the merged arcs were never straightened after the merges";
}

// A new d re-runs only the resampling; a new level re-runs optimize and parameterize, not the
// eigensolve or the extraction.
TEST(Remesh, StagesAreCachedByTheirParameters) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeTorus(60, 30)).ok());
  EigenParams ep;
  ep.band = 14;
  ASSERT_TRUE(p.complex(ep, 14).ok());
  ASSERT_TRUE(p.quadMesh(0, 4).ok());
  p.clearLog();
  ASSERT_TRUE(p.quadMesh(0, 6).ok());
  std::vector<std::string> stages;
  for (const auto& e : p.log()) stages.push_back(e.stage);
  EXPECT_EQ(stages, std::vector<std::string>{"resample"});
  p.clearLog();
  ASSERT_TRUE(p.quadMesh(0, 6).ok());
  EXPECT_TRUE(p.log().empty());
  ASSERT_GT(p.hierarchy()->cancellations.size(), 0u);
  p.clearLog();
  (void)p.quadMesh(1, 6);  // may be Unsupported; what it ran is the point
  ASSERT_FALSE(p.log().empty());
  EXPECT_EQ(p.log().front().stage, "level");
  for (const auto& e : p.log()) {
    EXPECT_NE(e.stage, "eigenbasis");
    EXPECT_NE(e.stage, "complex");
  }
}

TEST(Remesh, BadParametersAreErrors) {
  Pipeline p;
  EXPECT_EQ(remesh(p, RemeshParams{}).error().code, ErrorCode::InvalidArgument);  // no mesh
  ASSERT_TRUE(p.setMesh(makeTorus(40, 20)).ok());
  RemeshParams r;
  r.field = 0;
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
  r = RemeshParams{};
  r.relax = -1;
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
  r = RemeshParams{};
  r.subdivide = 7;
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
  r = RemeshParams{};
  r.orthogonalize = -1;  // not skipped as "none": an error
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
  r = RemeshParams{};
  r.orthogonalWeight = std::nan("");
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
  r = RemeshParams{};
  r.autoLevel = false;
  r.persistence = 2;
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
  EigenParams ep;
  ep.band = 8;
  ASSERT_TRUE(p.complex(ep, 8).ok());
  auto q = p.quadMesh(0, 0);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(q.error().message.find("[1, 256]"), std::string::npos) << q.error().message;
  auto level = p.quadMesh(p.hierarchy()->cancellations.size() + 5, 4);
  ASSERT_FALSE(level.ok());
  EXPECT_EQ(level.error().code, ErrorCode::InvalidArgument);
  TargetOptions t;
  t.targetQuads = 0;
  EXPECT_EQ(remeshToTarget(p, t, RemeshParams{}).error().code, ErrorCode::InvalidArgument);
  r = RemeshParams{};
  r.snap = 0.2;
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
  r.snap = std::nan("");
  EXPECT_EQ(remesh(p, r).error().code, ErrorCode::InvalidArgument);
}

// Feature snapping: on a slab of cubes (sharp edges and corners, which a quad grid laid over
// the surface cuts), pulling the nearest corners onto the input vertices the quads miss brings
// the surface closer to the input, and the mesh stays valid with the same connectivity.
TEST(Remesh, SnappingPullsCornersOntoTheFeaturesTheQuadsCut) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeGenusSurface(1, 6, 0)).ok());
  int improved = 0;
  for (int field : {8, 12}) {
    RemeshParams params;
    params.field = field;
    params.d = 6;
    auto plain = remesh(p, params);
    ASSERT_TRUE(plain.ok()) << plain.error().message;
    params.snap = 0.003;
    auto snapped = remesh(p, params);
    ASSERT_TRUE(snapped.ok()) << snapped.error().message;
    const std::string what = "field " + std::to_string(field);
    EXPECT_TRUE(snapped->valid) << what;
    EXPECT_TRUE(sameFacesUpToRotation(snapped->mesh, plain->mesh)) << what;
    EXPECT_EQ(plain->snapped, 0) << what;
    EXPECT_GT(snapped->snapped, 0) << what;
    // Every snapped corner sits exactly on an input vertex (they are locked afterwards).
    const Mesh& input = *p.mesh();
    std::set<std::array<double, 3>> inputPoints;
    for (std::size_t v = 0; v < input.vertexCount(); ++v) inputPoints.insert(input.position(v));
    int onInput = 0;
    for (std::size_t v = 0; v < snapped->mesh.vertexCount(); ++v) onInput += inputPoints.count(snapped->mesh.position(v)) > 0;
    EXPECT_GE(onInput, snapped->snapped) << what;
    const double before = *plain->quality.inputToOutputMax, after = *snapped->quality.inputToOutputMax;
    EXPECT_LE(after, before) << what;
    improved += after < 0.8 * before;
  }
  EXPECT_GE(improved, 1) << "snapping brought no field's quads closer to the cube's edges";
}

// The orthogonality stage after the relaxation and snapping (RemeshParams::orthogonalize): it
// is logged, squares the quads (smaller mean |angle - 90|), keeps the connectivity and
// validity, and leaves the snapped corners and every vertex sharing a quad with one where the
// snapping put them (moving those undid the snap: the distance to the cube's edges grew).
TEST(Remesh, OrthogonalityStageKeepsTheSnappedCornersAndSquaresTheQuads) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeGenusSurface(1, 6, 0)).ok());
  RemeshParams params;
  params.field = 12;
  params.d = 10;
  params.snap = 0.003;
  params.orthogonalize = 0;
  auto plain = remesh(p, params);
  params.orthogonalize = 20;
  auto squared = remesh(p, params);
  ASSERT_TRUE(plain.ok() && squared.ok());
  auto logged = [](const RemeshResult& r) {
    return std::count_if(r.timings.begin(), r.timings.end(), [](const StageLogEntry& e) { return e.stage == "orthogonalize"; });
  };
  EXPECT_EQ(logged(*plain), 0);
  EXPECT_EQ(logged(*squared), 1);
  EXPECT_TRUE(squared->valid);
  EXPECT_EQ(squared->mesh.indices, plain->mesh.indices);
  EXPECT_LT(*squared->quality.angleMeanDeviationDeg, *plain->quality.angleMeanDeviationDeg);
  // What the stage started from: the mesh the run without it ends with.
  EXPECT_FALSE(plain->angleBeforeOrthogonalizeDeg.has_value());
  ASSERT_TRUE(squared->angleBeforeOrthogonalizeDeg.has_value());
  EXPECT_NEAR(*squared->angleBeforeOrthogonalizeDeg, *plain->quality.angleMeanDeviationDeg, 1e-9);
  ASSERT_GT(plain->snapped, 0);
  const Mesh& input = *p.mesh();
  std::set<std::array<double, 3>> inputPoints;
  for (std::size_t v = 0; v < input.vertexCount(); ++v) inputPoints.insert(input.position(v));
  const Mesh& m = plain->mesh;
  std::vector<char> kept(m.vertexCount(), 0);
  for (std::size_t f = 0; f < m.faceCount(); ++f) {
    bool snappedCorner = false;
    for (int k = 0; k < 4; ++k) snappedCorner = snappedCorner || inputPoints.count(m.position(m.corner(f, k))) > 0;
    if (snappedCorner)
      for (int k = 0; k < 4; ++k) kept[m.corner(f, k)] = 1;
  }
  std::size_t held = 0, moved = 0;
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    if (kept[v]) {
      EXPECT_EQ(squared->mesh.position(v), m.position(v)) << "vertex " << v << " at or next to a snapped corner moved";
      ++held;
    } else {
      moved += squared->mesh.position(v) != m.position(v);
    }
  }
  std::printf("%zu vertices, %d snapped, %zu held, %zu of the others moved; mean |angle - 90| %.3f -> %.3f\n", m.vertexCount(), plain->snapped, held,
              moved, *plain->quality.angleMeanDeviationDeg, *squared->quality.angleMeanDeviationDeg);
  EXPECT_GT(held, static_cast<std::size_t>(plain->snapped));
  EXPECT_GT(moved, (m.vertexCount() - held) / 2);
}

// On a smooth ellipsoid (nothing to snap to) a remesh with snapping is never farther from the
// input than one without, as the report measures it: after the diagonal alignment that follows
// the snap. Comparing the snap's rounds without that alignment kept rounds that the alignment
// then left farther (field 16, d 6, tolerance 0.004: 0.45 % -> 1.6 % of the diagonal).
TEST(Remesh, SnappingNeverLeavesTheResultFartherFromTheInput) {
  Mesh ellipsoid = makeIcosphere(3);
  for (std::size_t i = 0; i < ellipsoid.positions.size(); i += 3) ellipsoid.positions[i + 1] *= 0.8, ellipsoid.positions[i + 2] *= 0.6;
  Pipeline p;
  ASSERT_TRUE(p.setMesh(ellipsoid).ok());
  for (int field : {10, 12, 16})
    for (double tolerance : {0.002, 0.004}) {
      RemeshParams params;
      params.field = field;
      params.d = 6;
      params.relax = 10;
      auto plain = remesh(p, params);
      ASSERT_TRUE(plain.ok()) << plain.error().message;
      params.snap = tolerance;
      auto snapped = remesh(p, params);
      ASSERT_TRUE(snapped.ok()) << snapped.error().message;
      EXPECT_LE(*snapped->quality.inputToOutputMax, *plain->quality.inputToOutputMax)
          << "field " << field << ", tolerance " << tolerance;
    }
}

namespace {
// A smooth torus at field 14, d = 4: coarse quads, every one a chord of the surface.
RemeshParams chordTorus(Pipeline& p) {
  EXPECT_TRUE(p.setMesh(makeTorus(96, 48, 1.0, 0.4)).ok());
  RemeshParams params;
  params.field = 14;
  params.d = 4;
  return params;
}
}  // namespace

// The diagonal alignment runs in every remesh (its log entry and count) unless turned off (an
// open component's capped mesh, aligned once reopened), and it only rotates quads' corners.
TEST(Remesh, DiagonalAlignmentRunsUnlessTurnedOff) {
  Pipeline p;
  RemeshParams params = chordTorus(p);
  auto aligned = remesh(p, params);
  ASSERT_TRUE(aligned.ok()) << aligned.error().message;
  auto logged = [](const RemeshResult& r) {
    return std::count_if(r.timings.begin(), r.timings.end(), [](const StageLogEntry& e) { return e.stage == "diagonals"; });
  };
  EXPECT_EQ(logged(*aligned), 1);
  EXPECT_GT(aligned->rotatedQuads, 0);
  params.alignDiagonals = false;
  auto plain = remesh(p, params);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  EXPECT_EQ(logged(*plain), 0);
  EXPECT_EQ(plain->rotatedQuads, 0);
  EXPECT_TRUE(sameFacesUpToRotation(aligned->mesh, plain->mesh));
  EXPECT_NE(aligned->mesh.indices, plain->mesh.indices);
  EXPECT_EQ(aligned->mesh.positions, plain->mesh.positions);
  // The fans along the chosen diagonals lie nearer the input.
  EXPECT_LT(*aligned->quality.inputToOutputMax, *plain->quality.inputToOutputMax);
}

// Fitting (RemeshParams::fit) after the relaxation: same connectivity, still valid, the input's
// farthest points closer on a smooth torus, where every quad is a chord of the surface; the
// stage is logged; a fit outside [0, kMaxFitRounds] is an error.
TEST(Remesh, FittingBringsTheQuadsCloserToTheInput) {
  Pipeline p;
  RemeshParams params = chordTorus(p);
  auto plain = remesh(p, params);
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  params.fit = 3;
  auto fitted = remesh(p, params);
  ASSERT_TRUE(fitted.ok()) << fitted.error().message;
  EXPECT_TRUE(fitted->valid);
  EXPECT_TRUE(sameFacesUpToRotation(fitted->mesh, plain->mesh));
  EXPECT_EQ(plain->fitted.rounds, 0);
  EXPECT_GE(fitted->fitted.rounds, 1);  // a round that brings the quads no closer ends the fit
  EXPECT_LE(fitted->fitted.rounds, 3);
  const double before = *plain->quality.inputToOutputMax, after = *fitted->quality.inputToOutputMax;
  EXPECT_LT(after, 0.8 * before) << "input -> output max " << before << " -> " << after;
  EXPECT_LT(*fitted->quality.hausdorff, *plain->quality.hausdorff);
  EXPECT_TRUE(std::any_of(fitted->timings.begin(), fitted->timings.end(), [](const StageLogEntry& e) { return e.stage == "fit"; }));
  for (int bad : {-1, kMaxFitRounds + 1}) {
    params.fit = bad;
    auto r = remesh(p, params);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("fit must lie in [0, 20]"), std::string::npos) << r.error().message;
  }
}

// Bad snapping options are errors with a sentence.
TEST(Remesh, SnappingOptionsAreChecked) {
  const Mesh reference = makeIcosphere(2);
  const Mesh quads;  // checked options come first
  SnapOptions o;
  o.tolerance = 0;
  auto r = snapToFeatures(quads, reference, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("tolerance"), std::string::npos) << r.error().message;
  o = SnapOptions{};
  o.rounds = 0;
  EXPECT_EQ(snapToFeatures(quads, reference, o).error().code, ErrorCode::InvalidArgument);
  o = SnapOptions{};
  EXPECT_EQ(snapToFeatures(reference, reference, o).error().code, ErrorCode::InvalidArgument);  // not a quad mesh
}

// A sphere's first fields leave one minimum and one maximum once slits are removed: a clear
// Unsupported error, not an empty mesh.
TEST(Remesh, AFieldWithoutCellsIsAClearError) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeIcosphere(3)).ok());
  RemeshParams r;
  r.field = 1;  // a linear function on the sphere: one minimum, one maximum
  auto out = remesh(p, r);
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.error().code, ErrorCode::Unsupported);
  EXPECT_NE(out.error().message.find("saddle"), std::string::npos) << out.error().message;
}

// The real meshes (skipped when ../shared is absent): every closed one-component mesh gives a
// valid quad surface of its genus near 2000 and near 10000 quads (meshes under 3000 vertices
// are midpoint-refined first, as the CLI does). Skipped by the sanitizer build.
class SharedClosedMeshes : public ::testing::TestWithParam<long> {};

TEST_P(SharedClosedMeshes, ValidQuadSurfaceNearTheTarget) {
  const long targetQuads = GetParam();
#ifdef EQ_SANITIZED
  GTEST_SKIP() << "the shared-mesh sweeps (2.5 min natively) are skipped under the sanitizers";
#endif
  const std::filesystem::path dir = EQ_SHARED_MESHES;
  if (!std::filesystem::exists(dir / "fandisk.off")) GTEST_SKIP() << "no shared meshes at " << dir;
  int checked = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    auto read = readMeshFile(entry.path().string());
    if (!read) continue;
    const MeshReport report = analyzeMesh(read->mesh).value();
    if (!report.closed() || !report.manifold() || report.components != 1) continue;  // open and multi-part meshes: issue 7
    const std::string name = entry.path().filename().string() + " at " + std::to_string(targetQuads) + " quads";
    int levels = 0;
    Pipeline p;
    ASSERT_TRUE(p.setMesh(refineCoarseMesh(read->mesh, 3000, levels)).ok()) << name;
    TargetOptions t;
    t.targetQuads = targetQuads;
    auto r = remeshToTarget(p, t, RemeshParams{});
    ASSERT_TRUE(r.ok()) << name << ": " << r.error().message;
    const QuadQuality& q = r->best.quality;
    expectQuadSurface(q, report.genus, name);
    EXPECT_TRUE(r->best.valid) << name << ": min scaled Jacobian " << q.scaledJacobianMin.value_or(-1);
    EXPECT_GT(q.scaledJacobianMin.value_or(-1), 0) << name;
    EXPECT_NEAR(static_cast<double>(q.faces), static_cast<double>(targetQuads), 0.4 * static_cast<double>(targetQuads)) << name;
    ++checked;
  }
  EXPECT_GE(checked, 8) << "expected the 8 closed one-component meshes of the shared set";
}

INSTANTIATE_TEST_SUITE_P(Targets, SharedClosedMeshes, ::testing::Values(2000L, 10000L));

// Several components (issue 7): split by shared vertices, each remeshed on its own, merged;
// the output has as many components as the input, each of its genus.
TEST(RemeshComponents, SplitKeepsEveryFaceOnce) {
  const Mesh a = makeTorus(30, 15), b = makeIcosphere(2);
  const Mesh both = concatenate(a, b);
  const std::vector<Mesh> parts = splitComponents(both);
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].faceCount(), a.faceCount());
  EXPECT_EQ(parts[1].faceCount(), b.faceCount());
  EXPECT_EQ(parts[0].vertexCount(), a.vertexCount());
  EXPECT_EQ(parts[1].vertexCount(), b.vertexCount());
  EXPECT_EQ(parts[1].positions[0], b.positions[0] + 3.0);  // the second one's shift is kept
  EXPECT_EQ(analyzeMesh(parts[0]).value().genus, 1);
  EXPECT_EQ(splitComponents(Mesh{}).size(), 0u);
}

TEST(RemeshComponents, TwoClosedPiecesGiveTwoQuadPiecesOfTheirGenus) {
  const Mesh both = concatenate(makeTorus(60, 30), makeGenusSurface(2, 6, 2), 4.0);
  ComponentsOptions o;
  o.target.targetQuads = 1600;
  o.target.lastField = 30;
  auto r = remeshComponents(both, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->components.size(), 2u);
  for (const auto& c : r->components) {
    EXPECT_TRUE(c.ok) << c.error;
    EXPECT_TRUE(c.valid) << "component " << c.index;
    EXPECT_GE(c.quads, 200u);
  }
  EXPECT_TRUE(r->valid);
  expectQuadSurface(r->quality, 1 + 2, "torus + genus 2");
  const MeshReport out = analyzeMesh(r->mesh).value();
  EXPECT_EQ(out.components, 2u);
  EXPECT_EQ(out.perComponent.size(), 2u);
  EXPECT_NEAR(static_cast<double>(r->mesh.faceCount()), 1600.0, 0.5 * 1600);
}

TEST(RemeshComponents, AFailingComponentIsNamedOrSkippedWithKeepGoing) {
  // Component 1 is a bow tie (two triangles sharing one vertex): not a surface, so it is named.
  const Mesh both = concatenate(makeTorus(60, 30), makeBowTie());
  ComponentsOptions o;
  o.target.targetQuads = 800;
  o.target.lastField = 30;
  auto r = remeshComponents(both, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::NonManifold);
  EXPECT_NE(r.error().message.find("component 1 of 2"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("not manifold"), std::string::npos) << r.error().message;
  o.keepGoing = true;
  auto kept = remeshComponents(both, o);
  ASSERT_TRUE(kept.ok()) << kept.error().message;
  ASSERT_EQ(kept->components.size(), 2u);
  EXPECT_TRUE(kept->components[0].ok);
  EXPECT_FALSE(kept->components[1].ok);
  EXPECT_FALSE(kept->components[1].error.empty());
  EXPECT_EQ(analyzeMesh(kept->mesh).value().components, 1u);
  EXPECT_EQ(kept->quality.genus, 1);
}

// The stages after the resampling from a quad mesh alone, its boundary sliding (an open
// component's reopened mesh): the boundary vertices move along the input's boundary and stay
// on it, the corners of the square stay put, the interior is squared again, every stage is
// logged; snapping is refused there (closed surfaces only).
TEST(Remesh, FinishStagesSlideAnOpenMeshsBoundary) {
  const Mesh input = makeGridDisk(24);
  Mesh quads = eigenquad::testing::makeQuadGrid(8);
  // Every vertex but the four corners shifted along the boundary or inside: uneven spacing.
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    double& x = quads.positions[3 * v];
    double& y = quads.positions[3 * v + 1];
    const bool corner = (x == 0 || x == 1) && (y == 0 || y == 1);
    if (corner) continue;
    if (x > 0 && x < 1) x = x * x;
    if (y > 0 && y < 1) y = std::sqrt(y);
  }
  auto surface = ReferenceSurface::build(input);
  ASSERT_TRUE(surface.ok());
  RemeshParams params;
  params.relax = 20;
  params.orthogonalize = 10;
  params.fit = 0;
  RemeshResult out;
  ASSERT_TRUE(finishStages(quads, nullptr, true, surface.value().get(), input, params, out).ok());
  ASSERT_EQ(out.mesh.vertexCount(), quads.vertexCount());
  int slid = 0;
  for (std::size_t v = 0; v < quads.vertexCount(); ++v) {
    const auto before = quads.position(v), after = out.mesh.position(v);
    const bool onX = before[0] == 0 || before[0] == 1, onY = before[1] == 0 || before[1] == 1;
    if (onX && onY) {
      EXPECT_EQ(after, before) << "corner " << v << " moved";
    } else if (onX) {
      EXPECT_NEAR(after[0], before[0], 1e-12) << "boundary vertex " << v << " left its side";
      slid += std::abs(after[1] - before[1]) > 1e-3;
    } else if (onY) {
      EXPECT_NEAR(after[1], before[1], 1e-12) << "boundary vertex " << v << " left its side";
      slid += std::abs(after[0] - before[0]) > 1e-3;
    }
    EXPECT_NEAR(after[2], 0.0, 1e-12);
  }
  EXPECT_GT(slid, 8) << "the boundary vertices did not slide towards even spacing";
  for (const char* stage : {"relax", "orthogonalize", "diagonals"})
    EXPECT_TRUE(std::any_of(out.timings.begin(), out.timings.end(), [&](const StageLogEntry& e) { return e.stage == stage; })) << stage;
  ASSERT_TRUE(out.angleBeforeOrthogonalizeDeg.has_value());
  auto q = measureQuadMesh(out.mesh, &input);
  ASSERT_TRUE(q.ok());
  EXPECT_LT(*q->angleMeanDeviationDeg, *out.angleBeforeOrthogonalizeDeg + 1e-9);
  params.snap = 0.004;
  RemeshResult refused;
  const Status snapped = finishStages(quads, nullptr, true, surface.value().get(), input, params, refused);
  ASSERT_FALSE(snapped.ok());
  EXPECT_EQ(snapped.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(snapped.error().message.find("closed surface"), std::string::npos) << snapped.error().message;
}
