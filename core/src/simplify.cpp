#include "eigenquad/simplify.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <queue>
#include <string>

#include "detail/large_array.hpp"
#include "detail/union_find.hpp"

namespace eigenquad {
namespace {

constexpr int32_t kNone = -1;

// Sector q of a saddle lies between its descending arc kSectorDown[q] and its ascending arc
// kSectorUp[q]: C1 = (D0,U0), C2 = (D1,U0), C3 = (D1,U1), C4 = (D0,U1), the cyclic order.
constexpr int kSectorDown[4] = {0, 1, 1, 0};
constexpr int kSectorUp[4] = {0, 0, 1, 1};

// The four sub-triangles at the node of raw saddle `i` (0-based among the saddles), in sector
// order. The arcs of a saddle leave its edge midpoint along the four sub-edges there (two to
// the edge's endpoints, two to the centres of its two triangles), so each sub-triangle at the
// midpoint is bounded by one descending and one ascending first step. False if not found.
bool sectorTriangles(const MorseSmaleComplex& raw, int32_t i, int32_t out[4]) {
  const Subdivision& sd = raw.subdivision;
  const int32_t faceNode0 = sd.vertexCount + sd.edgeCount;
  const int32_t mid = raw.criticalPoints[raw.minima + i].node;
  const Arc* arcs = &raw.arcs[4 * static_cast<std::size_t>(i)];
  for (int q = 0; q < 4; ++q) {
    out[q] = kNone;
    const Arc& down = arcs[kSectorDown[q]];
    const Arc& up = arcs[2 + kSectorUp[q]];
    if (down.nodes.size() < 2 || up.nodes.size() < 2) return false;
    const int32_t x = down.nodes[1], f = up.nodes[1] - faceNode0;
    if (f < 0 || f >= sd.faceCount) return false;
    for (int32_t t = 6 * f; t < 6 * f + 6; ++t) {
      const int32_t* n = &sd.triangles[3 * static_cast<std::size_t>(t)];
      const bool hasMid = n[0] == mid || n[1] == mid || n[2] == mid;
      const bool hasX = n[0] == x || n[1] == x || n[2] == x;
      if (hasMid && hasX) out[q] = t;
    }
    if (out[q] == kNone) return false;
  }
  return true;
}

// The combinatorial state of a complex under cancellations: the current end of every raw arc
// slot (4 per raw saddle) and, per extremum, a doubly linked list of the slots ending there,
// so that a cancellation moves a whole list to the survivor in O(1) after rerouting it.
class Replay {
 public:
  Replay(const std::vector<int32_t>& arcExtremum, int minima, int saddles, int maxima)
      : minima_(minima), saddles_(saddles), end_(arcExtremum), next_(arcExtremum.size(), kNone),
        prev_(arcExtremum.size(), kNone), head_(minima + saddles + maxima, kNone), tail_(head_.size(), kNone),
        successor_(head_.size(), kNone), alive_(head_.size(), 1), liveMinima_(minima), liveSaddles_(saddles),
        liveMaxima_(maxima) {
    for (std::size_t slot = 0; slot < end_.size(); ++slot) pushBack(end_[slot], static_cast<int32_t>(slot));
  }

  int32_t end(int32_t slot) const { return end_[slot]; }
  bool alive(int32_t p) const { return alive_[p] != 0; }
  int liveMinima() const { return liveMinima_; }
  int liveSaddles() const { return liveSaddles_; }
  int liveMaxima() const { return liveMaxima_; }
  int32_t firstSlot(int32_t saddle) const { return 4 * (saddle - minima_); }
  bool isSaddle(int32_t p) const { return p >= minima_ && p < minima_ + saddles_; }
  bool isMinimum(int32_t p) const { return p >= 0 && p < minima_; }
  bool isMaximum(int32_t p) const { return p >= minima_ + saddles_ && p < static_cast<int32_t>(head_.size()); }

  // The surviving extremum that a cancelled one was merged into (transitively).
  int32_t current(int32_t x) {
    int32_t r = x;
    while (!alive_[r]) r = successor_[r];
    while (!alive_[x]) {  // path compression
      const int32_t n = successor_[x];
      successor_[x] = r;
      x = n;
    }
    return r;
  }

  // Whether (saddle, extremum, survivor, type) is a legal cancellation right now.
  bool applies(const Cancellation& c) const {
    const bool toMin = c.type == CriticalType::Minimum;
    if (!isSaddle(c.saddle) || !alive(c.saddle)) return false;
    if (toMin ? !(isMinimum(c.extremum) && isMinimum(c.survivor)) : !(isMaximum(c.extremum) && isMaximum(c.survivor))) return false;
    if (!alive(c.extremum) || !alive(c.survivor) || c.extremum == c.survivor) return false;
    const int32_t base = firstSlot(c.saddle) + (toMin ? 0 : 2);
    const int32_t a = end_[base], b = end_[base + 1];
    return (a == c.extremum && b == c.survivor) || (a == c.survivor && b == c.extremum);
  }

  // Applies a legal cancellation. onReroute(slot) is called for every other arc that ended at
  // the cancelled extremum, after its end has moved to the survivor.
  template <class F>
  void cancel(const Cancellation& c, F&& onReroute) {
    for (int a = 0; a < 4; ++a) unlink(firstSlot(c.saddle) + a);
    for (int32_t slot = head_[c.extremum]; slot != kNone; slot = next_[slot]) {
      end_[slot] = c.survivor;
      onReroute(slot);
    }
    splice(c.extremum, c.survivor);
    alive_[c.saddle] = alive_[c.extremum] = 0;
    successor_[c.extremum] = c.survivor;
    --liveSaddles_;
    if (c.type == CriticalType::Minimum) --liveMinima_;
    else --liveMaxima_;
  }

 private:
  void pushBack(int32_t x, int32_t slot) {
    prev_[slot] = tail_[x];
    next_[slot] = kNone;
    if (tail_[x] == kNone) head_[x] = slot;
    else next_[tail_[x]] = slot;
    tail_[x] = slot;
  }
  void unlink(int32_t slot) {
    const int32_t x = end_[slot];
    if (prev_[slot] == kNone) head_[x] = next_[slot];
    else next_[prev_[slot]] = next_[slot];
    if (next_[slot] == kNone) tail_[x] = prev_[slot];
    else prev_[next_[slot]] = prev_[slot];
    prev_[slot] = next_[slot] = kNone;
  }
  void splice(int32_t from, int32_t to) {
    if (head_[from] == kNone) return;
    if (tail_[to] == kNone) head_[to] = head_[from];
    else {
      next_[tail_[to]] = head_[from];
      prev_[head_[from]] = tail_[to];
    }
    tail_[to] = tail_[from];
    head_[from] = tail_[from] = kNone;
  }

  int minima_, saddles_;
  std::vector<int32_t> end_, next_, prev_, head_, tail_, successor_;
  std::vector<char> alive_;
  int liveMinima_, liveSaddles_, liveMaxima_;
};

// Appends `segs` (walked backwards and flipped when `reverse`) to `out`, cancelling a segment
// against its own reverse at the junction (free reduction), so arcs do not grow by detours.
// Never pops below `floor` (the start of the word being built).
void appendSegments(std::vector<ArcSegment>& out, std::size_t floor, const ArcSegment* segs, std::size_t n, bool reverse) {
  for (std::size_t i = 0; i < n; ++i) {
    ArcSegment s = reverse ? segs[n - 1 - i] : segs[i];
    if (reverse) s.reversed = !s.reversed;
    if (out.size() > floor && out.back().rawArc == s.rawArc && out.back().reversed != s.reversed) out.pop_back();
    else out.push_back(s);
  }
}

// Per arc slot, the cancellations that rerouted it, in order: flat singly linked lists.
class RerouteLog {
 public:
  RerouteLog(std::size_t slots, std::size_t events) : head_(slots, kNone), tail_(slots, kNone) {
    step_.reserve(events);
    next_.reserve(events);
  }
  void add(int32_t slot, int32_t k) {
    const auto e = static_cast<int32_t>(step_.size());
    step_.push_back(k);
    next_.push_back(kNone);
    if (tail_[slot] == kNone) head_[slot] = e;
    else next_[tail_[slot]] = e;
    tail_[slot] = e;
  }
  // Appends the geometry of `slot` to `out`: its own raw arc, then the detour of every
  // cancellation that rerouted it, reduced. The first segment never cancels (only a dead
  // saddle's raw arcs appear reversed in detours), so words of different arcs stay apart.
  void appendGeometry(std::vector<ArcSegment>& out, int32_t slot, const PersistenceHierarchy& h) const {
    const std::size_t floor = out.size();
    out.push_back({slot, false});
    for (int32_t e = head_[slot]; e != kNone; e = next_[e]) {
      const int32_t k = step_[e];
      appendSegments(out, floor + 1, h.pathSegments.data() + h.pathStart[k],
                     static_cast<std::size_t>(h.pathStart[k + 1] - h.pathStart[k]), false);
    }
  }

 private:
  std::vector<int32_t> head_, tail_, step_, next_;
};

std::string str(long v) { return std::to_string(v); }

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Disjoint sets on int32 for the replay (raw cell counts fit; no size array needed at this size).
struct SmallUnionFind {
  std::vector<int32_t> parent;
  explicit SmallUnionFind(std::size_t n) : parent(n) {
    for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<int32_t>(i);
  }
  int32_t find(int32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  // The smaller root wins, so labels follow the raw cell order without extra work.
  void unite(int32_t a, int32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) parent[b] = a;
    else parent[a] = b;
  }
};

}  // namespace

Result<PersistenceHierarchy> buildPersistenceHierarchy(const MorseSmaleComplex& raw) {
  auto bad = [](const std::string& what) { return Error{ErrorCode::InvalidArgument, "the Morse-Smale complex is inconsistent: " + what}; };
  const int nMin = raw.minima, nSad = raw.saddles, nMax = raw.maxima;
  const int32_t total = nMin + nSad + nMax;
  if (nMin < 0 || nSad < 0 || nMax < 0 || raw.criticalPoints.size() != static_cast<std::size_t>(total))
    return bad("it lists " + str(static_cast<long>(raw.criticalPoints.size())) + " critical points but counts " + str(nMin) +
               " minima, " + str(nSad) + " saddles and " + str(nMax) + " maxima");
  for (int32_t p = 0; p < total; ++p) {
    const CriticalType want = p < nMin ? CriticalType::Minimum : p < nMin + nSad ? CriticalType::Saddle : CriticalType::Maximum;
    if (raw.criticalPoints[p].type != want) return bad("critical point " + str(p) + " is out of the minima, saddles, maxima order");
  }
  if (raw.arcs.size() != 4 * static_cast<std::size_t>(nSad)) return bad("it has " + str(static_cast<long>(raw.arcs.size())) + " arcs for " + str(nSad) + " saddles");
  for (std::size_t a = 0; a < raw.arcs.size(); ++a) {
    const Arc& arc = raw.arcs[a];
    const int slot = static_cast<int>(a % 4);
    const bool down = slot < 2;
    const int32_t x = arc.extremum;
    const bool typeOk = down ? (x >= 0 && x < nMin) : (x >= nMin + nSad && x < total);
    if (arc.saddle != nMin + static_cast<int32_t>(a / 4) || arc.kind != (down ? ArcKind::Descending : ArcKind::Ascending) || !typeOk)
      return bad("arc " + str(static_cast<long>(a)) + " does not join its saddle to an extremum of the right type");
  }
  const std::size_t subCount = raw.subdivision.triangles.size() / 3;
  if (raw.cellOfTriangle.size() != subCount || subCount != 6 * static_cast<std::size_t>(raw.subdivision.faceCount))
    return bad("the cell labels do not cover the 6 sub-triangles of every mesh triangle");
  if (nSad > 0 && raw.cells.size() != 2 * static_cast<std::size_t>(nSad)) return bad("it has " + str(static_cast<long>(raw.cells.size())) + " cells for " + str(nSad) + " saddles");
  for (int32_t label : raw.cellOfTriangle)
    if (label < (nSad > 0 ? 0 : kNone) || label >= static_cast<int32_t>(raw.cells.size()))
      return bad("a sub-triangle has cell label " + str(label) + " with " + str(static_cast<long>(raw.cells.size())) + " cells");
  const double range = raw.valueMax - raw.valueMin;
  if (!(range > 0) || !std::isfinite(range)) return bad("its value range is empty");

  PersistenceHierarchy h;
  h.rawMinima = nMin;
  h.rawSaddles = nSad;
  h.rawMaxima = nMax;
  h.eulerCharacteristic = raw.eulerCharacteristic;
  h.arcExtremum.resize(raw.arcs.size());
  for (std::size_t a = 0; a < raw.arcs.size(); ++a) h.arcExtremum[a] = raw.arcs[a].extremum;
  h.rawCells = raw.cells;
  detail::reserveLarge(h.cellOfTriangle, raw.cellOfTriangle.size());
  h.cellOfTriangle.assign(raw.cellOfTriangle.begin(), raw.cellOfTriangle.end());
  h.sectorCells.resize(4 * static_cast<std::size_t>(nSad));
  for (int32_t i = 0; i < nSad; ++i) {
    int32_t tris[4];
    if (!sectorTriangles(raw, i, tris)) return bad("saddle " + str(nMin + i) + " does not have its four arcs around its node");
    for (int q = 0; q < 4; ++q) h.sectorCells[4 * i + q] = raw.cellOfTriangle[tris[q]];
  }

  // SoS order of extrema of one type: by value, then vertex, then index.
  const auto& cp = raw.criticalPoints;
  auto higher = [&](int32_t a, int32_t b) {
    if (cp[a].value != cp[b].value) return cp[a].value > cp[b].value;
    if (cp[a].vertex != cp[b].vertex) return cp[a].vertex > cp[b].vertex;
    return a > b;
  };
  struct Candidate {
    double persistence;
    int32_t saddle;
    int8_t direction;  // 0: with a minimum, 1: with a maximum
    int32_t version;
  };
  auto later = [](const Candidate& a, const Candidate& b) {  // priority_queue puts the "largest" on top
    if (a.persistence != b.persistence) return a.persistence > b.persistence;
    if (a.saddle != b.saddle) return a.saddle > b.saddle;
    return a.direction > b.direction;
  };
  std::priority_queue<Candidate, std::vector<Candidate>, decltype(later)> queue(later);
  std::vector<int32_t> version(2 * static_cast<std::size_t>(nSad), 0);
  Replay state(h.arcExtremum, nMin, nSad, nMax);

  // The extremum saddle s would cancel with in `direction`, or kNone (a strangulation).
  auto partner = [&](int32_t s, int direction, int32_t& survivor) {
    const int32_t base = state.firstSlot(s) + 2 * direction;
    const int32_t a = state.end(base), b = state.end(base + 1);
    if (a == b) return kNone;
    const bool aCancels = direction == 0 ? higher(a, b) : higher(b, a);
    survivor = aCancels ? b : a;
    return aCancels ? a : b;
  };
  auto push = [&](int32_t s, int direction) {
    int32_t survivor = kNone;
    const int32_t x = partner(s, direction, survivor);
    if (x == kNone) return;
    const double p = std::abs(cp[s].value - cp[x].value) / range;
    queue.push({p, s, static_cast<int8_t>(direction), version[2 * (s - nMin) + direction]});
  };
  for (int32_t s = nMin; s < nMin + nSad; ++s) {
    push(s, 0);
    push(s, 1);
  }

  std::vector<int32_t> touched;
  std::vector<char> isTouched(nSad, 0);
  RerouteLog log(h.arcExtremum.size(), 4 * h.arcExtremum.size());
  std::vector<ArcSegment> toXGeometry, toYGeometry;
  h.pathStart.assign(1, 0);
  double running = 0;
  while (!queue.empty()) {
    const Candidate top = queue.top();
    queue.pop();
    if (!state.alive(top.saddle) || top.version != version[2 * (top.saddle - nMin) + top.direction]) continue;
    Cancellation c;
    c.saddle = top.saddle;
    c.extremum = partner(top.saddle, top.direction, c.survivor);
    c.type = top.direction == 0 ? CriticalType::Minimum : CriticalType::Maximum;
    // Unreachable by legality (two different extrema are needed), kept as the stated guard.
    if (c.extremum == kNone || (top.direction == 0 ? state.liveMinima() : state.liveMaxima()) < 2) continue;
    c.persistence = top.persistence;
    running = std::max(running, c.persistence);
    c.effectivePersistence = running;
    // The detour: reverse(s -> x) + (s -> x'), from the two arcs' current geometry.
    const int32_t base = state.firstSlot(c.saddle) + 2 * top.direction;
    const int32_t toX = state.end(base) == c.extremum ? base : base + 1, toY = toX == base ? base + 1 : base;
    toXGeometry.clear();
    toYGeometry.clear();
    log.appendGeometry(toXGeometry, toX, h);
    log.appendGeometry(toYGeometry, toY, h);
    const std::size_t pathBegin = h.pathSegments.size();
    appendSegments(h.pathSegments, pathBegin, toXGeometry.data(), toXGeometry.size(), true);
    appendSegments(h.pathSegments, pathBegin, toYGeometry.data(), toYGeometry.size(), false);
    h.pathStart.push_back(static_cast<int32_t>(h.pathSegments.size()));
    const auto k = static_cast<int32_t>(h.cancellations.size());
    int32_t rerouted = 0;
    touched.clear();
    state.cancel(c, [&](int32_t slot) {
      log.add(slot, k);
      ++rerouted;
      const int32_t t = slot / 4;
      if (!isTouched[t]) {
        isTouched[t] = 1;
        touched.push_back(t);
      }
    });
    c.rerouted = rerouted;
    h.cancellations.push_back(c);
    // Only the rerouted saddles' candidates in this direction changed; stale entries die by version.
    for (int32_t t : touched) {
      isTouched[t] = 0;
      ++version[2 * t + top.direction];
      push(nMin + t, top.direction);
    }
  }
  return h;
}

std::size_t cellsAtLevel(const PersistenceHierarchy& h, std::size_t steps) {
  steps = std::min(steps, h.cancellations.size());
  return 2 * (static_cast<std::size_t>(h.rawSaddles) - steps);
}

Result<SimplifiedComplex> complexAtLevel(const PersistenceHierarchy& h, std::size_t steps) {
  if (steps > h.cancellations.size())
    return Error{ErrorCode::InvalidArgument, "level " + std::to_string(steps) + " does not exist: the hierarchy has " +
                                                 std::to_string(h.cancellations.size()) + " cancellations"};
  const int nMin = h.rawMinima, nSad = h.rawSaddles, nMax = h.rawMaxima;
  if (h.arcExtremum.size() != 4 * static_cast<std::size_t>(nSad) || h.sectorCells.size() != h.arcExtremum.size() ||
      h.pathStart.size() != h.cancellations.size() + 1 || static_cast<std::size_t>(h.pathStart.back()) != h.pathSegments.size())
    return Error{ErrorCode::InvalidArgument, "the persistence hierarchy is incomplete (it was not made by buildPersistenceHierarchy)"};
  Replay state(h.arcExtremum, nMin, nSad, nMax);
  std::size_t events = 0;
  for (std::size_t i = 0; i < steps; ++i) events += static_cast<std::size_t>(std::max(0, h.cancellations[i].rerouted));
  RerouteLog log(h.arcExtremum.size(), events);
  SmallUnionFind cells(h.rawCells.size());
  for (std::size_t i = 0; i < steps; ++i) {
    const Cancellation& c = h.cancellations[i];
    if (!state.applies(c))
      return Error{ErrorCode::Internal, "check failed: cancellation " + std::to_string(i) + " does not apply to the complex before it"};
    state.cancel(c, [&](int32_t slot) { log.add(slot, static_cast<int32_t>(i)); });
    // The vanishing arcs are the ascending ones (with a minimum) or the descending ones.
    const int32_t* sector = &h.sectorCells[4 * static_cast<std::size_t>(c.saddle - nMin)];
    if (c.type == CriticalType::Minimum) {
      cells.unite(sector[0], sector[1]);  // across U0
      cells.unite(sector[3], sector[2]);  // across U1
    } else {
      cells.unite(sector[0], sector[3]);  // across D0
      cells.unite(sector[1], sector[2]);  // across D1
    }
  }

  SimplifiedComplex out;
  out.steps = steps;
  out.minima = state.liveMinima();
  out.saddles = state.liveSaddles();
  out.maxima = state.liveMaxima();
  out.eulerCharacteristic = h.eulerCharacteristic;
  const int32_t total = nMin + nSad + nMax;
  out.criticalPoints.reserve(static_cast<std::size_t>(out.minima + out.saddles + out.maxima));
  for (int32_t p = 0; p < total; ++p)
    if (state.alive(p)) out.criticalPoints.push_back(p);
  out.arcs.reserve(4 * static_cast<std::size_t>(out.saddles));
  for (int32_t s = nMin; s < nMin + nSad; ++s) {
    if (!state.alive(s)) continue;
    for (int a = 0; a < 4; ++a) {
      const int32_t slot = state.firstSlot(s) + a;
      const auto first = static_cast<int32_t>(out.segments.size());
      log.appendGeometry(out.segments, slot, h);
      out.arcs.push_back({a < 2 ? ArcKind::Descending : ArcKind::Ascending, s, state.end(slot), first,
                          static_cast<int32_t>(out.segments.size()) - first});
    }
  }

  const std::size_t subCount = h.cellOfTriangle.size();
  if (out.saddles == 0) {  // one minimum and one maximum on a sphere: no cells
    detail::assignLarge(out.cellOfTriangle, subCount, kNone);
    return out;
  }
  const int32_t rawCellCount = static_cast<int32_t>(h.rawCells.size());
  std::vector<int32_t> labelOfRaw(rawCellCount, kNone);
  for (int32_t rc = 0; rc < rawCellCount; ++rc) {
    const int32_t root = cells.find(rc);  // roots are the smallest member: seen first
    if (root == rc) {
      labelOfRaw[rc] = static_cast<int32_t>(out.cells.size());
      const Cell& r = h.rawCells[rc];
      out.cells.push_back(Cell{state.current(r.minimum), state.current(r.maximum), {kNone, kNone}, 0});
    } else {
      labelOfRaw[rc] = labelOfRaw[root];
    }
    out.cells[labelOfRaw[rc]].triangles += h.rawCells[rc].triangles;
  }
  if (out.cells.size() != 2 * static_cast<std::size_t>(out.saddles))
    return Error{ErrorCode::Internal, "check failed: level " + std::to_string(steps) + " has " + std::to_string(out.cells.size()) +
                                          " cells for " + std::to_string(out.saddles) + " saddles"};
  for (int32_t s = nMin; s < nMin + nSad; ++s) {
    if (!state.alive(s)) continue;
    for (int q = 0; q < 4; ++q) {
      Cell& cell = out.cells[labelOfRaw[h.sectorCells[4 * static_cast<std::size_t>(s - nMin) + q]]];
      int32_t* slot = cell.saddles[0] == kNone ? &cell.saddles[0] : cell.saddles[1] == kNone ? &cell.saddles[1] : nullptr;
      if (!slot)
        return Error{ErrorCode::Internal, "check failed: a cell of level " + std::to_string(steps) + " has more than two saddle corners"};
      *slot = s;
    }
  }
  for (const Cell& cell : out.cells)
    if (cell.saddles[1] == kNone)
      return Error{ErrorCode::Internal, "check failed: a cell of level " + std::to_string(steps) + " has fewer than two saddle corners"};
  // The hot loop: 6F labels through a table.
  detail::assignLarge(out.cellOfTriangle, subCount);
  const int32_t* in = h.cellOfTriangle.data();
  int32_t* dst = out.cellOfTriangle.data();
  const int32_t* table = labelOfRaw.data();
  for (std::size_t i = 0; i < subCount; ++i) dst[i] = table[in[i]];
  return out;
}

std::vector<int32_t> arcNodes(const MorseSmaleComplex& raw, const SimplifiedComplex& c, std::size_t arc) {
  std::vector<int32_t> out;
  if (arc >= c.arcs.size()) return out;
  const SimplifiedArc& a = c.arcs[arc];
  auto push = [&](int32_t n) {
    if (!out.empty() && out.back() == n) return;                        // the junction of two segments
    if (out.size() >= 2 && out[out.size() - 2] == n) out.pop_back();    // back-tracking along a shared tail
    else out.push_back(n);
  };
  for (int32_t k = 0; k < a.segmentCount; ++k) {
    const ArcSegment& s = c.segments[static_cast<std::size_t>(a.firstSegment + k)];
    const std::vector<int32_t>& nodes = raw.arcs[s.rawArc].nodes;
    if (s.reversed)
      for (auto it = nodes.rbegin(); it != nodes.rend(); ++it) push(*it);
    else
      for (int32_t n : nodes) push(n);
  }
  return out;
}

Result<LevelChoice> stepsForPersistence(const PersistenceHierarchy& h, double p) {
  if (!(p >= 0 && p <= 1))
    return Error{ErrorCode::InvalidArgument, "the persistence threshold is a fraction of the field's range and must lie in [0, 1], not " + number(p)};
  const auto& cs = h.cancellations;
  const auto it = std::upper_bound(cs.begin(), cs.end(), p, [](double v, const Cancellation& c) { return v < c.effectivePersistence; });
  LevelChoice choice;
  choice.steps = static_cast<std::size_t>(it - cs.begin());
  choice.threshold = p;
  choice.smallestRemaining = it == cs.end() ? 1.0 : it->effectivePersistence;
  return choice;
}

namespace {
LevelChoice choiceAt(const PersistenceHierarchy& h, std::size_t steps) {
  LevelChoice c;
  c.steps = steps;
  c.threshold = steps == 0 ? 0.0 : h.cancellations[steps - 1].effectivePersistence;
  c.smallestRemaining = steps < h.cancellations.size() ? h.cancellations[steps].effectivePersistence : 1.0;
  return c;
}
}  // namespace

Result<LevelChoice> stepsForCells(const PersistenceHierarchy& h, long cells) {
  if (cells < 0) return Error{ErrorCode::InvalidArgument, "the number of cells must be >= 0, not " + std::to_string(cells)};
  // cells(k) = 2 (S - k): the fewest k with 2 (S - k) <= cells.
  const long want = static_cast<long>(h.rawSaddles) - cells / 2;
  const std::size_t steps = std::min(h.cancellations.size(), static_cast<std::size_t>(std::max(0L, want)));
  return choiceAt(h, steps);
}

LevelChoice autoSteps(const PersistenceHierarchy& h) {
  const std::size_t K = h.cancellations.size();
  auto logP = [&](std::size_t k) {  // k in 1..K+1, p_{K+1} = 1
    const double p = k <= K ? h.cancellations[k - 1].effectivePersistence : 1.0;
    return std::log10(std::max(p, 1e-12));
  };
  std::size_t best = 0;
  double bestGap = -1;
  for (std::size_t k = 1; k <= K; ++k) {
    const double gap = logP(k + 1) - logP(k);
    if (gap > bestGap) {
      bestGap = gap;
      best = k;
    }
  }
  return choiceAt(h, bestGap >= kAutoMinGapDecades ? best : 0);
}

Status validateSimplified(const SimplifiedComplex& c, const MorseSmaleComplex& raw) {
  auto fail = [](const std::string& what) { return Status{ErrorCode::Internal, "check failed: " + what}; };
  const int32_t total = static_cast<int32_t>(raw.criticalPoints.size());
  if (c.minima - c.saddles + c.maxima != raw.eulerCharacteristic || c.eulerCharacteristic != raw.eulerCharacteristic)
    return fail("Morse relation #min - #saddles + #max = chi (" + str(c.minima) + " - " + str(c.saddles) + " + " + str(c.maxima) +
                " != " + str(raw.eulerCharacteristic) + ")");
  if (c.minima < 1 || c.maxima < 1) return fail("at least one minimum and one maximum survive");
  // Survivors: ascending raw indices whose types add up to the counts.
  std::vector<char> alive(total, 0);
  int counts[3] = {0, 0, 0};
  for (std::size_t i = 0; i < c.criticalPoints.size(); ++i) {
    const int32_t p = c.criticalPoints[i];
    if (p < 0 || p >= total || (i > 0 && p <= c.criticalPoints[i - 1])) return fail("surviving critical points are ascending raw indices");
    alive[p] = 1;
    ++counts[static_cast<int>(raw.criticalPoints[p].type)];
  }
  if (counts[0] != c.minima || counts[1] != c.saddles || counts[2] != c.maxima) return fail("surviving critical points match the counts");

  // Arcs: 4 per surviving saddle, chains of raw arcs from the saddle to a surviving extremum.
  if (c.arcs.size() != 4 * static_cast<std::size_t>(c.saddles)) return fail("four arcs per saddle");
  const Subdivision& sd = raw.subdivision;
  const std::size_t nodeCount = sd.positions.size() / 3;
  std::vector<char> saddleNode(nodeCount, 0), onDescending(nodeCount, 0);
  for (int32_t s = raw.minima; s < raw.minima + raw.saddles; ++s) saddleNode[raw.criticalPoints[s].node] = 1;
  std::vector<int32_t> saddles;
  for (int32_t p : c.criticalPoints)
    if (raw.criticalPoints[p].type == CriticalType::Saddle) saddles.push_back(p);
  auto rawEnds = [&](const ArcSegment& s, int32_t& from, int32_t& to) {
    const Arc& a = raw.arcs[s.rawArc];
    from = s.reversed ? a.nodes.back() : a.nodes.front();
    to = s.reversed ? a.nodes.front() : a.nodes.back();
  };
  for (std::size_t i = 0; i < c.arcs.size(); ++i) {
    const SimplifiedArc& a = c.arcs[i];
    const std::string which = "arc " + str(static_cast<long>(i));
    const bool down = i % 4 < 2;
    if (a.saddle != saddles[i / 4] || a.kind != (down ? ArcKind::Descending : ArcKind::Ascending))
      return fail(which + " belongs to its saddle with the right kind");
    if (a.extremum < 0 || a.extremum >= total || !alive[a.extremum] ||
        raw.criticalPoints[a.extremum].type != (down ? CriticalType::Minimum : CriticalType::Maximum))
      return fail(which + " ends at a surviving " + (down ? "minimum" : "maximum"));
    if (a.segmentCount < 1 || a.firstSegment < 0 || static_cast<std::size_t>(a.firstSegment) + a.segmentCount > c.segments.size())
      return fail(which + " has segments");
    int32_t at = raw.criticalPoints[a.saddle].node;
    for (int32_t k = 0; k < a.segmentCount; ++k) {
      const ArcSegment& s = c.segments[static_cast<std::size_t>(a.firstSegment + k)];
      if (s.rawArc < 0 || static_cast<std::size_t>(s.rawArc) >= raw.arcs.size() ||
          raw.arcs[s.rawArc].kind != a.kind)
        return fail(which + " is made of raw arcs of its own kind");
      int32_t from, to;
      rawEnds(s, from, to);
      if (from != at) return fail(which + " is a connected chain of raw arcs");
      at = to;
    }
    if (at != raw.criticalPoints[a.extremum].node) return fail(which + " ends at its extremum's node");
  }
  for (std::size_t i = 0; i < c.arcs.size(); ++i)
    if (c.arcs[i].kind == ArcKind::Descending)
      for (int32_t n : arcNodes(raw, c, i)) onDescending[n] = 1;
  for (std::size_t i = 0; i < c.arcs.size(); ++i)
    if (c.arcs[i].kind == ArcKind::Ascending)
      for (int32_t n : arcNodes(raw, c, i))
        if (onDescending[n] && !saddleNode[n])
          return fail("an ascending and a descending arc meet at node " + str(n) + ", which is not a saddle");

  // Cells.
  const std::size_t subCount = sd.triangles.size() / 3;
  if (c.cellOfTriangle.size() != subCount) return fail("every sub-triangle has a cell label");
  if (c.saddles == 0) {
    if (!c.cells.empty()) return fail("a complex without saddles has no cells");
    for (int32_t id : c.cellOfTriangle)
      if (id != kNone) return fail("a complex without saddles labels every sub-triangle -1");
    return Status::success();
  }
  const std::size_t cellCount = c.cells.size();
  if (cellCount != 2 * static_cast<std::size_t>(c.saddles))
    return fail("cells = 2 x saddles (" + str(static_cast<long>(cellCount)) + " cells, " + str(c.saddles) + " saddles)");
  std::vector<int32_t> trianglesOf(cellCount, 0);
  for (int32_t id : c.cellOfTriangle) {
    if (id < 0 || static_cast<std::size_t>(id) >= cellCount) return fail("cell labels in range");
    ++trianglesOf[id];
  }
  for (std::size_t id = 0; id < cellCount; ++id) {
    const Cell& cell = c.cells[id];
    if (trianglesOf[id] == 0 || trianglesOf[id] != cell.triangles) return fail("cell " + str(static_cast<long>(id)) + " triangle count");
    if (cell.minimum < 0 || cell.minimum >= total || !alive[cell.minimum] || raw.criticalPoints[cell.minimum].type != CriticalType::Minimum ||
        cell.maximum < 0 || cell.maximum >= total || !alive[cell.maximum] || raw.criticalPoints[cell.maximum].type != CriticalType::Maximum)
      return fail("cell " + str(static_cast<long>(id)) + " has a surviving minimum and maximum as corners");
  }

  // Corners against arcs: sector (Da, Ub) of a surviving saddle lies in a cell whose minimum
  // is Da's end and whose maximum is Ub's end, and each cell has exactly its two saddle sectors.
  std::vector<int32_t> sectorsSeen(2 * cellCount, kNone);
  for (std::size_t k = 0; k < saddles.size(); ++k) {
    int32_t tris[4];
    if (!sectorTriangles(raw, saddles[k] - raw.minima, tris)) return fail("saddle " + str(saddles[k]) + " has four sectors");
    for (int q = 0; q < 4; ++q) {
      const int32_t id = c.cellOfTriangle[tris[q]];
      const Cell& cell = c.cells[id];
      if (cell.minimum != c.arcs[4 * k + kSectorDown[q]].extremum || cell.maximum != c.arcs[4 * k + 2 + kSectorUp[q]].extremum)
        return fail("the sector " + str(q) + " of saddle " + str(saddles[k]) + " lies in cell " + str(id) +
                    " whose corners are not the ends of the sector's arcs");
      int32_t* seen = &sectorsSeen[2 * static_cast<std::size_t>(id)];
      if (seen[0] == kNone) seen[0] = saddles[k];
      else if (seen[1] == kNone) seen[1] = saddles[k];
      else return fail("cell " + str(id) + " has more than two saddle corners");
    }
  }
  for (std::size_t id = 0; id < cellCount; ++id) {
    const int32_t* seen = &sectorsSeen[2 * id];
    const int32_t* corners = c.cells[id].saddles;
    const bool same = (seen[0] == corners[0] && seen[1] == corners[1]) || (seen[0] == corners[1] && seen[1] == corners[0]);
    if (seen[1] == kNone || !same) return fail("cell " + str(static_cast<long>(id)) + " lists the saddles whose sectors it holds");
  }

  // Disks. Sub-triangle neighbours: across a spoke (an edge at a triangle centre) inside the
  // same mesh triangle; across a half mesh edge (vertex, midpoint) in the other mesh triangle.
  const int32_t V = sd.vertexCount, faceNode0 = sd.vertexCount + sd.edgeCount;
  std::vector<int32_t> halfOwner(4 * static_cast<std::size_t>(sd.edgeCount), kNone);  // (edge, endpoint) -> 2 sub-triangles
  std::vector<int32_t> neighbour(3 * subCount, kNone);
  for (std::size_t t = 0; t < subCount; ++t) {
    const int32_t* n = &sd.triangles[3 * t];
    for (int j = 0; j < 3; ++j) {
      int32_t p = n[j], q = n[(j + 1) % 3];
      if (p >= faceNode0 || q >= faceNode0) {
        const int32_t f = std::max(p, q) - faceNode0;
        for (int32_t u = 6 * f; u < 6 * f + 6; ++u) {
          if (static_cast<std::size_t>(u) == t) continue;
          const int32_t* m = &sd.triangles[3 * static_cast<std::size_t>(u)];
          const bool hasP = m[0] == p || m[1] == p || m[2] == p, hasQ = m[0] == q || m[1] == q || m[2] == q;
          if (hasP && hasQ) neighbour[3 * t + j] = u;
        }
      } else {
        if (p >= V) std::swap(p, q);  // p: the vertex, q: the midpoint
        const int32_t e = q - V;
        if (p >= V || e < 0 || e >= sd.edgeCount) return fail("the subdivision's sub-triangles have the documented shape");
        const std::size_t key = 2 * (2 * static_cast<std::size_t>(e) + (sd.edgeVertices[2 * e] == p ? 0 : 1));
        if (halfOwner[key] == kNone) halfOwner[key] = static_cast<int32_t>(3 * t + j);
        else halfOwner[key + 1] = static_cast<int32_t>(3 * t + j);
      }
    }
  }
  for (std::size_t key = 0; key < halfOwner.size(); key += 2) {
    if (halfOwner[key] == kNone || halfOwner[key + 1] == kNone) return fail("every half edge has two sub-triangles");
    neighbour[halfOwner[key]] = halfOwner[key + 1] / 3;
    neighbour[halfOwner[key + 1]] = halfOwner[key] / 3;
  }
  std::vector<long> boundarySides(cellCount, 0);
  detail::UnionFind pieces(subCount);
  for (std::size_t t = 0; t < subCount; ++t)
    for (int j = 0; j < 3; ++j) {
      const int32_t u = neighbour[3 * t + j];
      if (u == kNone) return fail("every sub-triangle side has a neighbour");
      if (c.cellOfTriangle[u] == c.cellOfTriangle[t]) pieces.unite(t, static_cast<std::size_t>(u));
      else ++boundarySides[c.cellOfTriangle[t]];
    }
  std::vector<int32_t> components(cellCount, 0);
  for (std::size_t t = 0; t < subCount; ++t)
    if (pieces.find(t) == t) ++components[c.cellOfTriangle[t]];
  // Nodes: per node, the cells around it; each must meet the node in one fan (or all around).
  std::vector<int32_t> start(nodeCount + 1, 0);
  for (int32_t n : sd.triangles) ++start[n + 1];
  for (std::size_t n = 0; n < nodeCount; ++n) start[n + 1] += start[n];
  std::vector<int32_t> incident(sd.triangles.size());
  {
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < sd.triangles.size(); ++k) incident[fill[sd.triangles[k]]++] = static_cast<int32_t>(k);  // corner id 3t + j
  }
  std::vector<long> nodesOf(cellCount, 0);
  struct Around {
    int32_t cell, triangles, innerSides;
  };
  std::vector<Around> around;
  for (std::size_t n = 0; n < nodeCount; ++n) {
    around.clear();
    for (int32_t k = start[n]; k < start[n + 1]; ++k) {
      const int32_t corner = incident[k], t = corner / 3, j = corner % 3;
      const int32_t id = c.cellOfTriangle[t];
      std::size_t a = 0;
      while (a < around.size() && around[a].cell != id) ++a;
      if (a == around.size()) around.push_back({id, 0, 0});
      ++around[a].triangles;
      // the two sides at this corner: side j (j -> j+1) and side j-1 (j-1 -> j)
      for (int side : {j, (j + 2) % 3})
        if (c.cellOfTriangle[neighbour[3 * t + side]] == id) ++around[a].innerSides;
    }
    for (const Around& a : around) {
      if (a.triangles - a.innerSides / 2 > 1)
        return fail("cell " + str(a.cell) + " is pinched at node " + str(static_cast<long>(n)) + " (not a disk)");
      ++nodesOf[a.cell];
    }
  }
  for (std::size_t id = 0; id < cellCount; ++id) {
    if (components[id] != 1) return fail("cell " + str(static_cast<long>(id)) + " is connected (" + str(components[id]) + " pieces)");
    const long T = trianglesOf[id], E2 = 3 * T + boundarySides[id];
    const long chi2 = 2 * nodesOf[id] - E2 + 2 * T;  // twice the Euler characteristic
    if (chi2 != 2)
      return fail("cell " + str(static_cast<long>(id)) + " is a disk (its Euler characteristic is " + std::to_string(chi2 / 2.0) + ")");
  }
  return Status::success();
}

}  // namespace eigenquad
