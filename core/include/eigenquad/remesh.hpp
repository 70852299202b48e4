// eigenquad/remesh.hpp: the whole method from a loaded Pipeline to a finished quad mesh, and
// the choice of eigenfield and grid resolution for a target number of quads.
//
// remesh(): field J -> complex -> level (auto or by persistence) -> optimized base complex ->
// parameterization -> d x d resampling -> optional relaxation (quad_ops.hpp) -> optional
// Catmull-Clark -> quality report against the input. Every stage runs through the pipeline,
// so a second call with a new d or relax re-runs only what changed.
//
// remeshToTarget(): the eigenfield and d that land near N quads with the best mesh. For each
// field j in [firstField, lastField] (lastField 0: autoLastField(N), about N / 64) the complex
// and its automatic level are computed (Pipeline::fieldCells: no new eigensolve, one
// extraction each, on two threads) and d_j = round(sqrt(N / cells_j)), clamped to
// [minD, 64]; fields whose quad count cells_j * d_j^2 is within `tolerance` of N are ranked
// two ways, those of at least kPreferredCells cells (d_j <= round(sqrt(N / 16))) before the
// coarser ones in both: by that distance, and by most cells among the distances in the same
// band of width kTargetBand (a finer base complex follows more of the surface). Taking fields
// from the two rankings in turn, the first `candidates` that remesh are the candidates (up to
// 3 x `candidates` while none of them is valid). The winner is, among the valid meshes (no inverted quad: scaled
// Jacobian > 0 everywhere, no valence-2 vertex), the one with the smallest
// mean |angle - 90| / the smallest among them + Hausdorff distance / the closest one's (distances
// under 0.5 % of the diagonal counted as 0.5 %) + 0.5 log2(irregular vertices / the fewest's, counts
// under 8 counted as 8: each doubling costs half a ratio); when no candidate is valid, the one with the largest minimum scaled
// Jacobian, flagged valid = false. Fields whose base complex fails (too coarse a mesh for
// their cells, no saddle left) are skipped with their error kept in `tried`.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/pipeline.hpp"
#include "eigenquad/fit.hpp"
#include "eigenquad/quad_ops.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

constexpr double kMaxSnapTolerance = 0.1;  // RemeshParams::snap, the CLI's --snap, the worker's {snap}

struct RemeshParams {
  int field = 10;
  bool autoLevel = true;     // the largest gap in log persistence
  double persistence = 0;    // used when !autoLevel
  int d = 8;
  int relax = 35;            // relaxation iterations (0: off)
  double relaxStep = 1.9;    // over-relaxed umbrella steps (SOR; the inversion guard keeps them safe):
                             // bunny00 at 10k quads, mean |angle - 90| after them and the 20
                             // orthogonality iterations: 2.82 deg at 60 x 1.8, 2.65 at 35 x 1.9 in
                             // 2/3 of the time (session 21; README, Numbers)
  bool fixExtraordinary = false;
  // After the relaxation and snapping (snapped corners kept): orthogonality iterations
  // (RelaxOptions::orthogonalIterations, orthogonalOptionsOf; 0 or relax = 0: none).
  int orthogonalize = 20;
  double orthogonalWeight = 0.05;  // RelaxOptions::orthogonalWeight
  int relaxRepair = 60;      // then up to this many more while a quad is inverted (RelaxOptions::repairIterations)
  int subdivide = 0;         // Catmull-Clark levels
  // Feature snapping after the relaxation (snapToFeatures, quad_ops.hpp): the tolerance, a
  // fraction of the input's bounding-box diagonal in [0, kMaxSnapTolerance] (0: off);
  // snapOptionsOf gives the rest.
  double snap = 0;
  // Then fitting to the input along the vertex normals (fitToReference, fit.hpp): its rounds
  // in [0, kMaxFitRounds] (0: off, every vertex stays on the input surface); fitOptionsOf
  // gives the rest.
  int fit = 0;
  // The diagonal alignment (alignDiagonals, quad_ops.hpp) after snapping, before fitting; off
  // only where the quads change after (an open component's capped mesh, reopened and relaxed
  // before its own alignment).
  bool alignDiagonals = true;
  OptimizeOptions optimize;  // base complex: straightening passes, sliver merging
  EigenParams eigen;         // its band/k are set from `field` unless k covers it
};

struct RemeshResult {
  Mesh mesh;                 // the final quad mesh
  QuadQuality quality;       // against the pipeline's mesh
  int field = 0;
  int d = 0;
  std::size_t steps = 0;     // cancellations of the level
  double threshold = 0;
  std::size_t cells = 0;
  int collapsedDoublets = 0;
  int relaxExtra = 0;        // iterations the relaxation added to undo inverted quads
  std::optional<double> angleBeforeOrthogonalizeDeg;  // mean |angle - 90| the orthogonality stage started from (when it ran)
  int snapped = 0;           // corners feature snapping moved onto input vertices
  FitStats fitted;           // the fitting's figures (rounds = 0: not run)
  int rotatedQuads = 0;      // quads alignDiagonals started at their other diagonal
  std::shared_ptr<const OptimizedComplex> base;  // the base complex the mesh was laid on
  bool valid = false;        // pure quad, closed, manifold, oriented, no valence 2, scaled Jacobian > 0
  std::vector<StageLogEntry> timings;  // the stages this call ran (pipeline log + relax, snap, diagonals, fit, subdivide, quality)
};

Result<RemeshResult> remesh(Pipeline& pipeline, const RemeshParams& params);

// The stages a remesh runs after the resampling, in order, as `params` ask: the relaxation
// (relax > 0; its first projections from quads.faceHint), feature snapping (snap > 0), the
// orthogonality steps (runsOrthogonalize), the diagonal alignment (alignDiagonals), fitting
// (fit > 0) and Catmull-Clark (subdivide > 0). out.mesh receives the result; each stage appends
// its entry to out.timings and its figures to out (relaxExtra, snapped,
// angleBeforeOrthogonalizeDeg, rotatedQuads, fitted). `surface`: the input prepared
// (Pipeline::referenceSurface), needed by the relaxation, snapping and alignment (null when none
// of them runs); `input` the mesh the fit fits. `onStage`, when given, is told each stage's name
// as it starts (the web page's progress). Shared by remesh() and the WebAssembly module.
Status finishStages(const QuadMesh& quads, const ReferenceSurface* surface, const Mesh& input, const RemeshParams& params,
                    RemeshResult& out, const std::function<void(const char*)>& onStage = {});
// The same stages from a quad mesh alone: `startFaces` (one input face per vertex, or null) start
// the relaxation's projections, and with `slideBoundary` its boundary vertices slide along the
// input's boundary loops in the relaxation and the orthogonality steps (an open component's
// reopened mesh; snapping, for closed surfaces only, is then refused).
Status finishStages(const Mesh& quads, const std::vector<int32_t>* startFaces, bool slideBoundary, const ReferenceSurface* surface,
                    const Mesh& input, const RemeshParams& params, RemeshResult& out, const std::function<void(const char*)>& onStage = {});

// The relaxation a remesh runs: the params' iterations, step, fixed extraordinary vertices and
// repair iterations (shared by remesh, open components and the web page's quad mesh).
RelaxOptions relaxOptionsOf(const RemeshParams& params);

// The orthogonality steps a remesh runs after the relaxation and snapping: relaxOptionsOf's
// settings with no umbrella or repair iterations and params.orthogonalize orthogonality ones.
RelaxOptions orthogonalOptionsOf(const RemeshParams& params);

// Whether a remesh with these params runs that stage: orthogonalize > 0 after a relaxation.
bool runsOrthogonalize(const RemeshParams& params);

// That stage on `quads` (relaxed and snapped against `surface`): the corners the snapping
// locked (SnapStats::lockedCorners; empty: none) and every vertex sharing a quad with one stay
// where they are (their neighbours moving undid the snap: bunny00's out -> in distance
// 0.50 -> 0.73 % with the snapped corners alone held); `slideBoundary` as RelaxOptions'
// (open components). `angleBeforeDeg`, when given, receives the mean |angle - 90| the stage
// starts from (meanAngleDeviationDeg of `quads`). Unless runsOrthogonalize(params): `quads` as is.
// `startFaces`: RelaxOptions::startFaces (e.g. the relaxation's RelaxStats::lastFaces).
Result<Mesh> orthogonalizeStage(const Mesh& quads, const ReferenceSurface& surface, const RemeshParams& params,
                                const std::vector<char>& snappedCorners, bool slideBoundary = false, double* angleBeforeDeg = nullptr,
                                const std::vector<int32_t>* startFaces = nullptr);
// The feature snapping a remesh runs when params.snap > 0: that tolerance, 5 rounds, corners
// kept at scaled Jacobian >= 0.05, 20 relaxation iterations (relaxOptionsOf's settings) a round,
// their first projections from `startFaces` (RelaxOptions::startFaces: the relaxation's
// RelaxStats::lastFaces, or the resampling's QuadMesh::faceHint when it did not run).
SnapOptions snapOptionsOf(const RemeshParams& params, const std::vector<int32_t>* startFaces = nullptr);

// The fitting a remesh runs when params.fit > 0: that many rounds, FitOptions' defaults otherwise.
FitOptions fitOptionsOf(const RemeshParams& params);

// A fitting's figures as JSON text ({rounds, rms_before, rms_after, max_offset,
// limited_vertices}), the reports' "fitted" (CLI and WASM module).
std::string fitStatsJson(const FitStats& stats);

// The base complex's counts and optimizer statistics as JSON text (an object with `cells`,
// `critical_points` {minima, saddles, maxima, merged_saddles} and `optimize` {...}), the part
// of the remesh report that the CLI and the WASM module share.
std::string baseComplexJson(const OptimizedComplex& base);

// A coarse input has few eigenfields and no room between arcs: midpoint subdivision (the
// surface is unchanged, only its sampling) until it has `minVertices` vertices; `levels`
// tells how many subdivisions were applied (0: the mesh is returned as is).
Mesh refineCoarseMesh(const Mesh& mesh, long minVertices, int& levels);

// remeshToTarget's fields of fewer cells come after the others (see above).
constexpr double kPreferredCells = 16;
// Quad counts whose relative distances to the target lie in the same band of this width are
// equally near for the target search's second ranking (see remeshToTarget).
constexpr double kTargetBand = 0.025;

// The last field of a target search for N quads when TargetOptions::lastField is 0:
// round(N / kQuadsPerLastField) within [kMinLastField, kMaxLastField]. Fields have about 1.3
// cells per index (bunny00, fandisk, elephant), so the finest layouts searched have d ~ 7. A
// finer base complex follows more of the surface (at 10k quads, fields up to 156 instead of 40:
// mean |angle - 90| bunny00 2.9 -> 3.9, fandisk 4.2 -> 3.5, elephant 9.4 -> 4.7 deg, input ->
// output 0.43 -> 0.44, 0.46 -> 0.50, 0.73 -> 0.49 % snapped and fitted) at the price of more
// irregular vertices (15 -> 33, 16 -> 54, 41 -> 80) and a longer search.
constexpr long kQuadsPerLastField = 64;
constexpr int kMinLastField = 40, kMaxLastField = 160;
int autoLastField(long targetQuads);

struct TargetOptions {
  long targetQuads = 4000;
  int firstField = 4, lastField = 0;  // 0: autoLastField(targetQuads)
  int candidates = 6;
  double tolerance = 0.35;   // relative distance of cells * d^2 from the target
  int minD = 3;
};

// The largest d of a field remeshToTarget ranks first: max(minD, round(sqrt(N / kPreferredCells))).
int preferredMaxD(const TargetOptions& target);

struct TargetResult {
  RemeshResult best;
  EigenParams eigen;         // what the search solved (one eigenbasis for every field): remesh() with
                             // these and a tried field and d reuses it
  struct Tried {
    int field;
    std::size_t cells;
    int d;
    bool remeshed;
    bool valid;
    double angleMeanDeviationDeg;
    double scaledJacobianMin;
    double hausdorff = 0;    // of the remeshed candidate, fraction of the bbox diagonal
    std::string error;       // why the field was skipped, if it was
    std::size_t irregularVertices = 0;  // of the remeshed candidate
  };
  std::vector<Tried> tried;
};

// `base` supplies the relax/subdivide/laplacian settings; field and d are chosen.
Result<TargetResult> remeshToTarget(Pipeline& pipeline, const TargetOptions& target, const RemeshParams& base);

// ---- Several components (issue 7) ---------------------------------------------------------
// A mesh of several pieces has one zero eigenvalue per piece and no single Morse-Smale
// complex: each component (faces joined through shared vertices, as in mesh_report.hpp) is
// remeshed on its own, in its own Pipeline, and the quad meshes are concatenated.

// The components, each with its vertices renumbered (in order of first use), in the order of
// their first face; unreferenced vertices are dropped.
std::vector<Mesh> splitComponents(const Mesh& mesh);

struct ComponentsOptions {
  bool byTarget = true;      // target.targetQuads is shared by area (at least minQuadsPerComponent each)
  TargetOptions target;
  RemeshParams params;       // field and d when !byTarget; relax, subdivide, ... always
  long minVertices = 3000;   // components with fewer vertices are midpoint-refined (refineCoarseMesh)
  long minQuadsPerComponent = 200;
  bool keepGoing = false;    // false: any failed component fails the whole call, naming it
};

struct ComponentOutcome {
  std::size_t index = 0;     // in splitComponents order
  std::size_t vertices = 0, faces = 0;
  double area = 0;
  int refineLevels = 0;
  std::size_t boundaryLoops = 0;  // capped, remeshed closed and reopened (boundary.hpp):
  std::size_t removedQuads = 0;   //   quads of the capped surface's mesh cut out,
  std::size_t ringQuads = 0;      //   quads of the rings that join the kept quads to the boundary,
  int targetDoublings = 0;        //   times the target was doubled to cut the holes apart
  bool ok = false;
  std::string error;         // why it failed (ok = false)
  int field = 0, d = 0;
  std::size_t quads = 0;
  bool valid = false;        // its own quad mesh, as RemeshResult::valid
  int snapped = 0;           // as RemeshResult::snapped
  FitStats fitted;           // as RemeshResult::fitted
  int rotatedQuads = 0;      // as RemeshResult::rotatedQuads
};

struct ComponentsResult {
  Mesh mesh;                 // all successful components' quads
  QuadQuality quality;       // against the whole input
  bool valid = false;
  std::vector<ComponentOutcome> components;
};

// Errors: the first failed component's error (its code, e.g. NonManifold or Unsupported, and
// its sentence prefixed with "component 3 of 26 (80 vertices, 156 faces): "), unless
// keepGoing (then only when every component failed).
Result<ComponentsResult> remeshComponents(const Mesh& input, const ComponentsOptions& options);

// The components of a remeshComponents result as a JSON array (text): per component index,
// vertices, faces, area, refine_levels, boundary_loops, reopen {removed_quads, ring_quads,
// target_doublings}, ok, error, field, d, quads, valid. Shared by the CLI
// report and the WASM module.
std::string componentsJson(const ComponentsResult& result);

}  // namespace eigenquad
