#include "eigenquad/quad_ops.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "detail/parallel.hpp"
#include "detail/quad_edges.hpp"
#include "detail/quad_shape.hpp"
#include "detail/reference_index.hpp"
#include "detail/triangle_grid.hpp"
#include "detail/validate_mesh.hpp"
#include "detail/vertex_faces.hpp"
#include "eigenquad/boundary.hpp"
#include "eigenquad/mesh_report.hpp"

namespace eigenquad {
namespace {

using detail::add;
using detail::cross;
using detail::dot;
using detail::norm;
using detail::scale;
using detail::sub;
using detail::TriangleGrid;
using detail::Vec3;
using detail::validateMesh;
using detail::QuadEdges;
using detail::buildEdges;

constexpr std::size_t kMaxSubdividedFaces = 50'000'000;
constexpr int kMaxLevels = 6;
constexpr int kMaxIterations = 100'000;
constexpr int kPlainWarmup = 10;  // relaxation iterations at step <= 1 before over-relaxing
constexpr int kRepairRound = 20;  // extra iterations per round while a quad is inverted
constexpr double kOrthogonalCurvature = 4;  // the angle terms' share of the step's curvature estimate (see iterate)
constexpr double kOrthogonalMaxStep = 0.3;  // an orthogonality step's largest length, times the vertex's RMS edge length

// One round of Catmull-Clark. With `refine`, also returns the refined mesh's edges (built
// from the structure of the split, not by sorting); on the last round they are not needed.
void subdivideOnce(Mesh& m, QuadEdges& edges, bool refine) {
  const std::size_t nv = m.vertexCount(), nf = m.faceCount(), ne = edges.edgeCount();
  const std::vector<double>& P = m.positions;
  auto at = [&](std::size_t v) { return Vec3{P[3 * v], P[3 * v + 1], P[3 * v + 2]}; };

  std::vector<Vec3> facePt(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    Vec3 c{0, 0, 0};
    for (int k = 0; k < 4; ++k) c = add(c, at(m.corner(f, k)));
    facePt[f] = scale(c, 0.25);
  }
  std::vector<Vec3> edgeFaceSum(ne, Vec3{0, 0, 0});
  for (std::size_t c = 0; c < 4 * nf; ++c) {
    Vec3& s = edgeFaceSum[edges.cornerEdge[c]];
    s = add(s, facePt[c / 4]);
  }
  std::vector<Vec3> edgePt(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    const Vec3 ab = add(at(edges.ends[2 * e]), at(edges.ends[2 * e + 1]));
    edgePt[e] = edges.faceCount[e] == 2 ? scale(add(ab, edgeFaceSum[e]), 0.25) : scale(ab, 0.5);
  }

  std::vector<Vec3> faceSum(nv, Vec3{0, 0, 0}), midSum(nv, Vec3{0, 0, 0}), borderSum(nv, Vec3{0, 0, 0});
  std::vector<uint32_t> faces(nv, 0), valence(nv, 0), borderEdges(nv, 0);
  for (std::size_t c = 0; c < 4 * nf; ++c) {
    const std::size_t v = static_cast<std::size_t>(m.indices[c]);
    faceSum[v] = add(faceSum[v], facePt[c / 4]);
    ++faces[v];
  }
  for (std::size_t e = 0; e < ne; ++e) {
    const std::size_t a = static_cast<std::size_t>(edges.ends[2 * e]), b = static_cast<std::size_t>(edges.ends[2 * e + 1]);
    const Vec3 mid = scale(add(at(a), at(b)), 0.5);
    midSum[a] = add(midSum[a], mid);
    midSum[b] = add(midSum[b], mid);
    ++valence[a];
    ++valence[b];
    if (edges.faceCount[e] == 1) {
      borderSum[a] = add(borderSum[a], at(b));
      borderSum[b] = add(borderSum[b], at(a));
      ++borderEdges[a];
      ++borderEdges[b];
    }
  }

  std::vector<double> out(3 * (nv + ne + nf));
  auto put = [&](std::size_t i, const Vec3& p) {
    for (int a = 0; a < 3; ++a) out[3 * i + a] = p[a];
  };
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3 s = at(v);
    if (faces[v] == 0) {
      put(v, s);  // unreferenced: copied as it is
    } else if (borderEdges[v] > 0) {
      // The border's cubic B-spline rule; corners and pinched border vertices stay.
      put(v, borderEdges[v] == 2 && valence[v] != 2 ? scale(add(borderSum[v], scale(s, 6.0)), 0.125) : s);
    } else {
      const double n = valence[v];
      const Vec3 q = scale(faceSum[v], 1.0 / faces[v]), r = scale(midSum[v], 1.0 / n);
      put(v, scale(add(add(q, scale(r, 2.0)), scale(s, n - 3.0)), 1.0 / n));
    }
  }
  for (std::size_t e = 0; e < ne; ++e) put(nv + e, edgePt[e]);
  for (std::size_t f = 0; f < nf; ++f) put(nv + ne + f, facePt[f]);

  // Quad (vk, e_k, f, e_{k-1}) keeps the winding of (v0 v1 v2 v3).
  std::vector<int32_t> quads(16 * nf);
  const int32_t edgeBase = static_cast<int32_t>(nv), faceBase = static_cast<int32_t>(nv + ne);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) {
      int32_t* q = &quads[16 * f + 4 * k];
      q[0] = m.corner(f, k);
      q[1] = edgeBase + static_cast<int32_t>(edges.cornerEdge[4 * f + k]);
      q[2] = faceBase + static_cast<int32_t>(f);
      q[3] = edgeBase + static_cast<int32_t>(edges.cornerEdge[4 * f + (k + 3) % 4]);
    }

  if (refine) {
    // New edges: old edge e (a < b) becomes 2e = (a, E_e) and 2e+1 = (E_e, b); face f adds
    // 2E + 4f + k = (E_{e_k}, F_f). Vertex ids order ends as required: a < nv <= E_e < F_f.
    QuadEdges next;
    next.ends.resize(2 * (2 * ne + 4 * nf));
    next.faceCount.resize(2 * ne + 4 * nf);
    for (std::size_t e = 0; e < ne; ++e) {
      const int32_t mid = edgeBase + static_cast<int32_t>(e);
      next.ends[4 * e] = edges.ends[2 * e];
      next.ends[4 * e + 1] = mid;
      next.ends[4 * e + 2] = mid;
      next.ends[4 * e + 3] = edges.ends[2 * e + 1];
      next.faceCount[2 * e] = next.faceCount[2 * e + 1] = edges.faceCount[e];
    }
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 4; ++k) {
        const std::size_t e = 2 * ne + 4 * f + k;
        next.ends[2 * e] = edgeBase + static_cast<int32_t>(edges.cornerEdge[4 * f + k]);
        next.ends[2 * e + 1] = faceBase + static_cast<int32_t>(f);
        next.faceCount[e] = 2;
      }
    next.cornerEdge.resize(16 * nf);
    // The half of old edge e that touches old vertex v.
    auto half = [&](uint32_t e, int32_t v) { return 2 * e + (edges.ends[2 * e] == v ? 0u : 1u); };
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 4; ++k) {
        const int32_t v = m.corner(f, k);
        uint32_t* ce = &next.cornerEdge[16 * f + 4 * k];
        ce[0] = half(edges.cornerEdge[4 * f + k], v);
        ce[1] = static_cast<uint32_t>(2 * ne + 4 * f + k);
        ce[2] = static_cast<uint32_t>(2 * ne + 4 * f + (k + 3) % 4);
        ce[3] = half(edges.cornerEdge[4 * f + (k + 3) % 4], v);
      }
    edges = std::move(next);
  }
  m.positions = std::move(out);
  m.indices = std::move(quads);
}

bool finite(const Vec3& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

}  // namespace

Result<Mesh> catmullClark(const Mesh& quads, int levels) {
  if (levels < 0 || levels > kMaxLevels)
    return Error{ErrorCode::InvalidArgument, "Catmull-Clark levels must lie in [0, " + std::to_string(kMaxLevels) +
                                                 "], not " + std::to_string(levels)};
  const std::string name = "the quad mesh";
  if (Status s = validateMesh(quads, name, 4); !s) return s.error();
  const std::size_t faces = quads.faceCount();
  if (faces > (kMaxSubdividedFaces >> (2 * levels)))
    return Error{ErrorCode::InvalidArgument,
                 std::to_string(levels) + " Catmull-Clark levels of " + std::to_string(faces) + " quads would make " +
                     std::to_string(static_cast<unsigned long long>(faces) << (2 * levels)) +
                     " faces, more than the limit of " + std::to_string(kMaxSubdividedFaces)};
  auto edges = buildEdges(quads, name);
  if (!edges) return edges.error();
  Mesh m = quads;
  QuadEdges e = std::move(edges.value());
  for (int level = 0; level < levels; ++level) {
    const std::size_t nextVertices = m.vertexCount() + e.edgeCount() + m.faceCount();
    if (nextVertices > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
      return Error{ErrorCode::TooLarge, "Catmull-Clark level " + std::to_string(level + 1) + " would make " +
                                            std::to_string(nextVertices) + " vertices, more than 32-bit indices allow"};
    subdivideOnce(m, e, level + 1 < levels);
  }
  return m;
}

namespace {

// The free vertices in classes of which no two share a quad (greedy, in vertex order, the
// smallest colour its quads' vertices leave free): 4 on a regular grid, a few more around
// vertices of other valences.
std::vector<std::vector<uint32_t>> colourClasses(const Mesh& quads, const std::vector<uint32_t>& faceStart,
                                                 const std::vector<uint32_t>& vf, const std::vector<char>& locked) {
  const std::size_t nv = quads.vertexCount();
  std::vector<int> colour(nv, -1);
  std::vector<int> usedBy;  // per colour: the last vertex that found it taken
  std::vector<std::vector<uint32_t>> classes;
  for (std::size_t v = 0; v < nv; ++v) {
    if (locked[v]) continue;
    for (uint32_t i = faceStart[v]; i < faceStart[v + 1]; ++i)
      for (int k = 0; k < 4; ++k) {
        const int c = colour[static_cast<std::size_t>(quads.corner(vf[i], k))];
        if (c >= 0) usedBy[static_cast<std::size_t>(c)] = static_cast<int>(v);
      }
    int c = 0;
    while (c < static_cast<int>(usedBy.size()) && usedBy[static_cast<std::size_t>(c)] == static_cast<int>(v)) ++c;
    if (c == static_cast<int>(usedBy.size())) {
      usedBy.push_back(-1);
      classes.emplace_back();
    }
    colour[v] = c;
    classes[static_cast<std::size_t>(c)].push_back(static_cast<uint32_t>(v));
  }
  return classes;
}

// The relaxation's order of moves, in three runs: the free vertices below and above the median
// along the quad mesh's longest axis that share no quad with a free vertex of the other half
// (halves[0], halves[1]), then the rest, the seam. No quad has free vertices of both halves, so
// the halves' moves read nothing the other half's write: they run at once on two threads, the
// seam after them. Each run is in colour order (no two vertices of a colour share a quad).
struct RelaxOrder {
  std::array<std::vector<uint32_t>, 2> halves;
  std::vector<uint32_t> seam;
};

RelaxOrder relaxOrder(const Mesh& quads, const std::vector<uint32_t>& faceStart, const std::vector<uint32_t>& vf,
                      const std::vector<std::vector<uint32_t>>& colours) {
  const std::size_t nv = quads.vertexCount();
  Vec3 lo{}, hi{};
  bool any = false;
  for (const auto& members : colours)
    for (uint32_t v : members) {
      const Vec3 p = quads.position(v);
      for (int a = 0; a < 3; ++a) {
        lo[a] = any ? std::min(lo[a], p[a]) : p[a];
        hi[a] = any ? std::max(hi[a], p[a]) : p[a];
      }
      any = true;
    }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  std::vector<double> coordinate;
  for (const auto& members : colours)
    for (uint32_t v : members) coordinate.push_back(quads.position(v)[axis]);
  double median = 0;
  if (!coordinate.empty()) {
    auto mid = coordinate.begin() + static_cast<std::ptrdiff_t>(coordinate.size() / 2);
    std::nth_element(coordinate.begin(), mid, coordinate.end());
    median = *mid;
  }
  // side: -1 locked (never moves, so it ties no one), 0 or 1 the half of a free vertex.
  std::vector<signed char> side(nv, -1);
  for (const auto& members : colours)
    for (uint32_t v : members) side[v] = quads.position(v)[axis] < median ? 0 : 1;
  RelaxOrder order;
  for (const auto& members : colours)
    for (uint32_t v : members) {
      bool seam = false;
      for (uint32_t i = faceStart[v]; i < faceStart[v + 1] && !seam; ++i)
        for (int k = 0; k < 4; ++k) {
          const signed char other = side[static_cast<std::size_t>(quads.corner(vf[i], k))];
          if (other >= 0 && other != side[v]) seam = true;
        }
      (seam ? order.seam : order.halves[static_cast<std::size_t>(side[v])]).push_back(v);
    }
  return order;
}

// Below this many vertices (relaxation) or quads (diagonal alignment) a stage runs on one thread
// (a second costs a wake-up of the helper, tens of microseconds on a VM; a small mesh's whole
// iteration is not much more).
constexpr std::size_t kParallelItems = 4096;

}  // namespace

Result<Mesh> relaxQuadMesh(const Mesh& quads, const Mesh& reference, const std::vector<char>& fixed,
                           const RelaxOptions& opts, RelaxStats* stats) {
  if (Status s = validateMesh(quads, "the quad mesh", 4); !s) return s.error();
  auto surface = ReferenceSurface::build(reference);
  if (!surface) return surface.error();
  return relaxQuadMesh(quads, *surface.value(), fixed, opts, stats);
}

Result<Mesh> relaxQuadMesh(const Mesh& quads, const ReferenceSurface& surface, const std::vector<char>& fixed,
                           const RelaxOptions& opts, RelaxStats* stats) {
  const std::string name = "the quad mesh";
  if (Status s = validateMesh(quads, name, 4); !s) return s.error();
  const Mesh& reference = surface.mesh();  // checked when the surface was built
  const std::size_t nv = quads.vertexCount(), nf = quads.faceCount();
  if (!fixed.empty() && fixed.size() != nv)
    return Error{ErrorCode::InvalidArgument, "the fixed-vertex mask has " + std::to_string(fixed.size()) +
                                                 " entries but the quad mesh has " + std::to_string(nv) +
                                                 " vertices (pass one per vertex, or none)"};
  if (opts.repairIterations < 0 || opts.repairIterations > kMaxIterations)
    return Error{ErrorCode::InvalidArgument, "relaxation repair iterations must lie in [0, " + std::to_string(kMaxIterations) + "], not " +
                                                 std::to_string(opts.repairIterations)};
  if (stats) *stats = RelaxStats{};
  if (opts.iterations < 0 || opts.iterations > kMaxIterations)
    return Error{ErrorCode::InvalidArgument, "relaxation iterations must lie in [0, " + std::to_string(kMaxIterations) +
                                                 "], not " + std::to_string(opts.iterations)};
  if (opts.threads < 0 || opts.threads > 2)
    return Error{ErrorCode::InvalidArgument, "relaxation threads must be 0 (automatic), 1 or 2, not " + std::to_string(opts.threads)};
  if (!(opts.step > 0 && opts.step < 2))
    return Error{ErrorCode::InvalidArgument, "the relaxation step must lie in (0, 2), not " + std::to_string(opts.step)};
  if (opts.orthogonalIterations < 0 || opts.orthogonalIterations > kMaxIterations)
    return Error{ErrorCode::InvalidArgument, "orthogonality iterations must lie in [0, " + std::to_string(kMaxIterations) + "], not " +
                                                 std::to_string(opts.orthogonalIterations)};
  if (!(opts.orthogonalWeight >= 0 && opts.orthogonalWeight <= 10))
    return Error{ErrorCode::InvalidArgument, "the orthogonality spacing weight must lie in [0, 10], not " + std::to_string(opts.orthogonalWeight)};
  auto edgesResult = buildEdges(quads, name);
  if (!edgesResult) return edgesResult.error();
  const QuadEdges& edges = *edgesResult;
  const std::size_t ne = edges.edgeCount();

  // Edge neighbours and incident faces per vertex (CSR).
  const detail::VertexFaces facesOf = detail::vertexFaces(quads);
  const std::vector<uint32_t>& faceStart = facesOf.start;
  const std::vector<uint32_t>& vf = facesOf.faces;
  std::vector<uint32_t> nbStart(nv + 1, 0);
  std::vector<char> locked(nv, 0), sliding(nv, 0);
  for (std::size_t e = 0; e < ne; ++e) {
    ++nbStart[edges.ends[2 * e] + 1];
    ++nbStart[edges.ends[2 * e + 1] + 1];
    if (edges.faceCount[e] == 1) (opts.slideBoundary ? sliding : locked)[edges.ends[2 * e]] = 1,
                                 (opts.slideBoundary ? sliding : locked)[edges.ends[2 * e + 1]] = 1;
  }
  for (std::size_t v = 0; v < nv; ++v) nbStart[v + 1] += nbStart[v];
  std::vector<int32_t> nb(nbStart[nv]);
  {
    std::vector<uint32_t> fill(nbStart.begin(), nbStart.end() - 1);
    for (std::size_t e = 0; e < ne; ++e) {
      const int32_t a = edges.ends[2 * e], b = edges.ends[2 * e + 1];
      nb[fill[a]++] = b;
      nb[fill[b]++] = a;
    }
  }
  for (std::size_t v = 0; v < nv; ++v) {
    const uint32_t valence = nbStart[v + 1] - nbStart[v];
    if (valence == 0) locked[v] = 1;  // no face references it
    if (opts.fixExtraordinary && valence != 4) locked[v] = 1;
    if (!fixed.empty() && fixed[v] != 0) locked[v] = 1;
  }

  const TriangleGrid& grid = surface.index().grid;
  const detail::SurfaceWalk& walk = surface.index().walk;
  // Sliding boundary vertices move along the reference's boundary polylines (segments as
  // degenerate triangles), except those on one of its corners (boundaryCorners at the quad mesh's boundary edge length).
  std::vector<std::array<Vec3, 3>> segments;
  std::vector<Vec3> corners;
  if (opts.slideBoundary) {
    auto loops = boundaryLoops(reference);
    if (!loops) return loops.error();
    double boundaryEdges = 0, boundaryLength = 0;  // of the quad mesh: the scale of its corners
    for (std::size_t e = 0; e < ne; ++e)
      if (edges.faceCount[e] == 1)
        boundaryEdges += 1, boundaryLength += norm(sub(quads.position(edges.ends[2 * e]), quads.position(edges.ends[2 * e + 1])));
    for (const auto& loop : *loops) {
      std::vector<Vec3> pts;
      for (int32_t v : loop) pts.push_back(reference.position(v));
      for (std::size_t i = 0; i < pts.size(); ++i) segments.push_back({pts[i], pts[(i + 1) % pts.size()], pts[(i + 1) % pts.size()]});
      for (const Vec3& c : boundaryCorners(pts, boundaryEdges > 0 ? boundaryLength / boundaryEdges : 0)) corners.push_back(c);
    }
  }
  if (segments.empty())  // nothing to slide along: boundary vertices stay where they are
    for (std::size_t v = 0; v < nv; ++v)
      if (sliding[v]) locked[v] = 1, sliding[v] = 0;
  for (std::size_t v = 0; v < nv; ++v)
    if (sliding[v] && !locked[v]) {
      const Vec3 p = quads.position(v);
      for (const Vec3& c : corners)
        if (detail::dist2(p, c) <= 1e-18 * (1 + dot(c, c))) locked[v] = 1;
    }
  std::optional<TriangleGrid> wire;
  if (!segments.empty()) wire.emplace(std::move(segments));
  // Each vertex remembers its last triangle (or segment): the next query starts there.
  std::vector<std::size_t> lastHit(nv, static_cast<std::size_t>(-1));
  if (opts.startFaces != nullptr && opts.startFaces->size() == nv)
    for (std::size_t v = 0; v < nv; ++v) {
      const int32_t f = (*opts.startFaces)[v];
      if (f >= 0 && static_cast<std::size_t>(f) < reference.faceCount() && !sliding[v]) lastHit[v] = static_cast<std::size_t>(f);
    }
  // Vertices on the surface take the local descent from their last triangle (one or a few
  // tests); the grid's global search when there is none yet, or when the descent ends farther
  // from p than the vertex's present position `from` (a surface point, so the nearest point is
  // no farther).
  // Queries on two threads: each its own stamps for each grid (the walk's queries are const).
  std::array<TriangleGrid::Stamps, 2> gridStamps, wireStamps;
  struct alignas(64) Counter {  // one cache line per thread
    long count = 0;
  };
  std::array<Counter, 2> gridSearches;
  // Each vertex's copy of its last triangle, in vertex order: most moves end inside it, and
  // testing the copy (the test the descent starts with, so the same answer) reads memory next to
  // the neighbouring vertices' instead of a random place among the reference's triangles
  // (bunny00: 5 MB of them, a cache miss per projection).
  std::vector<std::array<Vec3, 3>> lastTriangle(opts.copyLastTriangles ? nv : 0);
  if (opts.copyLastTriangles)
    for (std::size_t v = 0; v < nv; ++v)
      if (lastHit[v] < reference.faceCount()) lastTriangle[v] = grid.triangles()[lastHit[v]];
  auto project = [&](std::size_t v, const Vec3& p, const Vec3& from, int worker = 0) {
    const auto w = static_cast<std::size_t>(worker);
    TriangleGrid::Hit hit;
    if (sliding[v]) {
      hit = wire->closest(p, lastHit[v], wireStamps[w]);
    } else {
      const bool local = lastHit[v] < reference.faceCount();
      bool inside = false;  // inside the copy of the last triangle: the descent would stop there
      if (local && opts.copyLastTriangles) {
        int feature = detail::kFace;
        const std::array<Vec3, 3>& t = lastTriangle[v];
        const Vec3 q = detail::closestOnTriangle(p, t[0], t[1], t[2], &feature);
        inside = feature == detail::kFace;
        if (inside) hit = TriangleGrid::Hit{q, detail::dist2(p, q), lastHit[v]};
      }
      if (local && !inside) hit = walk.descend(p, lastHit[v]);
      if (!local || hit.distance2 > detail::dist2(p, from) * (1 + 1e-9) + 1e-300) {
        hit = grid.closest(p, lastHit[v], gridStamps[w]);
        ++gridSearches[w].count;
      }
      if (opts.copyLastTriangles && hit.triangle != lastHit[v]) lastTriangle[v] = grid.triangles()[hit.triangle];
    }
    lastHit[v] = hit.triangle;
    return hit.point;
  };

  Mesh m = quads;
  auto at = [&](std::size_t v) { return m.position(v); };
  auto set = [&](std::size_t v, const Vec3& p) {
    for (int a = 0; a < 3; ++a) m.positions[3 * v + a] = p[a];
  };
  // (Coordinate by coordinate: a Vec3 copied whole is moved 16 bytes at a time, and where its
  // coordinates were just stored one by one, as `to` is, each copy stalls on store forwarding.)
  auto quadCorners = [&](uint32_t f, std::size_t moved, const Vec3& to) {
    std::array<Vec3, 4> p;
    for (int k = 0; k < 4; ++k) {
      const std::size_t u = static_cast<std::size_t>(m.corner(f, k));
      const double* from = u == moved ? to.data() : &m.positions[3 * u];
      for (int a = 0; a < 3; ++a) p[k][a] = from[a];
    }
    return p;
  };

  // The current shape of every quad: the guard compares a move against it, and only the quads
  // of a moved vertex change (their new shapes are the ones the guard just computed). The guard
  // needs corner values only of inverted quads: quadSignShape (the same moves; bunny00's
  // relaxation 0.126 -> 0.120 s), and of those only the smallest value and the normal.
  struct Guard {
    double sjMin;
    Vec3 normal;
  };
  auto guardOf = [](const std::array<Vec3, 4>& q, Guard& out) {
    const detail::QuadShape s = detail::quadSignShape(q);
    out.sjMin = s.sjMin;
    for (int a = 0; a < 3; ++a) out.normal[a] = s.normal[a];  // not as one array: see moveAll
  };
  std::vector<Guard> shapeOf(nf);
  // Gauss-Seidel in the order of relaxOrder: two halves at once, on two threads where there are
  // two cores and enough vertices, then the seam between them; the same result on one thread.
  // (One phase per colour instead, 8 colours x 60 iterations = 480 phases, lost on this VM: a
  // cross-core wake-up often costs as much as a phase; see README.)
  const RelaxOrder order = relaxOrder(quads, faceStart, vf, colourClasses(quads, faceStart, vf, locked));
  detail::ThreadPair team(opts.threads > 0 ? opts.threads : nv >= kParallelItems ? detail::stageThreads() : 1);
  // The orthogonality energy of a vertex at p: sum of cos^2 of the corner angles its position
  // changes (its own and its two neighbours' in each of its quads) plus
  // orthogonalWeight * sum over its edges of |p - u|^2 / h2 (h2: its mean squared edge length
  // before the move), which keeps the spacing even. With `grad`, also the gradient in p.
  using detail::StarQuad;
  auto starOf = [&](std::size_t v, std::vector<StarQuad>& star) {
    star.clear();
    for (uint32_t i = faceStart[v]; i < faceStart[v + 1]; ++i) {
      const uint32_t f = vf[i];
      int kv = 0;
      while (kv < 4 && static_cast<std::size_t>(m.corner(f, kv)) != v) ++kv;
      StarQuad s;
      s.a = at(static_cast<std::size_t>(m.corner(f, (kv + 1) % 4)));
      s.o = at(static_cast<std::size_t>(m.corner(f, (kv + 2) % 4)));
      s.b = at(static_cast<std::size_t>(m.corner(f, (kv + 3) % 4)));
      s.ao = sub(s.o, s.a);
      s.ob = sub(s.b, s.o);
      const double lao = dot(s.ao, s.ao), lob = dot(s.ob, s.ob);
      if (!(lao > 0 && lob > 0)) return false;
      s.iao = 1 / std::sqrt(lao);
      s.iob = 1 / std::sqrt(lob);
      star.push_back(s);
    }
    return true;
  };
  auto angleEnergy = [&](std::size_t v, const std::vector<StarQuad>& star, const Vec3& p, double h2, Vec3* grad) {
    Vec3 g{0, 0, 0};
    double e = detail::cornerCosineEnergy(star, p, grad ? &g : nullptr);
    if (!std::isfinite(e)) return e;
    for (uint32_t i = nbStart[v]; i < nbStart[v + 1]; ++i) {
      const Vec3 u = sub(p, at(static_cast<std::size_t>(nb[i])));
      e += opts.orthogonalWeight * dot(u, u) / h2;
      if (grad) g = add(g, scale(u, 2 * opts.orthogonalWeight / h2));
    }
    if (grad) *grad = g;
    return e;
  };
  auto iterate = [&](int from, int to, bool orthogonal = false) {
    for (std::size_t f = 0; f < nf; ++f) guardOf(quadCorners(static_cast<uint32_t>(f), nv, Vec3{}), shapeOf[f]);
    for (int it = from; it < to; ++it) {
      // Over-relaxation only after a few plain steps: folds left by the resampling (quads
      // inverted across a crease) are undone by plain umbrella steps, while steps over 1 can
      // push them into a bowtie that no single-vertex move repairs.
      const double step = it < kPlainWarmup ? std::min(opts.step, 1.0) : opts.step;
      // A move's new shapes are written in place, the old ones kept aside for a refused move:
      // built on the stack and copied over after (16-byte loads of fields just stored 8 bytes at
      // a time), every move stalled on store forwarding; with quadCorners' copies above, bunny00 0.087 -> 0.079 s).
      // (before is the call's own: two threads' vectors side by side in memory would write
      // one cache line from both cores at every move.)
      auto moveAll = [&](const std::vector<uint32_t>& members, int worker) {
        std::vector<Guard> before;
        std::vector<StarQuad> star;
        for (const uint32_t vertex : members) {
          const std::size_t v = vertex;
          const Vec3 p = at(v);
          Vec3 normal{0, 0, 0};
          for (uint32_t i = faceStart[v]; i < faceStart[v + 1]; ++i) {
            const std::array<Vec3, 4> q = quadCorners(vf[i], v, p);
            normal = add(normal, cross(sub(q[2], q[0]), sub(q[3], q[1])));  // twice the vector area
          }
          const double nlen = norm(normal);
          if (!(nlen > 0) || !std::isfinite(nlen)) continue;
          normal = scale(normal, 1.0 / nlen);
          // Whether the quads of v at `target` pass the guard; if so their shapes are updated.
          auto guarded = [&](const Vec3& target) {
            bool accept = true;
            const uint32_t first = faceStart[v];
            uint32_t i = first;
            before.resize(faceStart[v + 1] - first);
            for (; i < faceStart[v + 1] && accept; ++i) {
              Guard& old = before[i - first];
              Guard& now = shapeOf[vf[i]];
              old = now;
              guardOf(quadCorners(vf[i], v, target), now);
              if (now.sjMin <= 0 && now.sjMin < old.sjMin) accept = false;
              if (norm(old.normal) > 0 && !(dot(old.normal, now.normal) > 0)) accept = false;
            }
            if (!accept)
              for (uint32_t j = first; j < i; ++j) shapeOf[vf[j]] = before[j - first];
            return accept;
          };
          if (!orthogonal) {
            Vec3 c{0, 0, 0};
            for (uint32_t i = nbStart[v]; i < nbStart[v + 1]; ++i) c = add(c, at(static_cast<std::size_t>(nb[i])));
            c = scale(c, 1.0 / static_cast<double>(nbStart[v + 1] - nbStart[v]));
            // A vertex of an inverted quad takes a plain step: over-relaxed, a fold is as likely
            // pushed into a bowtie as undone (see the warm-up above).
            double stepHere = step;
            if (step > 1)
              for (uint32_t i = faceStart[v]; i < faceStart[v + 1]; ++i)
                if (shapeOf[vf[i]].sjMin <= 0) stepHere = 1;
            Vec3 move = scale(sub(c, p), stepHere);
            move = sub(move, scale(normal, dot(move, normal)));
            const Vec3 target = project(v, add(p, move), p, worker);
            if (finite(target) && guarded(target)) set(v, target);
            continue;
          }
          // Orthogonality step: a descent step on the vertex's energy (see angleEnergy), in its
          // tangent plane, halved until the energy falls (at most 4 tries).
          double h2 = 0;
          for (uint32_t i = nbStart[v]; i < nbStart[v + 1]; ++i) h2 += detail::dist2(at(static_cast<std::size_t>(nb[i])), p);
          const auto valence = static_cast<double>(nbStart[v + 1] - nbStart[v]);
          h2 /= valence;
          if (!(h2 > 0)) continue;
          if (!starOf(v, star)) continue;
          Vec3 g{0, 0, 0};
          const double e0 = angleEnergy(v, star, p, h2, &g);
          if (!std::isfinite(e0)) continue;
          g = sub(g, scale(normal, dot(g, normal)));
          Vec3 move = scale(g, -h2 / (2 * (opts.orthogonalWeight * valence + kOrthogonalCurvature)));
          const double cap = kOrthogonalMaxStep * std::sqrt(h2), len = norm(move);
          if (!(len > 0)) continue;
          if (len > cap) move = scale(move, cap / len);
          for (int attempt = 0; attempt < 4; ++attempt, move = scale(move, 0.5)) {
            const Vec3 target = project(v, add(p, move), p, worker);
            if (!finite(target)) break;
            if (!(angleEnergy(v, star, target, h2, nullptr) < e0)) continue;
            if (guarded(target)) set(v, target);
            break;
          }
        }
      };
      if (team.size() == 2) {
        team.run([&](int worker) { moveAll(order.halves[static_cast<std::size_t>(worker)], worker); });
      } else {
        moveAll(order.halves[0], 0);
        moveAll(order.halves[1], 0);
      }
      moveAll(order.seam, 0);
    }
  };
  auto untangleAll = [&]() {
    if (opts.untangle) {
      // Local max-min repair: a vertex of a quad whose smallest corner value is <= the threshold
      // tries the centroid of its neighbours and points on rings around it (in its tangent
      // plane, projected onto the reference) and takes the one that raises the smallest corner
      // value of its quads the most.
      auto worstAround = [&](std::size_t v, const Vec3& p, const Vec3& refNormal, bool& flips) {
        double worst = 1;
        flips = false;
        for (uint32_t i = faceStart[v]; i < faceStart[v + 1]; ++i) {
          const detail::QuadShape s = detail::quadShape(quadCorners(vf[i], v, p));
          worst = std::min(worst, s.sjMin);
          if (dot(s.normal, refNormal) <= 0) flips = true;
        }
        return worst;
      };
      for (int sweep = 0; sweep < opts.untangleSweeps; ++sweep) {
        std::vector<char> bad(nv, 0);
        bool any = false;
        for (std::size_t f = 0; f < nf; ++f) {
          if (detail::smallestScaledJacobian(m, f) <= opts.untangleThreshold) {
            any = true;
            for (int k = 0; k < 4; ++k) bad[m.corner(f, k)] = 1;
          }
        }
        if (!any) break;
        bool moved = false;
        for (std::size_t v = 0; v < nv; ++v) {
          if (!bad[v] || locked[v]) continue;
          const Vec3 p = at(v);
          Vec3 normal{0, 0, 0};
          double edgeSum = 0;
          Vec3 c{0, 0, 0};
          for (uint32_t i = faceStart[v]; i < faceStart[v + 1]; ++i) {
            const std::array<Vec3, 4> q = quadCorners(vf[i], v, p);
            normal = add(normal, cross(sub(q[2], q[0]), sub(q[3], q[1])));
          }
          for (uint32_t i = nbStart[v]; i < nbStart[v + 1]; ++i) {
            const Vec3 u = at(static_cast<std::size_t>(nb[i]));
            c = add(c, u);
            edgeSum += norm(sub(u, p));
          }
          const double nlen = norm(normal);
          const uint32_t valence = nbStart[v + 1] - nbStart[v];
          if (!(nlen > 0) || valence == 0) continue;
          normal = scale(normal, 1.0 / nlen);
          c = scale(c, 1.0 / valence);
          const double h = edgeSum / valence;
          // A tangent frame.
          Vec3 t1 = std::abs(normal[0]) < 0.9 ? cross(normal, Vec3{1, 0, 0}) : cross(normal, Vec3{0, 1, 0});
          t1 = scale(t1, 1.0 / norm(t1));
          const Vec3 t2 = cross(normal, t1);
          bool flips = false;
          double best = worstAround(v, p, normal, flips);
          Vec3 bestP = p;
          auto consider = [&](const Vec3& raw) {
            const Vec3 q = project(v, raw, p);
            if (!finite(q)) return;
            bool f = false;
            const double w = worstAround(v, q, normal, f);
            if (!f && w > best + 1e-9) {
              best = w;
              bestP = q;
            }
          };
          consider(c);
          for (double r : {1.0, 0.5, 0.25, 0.1, 0.03})
            for (int k = 0; k < 16; ++k) {
              const double a = 2 * 3.14159265358979323846 * k / 16;
              consider(add(p, add(scale(t1, r * h * std::cos(a)), scale(t2, r * h * std::sin(a)))));
            }
          if (bestP[0] != p[0] || bestP[1] != p[1] || bestP[2] != p[2]) {
            set(v, bestP);
            moved = true;
          }
        }
        if (!moved) break;
      }
    }
  };
  iterate(0, opts.iterations);
  untangleAll();
  // Quads still inverted: more of the same iterations (over-relaxed, as a longer run would
  // continue), in rounds, each followed by the untangling, while one is and the budget lasts;
  // two rounds in a row that do not raise the smallest scaled Jacobian end it (a fold that
  // umbrella steps cannot undo, such as a quad across a sharp crease).
  auto worstShape = [&]() {
    double worst = 1;
    for (std::size_t f = 0; f < nf; ++f) worst = std::min(worst, detail::quadShape(quadCorners(static_cast<uint32_t>(f), nv, Vec3{})).sjMin);
    return worst;
  };
  int extra = 0, stalled = 0;
  for (double worst = opts.repairIterations > 0 ? worstShape() : 1, best = worst; worst <= 0 && extra < opts.repairIterations && stalled < 2;) {
    const int round = std::min(kRepairRound, opts.repairIterations - extra);
    iterate(opts.iterations + extra, opts.iterations + extra + round);
    untangleAll();
    extra += round;
    worst = worstShape();
    stalled = worst > best ? 0 : stalled + 1;
    best = std::max(best, worst);
  }
  if (opts.orthogonalIterations > 0) {
    iterate(0, opts.orthogonalIterations, true);
    untangleAll();
  }
  if (stats) {
    stats->extraIterations = extra;
    stats->gridSearches = gridSearches[0].count + gridSearches[1].count;
    // The face each vertex's final position lies on: its last projection's face, or, where that
    // was a move refused or a probe not taken, the end of a descent from it to the position.
    stats->lastFaces.assign(nv, -1);
    for (std::size_t v = 0; v < nv; ++v) {
      if (sliding[v] || locked[v] || !(lastHit[v] < reference.faceCount())) continue;
      const Vec3 p = at(v);
      const std::array<Vec3, 3>& t = grid.triangles()[lastHit[v]];
      const bool on = detail::dist2(p, detail::closestOnTriangle(p, t[0], t[1], t[2])) <= 1e-24 * (1 + dot(p, p));
      stats->lastFaces[v] = static_cast<int32_t>(on ? lastHit[v] : walk.descend(p, lastHit[v]).triangle);
    }
  }
  return m;
}

namespace {
Status checkSnapOptions(const SnapOptions& opts) {
  if (!(opts.tolerance > 0) || !std::isfinite(opts.tolerance))
    return Status{ErrorCode::InvalidArgument, "the snapping tolerance must be a positive fraction of the bounding-box diagonal, not " + std::to_string(opts.tolerance)};
  if (opts.rounds < 1 || opts.rounds > 100) return Status{ErrorCode::InvalidArgument, "snapping rounds must lie in [1, 100], not " + std::to_string(opts.rounds)};
  if (!(opts.minScaledJacobian >= 0 && opts.minScaledJacobian < 1))
    return Status{ErrorCode::InvalidArgument, "the snapping's smallest scaled Jacobian must lie in [0, 1), not " + std::to_string(opts.minScaledJacobian)};
  return Status::success();
}

// The nearest triangle of `grid` to every vertex of `mesh` (hits[v]), on two threads where
// there are two cores and enough vertices, each thread's share in blocks of consecutive
// vertices whose queries start from the previous answer (neighbours in a mesh's vertex order
// are mostly neighbours on its surface). The same answers as one query per vertex without a
// hint, up to ties between triangles at the same distance.
void nearestToVertices(const Mesh& mesh, const TriangleGrid& grid, std::vector<TriangleGrid::Hit>& hits) {
  const std::size_t nv = mesh.vertexCount();
  hits.resize(nv);
  constexpr std::size_t kBlock = 512;
  const std::size_t blocks = (nv + kBlock - 1) / kBlock;
  const int threads = nv >= kParallelItems ? detail::stageThreads() : 1;
  std::vector<TriangleGrid::Stamps> stamps(static_cast<std::size_t>(threads));
  detail::forEachIndex(blocks, threads, [&](std::size_t block, int worker) {
    TriangleGrid::Stamps& own = stamps[static_cast<std::size_t>(worker)];
    std::size_t hint = static_cast<std::size_t>(-1);
    for (std::size_t v = block * kBlock; v < std::min(nv, (block + 1) * kBlock); ++v) {
      hits[v] = grid.closest(mesh.position(v), hint, own);
      hint = hits[v].triangle;
    }
  });
}
}  // namespace

Result<Mesh> snapToFeatures(const Mesh& quads, const Mesh& reference, const SnapOptions& opts, SnapStats* stats) {
  if (Status st = checkSnapOptions(opts); !st) return st.error();
  if (Status st = validateMesh(quads, "the quad mesh", 4); !st) return st.error();
  auto surface = ReferenceSurface::build(reference);
  if (!surface) return surface.error();
  return snapToFeatures(quads, *surface.value(), opts, stats);
}

Result<Mesh> snapToFeatures(const Mesh& quads, const ReferenceSurface& surface, const SnapOptions& opts, SnapStats* stats) {
  if (Status st = checkSnapOptions(opts); !st) return st.error();
  if (Status st = validateMesh(quads, "the quad mesh", 4); !st) return st.error();
  const Mesh& reference = surface.mesh();  // checked when the surface was built
  const double limit = opts.tolerance * boundingBox(reference).diagonal;
  Mesh m = quads;
  const std::size_t nv = m.vertexCount();
  const detail::VertexFaces facesOf = detail::vertexFaces(m);
  auto worstAround = [&](std::size_t v) {
    double worst = 1;
    for (uint32_t i = facesOf.start[v]; i < facesOf.start[v + 1]; ++i) worst = std::min(worst, detail::smallestScaledJacobian(m, facesOf.faces[i]));
    return worst;
  };
  std::vector<char> locked(nv, 0);
  SnapStats s;
  // The mesh of the rounds (the input included) whose farthest reference vertex is nearest is
  // the answer: a round's relaxation can move quads away from the input elsewhere, and
  // snapping must never leave the quads farther from it than they were.
  Mesh kept = m;
  std::vector<char> keptLocked = locked;
  double bestFar2 = std::numeric_limits<double>::infinity();
  int bestSnapped = 0;
  std::vector<TriangleGrid::Hit> hits;
  auto farthest2 = [&](const TriangleGrid& grid) {
    nearestToVertices(reference, grid, hits);
    double worst = 0;
    for (const TriangleGrid::Hit& h : hits) worst = std::max(worst, h.distance2);
    return worst;
  };
  // The farthest distance of a candidate as the caller will have it: after alignDiagonals when
  // that runs next (it changes which fan each quad is seen as), else as it is. `unaligned`: its
  // distance on `grid` (candidate's own fans) when known, or negative.
  auto farthestAsKept = [&](const Mesh& candidate, const TriangleGrid& grid, double unaligned) -> Result<double> {
    const double own = unaligned >= 0 ? unaligned : farthest2(grid);
    if (!opts.alignedDiagonals) return own;
    auto aligned = alignDiagonals(candidate, surface);
    if (!aligned) return aligned.error();
    if (aligned->indices == candidate.indices) return own;
    TriangleGrid alignedGrid(detail::trianglesOf(aligned.value()));
    return farthest2(alignedGrid);
  };
  std::vector<int32_t> startFaces;
  bool measured = false;  // m's farthest distance is known (bestFar2 considered it)
  for (int round = 0; round < opts.rounds; ++round) {
    ++s.rounds;
    TriangleGrid grid(detail::trianglesOf(m));  // quad f is triangles 2f and 2f + 1
    struct Far {
      double distance2;
      std::size_t vertex, quad;  // the reference vertex, its closest quad at the round's start
    };
    std::vector<Far> far;
    nearestToVertices(reference, grid, hits);
    double worst = 0;
    for (std::size_t v = 0; v < hits.size(); ++v) {
      worst = std::max(worst, hits[v].distance2);
      if (hits[v].distance2 > limit * limit) far.push_back({hits[v].distance2, v, hits[v].triangle / 2});
    }
    auto asKept = farthestAsKept(m, grid, worst);
    if (!asKept) return asKept.error();
    if (asKept.value() < bestFar2) bestFar2 = asKept.value(), kept = m, keptLocked = locked, bestSnapped = s.snapped;
    measured = true;
    std::sort(far.begin(), far.end(), [](const Far& a, const Far& b) { return a.distance2 > b.distance2 || (a.distance2 == b.distance2 && a.vertex < b.vertex); });
    int moved = 0;
    for (const Far& x : far) {
      const Vec3 p = reference.position(x.vertex);
      const std::size_t f = x.quad;
      std::size_t best = nv;
      double bestD2 = std::numeric_limits<double>::infinity();
      bool covered = false;  // a corner snapped before (in this round or an earlier one) is already within the tolerance
      for (int k = 0; k < 4; ++k) {
        const auto v = static_cast<std::size_t>(m.corner(f, k));
        const double d2v = detail::dist2(m.position(v), p);
        if (locked[v] && d2v <= limit * limit) covered = true;
        if (!locked[v] && d2v < bestD2) bestD2 = d2v, best = v;
      }
      if (covered || best == nv) continue;
      const Vec3 old = m.position(best);
      for (int a = 0; a < 3; ++a) m.positions[3 * best + a] = p[a];
      if (worstAround(best) < opts.minScaledJacobian) {
        for (int a = 0; a < 3; ++a) m.positions[3 * best + a] = old[a];
        continue;
      }
      locked[best] = 1;
      ++moved;
    }
    s.snapped += moved;
    if (moved == 0) break;
    measured = false;
    if (opts.relax.iterations > 0) {
      // Each round's relaxation starts its projections from the faces the previous one (or
      // the caller's, opts.relax.startFaces) ended on; the snapped corners are held.
      RelaxOptions ro = opts.relax;
      ro.startFaces = startFaces.empty() ? opts.relax.startFaces : &startFaces;
      RelaxStats rs;
      auto relaxed = relaxQuadMesh(m, surface, locked, ro, &rs);
      if (!relaxed) return relaxed.error();
      m = std::move(relaxed.value());
      startFaces = std::move(rs.lastFaces);
      ++s.relaxations;
      s.gridSearches += rs.gridSearches;
    }
  }
  if (!measured) {  // the last round's result
    TriangleGrid grid(detail::trianglesOf(m));
    auto asKept = farthestAsKept(m, grid, -1);
    if (!asKept) return asKept.error();
    if (asKept.value() < bestFar2) kept = std::move(m), keptLocked = locked, bestSnapped = s.snapped;
  }
  s.snapped = bestSnapped;
  s.lockedCorners = std::move(keptLocked);
  if (stats) *stats = s;
  return kept;
}

namespace {
Result<Mesh> alignOnGrid(const Mesh& quads, const TriangleGrid& grid, DiagonalStats* stats);
}  // namespace

Result<Mesh> alignDiagonals(const Mesh& quads, const Mesh& reference, DiagonalStats* stats) {
  if (Status s = validateMesh(quads, "the quad mesh", 4); !s) return s.error();
  if (Status s = validateMesh(reference, "the reference mesh", 3); !s) return s.error();
  const TriangleGrid grid(detail::trianglesOf(reference));  // no walk: the alignment needs none
  return alignOnGrid(quads, grid, stats);
}

Result<Mesh> alignDiagonals(const Mesh& quads, const ReferenceSurface& surface, DiagonalStats* stats) {
  if (Status s = validateMesh(quads, "the quad mesh", 4); !s) return s.error();
  return alignOnGrid(quads, surface.index().grid, stats);
}

namespace {
// alignDiagonals on the reference's grid; the quad mesh checked by the caller.
Result<Mesh> alignOnGrid(const Mesh& quads, const TriangleGrid& grid, DiagonalStats* stats) {
  if (stats) *stats = DiagonalStats{};
  Mesh m = quads;
  const std::size_t nf = m.faceCount();
  std::vector<char> rotate(nf, 0);
  // Two threads where there are two cores, each its share of the quads and its own stamps;
  // consecutive quads are near each other, so each query starts at its predecessor's triangle.
  const int threads = nf >= kParallelItems ? detail::stageThreads() : 1;
  std::vector<TriangleGrid::Stamps> stamps(static_cast<std::size_t>(threads));
  detail::forEachIndex(static_cast<std::size_t>(threads), threads, [&](std::size_t part, int worker) {
    TriangleGrid::Stamps& own = stamps[static_cast<std::size_t>(worker)];
    std::size_t hint = static_cast<std::size_t>(-1);
    for (std::size_t f = nf * part / threads; f < nf * (part + 1) / threads; ++f) {
      std::array<Vec3, 4> p;
      for (int k = 0; k < 4; ++k) p[k] = m.position(static_cast<std::size_t>(m.corner(f, k)));
      // The reference's points nearest the two diagonals' midpoints, and how far each fan lies
      // from the farther of them.
      const TriangleGrid::Hit on02 = grid.closest(scale(add(p[0], p[2]), 0.5), hint, own);
      const TriangleGrid::Hit on13 = grid.closest(scale(add(p[1], p[3]), 0.5), on02.triangle, own);
      hint = on13.triangle;
      auto fanDistance2 = [&](int k) {  // the fan from corner k: triangles k, k+1, k+2 and k, k+2, k+3
        const Vec3 &a = p[k], &b = p[(k + 1) % 4], &c = p[(k + 2) % 4], &d = p[(k + 3) % 4];
        double worst = 0;
        for (const Vec3& x : {on02.point, on13.point})
          worst = std::max(worst, std::min(detail::dist2(x, detail::closestOnTriangle(x, a, b, c)), detail::dist2(x, detail::closestOnTriangle(x, a, c, d))));
        return worst;
      };
      const double margin = kDiagonalMargin * norm(sub(p[2], p[0]));
      if (std::sqrt(fanDistance2(1)) < std::sqrt(fanDistance2(0)) - margin) rotate[f] = 1;
    }
  });
  int rotated = 0;
  for (std::size_t f = 0; f < nf; ++f)
    if (rotate[f]) {
      int32_t* c = &m.indices[4 * f];
      std::rotate(c, c + 1, c + 4);
      ++rotated;
    }
  if (stats) stats->rotated = rotated;
  return m;
}
}  // namespace

}  // namespace eigenquad
