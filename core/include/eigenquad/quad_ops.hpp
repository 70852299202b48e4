// eigenquad/quad_ops.hpp: operations on a finished quad mesh (degree 4): refine it by
// Catmull-Clark subdivision, and relax it tangentially on the surface it approximates.
//
// catmullClark (Catmull & Clark 1978, "Recursively generated B-spline surfaces on arbitrary
// topological meshes") applies `levels` rounds of subdivision. Each round puts
//   a face point    at the mean of the face's 4 corners,
//   an edge point   at (a + b + f1 + f2) / 4 for an interior edge ab with face points f1, f2,
//                   and at the midpoint (a + b) / 2 for a boundary edge (one incident face),
//   a vertex point  at (Q + 2R + (n - 3) S) / n for an interior vertex S of valence n, Q the
//                   mean of its face points, R the mean of its edge midpoints; at
//                   (1/8) a + (6/8) S + (1/8) b for a boundary vertex with boundary neighbours a
//                   and b (the cubic B-spline rule along the border, so a straight border stays
//                   straight and a planar border stays planar); a boundary corner (a boundary
//                   vertex of valence 2, i.e. one quad) and any boundary vertex without exactly
//                   two boundary edges stays where it is.
// and splits every quad (v0 v1 v2 v3) into the 4 quads (vk, e(k,k+1), f, e(k-1,k)), so the
// winding of every face, and hence the orientation, is kept. Output: vertices
// [old vertices | edge points | face points] (unreferenced input vertices are copied as they
// are), degree 4, F * 4^levels faces. levels = 0 returns the (validated) input unchanged.
// Complexity: one sort of the input's edges (O(F log F)); every round after that is O(F), as
// the refined connectivity (which edge each corner lies on) is built directly, not searched.
// Preconditions (else an Error with a sentence): degree 4, at least one face, indices in range,
// no face repeating a vertex, finite positions, levels in [0, 6], at most 50 million output
// faces (InvalidArgument, naming the count); no edge shared by more than 2 faces (NonManifold).
//
// relaxQuadMesh smooths the quads' shape without leaving the surface: each iteration visits
// the free vertices in index order (Gauss-Seidel: a vertex sees the neighbours already moved
// in this iteration) and moves vertex p to
//     p' = project(p + step * T(c - p))
// where c is the centroid of its distinct edge neighbours (the uniform "umbrella" Laplacian),
// T removes the component along the vertex normal (the normalized sum of the vector areas of
// the incident quads), and project() is the nearest point on the reference triangle mesh:
// the first time a vertex moves, the closest point (a uniform grid over the reference
// triangles, built once), or with opts.startFaces a local descent from the vertex's start face
// as below; after that a local descent from the vertex's last triangle across
// the edge or around the corner its closest point lies on, while the distance falls (one or a
// few point-triangle tests; it stays on the vertex's sheet of a thin part), and the grid
// again when the descent ends farther away than the vertex was. The tangential move
// evens out edge lengths and pulls corner angles towards 90 degrees without shrinking the
// surface; the projection removes what the tangent-plane approximation adds.
// (A vertex of a quad that is inverted takes step = min(step, 1): over-relaxed, a fold is as
// likely pushed into a bowtie as undone.)
// A move is rejected (the vertex keeps its position for that iteration) when p' is not
// finite, when the vertex normal vanishes, or when for any incident quad the smallest
// scaled-Jacobian corner value (e_next x e_prev) . n / (|e_next| |e_prev|), n the unit average
// of the quad's corner normals as in measureQuadMesh, would become <= 0 and smaller than it
// was, or the quad's normal would turn by more than 90 degrees. So relaxation never inverts a
// quad that was not inverted, and never produces NaN.
// Orthogonality steps (opts.orthogonalIterations, after the umbrella iterations, the
// untangling and any repair; then the untangling once more): umbrella steps settle on the
// discrete harmonic layout of the grid, whose lines need not cross at right angles (a grid
// bilinear over a trapezoid is already one; elephant's is sheared everywhere at 17 degrees).
// Each iteration visits the free vertices in the same order and moves v down the gradient, in
// its tangent plane, of
//     E_v(p) = sum of cos^2(theta) over the corners whose angle p changes (v's own corner and
//              its two neighbours' corners in each of its quads)
//              + orthogonalWeight * sum over v's edges of |p - u|^2 / h^2
// (h^2 the mean squared length of v's edges before the move; the second term keeps the spacing
// from collapsing): p' = project(p - h^2 g / (2 (orthogonalWeight * valence + 4))), the step at
// most 0.3 h, halved up to three times until E_v(p') < E_v(p), then the same guard as above.
// bunny00 at field 30, d 17 after 60 umbrella iterations: 4.10 deg -> 2.82 after 20 of these,
// 1.93 after 60; elephant 17.1 -> 9.0, 7.6 (README, Numbers). Each costs two to three times an
// umbrella iteration.
// Fixed vertices (never moved, not even projected): fixed[v] != 0; boundary vertices (on an
// edge with one face) unless opts.slideBoundary (then they move along the reference's
// boundary polylines, see RelaxOptions); with opts.fixExtraordinary, vertices whose valence (distinct incident
// edges) is not 4; and vertices no face references.
// Complexity: O(iterations * (F + V * k)), k the triangles a projection tests (a few).
// Preconditions (else InvalidArgument with a sentence): quads as for catmullClark (an edge
// shared by more than 2 faces is NonManifold); reference has
// degree 3, at least one face, indices in range, finite positions; fixed is empty or has
// one entry per quad-mesh vertex; iterations and orthogonalIterations in [0, 100000]; step
// finite in (0, 2); orthogonalWeight in [0, 10].
#pragma once

#include <cstdint>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/reference_surface.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

// See the header comment. `levels` in [0, 6].
Result<Mesh> catmullClark(const Mesh& quads, int levels);

struct RelaxOptions {
  int iterations = 10;
  bool fixExtraordinary = true;  // also fix every vertex whose valence is not 4
  double step = 0.5;             // fraction of the tangential umbrella move per iteration, in (0, 2):
                                 // over 1 is successive over-relaxation (Gauss-Seidel order)
  // After the iterations: local max-min repair of quads whose smallest corner scaled
  // Jacobian is <= untangleThreshold (inverted or nearly so): each of their free vertices
  // takes the best of its neighbours' centroid and 80 points (16 directions) on rings of 1,
  // 0.5, 0.25, 0.1 and 0.03 times its mean edge length in its tangent plane, projected onto
  // the reference (the finer rings untangle darts at the creases of CAD meshes), when that
  // raises the smallest corner value of its quads without flipping one. Sweeps stop when no
  // such quad remains or nothing moved.
  bool untangle = true;
  // Boundary vertices slide along the reference's boundary loops (moved to the closest point
  // of those polylines instead of the surface; a vertex sitting on one of their corners, as
  // boundaryCorners finds them at the quad mesh's mean boundary edge length, stays) instead of
  // being fixed. A reference without boundary leaves them fixed.
  bool slideBoundary = false;
  double untangleThreshold = 0.2;
  int untangleSweeps = 50;
  // Then, while a quad is still inverted (smallest corner scaled Jacobian <= 0), up to this
  // many more iterations (over-relaxed, in rounds of 20, each followed by the untangling):
  // a fold the asked-for iterations leave is often undone a few dozen later. 0: none.
  int repairIterations = 0;
  // Threads for the iterations: 1 or 2 (two halves of the mesh at once, then the seam between
  // them; the same result on one thread, same order); 0: 2 where the machine has two cores,
  // the build has threads and the mesh 4096 vertices or more.
  int threads = 0;
  // Each vertex keeps a copy of its last triangle and tests it first (the test the descent from
  // that triangle starts with: the same answers, from memory in vertex order instead of a random
  // place among the reference's triangles). false: every projection reads the reference's own
  // (for the test that compares the two).
  bool copyLastTriangles = true;
  // After the umbrella iterations: this many iterations of orthogonality steps (each free
  // vertex takes a guarded descent step on the cos^2 of the corner angles it changes, plus
  // orthogonalWeight times its edges' squared lengths over their mean). 0: none.
  int orthogonalIterations = 0;
  double orthogonalWeight = 0.05;
  // Per quad-mesh vertex (or null, or of another size: none), a reference face at or near it
  // (QuadMesh::faceHint, or RelaxStats::lastFaces of an earlier relaxation of the same mesh):
  // its first projection is then a local descent from that face, the grid answering only when
  // the descent ends farther away than the vertex was, instead of a grid query each (bunny00's
  // 9.8k vertices: 5 ms of the first iteration's 7). Entries out of range are ignored. Must
  // outlive the call.
  const std::vector<int32_t>* startFaces = nullptr;
};

struct RelaxStats {
  int extraIterations = 0;  // iterations the repair added (RelaxOptions::repairIterations)
  std::vector<int32_t> lastFaces;  // per vertex: the reference face its final position lies on (its last
                                   // projection's, or a descent's from there), -1 if fixed or never projected
  long gridSearches = 0;           // projections the grid answered (no start face, or the descent ended too far)
};

// See the header comment. `fixed` is empty (nothing fixed) or has quads.vertexCount() entries.
// The result has the connectivity of `quads`; only positions change.
Result<Mesh> relaxQuadMesh(const Mesh& quads, const Mesh& reference, const std::vector<char>& fixed,
                           const RelaxOptions& opts = {}, RelaxStats* stats = nullptr);
// The same against a prepared reference (the result is the same; the grid and walk are not
// built again).
Result<Mesh> relaxQuadMesh(const Mesh& quads, const ReferenceSurface& reference, const std::vector<char>& fixed,
                           const RelaxOptions& opts = {}, RelaxStats* stats = nullptr);

// Feature snapping (after the relaxation): a quad mesh laid over a surface cuts its tips and
// rims between vertices, and that is where the reference's vertices lie farthest from it. In
// each round, the reference vertices farther from the quad mesh than `tolerance` (a fraction of
// the reference's bounding-box diagonal) are taken farthest first; unless a corner of its
// closest quad snapped before is already within the tolerance of it, the corner of that quad
// nearest it, if that corner is still free, moves onto it, kept only when every quad around
// it keeps a smallest corner scaled Jacobian >= minScaledJacobian; moved corners stay locked
// while `relax` (its iterations; its other settings as a relaxation's) evens out the quads
// around them. Rounds stop when none moved. Of the input and the rounds' results, the one whose
// farthest reference vertex is nearest is returned (a round's relaxation can move quads away
// elsewhere): never farther than the input. The connectivity is unchanged.
// Errors as relaxQuadMesh's; InvalidArgument unless tolerance > 0, rounds in [1, 100] and
// minScaledJacobian in [0, 1).
struct SnapOptions {
  double tolerance = 0.005;
  int rounds = 5;
  double minScaledJacobian = 0.05;
  RelaxOptions relax;  // e.g. relaxOptionsOf(params) with iterations = 20; its startFaces (per vertex of
                       // the input) start the first round's projections, each later round's the faces
                       // the previous round's relaxation ended on
  // Rounds are compared by their farthest reference vertex as alignDiagonals leaves them (set
  // when it runs next, as a remesh does): the fan each quad is seen as changes that distance,
  // and the mesh returned must be no farther from the reference than the input was, as the
  // caller will measure it. false: as they are.
  bool alignedDiagonals = false;
};
struct SnapStats {
  int snapped = 0;  // corners moved onto reference vertices
  int rounds = 0;
  std::vector<char> lockedCorners;  // per vertex of the result: 1 where a corner was snapped (the later orthogonality steps keep them)
  int relaxations = 0;     // rounds whose snapped corners the relaxation settled in
  long gridSearches = 0;   // their projections the grid answered (RelaxStats::gridSearches, summed)
};
Result<Mesh> snapToFeatures(const Mesh& quads, const Mesh& reference, const SnapOptions& opts, SnapStats* stats = nullptr);
Result<Mesh> snapToFeatures(const Mesh& quads, const ReferenceSurface& reference, const SnapOptions& opts, SnapStats* stats = nullptr);

// Diagonal alignment (after the relaxation and snapping, the last tangential moves, and before
// the fit, whose offsets then suit the fans they will be seen as). A quad mesh's surface, as
// viewers draw it (three.js's loaders among them) and the quality report measures it, is each
// quad's fan from its corner 0: triangles 0-1-2 and 0-2-3. A quad folded over a crease of the
// reference along its 1-3 diagonal then cuts through the solid along 0-2. For each quad, the
// reference's points nearest the midpoints of its two diagonals are found; the quad starts at
// its corner 1 instead when the fan along 1-3 lies nearer the farther of those two points than
// the fan along 0-2 does, by more than kDiagonalMargin times the 0-2 diagonal's length
// (corners rotated by one place: the same vertices in the same cyclic order, so the same
// orientation, angles and scaled Jacobians). Positions and every quad's vertex set are
// unchanged. On a smooth surface about half the quads turn, by small margins; what it is for
// are the quads folded over creases.
// Errors: the inputs' validation (face degree 4 and 3, finite coordinates, indices in range).
constexpr double kDiagonalMargin = 1e-3;
struct DiagonalStats {
  int rotated = 0;  // quads whose corners were rotated
};
Result<Mesh> alignDiagonals(const Mesh& quads, const Mesh& reference, DiagonalStats* stats = nullptr);
Result<Mesh> alignDiagonals(const Mesh& quads, const ReferenceSurface& reference, DiagonalStats* stats = nullptr);

}  // namespace eigenquad
