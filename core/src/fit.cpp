#include "eigenquad/fit.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "detail/parallel.hpp"
#include "detail/quad_edges.hpp"
#include "detail/quad_shape.hpp"
#include "detail/triangle_grid.hpp"
#include "detail/validate_mesh.hpp"
#include "eigenquad/mesh_report.hpp"

namespace eigenquad {

namespace {

using detail::cross;
using detail::dot;
using detail::norm;
using detail::smallestScaledJacobian;
using detail::sub;
using detail::TriangleGrid;
using detail::Vec3;

constexpr int kGuardHalvings = 8;  // then a failing quad's step of the round is undone
constexpr double kSamplesPerQuad = 4;  // reference samples per quad's area, at least
constexpr int kMaxSplit = 64;           // a reference triangle gets at most 64 x 64 samples
constexpr std::size_t kQueryBlock = 1024;  // samples a thread takes at a time for its nearest-point queries

std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

// Barycentric coordinates of y (a point of the triangle) in triangle (a, b, c); false when
// the triangle is degenerate.
bool barycentric(const Vec3& y, const Vec3& a, const Vec3& b, const Vec3& c, std::array<double, 3>& w) {
  const Vec3 v0 = sub(b, a), v1 = sub(c, a), v2 = sub(y, a);
  const double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1), d20 = dot(v2, v0), d21 = dot(v2, v1);
  const double denom = d00 * d11 - d01 * d01;
  if (!(denom > 1e-300)) return false;
  w[1] = (d11 * d20 - d01 * d21) / denom;
  w[2] = (d00 * d21 - d01 * d20) / denom;
  w[0] = 1 - w[1] - w[2];
  return true;
}

}  // namespace

Result<Mesh> fitToReference(const Mesh& quadsIn, const Mesh& referenceIn, const FitOptions& o, FitStats* stats) {
  if (o.rounds < 1 || o.rounds > kMaxFitRounds)
    return Error{ErrorCode::InvalidArgument, "fitting rounds must lie in [1, " + std::to_string(kMaxFitRounds) + "], not " + std::to_string(o.rounds)};
  if (!(o.smoothness > 0 && o.smoothness <= 1e6))
    return Error{ErrorCode::InvalidArgument, "the fitting's smoothness must lie in (0, 1e6], not " + num(o.smoothness)};
  if (!(o.maxOffset > 0 && o.maxOffset <= 10))
    return Error{ErrorCode::InvalidArgument, "the fitting's largest offset must lie in (0, 10] mean edge lengths, not " + num(o.maxOffset)};
  if (!(o.minScaledJacobian >= 0 && o.minScaledJacobian < 1))
    return Error{ErrorCode::InvalidArgument, "the fitting's smallest scaled Jacobian must lie in [0, 1), not " + num(o.minScaledJacobian)};
  if (Status st = detail::validateMesh(quadsIn, "the quad mesh", 4); !st) return st.error();
  if (Status st = detail::validateMesh(referenceIn, "the reference mesh", 3); !st) return st.error();
  // All the work in coordinates centred on the reference's box and divided by its diagonal,
  // so that no cross product over- or underflows, whatever the units.
  const BoundingBox box = boundingBox(referenceIn);
  const double diag = box.diagonal;
  const Vec3 centre{0.5 * box.min[0] + 0.5 * box.max[0], 0.5 * box.min[1] + 0.5 * box.max[1], 0.5 * box.min[2] + 0.5 * box.max[2]};
  if (!(diag > 0) || !std::isfinite(diag))
    return Error{ErrorCode::InvalidArgument, "the reference mesh has no extent (all its vertices coincide) or one too large for doubles"};
  auto normalized = [&](const Mesh& in) {
    Mesh out = in;
    for (std::size_t i = 0; i < out.positions.size(); ++i) out.positions[i] = (out.positions[i] - centre[i % 3]) / diag;
    return out;
  };
  const Mesh quads = normalized(quadsIn), reference = normalized(referenceIn);

  const std::size_t nv = quads.vertexCount(), nf = quads.faceCount();
  // Unit normals at the start positions (area-weighted: the cross product of each corner's edges).
  std::vector<Vec3> base(nv), normal(nv, Vec3{0, 0, 0});
  for (std::size_t v = 0; v < nv; ++v) base[v] = quads.position(v);
  double quadArea = 0;
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) {
      const auto v = static_cast<std::size_t>(quads.corner(f, k));
      const Vec3& p = base[v];
      const Vec3 n = cross(sub(base[quads.corner(f, (k + 1) % 4)], p), sub(base[quads.corner(f, (k + 3) % 4)], p));
      for (int a = 0; a < 3; ++a) normal[v][a] += n[a];
      quadArea += norm(n) / 4;
    }
  // Edges, their quad counts (a boundary edge has one), each vertex's mean edge length.
  auto quadEdges = detail::buildEdges(quads, "the quad mesh");
  if (!quadEdges) return quadEdges.error();
  std::vector<std::array<int32_t, 2>> edges;
  std::vector<char> fixed(nv, 0);
  std::vector<double> edgeSum(nv, 0);
  std::vector<int> edgeCount(nv, 0);
  for (std::size_t e = 0; e < quadEdges->edgeCount(); ++e) {
    const int32_t u = quadEdges->ends[2 * e], v = quadEdges->ends[2 * e + 1];
    edges.push_back({u, v});
    if (quadEdges->faceCount[e] == 1) fixed[u] = fixed[v] = 1;
    const double len = norm(sub(base[u], base[v]));
    edgeSum[u] += len, edgeSum[v] += len;
    ++edgeCount[u], ++edgeCount[v];
  }
  std::vector<double> limit(nv, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    const double len = norm(normal[v]);
    if (!(len > 0) || !std::isfinite(len) || edgeCount[v] == 0) {
      fixed[v] = 1;
    } else {
      for (double& c : normal[v]) c /= len;
      limit[v] = o.maxOffset * edgeSum[v] / edgeCount[v];
    }
  }
  // The unknowns: offsets of the free vertices.
  std::vector<int32_t> unknown(nv, -1);
  int free = 0;
  for (std::size_t v = 0; v < nv; ++v)
    if (!fixed[v]) unknown[v] = free++;
  // Samples of the reference surface, at least kSamplesPerQuad per quad's area: a triangle
  // smaller than that gives a third of its area to each of its vertices (a dense reference is
  // sampled at its vertices); a larger one is cut into m x m similar ones (m from its area),
  // a sample at each one's centroid weighted by its area. (The reference's vertices alone left
  // a quad mesh finer than a coarse reference with nothing to hold most of its vertices.)
  struct Point {
    Vec3 x;
    double weight;
  };
  std::vector<Point> points;
  const double cellArea = nf > 0 ? quadArea / static_cast<double>(nf) / kSamplesPerQuad : 0;
  double totalArea = 0;
  std::vector<double> vertexWeight(reference.vertexCount(), 0);
  for (std::size_t f = 0; f < reference.faceCount(); ++f) {
    const Vec3 a = reference.position(static_cast<std::size_t>(reference.corner(f, 0)));
    const Vec3 b = reference.position(static_cast<std::size_t>(reference.corner(f, 1)));
    const Vec3 c = reference.position(static_cast<std::size_t>(reference.corner(f, 2)));
    const double area = norm(cross(sub(b, a), sub(c, a))) / 2;
    if (!(area > 0)) continue;
    totalArea += area;
    const int m = cellArea > 0 ? static_cast<int>(std::clamp(std::ceil(std::sqrt(area / cellArea)), 1.0, double(kMaxSplit))) : 1;
    if (m == 1) {
      for (int k = 0; k < 3; ++k) vertexWeight[static_cast<std::size_t>(reference.corner(f, k))] += area / 3;
      continue;
    }
    const double w = area / (m * m);
    auto at = [&](double u, double v) {  // barycentric (1 - u - v, u, v) in units of 1/m
      u /= m, v /= m;
      return Vec3{a[0] + u * (b[0] - a[0]) + v * (c[0] - a[0]), a[1] + u * (b[1] - a[1]) + v * (c[1] - a[1]),
                  a[2] + u * (b[2] - a[2]) + v * (c[2] - a[2])};
    };
    for (int i = 0; i < m; ++i)
      for (int j = 0; i + j < m; ++j) {
        points.push_back({at(i + 1.0 / 3, j + 1.0 / 3), w});
        if (i + j + 1 < m) points.push_back({at(i + 2.0 / 3, j + 2.0 / 3), w});
      }
  }
  for (std::size_t v = 0; v < vertexWeight.size(); ++v)
    if (vertexWeight[v] > 0) points.push_back({reference.position(v), vertexWeight[v]});
  if (!(totalArea > 0)) return Error{ErrorCode::InvalidArgument, "the reference mesh has no area"};
  const double reg = o.smoothness * totalArea / static_cast<double>(std::max<std::size_t>(1, edges.size()));

  Mesh m = quads;
  std::vector<double> t(nv, 0);
  auto place = [&](std::size_t v) {
    for (int a = 0; a < 3; ++a) m.positions[3 * v + a] = base[v][a] + t[v] * normal[v][a];
  };
  std::vector<double> sjBefore(nf);
  for (std::size_t f = 0; f < nf; ++f) sjBefore[f] = std::min(smallestScaledJacobian(quads, f), o.minScaledJacobian);
  std::vector<std::size_t> hint(points.size(), static_cast<std::size_t>(-1));
  FitStats s;
  // The samples' normal residuals at the current positions: the area-weighted RMS of their
  // distances (a sample whose nearest triangle is degenerate counts with its distance and
  // stays out of the system), and the data term of the normal equations.
  struct Sample {
    std::array<int32_t, 3> vertex;
    std::array<double, 3> coefficient;
    double residual, weight;
  };
  std::vector<Sample> samples;
  struct Fit {
    double rms, farthest;  // the samples' RMS distance and largest distance, units of the diagonal
  };
  // The nearest-point queries on two threads where there are two cores (each sample's query
  // starts from its last answer, so the answers do not depend on the split), the sums in order.
  const int threads = points.size() >= 2 * kQueryBlock ? detail::stageThreads() : 1;
  std::vector<TriangleGrid::Stamps> stamps(static_cast<std::size_t>(threads));
  std::vector<TriangleGrid::Hit> hits(points.size());
  auto measure = [&]() {
    const TriangleGrid grid(detail::trianglesOf(m));  // quad f is triangles 2f (0, 1, 2) and 2f + 1 (0, 2, 3)
    detail::forEachIndex((points.size() + kQueryBlock - 1) / kQueryBlock, threads, [&](std::size_t block, int worker) {
      for (std::size_t j = block * kQueryBlock; j < std::min(points.size(), (block + 1) * kQueryBlock); ++j) {
        hits[j] = grid.closest(points[j].x, hint[j], stamps[static_cast<std::size_t>(worker)]);
        hint[j] = hits[j].triangle;
      }
    });
    samples.clear();
    double sum = 0, far2 = 0;
    for (std::size_t j = 0; j < points.size(); ++j) {
      const Vec3& x = points[j].x;
      const TriangleGrid::Hit& hit = hits[j];
      far2 = std::max(far2, hit.distance2);
      const std::array<Vec3, 3>& tri = grid.triangles()[hit.triangle];
      const Vec3 n = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
      const double len = norm(n);
      std::array<double, 3> w;
      if (!(len > 0) || !barycentric(hit.point, tri[0], tri[1], tri[2], w)) {
        sum += points[j].weight * hit.distance2;
        continue;
      }
      const Vec3 unit{n[0] / len, n[1] / len, n[2] / len};
      const std::size_t f = hit.triangle / 2;
      const bool second = hit.triangle % 2 == 1;
      const std::array<int32_t, 3> corner{m.corner(f, 0), m.corner(f, second ? 2 : 1), m.corner(f, second ? 3 : 2)};
      Sample smp{corner, {0, 0, 0}, dot(unit, sub(x, hit.point)), points[j].weight};
      for (int k = 0; k < 3; ++k) smp.coefficient[k] = w[k] * dot(normal[corner[k]], unit);
      sum += smp.weight * smp.residual * smp.residual;
      samples.push_back(smp);
    }
    return Fit{std::sqrt(sum / totalArea), std::sqrt(far2)};
  };
  std::vector<char> touched(nv, 0);
  std::vector<double> previous(nv, 0);
  Fit now = measure();
  s.rmsBefore = now.rms;
  for (int round = 0; round < o.rounds && free > 0; ++round) {
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(9 * samples.size() + 4 * edges.size() + static_cast<std::size_t>(free));
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(free);
    for (const Sample& smp : samples)
      for (int a = 0; a < 3; ++a) {
        const int32_t ia = unknown[smp.vertex[a]];
        if (ia < 0) continue;
        rhs[ia] += smp.weight * smp.coefficient[a] * smp.residual;
        for (int b = 0; b < 3; ++b) {
          const int32_t ib = unknown[smp.vertex[b]];
          if (ib >= 0 && ib <= ia) entries.emplace_back(ia, ib, smp.weight * smp.coefficient[a] * smp.coefficient[b]);
        }
      }
    for (const auto& [u, v] : edges) {
      const int32_t iu = unknown[u], iv = unknown[v];
      const double diff = t[u] - t[v];
      if (iu >= 0) entries.emplace_back(iu, iu, reg), rhs[iu] -= reg * diff;
      if (iv >= 0) entries.emplace_back(iv, iv, reg), rhs[iv] += reg * diff;
      if (iu >= 0 && iv >= 0) entries.emplace_back(std::max(iu, iv), std::min(iu, iv), -reg);
    }
    for (int i = 0; i < free; ++i) entries.emplace_back(i, i, 1e-9 * reg);  // a vertex whose neighbours are all fixed
    Eigen::SparseMatrix<double> H(free, free);
    H.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt;
    ldlt.compute(H);
    if (ldlt.info() != Eigen::Success)
      return Error{ErrorCode::NumericalFailure, "the fitting's least-squares system could not be factored (round " + std::to_string(round + 1) + ")"};
    const Eigen::VectorXd dt = ldlt.solve(rhs);
    previous = t;
    std::vector<double> step(nv, 0);
    for (std::size_t v = 0; v < nv; ++v)
      if (unknown[v] >= 0) {
        const double d = dt[unknown[v]];
        step[v] = std::isfinite(d) ? std::clamp(t[v] + d, -limit[v], limit[v]) - t[v] : 0.0;
        t[v] += step[v];
        place(v);
      }
    // Validity guard: no quad below min(its value before, minScaledJacobian). This round's step
    // of a failing quad's corners is halved, then undone; a failing quad always has a corner
    // with a step left (with none, it is as after the last round, which passed), so it ends.
    std::fill(touched.begin(), touched.end(), 0);
    for (int pass = 0;; ++pass) {
      bool any = false;
      for (std::size_t f = 0; f < nf; ++f) {
        if (smallestScaledJacobian(m, f) >= sjBefore[f]) continue;
        any = true;
        for (int k = 0; k < 4; ++k) {
          const auto v = static_cast<std::size_t>(m.corner(f, k));
          if (step[v] == 0) continue;
          step[v] = pass >= kGuardHalvings ? 0.0 : 0.5 * step[v];
          t[v] = previous[v] + step[v];
          touched[v] = 1;
          place(v);
        }
      }
      if (!any) break;
    }
    s.limitedVertices = static_cast<int>(std::count(touched.begin(), touched.end(), 1));
    ++s.rounds;
    // The farthest sample is what the fit is for (the Hausdorff distance): a round that brings
    // it closer, by at least kFitFarthestGain of it, is kept unless the RMS ends more than the
    // slack above the fit's start (the closest points moved more than the linearization
    // foresaw); one that leaves it farther is undone even when the mean falls (a least-squares
    // step may trade a larger maximum for a smaller mean, e.g. after snapping has pulled the
    // quads onto the tips: bunny00's second round, 0.459 -> 0.464 % for 1.7 % less RMS). An
    // undone round ends the fit.
    const Fit next = measure();
    const bool closerFarthest = next.farthest < now.farthest * (1 - kFitFarthestGain) && next.rms <= s.rmsBefore * (1 + kFitRmsSlack);
    const bool closerMean = next.rms < now.rms && next.farthest <= now.farthest;
    if (!closerFarthest && !closerMean) {
      t = previous;
      for (std::size_t v = 0; v < nv; ++v) place(v);
      break;
    }
    now = next;
  }
  s.rmsAfter = now.rms;
  for (std::size_t v = 0; v < nv; ++v) s.maxOffset = std::max(s.maxOffset, std::abs(t[v]));
  if (stats) *stats = s;
  // Back to the input's coordinates: the moved vertices from their offsets, the others as given.
  Mesh out = quadsIn;
  for (std::size_t v = 0; v < nv; ++v)
    if (t[v] != 0)
      for (int a = 0; a < 3; ++a) out.positions[3 * v + a] = quadsIn.positions[3 * v + a] + t[v] * diag * normal[v][a];
  return out;
}

}  // namespace eigenquad
