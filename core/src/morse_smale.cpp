#include "eigenquad/morse_smale.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "detail/union_find.hpp"
#include "eigenquad/mesh_report.hpp"

namespace eigenquad {
namespace {

constexpr int32_t kNone = -1;

// Mesh connectivity the gradient needs: unique edges, the edge of each triangle side, the two
// triangles of each edge, and the edges around each vertex.
struct Topology {
  int32_t V = 0, E = 0, F = 0;
  std::vector<int32_t> edgeVertices;  // 2E, lower vertex index first
  std::vector<int32_t> faceEdges;     // 3F: side k of face f joins corner k and k+1
  std::vector<int32_t> edgeFaces;     // 2E
  std::vector<int32_t> vertexEdgeStart, vertexEdges;  // CSR
};

Topology buildTopology(const Mesh& m) {
  Topology t;
  t.V = static_cast<int32_t>(m.vertexCount());
  t.F = static_cast<int32_t>(m.faceCount());
  // Sides bucketed by their lower vertex (a counting sort), then each small bucket sorted by
  // the upper vertex: equal sides are adjacent.
  const std::size_t sideCount = m.indices.size();
  std::vector<int32_t> bucketStart(t.V + 1, 0), bucket(sideCount);
  auto lowOf = [&](std::size_t slot) {
    const int32_t a = m.indices[slot], b = m.indices[slot - slot % 3 + (slot % 3 + 1) % 3];
    return std::min(a, b);
  };
  auto highOf = [&](std::size_t slot) {
    const int32_t a = m.indices[slot], b = m.indices[slot - slot % 3 + (slot % 3 + 1) % 3];
    return std::max(a, b);
  };
  for (std::size_t i = 0; i < sideCount; ++i) ++bucketStart[lowOf(i) + 1];
  for (int32_t v = 0; v < t.V; ++v) bucketStart[v + 1] += bucketStart[v];
  {
    std::vector<int32_t> fill(bucketStart.begin(), bucketStart.end() - 1);
    for (std::size_t i = 0; i < sideCount; ++i) bucket[fill[lowOf(i)]++] = static_cast<int32_t>(i);
  }
  t.faceEdges.assign(sideCount, kNone);
  t.edgeVertices.reserve(sideCount);
  t.edgeFaces.reserve(sideCount);
  for (int32_t v = 0; v < t.V; ++v) {
    auto first = bucket.begin() + bucketStart[v], last = bucket.begin() + bucketStart[v + 1];
    std::sort(first, last, [&](int32_t x, int32_t y) { return highOf(x) != highOf(y) ? highOf(x) < highOf(y) : x < y; });
    for (auto i = first; i != last;) {
      auto j = i;
      while (j != last && highOf(*j) == highOf(*i)) ++j;
      const int32_t e = t.E++;
      t.edgeVertices.push_back(v);
      t.edgeVertices.push_back(highOf(*i));
      t.edgeFaces.push_back(*i / 3);
      t.edgeFaces.push_back(j - i > 1 ? *(i + 1) / 3 : kNone);
      for (auto k = i; k != j; ++k) t.faceEdges[*k] = e;
      i = j;
    }
  }
  t.vertexEdgeStart.assign(t.V + 1, 0);
  for (int32_t e = 0; e < t.E; ++e) {
    ++t.vertexEdgeStart[t.edgeVertices[2 * e] + 1];
    ++t.vertexEdgeStart[t.edgeVertices[2 * e + 1] + 1];
  }
  for (int32_t v = 0; v < t.V; ++v) t.vertexEdgeStart[v + 1] += t.vertexEdgeStart[v];
  t.vertexEdges.resize(2 * t.E);
  std::vector<int32_t> fill(t.vertexEdgeStart.begin(), t.vertexEdgeStart.end() - 1);
  for (int32_t e = 0; e < t.E; ++e) {
    t.vertexEdges[fill[t.edgeVertices[2 * e]]++] = e;
    t.vertexEdges[fill[t.edgeVertices[2 * e + 1]]++] = e;
  }
  return t;
}

// The discrete gradient: every cell is critical or paired with a neighbour of one dimension
// more or less.
struct Gradient {
  std::vector<int32_t> vertexPair;  // V: the edge a vertex is paired with, or kNone (critical)
  std::vector<int32_t> edgeFacePair;  // E: the triangle an edge is paired with, or kNone
  std::vector<char> edgeCritical;     // E
  std::vector<int32_t> facePair;      // F: the edge a triangle is paired with, or kNone (critical)
};

// ProcessLowerStars (Robins, Wood & Sheppard 2011) on a triangle mesh. Lower stars are
// small (a vertex's degree), so the two priority queues are plain lists scanned for their
// minimum. Cells of a lower star are ordered by their vertices' ranks, highest first
// (the filtration order): an edge (v, u) has key (rank u, -1), a triangle (v, u, w) the key
// (max rank, min rank); comparing keys lexicographically puts a face before its cofaces.
Gradient processLowerStars(const Mesh& m, const Topology& t, const std::vector<int32_t>& rank) {
  Gradient g;
  g.vertexPair.assign(t.V, kNone);
  g.edgeFacePair.assign(t.E, kNone);
  g.edgeCritical.assign(t.E, 0);
  g.facePair.assign(t.F, kNone);

  struct Cell {
    bool triangle;
    int32_t id;
    std::array<int, 2> key;
    int faces[2];     // triangle: local indices of its two lower-star edges
    bool assigned;    // paired or critical
  };
  std::vector<Cell> star;
  std::vector<int> pqZero, pqOne;
  for (int32_t v = 0; v < t.V; ++v) {
    star.clear();
    for (int32_t i = t.vertexEdgeStart[v]; i < t.vertexEdgeStart[v + 1]; ++i) {
      const int32_t e = t.vertexEdges[i];
      const int32_t u = t.edgeVertices[2 * e] == v ? t.edgeVertices[2 * e + 1] : t.edgeVertices[2 * e];
      if (rank[u] < rank[v]) star.push_back({false, e, {rank[u], -1}, {-1, -1}, false});
    }
    if (star.empty()) continue;  // a minimum
    const int edgeCount = static_cast<int>(star.size());
    // Lower-star triangles: each lies on two lower edges of v; find them through those edges.
    for (int a = 0; a < edgeCount; ++a)
      for (int side = 0; side < 2; ++side) {
        const int32_t f = t.edgeFaces[2 * star[a].id + side];
        if (f == kNone) continue;
        int32_t hiRank = -1, loRank = -1;
        bool lower = true;
        for (int k = 0; k < 3; ++k) {
          const int32_t w = m.corner(f, k);
          if (w == v) continue;
          if (rank[w] > rank[v]) lower = false;
          hiRank = std::max(hiRank, rank[w]);
          loRank = loRank < 0 ? rank[w] : std::min(loRank, rank[w]);
        }
        if (!lower) continue;
        bool seen = false;
        for (std::size_t c = edgeCount; c < star.size(); ++c) seen = seen || star[c].id == f;
        if (seen) continue;
        Cell tri{true, f, {hiRank, loRank}, {-1, -1}, false};
        int nf = 0;
        for (int k = 0; k < 3; ++k) {
          const int32_t e = t.faceEdges[3 * f + k];
          for (int b = 0; b < edgeCount; ++b)
            if (star[b].id == e) tri.faces[nf++] = b;
        }
        star.push_back(tri);
      }
    auto unassignedFaces = [&](const Cell& c) {
      int n = 0;
      for (int fi : c.faces)
        if (fi >= 0 && !star[fi].assigned) ++n;
      return n;
    };
    auto popMin = [&](std::vector<int>& q) {
      std::size_t best = 0;
      for (std::size_t i = 1; i < q.size(); ++i)
        if (star[q[i]].key < star[q[best]].key) best = i;
      const int c = q[best];
      q.erase(q.begin() + static_cast<std::ptrdiff_t>(best));
      return c;
    };
    auto pushCofacesWithOneFree = [&](int c) {
      for (std::size_t x = edgeCount; x < star.size(); ++x) {
        const Cell& tri = star[x];
        if (tri.assigned || (tri.faces[0] != c && tri.faces[1] != c)) continue;
        if (unassignedFaces(tri) == 1 && std::find(pqOne.begin(), pqOne.end(), static_cast<int>(x)) == pqOne.end())
          pqOne.push_back(static_cast<int>(x));
      }
    };
    pqZero.clear();
    pqOne.clear();
    int delta = 0;
    for (int a = 1; a < edgeCount; ++a)
      if (star[a].key < star[delta].key) delta = a;
    g.vertexPair[v] = star[delta].id;
    star[delta].assigned = true;
    for (int a = 0; a < edgeCount; ++a)
      if (a != delta) pqZero.push_back(a);
    pushCofacesWithOneFree(delta);
    while (!pqOne.empty() || !pqZero.empty()) {
      while (!pqOne.empty()) {
        const int alpha = popMin(pqOne);
        if (star[alpha].assigned) continue;
        if (unassignedFaces(star[alpha]) == 0) {
          pqZero.push_back(alpha);
          continue;
        }
        int face = -1;
        for (int fi : star[alpha].faces)
          if (fi >= 0 && !star[fi].assigned) face = fi;
        // pair (face edge, alpha triangle)
        g.edgeFacePair[star[face].id] = star[alpha].id;
        g.facePair[star[alpha].id] = star[face].id;
        star[face].assigned = star[alpha].assigned = true;
        pqZero.erase(std::remove(pqZero.begin(), pqZero.end(), face), pqZero.end());
        pushCofacesWithOneFree(alpha);
        pushCofacesWithOneFree(face);
      }
      if (!pqZero.empty()) {
        const int gamma = popMin(pqZero);
        if (star[gamma].assigned) continue;
        star[gamma].assigned = true;  // critical
        if (!star[gamma].triangle) g.edgeCritical[star[gamma].id] = 1;
        pushCofacesWithOneFree(gamma);
      }
    }
  }
  return g;
}

// The preconditions, checked in O(F) on the topology: every edge has two faces that walk it
// in opposite directions, the faces around every vertex form one fan, every vertex is used,
// and the surface is connected. (On failure, analyzeMesh says what is wrong.)
bool isClosedOrientedSurface(const Mesh& m, const Topology& t) {
  for (int32_t e = 0; e < t.E; ++e) {
    const int32_t f0 = t.edgeFaces[2 * e], f1 = t.edgeFaces[2 * e + 1];
    if (f1 == kNone) return false;
    // Sides of e in f0 and f1 must run in opposite directions; a third side is non-manifold.
    int found = 0;
    bool forward[2] = {false, false};
    for (int side = 0; side < 2; ++side) {
      const int32_t f = side == 0 ? f0 : f1;
      for (int k = 0; k < 3; ++k)
        if (t.faceEdges[3 * f + k] == e) {
          forward[side] = m.corner(f, k) == t.edgeVertices[2 * e];
          ++found;
        }
    }
    if (found != 2 || forward[0] == forward[1]) return false;
  }
  // Sides per edge: exactly two (a third side would have been bucketed into the same edge).
  std::vector<int32_t> sidesOfEdge(t.E, 0);
  for (int32_t e : t.faceEdges) ++sidesOfEdge[e];
  for (int32_t n : sidesOfEdge)
    if (n != 2) return false;
  // One fan per vertex: walking around v from one face across its edges must meet every face of v.
  std::vector<int32_t> faceCount(t.V, 0);
  for (int32_t v : m.indices) ++faceCount[v];
  std::vector<char> visited(t.V, 0);
  for (int32_t f0 = 0; f0 < t.F; ++f0)
    for (int k0 = 0; k0 < 3; ++k0) {
      const int32_t v = m.corner(f0, k0);
      if (visited[v]) continue;
      visited[v] = 1;
      int32_t f = f0, k = k0, steps = 0;
      do {
        const int32_t e = t.faceEdges[3 * f + k];  // side from v to the next corner
        f = t.edgeFaces[2 * e] == f ? t.edgeFaces[2 * e + 1] : t.edgeFaces[2 * e];
        k = 0;  // the neighbour walks the edge w -> v, so v's outgoing side there is v's corner
        while (m.corner(f, k) != v) ++k;
        ++steps;
      } while (!(f == f0 && k == k0) && steps <= faceCount[v]);
      if (steps != faceCount[v]) return false;
    }
  for (int32_t v = 0; v < t.V; ++v)
    if (faceCount[v] == 0) return false;
  detail::UnionFind uf(static_cast<std::size_t>(t.V));
  std::size_t components = static_cast<std::size_t>(t.V);
  for (int32_t e = 0; e < t.E; ++e)
    if (uf.unite(static_cast<std::size_t>(t.edgeVertices[2 * e]), static_cast<std::size_t>(t.edgeVertices[2 * e + 1]))) --components;
  return components == 1;
}

int32_t otherEnd(const Topology& t, int32_t e, int32_t v) {
  return t.edgeVertices[2 * e] == v ? t.edgeVertices[2 * e + 1] : t.edgeVertices[2 * e];
}

int32_t otherFace(const Topology& t, int32_t e, int32_t f) {
  return t.edgeFaces[2 * e] == f ? t.edgeFaces[2 * e + 1] : t.edgeFaces[2 * e];
}

}  // namespace

const char* criticalTypeName(CriticalType type) {
  switch (type) {
    case CriticalType::Minimum: return "min";
    case CriticalType::Saddle: return "saddle";
    case CriticalType::Maximum: return "max";
  }
  return "min";
}

int32_t Subdivision::neighbour(int32_t sub, int side) const {
  const int32_t f = sub / 6, k = (sub % 6) / 2, half = sub % 2;
  if (side == 1) return 6 * f + 2 * k + (1 - half);                            // (midpoint, centre)
  if (side == 2) return half == 0 ? 6 * f + 2 * ((k + 2) % 3) + 1 : 6 * f + 2 * ((k + 1) % 3);  // spoke
  const int32_t twin = sideTwin[3 * f + k];  // the other face walks the edge backwards
  return 6 * (twin / 3) + 2 * (twin % 3) + (1 - half);
}

Result<MorseSmaleComplex> extractMorseSmaleComplex(const Mesh& mesh, const std::vector<double>& field) {
  if (mesh.degree != 3) return Error{ErrorCode::InvalidArgument, "the Morse-Smale complex needs a triangle mesh"};
  if (field.size() != mesh.vertexCount())
    return Error{ErrorCode::InvalidArgument, "the field has " + std::to_string(field.size()) + " values but the mesh has " +
                                                 std::to_string(mesh.vertexCount()) + " vertices"};
  for (std::size_t i = 0; i < field.size(); ++i)
    if (!std::isfinite(field[i]))
      return Error{ErrorCode::NonFiniteCoordinate, "field value " + std::to_string(i) + " is NaN or infinite"};
  for (int32_t v : mesh.indices)
    if (v < 0 || static_cast<std::size_t>(v) >= mesh.vertexCount())
      return Error{ErrorCode::IndexOutOfRange, "a face references vertex " + std::to_string(v) + " but the mesh has " +
                                                   std::to_string(mesh.vertexCount()) + " vertices"};
  const auto [lo, hi] = std::minmax_element(field.begin(), field.end());
  if (mesh.faceCount() == 0) return Error{ErrorCode::Empty, "the mesh has no faces"};
  // Constant up to rounding (eigenfield 0 is the constant vector, computed to ~1e-14): its
  // critical points would be noise.
  if (!(*hi - *lo > 1e-9 * std::max(std::abs(*hi), std::abs(*lo))))
    return Error{ErrorCode::InvalidArgument, "the field is constant (up to rounding): it has no Morse-Smale complex"};

  const Topology t = buildTopology(mesh);
  if (!isClosedOrientedSurface(mesh, t)) {
    // The full report names what is wrong, and where.
    auto report = analyzeMesh(mesh);
    if (!report) return report.error();
    SurfaceRequirements req;
    req.singleComponent = true;
    if (auto st = checkSurface(*report, req); !st) return st.error();
    if (report->unreferencedVertices > 0)
      return Error{ErrorCode::InvalidArgument, std::to_string(report->unreferencedVertices) + " vertices are used by no face"};
    return Error{ErrorCode::Unsupported, "the mesh is not a closed, oriented surface with one component"};
  }
  // Simulation of simplicity: order by value, ties by vertex index.
  std::vector<int32_t> order(t.V);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return field[a] != field[b] ? field[a] < field[b] : a < b; });
  std::vector<int32_t> rank(t.V);
  for (int32_t i = 0; i < t.V; ++i) rank[order[i]] = i;

  const Gradient g = processLowerStars(mesh, t, rank);

  MorseSmaleComplex c;
  c.valueMin = *lo;
  c.valueMax = *hi;
  Subdivision& s = c.subdivision;
  s.vertexCount = t.V;
  s.edgeCount = t.E;
  s.faceCount = t.F;
  s.edgeVertices = t.edgeVertices;
  s.faceEdges = t.faceEdges;
  s.sideTwin.assign(3 * static_cast<std::size_t>(t.F), kNone);
  for (int32_t f = 0; f < t.F; ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t e = t.faceEdges[3 * f + k], gface = otherFace(t, e, f);
      for (int j = 0; j < 3; ++j)
        if (t.faceEdges[3 * gface + j] == e && (gface != f || j != k)) s.sideTwin[3 * f + k] = 3 * gface + j;
    }
  const int32_t edgeNode0 = t.V, faceNode0 = t.V + t.E;
  s.positions.resize(3 * static_cast<std::size_t>(t.V + t.E + t.F));
  std::copy(mesh.positions.begin(), mesh.positions.end(), s.positions.begin());
  for (int32_t e = 0; e < t.E; ++e)
    for (int k = 0; k < 3; ++k)
      s.positions[3 * (edgeNode0 + e) + k] = 0.5 * (mesh.positions[3 * t.edgeVertices[2 * e] + k] + mesh.positions[3 * t.edgeVertices[2 * e + 1] + k]);
  for (int32_t f = 0; f < t.F; ++f)
    for (int k = 0; k < 3; ++k)
      s.positions[3 * (faceNode0 + f) + k] =
          (mesh.positions[3 * mesh.corner(f, 0) + k] + mesh.positions[3 * mesh.corner(f, 1) + k] + mesh.positions[3 * mesh.corner(f, 2) + k]) / 3;
  s.triangles.resize(18 * static_cast<std::size_t>(t.F));
  for (int32_t f = 0; f < t.F; ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = mesh.corner(f, k), b = mesh.corner(f, (k + 1) % 3);
      const int32_t mid = edgeNode0 + t.faceEdges[3 * f + k], centre = faceNode0 + f;
      const std::size_t base = 3 * (6 * static_cast<std::size_t>(f) + 2 * k);
      s.triangles[base + 0] = a, s.triangles[base + 1] = mid, s.triangles[base + 2] = centre;
      s.triangles[base + 3] = mid, s.triangles[base + 4] = b, s.triangles[base + 5] = centre;
    }

  // Critical points, each attributed to the vertex whose lower star holds it.
  struct Found {
    CriticalType type;
    int32_t vertex, cell;
  };
  std::vector<Found> found;
  for (int32_t v = 0; v < t.V; ++v)
    if (g.vertexPair[v] == kNone) found.push_back({CriticalType::Minimum, v, v});
  for (int32_t e = 0; e < t.E; ++e)
    if (g.edgeCritical[e]) {
      const int32_t a = t.edgeVertices[2 * e], b = t.edgeVertices[2 * e + 1];
      found.push_back({CriticalType::Saddle, rank[a] > rank[b] ? a : b, e});
    }
  for (int32_t f = 0; f < t.F; ++f)
    if (g.facePair[f] == kNone) {
      int32_t top = mesh.corner(f, 0);
      for (int k = 1; k < 3; ++k)
        if (rank[mesh.corner(f, k)] > rank[top]) top = mesh.corner(f, k);
      found.push_back({CriticalType::Maximum, top, f});
    }
  // Deterministic order: by type, then by the rank of the vertex, then by the cell's other
  // vertices (a split multi-saddle has several saddles on one vertex).
  auto cellKey = [&](const Found& x) {
    std::array<int32_t, 3> key{-1, -1, -1};
    if (x.type == CriticalType::Minimum) key[0] = rank[x.cell];
    if (x.type == CriticalType::Saddle) {
      key[0] = std::max(rank[t.edgeVertices[2 * x.cell]], rank[t.edgeVertices[2 * x.cell + 1]]);
      key[1] = std::min(rank[t.edgeVertices[2 * x.cell]], rank[t.edgeVertices[2 * x.cell + 1]]);
    }
    if (x.type == CriticalType::Maximum) {
      for (int k = 0; k < 3; ++k) key[k] = rank[mesh.corner(x.cell, k)];
      std::sort(key.begin(), key.end(), std::greater<int32_t>());
    }
    return key;
  };
  std::sort(found.begin(), found.end(), [&](const Found& x, const Found& y) {
    if (x.type != y.type) return x.type < y.type;
    return cellKey(x) < cellKey(y);
  });
  std::vector<int32_t> criticalOfVertex(t.V, kNone), criticalOfEdge(t.E, kNone), criticalOfFace(t.F, kNone);
  for (const Found& x : found) {
    const auto index = static_cast<int32_t>(c.criticalPoints.size());
    CriticalPoint p{x.type, x.vertex, x.cell, 0, field[x.vertex]};
    if (x.type == CriticalType::Minimum) {
      p.node = x.cell;
      criticalOfVertex[x.cell] = index;
      ++c.minima;
    } else if (x.type == CriticalType::Saddle) {
      p.node = edgeNode0 + x.cell;
      criticalOfEdge[x.cell] = index;
      ++c.saddles;
    } else {
      p.node = faceNode0 + x.cell;
      criticalOfFace[x.cell] = index;
      ++c.maxima;
    }
    c.criticalPoints.push_back(p);
  }
  c.eulerCharacteristic = t.V - t.E + t.F;
  if (c.minima - c.saddles + c.maxima != c.eulerCharacteristic)
    return Error{ErrorCode::Internal, "Morse relation failed: " + std::to_string(c.minima) + " minima - " + std::to_string(c.saddles) +
                                          " saddles + " + std::to_string(c.maxima) + " maxima != Euler characteristic " +
                                          std::to_string(c.eulerCharacteristic)};

  // Separatrices: gradient paths from every saddle edge, two down and two up.
  for (int32_t si = c.minima; si < c.minima + c.saddles; ++si) {
    const int32_t e = c.criticalPoints[si].cell;
    int32_t ends[2] = {t.edgeVertices[2 * e], t.edgeVertices[2 * e + 1]};
    if (rank[ends[0]] > rank[ends[1]]) std::swap(ends[0], ends[1]);  // lower endpoint first
    for (int32_t x : ends) {
      Arc a{ArcKind::Descending, si, kNone, {edgeNode0 + e}, {}};
      while (true) {
        a.nodes.push_back(x);
        a.vertices.push_back(x);
        const int32_t pe = g.vertexPair[x];
        if (pe == kNone) break;
        a.nodes.push_back(edgeNode0 + pe);
        x = otherEnd(t, pe, x);
      }
      a.extremum = criticalOfVertex[x];
      c.arcs.push_back(std::move(a));
    }
    int32_t faces[2] = {t.edgeFaces[2 * e], t.edgeFaces[2 * e + 1]};
    auto faceKey = [&](int32_t f) {
      std::array<int32_t, 3> key{rank[mesh.corner(f, 0)], rank[mesh.corner(f, 1)], rank[mesh.corner(f, 2)]};
      std::sort(key.begin(), key.end(), std::greater<int32_t>());
      return key;
    };
    if (faceKey(faces[1]) < faceKey(faces[0])) std::swap(faces[0], faces[1]);
    for (int32_t f : faces) {
      Arc a{ArcKind::Ascending, si, kNone, {edgeNode0 + e}, {}};
      while (true) {
        a.nodes.push_back(faceNode0 + f);
        const int32_t pe = g.facePair[f];
        if (pe == kNone) break;
        a.nodes.push_back(edgeNode0 + pe);
        f = otherFace(t, pe, f);
        if (a.nodes.size() > 2 * static_cast<std::size_t>(t.F) + 4)
          return Error{ErrorCode::Internal, "an ascending gradient path does not end (the gradient has a cycle)"};
      }
      a.extremum = criticalOfFace[f];
      c.arcs.push_back(std::move(a));
    }
  }

  // Cells: sub-triangles joined across every sub-edge that no arc runs along.
  std::vector<char> halfPrimalOnArc(2 * static_cast<std::size_t>(t.E), 0);  // (edge, endpoint 0/1)
  std::vector<char> halfDualOnArc(3 * static_cast<std::size_t>(t.F), 0);    // (face, side)
  for (const Arc& a : c.arcs)
    for (std::size_t i = 0; i + 1 < a.nodes.size(); ++i) {
      int32_t p = a.nodes[i], q = a.nodes[i + 1];
      if (a.kind == ArcKind::Descending) {  // (edge midpoint, vertex) or (vertex, edge midpoint)
        if (p < edgeNode0) std::swap(p, q);
        const int32_t e = p - edgeNode0;
        halfPrimalOnArc[2 * e + (t.edgeVertices[2 * e] == q ? 0 : 1)] = 1;
      } else {  // (edge midpoint, face centre) or reverse
        if (p >= faceNode0) std::swap(p, q);
        const int32_t e = p - edgeNode0, f = q - faceNode0;
        for (int k = 0; k < 3; ++k)
          if (t.faceEdges[3 * f + k] == e) halfDualOnArc[3 * f + k] = 1;
      }
    }
  const std::size_t subCount = 6 * static_cast<std::size_t>(t.F);
  if (c.saddles == 0) {
    // One minimum and one maximum on a sphere: no arcs, no cells (no quadrangulation).
    c.cellOfTriangle.assign(subCount, kNone);
    return c;
  }
  // Flood fill across every sub-edge that no arc runs along.
  auto blocked = [&](int32_t sub, int side) {
    const int32_t f = sub / 6, k = (sub % 6) / 2, half = sub % 2;
    if (side == 1) return halfDualOnArc[3 * f + k] != 0;
    if (side == 2) return false;  // spokes are never on an arc
    const int32_t e = t.faceEdges[3 * f + k];
    const int32_t endpoint = mesh.corner(f, half == 0 ? k : (k + 1) % 3);
    return halfPrimalOnArc[2 * e + (t.edgeVertices[2 * e] == endpoint ? 0 : 1)] != 0;
  };
  c.cellOfTriangle.assign(subCount, kNone);
  std::vector<int32_t> stack;
  for (std::size_t seed = 0; seed < subCount; ++seed) {
    if (c.cellOfTriangle[seed] != kNone) continue;
    const auto id = static_cast<int32_t>(c.cells.size());
    c.cells.push_back(Cell{kNone, kNone, {kNone, kNone}, 0});
    c.cellOfTriangle[seed] = id;
    stack.push_back(static_cast<int32_t>(seed));
    while (!stack.empty()) {
      const int32_t sub = stack.back();
      stack.pop_back();
      ++c.cells[id].triangles;
      for (int side = 0; side < 3; ++side) {
        if (blocked(sub, side)) continue;
        const int32_t nb = s.neighbour(sub, side);
        if (c.cellOfTriangle[nb] == kNone) {
          c.cellOfTriangle[nb] = id;
          stack.push_back(nb);
        }
      }
    }
  }
  // Every sub-triangle flows down from its mesh-vertex corner to one minimum and up from
  // its triangle to one maximum; a cell takes the pair of its sub-triangles (checked equal).
  std::vector<int32_t> minOfVertex(t.V, kNone), maxOfFace(t.F, kNone);
  std::vector<int32_t> path;
  for (int32_t v0 = 0; v0 < t.V; ++v0) {
    int32_t x = v0;
    path.clear();
    while (minOfVertex[x] == kNone && g.vertexPair[x] != kNone) {
      path.push_back(x);
      x = otherEnd(t, g.vertexPair[x], x);
    }
    const int32_t m = minOfVertex[x] != kNone ? minOfVertex[x] : criticalOfVertex[x];
    minOfVertex[x] = m;
    for (int32_t p : path) minOfVertex[p] = m;
  }
  for (int32_t f0 = 0; f0 < t.F; ++f0) {
    int32_t f = f0;
    path.clear();
    while (maxOfFace[f] == kNone && g.facePair[f] != kNone) {
      path.push_back(f);
      f = otherFace(t, g.facePair[f], f);
      if (path.size() > static_cast<std::size_t>(t.F)) return Error{ErrorCode::Internal, "the gradient has a cycle"};
    }
    const int32_t M = maxOfFace[f] != kNone ? maxOfFace[f] : criticalOfFace[f];
    maxOfFace[f] = M;
    for (int32_t p : path) maxOfFace[p] = M;
  }
  for (int32_t f = 0; f < t.F; ++f)
    for (int k = 0; k < 3; ++k)
      for (int side = 0; side < 2; ++side) {
        const std::size_t sub = 6 * static_cast<std::size_t>(f) + 2 * k + side;
        Cell& cell = c.cells[c.cellOfTriangle[sub]];
        const int32_t corner = mesh.corner(f, side == 0 ? k : (k + 1) % 3);
        const int32_t m = minOfVertex[corner], M = maxOfFace[f];
        if (cell.minimum == kNone) {
          cell.minimum = m;
          cell.maximum = M;
        } else if (cell.minimum != m || cell.maximum != M) {
          return Error{ErrorCode::Internal, "check failed: cell " + std::to_string(c.cellOfTriangle[sub]) +
                                                " holds sub-triangles that flow to different extrema"};
        }
      }
  // The saddles of a cell: those on its closure with an arc to its minimum and one to its maximum.
  std::unordered_map<int32_t, std::vector<int32_t>> saddleAtNode;
  for (int32_t si = c.minima; si < c.minima + c.saddles; ++si) saddleAtNode[c.criticalPoints[si].node].push_back(si);
  for (std::size_t sub = 0; sub < subCount; ++sub) {
    Cell& cell = c.cells[c.cellOfTriangle[sub]];
    const int32_t mid = s.triangles[3 * sub] >= edgeNode0 ? s.triangles[3 * sub] : s.triangles[3 * sub + 1];
    auto it = saddleAtNode.find(mid);
    if (it == saddleAtNode.end()) continue;
    for (int32_t si : it->second) {
      bool toMin = false, toMax = false;
      for (int a = 0; a < 4; ++a) {
        const Arc& arc = c.arcs[4 * (si - c.minima) + a];
        if (arc.kind == ArcKind::Descending && arc.extremum == cell.minimum) toMin = true;
        if (arc.kind == ArcKind::Ascending && arc.extremum == cell.maximum) toMax = true;
      }
      if (!toMin || !toMax) continue;
      if (cell.saddles[0] == kNone) cell.saddles[0] = si;
      else if (cell.saddles[0] != si && cell.saddles[1] == kNone) cell.saddles[1] = si;
    }
  }
  for (Cell& cell : c.cells)
    if (cell.saddles[1] == kNone) cell.saddles[1] = cell.saddles[0];
  if (auto st = validateComplex(c); !st) return st.error();
  return c;
}

Status validateComplex(const MorseSmaleComplex& c) {
  auto fail = [](const std::string& what) { return Status{ErrorCode::Internal, "check failed: " + what}; };
  if (c.minima - c.saddles + c.maxima != c.eulerCharacteristic) return fail("Morse relation #min - #saddles + #max = chi");
  if (c.arcs.size() != 4 * static_cast<std::size_t>(c.saddles)) return fail("four arcs per saddle");
  if (c.cells.size() != 2 * static_cast<std::size_t>(c.saddles))
    return fail("cells = 2 x saddles (" + std::to_string(c.cells.size()) + " cells, " + std::to_string(c.saddles) + " saddles)");
  const Subdivision& s = c.subdivision;
  const std::size_t subCount = s.triangles.size() / 3;
  if (c.cellOfTriangle.size() != subCount) return fail("every sub-triangle has a cell");
  if (c.saddles == 0) return Status::success();  // a sphere with one minimum and one maximum
  std::vector<int32_t> count(c.cells.size(), 0);
  for (int32_t id : c.cellOfTriangle) {
    if (id < 0 || static_cast<std::size_t>(id) >= c.cells.size()) return fail("cell labels in range");
    ++count[id];
  }
  for (std::size_t i = 0; i < c.cells.size(); ++i)
    if (count[i] != c.cells[i].triangles || count[i] == 0) return fail("cell " + std::to_string(i) + " triangle count");

  // Arcs of opposite direction share only saddle nodes: no crossing, no touching.
  const int32_t edgeNode0 = s.vertexCount;
  std::vector<char> onDescending(s.positions.size() / 3, 0);
  for (const Arc& a : c.arcs)
    if (a.kind == ArcKind::Descending)
      for (int32_t n : a.nodes) onDescending[n] = 1;
  std::unordered_set<int32_t> saddleNodes;
  for (int32_t i = c.minima; i < c.minima + c.saddles; ++i) saddleNodes.insert(c.criticalPoints[i].node);
  for (const Arc& a : c.arcs) {
    if (a.kind != ArcKind::Ascending) continue;
    for (int32_t n : a.nodes)
      if (onDescending[n] && !saddleNodes.count(n))
        return fail("an ascending and a descending arc meet at node " + std::to_string(n) + ", which is not a saddle");
    if (c.criticalPoints[a.extremum].type != CriticalType::Maximum) return fail("ascending arcs end at maxima");
  }
  for (const Arc& a : c.arcs)
    if (a.kind == ArcKind::Descending && c.criticalPoints[a.extremum].type != CriticalType::Minimum)
      return fail("descending arcs end at minima");

  // Each cell is a disk: chi = V - E + F = 1 over its closed sub-triangles, counted for all
  // cells at once: a node counts once for every distinct cell among the sub-triangles around
  // it, an edge once per cell on either side (2 chi = 2 V + 2 F - 2 E, integers).
  if (s.sideTwin.size() != 3 * static_cast<std::size_t>(s.faceCount)) return fail("the subdivision has its side table");
  std::vector<long> chi2(c.cells.size(), 0);
  std::vector<int32_t> seen, starts;
  // `seen` holds the cell labels around one node in cyclic order. Each cell counts once for
  // the node; a cell that appears in two separate runs around it is pinched there (two
  // pieces touching at a point), which no disk is.
  bool pinched = false;
  int32_t pinchNode = -1;
  auto countNode = [&](int32_t node) {
    starts.clear();
    const std::size_t n = seen.size();
    for (std::size_t i = 0; i < n; ++i)
      if (seen[i] != seen[(i + n - 1) % n]) starts.push_back(seen[i]);
    if (starts.empty()) starts.push_back(seen[0]);
    std::sort(starts.begin(), starts.end());
    if (std::adjacent_find(starts.begin(), starts.end()) != starts.end() && !pinched) {
      pinched = true;
      pinchNode = node;
    }
    starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
    for (int32_t id : starts) chi2[id] += 2;
    seen.clear();
  };
  for (int32_t f = 0; f < s.faceCount; ++f) {  // centres
    for (int i = 0; i < 6; ++i) seen.push_back(c.cellOfTriangle[6 * f + i]);
    countNode(s.vertexCount + s.edgeCount + f);
  }
  for (int32_t f = 0; f < s.faceCount; ++f)  // midpoints, once per edge
    for (int k = 0; k < 3; ++k) {
      const int32_t twin = s.sideTwin[3 * f + k];
      if (twin < 3 * f + k) continue;
      for (int32_t sub : {6 * f + 2 * k, 6 * f + 2 * k + 1, 6 * (twin / 3) + 2 * (twin % 3), 6 * (twin / 3) + 2 * (twin % 3) + 1})
        seen.push_back(c.cellOfTriangle[sub]);  // cyclic order around the midpoint
      countNode(s.vertexCount + s.faceEdges[3 * f + k]);
    }
  {  // mesh vertices: walk the fan of each vertex once
    std::vector<char> done(s.vertexCount, 0);
    for (int32_t f0 = 0; f0 < s.faceCount; ++f0)
      for (int k0 = 0; k0 < 3; ++k0) {
        const int32_t v = s.triangles[3 * (6 * f0 + 2 * k0)];
        if (done[v]) continue;
        done[v] = 1;
        int32_t f = f0, k = k0, steps = 0;
        do {
          seen.push_back(c.cellOfTriangle[6 * f + 2 * ((k + 2) % 3) + 1]);  // cyclic order around v
          seen.push_back(c.cellOfTriangle[6 * f + 2 * k]);
          const int32_t twin = s.sideTwin[3 * f + k];  // across v's outgoing side; v is the twin side's end
          f = twin / 3;
          k = (twin % 3 + 1) % 3;
        } while (!(f == f0 && k == k0) && ++steps < 1 << 20);
        countNode(v);
      }
  }
  for (std::size_t sub = 0; sub < subCount; ++sub) {
    const int32_t id = c.cellOfTriangle[sub];
    chi2[id] += 2;
    for (int side = 0; side < 3; ++side) chi2[id] -= c.cellOfTriangle[s.neighbour(static_cast<int32_t>(sub), side)] != id ? 2 : 1;
  }
  {  // cells meet only along arcs
    std::unordered_set<int64_t> arcEdges;
    auto key = [](int32_t a, int32_t b) { return static_cast<int64_t>(std::min(a, b)) << 32 | static_cast<uint32_t>(std::max(a, b)); };
    for (const Arc& a : c.arcs)
      for (std::size_t i = 0; i + 1 < a.nodes.size(); ++i) arcEdges.insert(key(a.nodes[i], a.nodes[i + 1]));
    std::size_t boundaryOnArcs = 0;
    for (std::size_t sub = 0; sub < subCount; ++sub)
      for (int side = 0; side < 3; ++side) {
        const int32_t nb = s.neighbour(static_cast<int32_t>(sub), side);
        if (nb < static_cast<int32_t>(sub) || c.cellOfTriangle[nb] == c.cellOfTriangle[sub]) continue;
        // the shared sub-edge: side 0 (corner, midpoint), 1 (midpoint, centre), 2 (corner, centre)
        const int32_t* tri = &s.triangles[3 * sub];
        const int32_t half = static_cast<int32_t>(sub % 2);
        int32_t a = 0, b = 0;
        if (side == 0) a = tri[0], b = tri[1];
        else if (side == 1) a = half == 0 ? tri[1] : tri[0], b = tri[2];
        else a = half == 0 ? tri[0] : tri[1], b = tri[2];
        if (!arcEdges.count(key(a, b)))
          return fail("cells meet only along arcs (sub-triangles " + std::to_string(sub) + " and " + std::to_string(nb) +
                      " are in different cells across a sub-edge on no arc)");
        ++boundaryOnArcs;
      }
    // The converse does not hold: an extremum reached by a single arc lies inside one cell,
    // and that arc is a slit whose two sides bound the same cell (Fig. 6b of the paper).
    (void)boundaryOnArcs;
  }
  if (pinched) return fail("every cell is a disk (a cell touches itself at subdivision node " + std::to_string(pinchNode) + ")");
  {  // each cell is connected: one flood fill per cell
    std::vector<char> reached(subCount, 0);
    std::vector<int32_t> stack;
    std::size_t pieces = 0;
    for (std::size_t seed = 0; seed < subCount; ++seed) {
      if (reached[seed]) continue;
      ++pieces;
      reached[seed] = 1;
      stack.push_back(static_cast<int32_t>(seed));
      while (!stack.empty()) {
        const int32_t sub = stack.back();
        stack.pop_back();
        for (int side = 0; side < 3; ++side) {
          const int32_t nb = s.neighbour(sub, side);
          if (!reached[nb] && c.cellOfTriangle[nb] == c.cellOfTriangle[sub]) {
            reached[nb] = 1;
            stack.push_back(nb);
          }
        }
      }
    }
    if (pieces != c.cells.size())
      return fail("every cell is connected (" + std::to_string(pieces) + " pieces for " + std::to_string(c.cells.size()) + " cells)");
  }
  for (std::size_t id = 0; id < c.cells.size(); ++id) {
    const Cell& cell = c.cells[id];
    if (cell.minimum < 0 || cell.maximum < 0 || cell.saddles[0] < 0)
      return fail("cell " + std::to_string(id) + " has a minimum, a maximum and a saddle on its boundary");
    if (chi2[id] != 2)
      return fail("cell " + std::to_string(id) + " is a disk (its Euler characteristic is " + std::to_string(chi2[id] / 2.0) + ")");
  }
  (void)edgeNode0;
  return Status::success();
}

}  // namespace eigenquad
