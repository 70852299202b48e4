// Closest points on a triangle soup: 3-vectors, the exact point-triangle closest point
// (Ericson, Real-Time Collision Detection 5.1.5) and a uniform grid over the triangles that
// answers nearest-triangle queries. Shared by quad_quality.cpp (distances between two
// surfaces) and quad_ops.cpp (projecting relaxed vertices back onto the reference).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "eigenquad/mesh.hpp"

namespace eigenquad::detail {

using Vec3 = std::array<double, 3>;

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double dist2(const Vec3& a, const Vec3& b) { return dot(sub(a, b), sub(a, b)); }

// Closest point to p on the segment ab (a when the segment has zero length).
Vec3 closestOnSegment(const Vec3& p, const Vec3& a, const Vec3& b);

// Closest point to p on the triangle abc (Ericson 5.1.5, by Voronoi regions of the vertices,
// edges and face). A degenerate (zero-area) triangle falls back to the nearest of its edges.
// `feature`, when given, receives where the point lies: kFace, an edge kEdge + i (edge i runs
// from corner i to corner i + 1) or a corner kCorner + i.
enum TriangleFeature { kFace = 0, kEdge = 1, kCorner = 4 };
Vec3 closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, int* feature = nullptr);

// A mesh's faces as triangles, in face order: each face fanned from its corner 0 (a quad split
// along its 0-2 diagonal, as the quality report measures it).
inline std::vector<std::array<Vec3, 3>> trianglesOf(const Mesh& m) {
  std::vector<std::array<Vec3, 3>> out;
  out.reserve(m.faceCount() * static_cast<std::size_t>(m.degree - 2));
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 1; k + 1 < m.degree; ++k)
      out.push_back({m.position(m.corner(f, 0)), m.position(m.corner(f, k)), m.position(m.corner(f, k + 1))});
  return out;
}

// Triangles in a uniform grid: each triangle is listed in every cell its bounding box overlaps
// (CSR layout). A query searches growing boxes of cells around the sample's cell and stops as
// soon as the best distance found is no larger than the distance to any cell not yet searched.
// Cells are about twice a typical triangle, capped at ~4 cells per triangle; a triangle whose
// bounding sphere is farther than the best hit so far is skipped. A query stamps the triangles
// it tested (so as not to test one twice): the grid's own stamps, so not thread-safe, or the
// caller's (closest with a Stamps: const, one Stamps per thread).
// Precondition: at least one triangle, finite coordinates.
class TriangleGrid {
 public:
  struct Hit {
    Vec3 point{};           // closest point on the nearest triangle
    double distance2 = 0;   // squared distance from the query to `point`
    std::size_t triangle = 0;
  };

  explicit TriangleGrid(std::vector<std::array<Vec3, 3>> triangles);

  // The nearest triangle and the closest point on it. `hint` (a triangle index, or out of
  // range for none) is tried first: a query near the previous answer, as a vertex that moves
  // a little, then tests few other triangles. The answer is the same with or without it (up
  // to ties between triangles at the same distance).
  Hit closest(const Vec3& p, std::size_t hint = static_cast<std::size_t>(-1));
  // The same with the caller's stamps (sized on first use), for queries on several threads:
  // one Stamps per thread and grid (another grid's resizes them). A cache line each, as their
  // query counters change at every query.
  struct alignas(64) Stamps {
    std::vector<uint32_t> stamp;
    uint32_t query = 0;
  };
  Hit closest(const Vec3& p, std::size_t hint, Stamps& stamps) const;
  // Distance from p to the nearest triangle.
  double distance(const Vec3& p) { return std::sqrt(closest(p).distance2); }
  const std::vector<std::array<Vec3, 3>>& triangles() const { return tris_; }

 private:
  int cellOf(double x, int axis) const;
  std::size_t cellIndex(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x;
  }

  std::vector<std::array<Vec3, 3>> tris_;
  Vec3 lo_{};
  double h_ = 1;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<uint32_t> start_;
  std::vector<uint32_t> items_;
  Stamps stamps_;
  std::vector<std::array<double, 4>> sphere_;  // per triangle: centroid and bounding radius
};

// Local projection onto an indexed triangle mesh, for points that move a little from a known
// triangle (a relaxation step): from that triangle, while the closest point lies on an edge or
// a corner, the triangle across that edge or around that corner that comes closer is taken, as
// long as the distance falls. The answer is a local minimum of the distance, on the same sheet
// of the surface as the start (a point that moves across a thin part stays on its side), with
// one or a few point-triangle tests instead of a grid search. Queries are const.
class SurfaceWalk {
 public:
  // `corners`: 3 vertex indices per triangle of `triangles` (kept by reference: e.g. a
  // TriangleGrid's, which must outlive the walk).
  SurfaceWalk(const std::vector<std::array<Vec3, 3>>& triangles, std::vector<int32_t> corners);
  // The descent from triangle `start` (< the triangle count), at most `maxSteps` moves.
  TriangleGrid::Hit descend(const Vec3& p, std::size_t start, int maxSteps = 32) const;

 private:
  const std::vector<std::array<Vec3, 3>>& tris_;
  std::vector<int32_t> corners_;
  std::vector<int32_t> across_;      // 3 per triangle: the triangle across edge i, -1 if none
  std::vector<uint32_t> ringStart_;  // triangles around each vertex (CSR)
  std::vector<uint32_t> ring_;
};

}  // namespace eigenquad::detail
