// Quad meshes of known shape for the tests of the quad-mesh stages (quality, relaxation,
// snapping, fitting): a flat grid, the cube around the origin, the cube subdivided onto the
// unit sphere, which vertices lie on the boundary, and whether two have the same faces.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/quad_ops.hpp"

namespace eigenquad::testing {

// [0,1]^2 in z = 0 as n x n quads, counter-clockwise seen from +z; vertex (i, j) is i * (n+1) + j.
inline Mesh makeQuadGrid(int n) {
  Mesh m;
  m.degree = 4;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.positions.insert(m.positions.end(), {double(i) / n, double(j) / n, 0.0});
  auto id = [&](int i, int j) { return static_cast<int32_t>(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
  return m;
}

// The cube [-1,1]^3: vertex x + 2y + 4z at (2x-1, 2y-1, 2z-1), faces counter-clockwise from outside.
inline Mesh makeQuadCube() {
  Mesh m;
  m.degree = 4;
  for (int v = 0; v < 8; ++v)
    m.positions.insert(m.positions.end(), {2.0 * (v & 1) - 1, 2.0 * ((v >> 1) & 1) - 1, 2.0 * ((v >> 2) & 1) - 1});
  m.indices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  return m;
}

// The cube Catmull-Clark subdivided `levels` times (6 * 4^levels quads) with every vertex
// pushed onto the unit sphere; its first 8 vertices are the cube's corners (valence 3).
inline Mesh makeQuadSphere(int levels) {
  Mesh m = catmullClark(makeQuadCube(), levels).value();
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    const std::array<double, 3> p = m.position(v);
    const double r = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    for (int a = 0; a < 3; ++a) m.positions[3 * v + a] /= r;
  }
  return m;
}

// Whether b has a's faces, each in the same place and with the same vertices in the same
// cyclic order (alignDiagonals may start a quad at another corner): the same connectivity.
inline bool sameFacesUpToRotation(const Mesh& a, const Mesh& b) {
  if (a.degree != b.degree || a.indices.size() != b.indices.size()) return false;
  const std::size_t n = static_cast<std::size_t>(a.degree);
  for (std::size_t f = 0; f < a.faceCount(); ++f) {
    std::vector<int32_t> x(a.indices.begin() + static_cast<std::ptrdiff_t>(n * f), a.indices.begin() + static_cast<std::ptrdiff_t>(n * f + n));
    const std::vector<int32_t> y(b.indices.begin() + static_cast<std::ptrdiff_t>(n * f), b.indices.begin() + static_cast<std::ptrdiff_t>(n * f + n));
    bool same = false;
    for (std::size_t k = 0; k < n && !same; ++k, std::rotate(x.begin(), x.begin() + 1, x.end())) same = x == y;
    if (!same) return false;
  }
  return true;
}

// Vertices on an edge used by one face.
inline std::vector<bool> boundaryVertices(const Mesh& m) {
  std::map<std::pair<int32_t, int32_t>, int> uses;
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 0; k < m.degree; ++k) {
      const int32_t a = m.corner(f, k), b = m.corner(f, (k + 1) % m.degree);
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<bool> out(m.vertexCount(), false);
  for (const auto& [e, n] : uses)
    if (n == 1) out[e.first] = out[e.second] = true;
  return out;
}

}  // namespace eigenquad::testing
