// fuzz_readers.cpp: libFuzzer target for the mesh readers and, on small manifolds (open ones
// capped, remeshed closed and reopened as in boundary.hpp),
// the whole pipeline (operators, eigenbasis, Morse-Smale complex, persistence hierarchy, and at
// the automatic level the base complex, parameterization, resampling, relaxation,
// Catmull-Clark and the quality report).
//
// Input layout: byte 0 is a selector, the rest is the file content.
//   selector & 3         format: 0 OBJ, 1 OFF, 2 PLY, 3 STL  (ASCII '0'..'3' select them too)
//   (selector >> 2) & 3  Laplacian kind for the pipeline: 0 cotan, 1 intrinsic, 2 plain, 3 graph
//                        ('0'..'3' = 0x30..0x33 all give cotan)
// Every error Result is an acceptable outcome; a crash, sanitizer report, leak or timeout is a
// finding. With EIGENQUAD_FUZZ_STRICT=1 in the environment an ErrorCode::Internal (a failed
// self-check of the library) aborts too, so such inputs can be collected; with
// EIGENQUAD_FUZZ_VERBOSE=1 every stage's outcome is printed (for triaging one input).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "eigenquad/boundary.hpp"
#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/operators.hpp"
#include "eigenquad/optimize.hpp"
#include "eigenquad/quad_ops.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/quadrangulate.hpp"
#include "eigenquad/simplify.hpp"

namespace eq = eigenquad;

namespace {

bool envFlag(const char* name) {
  const char* s = std::getenv(name);
  return s != nullptr && s[0] != '\0' && s[0] != '0';
}

bool strictMode() {
  static const bool strict = envFlag("EIGENQUAD_FUZZ_STRICT");
  return strict;
}

bool verbose() {
  static const bool v = envFlag("EIGENQUAD_FUZZ_VERBOSE");
  return v;
}

void note(const char* stage, const char* what) {
  if (verbose()) std::fprintf(stderr, "  %s: %s\n", stage, what);
}

void check(const eq::Error& e, const char* stage) {
  if (verbose()) std::fprintf(stderr, "  %s: error %s: %s\n", stage, eq::errorCodeName(e.code), e.message.c_str());
  if (e.code == eq::ErrorCode::Internal && strictMode()) {
    std::fprintf(stderr, "fuzz_readers: %s: internal error: %s\n", stage, e.message.c_str());
    std::abort();
  }
}

constexpr std::size_t kMinPipelineVertices = 4;
constexpr std::size_t kMaxPipelineVertices = 400;
constexpr int kMaxEigenpairs = 5;  // fields 1 .. k-1 are run through Morse-Smale

// The quad mesh's last stages: relaxation (boundary vertices sliding along `reference`'s
// boundary when it has one), Catmull-Clark, quality against `reference`.
void finishQuads(const eq::Mesh& quads, const eq::Mesh& reference, bool slide) {
  eq::RelaxOptions relax;
  relax.iterations = 5;
  relax.step = 1.8;
  relax.slideBoundary = slide;
  auto relaxed = eq::relaxQuadMesh(quads, reference, {}, relax);
  if (!relaxed) return check(relaxed.error(), "relaxQuadMesh");
  auto smooth = eq::catmullClark(*relaxed, 1);
  if (!smooth) check(smooth.error(), "catmullClark");
  auto quality = eq::measureQuadMesh(*relaxed, &reference);
  if (!quality) check(quality.error(), "measureQuadMesh");
  else (void)eq::qualityToJson(*quality);
  note("remesh", "ok");
}

// `onQuads` receives each resampled quad mesh (of `mesh`).
template <class OnQuads>
void runPipeline(const eq::Mesh& mesh, eq::LaplacianKind kind, OnQuads onQuads) {
  auto op = eq::buildOperators(mesh, kind);
  if (!op) return check(op.error(), "buildOperators");
  const int n = static_cast<int>(op->L.rows());
  eq::EigenOptions options;
  options.k = std::min(kMaxEigenpairs, n - 1);
  options.maxIterations = 200;
  auto basis = eq::computeEigenbasis(*op, options);
  if (!basis) return check(basis.error(), "computeEigenbasis");
  note("computeEigenbasis", "ok");
  for (int j = 1; j < basis->count(); ++j) {
    const Eigen::VectorXd x = basis->vectors.col(j);
    const std::vector<double> field(x.data(), x.data() + x.size());
    auto complex = eq::extractMorseSmaleComplex(mesh, field);
    if (!complex) {
      check(complex.error(), "extractMorseSmaleComplex");
      continue;
    }
    auto hierarchy = eq::buildPersistenceHierarchy(*complex);
    if (!hierarchy) {
      check(hierarchy.error(), "buildPersistenceHierarchy");
      continue;
    }
    if (verbose())
      std::fprintf(stderr, "  field %d: %d saddles, %zu cancellations\n", j, complex->saddles,
                   hierarchy->cancellations.size());
    for (std::size_t steps = 0; steps <= hierarchy->cancellations.size(); ++steps) {
      auto level = eq::complexAtLevel(*hierarchy, steps);
      if (!level) check(level.error(), "complexAtLevel");
    }
    // The remesh stages at the automatic level (Unsupported is the usual, fine outcome here).
    auto level = eq::complexAtLevel(*hierarchy, eq::autoSteps(*hierarchy).steps);
    if (!level) continue;
    auto base = eq::optimizeComplex(*complex, *level);
    if (!base) {
      check(base.error(), "optimizeComplex");
      continue;
    }
    auto param = eq::parameterizeCells(*base);
    if (!param) {
      check(param.error(), "parameterizeCells");
      continue;
    }
    auto quads = eq::resampleCells(*base, *param, 3);
    if (!quads) {
      check(quads.error(), "resampleCells");
      continue;
    }
    onQuads(quads->mesh);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const uint8_t selector = data[0];
  static constexpr eq::MeshFormat kFormats[] = {eq::MeshFormat::Obj, eq::MeshFormat::Off, eq::MeshFormat::Ply,
                                                eq::MeshFormat::Stl};
  static constexpr eq::LaplacianKind kKinds[] = {eq::LaplacianKind::Cotan, eq::LaplacianKind::IntrinsicDelaunay,
                                                 eq::LaplacianKind::Plain, eq::LaplacianKind::Graph};
  const eq::MeshFormat format = kFormats[selector & 3];
  const eq::LaplacianKind kind = kKinds[(selector >> 2) & 3];
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);

  // Small limits keep the fuzzer's memory bounded; the readers must honour them.
  eq::ReadLimits limits;
  limits.maxVertices = 1'000'000;
  limits.maxFaces = 2'000'000;
  auto read = eq::readMesh(bytes, format, limits);
  if (!read) return check(read.error(), "readMesh"), 0;
  const eq::Mesh& mesh = read->mesh;

  auto report = eq::analyzeMesh(mesh);
  if (!report) return check(report.error(), "analyzeMesh"), 0;
  (void)eq::reportToJson(*report);
  (void)eq::checkSurface(*report, eq::SurfaceRequirements{});

  const std::size_t nv = mesh.vertexCount();
  if (verbose())
    std::fprintf(stderr, "  read %zu vertices, %zu faces; closed %d manifold %d\n", nv, mesh.faceCount(),
                 int(report->closed()), int(report->manifold()));
  if (!report->manifold() || nv < kMinPipelineVertices || nv > kMaxPipelineVertices || report->components != 1) return 0;
  if (report->closed()) {
    runPipeline(mesh, kind, [&](const eq::Mesh& quads) { finishQuads(quads, mesh, false); });
    return 0;
  }
  // An open surface: capped, remeshed closed, reopened (boundary.hpp).
  auto capped = eq::capBoundaries(mesh);
  if (!capped) return check(capped.error(), "capBoundaries"), 0;
  auto cappedReport = eq::analyzeMesh(capped->mesh);
  if (!cappedReport) return check(cappedReport.error(), "analyzeMesh(capped)"), 0;
  if (!cappedReport->closed() || !cappedReport->manifold() || capped->mesh.vertexCount() > 2 * kMaxPipelineVertices) return 0;
  note("capBoundaries", "ok");
  runPipeline(capped->mesh, kind, [&](const eq::Mesh& quads) {
    auto reopened = eq::reopenBoundaries(quads, *capped);
    if (!reopened) return check(reopened.error(), "reopenBoundaries");
    note("reopenBoundaries", "ok");
    finishQuads(*reopened, mesh, true);
  });
  return 0;
}
