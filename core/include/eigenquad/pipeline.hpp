// eigenquad/pipeline.hpp: the stages of the method as a cache of immutable results.
//
// Data flows one way: mesh -> Operators -> Eigenbasis -> eigenfield j -> Morse-Smale complex
// and its persistence hierarchy -> a level of the hierarchy -> the optimized base complex ->
// the cells' parameterization -> the d x d quad mesh. Each stage is a pure function of the
// stage before it and its own parameters; the pipeline keeps the last result of each stage with the parameters
// that made it, and recomputes a stage only when its parameters or an upstream result
// changed. Results are shared_ptr<const T>: callers may keep them; nothing mutates them.
// Every computation is appended to a log (stage name, seconds), which the CLI prints and the
// web app's tests read to prove that, say, a new persistence threshold re-solved nothing.
// Three results depend on the mesh alone and are kept for all its fields and levels: its
// topology as the complex's extraction numbers it (morse_smale.hpp; logged once as
// "topology"), the input prepared for closest-point queries (referenceSurface) and the
// optimizer's work mesh (optimize.hpp; logged once as "work mesh", with the time the
// optimization waited for it). The topology comes first in complex(): a mesh that is no closed,
// oriented surface gets that error before any about the field (and again at every call: a
// failure is not kept).
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/mesh.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/operators.hpp"
#include "eigenquad/optimize.hpp"
#include "eigenquad/quadrangulate.hpp"
#include "eigenquad/reference_surface.hpp"
#include "eigenquad/result.hpp"
#include "eigenquad/simplify.hpp"

namespace eigenquad {

struct EigenParams {
  LaplacianKind laplacian = LaplacianKind::Cotan;
  int k = 20;          // full mode: indices 0..k-1
  int band = -1;       // >= 0: band mode around this index
  int bandWidth = EigenOptions{}.bandWidth;
  double tolerance = 1e-10;
  int threads = 0;     // solver threads, EigenOptions::threads (0: automatic)

  bool operator==(const EigenParams& o) const {
    return laplacian == o.laplacian && k == o.k && band == o.band && bandWidth == o.bandWidth && tolerance == o.tolerance &&
           threads == o.threads;
  }
};

struct StageLogEntry {
  std::string stage;  // "mesh", "operators", "eigenbasis", ...
  double seconds = 0;
  std::string detail;  // parameters, in words
};

// Meshes of up to this many faces keep the optimizer's work mesh between fields and levels
// (about 370 bytes a face: 93 MB here); larger ones build it at every optimization.
constexpr std::size_t kWorkMeshFaces = 250000;

class Pipeline {
 public:
  // Replaces the mesh; every downstream result becomes stale.
  Status setMesh(Mesh mesh);

  // The mesh the stages use: the one given, except that the faces of a triangle mesh that come
  // scattered (the faces around a vertex far apart in the numbering, as bunny00's, shuffled)
  // are renumbered along a Morton curve of their centres, so that the walks over the surface
  // read nearby memory (bunny00 at field 110: the remesh 9 % faster). Vertices, their order and
  // every face's corners are kept; faceOrder() maps the new face numbers to the given ones. Not
  // for a mesh with a degenerate face (the operators' log names it by its number).
  std::shared_ptr<const Mesh> mesh() const { return mesh_; }
  // faceOrder()[f]: the given number of face f of mesh(); empty when the faces kept theirs.
  const std::vector<int32_t>& faceOrder() const { return faceOrder_; }
  std::shared_ptr<const MeshReport> report() const { return report_; }

  // Computed on first use, then cached by Laplacian kind. A cotan Laplacian of a mesh with a
  // zero-area face (no cotangents) is built as the intrinsic Delaunay one instead (its kind
  // says so, and the log's detail names the face).
  Result<std::shared_ptr<const Operators>> operators(LaplacianKind kind);

  // Cached by EigenParams (and the operators they use). `progress` may cancel; a cancelled
  // or failed solve caches nothing.
  Result<std::shared_ptr<const Eigenbasis>> eigenbasis(const EigenParams& params, const ProgressCallback& progress = {});

  // Eigenfield `field` (a spectrum index present in eigenbasis(params)) and its raw complex
  // with the whole persistence hierarchy, cached by (params, field). A new threshold is then
  // level(): no eigensolve, no extraction.
  Result<std::shared_ptr<const MorseSmaleComplex>> complex(const EigenParams& params, int field,
                                                          const ProgressCallback& progress = {});
  std::shared_ptr<const PersistenceHierarchy> hierarchy() const { return hierarchy_; }

  // For every field in [first, last] of eigenbasis(params): its complex's cell count at the
  // level `stepsOf` picks from its hierarchy (e.g. autoSteps), or why there is none (the
  // extraction's or stepsOf's error). The complexes are extracted on two threads where there
  // are two cores and kept by none (complex() extracts the one chosen); one log entry,
  // "complexes", for all. `stepsOf` is called from both threads (it must only read shared
  // state). The target search's first step (remesh.hpp).
  struct FieldCells {
    int field = 0;
    std::size_t cells = 0;
    std::optional<Error> error;
  };
  Result<std::vector<FieldCells>> fieldCells(const EigenParams& params, int first, int last,
                                             const std::function<Result<std::size_t>(const PersistenceHierarchy&)>& stepsOf);

  // The complex after the first `steps` cancellations of the current hierarchy (not cached:
  // it costs milliseconds).
  Result<SimplifiedComplex> level(std::size_t steps);

  // The base complex of level `steps` (valence cleanup, separated and straightened arcs),
  // cached by (steps, options) for the current complex. Its work mesh is the mesh's (see above):
  // complex() starts building it on a second core where there is one (not in WebAssembly),
  // the first optimization builds it otherwise.
  Result<std::shared_ptr<const OptimizedComplex>> optimized(std::size_t steps, const OptimizeOptions& options = {});
  // Its cells on the unit square (cached with it).
  Result<std::shared_ptr<const CellParameterization>> parameterization(std::size_t steps, const OptimizeOptions& options = {});
  // The d x d resampling: a new d re-runs only this stage.
  Result<std::shared_ptr<const QuadMesh>> quadMesh(std::size_t steps, int d, const OptimizeOptions& options = {});

  // The mesh prepared for closest-point queries (reference_surface.hpp; the relaxation, snapping
  // and diagonal alignment of a remesh run against it), built on first use and kept with the
  // mesh. prepareReferenceSurface() starts that build on a second thread where there is one
  // (remesh() calls it before the quad-mesh stages, whose optimizer runs on one thread), and
  // referenceSurface() then waits for it; without a second thread (and in WebAssembly, whose
  // one pooled helper the later stages use) it builds there. Not a
  // logged stage (milliseconds, and off the critical path when prepared).
  void prepareReferenceSurface();
  Result<std::shared_ptr<const ReferenceSurface>> referenceSurface();

  const std::vector<StageLogEntry>& log() const { return log_; }
  void clearLog() { log_.clear(); }

 private:
  std::shared_ptr<const Mesh> mesh_;
  std::vector<int32_t> faceOrder_;  // see faceOrder()
  std::shared_ptr<const MeshReport> report_;
  std::shared_ptr<const ReferenceSurface> surface_;
  std::shared_future<std::shared_ptr<const ReferenceSurface>> surfaceBuild_;  // null result: failed (rebuilt to say why)
  std::shared_ptr<const Operators> operators_;
  LaplacianKind operatorsAsked_ = LaplacianKind::Cotan;  // operators_->kind may differ (see operators())
  std::shared_ptr<const Eigenbasis> eigenbasis_;
  EigenParams eigenParams_;
  std::shared_ptr<const MorseSmaleComplex> complex_;
  std::shared_ptr<const PersistenceHierarchy> hierarchy_;
  EigenParams complexParams_;
  int complexField_ = -1;
  // The optimizer's work mesh (optimize.hpp), a function of the mesh: kept for meshes of up to
  // kWorkMeshFaces faces, prepared on a second core when the first complex is extracted.
  struct PreparedWorkMesh {
    std::shared_ptr<const WorkMesh> work;  // null: the build failed (the complex says why)
    double seconds = 0;
  };
  std::shared_ptr<const MeshTopology> topology_;  // the mesh's, for every complex (morse_smale.hpp)
  Status ensureTopology();                         // prepares it once (logged)
  std::shared_ptr<const WorkMesh> workMesh_;
  std::shared_future<PreparedWorkMesh> workMeshBuild_;
  void prepareWorkMesh();
  const WorkMesh* workMesh(const OptimizeOptions& options);
  std::shared_ptr<const OptimizedComplex> optimized_;
  std::size_t optimizedSteps_ = 0;
  OptimizeOptions optimizeOptions_;
  std::shared_ptr<const CellParameterization> parameterization_;
  std::shared_ptr<const QuadMesh> quadMesh_;
  int quadD_ = 0;
  void resetRemesh() {
    optimized_.reset();
    parameterization_.reset();
    quadMesh_.reset();
  }
  std::vector<StageLogEntry> log_;
};

}  // namespace eigenquad
