#include "eigenquad/operators.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <optional>
#include <vector>

#include "eigenquad/mesh_report.hpp"

namespace eigenquad {
namespace {

// Cotangent sums below -kDelaunayEps are "negative": the flip threshold and the count agree,
// and cocircular pairs (sum ~ 0 either way) are never flipped back and forth.
constexpr double kDelaunayEps = 1e-10;

// A triangle mesh as half-edge slots: face f owns slots 3f, 3f+1, 3f+2 (in order), slot h
// goes from tail[h] to tail[next(h)]. Edge lengths live on edges, so the triangulation can be
// flipped intrinsically without moving any vertex.
struct IntrinsicTriangulation {
  std::vector<int32_t> tail;    // per slot
  std::vector<int32_t> twin;    // per slot, -1 on the boundary
  std::vector<int32_t> edge;    // per slot
  std::vector<double> length;   // per edge

  static int32_t next(int32_t h) { return h - h % 3 + (h + 1) % 3; }
  static int32_t prev(int32_t h) { return h - h % 3 + (h + 2) % 3; }
  std::size_t faceCount() const { return tail.size() / 3; }
  double len(int32_t h) const { return length[edge[h]]; }
};

double triangleArea(double a, double b, double c) {
  // Kahan's stable Heron: sort a >= b >= c.
  if (a < b) std::swap(a, b);
  if (a < c) std::swap(a, c);
  if (b < c) std::swap(b, c);
  const double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return p > 0 ? 0.25 * std::sqrt(p) : 0.0;
}

// Cotangent of the angle opposite side `opposite` in a triangle with sides opposite, b, c.
double cotangent(double opposite, double b, double c) {
  const double area = triangleArea(opposite, b, c);
  const double num = b * b + c * c - opposite * opposite;
  const double scale = std::max({opposite, b, c});
  if (!(area > 1e-14 * scale * scale)) return num >= 0 ? 1e30 : -1e30;  // 0 or 180 degrees
  return num / (4 * area);
}

// Cotangent of the angle at the corner opposite slot h (in h's face).
double cotOpposite(const IntrinsicTriangulation& t, int32_t h) {
  return cotangent(t.len(h), t.len(IntrinsicTriangulation::next(h)), t.len(IntrinsicTriangulation::prev(h)));
}

double cotSum(const IntrinsicTriangulation& t, int32_t h) {
  double s = cotOpposite(t, h);
  if (t.twin[h] >= 0) s += cotOpposite(t, t.twin[h]);
  return s;
}

Result<IntrinsicTriangulation> buildTriangulation(const Mesh& m, const std::vector<double>& sideLengths) {
  IntrinsicTriangulation t;
  const std::size_t nh = m.indices.size();
  t.tail.assign(m.indices.begin(), m.indices.end());
  t.twin.assign(nh, -1);
  t.edge.assign(nh, -1);
  struct Key {
    int32_t lo, hi, slot;
  };
  std::vector<Key> keys(nh);
  for (std::size_t h = 0; h < nh; ++h) {
    const int32_t a = t.tail[h], b = t.tail[IntrinsicTriangulation::next(static_cast<int32_t>(h))];
    keys[h] = {std::min(a, b), std::max(a, b), static_cast<int32_t>(h)};
  }
  std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });
  for (std::size_t i = 0; i < nh;) {
    std::size_t j = i;
    while (j < nh && keys[j].lo == keys[i].lo && keys[j].hi == keys[i].hi) ++j;
    if (j - i > 2)
      return Error{ErrorCode::NonManifold, "edge " + std::to_string(keys[i].lo) + "-" + std::to_string(keys[i].hi) + " has " +
                                               std::to_string(j - i) + " faces; the Laplacian needs a manifold mesh"};
    const auto e = static_cast<int32_t>(t.length.size());
    const double l = sideLengths[keys[i].slot];
    for (std::size_t k = i + 1; k < j; ++k)
      if (std::abs(sideLengths[keys[k].slot] - l) > 1e-12 * std::max(1.0, l))
        return Error{ErrorCode::InvalidArgument, "the two faces of edge " + std::to_string(keys[i].lo) + "-" +
                                                     std::to_string(keys[i].hi) + " give it different lengths"};
    if (!(l >= 0) || !std::isfinite(l))
      return Error{ErrorCode::InvalidArgument, "edge " + std::to_string(keys[i].lo) + "-" + std::to_string(keys[i].hi) +
                                                   " has an invalid length"};
    t.length.push_back(l);
    for (std::size_t k = i; k < j; ++k) t.edge[keys[k].slot] = e;
    if (j - i == 2) {
      t.twin[keys[i].slot] = keys[i + 1].slot;
      t.twin[keys[i + 1].slot] = keys[i].slot;
    }
    i = j;
  }
  return t;
}

// Flips the edge of slot h (interior, two distinct faces). Faces (a b c) and (b a d) become
// (c a d) and (d b c), written back into the same two face slots.
void flip(IntrinsicTriangulation& t, int32_t h) {
  using T = IntrinsicTriangulation;
  const int32_t g = t.twin[h];
  const int32_t h1 = T::next(h), h2 = T::prev(h);  // b->c, c->a
  const int32_t g1 = T::next(g), g2 = T::prev(g);  // a->d, d->b
  const int32_t a = t.tail[h], b = t.tail[g], c = t.tail[h2], d = t.tail[g2];
  (void)a;
  // Lay the two triangles out in the plane: a at the origin, b on the x axis, c above, d below.
  const double lab = t.len(h), lbc = t.len(h1), lca = t.len(h2), lad = t.len(g1), ldb = t.len(g2);
  const double cx = (lab * lab + lca * lca - lbc * lbc) / (2 * lab);
  const double cy = std::sqrt(std::max(0.0, lca * lca - cx * cx));
  const double dx = (lab * lab + lad * lad - ldb * ldb) / (2 * lab);
  const double dy = -std::sqrt(std::max(0.0, lad * lad - dx * dx));
  const double lcd = std::hypot(cx - dx, cy - dy);

  struct Side {
    int32_t tail, twin, edge;
  };
  const Side ca{c, t.twin[h2], t.edge[h2]}, ad{a, t.twin[g1], t.edge[g1]};
  const Side db{d, t.twin[g2], t.edge[g2]}, bc{b, t.twin[h1], t.edge[h1]};
  const int32_t e = t.edge[h];
  t.length[e] = lcd;
  const int32_t fa = h - h % 3, fb = g - g % 3;
  // New faces: fa = (c->a, a->d, d->c), fb = (d->b, b->c, c->d).
  const int32_t slots[6] = {fa, fa + 1, fa + 2, fb, fb + 1, fb + 2};
  const Side sides[6] = {ca, ad, {d, fb + 2, e}, db, bc, {c, fa + 2, e}};
  // An outer side's twin may itself be one of the moved slots (around a degree-2 vertex):
  // translate old slot numbers to new ones before writing.
  auto moved = [&](int32_t old) {
    if (old == h2) return fa;
    if (old == g1) return fa + 1;
    if (old == g2) return fb;
    if (old == h1) return fb + 1;
    return old;
  };
  for (int k = 0; k < 6; ++k) {
    t.tail[slots[k]] = sides[k].tail;
    t.edge[slots[k]] = sides[k].edge;
    t.twin[slots[k]] = (k == 2 || k == 5 || sides[k].twin < 0) ? sides[k].twin : moved(sides[k].twin);
  }
  for (int k = 0; k < 6; ++k)
    if (t.twin[slots[k]] >= 0) t.twin[t.twin[slots[k]]] = slots[k];
}

std::size_t countNegativeWeights(const IntrinsicTriangulation& t) {
  std::size_t n = 0;
  for (std::size_t h = 0; h < t.tail.size(); ++h) {
    const auto hh = static_cast<int32_t>(h);
    if (t.twin[hh] >= 0 && t.twin[hh] < hh) continue;  // each edge once
    if (cotSum(t, hh) < -kDelaunayEps) ++n;
  }
  return n;
}

Result<std::size_t> flipToDelaunay(IntrinsicTriangulation& t) {
  const std::size_t ne = t.length.size();
  std::deque<int32_t> queue;
  std::vector<char> queued(ne, 0);
  std::vector<int32_t> slotOfEdge(ne, -1);
  for (std::size_t h = 0; h < t.tail.size(); ++h) slotOfEdge[t.edge[h]] = static_cast<int32_t>(h);
  for (std::size_t e = 0; e < ne; ++e) {
    queue.push_back(static_cast<int32_t>(e));
    queued[e] = 1;
  }
  std::size_t flips = 0;
  const std::size_t maxFlips = 200 * ne + 1000;
  while (!queue.empty()) {
    const int32_t e = queue.front();
    queue.pop_front();
    queued[e] = 0;
    const int32_t h = slotOfEdge[e];
    const int32_t g = t.twin[h];
    if (g < 0 || h / 3 == g / 3) continue;  // boundary edge, or both sides in one face
    if (cotSum(t, h) >= -kDelaunayEps) continue;
    flip(t, h);
    if (++flips > maxFlips)
      return Error{ErrorCode::NumericalFailure, "intrinsic Delaunay flipping did not terminate after " + std::to_string(maxFlips) + " flips"};
    for (int32_t f : {h / 3, g / 3})
      for (int k = 0; k < 3; ++k) {
        const int32_t s = 3 * f + k;
        slotOfEdge[t.edge[s]] = s;
        if (!queued[t.edge[s]]) {
          queued[t.edge[s]] = 1;
          queue.push_back(t.edge[s]);
        }
      }
  }
  return flips;
}

Result<Operators> buildGraphLaplacian(const Mesh& m) {
  std::vector<std::array<int32_t, 2>> edges;
  edges.reserve(m.indices.size());
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = m.corner(f, k), b = m.corner(f, (k + 1) % 3);
      if (a != b) edges.push_back({std::min(a, b), std::max(a, b)});
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const auto n = static_cast<Eigen::Index>(m.vertexCount());
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(4 * edges.size());
  for (const auto& e : edges) {
    trip.emplace_back(e[0], e[1], -1.0);
    trip.emplace_back(e[1], e[0], -1.0);
    trip.emplace_back(e[0], e[0], 1.0);
    trip.emplace_back(e[1], e[1], 1.0);
  }
  Operators op;
  op.kind = LaplacianKind::Graph;
  op.L.resize(n, n);
  op.L.setFromTriplets(trip.begin(), trip.end());
  op.mass = Eigen::VectorXd::Ones(n);
  op.identityMass = true;
  op.edges = edges.size();
  return op;
}

}  // namespace

const char* laplacianName(LaplacianKind kind) {
  switch (kind) {
    case LaplacianKind::Cotan: return "cotan";
    case LaplacianKind::IntrinsicDelaunay: return "intrinsic";
    case LaplacianKind::Plain: return "plain";
    case LaplacianKind::Graph: return "graph";
  }
  return "cotan";
}

Result<LaplacianKind> parseLaplacianKind(const std::string& name) {
  for (LaplacianKind k : {LaplacianKind::Cotan, LaplacianKind::IntrinsicDelaunay, LaplacianKind::Plain, LaplacianKind::Graph})
    if (name == laplacianName(k)) return k;
  return Error{ErrorCode::InvalidArgument, "unknown Laplacian '" + name + "' (use cotan, intrinsic, plain or graph)"};
}

Result<Operators> buildOperators(const Mesh& m, LaplacianKind kind, const MeshReport* report) {
  if (m.degree != 3) return Error{ErrorCode::InvalidArgument, "the Laplacian needs a triangle mesh"};
  for (int32_t v : m.indices)
    if (v < 0 || static_cast<std::size_t>(v) >= m.vertexCount())
      return Error{ErrorCode::IndexOutOfRange, "a face references vertex " + std::to_string(v) + " but the mesh has " +
                                                   std::to_string(m.vertexCount()) + " vertices"};
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    if (!std::isfinite(m.positions[i]))
      return Error{ErrorCode::NonFiniteCoordinate, "vertex " + std::to_string(i / 3) + " has a NaN or infinite coordinate"};
  std::vector<double> sides(m.indices.size());
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto a = m.position(m.corner(f, k)), b = m.position(m.corner(f, (k + 1) % 3));
      sides[3 * f + k] = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    }
  return buildOperatorsFromLengths(m.indices, m.vertexCount(), sides, kind, report);
}

Result<Operators> buildOperatorsFromLengths(const std::vector<int32_t>& triangles, std::size_t vertexCount,
                                            const std::vector<double>& sideLengths, LaplacianKind kind,
                                            const MeshReport* known) {
  if (triangles.size() % 3 != 0 || sideLengths.size() != triangles.size())
    return Error{ErrorCode::InvalidArgument, "triangles and side lengths must both have 3 entries per face"};
  Mesh m;  // connectivity only: the topology checks need no positions
  m.indices = triangles;
  m.positions.assign(3 * vertexCount, 0.0);
  std::optional<MeshReport> own;
  const MeshReport* report = known;
  if (!report) {
    auto analysed = analyzeMesh(m);
    if (!analysed) return analysed.error();
    own = std::move(analysed.value());
    report = &*own;
  }
  if (report->faces == 0) return Error{ErrorCode::Empty, "the mesh has no faces"};
  if (report->unreferencedVertices > 0) {
    std::vector<char> used(m.vertexCount(), 0);
    for (int32_t v : m.indices) used[v] = 1;
    const auto first = std::find(used.begin(), used.end(), 0) - used.begin();
    return Error{ErrorCode::InvalidArgument, std::to_string(report->unreferencedVertices) +
                                                 " vertices are used by no face (first: vertex " + std::to_string(first) +
                                                 "); they would make the mass matrix singular"};
  }
  if (kind == LaplacianKind::Graph) return buildGraphLaplacian(m);

  SurfaceRequirements req;
  req.closed = false;
  if (auto st = checkSurface(*report, req); !st) return st.error();

  auto tri = buildTriangulation(m, sideLengths);
  if (!tri) return tri.error();
  IntrinsicTriangulation& t = tri.value();

  Operators op;
  op.kind = kind;
  op.edges = t.length.size();
  op.negativeWeightsBefore = countNegativeWeights(t);
  if (kind == LaplacianKind::IntrinsicDelaunay) {
    auto flips = flipToDelaunay(t);
    if (!flips) return flips.error();
    op.flips = *flips;
  }
  op.negativeWeightsAfter = kind == LaplacianKind::IntrinsicDelaunay ? countNegativeWeights(t) : op.negativeWeightsBefore;

  const auto n = static_cast<Eigen::Index>(m.vertexCount());
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(4 * t.tail.size());
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(n);
  for (std::size_t f = 0; f < t.faceCount(); ++f) {
    const auto h0 = static_cast<int32_t>(3 * f);
    const double l0 = t.len(h0), l1 = t.len(h0 + 1), l2 = t.len(h0 + 2);
    const double area = triangleArea(l0, l1, l2);
    const double scale = std::max({l0, l1, l2});
    if (!(area > 1e-14 * scale * scale)) {
      std::string what = "face " + std::to_string(f) + " (vertices " + std::to_string(m.corner(f, 0)) + ", " +
                         std::to_string(m.corner(f, 1)) + ", " + std::to_string(m.corner(f, 2)) + ") has zero area";
      if (kind == LaplacianKind::IntrinsicDelaunay)
        what = "after intrinsic flips a triangle still has zero area (its vertices " + std::to_string(t.tail[h0]) + ", " +
               std::to_string(t.tail[h0 + 1]) + ", " + std::to_string(t.tail[h0 + 2]) + " coincide)";
      else
        what += "; the intrinsic Delaunay Laplacian (--laplacian intrinsic) can handle such faces";
      return Error{ErrorCode::BadFace, what};
    }
    op.area += area;
    for (int k = 0; k < 3; ++k) {
      const int32_t h = h0 + k;
      const int32_t i = t.tail[h], j = t.tail[IntrinsicTriangulation::next(h)];
      const double w = 0.5 * cotOpposite(t, h);
      trip.emplace_back(i, j, -w);
      trip.emplace_back(j, i, -w);
      trip.emplace_back(i, i, w);
      trip.emplace_back(j, j, w);
      mass[t.tail[h]] += area / 3;
    }
  }
  op.L.resize(n, n);
  op.L.setFromTriplets(trip.begin(), trip.end());
  op.L.makeCompressed();
  if (kind == LaplacianKind::Plain) {
    op.mass = Eigen::VectorXd::Ones(n);
    op.identityMass = true;
  } else {
    op.mass = mass;
  }
  if (!op.L.coeffs().allFinite())
    return Error{ErrorCode::NumericalFailure, "the Laplacian has non-finite entries (a face is nearly degenerate)"};
  return op;
}

}  // namespace eigenquad
