// eigenquad/fit.hpp: fitting a quad mesh to the surface it approximates, by moving its vertices
// along their normals (after the relaxation and feature snapping; beyond the paper).
//
// Why. A relaxed quad mesh has every vertex on the input surface, so on a curved part each
// quad is a chord: it lies wholly inside a convex bulge (outside a concave one), and the input
// points farthest from it sit mid-quad, at about h^2 / (8 r) for quads of size h on a radius r.
// Vertices a little off the surface halve that: the error is then shared between the
// vertices (outside) and the quads' middles (inside), as in Hoppe et al.'s mesh optimization
// (1993), whose distance energy this is, with the connectivity and the tangential positions
// kept.
//
// What. Each vertex v moves to p_v = q_v + t_v n_v (q_v its position before, n_v its unit
// normal there, area-weighted over its quads; t_v a signed offset). The offsets minimize
//     E(t) = sum_j a_j (n_j . (x_j - y_j(t)))^2  +  lambda (A / |E|) sum_edges (t_u - t_v)^2
// over samples x_j of the reference surface with weights a_j (A their sum), y_j(t) the closest
// point of x_j on the quad mesh (each quad split along its 0-2 diagonal, as the quality report
// measures it) and n_j that triangle's unit normal; the second term keeps neighbouring offsets
// alike (lambda = `smoothness`, dimensionless). The samples cover the reference at least 4 per
// quad's area: a triangle smaller than a quarter quad gives a third of its area to each of its
// vertices, a larger one is cut into m x m and sampled at their centroids (vertices alone left
// a quad mesh finer than a coarse reference with nothing to hold most of its vertices, and its
// output -> input distance grew). With the closest points held, E is quadratic: one sparse
// symmetric positive definite solve (LDL^T) per round, then the closest points are found
// again; up to `rounds` of these. A round is kept when it brings the farthest sample closer (by
// kFitFarthestGain of it at least) and leaves the RMS distance at most kFitRmsSlack above the
// fit's start, or brings the RMS down without the farthest growing; any other is undone (and
// the last). Safeguards: |t_v| <= maxOffset x the mean length of v's edges; a quad
// whose smallest corner scaled Jacobian falls below min(its value before, minScaledJacobian)
// has its corners' steps of the round halved until it does not (at most 8 times, then undone);
// boundary vertices (an edge with one quad) and vertices without a normal keep t = 0. The work
// is done in coordinates centred on the reference's box and divided by its diagonal, so any
// magnitude of coordinates gives the same fit.
// Cost: per round a triangle grid over the quads, one closest-point query per sample and a
// factorization of the quad mesh's vertex graph (O(n^1.5)); bunny00 at 10k quads against its
// 37.7k vertices (74.6k samples): about 0.15 s for 3 rounds.
// Preconditions: a quad mesh (degree 4) and a triangle reference with finite coordinates; no
// closedness is needed.
#pragma once

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

constexpr double kFitRmsSlack = 0.02;       // relative to the RMS before the fit: see the header comment
constexpr double kFitFarthestGain = 1e-3;  // relative
constexpr int kMaxFitRounds = 20;  // FitOptions::rounds, the CLI's --fit, the worker's {fit}

struct FitOptions {
  int rounds = 3;                  // 1..kMaxFitRounds
  double smoothness = 0.1;         // lambda > 0
  double maxOffset = 0.5;          // in (0, 10], times the vertex's mean edge length
  double minScaledJacobian = 0.3;  // in [0, 1): quads above it may fall to it, those below may not fall
};

struct FitStats {
  int rounds = 0;                      // rounds run (an undone last one included)
  double rmsBefore = 0, rmsAfter = 0;  // area-weighted RMS of the normal residuals, fraction of the reference's bbox diagonal
  double maxOffset = 0;                // largest |t_v|, fraction of the bbox diagonal
  int limitedVertices = 0;             // offsets the validity guard halved or reset (last round)
};

// See the header comment. InvalidArgument for options out of range or meshes of the wrong
// kind; the result has the connectivity of `quads`.
Result<Mesh> fitToReference(const Mesh& quads, const Mesh& reference, const FitOptions& opts = {}, FitStats* stats = nullptr);

}  // namespace eigenquad
