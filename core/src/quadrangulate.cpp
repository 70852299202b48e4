#include "eigenquad/quadrangulate.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "detail/parallel.hpp"
#include "detail/cell_disk.hpp"

namespace eigenquad {
namespace {

using Vec3 = std::array<double, 3>;

std::string str(long v) { return std::to_string(v); }

Vec3 nodePos(const OptimizedComplex& b, int32_t n) {
  const double* p = &b.positions[3 * static_cast<std::size_t>(n)];
  return {p[0], p[1], p[2]};
}
double dist(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

// tan(a / 2) of the angle a at corner a of triangle (a, b, c), without trigonometry: with
// s = |u x v| and c = u . v (u, v the edges from a), tan(a / 2) = s / (|u||v| + c) =
// (|u||v| - c) / s, whichever does not cancel (bunny00's cells: atan2 and tan were a tenth of
// the parameterization). A straight corner (s = 0, c < 0) gives tan(pi / 2) in doubles, as
// tan(atan2(0, c) / 2) does.
double halfAngleTan(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const Vec3 x{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double s = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  const double co = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  const double lengths = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (co >= 0) return lengths + co > 0 ? s / (lengths + co) : 0.0;
  return s > 0 ? (lengths - co) / s : std::tan(0.5 * std::atan2(0.0, co));
}

// The point at arc-length fraction t of a polyline; with `start`, also the index of the polyline
// point that begins the segment it lies on (the first or last point at the ends).
Vec3 alongPolyline(const std::vector<Vec3>& p, const std::vector<double>& cumulative, double t, std::size_t* start = nullptr) {
  const double target = t * cumulative.back();
  const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), target);
  std::size_t i = static_cast<std::size_t>(it - cumulative.begin());
  if (start) *start = i == 0 ? 0 : std::min(i, p.size()) - 1;
  if (i == 0) return p.front();
  if (i >= p.size()) return p.back();
  const double seg = cumulative[i] - cumulative[i - 1];
  const double f = seg > 0 ? (target - cumulative[i - 1]) / seg : 0.0;
  return {p[i - 1][0] + f * (p[i][0] - p[i - 1][0]), p[i - 1][1] + f * (p[i][1] - p[i - 1][1]), p[i - 1][2] + f * (p[i][2] - p[i - 1][2])};
}

// Removes every vertex with exactly two incident quads (a doublet: a valence-2 extremum, or a
// vertex left with valence 2 by an earlier removal) by merging its two quads
// (M, a, q, b) + (M, b, q', a) -> (a, q, b, q'), which keeps the orientation and the surface
// closed. Unused vertices are then dropped. Returns the number of vertices removed.
int collapseDoublets(QuadMesh& m) {
  std::vector<int32_t>& F = m.mesh.indices;
  const std::size_t nv = m.vertexKind.size(), nf = F.size() / 4;
  std::vector<std::vector<int32_t>> faces(nv);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 4; ++k) faces[F[4 * f + k]].push_back(static_cast<int32_t>(f));
  std::vector<char> deadFace(nf, 0), deadVertex(nv, 0);
  std::vector<int32_t> work;
  bool unreferenced = false;
  for (std::size_t v = 0; v < nv; ++v) {
    if (faces[v].size() == 2) work.push_back(static_cast<int32_t>(v));
    unreferenced = unreferenced || faces[v].empty();
  }
  auto rotated = [&](int32_t f, int32_t v, int32_t q[4]) {
    int k = 0;
    while (k < 4 && F[4 * f + k] != v) ++k;
    for (int i = 0; i < 4; ++i) q[i] = F[4 * f + (k + i) % 4];
    return k < 4;
  };
  int removed = 0;
  while (!work.empty()) {
    const int32_t M = work.back();
    work.pop_back();
    if (deadVertex[M] || faces[M].size() != 2) continue;
    const int32_t A = faces[M][0], B = faces[M][1];
    int32_t a[4], b[4];
    if (!rotated(A, M, a) || !rotated(B, M, b) || b[1] != a[3] || b[3] != a[1]) continue;
    const int32_t merged[4] = {a[1], a[2], a[3], b[2]};
    bool distinct = true;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) distinct = distinct && merged[i] != merged[j];
    if (!distinct) continue;
    std::copy(merged, merged + 4, &F[4 * static_cast<std::size_t>(A)]);
    deadFace[B] = 1;
    deadVertex[M] = 1;
    faces[M].clear();
    for (int32_t v : {a[1], a[3]}) {
      auto& list = faces[v];
      list.erase(std::remove(list.begin(), list.end(), B), list.end());
      if (list.size() == 2) work.push_back(v);
    }
    std::replace(faces[b[2]].begin(), faces[b[2]].end(), B, A);
    ++removed;
  }
  if (removed == 0 && !unreferenced) return 0;
  for (std::size_t v = 0; v < nv; ++v)
    if (faces[v].empty()) deadVertex[v] = 1;
  std::vector<int32_t> newIndex(nv, -1);
  std::vector<double> positions;
  std::vector<QuadVertexKind> kinds;
  std::vector<int32_t> hints;
  for (std::size_t v = 0; v < nv; ++v)
    if (!deadVertex[v]) {
      newIndex[v] = static_cast<int32_t>(kinds.size());
      kinds.push_back(m.vertexKind[v]);
      hints.push_back(m.faceHint[v]);
      positions.insert(positions.end(), &m.mesh.positions[3 * v], &m.mesh.positions[3 * v] + 3);
    }
  std::vector<int32_t> indices;
  std::vector<int32_t> faceCell;
  for (std::size_t f = 0; f < nf; ++f) {
    if (deadFace[f]) continue;
    for (int k = 0; k < 4; ++k) indices.push_back(newIndex[F[4 * f + k]]);
    faceCell.push_back(m.faceCell[f]);
  }
  for (int32_t& v : m.criticalVertex) v = v >= 0 ? newIndex[v] : -1;
  m.mesh.positions = std::move(positions);
  m.mesh.indices = std::move(indices);
  m.vertexKind = std::move(kinds);
  m.faceHint = std::move(hints);
  m.faceCell = std::move(faceCell);
  return removed;
}

// The triangulation of a cell that its parameterization solves on. The work mesh has six
// sub-triangles per mesh face (Subdivision): the face's corners, its three edge midpoints and
// its centre. Where the arcs are far, that is six times the unknowns the map needs. So a face
// whose six sub-triangles all lie in the cell, unchanged by the optimizer's splits and with no
// arc along their inner edges (spokes and half dual edges), becomes one polygon: its three
// corners and the midpoints its neighbour across the edge still uses (the neighbour is not
// such a face of this cell, or a half-edge is on an arc), fanned out from a kept midpoint (or
// the face itself when none is kept). The polygon is convex and lies in the face's plane, no
// three of its fan's corners are collinear, so the mean value weights stay positive and the
// map one-to-one; the centres and the dropped midpoints are no longer unknowns. Faces near
// the arcs keep their sub-triangles, so the cell's boundary is the same. Returns 3 local
// vertices of `disk` per triangle. `where` (per sub-triangle) and `coarse` (per mesh face)
// are -1 on entry and on return.
std::vector<int32_t> cellTriangulation(const OptimizedComplex& base, const std::vector<int32_t>& cellTris, const detail::CellDisk& disk,
                                       int32_t cell, std::vector<int32_t>& where, std::vector<int32_t>& coarse) {
  const int32_t* T = base.triangles.data();
  const int32_t faces = base.meshFaces;
  const std::size_t subs = base.triangles.size() / 3;
  for (std::size_t k = 0; k < cellTris.size(); ++k) where[cellTris[k]] = static_cast<int32_t>(k);
  std::vector<int32_t> mine;
  for (int32_t t : cellTris) {
    if (t % 6 != 0 || t / 6 >= faces || static_cast<std::size_t>(t) + 5 >= subs) continue;
    bool ok = true;
    for (int j = 0; j < 6 && ok; ++j) {
      const int32_t s = t + j;
      ok = where[s] >= 0 && T[3 * s + 2] == T[3 * t + 2] && base.arcEdge[3 * s + 1] == 0 && base.arcEdge[3 * s + 2] == 0;
    }
    for (int k = 0; k < 3 && ok; ++k) {
      const int32_t s0 = t + 2 * k, s1 = s0 + 1, next = t + 2 * ((k + 1) % 3);
      ok = T[3 * s0 + 1] == T[3 * s1] && T[3 * s1 + 1] == T[3 * next];
    }
    if (!ok) continue;
    coarse[t / 6] = cell;
    mine.push_back(t / 6);
  }
  std::vector<int32_t> out;
  out.reserve(3 * cellTris.size());
  for (std::size_t k = 0; k < cellTris.size(); ++k) {
    const int32_t t = cellTris[k];
    if (t / 6 < faces && coarse[t / 6] == cell) continue;
    out.insert(out.end(), disk.tris.begin() + 3 * static_cast<std::ptrdiff_t>(k), disk.tris.begin() + 3 * static_cast<std::ptrdiff_t>(k) + 3);
  }
  auto local = [&](int32_t sub, int corner) { return disk.tris[3 * static_cast<std::size_t>(where[sub]) + corner]; };
  for (int32_t f : mine) {
    int32_t polygon[6], n = 0, firstMid = -1;
    for (int k = 0; k < 3; ++k) {
      const int32_t s0 = 6 * f + 2 * k, s1 = s0 + 1;
      polygon[n++] = local(s0, 0);
      const int32_t n0 = base.adjacency[3 * s0], n1 = base.adjacency[3 * s1];
      const bool drop = base.arcEdge[3 * s0] == 0 && base.arcEdge[3 * s1] == 0 && n0 >= 0 && n1 >= 0 && n0 / 6 == n1 / 6 &&
                        n0 / 6 < faces && coarse[n0 / 6] == cell;
      if (drop) continue;
      if (firstMid < 0) firstMid = n;
      polygon[n++] = local(s0, 1);
    }
    if (firstMid < 0) {
      out.insert(out.end(), polygon, polygon + 3);
      continue;
    }
    for (int i = 1; i + 1 < n; ++i) {
      out.push_back(polygon[firstMid]);
      out.push_back(polygon[(firstMid + i) % n]);
      out.push_back(polygon[(firstMid + i + 1) % n]);
    }
  }
  for (int32_t f : mine) coarse[f] = -1;
  for (int32_t t : cellTris) where[t] = -1;
  return out;
}

}  // namespace

Result<CellParameterization> parameterizeCells(const OptimizedComplex& base) {
  const std::size_t tris = base.triangles.size() / 3;
  if (base.cellOfTriangle.size() != tris || base.arcEdge.size() != 3 * tris || base.adjacency.size() != 3 * tris)
    return Error{ErrorCode::InvalidArgument, "the base complex is incomplete (it was not made by optimizeComplex)"};
  std::vector<int32_t> critical(base.positions.size() / 3, -1);
  for (std::size_t p = 0; p < base.criticalPoints.size(); ++p) critical[base.criticalPoints[p].node] = static_cast<int32_t>(p);
  std::vector<std::vector<int32_t>> members(base.cells.size());
  for (std::size_t t = 0; t < tris; ++t) {
    const int32_t c = base.cellOfTriangle[t];
    if (c < 0 || static_cast<std::size_t>(c) >= base.cells.size())
      return Error{ErrorCode::InvalidArgument, "sub-triangle " + str(static_cast<long>(t)) + " has no cell"};
    members[c].push_back(static_cast<int32_t>(t));
  }
  // Cells are independent: two threads where there are two cores (each with its own scratch;
  // the same patches as one thread's), the first failing cell's error reported.
  const int threads = base.cells.size() >= 2 ? detail::stageThreads() : 1;
  struct Scratch {
    std::vector<int32_t> scratch, where, coarse, nodeLocal;
  };
  std::vector<Scratch> work(static_cast<std::size_t>(threads));
  CellParameterization out;
  out.patches.resize(base.cells.size());
  auto parameterizeCell = [&](std::size_t c, Scratch& own) -> Status {
    if (own.scratch.empty()) {
      own.scratch.assign(tris, -1);
      own.where.assign(tris, -1);
      own.coarse.assign(static_cast<std::size_t>(std::max(0, base.meshFaces)), -1);
      own.nodeLocal.assign(base.positions.size() / 3, -1);
    }
    std::vector<int32_t>&scratch = own.scratch, &where = own.where, &coarse = own.coarse;
    const detail::CellDisk d = detail::buildCellDisk(members[c], base.triangles.data(), base.adjacency.data(), base.arcEdge.data(),
                                                     scratch, [&](int32_t n) { return critical[n] >= 0; }, &own.nodeLocal);
    if (!d.disk || d.cornerAt.size() != 4)
      return Error{ErrorCode::Internal, "check failed: cell " + str(static_cast<long>(c)) + " is not a disk with 4 corners"};
    const BaseCell& cell = base.cells[c];
    const std::size_t m = d.loop.size();
    std::size_t c0 = 0;
    while (c0 < 4 && critical[d.localNode[d.loop[d.cornerAt[c0]]]] != cell.minimum) ++c0;
    if (c0 == 4) return Error{ErrorCode::Internal, "check failed: cell " + str(static_cast<long>(c)) + " does not touch its minimum"};
    CellPatch& patch = out.patches[c];
    // The local vertices the cell's triangulation uses, renumbered in their order.
    patch.triangles = cellTriangulation(base, members[c], d, static_cast<int32_t>(c), where, coarse);
    std::vector<int32_t> renumber(d.localNode.size(), -1);
    for (int32_t& v : patch.triangles) {
      if (renumber[v] < 0) {
        renumber[v] = static_cast<int32_t>(patch.nodes.size());
        patch.nodes.push_back(d.localNode[v]);
      }
      v = renumber[v];
    }
    std::vector<int32_t> loop(m);
    for (std::size_t i = 0; i < m; ++i) {
      loop[i] = renumber[d.loop[i]];
      if (loop[i] < 0) return Error{ErrorCode::Internal, "check failed: the triangulation of cell " + str(static_cast<long>(c)) + " lost a boundary vertex"};
    }
    const std::size_t nv = patch.nodes.size();
    patch.uv.assign(2 * nv, 0.0);
    std::vector<char> onBoundary(nv, 0);
    // Boundary: side k from corner k to corner k + 1, by arc length.
    static const double kFrom[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int k = 0; k < 4; ++k) {
      const std::size_t from = static_cast<std::size_t>(d.cornerAt[(c0 + k) % 4]);
      std::size_t to = static_cast<std::size_t>(d.cornerAt[(c0 + k + 1) % 4]);
      if (to <= from) to += m;
      std::vector<double> cum(1, 0.0);
      for (std::size_t pos = from + 1; pos <= to; ++pos)
        cum.push_back(cum.back() + dist(nodePos(base, patch.nodes[loop[(pos - 1) % m]]), nodePos(base, patch.nodes[loop[pos % m]])));
      const double total = cum.back() > 0 ? cum.back() : 1.0;
      const double* a = kFrom[k];
      const double* b = kFrom[(k + 1) % 4];
      for (std::size_t pos = from; pos < to; ++pos) {
        const double t = cum[pos - from] / total;
        const int32_t v = loop[pos % m];
        patch.uv[2 * v] = a[0] + t * (b[0] - a[0]);
        patch.uv[2 * v + 1] = a[1] + t * (b[1] - a[1]);
        onBoundary[v] = 1;
      }
    }
    // Interior: symmetrized mean value weights s_ij = (w_ij + w_ji) / 2 with Floater's
    // w_ij = (tan(a/2) + tan(b/2)) / |x_i - x_j| (a, b the angles at i beside edge ij). They are
    // positive, so every interior node is a convex combination of its neighbours and the map
    // onto the (convex) square is one-to-one (Floater 2003); being symmetric, the system is
    // solved by a sparse Cholesky factorization, several times faster than the LU of plain MVC.
    std::vector<int32_t> unknown(nv, -1);
    int32_t n = 0;
    for (std::size_t v = 0; v < nv; ++v)
      if (!onBoundary[v]) unknown[v] = n++;
    if (n == 0) return Status::success();
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(static_cast<std::size_t>(14 * n));
    Eigen::VectorXd bu = Eigen::VectorXd::Zero(n), bv = Eigen::VectorXd::Zero(n);
    const std::size_t nt = patch.triangles.size() / 3;
    std::vector<double> diag(static_cast<std::size_t>(n), 0.0);
    auto couple = [&](int32_t i, int32_t j, double w) {  // half of w_ij into s_ij = s_ji
      const int32_t ui = unknown[i], uj = unknown[j];
      if (ui >= 0) diag[ui] += w;
      if (uj >= 0) diag[uj] += w;
      if (ui >= 0 && uj >= 0) {
        entries.emplace_back(std::max(ui, uj), std::min(ui, uj), -w);  // lower triangle
      } else if (ui >= 0) {
        bu[ui] += w * patch.uv[2 * j];
        bv[ui] += w * patch.uv[2 * j + 1];
      } else if (uj >= 0) {
        bu[uj] += w * patch.uv[2 * i];
        bv[uj] += w * patch.uv[2 * i + 1];
      }
    };
    for (std::size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) {
        const int32_t i = patch.triangles[3 * t + k], j = patch.triangles[3 * t + (k + 1) % 3], l = patch.triangles[3 * t + (k + 2) % 3];
        if (unknown[i] < 0 && unknown[j] < 0 && unknown[l] < 0) continue;
        const Vec3 xi = nodePos(base, patch.nodes[i]), xj = nodePos(base, patch.nodes[j]), xl = nodePos(base, patch.nodes[l]);
        const double h = halfAngleTan(xi, xj, xl);
        for (int32_t other : {j, l}) {
          const double len = dist(xi, other == j ? xj : xl);
          double w = len > 0 ? h / len : 0.0;
          if (!std::isfinite(w) || w <= 0) w = 1e-12;  // a degenerate corner: keep the weight positive
          couple(i, other, 0.5 * w);
        }
      }
    for (int32_t i = 0; i < n; ++i) entries.emplace_back(i, i, diag[i]);
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(entries.begin(), entries.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt;
    ldlt.compute(A);
    if (ldlt.info() != Eigen::Success)
      return Error{ErrorCode::NumericalFailure, "the mean value system of cell " + str(static_cast<long>(c)) + " cannot be factored"};
    const Eigen::VectorXd u = ldlt.solve(bu), v = ldlt.solve(bv);
    for (std::size_t x = 0; x < nv; ++x) {
      if (unknown[x] < 0) continue;
      const double uu = u[unknown[x]], vv = v[unknown[x]];
      if (!std::isfinite(uu) || !std::isfinite(vv))
        return Error{ErrorCode::NumericalFailure, "the parameterization of cell " + str(static_cast<long>(c)) + " is not finite"};
      patch.uv[2 * x] = std::clamp(uu, 0.0, 1.0);
      patch.uv[2 * x + 1] = std::clamp(vv, 0.0, 1.0);
    }
    return Status::success();
  };
  if (Status st = detail::eachItem(base.cells.size(), threads, [&](std::size_t c, int worker) { return parameterizeCell(c, work[static_cast<std::size_t>(worker)]); });
      !st)
    return st.error();
  return out;
}

Result<QuadMesh> resampleCells(const OptimizedComplex& base, const CellParameterization& param, int d) {
  if (d < 1 || d > 256) return Error{ErrorCode::InvalidArgument, "the grid resolution d must lie in [1, 256], not " + str(d)};
  const std::size_t cells = base.cells.size();
  if (param.patches.size() != cells)
    return Error{ErrorCode::InvalidArgument, "the parameterization has " + str(static_cast<long>(param.patches.size())) + " patches for " +
                                                 str(static_cast<long>(cells)) + " cells"};
  const double quads = static_cast<double>(cells) * d * d;
  if (quads > 5e7) return Error{ErrorCode::InvalidArgument, "d = " + str(d) + " would make " + str(static_cast<long>(quads)) + " quads (limit 50 million)"};

  QuadMesh out;
  out.d = d;
  // A face of the input mesh at each subdivision node (the face of the first of its six
  // sub-triangles found; sub-triangles an optimizer split appended give none).
  std::vector<int32_t> nodeFace(base.positions.size() / 3, -1);
  const std::size_t meshSubTriangles = std::min(6 * static_cast<std::size_t>(std::max(base.meshFaces, 0)), base.triangles.size() / 3);
  for (std::size_t t = 0; t < meshSubTriangles; ++t)
    for (int k = 0; k < 3; ++k) {
      int32_t& face = nodeFace[static_cast<std::size_t>(base.triangles[3 * t + k])];
      if (face < 0) face = static_cast<int32_t>(t / 6);
    }
  std::vector<double>& P = out.mesh.positions;
  auto addVertex = [&](const Vec3& p, QuadVertexKind kind, int32_t node) {
    P.insert(P.end(), p.begin(), p.end());
    out.faceHint.push_back(nodeFace[static_cast<std::size_t>(node)]);
    out.vertexKind.push_back(kind);
    return static_cast<int32_t>(out.vertexKind.size() - 1);
  };
  for (const BaseCriticalPoint& cp : base.criticalPoints) {
    const QuadVertexKind kind = cp.type == CriticalType::Minimum ? QuadVertexKind::Minimum
                                : cp.type == CriticalType::Saddle ? QuadVertexKind::Saddle
                                                                  : QuadVertexKind::Maximum;
    out.criticalVertex.push_back(addVertex(nodePos(base, cp.node), kind, cp.node));
  }
  // Arc samples k = 1 .. d-1 from the saddle.
  std::vector<int32_t> arcFirst(base.arcs.size(), -1);
  for (std::size_t a = 0; a < base.arcs.size(); ++a) {
    const BaseArc& arc = base.arcs[a];
    std::vector<Vec3> pts;
    std::vector<double> cum;
    for (int32_t n : arc.nodes) {
      pts.push_back(nodePos(base, n));
      cum.push_back(cum.empty() ? 0.0 : cum.back() + dist(pts[pts.size() - 2], pts.back()));
    }
    arcFirst[a] = static_cast<int32_t>(out.vertexKind.size());
    for (int k = 1; k < d; ++k) {
      std::size_t start = 0;  // the node beginning the sample's segment
      const Vec3 sample = alongPolyline(pts, cum, static_cast<double>(k) / d, &start);
      addVertex(sample, QuadVertexKind::Arc, arc.nodes[start]);
    }
  }
  auto arcVertex = [&](int32_t arc, int k) { return arcFirst[arc] + k - 1; };

  // Cells are independent: two threads where there are two cores and enough quads. Cell c's
  // (d - 1)^2 interior points and its quads have fixed places (the cells' counts before it), so
  // the vertex and face numbers are the ones of one thread going through the cells in order.
  auto slitTips = [&](const BaseCell& cell) {  // quads left out below (at d = 1 both tips are the one quad)
    const bool far = cell.sideArc[1] == cell.sideArc[2], near = cell.sideArc[3] == cell.sideArc[0];
    return d == 1 ? (far || near ? 1 : 0) : (far ? 1 : 0) + (near ? 1 : 0);
  };
  const std::size_t firstInterior = out.vertexKind.size(), inner = d > 1 ? static_cast<std::size_t>(d - 1) * (d - 1) : 0;
  std::vector<std::size_t> quadStart(cells + 1, 0);
  for (std::size_t c = 0; c < cells; ++c) quadStart[c + 1] = quadStart[c] + static_cast<std::size_t>(d) * d - slitTips(base.cells[c]);
  P.resize(3 * (firstInterior + cells * inner));
  out.vertexKind.resize(firstInterior + cells * inner, QuadVertexKind::Interior);
  out.faceHint.resize(firstInterior + cells * inner, -1);
  out.mesh.indices.resize(4 * quadStart[cells]);
  out.faceCell.resize(quadStart[cells]);
  const int threads = cells >= 2 && quads >= 4096 ? detail::stageThreads() : 1;
  std::vector<std::vector<int32_t>> grids(static_cast<std::size_t>(threads), std::vector<int32_t>(static_cast<std::size_t>(d + 1) * (d + 1)));
  auto resampleCell = [&](std::size_t c, std::vector<int32_t>& grid) -> Status {
    const BaseCell& cell = base.cells[c];
    const CellPatch& patch = param.patches[c];
    auto at = [&](int i, int j) -> int32_t& { return grid[static_cast<std::size_t>(j) * (d + 1) + i]; };
    at(0, 0) = out.criticalVertex[cell.minimum];
    at(d, 0) = out.criticalVertex[cell.saddleA];
    at(d, d) = out.criticalVertex[cell.maximum];
    at(0, d) = out.criticalVertex[cell.saddleB];
    for (int k = 1; k < d; ++k) {
      at(k, 0) = arcVertex(cell.sideArc[0], d - k);
      at(d, k) = arcVertex(cell.sideArc[1], k);
      at(k, d) = arcVertex(cell.sideArc[2], k);
      at(0, k) = arcVertex(cell.sideArc[3], d - k);
    }
    if (d > 1) {
      // Bucket grid over the parameterized triangles.
      const std::size_t nt = patch.triangles.size() / 3;
      const int B = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(nt) / 2)));
      std::vector<std::vector<int32_t>> bucket(static_cast<std::size_t>(B) * B);
      auto cellOf = [&](double x) { return std::clamp(static_cast<int>(x * B), 0, B - 1); };
      for (std::size_t t = 0; t < nt; ++t) {
        double lo[2] = {1, 1}, hi[2] = {0, 0};
        for (int k = 0; k < 3; ++k)
          for (int a = 0; a < 2; ++a) {
            const double x = patch.uv[2 * patch.triangles[3 * t + k] + a];
            lo[a] = std::min(lo[a], x);
            hi[a] = std::max(hi[a], x);
          }
        for (int y = cellOf(lo[1]); y <= cellOf(hi[1]); ++y)
          for (int x = cellOf(lo[0]); x <= cellOf(hi[0]); ++x) bucket[static_cast<std::size_t>(y) * B + x].push_back(static_cast<int32_t>(t));
      }
      auto locate = [&](double u, double v, const std::vector<int32_t>& candidates, double& best, std::size_t& bestT, double bary[3]) {
        for (int32_t t : candidates) {
          const double* a = &patch.uv[2 * patch.triangles[3 * t]];
          const double* b = &patch.uv[2 * patch.triangles[3 * t + 1]];
          const double* e = &patch.uv[2 * patch.triangles[3 * t + 2]];
          const double det = (b[0] - a[0]) * (e[1] - a[1]) - (e[0] - a[0]) * (b[1] - a[1]);
          if (!(std::abs(det) > 1e-300)) continue;
          const double l1 = ((u - a[0]) * (e[1] - a[1]) - (e[0] - a[0]) * (v - a[1])) / det;
          const double l2 = ((b[0] - a[0]) * (v - a[1]) - (u - a[0]) * (b[1] - a[1])) / det;
          const double l0 = 1 - l1 - l2;
          const double worst = std::min({l0, l1, l2});
          if (worst > best) {
            best = worst;
            bestT = static_cast<std::size_t>(t);
            bary[0] = l0, bary[1] = l1, bary[2] = l2;
          }
        }
      };
      std::vector<int32_t> all(nt);
      for (std::size_t t = 0; t < nt; ++t) all[t] = static_cast<int32_t>(t);
      for (int j = 1; j < d; ++j)
        for (int i = 1; i < d; ++i) {
          const double u = static_cast<double>(i) / d, v = static_cast<double>(j) / d;
          double best = -std::numeric_limits<double>::infinity(), bary[3] = {0, 0, 0};
          std::size_t bestT = 0;
          locate(u, v, bucket[static_cast<std::size_t>(cellOf(v)) * B + cellOf(u)], best, bestT, bary);
          if (best < -1e-9) locate(u, v, all, best, bestT, bary);
          if (best < -1e-6)
            return Error{ErrorCode::Internal, "check failed: grid point (" + str(i) + ", " + str(j) + ") of cell " + str(static_cast<long>(c)) +
                                                  " lies in no parameterized triangle"};
          Vec3 p{0, 0, 0};
          for (int k = 0; k < 3; ++k) {
            const Vec3 x = nodePos(base, patch.nodes[patch.triangles[3 * bestT + k]]);
            for (int a = 0; a < 3; ++a) p[a] += bary[k] * x[a];
          }
          const std::size_t vertex = firstInterior + c * inner + static_cast<std::size_t>(j - 1) * (d - 1) + (i - 1);
          for (int a = 0; a < 3; ++a) P[3 * vertex + a] = p[a];
          out.faceHint[vertex] = nodeFace[static_cast<std::size_t>(patch.nodes[patch.triangles[3 * bestT]])];
          at(i, j) = static_cast<int32_t>(vertex);
        }
    }
    std::size_t face = quadStart[c];
    for (int j = 0; j < d; ++j)
      for (int i = 0; i < d; ++i) {
        const int32_t q[4] = {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
        // The tip of a slit (an extremum reached by one arc, whose cell's sides 1 and 2 are
        // that arc): the corner quad is (P, a, M, a). It is left out; M then belongs to no
        // face and is dropped, and the doublets it leaves are collapsed below.
        if (i == d - 1 && j == d - 1 && cell.sideArc[1] == cell.sideArc[2]) continue;
        if (i == 0 && j == 0 && cell.sideArc[3] == cell.sideArc[0]) continue;
        for (int a = 0; a < 4; ++a)
          for (int b = a + 1; b < 4; ++b)
            if (q[a] == q[b])
              return Error{ErrorCode::Internal, "check failed: quad (" + str(i) + ", " + str(j) + ") of cell " + str(static_cast<long>(c)) +
                                                    " repeats a vertex"};
        std::copy(q, q + 4, &out.mesh.indices[4 * face]);
        out.faceCell[face++] = static_cast<int32_t>(c);
      }
    return Status::success();
  };
  if (Status st = detail::eachItem(cells, threads, [&](std::size_t c, int worker) { return resampleCell(c, grids[static_cast<std::size_t>(worker)]); }); !st)
    return st.error();
  out.mesh.degree = 4;
  out.collapsedDoublets = collapseDoublets(out);
  return out;
}

}  // namespace eigenquad
