#include "eigenquad/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <exception>
#include <future>
#include <limits>
#include <type_traits>
#include <utility>

#include "detail/morton.hpp"
#include "detail/parallel.hpp"

namespace eigenquad {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// `build` started on a second core, where there is one; an empty future where there is none
// (and in WebAssembly, whose pool has one helper thread, which the stages after this one want:
// a helper still finishing would leave them one thread), or where no thread could be started
// (system_error) or had no memory: the caller then builds on its own thread when it needs it.
template <class Build>
std::shared_future<std::invoke_result_t<Build>> onSecondCore(Build&& build) {
#ifndef __EMSCRIPTEN__
  if (detail::stageThreads() >= 2) {
    try {
      return std::async(std::launch::async, std::forward<Build>(build)).share();
    } catch (const std::exception&) {
    }
  }
#endif
  (void)build;
  return {};
}

// Whether a triangle mesh's faces come scattered: around the median vertex its faces' numbers
// span more than kScatteredSpread faces and an eighth of them, so that a walk from face to face
// reads memory far apart (bunny00, shuffled: 45 000 of 75 000; fandisk, in strips: 353 of
// 13 000; a refined mesh's faces come in fours, from its parents' order).
constexpr std::size_t kScatteredSpread = 4096;  // at ~100 bytes a face for each of the walks' arrays: past the caches nearest the core
bool scatteredFaces(const Mesh& m) {
  const std::size_t nf = m.faceCount(), nv = m.vertexCount();
  if (m.degree != 3 || nf <= kScatteredSpread || nv == 0) return false;
  std::vector<uint32_t> first(nv, std::numeric_limits<uint32_t>::max()), last(nv, 0);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const auto v = static_cast<std::size_t>(m.corner(f, k));
      first[v] = std::min(first[v], static_cast<uint32_t>(f));
      last[v] = std::max(last[v], static_cast<uint32_t>(f));
    }
  std::vector<uint32_t> spread;
  spread.reserve(nv);
  for (std::size_t v = 0; v < nv; ++v)
    if (first[v] <= last[v]) spread.push_back(last[v] - first[v]);
  if (spread.empty()) return false;
  std::nth_element(spread.begin(), spread.begin() + static_cast<std::ptrdiff_t>(spread.size() / 2), spread.end());
  const std::size_t median = spread[spread.size() / 2];
  return median > kScatteredSpread && median > nf / 8;
}

// The faces of m in the order of their centres along a Morton curve through its bounding box.
std::vector<uint32_t> localFaceOrder(const Mesh& m, const MeshReport& report) {
  const std::size_t nf = m.faceCount();
  std::vector<double> centres(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int a = 0; a < 3; ++a)
      centres[3 * f + a] = (m.positions[3 * m.corner(f, 0) + a] + m.positions[3 * m.corner(f, 1) + a] + m.positions[3 * m.corner(f, 2) + a]) / 3;
  return detail::mortonOrder(nf, report.bboxMin.data(), report.bboxMax.data(), [&](std::size_t f) { return &centres[3 * f]; });
}

}  // namespace

Status Pipeline::setMesh(Mesh mesh) {
  const auto t0 = Clock::now();
  auto report = analyzeMesh(mesh);
  if (!report) return report.error();
  surfaceBuild_ = {};  // waits for a build still running on the old mesh (it keeps that mesh alive)
  surface_.reset();
  workMeshBuild_ = {};  // likewise
  workMesh_.reset();
  topology_.reset();
  faceOrder_.clear();
  // Scattered faces renumbered (see faceOrder()); not with a degenerate face, whose index the
  // operators' log names.
  if (report->degenerateFaces == 0 && scatteredFaces(mesh)) {
    const std::vector<uint32_t> order = localFaceOrder(mesh, report.value());
    std::vector<int32_t> indices(mesh.indices.size());
    for (std::size_t f = 0; f < order.size(); ++f)
      for (int k = 0; k < 3; ++k) indices[3 * f + k] = mesh.indices[3 * static_cast<std::size_t>(order[f]) + k];
    mesh.indices = std::move(indices);
    faceOrder_.assign(order.begin(), order.end());
  }
  mesh_ = std::make_shared<const Mesh>(std::move(mesh));
  report_ = std::make_shared<const MeshReport>(std::move(report.value()));
  operators_.reset();
  eigenbasis_.reset();
  complex_.reset();
  hierarchy_.reset();
  resetRemesh();
  log_.push_back({"mesh", since(t0), std::to_string(mesh_->vertexCount()) + " vertices, " + std::to_string(mesh_->faceCount()) + " faces" +
                                         (faceOrder_.empty() ? "" : ", renumbered along a Morton curve (they came scattered)")});
  return Status::success();
}

void Pipeline::prepareReferenceSurface() {
  if (!mesh_ || surface_ || surfaceBuild_.valid()) return;
  surfaceBuild_ = onSecondCore([mesh = mesh_]() -> std::shared_ptr<const ReferenceSurface> {  // else referenceSurface() builds it
    auto built = ReferenceSurface::build(mesh);
    return built ? built.value() : nullptr;
  });
}

void Pipeline::prepareWorkMesh() {
  if (!mesh_ || workMesh_ || workMeshBuild_.valid() || mesh_->faceCount() > kWorkMeshFaces) return;
  workMeshBuild_ = onSecondCore([mesh = mesh_, topology = topology_]() -> PreparedWorkMesh {  // else workMesh() builds it
    const auto t0 = Clock::now();
    auto sd = subdivideMesh(*mesh, topology.get());
    if (!sd) return {};
    auto work = eigenquad::prepareWorkMesh(sd.value(), true);
    return {work, since(t0)};
  });
}

const WorkMesh* Pipeline::workMesh(const OptimizeOptions& options) {
  if (!options.localityOrder || !complex_ || !mesh_ || mesh_->faceCount() > kWorkMeshFaces) return nullptr;  // built by the optimizer
  if (workMesh_) return workMesh_.get();
  // Logged with the time this thread spent on it: the wait for the second core's build, or the build.
  const auto t0 = Clock::now();
  if (workMeshBuild_.valid()) {
    try {
      const PreparedWorkMesh prepared = workMeshBuild_.get();
      workMesh_ = prepared.work;
      if (workMesh_)
        log_.push_back({"work mesh", since(t0), "built in " + std::to_string(prepared.seconds) + " s on a second core, for every field of the mesh"});
    } catch (...) {
      // (out of memory on the helper): built below
    }
    workMeshBuild_ = {};
  }
  if (!workMesh_) {
    workMesh_ = eigenquad::prepareWorkMesh(complex_->subdivision, true);
    log_.push_back({"work mesh", since(t0), "for every field of the mesh"});
  }
  return workMesh_.get();
}

Result<std::shared_ptr<const ReferenceSurface>> Pipeline::referenceSurface() {
  if (!mesh_) return Error{ErrorCode::InvalidArgument, "no mesh is loaded"};
  if (!surface_ && surfaceBuild_.valid()) {
    try {
      surface_ = surfaceBuild_.get();
    } catch (...) {
      // (out of memory on the helper): built again below, where the error reaches the caller
    }
    surfaceBuild_ = {};
  }
  if (!surface_) {  // not prepared, or that build failed: here, with its error
    auto built = ReferenceSurface::build(mesh_);
    if (!built) return built.error();
    surface_ = built.value();
  }
  return surface_;
}

Result<std::shared_ptr<const Operators>> Pipeline::operators(LaplacianKind kind) {
  if (!mesh_) return Error{ErrorCode::InvalidArgument, "no mesh is loaded"};
  if (operators_ && operatorsAsked_ == kind) return operators_;
  const auto t0 = Clock::now();
  auto op = buildOperators(*mesh_, kind, report_.get());
  std::string detail = laplacianName(kind);
  if (!op && op.error().code == ErrorCode::BadFace && kind == LaplacianKind::Cotan) {
    // Zero-area faces have no cotangents; the intrinsic Delaunay triangulation of the same
    // surface has none of them (issue 7: degenerate input is handled, and said so).
    detail = "intrinsic Delaunay instead of cotan (" + op.error().message.substr(0, op.error().message.find(';')) + ")";
    op = buildOperators(*mesh_, LaplacianKind::IntrinsicDelaunay, report_.get());
  }
  if (!op) return op.error();
  operators_ = std::make_shared<const Operators>(std::move(op.value()));
  operatorsAsked_ = kind;
  eigenbasis_.reset();
  complex_.reset();
  hierarchy_.reset();
  resetRemesh();
  log_.push_back({"operators", since(t0), detail});
  return operators_;
}

Result<std::shared_ptr<const Eigenbasis>> Pipeline::eigenbasis(const EigenParams& params, const ProgressCallback& progress) {
  auto op = operators(params.laplacian);
  if (!op) return op.error();
  if (eigenbasis_ && eigenParams_ == params) return eigenbasis_;
  EigenOptions o;
  o.k = params.k;
  o.band = params.band;
  o.bandWidth = params.bandWidth;
  o.tolerance = params.tolerance;
  o.threads = params.threads;
  o.progress = progress;
  const auto t0 = Clock::now();
  auto b = computeEigenbasis(*op.value(), o);
  if (!b) return b.error();
  eigenbasis_ = std::make_shared<const Eigenbasis>(std::move(b.value()));
  eigenParams_ = params;
  complex_.reset();
  hierarchy_.reset();
  resetRemesh();
  log_.push_back({"eigenbasis", since(t0),
                  params.band >= 0 ? "band around " + std::to_string(params.band) : "k = " + std::to_string(params.k)});
  return eigenbasis_;
}

Status Pipeline::ensureTopology() {
  if (topology_) return Status::success();  // the mesh's edges and sides, for every field
  const auto t0 = Clock::now();
  auto t = prepareTopology(*mesh_);
  if (!t) return t.error();
  topology_ = t.value();
  log_.push_back({"topology", since(t0), "for every field of the mesh"});
  return Status::success();
}

Result<std::shared_ptr<const MorseSmaleComplex>> Pipeline::complex(const EigenParams& params, int field,
                                                                  const ProgressCallback& progress) {
  auto basis = eigenbasis(params, progress);
  if (!basis) return basis.error();
  if (complex_ && complexField_ == field && complexParams_ == params) return complex_;
  const Eigenbasis& b = *basis.value();
  const int col = b.column(field);
  if (col < 0)
    return Error{ErrorCode::InvalidArgument, "eigenfield " + std::to_string(field) + " is not among the computed indices " +
                                                 std::to_string(b.firstIndex) + ".." + std::to_string(b.firstIndex + b.count() - 1)};
  if (Status st = ensureTopology(); !st) return st.error();
  prepareWorkMesh();  // on the second core while this thread extracts the complex
  const auto t0 = Clock::now();
  const Eigen::VectorXd x = b.vectors.col(col);
  auto c = extractMorseSmaleComplex(*mesh_, std::vector<double>(x.data(), x.data() + x.size()), topology_.get());
  if (!c) return c.error();
  const double extract = since(t0);
  const auto t1 = Clock::now();
  auto h = buildPersistenceHierarchy(*c);
  if (!h) return h.error();
  resetRemesh();
  complex_ = std::make_shared<const MorseSmaleComplex>(std::move(c.value()));
  hierarchy_ = std::make_shared<const PersistenceHierarchy>(std::move(h.value()));
  complexParams_ = params;
  complexField_ = field;
  log_.push_back({"complex", extract, "field " + std::to_string(field)});
  log_.push_back({"hierarchy", since(t1), std::to_string(hierarchy_->cancellations.size()) + " cancellations"});
  return complex_;
}

Result<std::vector<Pipeline::FieldCells>> Pipeline::fieldCells(const EigenParams& params, int first, int last,
                                                                const std::function<Result<std::size_t>(const PersistenceHierarchy&)>& stepsOf) {
  auto basis = eigenbasis(params);
  if (!basis) return basis.error();
  const Eigenbasis& b = *basis.value();
  if (first > last) return std::vector<FieldCells>{};
  if (b.column(first) < 0 || b.column(last) < 0)
    return Error{ErrorCode::InvalidArgument, "eigenfields " + std::to_string(first) + ".." + std::to_string(last) + " are not among the computed indices " +
                                                 std::to_string(b.firstIndex) + ".." + std::to_string(b.firstIndex + b.count() - 1)};
  if (Status st = ensureTopology(); !st) return st.error();
  prepareWorkMesh();
  const auto t0 = Clock::now();
  std::vector<FieldCells> out(static_cast<std::size_t>(last - first + 1));
  const int threads = detail::stageThreads();
  detail::forEachIndex(out.size(), threads, [&](std::size_t i, int) {
    FieldCells& f = out[i];
    f.field = first + static_cast<int>(i);
    const Eigen::VectorXd x = b.vectors.col(b.column(f.field));
    auto c = extractMorseSmaleComplex(*mesh_, std::vector<double>(x.data(), x.data() + x.size()), topology_.get());
    if (!c) return void(f.error = c.error());
    auto h = buildPersistenceHierarchy(*c);
    if (!h) return void(f.error = h.error());
    auto steps = stepsOf(*h);
    if (!steps) return void(f.error = steps.error());
    f.cells = cellsAtLevel(*h, *steps);
  });
  log_.push_back({"complexes", since(t0), "fields " + std::to_string(first) + ".." + std::to_string(last) + " on " + std::to_string(threads) +
                                              (threads == 1 ? " thread" : " threads")});
  return out;
}

Result<SimplifiedComplex> Pipeline::level(std::size_t steps) {
  if (!hierarchy_) return Error{ErrorCode::InvalidArgument, "no complex has been computed yet"};
  const auto t0 = Clock::now();
  auto l = complexAtLevel(*hierarchy_, steps);
  if (!l) return l.error();
  log_.push_back({"level", since(t0), std::to_string(steps) + " cancellations"});
  return l;
}

Result<std::shared_ptr<const OptimizedComplex>> Pipeline::optimized(std::size_t steps, const OptimizeOptions& options) {
  if (!hierarchy_ || !complex_) return Error{ErrorCode::InvalidArgument, "no complex has been computed yet"};
  if (optimized_ && optimizedSteps_ == steps && optimizeOptions_ == options) return optimized_;
  auto l = level(steps);
  if (!l) return l.error();
  const WorkMesh* work = workMesh(options);
  const auto t0 = Clock::now();
  auto o = optimizeComplex(*complex_, *l, options, work);
  if (!o) return o.error();
  resetRemesh();
  optimized_ = std::make_shared<const OptimizedComplex>(std::move(o.value()));
  optimizedSteps_ = steps;
  optimizeOptions_ = options;
  log_.push_back({"optimize", since(t0), std::to_string(optimized_->cells.size()) + " cells, " + std::to_string(optimized_->stats.passes) + " passes"});
  return optimized_;
}

Result<std::shared_ptr<const CellParameterization>> Pipeline::parameterization(std::size_t steps, const OptimizeOptions& options) {
  auto o = optimized(steps, options);
  if (!o) return o.error();
  if (parameterization_) return parameterization_;
  const auto t0 = Clock::now();
  auto p = parameterizeCells(*o.value());
  if (!p) return p.error();
  parameterization_ = std::make_shared<const CellParameterization>(std::move(p.value()));
  log_.push_back({"parameterize", since(t0), std::to_string(parameterization_->patches.size()) + " cells"});
  return parameterization_;
}

Result<std::shared_ptr<const QuadMesh>> Pipeline::quadMesh(std::size_t steps, int d, const OptimizeOptions& options) {
  auto p = parameterization(steps, options);
  if (!p) return p.error();
  if (quadMesh_ && quadD_ == d) return quadMesh_;
  const auto t0 = Clock::now();
  auto q = resampleCells(*optimized_, *p.value(), d);
  if (!q) return q.error();
  quadMesh_ = std::make_shared<const QuadMesh>(std::move(q.value()));
  quadD_ = d;
  log_.push_back({"resample", since(t0), "d = " + std::to_string(d) + ", " + std::to_string(quadMesh_->mesh.faceCount()) + " quads"});
  return quadMesh_;
}

}  // namespace eigenquad
