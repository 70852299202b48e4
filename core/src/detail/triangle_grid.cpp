#include "detail/triangle_grid.hpp"

#include <limits>
#include <utility>

namespace eigenquad::detail {

Vec3 closestOnSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = sub(b, a);
  const double len2 = dot(ab, ab);
  double t = len2 > 0 ? dot(sub(p, a), ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return add(a, scale(ab, t));
}

Vec3 closestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, int* feature) {
  int where = kFace;
  auto at = [&](int f, const Vec3& q) {
    where = f;
    return q;
  };
  const Vec3 q = [&]() -> Vec3 {
    const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
    const Vec3 n = cross(ab, ac);
    if (dot(n, n) <= 1e-30 * std::max(dot(ab, ab) * dot(ac, ac), 1e-300)) {
      const std::array<Vec3, 3> e{closestOnSegment(p, a, b), closestOnSegment(p, b, c), closestOnSegment(p, c, a)};
      int best = 0;
      for (int k = 1; k < 3; ++k)
        if (dist2(p, e[k]) < dist2(p, e[best])) best = k;
      return at(kEdge + best, e[best]);
    }
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return at(kCorner + 0, a);
    const Vec3 bp = sub(p, b);
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return at(kCorner + 1, b);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return at(kEdge + 0, add(a, scale(ab, d1 / (d1 - d3))));
    const Vec3 cp = sub(p, c);
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return at(kCorner + 2, c);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return at(kEdge + 2, add(a, scale(ac, d2 / (d2 - d6))));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
      return at(kEdge + 1, add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)))));
    const double denom = 1.0 / (va + vb + vc);
    const double v = vb * denom, w = vc * denom;
    return add(a, add(scale(ab, v), scale(ac, w)));
  }();
  if (feature) *feature = where;
  return q;
}

TriangleGrid::TriangleGrid(std::vector<std::array<Vec3, 3>> triangles) : tris_(std::move(triangles)) {
  const std::size_t t = tris_.size();
  lo_ = {std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  Vec3 hi = scale(lo_, -1.0);
  double extentSum = 0;
  for (const auto& tri : tris_) {
    Vec3 tlo = tri[0], thi = tri[0];
    for (int k = 1; k < 3; ++k)
      for (int a = 0; a < 3; ++a) {
        tlo[a] = std::min(tlo[a], tri[k][a]);
        thi[a] = std::max(thi[a], tri[k][a]);
      }
    for (int a = 0; a < 3; ++a) {
      lo_[a] = std::min(lo_[a], tlo[a]);
      hi[a] = std::max(hi[a], thi[a]);
    }
    extentSum += std::max({thi[0] - tlo[0], thi[1] - tlo[1], thi[2] - tlo[2]});
  }
  const Vec3 extent = sub(hi, lo_);
  const double maxExtent = std::max({extent[0], extent[1], extent[2], 1e-300});
  // Cells about twice a typical triangle: few triangles per cell, each in a few cells.
  h_ = std::max(2.0 * extentSum / static_cast<double>(t), maxExtent * 1e-6);
  // Keep the cell count within a few per triangle however thin the triangles are.
  const double cellBudget = 4.0 * static_cast<double>(t) + 64.0;
  // (Bounded, and one cell for extents beyond doubles or NaN: the precondition excludes them,
  // but a grid must not hang or index out of range when a caller's arithmetic overflowed.)
  for (int grow = 0; grow < 4000; ++grow) {
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= std::floor(extent[a] / h_) + 1;
    if (cells <= cellBudget) break;
    h_ *= 1.25;
  }
  for (int a = 0; a < 3; ++a) {
    const double along = std::floor(extent[a] / h_) + 1;
    dims_[a] = along >= 1 && along <= cellBudget ? static_cast<int>(along) : 1;
  }
  if (!(h_ > 0) || !std::isfinite(h_)) h_ = 1;
  const std::size_t cellCount = static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  start_.assign(cellCount + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> fill;
    if (pass == 1) {
      for (std::size_t c = 0; c < cellCount; ++c) start_[c + 1] += start_[c];
      items_.resize(start_[cellCount]);
      fill.assign(start_.begin(), start_.end() - 1);
    }
    for (std::size_t i = 0; i < t; ++i) {
      std::array<int, 3> clo, chi;
      for (int a = 0; a < 3; ++a) {
        const double mn = std::min({tris_[i][0][a], tris_[i][1][a], tris_[i][2][a]});
        const double mx = std::max({tris_[i][0][a], tris_[i][1][a], tris_[i][2][a]});
        clo[a] = cellOf(mn, a);
        chi[a] = cellOf(mx, a);
      }
      for (int z = clo[2]; z <= chi[2]; ++z)
        for (int y = clo[1]; y <= chi[1]; ++y)
          for (int x = clo[0]; x <= chi[0]; ++x) {
            const std::size_t c = cellIndex(x, y, z);
            if (pass == 0)
              ++start_[c + 1];
            else
              items_[fill[c]++] = static_cast<uint32_t>(i);
          }
    }
  }
  sphere_.resize(t);
  for (std::size_t i = 0; i < t; ++i) {
    const Vec3 c = scale(add(add(tris_[i][0], tris_[i][1]), tris_[i][2]), 1.0 / 3.0);
    const double r2 = std::max({dist2(c, tris_[i][0]), dist2(c, tris_[i][1]), dist2(c, tris_[i][2])});
    sphere_[i] = {c[0], c[1], c[2], std::sqrt(r2) * (1 + 1e-12)};
  }
}

TriangleGrid::Hit TriangleGrid::closest(const Vec3& p, std::size_t hint) { return closest(p, hint, stamps_); }

TriangleGrid::Hit TriangleGrid::closest(const Vec3& p, std::size_t hint, Stamps& stamps) const {
  std::vector<uint32_t>& stamp = stamps.stamp;
  if (stamp.size() != tris_.size()) stamp.assign(tris_.size(), 0), stamps.query = 0;
  uint32_t& query = stamps.query;
  if (++query == 0) {  // the stamps wrapped: forget them all
    std::fill(stamp.begin(), stamp.end(), 0u);
    query = 1;
  }
  std::array<int, 3> c;
  for (int a = 0; a < 3; ++a) c[a] = cellOf(p[a], a);
  Hit best;
  best.distance2 = std::numeric_limits<double>::infinity();
  best.point = p;
  if (hint < tris_.size()) {
    stamp[hint] = query;
    const Vec3 q = closestOnTriangle(p, tris_[hint][0], tris_[hint][1], tris_[hint][2]);
    best = Hit{q, dist2(p, q), hint};
  }
  for (int r = 0;; ++r) {
    std::array<int, 3> blo, bhi;
    for (int a = 0; a < 3; ++a) {
      blo[a] = std::max(c[a] - r, 0);
      bhi[a] = std::min(c[a] + r, dims_[a] - 1);
    }
    // Visit the shell of the box at Chebyshev radius r (the inside was searched before),
    // skipping cells farther away than the best triangle so far.
    auto visit = [&](int x, int y, int z) {
      double cd2 = 0;
      const std::array<int, 3> cell{x, y, z};
      for (int a = 0; a < 3; ++a) {
        const double clo = lo_[a] + cell[a] * h_, chi = clo + h_;
        const double d = p[a] < clo ? clo - p[a] : (p[a] > chi ? p[a] - chi : 0.0);
        cd2 += d * d;
      }
      if (cd2 > best.distance2) return;
      const std::size_t ci = cellIndex(x, y, z);
      for (uint32_t k = start_[ci]; k < start_[ci + 1]; ++k) {
        const uint32_t i = items_[k];
        if (stamp[i] == query) continue;
        stamp[i] = query;
        const auto& s = sphere_[i];
        const double dc = std::sqrt((p[0] - s[0]) * (p[0] - s[0]) + (p[1] - s[1]) * (p[1] - s[1]) + (p[2] - s[2]) * (p[2] - s[2]));
        if (dc > s[3] && (dc - s[3]) * (dc - s[3]) > best.distance2) continue;  // cannot beat the best
        const Vec3 q = closestOnTriangle(p, tris_[i][0], tris_[i][1], tris_[i][2]);
        const double d2 = dist2(p, q);
        if (d2 < best.distance2) best = Hit{q, d2, i};
      }
    };
    for (int z = blo[2]; z <= bhi[2]; ++z)
      for (int y = blo[1]; y <= bhi[1]; ++y) {
        if (std::abs(z - c[2]) == r || std::abs(y - c[1]) == r) {
          for (int x = blo[0]; x <= bhi[0]; ++x) visit(x, y, z);
        } else {
          if (c[0] - r >= 0) visit(c[0] - r, y, z);
          if (r > 0 && c[0] + r < dims_[0]) visit(c[0] + r, y, z);
        }
      }
    // Anything not yet found lies wholly in cells outside the box: bound its distance below.
    double bound = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      if (blo[a] > 0) bound = std::min(bound, std::max(0.0, p[a] - (lo_[a] + blo[a] * h_)));
      if (bhi[a] < dims_[a] - 1) bound = std::min(bound, std::max(0.0, (lo_[a] + (bhi[a] + 1) * h_) - p[a]));
    }
    if (bound == std::numeric_limits<double>::infinity()) break;  // the whole grid was searched
    if (best.distance2 <= bound * bound) break;
  }
  return best;
}

int TriangleGrid::cellOf(double x, int axis) const {
  const double f = std::floor((x - lo_[axis]) / h_);
  if (!(f >= 0)) return 0;
  return static_cast<int>(std::min(f, static_cast<double>(dims_[axis] - 1)));
}

SurfaceWalk::SurfaceWalk(const std::vector<std::array<Vec3, 3>>& triangles, std::vector<int32_t> corners)
    : tris_(triangles), corners_(std::move(corners)) {
  const std::size_t t = tris_.size();
  int32_t vertices = 0;
  for (int32_t v : corners_) vertices = std::max(vertices, v + 1);
  ringStart_.assign(static_cast<std::size_t>(vertices) + 1, 0);
  for (int32_t v : corners_) ++ringStart_[static_cast<std::size_t>(v) + 1];
  for (std::size_t v = 0; v < static_cast<std::size_t>(vertices); ++v) ringStart_[v + 1] += ringStart_[v];
  ring_.resize(corners_.size());
  std::vector<uint32_t> fill(ringStart_.begin(), ringStart_.end() - 1);
  for (std::size_t i = 0; i < t; ++i)
    for (int k = 0; k < 3; ++k) ring_[fill[corners_[3 * i + k]]++] = static_cast<uint32_t>(i);
  // Across edge (u, w) of triangle i: another triangle of u's ring that has w too.
  across_.assign(3 * t, -1);
  for (std::size_t i = 0; i < t; ++i)
    for (int k = 0; k < 3; ++k) {
      const int32_t u = corners_[3 * i + k], w = corners_[3 * i + (k + 1) % 3];
      for (uint32_t r = ringStart_[u]; r < ringStart_[u + 1] && across_[3 * i + k] < 0; ++r) {
        const uint32_t j = ring_[r];
        if (j == i) continue;
        for (int m = 0; m < 3; ++m)
          if (corners_[3 * j + m] == w) across_[3 * i + k] = static_cast<int32_t>(j);
      }
    }
}

TriangleGrid::Hit SurfaceWalk::descend(const Vec3& p, std::size_t start, int maxSteps) const {
  auto test = [&](std::size_t i, int& feature) {
    const Vec3 q = closestOnTriangle(p, tris_[i][0], tris_[i][1], tris_[i][2], &feature);
    return TriangleGrid::Hit{q, dist2(p, q), i};
  };
  int feature = kFace;
  TriangleGrid::Hit best = test(start, feature);
  for (int step = 0; step < maxSteps && feature != kFace; ++step) {
    TriangleGrid::Hit next = best;
    int nextFeature = feature;
    auto consider = [&](std::size_t j) {
      if (j == best.triangle) return;
      int f = kFace;
      const TriangleGrid::Hit h = test(j, f);
      if (h.distance2 < next.distance2) next = h, nextFeature = f;
    };
    if (feature < kCorner) {
      const int32_t j = across_[3 * best.triangle + (feature - kEdge)];
      if (j >= 0) consider(static_cast<std::size_t>(j));
    } else {
      const int32_t v = corners_[3 * best.triangle + (feature - kCorner)];
      for (uint32_t r = ringStart_[v]; r < ringStart_[v + 1]; ++r) consider(ring_[r]);
    }
    if (!(next.distance2 < best.distance2)) break;  // a local minimum
    best = next;
    feature = nextFeature;
  }
  return best;
}

}  // namespace eigenquad::detail
