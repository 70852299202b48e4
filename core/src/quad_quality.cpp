#include "eigenquad/quad_quality.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "eigenquad/mesh_report.hpp"

namespace eigenquad {
namespace {

using Vec3 = std::array<double, 3>;

constexpr double kPi = 3.14159265358979323846;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
double dist2(const Vec3& a, const Vec3& b) { return dot(sub(a, b), sub(a, b)); }

// Squared distance from p to the segment ab.
double segmentDist2(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = sub(b, a);
  const double len2 = dot(ab, ab);
  double t = len2 > 0 ? dot(sub(p, a), ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return dist2(p, add(a, scale(ab, t)));
}

// Squared distance from p to the triangle abc (Ericson, Real-Time Collision Detection 5.1.5).
// A degenerate (zero-area) triangle falls back to its three edges.
double triangleDist2(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
  const Vec3 n = cross(ab, ac);
  if (dot(n, n) <= 1e-30 * std::max(dot(ab, ab) * dot(ac, ac), 1e-300))
    return std::min({segmentDist2(p, a, b), segmentDist2(p, b, c), segmentDist2(p, c, a)});
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return dist2(p, a);
  const Vec3 bp = sub(p, b);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dist2(p, b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return dist2(p, add(a, scale(ab, d1 / (d1 - d3))));
  const Vec3 cp = sub(p, c);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dist2(p, c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return dist2(p, add(a, scale(ac, d2 / (d2 - d6))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return dist2(p, add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6)))));
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return dist2(p, add(a, add(scale(ab, v), scale(ac, w))));
}

// Triangles in a uniform grid: each triangle is listed in every cell its bounding box overlaps
// (CSR layout). A query searches growing boxes of cells around the sample's cell and stops as
// soon as the best distance found is no larger than the distance to any cell not yet searched.
class TriangleGrid {
 public:
  explicit TriangleGrid(std::vector<std::array<Vec3, 3>> triangles) : tris_(std::move(triangles)) {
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
    for (;;) {
      double cells = 1;
      for (int a = 0; a < 3; ++a) cells *= std::floor(extent[a] / h_) + 1;
      if (cells <= cellBudget) break;
      h_ *= 1.25;
    }
    for (int a = 0; a < 3; ++a) dims_[a] = static_cast<int>(std::floor(extent[a] / h_)) + 1;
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
    stamp_.assign(t, 0);
  }

  // Distance from p to the nearest triangle.
  double distance(const Vec3& p) {
    ++query_;
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a) c[a] = cellOf(p[a], a);
    double best2 = std::numeric_limits<double>::infinity();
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
        if (cd2 > best2) return;
        const std::size_t ci = cellIndex(x, y, z);
        for (uint32_t k = start_[ci]; k < start_[ci + 1]; ++k) {
          const uint32_t i = items_[k];
          if (stamp_[i] == query_) continue;
          stamp_[i] = query_;
          best2 = std::min(best2, triangleDist2(p, tris_[i][0], tris_[i][1], tris_[i][2]));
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
      if (best2 <= bound * bound) break;
    }
    return std::sqrt(best2);
  }

 private:
  int cellOf(double x, int axis) const {
    const double f = std::floor((x - lo_[axis]) / h_);
    if (!(f >= 0)) return 0;
    return static_cast<int>(std::min(f, static_cast<double>(dims_[axis] - 1)));
  }
  std::size_t cellIndex(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * dims_[1] + y) * dims_[0] + x;
  }

  std::vector<std::array<Vec3, 3>> tris_;
  Vec3 lo_{};
  double h_ = 1;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<uint32_t> start_;
  std::vector<uint32_t> items_;
  std::vector<uint32_t> stamp_;
  uint32_t query_ = 0;
};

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

// The mesh's faces as triangles (a quad split along its 0-2 diagonal).
std::vector<std::array<Vec3, 3>> trianglesOf(const Mesh& m) {
  std::vector<std::array<Vec3, 3>> out;
  out.reserve(m.faceCount() * static_cast<std::size_t>(m.degree - 2));
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 1; k + 1 < m.degree; ++k)
      out.push_back({m.position(m.corner(f, 0)), m.position(m.corner(f, k)), m.position(m.corner(f, k + 1))});
  return out;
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

OneSided measure(const std::vector<Vec3>& samples, TriangleGrid& target) {
  OneSided out;
  double sum2 = 0;
  for (const Vec3& p : samples) {
    const double d = target.distance(p);
    out.max = std::max(out.max, d);
    sum2 += d * d;
  }
  out.rms = samples.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(samples.size()));
  return out;
}

}  // namespace

Result<QuadQuality> measureQuadMesh(const Mesh& quads, const Mesh* reference) {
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
      std::array<Vec3, 4> p;
      for (int k = 0; k < 4; ++k) p[k] = quads.position(quads.corner(f, k));
      std::array<Vec3, 4> cornerCross;
      std::array<double, 4> lenProduct;
      Vec3 normal{0, 0, 0};
      for (int k = 0; k < 4; ++k) {
        const Vec3 eNext = sub(p[(k + 1) % 4], p[k]), ePrev = sub(p[(k + 3) % 4], p[k]);
        cornerCross[k] = cross(eNext, ePrev);
        lenProduct[k] = norm(eNext) * norm(ePrev);
        const double c = norm(cornerCross[k]);
        if (c > 0) normal = add(normal, scale(cornerCross[k], 1.0 / c));
        const double theta = std::atan2(c, dot(eNext, ePrev)) * 180.0 / kPi;
        devSum += std::abs(theta - 90.0);
        angMin = std::min(angMin, theta);
        angMax = std::max(angMax, theta);
      }
      const double nlen = norm(normal);
      double faceMin = 1;
      for (int k = 0; k < 4; ++k) {
        const double sj = (nlen > 0 && lenProduct[k] > 0) ? dot(cornerCross[k], normal) / (nlen * lenProduct[k]) : 0.0;
        faceMin = std::min(faceMin, sj);
      }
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
    auto refReport = analyzeMesh(*reference);
    if (!refReport) return refReport.error();
    const double diag = refReport->bboxDiagonal;
    if (!(diag > 0)) return Error{ErrorCode::InvalidArgument, "the reference mesh has a zero bounding-box diagonal"};

    std::vector<Vec3> quadSamples;
    quadSamples.reserve(nv + quads.faceCount());
    for (std::size_t v = 0; v < nv; ++v)
      if (used[v]) quadSamples.push_back(quads.position(v));
    for (std::size_t f = 0; f < quads.faceCount(); ++f) {
      Vec3 c{0, 0, 0};
      for (int k = 0; k < deg; ++k) c = add(c, quads.position(quads.corner(f, k)));
      quadSamples.push_back(scale(c, 1.0 / deg));
    }
    std::vector<Vec3> refSamples;
    const std::vector<bool> refUsed = referencedVertices(*reference);
    for (std::size_t v = 0; v < reference->vertexCount(); ++v)
      if (refUsed[v]) refSamples.push_back(reference->position(v));

    TriangleGrid refGrid(trianglesOf(*reference));
    TriangleGrid quadGrid(trianglesOf(quads));
    const OneSided toRef = measure(quadSamples, refGrid);
    const OneSided fromRef = measure(refSamples, quadGrid);
    q.hausdorff = std::max(toRef.max, fromRef.max) / diag;
    q.rms = std::max(toRef.rms, fromRef.rms) / diag;
  }
  return q;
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
  return j.dump(indent);
}

}  // namespace eigenquad
