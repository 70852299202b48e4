#include "eigenquad/morse_smale.hpp"

#include <algorithm>
#include <memory>
#include <optional>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>

#include "detail/large_array.hpp"
#include "eigenquad/mesh_report.hpp"

namespace eigenquad {
namespace detail {

// Mesh connectivity the gradient needs. Edges are numbered by (lower vertex, upper vertex);
// the two sides of an edge are twins; a vertex's faces are walked through twins, so no
// per-vertex lists are stored.
struct Topology {
  int32_t V = 0, E = 0, F = 0;
  std::vector<int32_t> edgeVertices;  // 2E, lower vertex index first
  std::vector<int32_t> faceEdges;     // 3F: the edge of side `slot`
  std::vector<int32_t> sideTwin;      // 3F: the other side of the same edge (closed surfaces only)
  std::vector<int32_t> vertexSide;    // V: the first side (lowest slot) leaving each vertex, kNone if unused
  std::vector<int32_t> vertexFaces;   // V: sides leaving each vertex (its face count)
  bool edgesPaired = true;            // every edge: two sides, in different faces, opposite directions
};

}  // namespace detail

struct MeshTopology {
  detail::Topology t;
};

namespace {

using detail::Topology;

constexpr int32_t kNone = -1;

// Side k of a face joins corner k and corner k+1; `slot` = 3f + k names it.
inline int32_t nextSlot(int32_t slot) { return slot % 3 == 2 ? slot - 2 : slot + 1; }

// The side leaving v after `slot` (which leaves v) in the fan around v.
inline int32_t nextAround(const Topology& t, int32_t slot) { return nextSlot(t.sideTwin[slot]); }

Topology buildTopology(const Mesh& m) {
  Topology t;
  t.V = static_cast<int32_t>(m.vertexCount());
  t.F = static_cast<int32_t>(m.faceCount());
  const int32_t* idx = m.indices.data();
  const auto sideCount = static_cast<int32_t>(m.indices.size());
  // Sides bucketed by their lower vertex (a counting sort), then each small bucket sorted by
  // (upper vertex, slot): the sides of one edge are adjacent, lowest slot first.
  std::vector<int32_t> bucketStart = detail::largeVector<int32_t>(t.V + 1, 0);
  std::vector<int32_t> bucket = detail::largeVector<int32_t>(sideCount);
  detail::assignLarge(t.vertexSide, t.V, kNone);
  detail::assignLarge(t.vertexFaces, t.V, 0);
  for (int32_t i = 0; i < sideCount; ++i) {
    const int32_t a = idx[i], b = idx[nextSlot(i)];
    ++bucketStart[std::min(a, b) + 1];
    if (t.vertexSide[a] == kNone) t.vertexSide[a] = i;
    ++t.vertexFaces[a];
  }
  for (int32_t v = 0; v < t.V; ++v) bucketStart[v + 1] += bucketStart[v];
  {
    std::vector<int32_t> fill = detail::largeVector<int32_t>(t.V);
    std::copy(bucketStart.begin(), bucketStart.end() - 1, fill.begin());
    for (int32_t i = 0; i < sideCount; ++i) bucket[fill[std::min(idx[i], idx[nextSlot(i)])]++] = i;
  }
  detail::assignLarge(t.faceEdges, sideCount, kNone);
  detail::assignLarge(t.sideTwin, sideCount, kNone);
  detail::reserveLarge(t.edgeVertices, sideCount);
  std::vector<uint64_t> keys;  // (upper vertex, slot) of one bucket
  for (int32_t v = 0; v < t.V; ++v) {
    keys.clear();
    for (int32_t i = bucketStart[v]; i < bucketStart[v + 1]; ++i) {
      const int32_t slot = bucket[i];
      const int32_t hi = std::max(idx[slot], idx[nextSlot(slot)]);
      keys.push_back(static_cast<uint64_t>(hi) << 32 | static_cast<uint32_t>(slot));
    }
    if (keys.size() <= 16) {
      for (std::size_t i = 1; i < keys.size(); ++i)
        for (std::size_t j = i; j > 0 && keys[j] < keys[j - 1]; --j) std::swap(keys[j], keys[j - 1]);
    } else {
      std::sort(keys.begin(), keys.end());
    }
    for (std::size_t i = 0; i < keys.size();) {
      const uint64_t hi = keys[i] >> 32;
      std::size_t j = i + 1;
      while (j < keys.size() && keys[j] >> 32 == hi) ++j;
      const int32_t e = t.E++;
      t.edgeVertices.push_back(v);
      t.edgeVertices.push_back(static_cast<int32_t>(hi));
      for (std::size_t k = i; k < j; ++k) t.faceEdges[static_cast<uint32_t>(keys[k])] = e;
      const auto s0 = static_cast<int32_t>(static_cast<uint32_t>(keys[i]));
      const auto s1 = static_cast<int32_t>(static_cast<uint32_t>(keys[j - 1]));
      // Manifold and oriented: exactly two sides, of two faces, walking the edge both ways.
      if (j - i != 2 || s0 / 3 == s1 / 3 || (idx[s0] == v) == (idx[s1] == v)) {
        t.edgesPaired = false;
      } else {
        t.sideTwin[s0] = s1;
        t.sideTwin[s1] = s0;
      }
      i = j;
    }
  }
  return t;
}

// The preconditions, checked in O(F) on the topology: every edge has two faces that walk it
// in opposite directions, the faces around every vertex form one fan, every vertex is used,
// and the surface is connected. (On failure, analyzeMesh says what is wrong.)
bool isClosedOrientedSurface(const Topology& t) {
  if (!t.edgesPaired) return false;
  // One fan per vertex: walking around v from one face across its edges must meet every face
  // of v. (Paired edges exclude faces with a repeated corner, so a twin's next side leaves v.)
  for (int32_t v = 0; v < t.V; ++v) {
    const int32_t first = t.vertexSide[v];
    if (first == kNone) return false;
    int32_t slot = first, steps = 0;
    do {
      slot = nextAround(t, slot);
      ++steps;
    } while (slot != first && steps <= t.vertexFaces[v]);
    if (steps != t.vertexFaces[v]) return false;
  }
  // Connected: every face reached from face 0 across edges (with single fans, the same as
  // every vertex reached along edges).
  std::vector<char> reached = detail::largeVector<char>(t.F, 0);
  std::vector<int32_t> stack{0};
  reached[0] = 1;
  int32_t count = 1;
  while (!stack.empty()) {
    const int32_t f = stack.back();
    stack.pop_back();
    for (int k = 0; k < 3; ++k) {
      const int32_t g = t.sideTwin[3 * f + k] / 3;
      if (!reached[g]) {
        reached[g] = 1;
        ++count;
        stack.push_back(g);
      }
    }
  }
  return count == t.F;
}

// Simulation of simplicity: the rank of every vertex in the order (value, index). An LSD
// radix sort on the values' bits (made monotone; -0 counts as +0, as for operator<), stable,
// so equal values keep index order.
std::vector<int32_t> rankByValue(const std::vector<double>& field) {
  const std::size_t n = field.size();
  struct Item {
    uint64_t key;
    int32_t vertex;
  };
  std::vector<Item> a = detail::largeVector<Item>(n), b = detail::largeVector<Item>(n);
  constexpr int kBits = 11, kPasses = 6;
  std::vector<std::array<int32_t, 1 << kBits>> count(kPasses);
  for (auto& c : count) c.fill(0);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = field[i] == 0 ? 0.0 : field[i];
    uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    bits = bits >> 63 ? ~bits : bits | uint64_t{1} << 63;
    a[i] = {bits, static_cast<int32_t>(i)};
    for (int p = 0; p < kPasses; ++p) ++count[p][(bits >> (kBits * p)) & ((1 << kBits) - 1)];
  }
  for (int p = 0; p < kPasses; ++p) {
    auto& c = count[p];
    if (std::find(c.begin(), c.end(), static_cast<int32_t>(n)) != c.end()) continue;  // one digit: nothing moves
    int32_t sum = 0;
    for (int32_t& x : c) {
      const int32_t k = x;
      x = sum;
      sum += k;
    }
    for (std::size_t i = 0; i < n; ++i) b[c[(a[i].key >> (kBits * p)) & ((1 << kBits) - 1)]++] = a[i];
    a.swap(b);
  }
  std::vector<int32_t> rank = detail::largeVector<int32_t>(n);
  for (std::size_t i = 0; i < n; ++i) rank[a[i].vertex] = static_cast<int32_t>(i);
  return rank;
}

// The discrete gradient: every cell is critical or paired with a neighbour of one dimension
// more or less.
struct Gradient {
  std::vector<int32_t> vertexPair;  // V: the edge a vertex is paired with, or kNone (critical)
  std::vector<char> edgeCritical;   // E
  std::vector<int32_t> facePair;    // F: the edge a triangle is paired with, or kNone (critical)
};

// ProcessLowerStars (Robins, Wood & Sheppard 2011) on a triangle mesh. Lower stars are
// small (a vertex's degree), so the two priority queues are plain lists scanned for their
// minimum. Cells of a lower star are ordered by their vertices' ranks, highest first
// (the filtration order): an edge (v, u) has key (rank u, -1), a triangle (v, u, w) the key
// (max rank, min rank); comparing keys lexicographically puts a face before its cofaces.
// The star lists edges by index and triangles as met through them, so that even equal keys
// (two triangles on the same three vertices) are resolved the same way every time.
Gradient processLowerStars(const Mesh& m, const Topology& t, const std::vector<int32_t>& rank) {
  Gradient g;
  detail::assignLarge(g.vertexPair, t.V, kNone);
  detail::assignLarge(g.edgeCritical, t.E, char{0});
  detail::assignLarge(g.facePair, t.F, kNone);
  const int32_t* idx = m.indices.data();

  struct StarCell {
    bool triangle;
    int32_t id;
    std::array<int, 2> key;
    int faces[2];     // triangle: local indices of its two lower-star edges
    bool assigned;    // paired or critical
  };
  struct LowerEdge {
    int32_t edge, firstSlot, secondSlot;
  };
  std::vector<StarCell> star;
  std::vector<LowerEdge> lower;
  std::vector<int> pqZero, pqOne;
  for (int32_t v = 0; v < t.V; ++v) {
    const int32_t rv = rank[v];
    lower.clear();
    const int32_t first = t.vertexSide[v];
    int32_t slot = first;
    do {
      const int32_t u = idx[nextSlot(slot)];
      const int32_t twin = t.sideTwin[slot];
      if (rank[u] < rv) lower.push_back({t.faceEdges[slot], std::min(slot, twin), std::max(slot, twin)});
      slot = nextSlot(twin);
    } while (slot != first);
    if (lower.empty()) continue;  // a minimum
    for (std::size_t i = 1; i < lower.size(); ++i)
      for (std::size_t j = i; j > 0 && lower[j].edge < lower[j - 1].edge; --j) std::swap(lower[j], lower[j - 1]);
    star.clear();
    for (const LowerEdge& le : lower) {
      const int32_t a = t.edgeVertices[2 * le.edge], b = t.edgeVertices[2 * le.edge + 1];
      star.push_back({false, le.edge, {rank[a == v ? b : a], -1}, {-1, -1}, false});
    }
    const int edgeCount = static_cast<int>(star.size());
    // Lower-star triangles: each lies on two lower edges of v; find them through those edges.
    for (const LowerEdge& le : lower)
      for (int32_t side : {le.firstSlot, le.secondSlot}) {
        const int32_t f = side / 3;
        int32_t hiRank = -1, loRank = -1;
        bool isLower = true;
        for (int k = 0; k < 3; ++k) {
          const int32_t w = idx[3 * f + k];
          if (w == v) continue;
          if (rank[w] > rv) isLower = false;
          hiRank = std::max(hiRank, rank[w]);
          loRank = loRank < 0 ? rank[w] : std::min(loRank, rank[w]);
        }
        if (!isLower) continue;
        bool seen = false;
        for (std::size_t c = edgeCount; c < star.size(); ++c) seen = seen || star[c].id == f;
        if (seen) continue;
        StarCell tri{true, f, {hiRank, loRank}, {-1, -1}, false};
        int nf = 0;
        for (int k = 0; k < 3; ++k) {
          const int32_t e = t.faceEdges[3 * f + k];
          for (int b = 0; b < edgeCount; ++b)
            if (star[b].id == e) tri.faces[nf++] = b;
        }
        star.push_back(tri);
      }
    auto unassignedFaces = [&](const StarCell& c) {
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
        const StarCell& tri = star[x];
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

// Disjoint sets over int32 in which the smaller index is always the root, so every label
// points down (parent <= x) and one ascending pass turns the forest into labels numbered by
// each set's smallest element.
inline int32_t findRoot(int32_t* parent, int32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

inline bool uniteRoots(int32_t* parent, int32_t a, int32_t b) {
  a = findRoot(parent, a);
  b = findRoot(parent, b);
  if (a == b) return false;
  if (a < b) parent[b] = a;
  else parent[a] = b;
  return true;
}

// Per side `slot` of a mesh triangle, what the arcs block there.
constexpr uint8_t kPrimalHalf0 = 1;  // the half mesh edge at corner k (sub-triangle 6f + 2k)
constexpr uint8_t kPrimalHalf1 = 2;  // the half mesh edge at corner k+1 (sub-triangle 6f + 2k + 1)
constexpr uint8_t kDualHalf = 4;     // the half dual edge from the midpoint to the centre

// The distinct labels around one subdivision node, in cyclic order: each adds 2 to its
// cell's 2 chi; a label that starts two separate runs means the cell is pinched there.
bool countNodeLabels(const int32_t* seen, std::size_t n, std::vector<int32_t>& starts, std::vector<long>& chi2) {
  starts.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (seen[i] != seen[(i + n - 1) % n]) starts.push_back(seen[i]);
  if (starts.empty()) starts.push_back(seen[0]);
  std::sort(starts.begin(), starts.end());
  const bool pinched = std::adjacent_find(starts.begin(), starts.end()) != starts.end();
  starts.erase(std::unique(starts.begin(), starts.end()), starts.end());
  for (int32_t id : starts) chi2[id] += 2;
  return pinched;
}

int64_t nodePairKey(int32_t a, int32_t b) {
  return static_cast<int64_t>(std::min(a, b)) << 32 | static_cast<uint32_t>(std::max(a, b));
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

namespace {

// What the extraction and subdivideMesh both require of the mesh before its topology: triangles,
// indices in range, at least one face.
Status checkTriangleMesh(const Mesh& mesh) {
  if (mesh.degree != 3) return Status{ErrorCode::InvalidArgument, "the Morse-Smale complex needs a triangle mesh"};
  for (int32_t v : mesh.indices)
    if (v < 0 || static_cast<std::size_t>(v) >= mesh.vertexCount())
      return Status{ErrorCode::IndexOutOfRange, "a face references vertex " + std::to_string(v) + " but the mesh has " +
                                                    std::to_string(mesh.vertexCount()) + " vertices"};
  if (mesh.faceCount() == 0) return Status{ErrorCode::Empty, "the mesh has no faces"};
  return Status::success();
}

// The topology of a closed, oriented surface of one component, or what is wrong and where.
Result<Topology> closedTopology(const Mesh& mesh) {
  Topology t = buildTopology(mesh);
  if (!isClosedOrientedSurface(t)) {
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
  return t;
}

// Whether `t` is the topology of `mesh` (its counts, and every face's sides on the edges of
// its corners): a prepared one of another mesh is not used.
bool topologyOf(const Topology& t, const Mesh& mesh) {
  if (static_cast<std::size_t>(t.V) != mesh.vertexCount() || static_cast<std::size_t>(t.F) != mesh.faceCount() ||
      t.faceEdges.size() != mesh.indices.size() || t.sideTwin.size() != mesh.indices.size() || t.vertexSide.size() != mesh.vertexCount())
    return false;
  for (std::size_t slot = 0; slot < mesh.indices.size(); ++slot) {
    const int32_t e = t.faceEdges[slot];
    if (e < 0 || e >= t.E) return false;
    const int32_t a = mesh.indices[slot], b = mesh.indices[static_cast<std::size_t>(nextSlot(static_cast<int32_t>(slot)))];
    if (t.edgeVertices[2 * static_cast<std::size_t>(e)] != std::min(a, b) || t.edgeVertices[2 * static_cast<std::size_t>(e) + 1] != std::max(a, b))
      return false;
  }
  return true;
}

// The subdivision's arrays from the mesh and its topology (whose edge and side tables it
// copies): one function for the complex's extraction and for subdivideMesh.
void fillSubdivision(Subdivision& s, const Mesh& mesh, const Topology& t) {
  const int32_t V = t.V, E = t.E, F = t.F;
  const int32_t* idx = mesh.indices.data();
  s.vertexCount = V;
  s.edgeCount = E;
  s.faceCount = F;
  s.edgeVertices = t.edgeVertices;
  s.faceEdges = t.faceEdges;
  s.sideTwin = t.sideTwin;
  const int32_t* edgeVertices = s.edgeVertices.data();
  const int32_t* faceEdges = s.faceEdges.data();
  const int32_t edgeNode0 = V, faceNode0 = V + E;
  {
    detail::assignLarge(s.positions, 3 * (static_cast<std::size_t>(V) + E + F));
    double* out = s.positions.data();
    const double* p = mesh.positions.data();
    std::copy(mesh.positions.begin(), mesh.positions.end(), out);
    for (int32_t e = 0; e < E; ++e) {
      const double* a = p + 3 * static_cast<std::size_t>(edgeVertices[2 * e]);
      const double* b = p + 3 * static_cast<std::size_t>(edgeVertices[2 * e + 1]);
      double* o = out + 3 * (static_cast<std::size_t>(edgeNode0) + e);
      for (int k = 0; k < 3; ++k) o[k] = 0.5 * (a[k] + b[k]);
    }
    for (int32_t f = 0; f < F; ++f) {
      const double* a = p + 3 * static_cast<std::size_t>(idx[3 * f]);
      const double* b = p + 3 * static_cast<std::size_t>(idx[3 * f + 1]);
      const double* d = p + 3 * static_cast<std::size_t>(idx[3 * f + 2]);
      double* o = out + 3 * (static_cast<std::size_t>(faceNode0) + f);
      for (int k = 0; k < 3; ++k) o[k] = (a[k] + b[k] + d[k]) / 3;
    }
  }
  detail::assignLarge(s.triangles, 18 * static_cast<std::size_t>(F));
  for (int32_t f = 0; f < F; ++f) {
    int32_t* tri = s.triangles.data() + 18 * static_cast<std::size_t>(f);
    const int32_t centre = faceNode0 + f;
    for (int k = 0; k < 3; ++k, tri += 6) {
      const int32_t a = idx[3 * f + k], b = idx[3 * f + (k + 1) % 3];
      const int32_t mid = edgeNode0 + faceEdges[3 * f + k];
      tri[0] = a, tri[1] = mid, tri[2] = centre;
      tri[3] = mid, tri[4] = b, tri[5] = centre;
    }
  }
}

// The topology of `mesh`: `prepared` when it is this mesh's, else built into `own`.
Result<const Topology*> topologyFor(const Mesh& mesh, const MeshTopology* prepared, std::optional<Topology>& own) {
  if (prepared && topologyOf(prepared->t, mesh)) return &prepared->t;
  auto built = closedTopology(mesh);
  if (!built) return built.error();
  own = std::move(built.value());
  return &*own;
}

}  // namespace

Result<std::shared_ptr<const MeshTopology>> prepareTopology(const Mesh& mesh) {
  if (Status st = checkTriangleMesh(mesh); !st) return st.error();
  auto t = closedTopology(mesh);
  if (!t) return t.error();
  auto out = std::make_shared<MeshTopology>();
  out->t = std::move(t.value());
  return std::shared_ptr<const MeshTopology>(std::move(out));
}

Result<Subdivision> subdivideMesh(const Mesh& mesh, const MeshTopology* prepared) {
  if (Status st = checkTriangleMesh(mesh); !st) return st.error();
  std::optional<Topology> own;
  auto t = topologyFor(mesh, prepared, own);
  if (!t) return t.error();
  Subdivision s;
  fillSubdivision(s, mesh, *t.value());
  return s;
}

Result<MorseSmaleComplex> extractMorseSmaleComplex(const Mesh& mesh, const std::vector<double>& field, const MeshTopology* prepared) {
  if (mesh.degree != 3) return Error{ErrorCode::InvalidArgument, "the Morse-Smale complex needs a triangle mesh"};
  if (field.size() != mesh.vertexCount())
    return Error{ErrorCode::InvalidArgument, "the field has " + std::to_string(field.size()) + " values but the mesh has " +
                                                 std::to_string(mesh.vertexCount()) + " vertices"};
  for (std::size_t i = 0; i < field.size(); ++i)
    if (!std::isfinite(field[i]))
      return Error{ErrorCode::NonFiniteCoordinate, "field value " + std::to_string(i) + " is NaN or infinite"};
  if (Status st = checkTriangleMesh(mesh); !st) return st.error();
  const auto [lo, hi] = std::minmax_element(field.begin(), field.end());
  // Constant up to rounding (eigenfield 0 is the constant vector, computed to ~1e-14): its
  // critical points would be noise.
  if (!(*hi - *lo > 1e-9 * std::max(std::abs(*hi), std::abs(*lo))))
    return Error{ErrorCode::InvalidArgument, "the field is constant (up to rounding): it has no Morse-Smale complex"};

  std::optional<Topology> own;
  auto topology = topologyFor(mesh, prepared, own);
  if (!topology) return topology.error();
  const Topology& t = *topology.value();
  const std::vector<int32_t> rank = rankByValue(field);
  Gradient g = processLowerStars(mesh, t, rank);
  const int32_t* idx = mesh.indices.data();
  const int32_t V = t.V, E = t.E, F = t.F;
  const std::vector<int32_t>& vertexSide = t.vertexSide;

  MorseSmaleComplex c;
  c.valueMin = *lo;
  c.valueMax = *hi;
  c.preparedTopology = !own;
  Subdivision& s = c.subdivision;
  fillSubdivision(s, mesh, t);
  const int32_t* edgeVertices = s.edgeVertices.data();
  const int32_t* faceEdges = s.faceEdges.data();
  const int32_t* sideTwin = s.sideTwin.data();
  const int32_t edgeNode0 = V, faceNode0 = V + E;
  // The side of edge e in face f, and the face across it.
  auto sideOf = [&](int32_t e, int32_t f) {
    int32_t slot = 3 * f;
    while (faceEdges[slot] != e) ++slot;
    return slot;
  };
  auto otherFace = [&](int32_t e, int32_t f) { return sideTwin[sideOf(e, f)] / 3; };
  auto otherEnd = [&](int32_t e, int32_t v) { return edgeVertices[2 * e] == v ? edgeVertices[2 * e + 1] : edgeVertices[2 * e]; };
  // The lower-slot side of edge e, found around its endpoint v.
  auto firstSideOf = [&](int32_t e, int32_t v) {
    int32_t slot = vertexSide[v];
    while (faceEdges[slot] != e) slot = nextSlot(sideTwin[slot]);
    return std::min(slot, sideTwin[slot]);
  };

  // Critical points, each attributed to the vertex whose lower star holds it.
  struct Found {
    CriticalType type;
    int32_t vertex, cell;
    std::array<int32_t, 3> key;  // deterministic order: ranks of the cell's vertices, highest first
  };
  std::vector<Found> found;
  for (int32_t v = 0; v < V; ++v)
    if (g.vertexPair[v] == kNone) found.push_back({CriticalType::Minimum, v, v, {rank[v], -1, -1}});
  for (int32_t e = 0; e < E; ++e)
    if (g.edgeCritical[e]) {
      const int32_t a = edgeVertices[2 * e], b = edgeVertices[2 * e + 1];
      const int32_t top = rank[a] > rank[b] ? a : b, bottom = top == a ? b : a;
      found.push_back({CriticalType::Saddle, top, e, {rank[top], rank[bottom], -1}});
    }
  for (int32_t f = 0; f < F; ++f)
    if (g.facePair[f] == kNone) {
      int32_t top = idx[3 * f];
      for (int k = 1; k < 3; ++k)
        if (rank[idx[3 * f + k]] > rank[top]) top = idx[3 * f + k];
      std::array<int32_t, 3> key{rank[idx[3 * f]], rank[idx[3 * f + 1]], rank[idx[3 * f + 2]]};
      std::sort(key.begin(), key.end(), std::greater<int32_t>());
      found.push_back({CriticalType::Maximum, top, f, key});
    }
  // By type, then by the rank of the vertex, then by the cell's other vertices (a split
  // multi-saddle has several saddles on one vertex).
  std::sort(found.begin(), found.end(), [](const Found& x, const Found& y) {
    if (x.type != y.type) return x.type < y.type;
    return x.key < y.key;
  });
  // The critical cells' indices, stored where the gradient has "unpaired": ~index.
  for (const Found& x : found) {
    const auto index = static_cast<int32_t>(c.criticalPoints.size());
    CriticalPoint p{x.type, x.vertex, x.cell, 0, field[x.vertex]};
    if (x.type == CriticalType::Minimum) {
      p.node = x.cell;
      g.vertexPair[x.cell] = ~index;
      ++c.minima;
    } else if (x.type == CriticalType::Saddle) {
      p.node = edgeNode0 + x.cell;
      ++c.saddles;
    } else {
      p.node = faceNode0 + x.cell;
      g.facePair[x.cell] = ~index;
      ++c.maxima;
    }
    c.criticalPoints.push_back(p);
  }
  found = std::vector<Found>();
  c.eulerCharacteristic = V - E + F;
  if (c.minima - c.saddles + c.maxima != c.eulerCharacteristic)
    return Error{ErrorCode::Internal, "Morse relation failed: " + std::to_string(c.minima) + " minima - " + std::to_string(c.saddles) +
                                          " saddles + " + std::to_string(c.maxima) + " maxima != Euler characteristic " +
                                          std::to_string(c.eulerCharacteristic)};

  // Separatrices: gradient paths from every saddle edge, two down and two up.
  c.arcs.reserve(4 * static_cast<std::size_t>(c.saddles));
  for (int32_t si = c.minima; si < c.minima + c.saddles; ++si) {
    const int32_t e = c.criticalPoints[si].cell;
    int32_t ends[2] = {edgeVertices[2 * e], edgeVertices[2 * e + 1]};
    if (rank[ends[0]] > rank[ends[1]]) std::swap(ends[0], ends[1]);  // lower endpoint first
    for (int32_t x : ends) {
      Arc a{ArcKind::Descending, si, kNone, {edgeNode0 + e}, {}};
      while (true) {
        a.nodes.push_back(x);
        a.vertices.push_back(x);
        const int32_t pe = g.vertexPair[x];
        if (pe < 0) {
          a.extremum = ~pe;
          break;
        }
        a.nodes.push_back(edgeNode0 + pe);
        x = otherEnd(pe, x);
      }
      c.arcs.push_back(std::move(a));
    }
    const int32_t side0 = firstSideOf(e, ends[0]);
    int32_t faces[2] = {side0 / 3, sideTwin[side0] / 3};
    auto faceKey = [&](int32_t f) {
      std::array<int32_t, 3> key{rank[idx[3 * f]], rank[idx[3 * f + 1]], rank[idx[3 * f + 2]]};
      std::sort(key.begin(), key.end(), std::greater<int32_t>());
      return key;
    };
    if (faceKey(faces[1]) < faceKey(faces[0])) std::swap(faces[0], faces[1]);
    for (int32_t f : faces) {
      Arc a{ArcKind::Ascending, si, kNone, {edgeNode0 + e}, {}};
      while (true) {
        a.nodes.push_back(faceNode0 + f);
        const int32_t pe = g.facePair[f];
        if (pe < 0) {
          a.extremum = ~pe;
          break;
        }
        a.nodes.push_back(edgeNode0 + pe);
        f = otherFace(pe, f);
        if (a.nodes.size() > 2 * static_cast<std::size_t>(F) + 4)
          return Error{ErrorCode::Internal, "an ascending gradient path does not end (the gradient has a cycle)"};
      }
      c.arcs.push_back(std::move(a));
    }
  }

  const std::size_t subCount = 6 * static_cast<std::size_t>(F);
  if (c.saddles == 0) {
    // One minimum and one maximum on a sphere: no arcs, no cells (no quadrangulation).
    c.cellOfTriangle.assign(subCount, kNone);
    return c;
  }
  // Cells: sub-triangles joined across every sub-edge that no arc runs along. First what the
  // arcs block, per side of a mesh triangle.
  std::vector<uint8_t> blocked = detail::largeVector<uint8_t>(3 * static_cast<std::size_t>(F), 0);
  for (const Arc& a : c.arcs)
    for (std::size_t i = 0; i + 1 < a.nodes.size(); ++i) {
      int32_t p = a.nodes[i], q = a.nodes[i + 1];
      if (a.kind == ArcKind::Descending) {  // (edge midpoint, vertex) or (vertex, edge midpoint)
        if (p < edgeNode0) std::swap(p, q);
        const int32_t side = firstSideOf(p - edgeNode0, q), twin = sideTwin[side];
        // The half at q: corner k of the side that starts at q, corner k+1 of the other.
        if (idx[side] == q) blocked[side] |= kPrimalHalf0, blocked[twin] |= kPrimalHalf1;
        else blocked[side] |= kPrimalHalf1, blocked[twin] |= kPrimalHalf0;
      } else {  // (edge midpoint, face centre) or reverse
        if (p >= faceNode0) std::swap(p, q);
        blocked[sideOf(p - edgeNode0, q - faceNode0)] |= kDualHalf;
      }
    }
  // Connected components by disjoint sets kept in the label array itself (smallest
  // sub-triangle as root): the six sub-triangles of a triangle form a cycle 0-1-...-5 whose
  // links 0-1, 2-3, 4-5 are the half dual edges (blocked by ascending arcs) and the others
  // spokes (never on an arc); then the two halves of every mesh edge join its two triangles
  // unless a descending arc runs along them.
  detail::assignLarge(c.cellOfTriangle, subCount);
  int32_t* label = c.cellOfTriangle.data();
  for (int32_t f = 0; f < F; ++f) {
    int32_t* l = label + 6 * static_cast<std::size_t>(f);
    const int32_t base = 6 * f;
    const bool cut0 = blocked[3 * f] & kDualHalf, cut1 = blocked[3 * f + 1] & kDualHalf, cut2 = blocked[3 * f + 2] & kDualHalf;
    // Around the centre: each cut starts a new piece, rooted at its first sub-triangle; the
    // piece holding 5 continues into 0 (5-0 is a spoke).
    l[0] = base;
    for (int i = 1; i < 6; ++i) l[i] = (i == 1 && cut0) || (i == 3 && cut1) || (i == 5 && cut2) ? base + i : l[i - 1];
    if (const int32_t last = l[5]; last != base)
      for (int i = 1; i < 6; ++i)
        if (l[i] == last) l[i] = base;
  }
  for (int32_t slot = 0; slot < 3 * F; ++slot) {
    const int32_t twin = sideTwin[slot];
    if (twin < slot) continue;
    const int32_t a = 6 * (slot / 3) + 2 * (slot % 3), b = 6 * (twin / 3) + 2 * (twin % 3);
    if (!(blocked[slot] & kPrimalHalf0)) uniteRoots(label, a, b + 1);
    if (!(blocked[slot] & kPrimalHalf1)) uniteRoots(label, a + 1, b);
  }
  blocked = std::vector<uint8_t>();
  for (std::size_t sub = 0; sub < subCount; ++sub) {
    const int32_t p = label[sub];
    if (p == static_cast<int32_t>(sub)) {
      label[sub] = static_cast<int32_t>(c.cells.size());
      c.cells.push_back(Cell{kNone, kNone, {kNone, kNone}, 0});
    } else {
      label[sub] = label[p];  // p < sub already holds its set's cell
    }
    ++c.cells[label[sub]].triangles;
  }
  // Every sub-triangle flows down from its mesh-vertex corner to one minimum and up from
  // its triangle to one maximum; a cell takes the pair of its sub-triangles (checked equal).
  std::vector<int32_t> minOfVertex = detail::largeVector<int32_t>(V, kNone), maxOfFace = detail::largeVector<int32_t>(F, kNone);
  std::vector<int32_t> path;
  for (int32_t v0 = 0; v0 < V; ++v0) {
    int32_t x = v0;
    path.clear();
    while (minOfVertex[x] == kNone && g.vertexPair[x] >= 0) {
      path.push_back(x);
      x = otherEnd(g.vertexPair[x], x);
    }
    const int32_t m = minOfVertex[x] != kNone ? minOfVertex[x] : ~g.vertexPair[x];
    minOfVertex[x] = m;
    for (int32_t p : path) minOfVertex[p] = m;
  }
  for (int32_t f0 = 0; f0 < F; ++f0) {
    int32_t f = f0;
    path.clear();
    while (maxOfFace[f] == kNone && g.facePair[f] >= 0) {
      path.push_back(f);
      f = otherFace(g.facePair[f], f);
      if (path.size() > static_cast<std::size_t>(F)) return Error{ErrorCode::Internal, "the gradient has a cycle"};
    }
    const int32_t M = maxOfFace[f] != kNone ? maxOfFace[f] : ~g.facePair[f];
    maxOfFace[f] = M;
    for (int32_t p : path) maxOfFace[p] = M;
  }
  g = Gradient();
  for (int32_t f = 0; f < F; ++f) {
    const int32_t M = maxOfFace[f];
    const int32_t m[3] = {minOfVertex[idx[3 * f]], minOfVertex[idx[3 * f + 1]], minOfVertex[idx[3 * f + 2]]};
    for (int i = 0; i < 6; ++i) {  // sub-triangle 2k + half lies at corner k + half
      const std::size_t sub = 6 * static_cast<std::size_t>(f) + i;
      Cell& cell = c.cells[label[sub]];
      const int32_t mi = m[((i + 1) / 2) % 3];
      if (cell.minimum == kNone) {
        cell.minimum = mi;
        cell.maximum = M;
      } else if (cell.minimum != mi || cell.maximum != M) {
        return Error{ErrorCode::Internal, "check failed: cell " + std::to_string(label[sub]) +
                                              " holds sub-triangles that flow to different extrema"};
      }
    }
  }
  // The saddles of a cell: those on its closure with an arc to its minimum and one to its
  // maximum, met in sub-triangle order (the four sub-triangles at each saddle's midpoint).
  std::vector<std::pair<int32_t, int32_t>> atSaddle;  // (sub-triangle, saddle)
  atSaddle.reserve(4 * static_cast<std::size_t>(c.saddles));
  for (int32_t si = c.minima; si < c.minima + c.saddles; ++si) {
    const int32_t e = c.criticalPoints[si].cell;
    const int32_t side = firstSideOf(e, edgeVertices[2 * e]);
    for (int32_t sd : {side, sideTwin[side]})
      for (int half = 0; half < 2; ++half) atSaddle.push_back({6 * (sd / 3) + 2 * (sd % 3) + half, si});
  }
  std::sort(atSaddle.begin(), atSaddle.end());
  for (const auto& [sub, si] : atSaddle) {
    Cell& cell = c.cells[label[sub]];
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
  for (Cell& cell : c.cells)
    if (cell.saddles[1] == kNone) cell.saddles[1] = cell.saddles[0];
  if (auto st = validateComplex(c); !st) return st.error();
  return c;
}

// The checks look at every sub-triangle, but only where labels change do they need more than
// a comparison: nodes with one cell around them, and sub-edges inside a cell, add fixed
// amounts to the Euler characteristics. Cells are counted as pieces: the runs of equal labels
// around each triangle's centre, joined across mesh edges by disjoint sets.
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
  const auto cellCount = static_cast<int32_t>(c.cells.size());
  std::vector<int32_t> count(c.cells.size(), 0);
  for (int32_t id : c.cellOfTriangle) {
    if (id < 0 || id >= cellCount) return fail("cell labels in range");
    ++count[id];
  }
  for (std::size_t i = 0; i < c.cells.size(); ++i)
    if (count[i] != c.cells[i].triangles || count[i] == 0) return fail("cell " + std::to_string(i) + " triangle count");

  // Arcs of opposite direction share only saddle nodes: no crossing, no touching.
  std::vector<int32_t> descendingNodes, saddleNodes;
  for (const Arc& a : c.arcs)
    if (a.kind == ArcKind::Descending) descendingNodes.insert(descendingNodes.end(), a.nodes.begin(), a.nodes.end());
  std::sort(descendingNodes.begin(), descendingNodes.end());
  for (int32_t i = c.minima; i < c.minima + c.saddles; ++i) saddleNodes.push_back(c.criticalPoints[i].node);
  std::sort(saddleNodes.begin(), saddleNodes.end());
  for (const Arc& a : c.arcs) {
    if (a.kind != ArcKind::Ascending) continue;
    for (int32_t n : a.nodes)
      if (std::binary_search(descendingNodes.begin(), descendingNodes.end(), n) &&
          !std::binary_search(saddleNodes.begin(), saddleNodes.end(), n))
        return fail("an ascending and a descending arc meet at node " + std::to_string(n) + ", which is not a saddle");
    if (c.criticalPoints[a.extremum].type != CriticalType::Maximum) return fail("ascending arcs end at maxima");
  }
  for (const Arc& a : c.arcs)
    if (a.kind == ArcKind::Descending && c.criticalPoints[a.extremum].type != CriticalType::Minimum)
      return fail("descending arcs end at minima");

  // Each cell is a disk: chi = V - E + F = 1 over its closed sub-triangles, counted for all
  // cells at once (2 chi = 2 V + 2 F - 2 E, integers). A node counts once for every distinct
  // cell around it; a cell that appears in two separate runs around a node is pinched there
  // (two pieces touching at a point), which no disk is. A sub-triangle counts 2, each of its
  // three sides -1, or -2 when the cell across differs: 2 chi = 2 (node cells) - triangles -
  // (sides facing another cell).
  const int32_t F = s.faceCount;
  if (s.sideTwin.size() != 3 * static_cast<std::size_t>(F)) return fail("the subdivision has its side table");
  if (subCount != 6 * static_cast<std::size_t>(F)) return fail("the subdivision has six sub-triangles per triangle");
  const int32_t* label = c.cellOfTriangle.data();
  const int32_t* tri = s.triangles.data();
  const int32_t* sideTwin = s.sideTwin.data();
  std::vector<long> chi2(c.cells.size(), 0);
  for (std::size_t id = 0; id < c.cells.size(); ++id) chi2[id] = -count[id];
  std::vector<int32_t> starts;
  int32_t pinchNode = -1;  // the first pinched node: centres, then midpoints, then vertices
  int32_t pinchMidpoint = -1;

  // Cells meet only along arcs: every sub-edge with different cells on its sides lies on an
  // arc. The first offending (sub-triangle, side) in index order is reported.
  std::vector<int64_t> arcEdges;
  for (const Arc& a : c.arcs)
    for (std::size_t i = 0; i + 1 < a.nodes.size(); ++i) arcEdges.push_back(nodePairKey(a.nodes[i], a.nodes[i + 1]));
  std::sort(arcEdges.begin(), arcEdges.end());
  std::size_t badSub = subCount;
  int badSide = 0;
  int32_t badNeighbour = 0;
  // The sub-edge across side `side` of sub-triangle `sub`, which differs from `nb` in cell.
  auto checkOnArc = [&](std::size_t sub, int side, int32_t nb) {
    if (sub > badSub || (sub == badSub && side >= badSide)) return;
    const int32_t* n = tri + 3 * sub;
    const bool half0 = sub % 2 == 0;
    int32_t a = 0, b = 0;
    if (side == 0) a = n[0], b = n[1];  // (corner, midpoint)
    else if (side == 1) a = half0 ? n[1] : n[0], b = n[2];  // (midpoint, centre)
    else a = half0 ? n[0] : n[1], b = n[2];  // (corner, centre)
    if (!std::binary_search(arcEdges.begin(), arcEdges.end(), nodePairKey(a, b))) {
      badSub = sub;
      badSide = side;
      badNeighbour = nb;
    }
  };

  // Vertices with more than one cell around them, found from their sub-edges (spokes and half
  // mesh edges): only those need their fan walked.
  std::vector<char> mixedVertex = detail::largeVector<char>(s.vertexCount, 0);
  // Pieces: a triangle whose six labels are equal is one piece, numbered by the triangle;
  // otherwise each run of equal labels around its centre is one, the run holding
  // sub-triangle 0 numbered by the triangle, the others after all triangles.
  struct MixedFace {
    int32_t face, firstExtra;
    int8_t piece[6];
  };
  std::vector<MixedFace> mixedFaces;
  int32_t pieceCount = F;
  for (int32_t f = 0; f < F; ++f) {
    const int32_t* l = label + 6 * static_cast<std::size_t>(f);
    const std::size_t sub0 = 6 * static_cast<std::size_t>(f);
    int changes = 0;
    for (int i = 0; i < 6; ++i) changes += l[i] != l[(i + 5) % 6];
    if (changes == 0) {
      chi2[l[0]] += 2;  // the centre
      continue;
    }
    if (countNodeLabels(l, 6, starts, chi2) && pinchNode < 0) pinchNode = s.vertexCount + s.edgeCount + f;
    // The cycle 0-1 (half dual edge), 1-2 (spoke at corner 1), 2-3, 3-4 (spoke at corner 2),
    // 4-5, 5-0 (spoke at corner 0); the side of the lower sub-triangle is the one checked.
    static constexpr int kSideOfLower[6] = {1, 2, 1, 2, 1, -1};
    for (int i = 0; i < 6; ++i) {
      const int j = (i + 1) % 6;
      if (l[i] == l[j]) continue;
      --chi2[l[i]], --chi2[l[j]];  // a side facing another cell
      if (i == 5) checkOnArc(sub0, 2, static_cast<int32_t>(sub0 + 5));
      else checkOnArc(sub0 + i, kSideOfLower[i], static_cast<int32_t>(sub0 + j));
      if (i % 2 == 1) mixedVertex[tri[3 * (sub0 + j)]] = 1;  // a spoke: its corner is sub-triangle j's first node
    }
    MixedFace mf{f, pieceCount, {}};
    int run = 0;
    for (int i = 0; i < 6; ++i) {
      if (i > 0 && l[i] != l[i - 1]) ++run;
      mf.piece[i] = static_cast<int8_t>(run);
    }
    if (l[5] == l[0])  // the last run wraps into the first
      for (int i = 0; i < 6; ++i)
        if (mf.piece[i] == run) mf.piece[i] = 0;
    const int pieces = l[5] == l[0] ? run : run + 1;
    pieceCount += pieces - 1;
    mixedFaces.push_back(mf);
  }
  auto pieceOf = [&](std::size_t sub) {
    const auto f = static_cast<int32_t>(sub / 6);
    const int32_t* l = label + 6 * static_cast<std::size_t>(f);
    if (l[0] == l[1] && l[1] == l[2] && l[2] == l[3] && l[3] == l[4] && l[4] == l[5]) return f;
    const auto it = std::lower_bound(mixedFaces.begin(), mixedFaces.end(), f, [](const MixedFace& m, int32_t x) { return m.face < x; });
    const int p = it->piece[sub % 6];
    return p == 0 ? f : it->firstExtra + p - 1;
  };
  std::vector<int32_t> piece = detail::largeVector<int32_t>(pieceCount);
  std::iota(piece.begin(), piece.end(), 0);
  int32_t joins = 0;
  for (int32_t f = 0; f < F; ++f)  // midpoints and the two halves of each mesh edge, once per edge
    for (int k = 0; k < 3; ++k) {
      const int32_t slot = 3 * f + k, twin = sideTwin[slot];
      if (twin < slot) continue;
      const std::size_t a = 6 * static_cast<std::size_t>(f) + 2 * k, b = 6 * static_cast<std::size_t>(twin / 3) + 2 * (twin % 3);
      const int32_t seen[4] = {label[a], label[a + 1], label[b], label[b + 1]};  // cyclic order around the midpoint
      if (seen[0] == seen[1] && seen[1] == seen[2] && seen[2] == seen[3]) {
        chi2[seen[0]] += 2;
      } else if (countNodeLabels(seen, 4, starts, chi2) && pinchMidpoint < 0) {
        pinchMidpoint = s.vertexCount + s.faceEdges[slot];
      }
      // a (corner k) faces b + 1; a + 1 (corner k + 1) faces b
      for (const auto& [x, y] : {std::pair<std::size_t, std::size_t>{a, b + 1}, {a + 1, b}}) {
        if (label[x] == label[y]) {
          joins += uniteRoots(piece.data(), pieceOf(x), pieceOf(y));
          continue;
        }
        --chi2[label[x]], --chi2[label[y]];
        checkOnArc(std::min(x, y), 0, static_cast<int32_t>(std::max(x, y)));
        mixedVertex[tri[3 * x + (x % 2 == 0 ? 0 : 1)]] = 1;
      }
    }
  if (pinchNode < 0) pinchNode = pinchMidpoint;
  {  // mesh vertices: walk the fan of each vertex with several cells around it, once
    std::vector<char> done = detail::largeVector<char>(s.vertexCount, 0);
    std::vector<int32_t> seen;
    for (int32_t f0 = 0; f0 < F; ++f0)
      for (int k0 = 0; k0 < 3; ++k0) {
        const int32_t v = tri[3 * (6 * f0 + 2 * k0)];
        if (done[v]) continue;
        done[v] = 1;
        if (!mixedVertex[v]) {
          chi2[label[6 * f0 + 2 * k0]] += 2;
          continue;
        }
        int32_t f = f0, k = k0, steps = 0;
        seen.clear();
        do {
          seen.push_back(label[6 * f + 2 * ((k + 2) % 3) + 1]);  // cyclic order around v
          seen.push_back(label[6 * f + 2 * k]);
          const int32_t twin = sideTwin[3 * f + k];  // across v's outgoing side; v is the twin side's end
          f = twin / 3;
          k = (twin % 3 + 1) % 3;
        } while (!(f == f0 && k == k0) && ++steps < 1 << 20);
        if (countNodeLabels(seen.data(), seen.size(), starts, chi2) && pinchNode < 0) pinchNode = v;
      }
  }
  if (badSub < subCount)
    return fail("cells meet only along arcs (sub-triangles " + std::to_string(badSub) + " and " + std::to_string(badNeighbour) +
                " are in different cells across a sub-edge on no arc)");
  // The converse does not hold: an extremum reached by a single arc lies inside one cell,
  // and that arc is a slit whose two sides bound the same cell (Fig. 6b of the paper).
  if (pinchNode >= 0) return fail("every cell is a disk (a cell touches itself at subdivision node " + std::to_string(pinchNode) + ")");
  const std::size_t pieces = static_cast<std::size_t>(pieceCount - joins);
  if (pieces != c.cells.size())
    return fail("every cell is connected (" + std::to_string(pieces) + " pieces for " + std::to_string(c.cells.size()) + " cells)");
  for (std::size_t id = 0; id < c.cells.size(); ++id) {
    const Cell& cell = c.cells[id];
    if (cell.minimum < 0 || cell.maximum < 0 || cell.saddles[0] < 0)
      return fail("cell " + std::to_string(id) + " has a minimum, a maximum and a saddle on its boundary");
    if (chi2[id] != 2)
      return fail("cell " + std::to_string(id) + " is a disk (its Euler characteristic is " + std::to_string(chi2[id] / 2.0) + ")");
  }
  return Status::success();
}

}  // namespace eigenquad
