#include "eigenquad/quad_quality.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>
#include <vector>

#include "detail/quad_shape.hpp"
#include "detail/parallel.hpp"
#include "detail/reference_index.hpp"
#include "detail/triangle_grid.hpp"
#include "eigenquad/mesh_report.hpp"

namespace eigenquad {
namespace {

using detail::add;
using detail::cross;
using detail::dist2;
using detail::dot;
using detail::norm;
using detail::scale;
using detail::sub;
using detail::TriangleGrid;
using detail::trianglesOf;
using detail::Vec3;

constexpr double kPi = 3.14159265358979323846;

// The angle at corner k of quad p, in degrees: atan2(|e_next x e_prev|, e_next . e_prev).
double cornerAngleDeg(const std::array<Vec3, 4>& p, int k) {
  const Vec3 eNext = sub(p[(k + 1) % 4], p[k]), ePrev = sub(p[(k + 3) % 4], p[k]);
  return std::atan2(norm(cross(eNext, ePrev)), dot(eNext, ePrev)) * 180.0 / kPi;
}

std::array<Vec3, 4> quadCornersOf(const Mesh& quads, std::size_t f) {
  std::array<Vec3, 4> p;
  for (int k = 0; k < 4; ++k) p[k] = quads.position(quads.corner(f, k));
  return p;
}

// Both one-sided distances on two threads from this many vertices together.
constexpr std::size_t kParallelSamples = 8192;
// The one-sided maxima are exact to within this fraction of the reference's bounding-box diagonal.
constexpr double kDistanceTolerance = 1e-4;

// Degree, face count, index range and finite positions; `what` names the mesh in messages.
Status validate(const Mesh& m, const char* what, bool triangleOnly) {
  const std::string name = what;
  if (triangleOnly ? m.degree != 3 : (m.degree != 3 && m.degree != 4))
    return Status{ErrorCode::InvalidArgument, name + " must have face degree " + (triangleOnly ? "3" : "3 or 4") +
                                                  ", got " + std::to_string(m.degree)};
  if (m.positions.size() % 3 != 0)
    return Status{ErrorCode::InvalidArgument, name + " has " + std::to_string(m.positions.size()) +
                                                  " coordinates, not a multiple of 3"};
  if (m.indices.size() % static_cast<std::size_t>(m.degree) != 0)
    return Status{ErrorCode::InvalidArgument, name + " has " + std::to_string(m.indices.size()) +
                                                  " indices, not a multiple of the face degree " + std::to_string(m.degree)};
  if (m.faceCount() == 0) return Status{ErrorCode::InvalidArgument, name + " has no faces"};
  const std::size_t nv = m.vertexCount();
  for (std::size_t i = 0; i < m.indices.size(); ++i) {
    const int32_t v = m.indices[i];
    if (v < 0 || static_cast<std::size_t>(v) >= nv)
      return Status{ErrorCode::InvalidArgument, name + ": face " + std::to_string(i / m.degree) + " references vertex " +
                                                    std::to_string(v) + " but the mesh has " + std::to_string(nv) + " vertices"};
  }
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    if (!std::isfinite(m.positions[i]))
      return Status{ErrorCode::InvalidArgument, name + ": vertex " + std::to_string(i / 3) + " has a non-finite coordinate"};
  return Status::success();
}

std::vector<bool> referencedVertices(const Mesh& m) {
  std::vector<bool> used(m.vertexCount(), false);
  for (int32_t v : m.indices) used[static_cast<std::size_t>(v)] = true;
  return used;
}

struct OneSided {
  double max = 0;
  double rms = 0;
};

// How far the surface of `source` (its faces as trianglesOf splits them) lies from `target`:
// the largest distance of any of its points, and the area-weighted RMS distance.
// Branch and bound over pieces of the source's triangles, each with its corners' distances and
// nearest target triangles. Two upper bounds on the distance of any point of a piece: the
// distance to a surface is 1-Lipschitz (no point is farther than a corner's distance plus its
// reach from that corner), and the distance to one target triangle is convex (no point is
// farther from a corner's nearest triangle than the farthest corner is from it). Best first, the
// piece of the largest bound is split in four (its edge midpoints measured) until no bound
// exceeds the largest distance found by more than `tolerance`: the maximum over the surface, not
// its vertices, to within `tolerance`. Where corners share their nearest triangle the second
// bound is exact, so flat stretches need no split. A budget of queries ends a search that would
// need more (4 per source vertex and 100 000, at most a million: surfaces that nearly coincide, whose triangles
// are of other sizes, where the distance stays within the tolerance of its maximum nearly
// everywhere); the result is then the largest distance measured, a lower bound, the best-first
// order having spent the budget on the pieces that could hide a larger one.
// The RMS integrates d^2 over each face: a triangle by its corners, a quad by its corners and
// the middle of its 0-2 diagonal (see below).
OneSided measureSurface(const Mesh& source, const std::vector<bool>& used, const TriangleGrid& target, double tolerance) {
  OneSided out;
  TriangleGrid::Stamps stamps;
  const auto& targets = target.triangles();
  struct Point {
    Vec3 p;
    double d = 0;
    std::size_t nearest = 0;  // target triangle
  };
  std::size_t hint = static_cast<std::size_t>(-1);  // queries start at a nearby point's nearest triangle
  auto measure = [&](const Vec3& p) {
    const TriangleGrid::Hit hit = target.closest(p, hint, stamps);
    hint = hit.triangle;
    out.max = std::max(out.max, std::sqrt(hit.distance2));
    return Point{p, std::sqrt(hit.distance2), hit.triangle};
  };
  const std::size_t nv = source.vertexCount();
  std::vector<Point> at(nv);
  for (std::size_t v = 0; v < nv; ++v)
    if (used[v]) at[v] = measure(source.position(v));
  struct Piece {
    std::array<Point, 3> c;
    double bound = 0;
  };
  auto bound = [&](Piece& t) {
    const std::array<Point, 3>& c = t.c;
    const double e01 = std::sqrt(dist2(c[0].p, c[1].p)), e12 = std::sqrt(dist2(c[1].p, c[2].p)), e20 = std::sqrt(dist2(c[2].p, c[0].p));
    double b = std::min({c[0].d + std::max(e01, e20), c[1].d + std::max(e01, e12), c[2].d + std::max(e12, e20)});
    for (int k = 0; k < 3; ++k) {
      const std::array<Vec3, 3>& tri = targets[c[k].nearest];
      double farthest = c[k].d;
      for (int i = 0; i < 3 && farthest < b; ++i)
        if (i != k && c[i].nearest != c[k].nearest)
          farthest = std::max(farthest, std::sqrt(dist2(c[i].p, detail::closestOnTriangle(c[i].p, tri[0], tri[1], tri[2]))));
        else if (i != k)
          farthest = std::max(farthest, c[i].d);
      b = std::min(b, farthest);
    }
    t.bound = b;
  };
  auto lower = [](const Piece& a, const Piece& b) { return a.bound < b.bound; };
  std::vector<Piece> heap;
  double area = 0, sum2 = 0, plain2 = 0;
  std::size_t samples = 0;
  for (std::size_t f = 0; f < source.faceCount(); ++f) {
    // The mean of d^2 over the face: a triangle's corners, a third each (exact for linear
    // functions); a quad's corners 1/12 each and the midpoint of its 0-2 diagonal (a point of
    // both its triangles) 2/3, the weights exact for quadratics on a parallelogram (whose centre
    // that midpoint is): corners alone miss a quad's sag, the corners of a relaxed quad mesh
    // lying on the reference.
    double faceArea = 0, corner2 = 0;
    for (int k = 0; k < source.degree; ++k) {
      const double d = at[static_cast<std::size_t>(source.corner(f, k))].d;
      corner2 += d * d;
    }
    for (int k = 1; k + 1 < source.degree; ++k) {
      Piece t{{at[static_cast<std::size_t>(source.corner(f, 0))], at[static_cast<std::size_t>(source.corner(f, k))],
               at[static_cast<std::size_t>(source.corner(f, k + 1))]}};
      faceArea += 0.5 * norm(cross(sub(t.c[1].p, t.c[0].p), sub(t.c[2].p, t.c[0].p)));
      if (std::max({t.c[0].d, t.c[1].d, t.c[2].d}) + std::sqrt(std::max({dist2(t.c[0].p, t.c[1].p), dist2(t.c[1].p, t.c[2].p),
                                                                          dist2(t.c[2].p, t.c[0].p)})) <= out.max + tolerance)
        continue;  // within reach of the maximum already (the cheapest of the bounds)
      bound(t);
      if (t.bound > out.max + tolerance) heap.push_back(t);
    }
    double mean2 = corner2 / 3;
    if (source.degree == 4) {
      const Vec3 middle = scale(add(at[static_cast<std::size_t>(source.corner(f, 0))].p, at[static_cast<std::size_t>(source.corner(f, 2))].p), 0.5);
      const double dc = measure(middle).d;
      mean2 = corner2 / 12 + 2 * dc * dc / 3;
      plain2 += dc * dc;
      ++samples;
    }
    area += faceArea;
    sum2 += faceArea * mean2;
    plain2 += corner2;
    samples += static_cast<std::size_t>(source.degree);
  }
  // Queries (three per split): 4 per vertex and 100 000, at most a million.
  std::size_t budget = std::min<std::size_t>(4 * nv + 100'000, 1'000'000);
  // Only the budget/3 pieces of the largest bounds can still be split (children only add pieces
  // above the others): the rest are dropped, whenever the heap holds twice as many, so memory
  // stays within a few budgets however many triangles come within the tolerance.
  auto trim = [&]() {
    const std::size_t keep = budget / 3 + 1;
    if (heap.size() <= 2 * keep) return;
    std::nth_element(heap.begin(), heap.begin() + static_cast<std::ptrdiff_t>(keep), heap.end(),
                     [](const Piece& a, const Piece& b) { return a.bound > b.bound; });
    heap.resize(keep);
    std::make_heap(heap.begin(), heap.end(), lower);
  };
  std::make_heap(heap.begin(), heap.end(), lower);
  trim();
  while (!heap.empty() && heap.front().bound > out.max + tolerance && budget >= 3) {
    std::pop_heap(heap.begin(), heap.end(), lower);
    const Piece t = heap.back();
    heap.pop_back();
    hint = t.c[0].nearest;
    std::array<Point, 3> mid;  // mid[i] halves edge i -> i + 1
    for (int i = 0; i < 3; ++i) mid[i] = measure(scale(add(t.c[i].p, t.c[(i + 1) % 3].p), 0.5));
    budget -= 3;
    for (Piece child : {Piece{{t.c[0], mid[0], mid[2]}}, Piece{{mid[0], t.c[1], mid[1]}}, Piece{{mid[2], mid[1], t.c[2]}},
                        Piece{{mid[0], mid[1], mid[2]}}}) {
      bound(child);
      if (child.bound > out.max + tolerance) {
        heap.push_back(child);
        std::push_heap(heap.begin(), heap.end(), lower);
      }
    }
    trim();
  }
  // (A surface of zero area: the plain mean over its faces' corners and diagonals' middles.)
  out.rms = area > 0 ? std::sqrt(sum2 / area) : samples > 0 ? std::sqrt(plain2 / static_cast<double>(samples)) : 0.0;
  return out;
}

// measureQuadMesh with `prepared` the reference's grid when the caller has one (else built here).
Result<QuadQuality> measureAll(const Mesh& quads, const Mesh* reference, const TriangleGrid* prepared) {
  if (Status s = validate(quads, "the quad mesh", false); !s) return s.error();
  if (reference != nullptr) {
    if (Status s = validate(*reference, "the reference mesh", true); !s) return s.error();
  }
  auto report = analyzeMesh(quads);
  if (!report) return report.error();

  QuadQuality q;
  q.faces = quads.faceCount();
  q.pureQuad = quads.degree == 4;
  q.closed = report->closed();
  q.manifold = report->manifold();
  q.oriented = report->oriented;
  q.genus = report->genus;
  q.boundaryLoops = report->boundaryLoops;
  q.eulerCharacteristic = report->eulerCharacteristic;

  // Distinct undirected edges with the number of faces using each.
  const int deg = quads.degree;
  std::vector<uint64_t> keys;
  keys.reserve(quads.indices.size());
  for (std::size_t f = 0; f < quads.faceCount(); ++f)
    for (int k = 0; k < deg; ++k) {
      const uint32_t a = static_cast<uint32_t>(quads.corner(f, k)), b = static_cast<uint32_t>(quads.corner(f, (k + 1) % deg));
      if (a == b) continue;
      keys.push_back((static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b));
    }
  std::sort(keys.begin(), keys.end());
  const std::size_t nv = quads.vertexCount();
  std::vector<int> valence(nv, 0);
  std::vector<bool> boundary(nv, false);
  std::vector<double> lengths;
  lengths.reserve(keys.size() / 2 + 1);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    const std::size_t a = keys[i] >> 32, b = keys[i] & 0xffffffffu;
    ++valence[a];
    ++valence[b];
    if (j - i == 1) boundary[a] = boundary[b] = true;
    lengths.push_back(std::sqrt(dist2(quads.position(a), quads.position(b))));
    i = j;
  }
  if (!lengths.empty()) {
    // Two passes: E[x^2] - E[x]^2 cancels badly for nearly equal lengths.
    double sum = 0;
    for (double len : lengths) sum += len;
    const double mean = sum / static_cast<double>(lengths.size());
    double var = 0;
    for (double len : lengths) var += (len - mean) * (len - mean);
    var /= static_cast<double>(lengths.size());
    q.edgeLengthVariation = mean > 0 ? std::sqrt(var) / mean : 0.0;
  }

  const std::vector<bool> used = referencedVertices(quads);
  for (std::size_t v = 0; v < nv; ++v) {
    if (!used[v]) continue;
    ++q.valenceHistogram[valence[v]];
    if (valence[v] == 2) ++q.valence2Vertices;
    if (boundary[v]) ++q.boundaryVertices;
    if (valence[v] != (boundary[v] ? 3 : 4)) ++q.irregularVertices;
  }

  if (q.pureQuad) {
    double devSum = 0, angMin = 180, angMax = 0, sjMin = 1;
    std::size_t bad = 0;
    for (std::size_t f = 0; f < quads.faceCount(); ++f) {
      const std::array<Vec3, 4> p = quadCornersOf(quads, f);
      for (int k = 0; k < 4; ++k) {
        const double theta = cornerAngleDeg(p, k);
        devSum += std::abs(theta - 90.0);
        angMin = std::min(angMin, theta);
        angMax = std::max(angMax, theta);
      }
      const double faceMin = detail::quadShape(p).sjMin;
      sjMin = std::min(sjMin, faceMin);
      if (faceMin < 0.3) ++bad;
    }
    const double corners = 4.0 * static_cast<double>(quads.faceCount());
    q.angleMeanDeviationDeg = devSum / corners;
    q.angleMinDeg = angMin;
    q.angleMaxDeg = angMax;
    q.scaledJacobianMin = sjMin;
    q.scaledJacobianBelow03 = static_cast<double>(bad) / static_cast<double>(quads.faceCount());
  }

  if (reference != nullptr) {
    const double diag = boundingBox(*reference).diagonal;
    if (!(diag > 0)) return Error{ErrorCode::InvalidArgument, "the reference mesh has a zero bounding-box diagonal"};

    // Quads -> reference and reference -> quads (each with its own grid and stamps), at once.
    const std::vector<bool> refUsed = referencedVertices(*reference);
    const double tolerance = kDistanceTolerance * diag;
    OneSided toRef, fromRef;
    const int threads = nv + reference->vertexCount() >= kParallelSamples ? detail::stageThreads() : 1;
    detail::forEachIndex(2, threads, [&](std::size_t side, int) {
      if (side == 0) {
        std::optional<TriangleGrid> own;
        if (!prepared) own.emplace(trianglesOf(*reference));
        toRef = measureSurface(quads, used, prepared ? *prepared : *own, tolerance);
      } else {
        const TriangleGrid quadGrid(trianglesOf(quads));
        fromRef = measureSurface(*reference, refUsed, quadGrid, tolerance);
      }
    });
    q.hausdorff = std::max(toRef.max, fromRef.max) / diag;
    q.inputToOutputMax = fromRef.max / diag;
    q.outputToInputMax = toRef.max / diag;
    q.rms = std::max(toRef.rms, fromRef.rms) / diag;
  }
  return q;
}

}  // namespace

Result<QuadQuality> measureQuadMesh(const Mesh& quads, const Mesh* reference) { return measureAll(quads, reference, nullptr); }

Result<QuadQuality> measureQuadMesh(const Mesh& quads, const ReferenceSurface& reference) {
  return measureAll(quads, &reference.mesh(), &reference.index().grid);
}

std::string qualityToJson(const QuadQuality& q, int indent) {
  using nlohmann::ordered_json;
  auto opt = [](const std::optional<double>& x) { return x ? ordered_json(*x) : ordered_json(nullptr); };
  ordered_json j;
  j["faces"] = q.faces;
  j["pure_quad"] = q.pureQuad;
  j["closed"] = q.closed;
  j["manifold"] = q.manifold;
  j["oriented"] = q.oriented;
  j["genus"] = q.genus;
  j["boundary_loops"] = q.boundaryLoops;
  j["euler_characteristic"] = q.eulerCharacteristic;
  ordered_json hist = ordered_json::object();
  for (const auto& [valence, count] : q.valenceHistogram) hist[std::to_string(valence)] = count;
  j["valence_histogram"] = hist;
  j["irregular_vertices"] = q.irregularVertices;
  j["valence2_vertices"] = q.valence2Vertices;
  j["angle_mean_deviation_deg"] = opt(q.angleMeanDeviationDeg);
  j["angle_min_deg"] = opt(q.angleMinDeg);
  j["angle_max_deg"] = opt(q.angleMaxDeg);
  j["scaled_jacobian_min"] = opt(q.scaledJacobianMin);
  j["scaled_jacobian_below_0_3"] = opt(q.scaledJacobianBelow03);
  j["edge_length_variation"] = q.edgeLengthVariation;
  j["hausdorff"] = opt(q.hausdorff);
  j["rms"] = opt(q.rms);
  j["input_to_output_max"] = opt(q.inputToOutputMax);
  j["output_to_input_max"] = opt(q.outputToInputMax);
  return j.dump(indent);
}

double meanAngleDeviationDeg(const Mesh& quads) {
  if (quads.degree != 4 || quads.faceCount() == 0) return std::nan("");
  double devSum = 0;
  for (std::size_t f = 0; f < quads.faceCount(); ++f) {
    const std::array<Vec3, 4> p = quadCornersOf(quads, f);
    for (int k = 0; k < 4; ++k) devSum += std::abs(cornerAngleDeg(p, k) - 90.0);
  }
  return devSum / (4.0 * static_cast<double>(quads.faceCount()));
}

}  // namespace eigenquad
