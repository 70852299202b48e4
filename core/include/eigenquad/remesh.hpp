// eigenquad/remesh.hpp: the whole method from a loaded Pipeline to a finished quad mesh, and
// the choice of eigenfield and grid resolution for a target number of quads.
//
// remesh(): field J -> complex -> level (auto or by persistence) -> optimized base complex ->
// parameterization -> d x d resampling -> optional relaxation (quad_ops.hpp) -> optional
// Catmull-Clark -> quality report against the input. Every stage runs through the pipeline,
// so a second call with a new d or relax re-runs only what changed.
//
// remeshToTarget(): the eigenfield and d that land near N quads with the best mesh. For each
// field j in [firstField, lastField] the complex and its automatic level are computed (cheap:
// no new eigensolve, one extraction each) and d_j = round(sqrt(N / cells_j)), clamped to
// [minD, 64]; fields whose quad count cells_j * d_j^2 is within `tolerance` of N are ranked by
// that distance and the first `candidates` of them are remeshed (up to 3 x `candidates` while
// none of them is valid). The winner is the valid mesh
// (no inverted quad: scaled Jacobian > 0 everywhere, no valence-2 vertex) with the smallest
// mean |angle - 90|; when no candidate is valid, the one with the largest minimum scaled
// Jacobian, flagged valid = false. Fields whose base complex fails (too coarse a mesh for
// their cells, no saddle left) are skipped with their error kept in `tried`.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/pipeline.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

struct RemeshParams {
  int field = 10;
  bool autoLevel = true;     // the largest gap in log persistence
  double persistence = 0;    // used when !autoLevel
  int d = 8;
  int relax = 30;            // relaxation iterations (0: off)
  double relaxStep = 1.0;    // full umbrella steps: the inversion guard keeps them safe (bunny00 at
                             // 10k quads, 50 iterations: 11.8 deg mean angle deviation vs 15.6 at 0.5)
  bool fixExtraordinary = false;
  int subdivide = 0;         // Catmull-Clark levels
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
  std::shared_ptr<const OptimizedComplex> base;  // the base complex the mesh was laid on
  bool valid = false;        // pure quad, closed, manifold, oriented, no valence 2, scaled Jacobian > 0
  std::vector<StageLogEntry> timings;  // the stages this call ran (pipeline log + relax, subdivide, quality)
};

Result<RemeshResult> remesh(Pipeline& pipeline, const RemeshParams& params);

// The base complex's counts and optimizer statistics as JSON text (an object with `cells`,
// `critical_points` {minima, saddles, maxima, merged_saddles} and `optimize` {...}), the part
// of the remesh report that the CLI and the WASM module share.
std::string baseComplexJson(const OptimizedComplex& base);

// A coarse input has few eigenfields and no room between arcs: midpoint subdivision (the
// surface is unchanged, only its sampling) until it has `minVertices` vertices; `levels`
// tells how many subdivisions were applied (0: the mesh is returned as is).
Mesh refineCoarseMesh(const Mesh& mesh, long minVertices, int& levels);

struct TargetOptions {
  long targetQuads = 4000;
  int firstField = 4, lastField = 40;
  int candidates = 4;
  double tolerance = 0.35;   // relative distance of cells * d^2 from the target
  int minD = 3;
};

struct TargetResult {
  RemeshResult best;
  struct Tried {
    int field;
    std::size_t cells;
    int d;
    bool remeshed;
    bool valid;
    double angleMeanDeviationDeg;
    double scaledJacobianMin;
    std::string error;       // why the field was skipped, if it was
  };
  std::vector<Tried> tried;
};

// `base` supplies the relax/subdivide/laplacian settings; field and d are chosen.
Result<TargetResult> remeshToTarget(Pipeline& pipeline, const TargetOptions& target, const RemeshParams& base);

}  // namespace eigenquad
