#include "eigenquad/generate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <tuple>
#include <unordered_map>

namespace eigenquad {
namespace {

constexpr double kPi = 3.14159265358979323846;

void addTriangle(Mesh& m, int32_t a, int32_t b, int32_t c) {
  m.indices.insert(m.indices.end(), {a, b, c});
}

int32_t addVertex(Mesh& m, double x, double y, double z) {
  m.positions.insert(m.positions.end(), {x, y, z});
  return static_cast<int32_t>(m.vertexCount() - 1);
}

}  // namespace

Mesh makeIcosphere(int subdivisions) {
  Mesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const double base[12][3] = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                              {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& p : base) {
    const double s = 1.0 / std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    addVertex(m, p[0] * s, p[1] * s, p[2] * s);
  }
  m.indices = {0, 11, 5, 0, 5,  1,  0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11, 4,  11, 10, 2,  10, 7, 6, 7, 1, 8,
               3, 9,  4, 3, 4,  2,  3, 2, 6, 3, 6,  8,  3, 8,  9,  4, 9, 5, 2, 4,  11, 6,  2,  10, 8,  6, 7, 9, 8, 1};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int32_t, int32_t>, int32_t> midpoint;
    auto mid = [&](int32_t a, int32_t b) {
      auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      double p[3];
      double len = 0;
      for (int k = 0; k < 3; ++k) {
        p[k] = 0.5 * (m.positions[3 * a + k] + m.positions[3 * b + k]);
        len += p[k] * p[k];
      }
      len = std::sqrt(len);
      const int32_t v = addVertex(m, p[0] / len, p[1] / len, p[2] / len);
      midpoint.emplace(key, v);
      return v;
    };
    std::vector<int32_t> next;
    next.reserve(m.indices.size() * 4);
    for (std::size_t f = 0; f < m.faceCount(); ++f) {
      const int32_t a = m.corner(f, 0), b = m.corner(f, 1), c = m.corner(f, 2);
      const int32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      next.insert(next.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    m.indices.swap(next);
  }
  return m;
}

Mesh makeTorus(int nu, int nv, double majorRadius, double minorRadius) {
  Mesh m;
  for (int i = 0; i < nu; ++i) {
    const double u = 2 * kPi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = 2 * kPi * j / nv;
      const double rho = majorRadius + minorRadius * std::cos(v);
      addVertex(m, rho * std::cos(u), rho * std::sin(u), minorRadius * std::sin(v));
    }
  }
  auto id = [&](int i, int j) { return static_cast<int32_t>(((i + nu) % nu) * nv + (j + nv) % nv); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      // (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1) is counter-clockwise seen from outside.
      addTriangle(m, id(i, j), id(i + 1, j), id(i + 1, j + 1));
      addTriangle(m, id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  return m;
}

Mesh makeGenusSurface(int genus, int resolution, int smoothingSteps) {
  if (genus < 0) genus = 0;
  if (resolution < 1) resolution = 1;
  // Occupancy of a slab of unit cubes: (2g+1) x 3 x 1 with holes at (2i+1, 1); one cube for g = 0.
  const int nx = genus == 0 ? 1 : 2 * genus + 1;
  const int ny = genus == 0 ? 1 : 3;
  const int nz = 1;
  auto occupied = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) return false;
    return !(genus > 0 && y == 1 && x % 2 == 1);
  };
  Mesh m;
  std::map<std::tuple<int, int, int>, int32_t> lattice;
  auto vertexAt = [&](int X, int Y, int Z) {
    auto key = std::make_tuple(X, Y, Z);
    auto it = lattice.find(key);
    if (it != lattice.end()) return it->second;
    const double s = 1.0 / resolution;
    const int32_t v = addVertex(m, X * s, Y * s, Z * s);
    lattice.emplace(key, v);
    return v;
  };
  // For each outward direction: neighbour offset, face origin offset, and in-face axes u, v
  // with u x v = outward normal, so quads are counter-clockwise seen from outside.
  struct Side {
    std::array<int, 3> normal, origin, u, v;
  };
  const Side sides[6] = {
      {{1, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, 0, 0}, {0, 0, 1}, {0, 1, 0}},
      {{0, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}},  {{0, -1, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}},
      {{0, 0, 1}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {0, 0, 0}, {0, 1, 0}, {1, 0, 0}},
  };
  const int r = resolution;
  for (int x = 0; x < nx; ++x)
    for (int y = 0; y < ny; ++y)
      for (int z = 0; z < nz; ++z) {
        if (!occupied(x, y, z)) continue;
        for (const Side& s : sides) {
          if (occupied(x + s.normal[0], y + s.normal[1], z + s.normal[2])) continue;
          const int ox = (x + s.origin[0]) * r, oy = (y + s.origin[1]) * r, oz = (z + s.origin[2]) * r;
          auto at = [&](int i, int j) {
            return vertexAt(ox + i * s.u[0] + j * s.v[0], oy + i * s.u[1] + j * s.v[1], oz + i * s.u[2] + j * s.v[2]);
          };
          for (int i = 0; i < r; ++i)
            for (int j = 0; j < r; ++j) {
              const int32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
              addTriangle(m, a, b, c);
              addTriangle(m, a, c, d);
            }
        }
      }
  // Uniform Laplacian smoothing rounds the box corners (topology is unchanged).
  const std::size_t n = m.vertexCount();
  for (int step = 0; step < smoothingSteps; ++step) {
    std::vector<double> sum(3 * n, 0.0);
    std::vector<int> count(n, 0);
    for (std::size_t f = 0; f < m.faceCount(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int32_t a = m.corner(f, k), b = m.corner(f, (k + 1) % 3);
        for (int c = 0; c < 3; ++c) {
          sum[3 * a + c] += m.positions[3 * b + c];
          sum[3 * b + c] += m.positions[3 * a + c];
        }
        ++count[a];
        ++count[b];
      }
    for (std::size_t v = 0; v < n; ++v)
      for (int c = 0; c < 3; ++c)
        m.positions[3 * v + c] = 0.5 * m.positions[3 * v + c] + 0.5 * sum[3 * v + c] / count[v];
  }
  return m;
}

Mesh makeGridDisk(int n) {
  Mesh m;
  if (n < 1) n = 1;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) addVertex(m, static_cast<double>(i) / n, static_cast<double>(j) / n, 0.0);
  auto id = [&](int i, int j) { return static_cast<int32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      addTriangle(m, id(i, j), id(i + 1, j), id(i + 1, j + 1));
      addTriangle(m, id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

Mesh subdivideMidpoint(const Mesh& t) {
  Mesh m;
  m.positions = t.positions;
  std::map<std::pair<int32_t, int32_t>, int32_t> midpoint;
  auto mid = [&](int32_t a, int32_t b) {
    const auto key = std::minmax(a, b);
    auto it = midpoint.find(key);
    if (it != midpoint.end()) return it->second;
    const int32_t v = addVertex(m, 0.5 * (t.positions[3 * a] + t.positions[3 * b]), 0.5 * (t.positions[3 * a + 1] + t.positions[3 * b + 1]),
                                0.5 * (t.positions[3 * a + 2] + t.positions[3 * b + 2]));
    midpoint.emplace(key, v);
    return v;
  };
  m.indices.reserve(t.indices.size() * 4);
  for (std::size_t f = 0; f < t.faceCount(); ++f) {
    const int32_t a = t.corner(f, 0), b = t.corner(f, 1), c = t.corner(f, 2);
    const int32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    m.indices.insert(m.indices.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
  }
  return m;
}

Mesh concatenate(const Mesh& a, const Mesh& b, double shiftX) {
  Mesh m = a;
  const auto offset = static_cast<int32_t>(a.vertexCount());
  for (std::size_t v = 0; v < b.vertexCount(); ++v)
    addVertex(m, b.positions[3 * v] + shiftX, b.positions[3 * v + 1], b.positions[3 * v + 2]);
  for (int32_t i : b.indices) m.indices.push_back(i + offset);
  return m;
}

Mesh makeBowTie() {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0};
  m.indices = {0, 1, 2, 0, 3, 4};
  return m;
}

Mesh makeFin() {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -1, 0, 0.5, 0, 1};
  m.indices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  return m;
}

}  // namespace eigenquad
