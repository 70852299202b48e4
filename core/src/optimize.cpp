#include "eigenquad/optimize.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <queue>
#include <string>

#include "detail/cell_disk.hpp"
#include "detail/morton.hpp"
#include "detail/parallel.hpp"

namespace eigenquad {
namespace {

constexpr int32_t kNone = -1;
constexpr int kRefineRounds = 3;  // local refinements when arcs cannot be separated
constexpr double kCrowdedSlack = 1.25;  // a refinement's bridges: see the refinement rounds
constexpr std::size_t kParallelCellTriangles = 1 << 15;  // work meshes checked cell by cell on two threads (Optimizer::cellWorkers)

}  // namespace

namespace detail {

// The work mesh renumbered for memory locality. The subdivision numbers its nodes mesh vertices
// first, then edge midpoints, then face centres (morse_smale.hpp), and its sub-triangles in the
// input file's face order, so a node's neighbours lie in three distant ranges and neighbouring
// faces wherever the file put them; the searches and floods, which visit a node's neighbours,
// their records and their triangles' cells, then miss the cache at nearly every step. Here the
// input faces are taken along a Morton (Z-order) curve through their centres, their six
// sub-triangles numbered in that order, and the nodes in the order those triangles meet them:
// what is near on the surface is near in memory (bunny00, 452k sub-triangles: optimize 0.30 ->
// 0.25 s; README). Where the optimizer's outcome depends on an order (the cells' numbering, the
// order in which bridges are split, the order of the triangles around a node, which the
// searches visit, the order of the extrema to refine) it goes by the subdivision's numbers
// (`triangle`, `original`), so the result, numbered back, is the same (a cell's list of
// triangles may come in either order: the disk test and the corners do not depend on where
// the boundary walk starts; Remesh.LocalityOrderGivesTheSubdivisionOrdersResult compares the
// two). Nodes and triangles appended by splits keep their numbers in both.
class WorkOrder {
 public:
  // `reorder` false: the subdivision's own numbers (every map empty: the identity).
  WorkOrder(const Subdivision& sd, bool reorder) {
    if (!reorder) return;
    const std::size_t nodes = sd.positions.size() / 3, faces = static_cast<std::size_t>(sd.faceCount);
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = std::numeric_limits<double>::infinity(), hi[a] = -lo[a];
    for (std::size_t n = 0; n < static_cast<std::size_t>(sd.vertexCount); ++n)  // the mesh vertices span the surface
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], sd.positions[3 * n + a]), hi[a] = std::max(hi[a], sd.positions[3 * n + a]);
    // Faces by the Morton key of their centres (node V + E + f) in the vertices' box, ties by face number.
    const std::size_t firstCentre = static_cast<std::size_t>(sd.vertexCount) + static_cast<std::size_t>(sd.edgeCount);
    const std::vector<uint32_t> byKey =
        detail::mortonOrder(faces, lo, hi, [&](std::size_t f) { return &sd.positions[3 * (firstCentre + f)]; });
    const std::size_t tris = sd.triangles.size() / 3;
    toWorkTriangle_.resize(tris);
    toSubTriangle_.resize(tris);
    for (std::size_t r = 0; r < faces; ++r)
      for (std::size_t k = 0; k < 6; ++k) {
        const std::size_t from = 6 * static_cast<std::size_t>(byKey[r]) + k, to = 6 * r + k;
        toSubTriangle_[to] = static_cast<int32_t>(from);
        toWorkTriangle_[from] = static_cast<int32_t>(to);
      }
    toWork_.assign(nodes, kNone);
    toSub_.reserve(nodes);
    auto take = [&](int32_t n) {
      if (toWork_[n] == kNone) toWork_[n] = static_cast<int32_t>(toSub_.size()), toSub_.push_back(n);
    };
    for (const uint32_t face : byKey) {
      const std::size_t f = face;
      for (std::size_t i = 18 * f; i < 18 * (f + 1); ++i) take(sd.triangles[i]);
    }
    for (std::size_t n = 0; n < nodes; ++n) take(static_cast<int32_t>(n));  // on no triangle
  }

  // Work number of subdivision node n, and back; likewise for triangles. Nodes and triangles
  // appended by splits (numbers past the subdivision's) are their own in both.
  int32_t node(int32_t n) const { return map(toWork_, n); }
  bool mapped() const { return !toWork_.empty(); }
  int32_t original(int32_t n) const { return map(toSub_, n); }
  int32_t triangle(std::size_t t) const { return map(toWorkTriangle_, static_cast<int32_t>(t)); }
  int32_t originalTriangle(int32_t t) const { return map(toSubTriangle_, t); }

  // The work mesh of the subdivision: positions, triangles (in work numbers) and their
  // adjacency (`neighbour(t, j)`: the subdivision triangle across edge j of triangle t, or -1).
  template <class Neighbour>
  void build(const Subdivision& sd, OptimizedComplex& out, Neighbour&& neighbour) const {
    const std::size_t nodes = sd.positions.size() / 3, tris = sd.triangles.size() / 3;
    out.positions.resize(3 * nodes);
    for (std::size_t n = 0; n < nodes; ++n)
      for (int a = 0; a < 3; ++a) out.positions[3 * static_cast<std::size_t>(node(static_cast<int32_t>(n))) + a] = sd.positions[3 * n + a];
    out.triangles.resize(3 * tris);
    out.adjacency.resize(3 * tris);
    for (std::size_t t = 0; t < tris; ++t) {
      const auto to = static_cast<std::size_t>(triangle(t));
      for (int j = 0; j < 3; ++j) {
        out.triangles[3 * to + j] = node(sd.triangles[3 * t + j]);
        const int32_t across = neighbour(static_cast<int32_t>(t), j);
        out.adjacency[3 * to + j] = across < 0 ? kNone : triangle(static_cast<std::size_t>(across));
      }
    }
  }

  // Nodes of critical points and arcs into work numbers.
  void toWork(OptimizedComplex& c) const {
    for (BaseCriticalPoint& p : c.criticalPoints) p.node = node(p.node);
    for (BaseArc& a : c.arcs)
      for (int32_t& n : a.nodes) n = node(n);
  }

  // The optimized complex back in the subdivision's numbers.
  void restore(OptimizedComplex& c) const {
    std::vector<double> positions(c.positions.size());
    for (std::size_t n = 0; n < c.positions.size() / 3; ++n) {
      const auto to = static_cast<std::size_t>(original(static_cast<int32_t>(n)));
      for (int a = 0; a < 3; ++a) positions[3 * to + a] = c.positions[3 * n + a];
    }
    c.positions.swap(positions);
    // Per-triangle arrays: each triangle's entries to its subdivision number (node or triangle
    // numbers in them renumbered too).
    auto move = [&](std::vector<int32_t>& array, int width, int32_t (WorkOrder::*entry)(int32_t) const) {
      std::vector<int32_t> moved(array.size());
      for (std::size_t t = 0; t < array.size() / static_cast<std::size_t>(width); ++t) {
        const auto to = static_cast<std::size_t>(originalTriangle(static_cast<int32_t>(t)));
        for (int k = 0; k < width; ++k) {
          const int32_t v = array[width * t + k];
          moved[width * to + k] = entry ? (this->*entry)(v) : v;
        }
      }
      array.swap(moved);
    };
    move(c.triangles, 3, &WorkOrder::original);
    move(c.adjacency, 3, &WorkOrder::originalTriangle);
    move(c.cellOfTriangle, 1, nullptr);
    move(c.arcEdge, 3, nullptr);
    for (BaseCriticalPoint& p : c.criticalPoints) p.node = original(p.node);
    for (std::vector<BaseArc>* arcs : {&c.arcs, &c.snapshots.beforeRerouting, &c.snapshots.afterMerging})
      for (BaseArc& a : *arcs)
        for (int32_t& n : a.nodes) n = original(n);
    for (int32_t& n : c.snapshots.mergedAway) n = original(n);
  }

 private:
  static int32_t map(const std::vector<int32_t>& m, int32_t i) {
    return i >= 0 && static_cast<std::size_t>(i) < m.size() ? m[static_cast<std::size_t>(i)] : i;
  }
  std::vector<int32_t> toWork_, toSub_;                   // nodes: subdivision -> work, work -> subdivision
  std::vector<int32_t> toWorkTriangle_, toSubTriangle_;  // triangles likewise
};

// The triangles around each node (CSR: star[starStart[n] .. starStart[n + 1]) for node n), each
// star in the subdivision's triangle order.
void buildStars(const std::vector<int32_t>& triangles, std::size_t nodes, const WorkOrder& order, std::vector<int32_t>& starStart,
                std::vector<int32_t>& star) {
  const std::size_t tris = triangles.size() / 3;
  starStart.assign(nodes + 1, 0);
  for (int32_t v : triangles) ++starStart[static_cast<std::size_t>(v) + 1];
  for (std::size_t i = 0; i < nodes; ++i) starStart[i + 1] += starStart[i];
  star.resize(triangles.size());
  std::vector<int32_t> fill(starStart.begin(), starStart.end() - 1);
  for (std::size_t k = 0; k < tris; ++k) {
    const int32_t t = order.triangle(k);
    for (int i = 0; i < 3; ++i) star[static_cast<std::size_t>(fill[static_cast<std::size_t>(triangles[3 * static_cast<std::size_t>(t) + i])]++)] = t;
  }
}

// The sub-triangle of the work mesh across edge j of sub-triangle `sub` (the work mesh's
// edge order: (a, mid, centre) or (mid, b, centre) from corner 0).
inline int32_t workNeighbour(const Subdivision& sd, int32_t sub, int j) {
  const bool firstHalf = sub % 2 == 0;
  return sd.neighbour(sub, j == 0 ? 0 : (j == 1) == firstHalf ? 1 : 2);
}

// Whether no triangle edge lies on a boundary (every adjacency set).
inline bool closedMesh(const std::vector<int32_t>& adjacency) { return std::find(adjacency.begin(), adjacency.end(), kNone) == adjacency.end(); }

// A 64-bit fingerprint of what the work mesh is made of: the mesh vertices' positions and the
// edge and side tables (edgeVertices, faceEdges, sideTwin), from which the midpoints, centres and
// sub-triangles follow. One sequential pass in four independent lanes (bunny00: 3.6 MB).
inline uint64_t fingerprint(const Subdivision& sd) {
  uint64_t lane[4] = {0x9E3779B97F4A7C15ull, 0xC2B2AE3D27D4EB4Full, 0x165667B19E3779F9ull, 0x27D4EB2F165667C5ull};
  std::size_t next = 0;
  auto mix = [&](uint64_t x) {
    uint64_t& h = lane[next++ & 3];
    h = (h ^ x) * 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
  };
  const std::size_t vertexCoordinates = 3 * static_cast<std::size_t>(std::max(0, sd.vertexCount));
  for (std::size_t i = 0; i < std::min(vertexCoordinates, sd.positions.size()); ++i) {
    uint64_t bits;
    std::memcpy(&bits, &sd.positions[i], sizeof bits);
    mix(bits);
  }
  for (const std::vector<int32_t>* table : {&sd.edgeVertices, &sd.faceEdges, &sd.sideTwin}) {
    const std::vector<int32_t>& t = *table;
    for (std::size_t i = 0; i + 1 < t.size(); i += 2) mix(static_cast<uint64_t>(static_cast<uint32_t>(t[i])) << 32 | static_cast<uint32_t>(t[i + 1]));
    mix(t.size() % 2 ? static_cast<uint32_t>(t.back()) : ~uint64_t{0});
  }
  uint64_t h = sd.positions.size();
  for (const uint64_t x : lane) h = (h ^ x) * 0x94D049BB133111EBull, h ^= h >> 31;
  return h;
}

}  // namespace detail

struct WorkMesh {
  WorkMesh(const Subdivision& sd, bool reorder)
      : order(sd, reorder), localityOrder(reorder), fingerprint(detail::fingerprint(sd)), vertexCount(sd.vertexCount),
        edgeCount(sd.edgeCount), faceCount(sd.faceCount) {}
  detail::WorkOrder order;
  bool localityOrder;
  uint64_t fingerprint;  // of the subdivision it was prepared from, and its counts
  int32_t vertexCount, edgeCount, faceCount;
  OptimizedComplex mesh;  // positions, triangles and adjacency in work numbers (nothing else set)
  std::vector<int32_t> starStart, star;
  bool closed = true;
};

std::shared_ptr<const WorkMesh> prepareWorkMesh(const Subdivision& sd, bool localityOrder) {
  auto w = std::make_shared<WorkMesh>(sd, localityOrder);
  w->order.build(sd, w->mesh, [&](int32_t sub, int j) { return detail::workNeighbour(sd, sub, j); });
  detail::buildStars(w->mesh.triangles, w->mesh.positions.size() / 3, w->order, w->starStart, w->star);
  w->closed = detail::closedMesh(w->mesh.adjacency);
  return w;
}

std::size_t workMeshBytes(const WorkMesh& w) {
  const std::size_t nodes = w.mesh.positions.size() / 3, tris = w.mesh.triangles.size() / 3;
  return sizeof(double) * w.mesh.positions.size() + sizeof(int32_t) * (w.mesh.triangles.size() + w.mesh.adjacency.size() + w.starStart.size() +
                                                                       w.star.size() + 2 * (w.order.mapped() ? nodes + tris : 0));
}

namespace {

using detail::WorkOrder;

// Whether `w` was prepared from a subdivision like `sd` (the same counts and the same
// fingerprint of its vertices and edge and side tables: faces rotated or reordered differ) in
// that order.
bool matches(const WorkMesh& w, const Subdivision& sd, bool localityOrder) {
  return w.localityOrder == localityOrder && w.vertexCount == sd.vertexCount && w.edgeCount == sd.edgeCount && w.faceCount == sd.faceCount &&
         w.mesh.positions.size() == sd.positions.size() && w.mesh.triangles.size() == sd.triangles.size() &&
         w.fingerprint == detail::fingerprint(sd);
}

std::string str(long v) { return std::to_string(v); }

// Appends node n to a path, dropping a repeat and an immediate back-track (a -> b -> a).
void pushReduced(std::vector<int32_t>& path, int32_t n) {
  if (!path.empty() && path.back() == n) return;
  if (path.size() >= 2 && path[path.size() - 2] == n) path.pop_back();
  else path.push_back(n);
}

// An axis-aligned box of subdivision nodes (empty until a point is added).
struct Box {
  double lo[3] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[3] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  void add(const double* p) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  static Box everything() {
    Box b;
    for (int k = 0; k < 3; ++k) b.lo[k] = -std::numeric_limits<double>::infinity(), b.hi[k] = std::numeric_limits<double>::infinity();
    return b;
  }
  double distance(const double* p) const {  // 0 inside; infinity when empty
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      if (!(lo[k] <= hi[k])) return std::numeric_limits<double>::infinity();
      const double d = p[k] < lo[k] ? lo[k] - p[k] : (p[k] > hi[k] ? p[k] - hi[k] : 0.0);
      d2 += d * d;
    }
    return std::sqrt(d2);
  }
};

// The points p with |S - p| + |p - X| <= bound: an ellipsoid with foci S and X. An A* search
// from S to X with the straight distance as its heuristic settles only nodes inside the one
// whose bound is the length of the path it finds (see Optimizer::reroute).
struct SearchRegion {
  double s[3], x[3], bound;
  bool contains(const double* p) const {
    auto d = [p](const double* q) { return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2])); };
    return d(s) + d(x) <= bound;
  }
};

// A set of at most four cell labels: the cells a path search or a flood fill may enter.
struct Labels {
  int32_t id[4] = {-1, -1, -1, -1};
  int n = 0;
  Labels(std::initializer_list<int32_t> ids) {
    for (int32_t x : ids) id[n++] = x;
  }
  bool has(int32_t x) const {
    for (int i = 0; i < n; ++i)
      if (id[i] == x) return true;
    return false;
  }
};

// Step 1 on plain arrays: critical points and 4 arcs per saddle, cancelled in place.
struct Combinatorial {
  std::vector<BaseCriticalPoint> cps;
  std::vector<char> alive;
  std::vector<BaseArc> arcs;  // 4 per saddle slot, in the order of the level's saddles
  std::vector<int32_t> saddleOfSlot;
  std::vector<char> arcAlive;
};

// Cancels extrema of valence < minValence. Returns the number of cancellations.
int cleanupValence(Combinatorial& c, int minValence) {
  int done = 0;
  const std::size_t n = c.cps.size();
  auto valence = [&](std::vector<int32_t>& val) {
    val.assign(n, 0);
    for (std::size_t a = 0; a < c.arcs.size(); ++a)
      if (c.arcAlive[a]) ++val[c.arcs[a].extremum];
  };
  std::vector<int32_t> val;
  for (;;) {
    valence(val);
    int liveMin = 0, liveMax = 0;
    for (std::size_t p = 0; p < n; ++p)
      if (c.alive[p]) {
        if (c.cps[p].type == CriticalType::Minimum) ++liveMin;
        if (c.cps[p].type == CriticalType::Maximum) ++liveMax;
      }
    // The best legal cancellation of any low-valence extremum: least persistence first.
    double best = std::numeric_limits<double>::infinity();
    std::size_t bestSlot = 0;
    int bestKind = 0;
    for (std::size_t slot = 0; slot < c.saddleOfSlot.size(); ++slot) {
      if (!c.arcAlive[4 * slot]) continue;
      const int32_t s = c.saddleOfSlot[slot];
      for (int kind = 0; kind < 2; ++kind) {
        const int32_t x0 = c.arcs[4 * slot + 2 * kind].extremum, x1 = c.arcs[4 * slot + 2 * kind + 1].extremum;
        if (x0 == x1) continue;  // a strangulation in this direction
        if ((kind == 0 ? liveMin : liveMax) < 2) continue;
        for (int32_t x : {x0, x1}) {
          if (val[x] >= minValence) continue;
          const double p = std::abs(c.cps[s].value - c.cps[x].value);
          if (p < best) {
            best = p;
            bestSlot = slot;
            bestKind = kind;
          }
        }
      }
    }
    if (!std::isfinite(best)) return done;
    // Cancel (s, x) with survivor y: arcs of x get reverse(s -> x) + (s -> y).
    const std::size_t base = 4 * bestSlot + 2 * bestKind;
    const int32_t s = c.saddleOfSlot[bestSlot];
    const int32_t x0 = c.arcs[base].extremum, x1 = c.arcs[base + 1].extremum;
    const double p0 = val[x0] < minValence ? std::abs(c.cps[s].value - c.cps[x0].value) : std::numeric_limits<double>::infinity();
    const double p1 = val[x1] < minValence ? std::abs(c.cps[s].value - c.cps[x1].value) : std::numeric_limits<double>::infinity();
    const std::size_t toX = p0 <= p1 ? base : base + 1, toY = toX == base ? base + 1 : base;
    const int32_t x = c.arcs[toX].extremum, y = c.arcs[toY].extremum;
    const std::vector<int32_t> sx = c.arcs[toX].nodes, sy = c.arcs[toY].nodes;
    for (int k = 0; k < 4; ++k) c.arcAlive[4 * bestSlot + k] = 0;
    for (std::size_t a = 0; a < c.arcs.size(); ++a) {
      if (!c.arcAlive[a] || c.arcs[a].extremum != x) continue;
      std::vector<int32_t>& path = c.arcs[a].nodes;
      for (auto it = sx.rbegin() + 1; it != sx.rend(); ++it) pushReduced(path, *it);
      for (std::size_t i = 1; i < sy.size(); ++i) pushReduced(path, sy[i]);
      c.arcs[a].extremum = y;
    }
    c.alive[s] = c.alive[x] = 0;
    ++done;
  }
}

// "minimum at subdivision node 5703": a critical point as the errors name it (in the
// subdivision's numbering, not the work mesh's).
std::string pointAt(const BaseCriticalPoint& p, const WorkOrder& order) {
  const char* type = p.type == CriticalType::Minimum ? "minimum" : p.type == CriticalType::Maximum ? "maximum" : "saddle";
  return std::string(type) + " at subdivision node " + str(order.original(p.node));
}

class Optimizer {
 public:
  // `work`: the prepared work mesh `out`'s arrays were copied from (its stars are copied too), or null.
  Optimizer(OptimizedComplex& out, const WorkOrder& order, const WorkMesh* work, bool quickMoves, bool reuseSearches, bool checkEntry)
      : o_(out), order_(order), quickMoves_(quickMoves), reuseSearches_(reuseSearches), checkEntry_(checkEntry) {
    reserveRoom();
    if (work) {
      starStart_.assign(work->starStart.begin(), work->starStart.end());
      star_.assign(work->star.begin(), work->star.end());
      closed_ = work->closed;
      rebuildScratch();
    } else {
      rebuild();
    }
    arcEdge_.assign(o_.triangles.size(), 0);
    std::fill(nodeUse_.begin(), nodeUse_.end(), 0);
    for (const BaseArc& a : o_.arcs) mark(a.nodes, +1);
  }

  // Splits append a few nodes and triangles (hundreds on a mesh of 10^5): room for them, so
  // that the first split does not double and copy every array of the work mesh.
  static std::size_t roomForNodes(std::size_t nodes) { return nodes + nodes / 16 + 1024; }
  static std::size_t roomForTriangles(std::size_t tris) { return tris + tris / 16 + 2048; }
  void reserveRoom() {
    const std::size_t moreNodes = roomForNodes(o_.positions.size() / 3), moreTris = roomForTriangles(o_.triangles.size() / 3);
    o_.positions.reserve(3 * moreNodes);
    o_.triangles.reserve(3 * moreTris);
    o_.adjacency.reserve(3 * moreTris);
    o_.cellOfTriangle.reserve(moreTris);
    arcEdge_.reserve(3 * moreTris);
    starStart_.reserve(moreNodes + 1);
    star_.reserve(3 * moreTris);
    eachScratchArray([&](auto& array, bool perNode, auto) { array.reserve(perNode ? moreNodes : moreTris); });
  }

  // The per-node and per-triangle arrays that follow the work mesh's size: fn(array, perNode,
  // the neutral entry a new node or triangle gets).
  template <typename Fn>
  void eachScratchArray(Fn&& fn) {
    fn(nodeUse_, true, int32_t{0});
    fn(critical_, true, kNone);
    fn(nodeCount_, true, int32_t{0});
    fn(nodeLocal_, true, int32_t{-1});
    fn(search_, true, SearchNode{});
    fn(boundaryStamp_, true, uint32_t{0});
    fn(corridor_, true, uint32_t{0});
    fn(scratch_, false, int32_t{-1});
    fn(stamp_, false, uint32_t{0});
    fn(inCell_, false, char{0});
  }

  // Node stars, arc use and per-node scratch, after the critical points or arcs changed.
  void rebuild() {
    rebuildStars();
    rebuildScratch();
  }
  void rebuildScratch() {
    // Every per-node and per-triangle array afresh (capacity kept), then arc use and critical points.
    eachScratchArray([](auto& array, bool, auto) { array.clear(); });
    grow();
    for (const BaseArc& a : o_.arcs)
      for (std::size_t i = 1; i + 1 < a.nodes.size(); ++i) ++nodeUse_[a.nodes[i]];
    for (std::size_t p = 0; p < o_.criticalPoints.size(); ++p) critical_[o_.criticalPoints[p].node] = static_cast<int32_t>(p);
    boundaryEpoch_ = 0;
    epoch_ = 0;
    sidesValid_ = false;
  }

  // After splits appended nodes and triangles: the per-node and per-triangle arrays grow, the
  // new entries neutral (a midpoint is on no arc and no critical point; stamps below the
  // epoch). Arc use, shared nodes and each cell's arcs do not change in a split.
  void grow() {
    const std::size_t nodes = o_.positions.size() / 3, tris = o_.triangles.size() / 3;
    eachScratchArray([&](auto& array, bool perNode, auto neutral) { array.resize(perNode ? nodes : tris, neutral); });
  }

  // The sub-triangles around every node (CSR), and whether the work mesh is closed.
  void rebuildStars() {
    closed_ = detail::closedMesh(o_.adjacency);
    detail::buildStars(o_.triangles, o_.positions.size() / 3, order_, starStart_, star_);
  }

  // A fresh stamp for the flood fills and searches (all stamps cleared when it wraps).
  void nextEpoch() {
    if (++epoch_ == 0) {
      std::fill(stamp_.begin(), stamp_.end(), 0u);
      for (SearchNode& n : search_) n.stamp = 0;
      epoch_ = 1;
    }
  }

  // Splits, in every sub-triangle around `node`, the edge opposite the node at its midpoint
  // (with the triangle across it, so the work mesh stays conforming): the node gets twice
  // the edges, each new midpoint is joined to the node and to the triangle beyond, so arcs
  // that crowd into one wedge find room side by side. Edges on an arc are not split; labels
  // and arc marks are inherited; arcs keep their paths. `restar` false leaves the node stars to
  // be rebuilt by the caller (splitBridges(true), which uses none of them).
  void refineAround(int32_t node, bool restar) {
    std::vector<int32_t> around(star_.begin() + starStart_[node], star_.begin() + starStart_[node + 1]);
    for (int32_t t : around)
      for (int i = 0; i < 3; ++i)
        if (o_.triangles[3 * t + (i + 2) % 3] == node && arcEdge_[3 * t + i] == 0) {
          splitEdge(t, i);
          break;
        }
    grow();
    if (restar) rebuildStars();
  }

  // Splits every edge that is on no arc but joins two nodes on arcs (or critical points): in
  // a strip one triangle wide between two arcs every node lies on one of them, so no path
  // could run between them; the midpoints of these "bridges" are inside the strip and are
  // joined to each other, so after the split every strip has a free path through it.
  // Returns the number of edges split. The node stars are rebuilt after any split, or when
  // `starsStale` (a refinement before it left them so). With `near`, only bridges whose ends
  // both lie in one of its regions are split (a refinement's: where crowded arcs search).
  int splitBridges(bool starsStale = false, const std::vector<SearchRegion>* near = nullptr) {
    int total = 0;
    // A split makes no new bridge (its midpoint is on no arc), but each sweep splits a triangle
    // once: the bridges left for the next sweep lie in triangles a split changed or made, or
    // beside them. The first sweep looks at every triangle, the next ones at those.
    std::vector<int32_t> look;
    auto onArc = [&](int32_t n) { return nodeUse_[n] > 0 || critical_[n] != kNone; };
    auto inRegion = [&](int32_t u, int32_t v) {
      if (near == nullptr) return true;
      const double* p = &o_.positions[3 * static_cast<std::size_t>(u)];
      const double* q = &o_.positions[3 * static_cast<std::size_t>(v)];
      for (const SearchRegion& r : *near)
        if (r.contains(p) && r.contains(q)) return true;
      return false;
    };
    // Edge i of triangle t is a bridge with a neighbour among the first `tris` triangles.
    auto bridge = [&](std::size_t t, int i, std::size_t tris) {
      const int32_t n = o_.adjacency[3 * t + i];
      const int32_t u = o_.triangles[3 * t + i], v = o_.triangles[3 * t + (i + 1) % 3];
      return n >= 0 && static_cast<std::size_t>(n) < tris && arcEdge_[3 * t + i] == 0 && onArc(u) && onArc(v) && inRegion(u, v);
    };
    // Sweeps go in the subdivision's order (WorkOrder), which decides which of two bridges of a
    // triangle is split first.
    auto bySubdivisionOrder = [&](int32_t a, int32_t b) { return order_.originalTriangle(a) < order_.originalTriangle(b); };
    for (int sweep = 0; sweep < 6; ++sweep) {
      grow();
      const std::size_t tris = o_.triangles.size() / 3;
      if (sweep == 0) {
        // The triangles with a bridge: a split makes no other triangle one (its new neighbours
        // are past `tris`, skipped in this sweep), so the others would do nothing.
        for (std::size_t t = 0; t < tris; ++t)
          if (bridge(t, 0, tris) || bridge(t, 1, tris) || bridge(t, 2, tris)) look.push_back(static_cast<int32_t>(t));
        std::sort(look.begin(), look.end(), bySubdivisionOrder);
      }
      std::vector<char> touched(tris, 0);
      std::vector<int32_t> next;
      int splits = 0;
      for (const int32_t t : look)
        for (int i = 0; i < 3 && !touched[t]; ++i) {
          const int32_t n = o_.adjacency[3 * t + i];
          if (!bridge(static_cast<std::size_t>(t), i, tris) || touched[n]) continue;
          const auto made = static_cast<int32_t>(o_.triangles.size() / 3);
          splitEdge(t, i);
          touched[t] = touched[n] = 1;
          const bool split = static_cast<int32_t>(o_.triangles.size() / 3) > made;
          for (int32_t x : {t, n, made, made + 1}) {
            if (x >= made && !split) continue;
            next.push_back(x);
            for (int k = 0; k < 3; ++k)
              if (o_.adjacency[3 * x + k] >= 0) next.push_back(o_.adjacency[3 * x + k]);
          }
          ++splits;
        }
      if (splits == 0) break;
      total += splits;
      std::sort(next.begin(), next.end(), bySubdivisionOrder);
      next.erase(std::unique(next.begin(), next.end()), next.end());
      look = std::move(next);
    }
    if (total > 0 || starsStale) {
      grow();
      rebuildStars();
    }
    return total;
  }

  // Splits edge i (v[i] -> v[i+1]) of triangle t and the same edge of its neighbour.
  void splitEdge(int32_t t, int i) {
    const int32_t n = o_.adjacency[3 * t + i];
    if (n < 0) return;
    int j = 0;
    while (j < 3 && o_.adjacency[3 * n + j] != t) ++j;
    if (j == 3) return;
    const int32_t p = o_.triangles[3 * t + i], q = o_.triangles[3 * t + (i + 1) % 3], r = o_.triangles[3 * t + (i + 2) % 3];
    const int32_t s = o_.triangles[3 * n + (j + 2) % 3];
    if (o_.triangles[3 * n + j] != q || o_.triangles[3 * n + (j + 1) % 3] != p) return;
    const auto m = static_cast<int32_t>(o_.positions.size() / 3);
    for (int k = 0; k < 3; ++k) o_.positions.push_back(0.5 * (o_.positions[3 * p + k] + o_.positions[3 * q + k]));
    const int32_t tq = o_.adjacency[3 * t + (i + 1) % 3], tr = o_.adjacency[3 * t + (i + 2) % 3];
    const int32_t np = o_.adjacency[3 * n + (j + 1) % 3], ns = o_.adjacency[3 * n + (j + 2) % 3];
    const int32_t mq = arcEdge_[3 * t + (i + 1) % 3], mr = arcEdge_[3 * t + (i + 2) % 3];
    const int32_t mp = arcEdge_[3 * n + (j + 1) % 3], ms = arcEdge_[3 * n + (j + 2) % 3];
    const auto t2 = static_cast<int32_t>(o_.triangles.size() / 3), n2 = t2 + 1;
    o_.triangles.resize(o_.triangles.size() + 6);
    o_.adjacency.resize(o_.adjacency.size() + 6);
    arcEdge_.resize(arcEdge_.size() + 6);
    o_.cellOfTriangle.push_back(o_.cellOfTriangle[t]);
    o_.cellOfTriangle.push_back(o_.cellOfTriangle[n]);
    auto set = [&](int32_t x, int32_t a, int32_t b, int32_t c, int32_t ab, int32_t bc, int32_t ca, int32_t mab, int32_t mbc, int32_t mca) {
      const int32_t v[3] = {a, b, c}, adj[3] = {ab, bc, ca}, mk[3] = {mab, mbc, mca};
      for (int k = 0; k < 3; ++k) {
        o_.triangles[3 * x + k] = v[k];
        o_.adjacency[3 * x + k] = adj[k];
        arcEdge_[3 * x + k] = mk[k];
      }
    };
    set(t, p, m, r, n2, t2, tr, 0, 0, mr);
    set(t2, m, q, r, n, tq, t, 0, mq, 0);
    set(n, q, m, s, t2, n2, ns, 0, 0, ms);
    set(n2, m, p, s, t, np, n, 0, mp, 0);
    auto redirect = [&](int32_t x, int32_t from, int32_t to) {
      if (x < 0) return;
      for (int k = 0; k < 3; ++k)
        if (o_.adjacency[3 * x + k] == from) o_.adjacency[3 * x + k] = to;
    };
    redirect(tq, t, t2);
    redirect(np, n, n2);
    // The cells' graphs changed here: arcs whose search could reach it are searched again.
    Box box;
    for (int32_t v : {p, q, r, s}) box.add(&o_.positions[3 * static_cast<std::size_t>(v)]);
    for (int32_t c : {o_.cellOfTriangle[t], o_.cellOfTriangle[n]}) {
      cellSize_[c] += 1;
      changed(c, box, true);
    }
  }

  // Where a search for arc a's path may go: the nodes within its present length of both ends
  // (SearchRegion), the length taken `slack` times (an arc that shares nodes cannot keep its
  // path: its new one is longer).
  SearchRegion searchRegion(const BaseArc& a, double slack) const {
    SearchRegion r;
    for (int k = 0; k < 3; ++k) {
      r.s[k] = o_.positions[3 * static_cast<std::size_t>(a.nodes.front()) + k];
      r.x[k] = o_.positions[3 * static_cast<std::size_t>(a.nodes.back()) + k];
    }
    r.bound = length(a.nodes) * slack;
    return r;
  }

  double length(const std::vector<int32_t>& p) const {
    double l = 0;
    for (std::size_t i = 1; i < p.size(); ++i) l += dist(p[i - 1], p[i]);
    return l;
  }

  // Cells = components between arcs; each checked for being a quad disk.
  Status labelCells() {
    const std::size_t tris = o_.triangles.size() / 3;
    o_.cellOfTriangle.assign(tris, kNone);
    cellSize_.clear();
    std::vector<int32_t> queue;
    for (std::size_t k = 0; k < tris; ++k) {  // cells numbered in the subdivision's triangle order
      const auto t0 = static_cast<std::size_t>(order_.triangle(k));
      if (o_.cellOfTriangle[t0] != kNone) continue;
      const auto id = static_cast<int32_t>(cellSize_.size());
      queue.assign(1, static_cast<int32_t>(t0));
      o_.cellOfTriangle[t0] = id;
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const int32_t t = queue[q];
        for (int i = 0; i < 3; ++i) {
          const int32_t nb = o_.adjacency[3 * t + i];
          if (nb < 0 || arcEdge_[3 * t + i] > 0 || o_.cellOfTriangle[nb] != kNone) continue;
          o_.cellOfTriangle[nb] = id;
          queue.push_back(nb);
        }
      }
      cellSize_.push_back(static_cast<int32_t>(queue.size()));
    }
    if (Status st = cellsReset(); !st) return st;
    isQuad_.assign(cellSize_.size(), 0);
    const std::vector<std::vector<int32_t>> members = cellMembers();
    detail::forEachIndex(members.size(), cellWorkers(), [&](std::size_t c, int worker) { isQuad_[c] = isQuadCell(members[c], worker); });
    return Status::success();
  }

  // Each cell's sub-triangles, ascending.
  std::vector<std::vector<int32_t>> cellMembers() const {
    std::vector<std::vector<int32_t>> members(cellSize_.size());
    const std::size_t tris = o_.triangles.size() / 3;
    for (std::size_t t = 0; t < tris; ++t) members[o_.cellOfTriangle[t]].push_back(static_cast<int32_t>(t));
    return members;
  }

  // New cell numbers: no change recorded, every search's last answer stale; the count checked.
  Status cellsReset() {
    cellVersion_.assign(cellSize_.size(), 0);
    changes_.assign(cellSize_.size(), {});
    ++meshVersion_;
    sidesValid_ = false;
    // Every cell has two saddle corners and every saddle of valence v is a corner of v cells.
    std::size_t corners = 0;
    for (const BaseCriticalPoint& p : o_.criticalPoints)
      if (p.type == CriticalType::Saddle) corners += static_cast<std::size_t>(p.valence);
    if (2 * cellSize_.size() != corners)
      return Error{ErrorCode::Internal, "check failed: the arcs cut the surface into " + str(static_cast<long>(cellSize_.size())) +
                                            " cells for " + str(o_.saddles) + " saddles with " + str(static_cast<long>(corners)) + " arcs"};
    return Status::success();
  }

  // One rerouting of arc a. Returns whether it moved.
  bool reroute(std::size_t ai) {
    BaseArc& a = o_.arcs[ai];
    if (a.nodes.size() < 2) return false;
    const int32_t lt = leftTriangle(a.nodes[0], a.nodes[1]), rt = leftTriangle(a.nodes[1], a.nodes[0]);
    if (lt < 0 || rt < 0) return false;
    const int32_t L = o_.cellOfTriangle[lt], R = o_.cellOfTriangle[rt];
    if (L == R) return false;  // a slit: nothing to move into
    // Nothing around the arc changed since its last attempt: the same search, the same answer.
    // Neither when the changes since then (cells relabelled by other moves, triangles split)
    // all lie where the search cannot go: A* (a consistent heuristic) settles only nodes v with
    // |S - v| + |v - X| <= the shortest length, and the current path, the last answer, bounds
    // it. Not after a rejected move or a failed search, whose outcome depends on more.
    if (tried_.size() < o_.arcs.size()) tried_.resize(o_.arcs.size(), Attempt{});
    Attempt& last = tried_[ai];
    if (last.L == L && last.R == R && last.mesh == meshVersion_) {
      bool same = last.versionL == cellVersion_[L] && last.versionR == cellVersion_[R];
      if (!same && reuseSearches_ && last.optimal) {
        const Reach l = reach(a, L, last.versionL), r = reach(a, R, last.versionR);
        same = (l == Reach::None && r == Reach::None) || (l != Reach::Gained && r != Reach::Gained && stillAllowed(a, L, R));
        if (same && (l != Reach::None || r != Reach::None)) ++o_.stats.keptAfterLosses;
      }
      if (same) {
        last.versionL = cellVersion_[L];
        last.versionR = cellVersion_[R];
        return false;
      }
    }
    ++o_.stats.searches;
    const Outcome outcome = rerouteIn(ai, L, R);
    // (A move found near the old path is no shortest path of L u R: not one to keep unsearched.)
    last = Attempt{L, R, cellVersion_[L], cellVersion_[R], meshVersion_, outcome == Outcome::Moved || outcome == Outcome::SamePath};
    return outcome == Outcome::Moved || outcome == Outcome::MovedNearPath;
  }

  // What the changes of `cell` after version `since` did where a search for arc a's path
  // could reach (see reroute): nothing, only gave triangles up, or (also) took some.
  enum class Reach { None, Lost, Gained };
  Reach reach(const BaseArc& a, int32_t cell, uint32_t since) const {
    const std::vector<CellChange>& list = changes_[cell];
    const double bound = length(a.nodes) * (1 + 1e-9);
    const double* S = &o_.positions[3 * static_cast<std::size_t>(a.nodes.front())];
    const double* X = &o_.positions[3 * static_cast<std::size_t>(a.nodes.back())];
    Reach out = Reach::None;
    for (auto it = list.rbegin(); it != list.rend() && it->version > since; ++it)
      if (it->box.distance(S) + it->box.distance(X) <= bound) {
        if (it->gained) return Reach::Gained;
        out = Reach::Lost;
      }
    return out;
  }

  // Whether the search would still accept arc a's own path (allowedNode with a's own use still
  // marked): its inner nodes used by it alone, no critical point, their stars in L u R (a
  // one-edge path: the edge inside them).
  bool stillAllowed(const BaseArc& a, int32_t L, int32_t R) const {
    const Labels cells{L, R};
    if (a.nodes.size() == 2) return edgeInside(a.nodes[0], a.nodes[1], cells);
    for (std::size_t i = 1; i + 1 < a.nodes.size(); ++i) {
      const int32_t n = a.nodes[i];
      if (nodeUse_[n] != 1 || critical_[n] != kNone || !starInside(n, cells)) return false;
    }
    return true;
  }

  // A cell's triangles changed inside `box`: a new version. `gained`: see CellChange.
  void changed(int32_t cell, const Box& box, bool gained) {
    ++cellVersion_[cell];
    changes_[cell].push_back({cellVersion_[cell], box, gained});
  }

  enum class Outcome { Moved, MovedNearPath, SamePath, NoPath, Rejected };

  // Around its saddle, a saddle's arcs alternate descending / ascending (its lower and upper
  // wedges alternate). A move between cells that are not both quads can take an arc out past
  // its neighbour there (the new path leaves the saddle on the other side of another arc):
  // then two arcs of one kind are neighbours and the cell between them, with no extremum of
  // the other kind, cannot become a quadrilateral. Whether arc ai, leaving its saddle through
  // node `first` instead of its own first node, makes more pairs of neighbouring arcs of one
  // kind there (neighbours by the order of their first nodes around the saddle; false when
  // that order cannot be told).
  bool reordersSaddle(std::size_t ai, int32_t first) const {
    const BaseArc& a = o_.arcs[ai];
    const int32_t S = a.nodes.front();
    // The link of S as a cycle: each star triangle gives the edge between its other two corners.
    std::vector<std::pair<int32_t, int32_t>> link;
    for (int32_t k = starStart_[S]; k < starStart_[S + 1]; ++k) {
      const int32_t t = star_[k];
      int j = 0;
      while (j < 3 && o_.triangles[3 * t + j] != S) ++j;
      if (j == 3) return false;
      link.push_back({o_.triangles[3 * t + (j + 1) % 3], o_.triangles[3 * t + (j + 2) % 3]});
    }
    if (link.empty()) return false;
    std::vector<int32_t> ring{link[0].first};
    while (ring.size() <= link.size()) {
      auto it = std::find_if(link.begin(), link.end(), [&](const std::pair<int32_t, int32_t>& e) { return e.first == ring.back(); });
      if (it == link.end()) return false;  // S on a boundary or a non-manifold link
      if (it->second == ring.front()) break;
      ring.push_back(it->second);
    }
    if (ring.size() != link.size()) return false;
    auto position = [&](int32_t n) {
      const auto pos = std::find(ring.begin(), ring.end(), n);
      return pos == ring.end() ? -1 : static_cast<int>(pos - ring.begin());
    };
    std::vector<std::pair<int, int>> around;  // (position of the first node, kind), ai's own first
    std::size_t own = 0;
    for (std::size_t b = 0; b < o_.arcs.size(); ++b) {
      const BaseArc& arc = o_.arcs[b];
      if (arc.nodes.size() < 2 || arc.nodes.front() != S) continue;
      if (b == ai) own = around.size();
      around.push_back({position(arc.nodes[1]), static_cast<int>(arc.kind)});
      if (around.back().first < 0 && b != ai) return false;
    }
    auto sameKindNeighbours = [](std::vector<std::pair<int, int>> order) {
      std::sort(order.begin(), order.end());
      int same = 0;
      for (std::size_t i = 0; i < order.size(); ++i) same += order[i].second == order[(i + 1) % order.size()].second;
      return same;
    };
    const int before = around[own].first < 0 ? 0 : sameKindNeighbours(around);
    around[own].first = position(first);
    return around[own].first >= 0 && sameKindNeighbours(around) > before;
  }

  // Near-path retries (OptimizeOptions::corridorRetries), once enabled: an arc that shares nodes
  // and whose shortest path was refused (its cells would not stay quad disks: the path went
  // around the far side of a cell, hugging another arc there) searches again with its path kept
  // within 2, then 4, then 8 rings of nodes around its present one.
  void enableCorridorRetries() { corridorRetries_ = true; }
  void keepSaddleOrder(bool on) { keepSaddleOrder_ = on; }

  Outcome rerouteIn(std::size_t ai, int32_t L, int32_t R) {
    const Outcome first = rerouteOnce(ai, L, R);
    if (first != Outcome::Rejected || !corridorRetries_ || sharedNode(o_.arcs[ai]) == kNone) return first;
    for (const int rings : {2, 4, 8}) {
      markCorridor(o_.arcs[ai].nodes, rings);
      corridorOn_ = true;
      ++o_.stats.searches;
      const Outcome again = rerouteOnce(ai, L, R);
      corridorOn_ = false;
      if (again == Outcome::Moved) {
        ++o_.stats.corridorMoves;
        return Outcome::MovedNearPath;
      }
    }
    return first;
  }

  // Marks the nodes within `rings` edges of the path (corridor_ == corridorEpoch_).
  void markCorridor(const std::vector<int32_t>& path, int rings) {
    ++corridorEpoch_;
    std::vector<int32_t> frontier;
    for (const int32_t n : path)
      if (corridor_[n] != corridorEpoch_) corridor_[n] = corridorEpoch_, frontier.push_back(n);
    std::vector<int32_t> next;
    for (int r = 0; r < rings; ++r) {
      next.clear();
      for (const int32_t u : frontier)
        for (int32_t k = starStart_[u]; k < starStart_[u + 1]; ++k)
          for (int j = 0; j < 3; ++j) {
            const int32_t v = o_.triangles[3 * static_cast<std::size_t>(star_[k]) + j];
            if (corridor_[v] != corridorEpoch_) corridor_[v] = corridorEpoch_, next.push_back(v);
          }
      frontier.swap(next);
    }
  }

  Outcome rerouteOnce(std::size_t ai, int32_t L, int32_t R) {
    BaseArc& a = o_.arcs[ai];
    const int32_t S = a.nodes.front(), X = a.nodes.back();
    // The shortcut needs arcs that share no node, this one included (checked before it is
    // unmarked: its shared nodes no longer count then), the others in splitInPlace.
    const bool ownNodes = sharedNode(a) == kNone;
    // A path no shorter than the arc's own, which the search could take, leaves the arc where it
    // is: on symmetric meshes two paths can have the very same length, and which of them a
    // search finds depends on the order it meets them (reroute relies on this: it keeps the
    // arc unsearched when its cells only gave triangles up).
    const bool ownAllowed = stillAllowed(a, L, R);
    mark(a.nodes, -1);
    std::vector<int32_t> path = shortestPath(S, X, Labels{L, R});
    if (path.empty() || path == a.nodes || (ownAllowed && !(length(path) < length(a.nodes)))) {
      mark(a.nodes, +1);
      return path.empty() ? Outcome::NoPath : Outcome::SamePath;
    }
    if (keepSaddleOrder_ && path[1] != a.nodes[1] && !(isQuad_[L] && isQuad_[R]) && reordersSaddle(ai, path[1])) {
      mark(a.nodes, +1);
      ++o_.stats.rejectedMoves;
      ++o_.stats.saddleOrderRefusals;
      return Outcome::Rejected;
    }
    mark(path, +1);
    // Where the cells change: the triangles that change sides, and both paths.
    Box box;
    for (const std::vector<int32_t>* p : {&a.nodes, &path})
      for (int32_t n : *p) box.add(&o_.positions[3 * static_cast<std::size_t>(n)]);
    int32_t toL = 0, toR = 0;
    if (quickMoves_ && ownNodes && splitInPlace(ai, L, R, path, box, toL, toR)) {
      changed(L, box, toL > 0);
      changed(R, box, toR > 0);
      a.nodes = std::move(path);
      ++o_.stats.movedArcs;
      ++o_.stats.quickMoves;
      return Outcome::Moved;
    }
    // Relabel L u R as the two sides of the new path.
    nextEpoch();
    std::vector<int32_t> left = component(leftTriangle(path[0], path[1]), Labels{L, R});
    std::vector<int32_t> right = component(leftTriangle(path[1], path[0]), Labels{L, R});
    bool ok = !left.empty() && !right.empty() && left.size() + right.size() == static_cast<std::size_t>(cellSize_[L] + cellSize_[R]);
    int quadBefore = isQuad_[L] + isQuad_[R], quadAfter = 0;
    char leftQuad = 0, rightQuad = 0;
    if (ok) {
      const detail::CellShape dl = shape(left), dr = shape(right);
      ok = dl.disk && dr.disk;
      leftQuad = quadCorners(dl.corners);
      rightQuad = quadCorners(dr.corners);
      quadAfter = leftQuad + rightQuad;
    }
    if (!ok || quadAfter < quadBefore) {
      mark(path, -1);
      mark(a.nodes, +1);
      ++o_.stats.rejectedMoves;
      return Outcome::Rejected;
    }
    for (int32_t t : left)
      if (o_.cellOfTriangle[t] != L) addTriangle(box, t), o_.cellOfTriangle[t] = L, ++toL;
    for (int32_t t : right)
      if (o_.cellOfTriangle[t] != R) addTriangle(box, t), o_.cellOfTriangle[t] = R, ++toR;
    cellSize_[L] = static_cast<int32_t>(left.size());
    cellSize_[R] = static_cast<int32_t>(right.size());
    isQuad_[L] = leftQuad;
    isQuad_[R] = rightQuad;
    changed(L, box, toL > 0);
    changed(R, box, toR > 0);
    a.nodes = std::move(path);
    ++o_.stats.movedArcs;
    sidesValid_ = false;
    return Outcome::Moved;
  }

  void addTriangle(Box& box, int32_t t) const {
    for (int k = 0; k < 3; ++k) box.add(&o_.positions[3 * static_cast<std::size_t>(o_.triangles[3 * t + k])]);
  }

  // The common case of a move, without flooding and cutting up both cells: when L and R are
  // quad disks bounded by four arcs each that share no node (arc ai checked by the caller
  // before the move) and their boundaries meet only along arc ai (and at its ends), L u R is
  // a disk and the new path, simple and inside it from S to X, cuts it into two disks with
  // the corners L and R had, so both stay quad disks. Only the triangles between the old and
  // the new path change sides; they are flooded from the new path, fenced by both. Returns
  // false, with nothing changed, when the conditions do not hold.
  // Why the arcs' own nodes suffice when arcs elsewhere still share nodes: an arc that shares
  // no node has the same cell on each side along its whole length (sides change only where
  // arcs meet), so the four arcs listed for L (by the side of their first segment) border L
  // from end to end; a quad disk's one boundary loop with four corners has room for no other.
  bool splitInPlace(std::size_t ai, int32_t L, int32_t R, const std::vector<int32_t>& path, Box& box, int32_t& toL, int32_t& toR) {
    if (!isQuad_[L] || !isQuad_[R]) return false;
    if (!sidesValid_) computeSides();
    const BaseArc& a = o_.arcs[ai];
    const int32_t S = a.nodes.front(), X = a.nodes.back();
    // Simple quads only: four arcs, and S and X each the end of one arc besides ai (a cell
    // with a slit, or whose loop passes a corner twice, goes the general way).
    for (int32_t cell : {L, R}) {
      if (cellArcs_[cell].size() != 4) return false;
      int atS = 0, atX = 0;
      for (int32_t b : cellArcs_[cell]) {
        if (static_cast<std::size_t>(b) == ai) continue;
        const BaseArc& arc = o_.arcs[b];
        if (sharedNode(arc) != kNone) return false;
        atS += (arc.nodes.front() == S) + (arc.nodes.back() == S);
        atX += (arc.nodes.front() == X) + (arc.nodes.back() == X);
      }
      if (atS != 1 || atX != 1) return false;
    }
    if (++boundaryEpoch_ == 0) {
      std::fill(boundaryStamp_.begin(), boundaryStamp_.end(), 0);
      boundaryEpoch_ = 1;
    }
    for (int32_t b : cellArcs_[R])
      if (static_cast<std::size_t>(b) != ai)
        for (int32_t n : o_.arcs[b].nodes) boundaryStamp_[n] = boundaryEpoch_;
    for (int32_t b : cellArcs_[L]) {
      if (static_cast<std::size_t>(b) == ai) continue;
      for (int32_t n : o_.arcs[b].nodes)
        if (boundaryStamp_[n] == boundaryEpoch_ && n != S && n != X) return false;
    }
    // Fence: the old path too (the new one is marked).
    mark(a.nodes, +1);
    nextEpoch();
    std::vector<int32_t> queue;
    auto flood = [&](int32_t seed, int32_t from, int32_t to, int32_t& count) {
      if (seed < 0 || o_.cellOfTriangle[seed] != from || stamp_[seed] == epoch_) return;
      stamp_[seed] = epoch_;
      queue.assign(1, seed);
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const int32_t t = queue[q];
        o_.cellOfTriangle[t] = to;
        addTriangle(box, t);
        ++count;
        for (int i = 0; i < 3; ++i) {
          const int32_t nb = o_.adjacency[3 * t + i];
          if (nb < 0 || arcEdge_[3 * t + i] > 0 || stamp_[nb] == epoch_ || o_.cellOfTriangle[nb] != from) continue;
          stamp_[nb] = epoch_;
          queue.push_back(nb);
        }
      }
    };
    for (std::size_t i = 1; i < path.size(); ++i) {
      flood(leftTriangle(path[i - 1], path[i]), R, L, toL);
      flood(leftTriangle(path[i], path[i - 1]), L, R, toR);
    }
    mark(a.nodes, -1);
    cellSize_[L] += toL - toR;
    cellSize_[R] += toR - toL;
    return true;
  }

  // The cells on the two sides of every arc's first segment, and each cell's arcs by them (an
  // arc that shares no node has these cells along its whole length; see splitInPlace).
  void computeSides() {
    cellArcs_.assign(cellSize_.size(), {});
    for (std::size_t b = 0; b < o_.arcs.size(); ++b) {
      const BaseArc& arc = o_.arcs[b];
      if (arc.nodes.size() < 2) continue;
      const int32_t lt = leftTriangle(arc.nodes[0], arc.nodes[1]), rt = leftTriangle(arc.nodes[1], arc.nodes[0]);
      for (int32_t t : {lt, rt})
        if (t >= 0) {
          std::vector<int32_t>& list = cellArcs_[o_.cellOfTriangle[t]];
          if (list.empty() || list.back() != static_cast<int32_t>(b)) list.push_back(static_cast<int32_t>(b));
        }
    }
    sidesValid_ = true;
  }

  // An interior node of an arc that another arc or a critical point also uses, or -1.
  int32_t sharedNode(const BaseArc& a) const {
    for (std::size_t i = 1; i + 1 < a.nodes.size(); ++i)
      if (nodeUse_[a.nodes[i]] != 1 || critical_[a.nodes[i]] != kNone) return a.nodes[i];
    return kNone;
  }

  // Final cells: corners in order, side arcs, checked against the arcs' paths.
  Status assembleCells() {
    const std::vector<std::vector<int32_t>> members = cellMembers();
    std::vector<std::vector<int32_t>> arcsOf(o_.criticalPoints.size());
    for (std::size_t a = 0; a < o_.arcs.size(); ++a) arcsOf[o_.arcs[a].saddle].push_back(static_cast<int32_t>(a));
    o_.cells.assign(members.size(), BaseCell{});
    Status st = detail::eachItem(members.size(), cellWorkers(), [&](std::size_t c, int worker) -> Status {
      const detail::CellDisk d = disk(members[c], worker);
      if (!quadDisk(d)) return notQuadError(c, d);
      const std::size_t m = d.loop.size();
      std::size_t c0 = 0;
      while (o_.criticalPoints[critical_[d.localNode[d.loop[d.cornerAt[c0]]]]].type != CriticalType::Minimum) ++c0;
      std::size_t at[4];
      for (int k = 0; k < 4; ++k) at[k] = static_cast<std::size_t>(d.cornerAt[(c0 + k) % 4]);
      auto nodeAt = [&](std::size_t pos) { return d.localNode[d.loop[pos % m]]; };
      auto cpAt = [&](int k) { return critical_[nodeAt(at[k])]; };
      BaseCell cell{cpAt(0), cpAt(2), cpAt(1), cpAt(3), {kNone, kNone, kNone, kNone}, static_cast<int32_t>(members[c].size())};
      // Side k runs from corner k to corner k + 1; sides 0 and 2 end at their saddle.
      for (int k = 0; k < 4; ++k) {
        const bool endsAtSaddle = k % 2 == 0;
        const int32_t saddle = endsAtSaddle ? cpAt(k + 1) : cpAt(k);
        const std::size_t from = at[k], to = at[(k + 1) % 4] < at[k] ? at[(k + 1) % 4] + m : at[(k + 1) % 4];
        std::vector<int32_t> side;
        for (std::size_t pos = from; pos <= to; ++pos) side.push_back(nodeAt(pos));
        if (endsAtSaddle) std::reverse(side.begin(), side.end());
        const ArcKind kind = k == 0 || k == 3 ? ArcKind::Descending : ArcKind::Ascending;
        for (int32_t j : arcsOf[saddle]) {
          const BaseArc& arc = o_.arcs[j];
          if (arc.kind == kind && arc.nodes == side) cell.sideArc[k] = j;
        }
        if (cell.sideArc[k] == kNone)
          return Error{ErrorCode::Internal, "check failed: side " + str(k) + " of cell " + str(static_cast<long>(c)) +
                                                " follows no arc of its saddle"};
      }
      o_.cells[c] = cell;
      return Status::success();
    });
    if (!st) o_.cells.clear();
    return st;
  }

  // Sliver merging (paper Sec. 5.2), on assembled cells. A cell (min, sA, max, sB) is a
  // sliver when its saddle diagonal is short against its extremum diagonal:
  // |sA - sB| < maxRatio * |min - max| (Euclidean). sB is merged into sA: its two arcs into
  // the cell are removed, its two other arcs are rerouted from sA through the cell (P1 inside
  // the cell and the neighbour E1 across max-sB, then P2 around the far side of sB) to their
  // second node, so the sliver's triangles go to its three neighbours at sB and sA becomes a
  // saddle of valence 6 (a monkey saddle, index 2 in the Morse relation). A merge is kept only
  // when the three new cells are quad disks; slivers are taken thinnest first, each saddle
  // merged at most once. Returns the number of merges; cells must be renumbered
  // (renumberCells) and reassembled after it.
  // `mergedAway`, when given, receives the nodes of the saddles merged into another.
  int mergeSlivers(double maxRatio, double& smallestRatio, std::vector<int32_t>* mergedAway = nullptr) {
    struct Candidate {
      double ratio;
      int32_t cell;
    };
    std::vector<Candidate> slivers;
    smallestRatio = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < o_.cells.size(); ++c) {
      const BaseCell& cell = o_.cells[c];
      if (cell.saddleA == cell.saddleB) continue;
      const double diagonal = dist(o_.criticalPoints[cell.minimum].node, o_.criticalPoints[cell.maximum].node);
      if (!(diagonal > 0)) continue;
      const double ratio = dist(o_.criticalPoints[cell.saddleA].node, o_.criticalPoints[cell.saddleB].node) / diagonal;
      smallestRatio = std::min(smallestRatio, ratio);
      if (ratio < maxRatio) slivers.push_back({ratio, static_cast<int32_t>(c)});
    }
    std::sort(slivers.begin(), slivers.end(), [](const Candidate& a, const Candidate& b) { return a.ratio < b.ratio; });
    std::vector<char> arcDead(o_.arcs.size(), 0), cpDead(o_.criticalPoints.size(), 0);
    int merged = 0;
    for (const Candidate& cand : slivers) {
      const BaseCell& cell = o_.cells[cand.cell];
      const int32_t sA = cell.saddleA, sB = cell.saddleB;
      // A saddle merged this round is either gone (cpDead) or of valence 6.
      if (cpDead[sA] || cpDead[sB] || o_.criticalPoints[sA].valence != 4 || o_.criticalPoints[sB].valence != 4) continue;
      if (mergeInto(cell, cand.cell, arcDead)) {
        if (mergedAway) mergedAway->push_back(o_.criticalPoints[sB].node);
        cpDead[sB] = 1;
        o_.criticalPoints[sA].valence = 6;
        ++merged;
      }
    }
    if (merged == 0) return 0;
    // Compact: drop the merged saddles and the removed arcs; arcs grouped by saddle again.
    std::vector<int32_t> renumber(o_.criticalPoints.size(), kNone);
    std::vector<BaseCriticalPoint> cps;
    for (std::size_t p = 0; p < o_.criticalPoints.size(); ++p)
      if (!cpDead[p]) {
        renumber[p] = static_cast<int32_t>(cps.size());
        cps.push_back(o_.criticalPoints[p]);
      }
    std::vector<BaseArc> arcs;
    for (std::size_t a = 0; a < o_.arcs.size(); ++a)
      if (!arcDead[a]) {
        BaseArc arc = std::move(o_.arcs[a]);
        arc.saddle = renumber[arc.saddle];
        arc.extremum = renumber[arc.extremum];
        arcs.push_back(std::move(arc));
      }
    std::stable_sort(arcs.begin(), arcs.end(), [](const BaseArc& a, const BaseArc& b) {
      return a.saddle != b.saddle ? a.saddle < b.saddle : a.kind == ArcKind::Descending && b.kind != ArcKind::Descending;
    });
    o_.criticalPoints = std::move(cps);
    o_.arcs = std::move(arcs);
    o_.saddles -= merged;
    o_.cells.clear();
    tried_.clear();
    // The triangles, the stars and the arcs' marks are as the merges left them; only the
    // critical points' numbers changed (a merged-away saddle's node was cleared by mergeInto).
    for (std::size_t p = 0; p < o_.criticalPoints.size(); ++p) critical_[o_.criticalPoints[p].node] = static_cast<int32_t>(p);
    sidesValid_ = false;
    return merged;
  }

  // After merges (whose cells' triangles mergeInto labelled, the sliver's left empty): the
  // cells numbered as labelCells would number them, in the subdivision's triangle order, the
  // sliver's number gone; sizes and quad flags follow their cells. Searches start afresh.
  Status renumberCells() {
    const std::size_t tris = o_.triangles.size() / 3;
    std::vector<int32_t> number(cellSize_.size(), kNone);
    int32_t next = 0;
    for (std::size_t k = 0; k < tris; ++k) {
      int32_t& n = number[o_.cellOfTriangle[order_.triangle(k)]];
      if (n == kNone) n = next++;
    }
    std::vector<int32_t> size(static_cast<std::size_t>(next), 0);
    std::vector<char> quad(static_cast<std::size_t>(next), 0);
    for (std::size_t c = 0; c < number.size(); ++c)
      if (number[c] != kNone) size[number[c]] = cellSize_[c], quad[number[c]] = isQuad_[c];
      else if (cellSize_[c] != 0) return Error{ErrorCode::Internal, "check failed: cell " + str(static_cast<long>(c)) + " has triangles but none is labelled"};
    for (int32_t& c : o_.cellOfTriangle) c = number[c];
    cellSize_ = std::move(size);
    isQuad_ = std::move(quad);
    return cellsReset();
  }

 const std::vector<int32_t>& arcEdges() const { return arcEdge_; }
 private:
  double dist(int32_t u, int32_t v) const {
    const double* p = &o_.positions[3 * static_cast<std::size_t>(u)];
    const double* q = &o_.positions[3 * static_cast<std::size_t>(v)];
    return std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
  }

  int32_t leftTriangle(int32_t u, int32_t v) const {
    for (int32_t k = starStart_[u]; k < starStart_[u + 1]; ++k) {
      const int32_t t = star_[k];
      for (int i = 0; i < 3; ++i)
        if (o_.triangles[3 * t + i] == u && o_.triangles[3 * t + (i + 1) % 3] == v) return t;
    }
    return kNone;
  }

  void mark(const std::vector<int32_t>& p, int delta) {
    for (std::size_t i = 1; i + 1 < p.size(); ++i) nodeUse_[p[i]] += delta;
    for (std::size_t i = 1; i < p.size(); ++i) {
      const int32_t u = p[i - 1], v = p[i];
      for (int32_t k = starStart_[u]; k < starStart_[u + 1]; ++k) {
        const int32_t t = star_[k];
        for (int j = 0; j < 3; ++j) {
          const int32_t a = o_.triangles[3 * t + j], b = o_.triangles[3 * t + (j + 1) % 3];
          if ((a == u && b == v) || (a == v && b == u)) arcEdge_[3 * t + j] += delta;
        }
      }
    }
  }

  // Worker 0 uses the optimizer's own scratch, worker 1 helperScratch_ (see cellWorkers).
  detail::CellDisk disk(const std::vector<int32_t>& tris, int worker = 0) {
    return detail::buildCellDisk(tris, o_.triangles.data(), o_.adjacency.data(), arcEdge_.data(), worker ? helperScratch_.scratch : scratch_,
                                 [&](int32_t n) { return critical_[n] != kNone; }, worker ? &helperScratch_.nodeLocal : &nodeLocal_);
  }

  detail::CellShape shape(const std::vector<int32_t>& tris, int worker = 0) {
    return detail::traceCell(tris, o_.triangles.data(), o_.adjacency.data(), arcEdge_.data(), worker ? helperScratch_.inCell : inCell_,
                             worker ? helperScratch_.nodeCount : nodeCount_, [&](int32_t n) { return critical_[n] != kNone; });
  }

  char isQuadCell(const std::vector<int32_t>& tris, int worker = 0) {
    const detail::CellShape s = shape(tris, worker);
    return s.disk ? quadCorners(s.corners) : 0;
  }

  // Threads for a check of every cell (disk() / shape() of each, nothing else written): two
  // where there are two cores and the work mesh is large, the helper's scratch then sized to
  // the work mesh (it only grows; entries neutral).
  int cellWorkers() {
    const std::size_t nodes = o_.positions.size() / 3, tris = o_.triangles.size() / 3;
    const int threads = tris >= kParallelCellTriangles ? detail::stageThreads() : 1;
    if (threads < 2) return 1;
    helperScratch_.scratch.resize(tris, -1);
    helperScratch_.inCell.resize(tris, 0);
    helperScratch_.nodeCount.resize(nodes, 0);
    helperScratch_.nodeLocal.resize(nodes, -1);
    return threads;
  }

  // Why a final cell is not a quad, from what its boundary passes.
  Error notQuadError(std::size_t c, const detail::CellDisk& d) const {
    auto name = [&](int32_t cp) { return pointAt(o_.criticalPoints[static_cast<std::size_t>(cp)], order_); };
    const std::string cell = "cell " + str(static_cast<long>(c)) + " of the base complex";
    if (!d.disk)
      return Error{ErrorCode::Unsupported, cell + " is not a disk once its arcs are separated (its arcs enclose a handle or pinch it); "
                                                  "choose another field or a larger persistence"};
    std::vector<int32_t> corners;
    for (int32_t at : d.cornerAt) corners.push_back(critical_[d.localNode[d.loop[at]]]);
    // A saddle passed on both sides of an extremum: both of its arcs into that extremum bound
    // the cell with nothing between them (alone, the cell has two corners; more often it is
    // one side of a larger cell).
    const std::size_t n = corners.size();
    for (std::size_t k = 0; n >= 2 && k < n; ++k) {
      const int32_t saddle = corners[(k + n - 1) % n], extremum = corners[k];
      const BaseCriticalPoint& s = o_.criticalPoints[static_cast<std::size_t>(saddle)];
      const BaseCriticalPoint& e = o_.criticalPoints[static_cast<std::size_t>(extremum)];
      if (corners[(k + 1) % n] != saddle || s.type != CriticalType::Saddle || e.type == CriticalType::Saddle) continue;
      const bool max = e.type == CriticalType::Maximum;
      if (e.valence == 1)
        return Error{ErrorCode::Unsupported, cell + " is not a quadrilateral (" + str(static_cast<long>(n)) + " corners): it surrounds the " +
                                                 name(extremum) + ", reached by a single arc (from the " + name(saddle) +
                                                 "), a slit inside the cell; choose another field or a larger persistence"};
      return Error{ErrorCode::Unsupported, cell + (n == 2 ? " has only two corners" : " is not a quadrilateral (" + str(static_cast<long>(n)) + " corners)") +
                                               ": " + (s.valence == 4 ? "both " : "two ") + (max ? "ascending" : "descending") + " arcs of the " +
                                               name(saddle) + " run into the " + name(extremum) + " (reached by " + str(e.valence) + " arcs) with no " +
                                               (max ? "minimum" : "maximum") +
                                               " between them; choose another field or a larger persistence"};
    }
    std::string list;
    for (std::size_t k = 0; k < corners.size(); ++k) list += (k ? ", " : "") + name(corners[k]);
    return Error{ErrorCode::Unsupported, cell + " is not a quadrilateral: its boundary passes " + str(static_cast<long>(corners.size())) +
                                             " critical points" + (corners.empty() ? std::string() : " (" + list + ")") +
                                             " instead of a minimum, a saddle, a maximum and a saddle; choose another field or a larger persistence"};
  }

  char quadDisk(const detail::CellDisk& d) const {
    if (!d.disk) return 0;
    std::vector<int32_t> corners;
    for (int32_t at : d.cornerAt) corners.push_back(d.localNode[d.loop[at]]);
    return quadCorners(corners);
  }

  // Four corners (critical nodes in loop order) that alternate saddle / extremum, with one
  // minimum and one maximum.
  char quadCorners(const std::vector<int32_t>& corners) const {
    if (corners.size() != 4) return 0;
    int mins = 0, maxs = 0, alternate = 1;
    for (int k = 0; k < 4; ++k) {
      const CriticalType t = o_.criticalPoints[critical_[corners[k]]].type;
      const CriticalType u = o_.criticalPoints[critical_[corners[(k + 1) % 4]]].type;
      mins += t == CriticalType::Minimum;
      maxs += t == CriticalType::Maximum;
      if ((t == CriticalType::Saddle) == (u == CriticalType::Saddle)) alternate = 0;
    }
    return mins == 1 && maxs == 1 && alternate ? 1 : 0;
  }

  // Triangles labelled L or R reachable from `seed` without crossing an arc, not yet stamped.
  std::vector<int32_t> component(int32_t seed, const Labels& cells) {
    std::vector<int32_t> out;
    if (seed < 0) return out;
    if (!cells.has(o_.cellOfTriangle[seed]) || stamp_[seed] == epoch_) return out;
    stamp_[seed] = epoch_;
    out.push_back(seed);
    for (std::size_t q = 0; q < out.size(); ++q) {
      const int32_t t = out[q];
      for (int i = 0; i < 3; ++i) {
        const int32_t nb = o_.adjacency[3 * t + i];
        if (nb < 0 || arcEdge_[3 * t + i] > 0 || stamp_[nb] == epoch_) continue;
        if (!cells.has(o_.cellOfTriangle[nb])) continue;
        stamp_[nb] = epoch_;
        out.push_back(nb);
      }
    }
    return out;
  }

  // Whether every sub-triangle around node n lies in `cells`.
  bool starInside(int32_t n, const Labels& cells) const {
    for (int32_t k = starStart_[n]; k < starStart_[n + 1]; ++k)
      if (!cells.has(o_.cellOfTriangle[star_[k]])) return false;
    return true;
  }

  // Whether node n may carry the new path of an arc between cells L and R.
  bool allowedNode(int32_t n, const Labels& cells) {
    SearchNode& sn = search_[n];
    if (sn.stamp == epoch_ && sn.allowed != 0) return sn.allowed > 0;
    const bool ok = nodeUse_[n] == 0 && critical_[n] == kNone && (!corridorOn_ || corridor_[n] == corridorEpoch_) && starInside(n, cells);
    touch(n);
    sn.allowed = ok ? 1 : -1;
    return ok;
  }

  bool edgeInside(int32_t u, int32_t v, const Labels& cells) const {
    for (int32_t k = starStart_[u]; k < starStart_[u + 1]; ++k) {
      const int32_t t = star_[k];
      bool hasV = false;
      for (int j = 0; j < 3; ++j) hasV = hasV || o_.triangles[3 * t + j] == v;
      if (hasV && !cells.has(o_.cellOfTriangle[t])) return false;
    }
    return true;
  }

  void touch(int32_t n) {
    if (search_[n].stamp != epoch_) search_[n] = SearchNode{std::numeric_limits<double>::infinity(), kNone, epoch_, 0};
  }

  // Whether the search could enter X at all: X is reached only from S (an edge inside the
  // cells, checked by the search) or from an allowed neighbour. At an extremum crowded by
  // the other arcs it has none, and the search would flood everything it can reach first
  // (bunny00: 14 such searches, a fifth of the nodes all searches settle).
  bool enterable(int32_t S, int32_t X, const Labels& cells) {
    for (int32_t k = starStart_[X]; k < starStart_[X + 1]; ++k) {
      const int32_t* t = &o_.triangles[3 * static_cast<std::size_t>(star_[k])];
      for (int j = 0; j < 3; ++j) {
        const int32_t u = t[j];
        if (u == S) return true;
        if (u == X) continue;
        touch(u);
        if (allowedNode(u, cells)) return true;
      }
    }
    return false;
  }

  // A* over the allowed nodes: Euclidean edge lengths, the straight distance to X as the
  // (consistent) heuristic, so the search stays near the line from S to X. Empty when there
  // is no path.
  std::vector<int32_t> shortestPath(int32_t S, int32_t X, const Labels& cells) {
    nextEpoch();
    if (checkEntry_ && !enterable(S, X, cells)) {
      ++o_.stats.unenterable;
      return {};
    }
    struct Item {
      double f, g;  // estimated total length, length so far
      int32_t v;
      bool operator>(const Item& o) const { return f > o.f; }
    };
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    touch(S);
    search_[S].dist = 0;
    heap.push({dist(S, X), 0.0, S});
    auto relax = [&](int32_t u, int32_t v, double d) {
      if (v == S) return;
      touch(v);
      if (v != X && !allowedNode(v, cells)) return;
      if ((u == S || u == X) && v == X && !edgeInside(u, v, cells)) return;
      const double nd = d + dist(u, v);
      if (nd < search_[v].dist) {
        search_[v].dist = nd;
        search_[v].prev = u;
        heap.push({nd + dist(v, X), nd, v});
      }
    };
    while (!heap.empty()) {
      const Item top = heap.top();
      heap.pop();
      const int32_t u = top.v;
      const double d = search_[u].dist;
      if (top.g > d) continue;  // stale entry
      if (u == X) break;
      // On a closed work mesh each neighbour of u follows u in exactly one triangle of its
      // star (the edge's two triangles run it both ways); otherwise every corner is looked at.
      for (int32_t k = starStart_[u]; k < starStart_[u + 1]; ++k) {
        const int32_t* t = &o_.triangles[3 * static_cast<std::size_t>(star_[k])];
        if (closed_) {
          relax(u, t[0] == u ? t[1] : t[1] == u ? t[2] : t[0], d);
        } else {
          for (int j = 0; j < 3; ++j)
            if (t[j] != u) relax(u, t[j], d);
        }
      }
    }
    std::vector<int32_t> path;
    if (search_[X].stamp != epoch_ || !std::isfinite(search_[X].dist)) return path;
    for (int32_t v = X; v != kNone; v = search_[v].prev) path.push_back(v);
    std::reverse(path.begin(), path.end());
    return path.front() == S ? path : std::vector<int32_t>{};
  }

  // One sliver merge (see mergeSlivers); false, with nothing changed, when it does not fit.
  bool mergeInto(const BaseCell& cell, int32_t C, std::vector<char>& arcDead) {
    const int32_t sA = cell.saddleA, sB = cell.saddleB;
    const int32_t a3 = cell.sideArc[2], a4 = cell.sideArc[3];  // max-sB, sB-min
    if (a3 < 0 || a4 < 0 || arcDead[a3] || arcDead[a4]) return false;
    int32_t bd = kNone, ba = kNone;  // sB's other arcs
    for (std::size_t a = 0; a < o_.arcs.size(); ++a) {
      if (arcDead[a] || o_.arcs[a].saddle != sB || static_cast<int32_t>(a) == a3 || static_cast<int32_t>(a) == a4) continue;
      (o_.arcs[a].kind == ArcKind::Descending ? bd : ba) = static_cast<int32_t>(a);
    }
    if (bd == kNone || ba == kNone) return false;
    BaseArc &arc3 = o_.arcs[a3], &arc4 = o_.arcs[a4], &arcD = o_.arcs[bd], &arcA = o_.arcs[ba];
    if (arcD.extremum == cell.minimum || arcA.extremum == cell.maximum) return false;
    // The four cells at sB: C (the sliver), E1 across max-sB, E3 across sB-min, E2 between the others.
    auto sides = [&](const BaseArc& a, int32_t& l, int32_t& r) {
      const int32_t lt = leftTriangle(a.nodes[0], a.nodes[1]), rt = leftTriangle(a.nodes[1], a.nodes[0]);
      l = lt < 0 ? kNone : o_.cellOfTriangle[lt];
      r = rt < 0 ? kNone : o_.cellOfTriangle[rt];
    };
    int32_t l3, r3, l4, r4, lD, rD, lA, rA;
    sides(arc3, l3, r3);
    sides(arc4, l4, r4);
    sides(arcD, lD, rD);
    sides(arcA, lA, rA);
    const int32_t E1 = l3 == C ? r3 : l3, E3 = l4 == C ? r4 : l4;
    const int32_t E2 = lD == E1 ? rD : lD;
    if (C == kNone || E1 == kNone || E2 == kNone || E3 == kNone) return false;
    if (!((lD == E1 || rD == E1) && (lA == E2 || rA == E2) && (lA == E3 || rA == E3))) return false;
    if (C == E1 || C == E2 || C == E3 || E1 == E2 || E1 == E3 || E2 == E3) return false;
    const std::size_t total = static_cast<std::size_t>(cellSize_[C]) + cellSize_[E1] + cellSize_[E2] + cellSize_[E3];
    // Free sB's arcs into the sliver and the first edges of its other two.
    const std::vector<int32_t> headD{arcD.nodes[0], arcD.nodes[1]}, headA{arcA.nodes[0], arcA.nodes[1]};
    mark(arc3.nodes, -1);
    mark(arc4.nodes, -1);
    mark(headD, -1);
    mark(headA, -1);
    std::vector<int32_t> p1, p2;
    auto undo = [&]() {
      if (!p2.empty()) mark(p2, -1);
      if (!p1.empty()) mark(p1, -1);
      mark(arc3.nodes, +1);
      mark(arc4.nodes, +1);
      mark(headD, +1);
      mark(headA, +1);
      critical_[o_.criticalPoints[sB].node] = sB;
      return false;
    };
    p1 = shortestPath(o_.criticalPoints[sA].node, arcD.nodes[1], Labels{C, E1});
    if (p1.empty()) return undo();
    mark(p1, +1);
    p2 = shortestPath(o_.criticalPoints[sA].node, arcA.nodes[1], Labels{C, E1, E2, E3});
    if (p2.empty()) return undo();
    mark(p2, +1);
    critical_[o_.criticalPoints[sB].node] = kNone;
    // The union must now fall into exactly three quad disks.
    nextEpoch();
    const Labels four{C, E1, E2, E3};
    std::vector<std::vector<int32_t>> parts;
    for (const auto& [u, v] : {std::pair{p1[0], p1[1]}, std::pair{p1[1], p1[0]}, std::pair{p2[0], p2[1]}, std::pair{p2[1], p2[0]}}) {
      std::vector<int32_t> part = component(leftTriangle(u, v), four);
      if (!part.empty()) parts.push_back(std::move(part));
    }
    std::size_t covered = 0;
    for (const auto& part : parts) covered += part.size();
    bool ok = parts.size() == 3 && covered == total;
    for (std::size_t i = 0; ok && i < parts.size(); ++i) ok = quadDisk(disk(parts[i])) != 0;
    if (!ok) return undo();
    const int32_t ids[3] = {E1, E2, E3};
    for (int i = 0; i < 3; ++i) {
      for (int32_t t : parts[i]) o_.cellOfTriangle[t] = ids[i];
      cellSize_[ids[i]] = static_cast<int32_t>(parts[i].size());
      isQuad_[ids[i]] = 1;
    }
    cellSize_[C] = 0;
    isQuad_[C] = 0;
    for (int32_t id : {C, E1, E2, E3}) changed(id, Box::everything(), true);
    std::vector<int32_t> nd(p1);
    nd.insert(nd.end(), arcD.nodes.begin() + 2, arcD.nodes.end());
    arcD.nodes = std::move(nd);
    arcD.saddle = sA;
    std::vector<int32_t> na(p2);
    na.insert(na.end(), arcA.nodes.begin() + 2, arcA.nodes.end());
    arcA.nodes = std::move(na);
    arcA.saddle = sA;
    arcDead[a3] = arcDead[a4] = 1;
    return true;
  }

  struct Attempt {
    int32_t L = kNone, R = kNone;
    uint32_t versionL = 0, versionR = 0, mesh = 0;
    bool optimal = false;  // the search's answer was the arc's path (or its move): a shortest path
  };
  struct CellChange {
    uint32_t version;
    Box box;
    bool gained;  // the cell took triangles (or nodes, by a split) there; false: it only gave some up
  };
  std::vector<std::vector<CellChange>> changes_;  // per cell, since labelCells, oldest first
  std::vector<Attempt> tried_;
  std::vector<uint32_t> cellVersion_;
  uint32_t meshVersion_ = 0;
  OptimizedComplex& o_;
  const WorkOrder& order_;
  std::vector<int32_t> starStart_, star_, arcEdge_, nodeUse_, critical_, scratch_, cellSize_;
  std::vector<char> isQuad_;
  bool closed_ = false;  // no sub-triangle edge without a neighbour
  std::vector<uint32_t> stamp_;
  // A* per node, together (one cache line's visit instead of four): distance so far, the node
  // before it, the search (epoch) that set them, and whether the search may use the node
  // (0 not known yet, 1 yes, -1 no).
  struct SearchNode {
    double dist = 0;
    int32_t prev = kNone;
    uint32_t stamp = 0;
    signed char allowed = 0;
  };
  std::vector<SearchNode> search_;
  uint32_t epoch_ = 0;
  // splitInPlace: whether it may be used, each cell's arcs, a node stamp.
  bool quickMoves_ = true;
  bool reuseSearches_ = true;  // reroute: skip searches that far changes cannot affect
  bool checkEntry_ = true;     // shortestPath: answer at once when X cannot be entered
  // rerouteIn's near-path retries: enabled (after a refinement), and searching in one now.
  bool corridorRetries_ = false, corridorOn_ = false;
  std::vector<uint32_t> corridor_;
  uint32_t corridorEpoch_ = 0;
  bool sidesValid_ = false;
  std::vector<std::vector<int32_t>> cellArcs_;
  std::vector<uint32_t> boundaryStamp_;
  uint32_t boundaryEpoch_ = 0;
  // traceCell scratch: per sub-triangle, per node.
  std::vector<char> inCell_;
  std::vector<int32_t> nodeCount_;
  std::vector<int32_t> nodeLocal_;  // per node, -1: buildCellDisk's shortcut
  // A second thread's copies of the four arrays above that disk() and shape() use, for the
  // cells labelCells and assembleCells check on two threads (sized when first used).
  struct CellScratch {
    std::vector<int32_t> scratch, nodeCount, nodeLocal;
    std::vector<char> inCell;
  } helperScratch_;
  bool keepSaddleOrder_ = true;
};

}  // namespace

Result<OptimizedComplex> optimizeComplex(const MorseSmaleComplex& raw, const SimplifiedComplex& level, const OptimizeOptions& options,
                                         const WorkMesh* work) {
  const Subdivision& sd = raw.subdivision;
  if (level.cellOfTriangle.size() != sd.triangles.size() / 3 || level.arcs.size() != 4 * static_cast<std::size_t>(level.saddles))
    return Error{ErrorCode::InvalidArgument, "the simplified complex does not belong to this Morse-Smale complex"};
  if (options.minExtremumValence < 1 || options.minExtremumValence > 3)
    return Error{ErrorCode::InvalidArgument, "the minimum extremum valence must be 1, 2 or 3, not " + str(options.minExtremumValence)};
  if (options.maxPasses < 1 || options.maxPasses > 1000)
    return Error{ErrorCode::InvalidArgument, "optimize passes must lie in [1, 1000], not " + str(options.maxPasses)};

  // Step 1: critical points and arcs of the level, then valence cleanup.
  Combinatorial c;
  std::vector<int32_t> mine(raw.criticalPoints.size(), kNone);
  for (int32_t r : level.criticalPoints) {
    mine[r] = static_cast<int32_t>(c.cps.size());
    const CriticalPoint& p = raw.criticalPoints[r];
    c.cps.push_back({p.type, p.node, r, p.value, 0});
  }
  c.alive.assign(c.cps.size(), 1);
  for (std::size_t a = 0; a < level.arcs.size(); ++a) {
    const SimplifiedArc& sa = level.arcs[a];
    if (a % 4 == 0) c.saddleOfSlot.push_back(mine[sa.saddle]);
    c.arcs.push_back({sa.kind, mine[sa.saddle], mine[sa.extremum], arcNodes(raw, level, a), 0});
  }
  c.arcAlive.assign(c.arcs.size(), 1);
  const int cleanup = cleanupValence(c, options.minExtremumValence);

  OptimizedComplex out;
  out.stats.cleanupCancellations = cleanup;
  std::vector<int32_t> renumber(c.cps.size(), kNone);
  for (int pass = 0; pass < 3; ++pass)  // minima, saddles, maxima keep their order
    for (std::size_t p = 0; p < c.cps.size(); ++p)
      if (c.alive[p] && static_cast<int>(c.cps[p].type) == pass) {
        renumber[p] = static_cast<int32_t>(out.criticalPoints.size());
        out.criticalPoints.push_back(c.cps[p]);
      }
  for (const BaseCriticalPoint& p : out.criticalPoints) {
    out.minima += p.type == CriticalType::Minimum;
    out.saddles += p.type == CriticalType::Saddle;
    out.maxima += p.type == CriticalType::Maximum;
  }
  if (out.saddles == 0)
    return Error{ErrorCode::Unsupported, "the complex has no saddle left once extrema reached by fewer than 3 arcs are removed (" +
                                             str(level.minima) + " minima, " + str(level.saddles) + " saddles, " + str(level.maxima) +
                                             " maxima before): it has no quadrilateral cells; choose a higher eigenfield or a smaller persistence"};
  // Arcs in the order of the surviving saddles (4 each).
  for (int32_t s = out.minima; s < out.minima + out.saddles; ++s) {
    std::size_t slot = 0;
    while (renumber[c.saddleOfSlot[slot]] != s) ++slot;
    for (int k = 0; k < 4; ++k) {
      BaseArc a = c.arcs[4 * slot + k];
      a.saddle = s;
      a.extremum = renumber[a.extremum];
      out.arcs.push_back(std::move(a));
    }
  }
  for (BaseArc& a : out.arcs) {
    if (a.extremum == kNone) return Error{ErrorCode::Internal, "check failed: an arc ends at a cancelled extremum"};
    ++out.criticalPoints[a.extremum].valence;
  }
  for (int32_t s = out.minima; s < out.minima + out.saddles; ++s) out.criticalPoints[s].valence = 4;
  for (const BaseCriticalPoint& p : out.criticalPoints)
    if (p.type != CriticalType::Saddle && p.valence < options.minExtremumValence)
      return Error{ErrorCode::Unsupported, std::string("the ") + criticalTypeName(p.type) + " at subdivision node " + str(p.node) +
                                               " is reached by " + str(p.valence) +
                                               " arcs and cannot be cancelled (both arcs come from one saddle); it would be a vertex of valence " +
                                               str(p.valence)};

  // The work mesh: the subdivision with adjacency in local edge order, renumbered for locality
  // (WorkOrder), in arrays with the room the Optimizer keeps for splits (reserved first:
  // reserving after would copy them again).
  const std::size_t tris = sd.triangles.size() / 3;
  out.positions.reserve(3 * Optimizer::roomForNodes(sd.positions.size() / 3));
  out.triangles.reserve(3 * Optimizer::roomForTriangles(tris));
  out.adjacency.reserve(3 * Optimizer::roomForTriangles(tris));
  out.meshFaces = sd.faceCount;
  // A prepared work mesh of this subdivision is copied; otherwise it is built here.
  if (work && !matches(*work, sd, options.localityOrder)) work = nullptr;
  std::optional<WorkOrder> ownOrder;
  if (work) {
    out.positions.assign(work->mesh.positions.begin(), work->mesh.positions.end());
    out.triangles.assign(work->mesh.triangles.begin(), work->mesh.triangles.end());
    out.adjacency.assign(work->mesh.adjacency.begin(), work->mesh.adjacency.end());
  } else {
    ownOrder.emplace(sd, options.localityOrder);
    ownOrder->build(sd, out, [&](int32_t sub, int j) { return detail::workNeighbour(sd, sub, j); });
  }
  const WorkOrder& order = work ? work->order : *ownOrder;
  out.stats.preparedWorkMesh = work != nullptr;
  order.toWork(out);
  Optimizer opt(out, order, work, options.quickMoves, options.reuseSearches, options.checkEntry);
  opt.keepSaddleOrder(options.keepSaddleOrder);
  if (auto st = opt.labelCells(); !st) return st.error();
  out.stats.splitEdges += opt.splitBridges();
  for (BaseArc& a : out.arcs) out.stats.lengthBefore += opt.length(a.nodes);
  // Copies of the arcs for OptimizeSnapshots; nothing below depends on them.
  auto snapshot = [&](std::vector<BaseArc>& into) {
    if (!options.keepSnapshots) return;
    into = out.arcs;
    for (BaseArc& a : into) a.length = opt.length(a.nodes);
  };
  out.snapshots.kept = options.keepSnapshots;
  snapshot(out.snapshots.beforeRerouting);
  double total = out.stats.lengthBefore;
  const int passes = options.straighten ? options.maxPasses : 1;
  // Rerouting passes (every arc, or only those sharing nodes), until no arc shares a node and
  // the total length stops falling, or `passes` of them.
  // After a refinement (OptimizeOptions::sharedArcsFirst), each pass reroutes the arcs that
  // still share nodes before the others: the room the refinement made goes to them first.
  bool refined = false;
  std::vector<char> rerouted;
  // `also`: per arc, whether it is rerouted too when not everyArc (arcs sharing a node always are).
  auto runPasses = [&](bool everyArc, const std::vector<char>* also = nullptr) {
    for (int pass = 0; pass < passes; ++pass) {
      ++out.stats.passes;
      rerouted.assign(out.arcs.size(), 0);
      bool moved = false;
      if (refined && options.sharedArcsFirst)
        for (std::size_t a = 0; a < out.arcs.size(); ++a)
          if (opt.sharedNode(out.arcs[a]) != kNone) moved = opt.reroute(a) || moved, rerouted[a] = 1;
      // (A move takes only free nodes, so an arc not sharing one above does not share one now.)
      for (std::size_t a = 0; a < out.arcs.size(); ++a)
        if (!rerouted[a] && (everyArc || (also && (*also)[a]) || opt.sharedNode(out.arcs[a]) != kNone)) moved = opt.reroute(a) || moved;
      // A pass that moved no arc left every path and label as it found them: the next would
      // search the same graphs and refuse the same moves.
      if (!moved) break;
      double now = 0;
      bool shared = false;
      for (BaseArc& a : out.arcs) {
        now += opt.length(a.nodes);
        shared = shared || opt.sharedNode(a) != kNone;
      }
      const bool converged = total - now <= 1e-4 * total;
      total = now;
      if (!shared && converged) break;
    }
  };
  for (int round = 0; round <= kRefineRounds; ++round) {
    runPasses(options.straighten);
    // Arcs still sharing nodes: no room between them at this resolution. Split the bridges
    // of the strips between arcs and refine around the crowded extrema, then try again.
    std::vector<int32_t> refine;
    // Bridges are split only where those arcs will search (their regions, the length taken
    // kCrowdedSlack times): split elsewhere, a bridge makes room no arc lacks, and every arc
    // whose search could reach a split searches again (bunny00, field 110: 458 splits for 2
    // crowded extrema, 259 searches of 0.04 s; OptimizeOptions::splitBridgesEverywhere).
    std::vector<SearchRegion> crowded;
    for (const BaseArc& a : out.arcs)
      if (opt.sharedNode(a) != kNone) {
        refine.push_back(a.nodes.back());
        crowded.push_back(opt.searchRegion(a, kCrowdedSlack));
      }
    if (refine.empty() || round == kRefineRounds) break;
    std::sort(refine.begin(), refine.end(), [&](int32_t a, int32_t b) { return order.original(a) < order.original(b); });
    refine.erase(std::unique(refine.begin(), refine.end()), refine.end());
    for (std::size_t i = 0; i < refine.size(); ++i) opt.refineAround(refine[i], i + 1 < refine.size());  // the last one's stars: below
    out.stats.splitEdges += opt.splitBridges(true, options.splitBridgesEverywhere ? nullptr : &crowded);
    out.stats.refinedNodes += static_cast<int>(refine.size());
    refined = true;
    if (options.corridorRetries) opt.enableCorridorRetries();
  }
  // Sliver merging, once the complex is valid; then the merged arcs are straightened.
  bool assembled = false;  // out.cells match the arcs (no merge since they were assembled)
  if (options.sliverRatio > 0 && opt.assembleCells()) {
    assembled = true;
    out.stats.mergedSlivers =
        opt.mergeSlivers(options.sliverRatio, out.stats.smallestSliverRatio, options.keepSnapshots ? &out.snapshots.mergedAway : nullptr);
    snapshot(out.snapshots.afterMerging);
    if (out.stats.mergedSlivers > 0) {
      assembled = false;
      if (auto st = options.relabelAfterMerging ? opt.labelCells() : opt.renumberCells(); !st) return st.error();
      // The merged saddles' arcs (new paths through the slivers) are straightened; the others
      // were straight already and keep their paths unless one shares a node.
      std::vector<char> merged(out.arcs.size(), 0);
      for (std::size_t a = 0; a < out.arcs.size(); ++a)
        merged[a] = out.criticalPoints[static_cast<std::size_t>(out.arcs[a].saddle)].valence > 4;
      runPasses(options.straightenAllAfterMerging, &merged);
    }
  } else {
    snapshot(out.snapshots.afterMerging);
  }
  // Arc a still shares node n: name the arc or critical point it shares it with and where they run.
  auto separationError = [&](std::size_t a, int32_t n) {
    const BaseArc& arc = out.arcs[a];
    auto extremum = [&](const BaseArc& x) {
      const BaseCriticalPoint& e = out.criticalPoints[static_cast<std::size_t>(x.extremum)];
      return "the " + pointAt(e, order) + ", reached by " + str(e.valence) + " arcs";
    };
    std::size_t other = out.arcs.size();
    for (std::size_t b = 0; b < out.arcs.size() && other == out.arcs.size(); ++b)
      if (b != a && std::find(out.arcs[b].nodes.begin() + 1, out.arcs[b].nodes.end() - 1, n) != out.arcs[b].nodes.end() - 1) other = b;
    std::string from, why;
    if (other == out.arcs.size()) {
      from = "a critical point";
      why = "it runs through it on its way to " + extremum(arc);
    } else {
      from = "arc " + str(static_cast<long>(other));
      why = out.arcs[other].extremum == arc.extremum ? "both run into " + extremum(arc)
                                                       : "one runs into " + extremum(arc) + ", the other into " + extremum(out.arcs[other]);
    }
    return Error{ErrorCode::Unsupported, "arc " + str(static_cast<long>(a)) + " cannot be separated from " + from + " at subdivision node " +
                                             str(order.original(n)) + " (" + why +
                                             "): the optimizer found no room between them there for this many cells; choose another field or a larger persistence"};
  };
  for (std::size_t a = 0; a < out.arcs.size(); ++a) {
    BaseArc& arc = out.arcs[a];
    arc.length = opt.length(arc.nodes);
    out.stats.lengthAfter += arc.length;
    if (const int32_t n = opt.sharedNode(arc); n != kNone) return separationError(a, n);
  }
  if (!assembled)
    if (auto st = opt.assembleCells(); !st) return st.error();
  out.arcEdge = opt.arcEdges();
  order.restore(out);
  return out;
}

}  // namespace eigenquad
