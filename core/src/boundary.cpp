#include "eigenquad/boundary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "detail/triangle_grid.hpp"
#include "detail/vertex_faces.hpp"

namespace eigenquad {
namespace {

using detail::Vec3;

Vec3 positionOf(const Mesh& m, int32_t v) { return m.position(static_cast<std::size_t>(v)); }

uint64_t edgeKey(int32_t a, int32_t b) {
  const auto lo = static_cast<uint32_t>(std::min(a, b)), hi = static_cast<uint32_t>(std::max(a, b));
  return (static_cast<uint64_t>(lo) << 32) | hi;
}

// A closed polyline by arc length: point(u) for u in [0, 1) (taken modulo 1).
class Polyline {
 public:
  explicit Polyline(std::vector<Vec3> points) : p_(std::move(points)), cum_(p_.size() + 1, 0.0) {
    for (std::size_t i = 0; i < p_.size(); ++i) cum_[i + 1] = cum_[i] + detail::norm(detail::sub(p_[(i + 1) % p_.size()], p_[i]));
  }
  double length() const { return cum_.back(); }
  // Arc-length fraction of vertex i.
  double param(std::size_t i) const { return length() > 0 ? cum_[i] / length() : static_cast<double>(i) / p_.size(); }
  Vec3 point(double u) const {
    u -= std::floor(u);
    const double s = u * length();
    const std::size_t i = std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(cum_.begin(), cum_.end(), s) - cum_.begin()) - 1, p_.size() - 1);
    const double len = cum_[i + 1] - cum_[i];
    const double t = len > 0 ? std::clamp((s - cum_[i]) / len, 0.0, 1.0) : 0.0;
    return detail::add(p_[i], detail::scale(detail::sub(p_[(i + 1) % p_.size()], p_[i]), t));
  }
  Vec3 centroid() const {  // of the polyline as a wire (length-weighted edge midpoints)
    Vec3 c{0, 0, 0};
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const double len = cum_[i + 1] - cum_[i];
      c = detail::add(c, detail::scale(detail::add(p_[i], p_[(i + 1) % p_.size()]), 0.5 * len));
    }
    if (length() > 0) return detail::scale(c, 1.0 / length());
    for (const Vec3& q : p_) c = detail::add(c, q);
    return detail::scale(c, 1.0 / p_.size());
  }
  std::size_t size() const { return p_.size(); }
  const std::vector<Vec3>& points() const { return p_; }
  // The arc-length fraction of the point of the polyline closest to q.
  double closestParam(const Vec3& q) const {
    double best = std::numeric_limits<double>::infinity(), at = 0;
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const Vec3 c = detail::closestOnSegment(q, p_[i], p_[(i + 1) % p_.size()]);
      const double d = detail::dist2(q, c);
      if (d < best) best = d, at = cum_[i] + detail::norm(detail::sub(c, p_[i]));
    }
    return length() > 0 ? at / length() : 0.0;
  }

 private:
  std::vector<Vec3> p_;
  std::vector<double> cum_;
};

// A ring of a cap: vertex ids with ascending arc-length parameters in [0, 1).
struct Ring {
  std::vector<int32_t> ids;
  std::vector<double> params;
};

// Triangulates the band between an outer ring A and an inner ring B (both in the loop's
// direction), oriented like the cap: an outer edge a_i -> a_{i+1} is used as a_{i+1} -> a_i.
void zipRings(const Ring& A, const Ring& B, std::vector<int32_t>& out) {
  const std::size_t na = A.ids.size(), nb = B.ids.size();
  std::size_t j0 = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < nb; ++j) {
    double dd = std::abs(B.params[j] - A.params[0]);
    dd = std::min(dd, 1 - dd);
    if (dd < best) best = dd, j0 = j;
  }
  std::vector<double> bseq(nb);
  for (std::size_t jj = 0; jj < nb; ++jj) bseq[jj] = B.params[(j0 + jj) % nb] + (j0 + jj >= nb ? 1.0 : 0.0);
  const double shift = bseq[0] - A.params[0] > 0.5 ? -1.0 : (bseq[0] - A.params[0] < -0.5 ? 1.0 : 0.0);
  for (double& b : bseq) b += shift;
  auto aext = [&](std::size_t i) { return A.params[i % na] + static_cast<double>(i / na); };
  auto bext = [&](std::size_t j) { return j < nb ? bseq[j] : bseq[0] + 1.0; };
  auto a = [&](std::size_t i) { return A.ids[i % na]; };
  auto b = [&](std::size_t j) { return B.ids[(j0 + j) % nb]; };
  std::size_t ia = 0, jb = 0;
  while (ia < na || jb < nb) {
    const bool outer = ia < na && (jb >= nb || aext(ia + 1) <= bext(jb + 1));
    if (outer) {
      out.insert(out.end(), {a(ia + 1), a(ia), b(jb)});
      ++ia;
    } else {
      out.insert(out.end(), {b(jb), b(jb + 1), a(ia)});
      ++jb;
    }
  }
}

}  // namespace

Result<std::vector<std::vector<int32_t>>> boundaryLoops(const Mesh& mesh) {
  if (mesh.degree != 3) return Error{ErrorCode::InvalidArgument, "boundary loops need a triangle mesh"};
  const std::size_t nf = mesh.faceCount(), nv = mesh.vertexCount();
  std::unordered_map<uint64_t, int> uses;
  uses.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++uses[edgeKey(mesh.corner(f, k), mesh.corner(f, (k + 1) % 3))];
  std::vector<int32_t> next(nv, -1);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = mesh.corner(f, k), b = mesh.corner(f, (k + 1) % 3);
      if (uses[edgeKey(a, b)] != 1) continue;
      if (next[a] >= 0)
        return Error{ErrorCode::NonManifold, "boundary vertex " + std::to_string(a) + " starts two boundary edges (a non-manifold vertex)"};
      next[a] = b;
    }
  std::vector<std::vector<int32_t>> loops;
  std::vector<char> seen(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    if (next[v] < 0 || seen[v]) continue;
    std::vector<int32_t> loop;
    auto w = static_cast<int32_t>(v);
    while (!seen[w]) {
      seen[w] = 1;
      loop.push_back(w);
      w = next[w];
      if (w < 0)
        return Error{ErrorCode::NonManifold, "the boundary edges at vertex " + std::to_string(loop.back()) +
                                                 " do not continue into a loop (the mesh is not consistently oriented there)"};
    }
    if (w != static_cast<int32_t>(v))
      return Error{ErrorCode::NonManifold, "the boundary through vertex " + std::to_string(w) + " is not a simple loop"};
    loops.push_back(std::move(loop));
  }
  return loops;
}

std::vector<std::array<double, 3>> boundaryCorners(const std::vector<std::array<double, 3>>& loop, double scale) {
  std::vector<std::array<double, 3>> out;
  const std::size_t m = loop.size();
  if (m < 3) return out;
  const Polyline line(loop);
  const double cosLimit = std::cos(kCornerDegrees * 3.14159265358979323846 / 180);
  const double delta = line.length() > 0 ? std::max(scale, 0.0) / line.length() : 0;
  auto turns = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 e1 = detail::sub(b, a), e2 = detail::sub(c, b);
    const double n1 = detail::norm(e1), n2 = detail::norm(e2);
    return n1 > 0 && n2 > 0 && detail::dot(e1, e2) < cosLimit * n1 * n2;
  };
  for (std::size_t i = 0; i < m; ++i) {
    if (!turns(loop[(i + m - 1) % m], loop[i], loop[(i + 1) % m])) continue;
    const double t = line.param(i);
    if (delta > 0 && delta < 0.5 && !turns(line.point(t - delta), loop[i], line.point(t + delta))) continue;
    out.push_back(loop[i]);
  }
  return out;
}

Result<CappedMesh> capBoundaries(const Mesh& open) {
  if (open.degree != 3 || open.faceCount() == 0) return Error{ErrorCode::InvalidArgument, "capping needs a triangle mesh with faces"};
  auto loops = boundaryLoops(open);
  if (!loops) return loops.error();
  CappedMesh out;
  out.mesh = open;
  out.inputVertices = open.vertexCount();
  out.inputFaces = open.faceCount();
  out.faceLoop.assign(open.faceCount(), -1);
  out.loops = std::move(loops.value());
  Mesh& m = out.mesh;
  auto addVertex = [&](const Vec3& p) {
    m.positions.insert(m.positions.end(), p.begin(), p.end());
    return static_cast<int32_t>(m.vertexCount() - 1);
  };
  for (std::size_t l = 0; l < out.loops.size(); ++l) {
    const std::vector<int32_t>& loop = out.loops[l];
    std::vector<Vec3> pts;
    pts.reserve(loop.size());
    for (int32_t v : loop) pts.push_back(positionOf(open, v));
    const Polyline line(pts);
    const Vec3 c = line.centroid();
    const auto mv = static_cast<double>(loop.size());
    const double h = line.length() / mv;
    double r = 0;
    for (const Vec3& p : pts) r += detail::norm(detail::sub(p, c));
    r /= mv;
    // The cap is a dome of height r / 2 over the loop (a flat cap would lie on a flat
    // surface: two sheets in one place), on the side away from the surface near the loop.
    Vec3 normal{0, 0, 0};  // Newell's normal of the loop
    for (std::size_t i = 0; i < pts.size(); ++i) normal = detail::add(normal, detail::cross(pts[i], pts[(i + 1) % pts.size()]));
    if (detail::norm(normal) > 0) {
      normal = detail::scale(normal, 1.0 / detail::norm(normal));
      double side = 0;
      for (std::size_t v = 0; v < open.vertexCount(); ++v) {
        const Vec3 d = detail::sub(open.position(v), c);
        if (detail::dot(d, d) < 4 * r * r) side += detail::dot(d, normal);
      }
      if (side > 0) normal = detail::scale(normal, -1.0);
    }
    const double height = 0.5 * r;
    const int rings = h > 0 ? std::clamp(static_cast<int>(std::lround(1.1 * r / h)) - 1, 0, 256) : 0;
    std::vector<int32_t> tris;
    Ring outer;
    outer.ids = loop;
    for (std::size_t i = 0; i < loop.size(); ++i) outer.params.push_back(line.param(i));
    for (int k = 1; k <= rings; ++k) {
      const double s = 1.0 - static_cast<double>(k) / (rings + 1);
      const auto count = static_cast<std::size_t>(std::max(3L, std::lround(mv * s)));
      Ring inner;
      for (std::size_t j = 0; j < count; ++j) {
        const double u = (static_cast<double>(j) + 0.5 * (k % 2)) / static_cast<double>(count);
        inner.params.push_back(u);
        const Vec3 flat = detail::add(c, detail::scale(detail::sub(line.point(u), c), s));
        inner.ids.push_back(addVertex(detail::add(flat, detail::scale(normal, height * std::sqrt(1 - s * s)))));
      }
      zipRings(outer, inner, tris);
      outer = std::move(inner);
    }
    const int32_t centre = addVertex(detail::add(c, detail::scale(normal, height)));
    const std::size_t n = outer.ids.size();
    for (std::size_t i = 0; i < n; ++i) tris.insert(tris.end(), {outer.ids[(i + 1) % n], outer.ids[i], centre});
    m.indices.insert(m.indices.end(), tris.begin(), tris.end());
    out.faceLoop.insert(out.faceLoop.end(), tris.size() / 3, static_cast<int32_t>(l));
  }
  return out;
}

Result<Mesh> reopenBoundaries(const Mesh& quads, const CappedMesh& capped, ReopenStats* stats) {
  if (quads.degree != 4 || quads.faceCount() == 0) return Error{ErrorCode::InvalidArgument, "reopening needs a quad mesh with faces"};
  if (capped.loops.empty()) return Error{ErrorCode::InvalidArgument, "the capped mesh has no boundary loops to reopen"};
  const std::size_t nf = quads.faceCount(), nv = quads.vertexCount(), nl = capped.loops.size();
  for (int32_t v : quads.indices)
    if (v < 0 || static_cast<std::size_t>(v) >= nv) return Error{ErrorCode::InvalidArgument, "a quad refers to a vertex out of range"};

  // Adjacency: the face across each quad edge (closed mesh: exactly one), faces per vertex.
  std::unordered_map<uint64_t, std::pair<int32_t, int32_t>> edgeFaces;
  edgeFaces.reserve(2 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) {
      auto [it, fresh] = edgeFaces.try_emplace(edgeKey(quads.corner(f, k), quads.corner(f, (k + 1) % 4)), static_cast<int32_t>(f), -1);
      if (!fresh) {
        if (it->second.second >= 0) return Error{ErrorCode::NonManifold, "a quad edge is shared by more than two quads"};
        it->second.second = static_cast<int32_t>(f);
      }
    }
  std::vector<int32_t> across(4 * nf, -1);
  double edgeSum = 0;
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) {
      const int32_t a = quads.corner(f, k), b = quads.corner(f, (k + 1) % 4);
      const auto& pr = edgeFaces.at(edgeKey(a, b));
      across[4 * f + k] = pr.first == static_cast<int32_t>(f) ? pr.second : pr.first;
      if (across[4 * f + k] < 0) return Error{ErrorCode::InvalidArgument, "the quad mesh of the capped surface is not closed"};
      edgeSum += detail::norm(detail::sub(positionOf(quads, a), positionOf(quads, b)));
    }
  const double h = edgeSum / static_cast<double>(4 * nf);
  const detail::VertexFaces facesOf = detail::vertexFaces(quads);

  // Which cap (if any) each quad vertex lies on.
  detail::TriangleGrid surface(detail::trianglesOf(capped.mesh));
  std::vector<int32_t> capOf(nv, -1);
  std::vector<char> referenced(nv, 0);
  for (int32_t v : quads.indices) referenced[v] = 1;
  for (std::size_t v = 0; v < nv; ++v)
    if (referenced[v]) capOf[v] = capped.faceLoop[surface.closest(quads.position(v)).triangle];
  // A hole smaller than the quads may have no vertex on its cap: the vertex nearest its
  // centre stands for it.
  std::vector<Polyline> lines;
  for (std::size_t l = 0; l < nl; ++l) {
    std::vector<Vec3> pts;
    for (int32_t v : capped.loops[l]) pts.push_back(positionOf(capped.mesh, v));
    lines.emplace_back(std::move(pts));
  }
  for (std::size_t l = 0; l < nl; ++l) {
    if (std::find(capOf.begin(), capOf.end(), static_cast<int32_t>(l)) != capOf.end()) continue;
    const Vec3 c = lines[l].centroid();
    std::size_t best = nv;
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t v = 0; v < nv; ++v)
      if (referenced[v] && capOf[v] < 0 && detail::dist2(quads.position(v), c) < bd) bd = detail::dist2(quads.position(v), c), best = v;
    if (best < nv) capOf[best] = static_cast<int32_t>(l);
  }

  std::vector<char> removed(nf, 0);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) removed[f] |= capOf[quads.corner(f, k)] >= 0;
  // Grow by the quads next to the removed ones with a vertex within 0.5 h of a loop.
  std::vector<std::array<Vec3, 3>> segments;
  for (std::size_t l = 0; l < nl; ++l) {
    const auto& loop = capped.loops[l];
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const Vec3 a = positionOf(capped.mesh, loop[i]), b = positionOf(capped.mesh, loop[(i + 1) % loop.size()]);
      segments.push_back({a, b, b});
    }
  }
  detail::TriangleGrid wire(std::move(segments));
  std::vector<char> nearLoop(nv, 0), touches(nv, 0);
  for (std::size_t v = 0; v < nv; ++v)
    if (referenced[v]) nearLoop[v] = wire.closest(quads.position(v)).distance2 < 0.25 * h * h;
  for (int round = 0; round < 64; ++round) {
    std::fill(touches.begin(), touches.end(), 0);
    for (std::size_t f = 0; f < nf; ++f)
      if (removed[f])
        for (int k = 0; k < 4; ++k) touches[quads.corner(f, k)] = 1;
    bool changed = false;
    for (std::size_t f = 0; f < nf; ++f) {
      if (removed[f]) continue;
      bool t = false, n = false;
      for (int k = 0; k < 4; ++k) t |= touches[quads.corner(f, k)] != 0, n |= nearLoop[quads.corner(f, k)] != 0;
      if (t && n) removed[f] = 1, changed = true;
    }
    if (!changed) break;
  }

  // Repair: no pinched vertex, one kept piece.
  ReopenStats st;
  st.loops = nl;
  std::vector<int32_t> comp(nf, -1);
  std::vector<int> boundaryDegree(nv, 0);
  for (;; ++st.repairRounds) {
    if (st.repairRounds > 1000) return Error{ErrorCode::Internal, "reopening the boundaries did not settle"};
    std::fill(boundaryDegree.begin(), boundaryDegree.end(), 0);
    for (std::size_t f = 0; f < nf; ++f)
      if (!removed[f])
        for (int k = 0; k < 4; ++k)
          if (removed[across[4 * f + k]]) ++boundaryDegree[quads.corner(f, k)], ++boundaryDegree[quads.corner(f, (k + 1) % 4)];
    bool changed = false;
    for (std::size_t v = 0; v < nv; ++v)
      if (boundaryDegree[v] > 2) {
        for (uint32_t i = facesOf.start[v]; i < facesOf.start[v + 1]; ++i) removed[facesOf.faces[i]] = 1;
        changed = true;
      }
    if (changed) continue;
    std::fill(comp.begin(), comp.end(), -1);
    std::vector<std::size_t> sizes;
    std::vector<int32_t> stack;
    for (std::size_t f = 0; f < nf; ++f) {
      if (removed[f] || comp[f] >= 0) continue;
      const auto id = static_cast<int32_t>(sizes.size());
      sizes.push_back(0);
      comp[f] = id;
      stack.push_back(static_cast<int32_t>(f));
      while (!stack.empty()) {
        const int32_t g = stack.back();
        stack.pop_back();
        ++sizes[id];
        for (int k = 0; k < 4; ++k) {
          const int32_t n = across[4 * static_cast<std::size_t>(g) + k];
          if (!removed[n] && comp[n] < 0) comp[n] = id, stack.push_back(n);
        }
      }
    }
    if (sizes.empty()) return Error{ErrorCode::Unsupported, "no quad is left once the holes are cut out: the quads are too large for the holes; ask for more quads"};
    const auto largest = static_cast<int32_t>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
    for (std::size_t f = 0; f < nf; ++f)
      if (!removed[f] && comp[f] != largest) removed[f] = 1, changed = true;
    if (!changed) break;
  }

  // The removed regions (edge-connected): each a disk holding one cap.
  std::fill(comp.begin(), comp.end(), -1);
  std::vector<int32_t> stack;
  int32_t regions = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    if (!removed[f] || comp[f] >= 0) continue;
    comp[f] = regions;
    stack.push_back(static_cast<int32_t>(f));
    while (!stack.empty()) {
      const int32_t g = stack.back();
      stack.pop_back();
      for (int k = 0; k < 4; ++k) {
        const int32_t n = across[4 * static_cast<std::size_t>(g) + k];
        if (removed[n] && comp[n] < 0) comp[n] = regions, stack.push_back(n);
      }
    }
    ++regions;
  }
  std::vector<std::vector<int32_t>> regionLoops(regions);  // the caps each region holds
  std::vector<long> regionChi(regions, 0);
  {
    std::vector<int32_t> vertexRegion(nv, -1);
    std::unordered_map<uint64_t, char> edgeSeen;
    for (std::size_t f = 0; f < nf; ++f) {
      if (!removed[f]) continue;
      const int32_t r = comp[f];
      ++regionChi[r];
      for (int k = 0; k < 4; ++k) {
        const int32_t v = quads.corner(f, k);
        if (vertexRegion[v] != r) vertexRegion[v] = r, ++regionChi[r];  // regions share no vertex (no pinch)
        if (edgeSeen.emplace(edgeKey(v, quads.corner(f, (k + 1) % 4)), 1).second) --regionChi[r];
        if (capOf[v] >= 0 && std::find(regionLoops[r].begin(), regionLoops[r].end(), capOf[v]) == regionLoops[r].end())
          regionLoops[r].push_back(capOf[v]);
      }
    }
  }
  std::vector<int32_t> regionOfLoop(nl, -1);
  for (int32_t r = 0; r < regions; ++r) {
    auto& ls = regionLoops[r];
    std::sort(ls.begin(), ls.end());
    if (ls.size() > 1) {
      std::string names;
      for (std::size_t i = 0; i < ls.size(); ++i) names += (i ? (i + 1 == ls.size() ? " and " : ", ") : "") + std::to_string(ls[i]);
      return Error{ErrorCode::Unsupported, "boundary loops " + names + " lie closer to each other than the quad size (" +
                                               std::to_string(h) + "): ask for more quads"};
    }
    if (ls.empty()) return Error{ErrorCode::Internal, "a region cut out of the quad mesh holds no hole"};
    if (regionChi[r] != 1)
      return Error{ErrorCode::Unsupported, "the quads cut out around boundary loop " + std::to_string(ls[0]) +
                                               " are not a disk (Euler characteristic " + std::to_string(regionChi[r]) +
                                               "): the surface is thinner than a quad there; ask for more quads"};
    regionOfLoop[ls[0]] = r;
  }

  // The kept region's boundary loops, each next to one removed region.
  std::vector<int32_t> nextKept(nv, -1), loopOfRegion(regions, -1);
  for (std::size_t f = 0; f < nf; ++f)
    if (!removed[f])
      for (int k = 0; k < 4; ++k)
        if (removed[across[4 * f + k]]) nextKept[quads.corner(f, k)] = quads.corner(f, (k + 1) % 4);
  std::vector<std::vector<int32_t>> keptLoops;
  std::vector<char> seen(nv, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    if (removed[f]) continue;
    for (int k = 0; k < 4; ++k) {
      const int32_t start = quads.corner(f, k);
      const int32_t r = comp[across[4 * f + k]];
      if (!removed[across[4 * f + k]] || seen[start]) continue;
      std::vector<int32_t> loop;
      for (int32_t v = start; !seen[v]; v = nextKept[v]) {
        seen[v] = 1;
        loop.push_back(v);
        if (nextKept[v] < 0) return Error{ErrorCode::Internal, "the kept quads' boundary does not close"};
      }
      if (loopOfRegion[r] >= 0)
        return Error{ErrorCode::Unsupported, "the quads cut out around boundary loop " + std::to_string(regionLoops[r][0]) +
                                                 " border the kept quads along two loops: the surface is thinner than a quad there; ask for more quads"};
      loopOfRegion[r] = static_cast<int32_t>(keptLoops.size());
      keptLoops.push_back(std::move(loop));
    }
  }

  // Output: kept quads, then one ring per loop.
  Mesh out;
  out.degree = 4;
  std::vector<int32_t> newIndex(nv, -1);
  auto keep = [&](int32_t v) {
    if (newIndex[v] < 0) {
      newIndex[v] = static_cast<int32_t>(out.vertexCount());
      const Vec3 p = quads.position(static_cast<std::size_t>(v));
      out.positions.insert(out.positions.end(), p.begin(), p.end());
    }
    return newIndex[v];
  };
  for (std::size_t f = 0; f < nf; ++f)
    if (!removed[f])
      for (int k = 0; k < 4; ++k) out.indices.push_back(keep(quads.corner(f, k)));
  st.removedQuads = nf - out.faceCount();
  for (std::size_t l = 0; l < nl; ++l) {
    const int32_t r = regionOfLoop[l];
    if (r < 0 || loopOfRegion[r] < 0) return Error{ErrorCode::Internal, "boundary loop " + std::to_string(l) + " was not cut out"};
    const std::vector<int32_t>& kl = keptLoops[static_cast<std::size_t>(loopOfRegion[r])];
    std::vector<Vec3> kp;
    for (int32_t v : kl) kp.push_back(quads.position(static_cast<std::size_t>(v)));
    const Polyline kline(kp);
    const std::size_t n = kl.size();
    std::vector<double> s(n);
    for (std::size_t i = 0; i < n; ++i) s[i] = kline.param(i);
    const Polyline& target = lines[l];
    // Where the ring points go: half the closest point of k_i on the input loop (made
    // non-decreasing by pool-adjacent-violators, within one turn) and half the kept loop's own
    // arc length s_i, offset to fit (strictly increasing, so the ring never folds back). When
    // the closest points do not wind once around the loop (a kept loop far from its hole),
    // the arc-length map alone, with the offset that minimizes sum |k_i - b_i|^2.
    std::vector<double> w(n);
    w[0] = target.closestParam(kp[0]);
    for (std::size_t i = 1; i < n; ++i) {
      double dd = target.closestParam(kp[i]) - w[i - 1];
      dd -= std::round(dd);
      w[i] = w[i - 1] + dd;
    }
    double close = target.closestParam(kp[0]) - w[n - 1];
    close -= std::round(close);
    const double winding = w[n - 1] + close - w[0];
    std::vector<double> u(n);
    if (std::abs(winding - 1) < 0.25) {
      std::vector<std::pair<double, std::size_t>> blocks;  // (mean, count)
      for (std::size_t i = 0; i < n; ++i) {
        blocks.push_back({std::clamp(w[i], w[0], w[0] + 1), 1});
        while (blocks.size() > 1 && blocks[blocks.size() - 2].first > blocks.back().first) {
          auto [m2, c2] = blocks.back();
          blocks.pop_back();
          auto& b = blocks.back();
          b.first = (b.first * static_cast<double>(b.second) + m2 * static_cast<double>(c2)) / static_cast<double>(b.second + c2);
          b.second += c2;
        }
      }
      std::size_t i = 0;
      for (const auto& [mean, count] : blocks)
        for (std::size_t k = 0; k < count; ++k) w[i++] = mean;
      double offset = 0;
      for (std::size_t k = 0; k < n; ++k) offset += (w[k] - s[k]) / static_cast<double>(n);
      for (std::size_t k = 0; k < n; ++k) u[k] = 0.5 * w[k] + 0.5 * (offset + s[k]);
    } else {
      const std::size_t tries = 8 * std::max(n, target.size());
      double bestOffset = 0, bestCost = std::numeric_limits<double>::infinity();
      for (std::size_t t = 0; t < tries; ++t) {
        const double o = static_cast<double>(t) / static_cast<double>(tries);
        double cost = 0;
        for (std::size_t k = 0; k < n && cost < bestCost; ++k) cost += detail::dist2(kp[k], target.point(o + s[k]));
        if (cost < bestCost) bestCost = cost, bestOffset = o;
      }
      for (std::size_t k = 0; k < n; ++k) u[k] = bestOffset + s[k];
    }
    // The ring point nearest to each corner of the input loop (a turn over 40 degrees) moves
    // onto it when that keeps the order, so corners stay corners.
    std::vector<char> snapped(n, 0);
    for (const Vec3& corner : boundaryCorners(target.points(), kline.length() / static_cast<double>(n))) {
      const double pc = target.closestParam(corner);
      std::size_t best = 0;
      double bd = 2;
      for (std::size_t i = 0; i < n; ++i) {
        double dd = std::abs(u[i] - pc);
        dd -= std::floor(dd);
        dd = std::min(dd, 1 - dd);
        if (dd < bd) bd = dd, best = i;
      }
      if (snapped[best]) continue;
      // pc unwrapped next to u[best]; it must stay strictly between its neighbours.
      const double up = u[best] + (pc - u[best] - std::round(pc - u[best]));
      const double lo = best > 0 ? u[best - 1] : u[n - 1] - 1, hi = best + 1 < n ? u[best + 1] : u[0] + 1;
      if (up > lo && up < hi) u[best] = up, snapped[best] = 1;
    }
    std::vector<int32_t> ring(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 p = target.point(u[i]);
      ring[i] = static_cast<int32_t>(out.vertexCount());
      out.positions.insert(out.positions.end(), p.begin(), p.end());
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      out.indices.insert(out.indices.end(), {newIndex[kl[j]], newIndex[kl[i]], ring[i], ring[j]});
    }
    st.ringQuads += n;
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace eigenquad
