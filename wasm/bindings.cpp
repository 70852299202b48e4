// The only Embind code of the project: flat typed arrays and plain objects in and out.
// Arrays leave the heap as copies (typed_memory_view(...).slice()), never as views, because
// memory growth detaches views. Errors come back as {ok:false, code, message}; the JS wrapper
// (eigenquad.js) turns them into EigenquadError. Nothing here throws into JS.
//
// Two faces:
//   loadMesh(bytes, fileName)  a stateless convenience: read + report, nothing kept.
//   Session                    one eigenquad::Pipeline kept in the wasm heap, so the stage
//                              results (mesh, operators, eigenbasis) stay where they were
//                              computed and a parameter change recomputes only what it makes
//                              stale. Only what JS asks for (one eigenfield, the eigenvalues)
//                              is copied out. complex() and level() add the Morse-Smale
//                              complex of one eigenfield and the levels of its hierarchy;
//                              quadMesh() the d x d quad mesh of a level (optimize ->
//                              parameterize -> resample, then relax / subdivide / quality),
//                              parameterization() the cells' unit-square maps behind it.
#include <emscripten/bind.h>
#include <emscripten/heap.h>
#include <emscripten/val.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <algorithm>
#include <utility>
#include <exception>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/operators.hpp"
#include "eigenquad/pipeline.hpp"
#include "eigenquad/quad_ops.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/remesh.hpp"
#include "eigenquad/simplify.hpp"

#include <nlohmann/json.hpp>

using emscripten::val;
namespace eq = eigenquad;

namespace {

template <class T>
val copyOut(const T* data, std::size_t size) {
  return val(emscripten::typed_memory_view(size, data)).call<val>("slice");
}

template <class T>
val copyOut(const std::vector<T>& v) {
  return copyOut(v.data(), v.size());
}

val copyOut(const Eigen::VectorXd& v) { return copyOut(v.data(), static_cast<std::size_t>(v.size())); }

val errorValue(eq::ErrorCode code, const std::string& message) {
  val out = val::object();
  out.set("ok", false);
  out.set("code", std::string(eq::errorCodeName(code)));
  out.set("message", message);
  return out;
}

val errorValue(const eq::Error& e) { return errorValue(e.code, e.message); }

val okValue() {
  val out = val::object();
  out.set("ok", true);
  return out;
}

// Runs `body` and maps the exceptions that can reach this layer (allocation failure, a bug
// in a library) to error values: a throw must never unwind into JS.
template <class F>
val guarded(const std::string& what, F&& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return errorValue(eq::ErrorCode::TooLarge, "out of memory while " + what);
  } catch (const std::exception& e) {
    return errorValue(eq::ErrorCode::Internal, "internal error while " + what + ": " + e.what());
  } catch (...) {
    return errorValue(eq::ErrorCode::Internal, "internal error while " + what + " (an unknown exception)");
  }
}

// Reads the file's bytes; the format comes from fileName's extension, or from the content.
eq::Result<eq::ReadResult> readBytes(const std::string& bytes, const std::string& fileName, const eq::ReadLimits& limits = {}) {
  auto format = eq::formatFromPath(fileName);
  if (!format) format = eq::sniffFormat(bytes);
  if (!format) return format.error();
  return eq::readMesh(bytes, *format, limits);
}

// ---- heap budget ---------------------------------------------------------------------------
//
// The wasm heap grows on demand up to MAXIMUM_MEMORY (4 GB) and cannot go further: a mesh
// whose pipeline needs more would abort the module half-way through a solve. Session.load
// refuses such a mesh right after reading it, before any expensive stage, by this estimate of
// the heap the page's pipeline (complex of a band-solved eigenfield, its hierarchy, the quad
// mesh at d = 12 with relaxation) needs. Measured by bench/bench_wasm_heap.mjs (heap size after
// each stage, fresh module per mesh, bumpy tori): 172 MB at 50k vertices, 616 MB at 200k,
// 1.63 GB at 500k (the quad-mesh stage is the peak; the complex alone 83 MB / 357 MB / 967 MB),
// i.e. 3.2-3.6 KB per vertex including the heap's own 20 % growth steps. The estimate takes the
// high end, so it is an upper bound on these meshes: about 1.18M vertices fit in 4 GB.
constexpr double kHeapBaseBytes = 32.0 * 1024 * 1024;  // the module's initial memory
constexpr double kHeapBytesPerVertex = 3600;

double estimateHeapBytes(double vertices) { return kHeapBaseBytes + kHeapBytesPerVertex * vertices; }

double heapMaxBytes() { return static_cast<double>(emscripten_get_heap_max()); }

// "3.2M", "48k", "950": a vertex count for a sentence.
std::string roughCount(double n) {
  char buf[32];
  if (n >= 1e6) std::snprintf(buf, sizeof buf, "%.1fM", n / 1e6);
  else if (n >= 1e4) std::snprintf(buf, sizeof buf, "%.0fk", n / 1e3);
  else std::snprintf(buf, sizeof buf, "%.0f", n);
  return buf;
}

// "5.1 GB", "238 MB" (binary units, as the 4 GB of the heap).
std::string roughBytes(double b) {
  char buf[32];
  if (b >= 1024.0 * 1024 * 1024) std::snprintf(buf, sizeof buf, "%.1f GB", b / (1024.0 * 1024 * 1024));
  else std::snprintf(buf, sizeof buf, "%.0f MB", b / (1024.0 * 1024));
  std::string s = buf;
  if (s.size() > 5 && s.compare(s.size() - 5, 5, ".0 GB") == 0) s.replace(s.size() - 5, 2, "");
  return s;
}

// Test hook (tests/wasm, and tests/e2e through the worker's test-only request): allocates
// 64 MB blocks until the heap cannot grow, as a real out-of-memory would. The build has wasm
// exceptions (-fwasm-exceptions), so the failing new throws std::bad_alloc, guarded() turns it
// into "out of memory while ..." (TooLarge) as for any stage, and the blocks are freed; the
// heap stays at its maximum (it never shrinks). Never called by the page.
val exhaustMemoryForTest() {
  std::vector<std::unique_ptr<char[]>> hoard;
  return guarded("allocating for the out-of-memory test", [&] {
    for (;;) {
      hoard.emplace_back(new char[64u << 20]);
      hoard.back()[0] = 1;
    }
    return okValue();
  });
}

// {ok:true, positions, indices, report (JSON text), info}: the reply of loadMesh and Session.load.
val meshValue(const eq::Mesh& mesh, const eq::MeshReport& report, const eq::ReadInfo& readInfo) {
  val out = okValue();
  out.set("positions", copyOut(mesh.positions));
  out.set("indices", copyOut(mesh.indices));
  out.set("report", eq::reportToJson(report, -1));
  val info = val::object();
  info.set("format", std::string(eq::formatName(readInfo.format)));
  info.set("polygons_read", static_cast<double>(readInfo.polygonsRead));
  info.set("polygons_triangulated", static_cast<double>(readInfo.polygonsTriangulated));
  info.set("vertices_welded", static_cast<double>(readInfo.verticesWelded));
  out.set("info", info);
  return out;
}

// A three-fold pillow: a UV sphere (nu around, nv rings, poles at z = +-1.3) pushed out by
// r = 1 + a sin^3(theta) cos(3 phi), with the ring vertices at phi = (i + 1/2) 2 pi / nu. With nu
// a multiple of 6 the mesh has the symmetry of its shape (3-fold rotation about z, mirrors
// through it), so an eigenfield odd under the mirrors is ~ r^3 sin(3 phi) near the pole: a
// monkey saddle, whose link changes sign 6 times, i.e. a multi-saddle the complex splits into
// two simple saddles (paper Sec. 3.1). For the page's teaching of that split; tests/wasm and
// tests/e2e build the same mesh.
eq::Mesh makePillow(int nu = 48, int nv = 32, double a = 0.25) {
  constexpr double kPi = 3.14159265358979323846;
  eq::Mesh m;
  m.positions = {0, 0, 1.3};
  for (int j = 1; j < nv; ++j) {
    const double th = kPi * j / nv;
    for (int i = 0; i < nu; ++i) {
      const double ph = 2 * kPi * (i + 0.5) / nu;
      const double r = 1 + a * std::pow(std::sin(th), 3) * std::cos(3 * ph);
      m.positions.insert(m.positions.end(), {r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), 1.3 * r * std::cos(th)});
    }
  }
  m.positions.insert(m.positions.end(), {0, 0, -1.3});
  const int south = static_cast<int>(m.positions.size() / 3) - 1;
  auto id = [&](int j, int i) { return 1 + (j - 1) * nu + ((i % nu) + nu) % nu; };
  for (int i = 0; i < nu; ++i) m.indices.insert(m.indices.end(), {0, id(1, i), id(1, i + 1)});
  for (int j = 1; j < nv - 1; ++j)
    for (int i = 0; i < nu; ++i)
      m.indices.insert(m.indices.end(), {id(j, i), id(j + 1, i), id(j + 1, i + 1), id(j, i), id(j + 1, i + 1), id(j, i + 1)});
  for (int i = 0; i < nu; ++i) m.indices.insert(m.indices.end(), {south, id(nv - 1, i + 1), id(nv - 1, i)});
  return m;
}

// A built-in sample as OFF text: "torus" (64 x 32 grid), "genus2" (the smoothed boundary of a
// slab with two square holes, generate.hpp) or "pillow" (makePillow). {ok, name, text} or an
// error naming the samples.
val sampleMesh(const std::string& name) {
  return guarded("making the sample " + name, [&] {
    eq::Mesh mesh;
    if (name == "torus") mesh = eq::makeTorus(64, 32);
    else if (name == "genus2") mesh = eq::subdivideMidpoint(eq::makeGenusSurface(2, 6, 2));
    else if (name == "pillow") mesh = makePillow();
    else return errorValue(eq::ErrorCode::InvalidArgument, "unknown sample '" + name + "' (known: torus, genus2, pillow)");
    auto text = eq::writeMesh(mesh, eq::MeshFormat::Off);
    if (!text) return errorValue(text.error());
    val out = okValue();
    out.set("name", name + ".off");
    out.set("text", *text);
    return out;
  });
}

// bytes: the file's bytes (Embind copies a Uint8Array into the std::string).
// fileName: used for the format (extension); content sniffing when it has none.
val loadMesh(const std::string& bytes, const std::string& fileName) {
  return guarded("reading " + fileName, [&] {
    auto read = readBytes(bytes, fileName);
    if (!read) return errorValue(read.error());
    auto report = eq::analyzeMesh(read->mesh);
    if (!report) return errorValue(report.error());
    return meshValue(read->mesh, *report, read->info);
  });
}

// ---- parameters from JS ------------------------------------------------------------------
// The JS wrapper validates first (TypeError / EigenquadError); these checks keep the C++ side
// safe on its own (a double outside int's range converted to int is undefined behaviour).

std::string typeName(const val& v) {
  if (v.isNull()) return "null";
  if (v.isArray()) return "an array";
  return v.typeOf().as<std::string>();
}

// An integer parameter, or `fallback` when absent (undefined).
eq::Result<int> intParam(const val& params, const char* key, int fallback) {
  const val v = params[key];
  if (v.isUndefined()) return fallback;
  if (!v.isNumber())
    return eq::Error{eq::ErrorCode::InvalidArgument, std::string("eigenbasis parameter '") + key + "' must be a number, got " + typeName(v)};
  const double d = v.as<double>();
  if (!std::isfinite(d) || d != std::floor(d) || d < -2147483648.0 || d > 2147483647.0)
    return eq::Error{eq::ErrorCode::InvalidArgument,
                     std::string("eigenbasis parameter '") + key + "' must be an integer, got " + val(d).call<std::string>("toString")};
  return static_cast<int>(d);
}

eq::Result<eq::EigenParams> eigenParamsFrom(const val& params) {
  eq::EigenParams p;
  if (params.isUndefined() || params.isNull()) return p;
  if (params.typeOf().as<std::string>() != "object" || params.isArray())
    return eq::Error{eq::ErrorCode::InvalidArgument, "eigenbasis parameters must be an object, got " + typeName(params)};

  const val lap = params["laplacian"];
  if (!lap.isUndefined()) {
    if (!lap.isString())
      return eq::Error{eq::ErrorCode::InvalidArgument, "eigenbasis parameter 'laplacian' must be a string, got " + typeName(lap)};
    auto kind = eq::parseLaplacianKind(lap.as<std::string>());
    if (!kind) return kind.error();
    p.laplacian = *kind;
  }
  auto k = intParam(params, "k", p.k);
  if (!k) return k.error();
  auto band = intParam(params, "band", p.band);
  if (!band) return band.error();
  auto width = intParam(params, "bandWidth", p.bandWidth);
  if (!width) return width.error();
  auto threads = intParam(params, "threads", p.threads);
  if (!threads) return threads.error();
  if (*threads < 0 || *threads > eq::kMaxSolverThreads)
    return eq::Error{eq::ErrorCode::InvalidArgument, "eigenbasis parameter 'threads' must be 0 (automatic), 1 or " +
                                                         std::to_string(eq::kMaxSolverThreads) + ", got " + std::to_string(*threads)};
  p.k = *k;
  p.band = *band;
  p.bandWidth = *width;
  p.threads = *threads;

  const val tol = params["tolerance"];
  if (!tol.isUndefined()) {
    if (!tol.isNumber())
      return eq::Error{eq::ErrorCode::InvalidArgument, "eigenbasis parameter 'tolerance' must be a number, got " + typeName(tol)};
    p.tolerance = tol.as<double>();
  }
  if (!(p.tolerance > 0 && p.tolerance < 1))
    return eq::Error{eq::ErrorCode::InvalidArgument, "eigenbasis parameter 'tolerance' must be in (0, 1), got " + std::to_string(p.tolerance)};
  if (p.band < -1)
    return eq::Error{eq::ErrorCode::InvalidArgument, "eigenbasis parameter 'band' must be -1 (full mode) or a spectrum index >= 0, got " +
                                                         std::to_string(p.band)};
  // The parameters a mode ignores are reset, so changing them does not make the cache stale.
  const eq::EigenParams defaults;
  if (p.band >= 0) p.k = defaults.k;
  else p.bandWidth = defaults.bandWidth;
  // The ranges that depend on the mesh (k < #V, band < #V) are the core's to check.
  return p;
}

// A JS progress function (or undefined) as the core's callback: called with
// {phase, operations, seconds}; returning exactly false cancels the solve.
eq::ProgressCallback progressFrom(const val& fn) {
  if (fn.isUndefined() || fn.isNull()) return {};
  return [fn](const eq::SolverProgress& p) {
    val info = val::object();
    info.set("phase", std::string(p.phase));
    info.set("operations", static_cast<double>(p.operations));
    info.set("seconds", p.seconds);
    return !fn(info).strictlyEquals(val(false));
  };
}

// Tells a JS progress function (or undefined) that stage `phase` starts: {phase, operations: 0,
// seconds: since t0}. The page's progress bar moves on it; the return value is ignored (only the
// eigensolve can be cancelled from its callback).
void stageNotice(const val& fn, const char* phase, std::chrono::steady_clock::time_point t0) {
  if (fn.isUndefined() || fn.isNull()) return;
  val info = val::object();
  info.set("phase", std::string(phase));
  info.set("operations", 0);
  info.set("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  fn(info);
}

// ---- Session -------------------------------------------------------------------------------

class Session {
 public:
  // Reads a mesh file and makes it the session's mesh (every stage result becomes stale).
  // The reply is the same as loadMesh's. A failed load keeps the previous mesh and results.
  val load(const std::string& bytes, const std::string& fileName) { return load(bytes, fileName, val::object()); }

  // options: {maxVertices, maxHeapBytes}, both optional: the readers' vertex cap (ReadLimits)
  // and the heap the mesh may need by estimateHeapBytes (default: all the heap can grow to).
  // A mesh over either is refused (TooLarge) before it replaces the current one.
  val load(const std::string& bytes, const std::string& fileName, const val& options) {
    return guarded("reading " + fileName, [&] {
      const auto t0 = std::chrono::steady_clock::now();
      eq::ReadLimits limits;
      if (options.hasOwnProperty("maxVertices")) limits.maxVertices = static_cast<std::size_t>(options["maxVertices"].as<double>());
      const double maxHeap = options.hasOwnProperty("maxHeapBytes") ? options["maxHeapBytes"].as<double>() : heapMaxBytes();
      auto read = readBytes(bytes, fileName, limits);
      if (!read) return errorValue(read.error());
      const double vertices = static_cast<double>(read->mesh.vertexCount());
      if (const double need = estimateHeapBytes(vertices); need > maxHeap) {
        const std::string room = maxHeap >= heapMaxBytes() ? "the " + roughBytes(heapMaxBytes()) + " WebAssembly heap"
                                                           : "the " + roughBytes(maxHeap) + " set as the cap of the WebAssembly heap";
        return errorValue(eq::ErrorCode::TooLarge, "a mesh of " + roughCount(vertices) + " vertices needs about " + roughBytes(need) +
                                                       ", more than " + room + "; use the eigenquad CLI for it");
      }
      const double readSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const eq::ReadInfo info = read->info;
      const std::size_t logBefore = pipeline_.log().size();
      // As the CLI's remesh: repeats of a face and faces with a repeated vertex are removed
      // (removeRepeatedFaces), and the reply and the quad reports say so ('cleanup').
      eq::FaceCleanup cleanup;
      eq::Mesh mesh = eq::removeRepeatedFaces(read->mesh, cleanup);
      if (auto st = pipeline_.setMesh(std::move(mesh)); !st) return errorValue(st.error());
      cleanup_ = {{"duplicate_faces_removed", cleanup.duplicateFaces},
                  {"repeated_vertex_faces_removed", cleanup.repeatedIndexFaces},
                  {"first_removed", cleanup.samples}};
      current_.reset();
      complex_.reset();
      hierarchy_.reset();
      field_ = -1;
      meshName_ = fileName;
      timings_.clear();
      timings_.emplace_back("read", readSeconds);
      recordTimings(logBefore);
      val out = meshValue(*pipeline_.mesh(), *pipeline_.report(), info);
      out.set("cleanup", cleanup_.dump());
      return out;
    });
  }

  // params: {laplacian, k, band, bandWidth, tolerance, threads}, any key may be missing (EigenParams
  // defaults). progress: a function or undefined (see progressFrom).
  val eigenbasis(const val& params, const val& progress) {
    return guarded("computing the eigenbasis", [&] {
      if (!pipeline_.mesh()) return errorValue(eq::ErrorCode::InvalidArgument, "no mesh is loaded: call load() before eigenbasis()");
      if (!progress.isUndefined() && !progress.isNull() && progress.typeOf().as<std::string>() != "function")
        return errorValue(eq::ErrorCode::InvalidArgument, "the progress callback must be a function, got " + typeName(progress));
      auto p = eigenParamsFrom(params);
      if (!p) return errorValue(p.error());
      const std::size_t logBefore = pipeline_.log().size();
      auto basis = pipeline_.eigenbasis(*p, progressFrom(progress));
      if (!basis) return errorValue(basis.error());
      auto op = pipeline_.operators(p->laplacian);  // cached: the solve just used it
      if (!op) return errorValue(op.error());
      bool solved = false;
      for (std::size_t i = logBefore; i < pipeline_.log().size(); ++i) solved |= pipeline_.log()[i].stage == "eigenbasis";
      recordTimings(logBefore);
      current_ = basis.value();
      return basisValue(*current_, *op.value(), *p, !solved);
    });
  }

  // Eigenfield of spectrum index j (#V values, M-orthonormal) from the last computed eigenbasis.
  val eigenfield(const val& index) {
    return guarded("copying an eigenfield", [&] {
      if (!current_) return errorValue(eq::ErrorCode::InvalidArgument, "no eigenbasis has been computed: call eigenbasis() first");
      const std::string available = current_->count() == 1 ? "index " + std::to_string(current_->firstIndex)
                                                           : "indices " + std::to_string(current_->firstIndex) + ".." +
                                                                 std::to_string(current_->firstIndex + current_->count() - 1);
      const double d = index.isNumber() ? index.as<double>() : NAN;
      if (!std::isfinite(d) || d != std::floor(d))
        return errorValue(eq::ErrorCode::InvalidArgument, "the eigenfield index must be an integer (the current eigenbasis has " + available + ")");
      const int col = d >= -2147483648.0 && d <= 2147483647.0 ? current_->column(static_cast<int>(d)) : -1;
      if (col < 0)
        return errorValue(eq::ErrorCode::InvalidArgument, "eigenfield " + val(d).call<std::string>("toString") +
                                                              " is not in the current eigenbasis, which has " + available);
      const auto rows = static_cast<std::size_t>(current_->vectors.rows());
      val out = okValue();
      out.set("index", current_->firstIndex + col);
      out.set("value", current_->values[col]);
      out.set("field", copyOut(current_->vectors.data() + rows * static_cast<std::size_t>(col), rows));
      return out;
    });
  }

  // The Morse-Smale complex of eigenfield `field` of eigenbasis(params), with its whole
  // persistence hierarchy (Pipeline::complex: cached by (params, field)). Copies out what
  // does not change with the level: the critical points, the cancellation sequence and the
  // barycentric subdivision's geometry (drawn once per complex; level() only relabels it).
  val complex(const val& params, const val& field, const val& progress) {
    return guarded("computing the Morse-Smale complex", [&] {
      if (!pipeline_.mesh()) return errorValue(eq::ErrorCode::InvalidArgument, "no mesh is loaded: call load() before complex()");
      if (!progress.isUndefined() && !progress.isNull() && progress.typeOf().as<std::string>() != "function")
        return errorValue(eq::ErrorCode::InvalidArgument, "the progress callback must be a function, got " + typeName(progress));
      auto p = eigenParamsFrom(params);
      if (!p) return errorValue(p.error());
      const double d = field.isNumber() ? field.as<double>() : NAN;
      if (!std::isfinite(d) || d != std::floor(d) || d < 0 || d > 2147483647.0)
        return errorValue(eq::ErrorCode::InvalidArgument, "the eigenfield index of complex() must be an integer >= 0, got " +
                                                              (field.isNumber() ? val(d).call<std::string>("toString") : typeName(field)));
      const int j = static_cast<int>(d);
      const std::size_t logBefore = pipeline_.log().size();
      // The eigenbasis first (its solver reports progress), then the stage notice of the
      // extraction: Pipeline::complex finds that eigenbasis cached.
      const auto t0 = std::chrono::steady_clock::now();
      auto solved = pipeline_.eigenbasis(*p, progressFrom(progress));
      if (!solved) {
        recordTimings(logBefore);
        return errorValue(solved.error());
      }
      stageNotice(progress, "complex", t0);
      auto c = pipeline_.complex(*p, j, {});
      if (!c) return errorValue(c.error());
      auto basis = pipeline_.eigenbasis(*p);  // cached: complex() just used it
      if (!basis) return errorValue(basis.error());
      const auto h = pipeline_.hierarchy();
      if (!h) return errorValue(eq::ErrorCode::Internal, "the pipeline returned a complex without its hierarchy");
      bool computed = false;
      for (std::size_t i = logBefore; i < pipeline_.log().size(); ++i) computed |= pipeline_.log()[i].stage == "complex";
      recordTimings(logBefore);
      current_ = basis.value();
      complex_ = c.value();
      hierarchy_ = h;
      field_ = j;
      multiplicity_ = multiSaddlesOf(*complex_).multiplicity;
      return complexValue(*complex_, *h, *current_, j, !computed);
    });
  }

  // A level of the current complex's hierarchy. spec: exactly one of {steps: integer},
  // {persistence: fraction in [0, 1]}, {cells: integer >= 0}, {auto: true}.
  // options: undefined, or {cellLabels: boolean} (default true): false leaves out
  // cellOfTriangle, 6 labels per mesh face (2.4 MB at 100k faces): a fresh array of that size
  // per slider move cost ~10 ms to allocate and fed the garbage collector (README, Numbers).
  val level(const val& spec, const val& options) {
    return guarded("computing a level of the complex", [&] {
      // The pipeline drops its hierarchy when a new mesh or eigenbasis makes it stale.
      if (!complex_ || !hierarchy_ || pipeline_.hierarchy() != hierarchy_)
        return errorValue(eq::ErrorCode::InvalidArgument, "no Morse-Smale complex is current: call complex() before level()");
      bool labels = true;
      if (!options.isUndefined() && !options.isNull()) {
        if (options.typeOf().as<std::string>() != "object" || options.isArray())
          return errorValue(eq::ErrorCode::InvalidArgument, "level options must be an object such as {cellLabels: false}, got " + typeName(options));
        const val flag = options["cellLabels"];
        if (!flag.isUndefined()) {
          if (!flag.isTrue() && !flag.isFalse())
            return errorValue(eq::ErrorCode::InvalidArgument, "level option 'cellLabels' must be a boolean, got " + typeName(flag));
          labels = flag.isTrue();
        }
      }
      auto choice = levelChoiceFrom(spec, *hierarchy_);
      if (!choice) return errorValue(choice.error());
      const std::size_t logBefore = pipeline_.log().size();
      auto l = pipeline_.level(choice->steps);
      if (!l) return errorValue(l.error());
      recordTimings(logBefore);
      return levelValue(*complex_, *l, *choice, multiplicity_, labels);
    });
  }

  // The quad mesh of level spec.level of the current complex: Pipeline::quadMesh (optimize,
  // parameterize and resample, cached: a new d re-runs only "resample"), then spec.relax
  // iterations of tangential relaxation onto the input mesh, snapping (spec.snap), spec.orthogonalize orthogonality iterations, the diagonal
  // alignment (always), fitting (spec.fit) and spec.subdivide Catmull-Clark levels (none of
  // them cached), and the quality report of the result against the input. spec: {level (steps, integer in 0..hierarchy length; absent: the auto level),
  // d (integer 1..256), relax (0..100000, default 0), orthogonalize (orthogonality iterations
  // after the relaxation and snapping, 0..100000, default 0; none without relax), subdivide (0..6, default 0),
  // fixExtraordinary (boolean, default false), snap (feature snapping tolerance, 0..0.1 of the
  // bounding-box diagonal, default 0: off; remesh.hpp), fit (rounds of fitting along the normals,
  // integer 0..20, default 0: off; fit.hpp)}. progress: a function or undefined, told when
  // each stage starts ({phase: 'optimize' | 'parameterize' | 'resample' | 'relax' | 'snap' | 'orthogonalize' | 'diagonals' | 'fit' | 'subdivide' |
  // 'quality', operations: 0, seconds}); a cached stage is announced too and takes no time.
  val quadMesh(const val& spec, const val& progress) {
    return guarded("computing the quad mesh", [&] {
      if (!complex_ || !hierarchy_ || pipeline_.hierarchy() != hierarchy_)
        return errorValue(eq::ErrorCode::InvalidArgument, "no Morse-Smale complex is current: call complex() before quadMesh()");
      if (!progress.isUndefined() && !progress.isNull() && progress.typeOf().as<std::string>() != "function")
        return errorValue(eq::ErrorCode::InvalidArgument, "the progress callback must be a function, got " + typeName(progress));
      auto s = quadSpecFrom(spec, *hierarchy_);
      if (!s) return errorValue(s.error());
      const std::size_t logBefore = pipeline_.log().size();
      const auto t0 = std::chrono::steady_clock::now();
      // Stage by stage (each cached in the pipeline), so that the progress can name them; a
      // failure returns at once (the pipeline caches no failure, so asking again would redo it).
      // The input's closest-point grid for relax / snap / diagonals, built meanwhile where the
      // module has a second thread (built once per mesh and kept: a new d or relaxation reuses it).
      pipeline_.prepareReferenceSurface();
      stageNotice(progress, "optimize", t0);
      if (auto o = pipeline_.optimized(s->steps, optimizeOptions()); !o) {
        recordTimings(logBefore);
        return errorValue(o.error());
      }
      stageNotice(progress, "parameterize", t0);
      if (auto pz = pipeline_.parameterization(s->steps, optimizeOptions()); !pz) {
        recordTimings(logBefore);
        return errorValue(pz.error());
      }
      stageNotice(progress, "resample", t0);
      auto quads = pipeline_.quadMesh(s->steps, s->d, optimizeOptions());
      recordTimings(logBefore);
      if (!quads) return errorValue(quads.error());
      auto optimized = pipeline_.optimized(s->steps, optimizeOptions());  // cached: quadMesh() just used it
      if (!optimized) return errorValue(optimized.error());
      const eq::QuadMesh& q = *quads.value();
      auto surface = pipeline_.referenceSurface();
      if (!surface) return errorValue(surface.error());
      const eq::ReferenceSurface& input = *surface.value();
      using Clock = std::chrono::steady_clock;
      auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
      nlohmann::ordered_json t;
      for (const auto& [stage, seconds] : timings_) t[stage] = seconds;
      eq::RemeshParams p;  // the CLI's relaxation step and repair, and its snapping settings
      p.relax = s->relax;
      p.orthogonalize = s->orthogonalize;
      p.fixExtraordinary = s->fixExtraordinary;
      p.snap = s->snap;
      p.fit = s->fit;
      p.subdivide = s->subdivide;
      p.alignDiagonals = true;
      eq::RemeshResult r;  // the stages after the resampling, as the CLI runs them
      if (eq::Status st = eq::finishStages(q, &input, input.mesh(), p, r, [&](const char* stage) { stageNotice(progress, stage, t0); }); !st)
        return errorValue(st.error());
      for (const auto& e : r.timings) t[e.stage] = e.seconds;
      eq::Mesh& result = r.mesh;
      stageNotice(progress, "quality", t0);
      const auto tq = Clock::now();
      auto quality = eq::measureQuadMesh(result, input);
      if (!quality) return errorValue(quality.error());
      t["quality"] = since(tq);

      const eq::OptimizedComplex& o = *optimized.value();
      nlohmann::ordered_json j = nlohmann::ordered_json::parse(eq::qualityToJson(*quality));
      j["mesh"] = meshName_;
      j["field"] = field_;
      j["level"] = s->steps;
      j["d"] = s->d;
      j["relax"] = s->relax;
      j["relax_extra"] = r.relaxExtra;
      j["orthogonalize"] = s->orthogonalize;
      j["angle_mean_deviation_before_orthogonalize_deg"] =
          r.angleBeforeOrthogonalizeDeg ? nlohmann::ordered_json(*r.angleBeforeOrthogonalizeDeg) : nlohmann::ordered_json();
      j["snap"] = s->snap;
      j["snapped"] = r.snapped;
      j["fit"] = s->fit;
      if (r.fitted.rounds > 0)
        j["fitted"] = nlohmann::ordered_json::parse(eq::fitStatsJson(r.fitted));
      j["rotated_quads"] = r.rotatedQuads;
      j["subdivide"] = s->subdivide;
      j["collapsed_doublets"] = q.collapsedDoublets;
      j["cleanup"] = cleanup_;
      j["threshold"] = s->steps > 0 ? hierarchy_->cancellations[s->steps - 1].effectivePersistence : 0.0;
      j["sliver_ratio"] = optimizeOptions().sliverRatio;
      j.update(nlohmann::ordered_json::parse(eq::baseComplexJson(o)));
      j["timings"] = t;

      // Per-vertex kinds and per-face cells of the result: Catmull-Clark keeps the old vertices'
      // ids and puts the 4 children of face f at 4f..4f+3, so both carry over; vertices it adds
      // are kind -1.
      const std::size_t nv = result.vertexCount(), nf = result.faceCount();
      std::vector<int8_t> kind(nv, -1);
      for (std::size_t v = 0; v < q.vertexKind.size() && v < nv; ++v) kind[v] = static_cast<int8_t>(q.vertexKind[v]);
      std::vector<int32_t> faceCell(nf);
      for (std::size_t f = 0; f < nf; ++f) faceCell[f] = q.faceCell[f >> (2 * s->subdivide)];

      val out = okValue();
      out.set("positions", copyOut(result.positions));
      out.set("quads", copyOut(result.indices));
      out.set("vertexKind", copyOut(kind));
      out.set("faceCell", copyOut(faceCell));
      out.set("report", j.dump(2));

      // The base complex's arcs (optimized), as polylines over its subdivision nodes, and the
      // optimizer's snapshots (OptimizeSnapshots) for the stepper.
      out.set("arcs", arcsValue(o.arcs, o.positions));
      val stages = val::object();
      stages.set("beforeRerouting", arcsValue(o.snapshots.beforeRerouting, o.positions));
      stages.set("afterMerging", arcsValue(o.snapshots.afterMerging, o.positions));
      std::vector<float> away, six;
      for (int32_t nd : o.snapshots.mergedAway)
        for (int k = 0; k < 3; ++k) away.push_back(static_cast<float>(o.positions[3 * static_cast<std::size_t>(nd) + k]));
      for (const auto& cp : o.criticalPoints)
        if (cp.type == eq::CriticalType::Saddle && cp.valence > 4)
          for (int k = 0; k < 3; ++k) six.push_back(static_cast<float>(o.positions[3 * static_cast<std::size_t>(cp.node) + k]));
      stages.set("mergedAway", copyOut(away));
      stages.set("mergedSaddles", copyOut(six));
      out.set("stages", stages);
      return out;
    });
  }

  // The per-cell parameterization of level spec.level (absent: the auto level) of the current
  // complex: Pipeline::parameterization, the one quadMesh() uses (cached: after a quadMesh() of
  // that level nothing is recomputed). Every cell's patch is its own piece (a node on a cell's
  // boundary appears once per cell, a node on a slit twice): {cells, vertexStart (cells + 1),
  // triangleStart (cells + 1), positions (Float32, 3 per vertex), uv (Float32, 2 per vertex, in
  // [0,1]^2: min (0,0), saddleA (1,0), max (1,1), saddleB (0,1)), triangles (Uint32, 3 per
  // sub-triangle, indices into the concatenated vertices)}.
  val parameterization(const val& spec) {
    return guarded("computing the parameterization", [&] {
      if (!complex_ || !hierarchy_ || pipeline_.hierarchy() != hierarchy_)
        return errorValue(eq::ErrorCode::InvalidArgument, "no Morse-Smale complex is current: call complex() before parameterization()");
      if (spec.isUndefined() || spec.isNull() || spec.typeOf().as<std::string>() != "object" || spec.isArray())
        return errorValue(eq::ErrorCode::InvalidArgument, "parameterization parameters must be an object such as {level: 2}, got " + typeName(spec));
      const val keys = val::global("Object").call<val>("keys", spec);
      for (int i = 0; i < keys["length"].as<int>(); ++i) {
        const std::string key = keys[i].as<std::string>();
        if (key != "level") return errorValue(eq::ErrorCode::InvalidArgument, "unknown parameterization parameter '" + key + "' (known: level)");
      }
      const int autoLevel = static_cast<int>(eq::autoSteps(*hierarchy_).steps);
      auto level = quadInt(spec, "level", 0, static_cast<double>(hierarchy_->cancellations.size()), &autoLevel);
      if (!level) return errorValue(level.error());
      const auto steps = static_cast<std::size_t>(*level);
      const std::size_t logBefore = pipeline_.log().size();
      auto param = pipeline_.parameterization(steps, optimizeOptions());
      recordTimings(logBefore);
      if (!param) return errorValue(param.error());
      auto optimized = pipeline_.optimized(steps, optimizeOptions());  // cached
      if (!optimized) return errorValue(optimized.error());
      const auto& positions = optimized.value()->positions;
      const auto& patches = param.value()->patches;
      std::vector<int32_t> vertexStart(patches.size() + 1, 0), triangleStart(patches.size() + 1, 0);
      for (std::size_t c = 0; c < patches.size(); ++c) {
        vertexStart[c + 1] = vertexStart[c] + static_cast<int32_t>(patches[c].nodes.size());
        triangleStart[c + 1] = triangleStart[c] + static_cast<int32_t>(patches[c].triangles.size() / 3);
      }
      std::vector<float> xyz(3 * static_cast<std::size_t>(vertexStart.back())), uv(2 * static_cast<std::size_t>(vertexStart.back()));
      std::vector<uint32_t> tris(3 * static_cast<std::size_t>(triangleStart.back()));
      for (std::size_t c = 0; c < patches.size(); ++c) {
        const auto& patch = patches[c];
        const auto v0 = static_cast<std::size_t>(vertexStart[c]);
        for (std::size_t v = 0; v < patch.nodes.size(); ++v) {
          for (int k = 0; k < 3; ++k) xyz[3 * (v0 + v) + k] = static_cast<float>(positions[3 * static_cast<std::size_t>(patch.nodes[v]) + k]);
          uv[2 * (v0 + v)] = static_cast<float>(patch.uv[2 * v]);
          uv[2 * (v0 + v) + 1] = static_cast<float>(patch.uv[2 * v + 1]);
        }
        const auto t0 = 3 * static_cast<std::size_t>(triangleStart[c]);
        for (std::size_t i = 0; i < patch.triangles.size(); ++i) tris[t0 + i] = static_cast<uint32_t>(v0 + static_cast<std::size_t>(patch.triangles[i]));
      }
      val out = okValue();
      out.set("level", *level);
      out.set("cells", static_cast<double>(patches.size()));
      out.set("vertexStart", copyOut(vertexStart));
      out.set("triangleStart", copyOut(triangleStart));
      out.set("positions", copyOut(xyz));
      out.set("uv", copyOut(uv));
      out.set("triangles", copyOut(tris));
      return out;
    });
  }

  // A mesh of several closed components (no single complex): remeshComponents, each component
  // in its own pipeline with the target search (targetQuads shared by area), merged. spec:
  // {targetQuads (integer 100..200000, default 4000), relax (0..1000, default the CLI's)}.
  // Returns {positions, quads, report}: the quality report against the input with `valid`,
  // `relax` and `components` (componentsJson: per component index, vertices, faces, area,
  // refine_levels, ok, error, field, d, quads, valid). A component that fails fails the call, naming it.
  val componentsQuadMesh(const val& spec) {
    return guarded("remeshing the components", [&] {
      const auto mesh = pipeline_.mesh();
      if (!mesh) return errorValue(eq::ErrorCode::InvalidArgument, "no mesh is loaded: call load() first");
      if (spec.isUndefined() || spec.isNull() || spec.typeOf().as<std::string>() != "object" || spec.isArray())
        return errorValue(eq::ErrorCode::InvalidArgument, "components quad mesh parameters must be an object such as {targetQuads: 4000}, got " + typeName(spec));
      const val keys = val::global("Object").call<val>("keys", spec);
      for (int i = 0; i < keys["length"].as<int>(); ++i) {
        const std::string key = keys[i].as<std::string>();
        if (key != "targetQuads" && key != "relax")
          return errorValue(eq::ErrorCode::InvalidArgument, "unknown components quad mesh parameter '" + key + "' (known: targetQuads, relax)");
      }
      const int defaultTarget = 4000, defaultRelax = eq::RemeshParams{}.relax;
      auto target = quadInt(spec, "targetQuads", 100, 200000, &defaultTarget);
      if (!target) return errorValue(target.error());
      auto relax = quadInt(spec, "relax", 0, 1000, &defaultRelax);
      if (!relax) return errorValue(relax.error());
      eq::ComponentsOptions options;
      options.target.targetQuads = *target;
      options.params.relax = *relax;
      const auto t0 = std::chrono::steady_clock::now();
      auto r = eq::remeshComponents(*mesh, options);
      if (!r) return errorValue(r.error());
      nlohmann::ordered_json j = nlohmann::ordered_json::parse(eq::qualityToJson(r->quality));
      j["mesh"] = meshName_;
      j["valid"] = r->valid;
      j["relax"] = *relax;
      j["components"] = nlohmann::ordered_json::parse(eq::componentsJson(*r));
      j["cleanup"] = cleanup_;
      j["timings"] = {{"total", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
      val out = okValue();
      out.set("positions", copyOut(r->mesh.positions));
      out.set("quads", copyOut(r->mesh.indices));
      out.set("report", j.dump(2));
      return out;
    });
  }

  // The pipeline's stage log: [{stage, seconds, detail}], oldest first.
  val log() const {
    return guarded("reading the log", [&] {
      val out = val::array();
      for (const auto& e : pipeline_.log()) {
        val entry = val::object();
        entry.set("stage", e.stage);
        entry.set("seconds", e.seconds);
        entry.set("detail", e.detail);
        out.call<void>("push", entry);
      }
      return out;
    });
  }

  void clearLog() { pipeline_.clearLog(); }

 private:
  // Seconds of the stages that made the current results (for the quad report's timings):
  // entries logged by one call add up; a later computation of a stage replaces its time.
  void recordTimings(std::size_t logBefore) {
    std::vector<std::pair<std::string, double>> fresh;  // in the order first logged
    const auto& log = pipeline_.log();
    for (std::size_t i = logBefore; i < log.size(); ++i) {
      auto it = std::find_if(fresh.begin(), fresh.end(), [&](const auto& e) { return e.first == log[i].stage; });
      if (it != fresh.end()) it->second += log[i].seconds;
      else fresh.emplace_back(log[i].stage, log[i].seconds);
    }
    for (const auto& entry : fresh) {
      auto it = std::find_if(timings_.begin(), timings_.end(), [&](const auto& e) { return e.first == entry.first; });
      if (it != timings_.end()) it->second = entry.second;
      else timings_.push_back(entry);
    }
  }

  // The optimizer's options for every quad mesh of the session: the defaults, with the
  // snapshots the page's stepper shows (copies only; the base complex is the same).
  static eq::OptimizeOptions optimizeOptions() {
    eq::OptimizeOptions o;
    o.keepSnapshots = true;
    return o;
  }

  // Arcs as polylines: {kind (Int8: 0 descending, 1 ascending), offsets (Int32, arcs + 1),
  // points (Float32 xyz of the nodes)}; arc i is points[3 offsets[i] .. 3 offsets[i + 1]).
  static val arcsValue(const std::vector<eq::BaseArc>& arcs, const std::vector<double>& positions) {
    const std::size_t a = arcs.size();
    std::vector<int8_t> kind(a);
    std::vector<int32_t> offsets(a + 1, 0);
    std::vector<float> lengths(a);
    std::vector<float> points;
    for (std::size_t i = 0; i < a; ++i) {
      kind[i] = static_cast<int8_t>(arcs[i].kind);
      lengths[i] = static_cast<float>(arcs[i].length);
      for (int32_t nd : arcs[i].nodes)
        for (int k = 0; k < 3; ++k) points.push_back(static_cast<float>(positions[3 * static_cast<std::size_t>(nd) + k]));
      offsets[i + 1] = static_cast<int32_t>(points.size() / 3);
    }
    val out = val::object();
    out.set("kind", copyOut(kind));
    out.set("offsets", copyOut(offsets));
    out.set("points", copyOut(points));
    out.set("lengths", copyOut(lengths));
    return out;
  }

  struct QuadSpec {
    std::size_t steps = 0;
    int d = 0;
    int relax = 0;
    int orthogonalize = 0;
    int subdivide = 0;
    bool fixExtraordinary = false;
    double snap = 0;
    int fit = 0;
  };

  // An integer key of the quad spec in [lo, hi], or `fallback` when absent.
  static eq::Result<int> quadInt(const val& spec, const char* key, double lo, double hi, const int* fallback) {
    const val v = spec[key];
    if (v.isUndefined()) {
      if (fallback) return *fallback;
      return eq::Error{eq::ErrorCode::InvalidArgument, std::string("quad mesh parameter '") + key + "' is required"};
    }
    if (!v.isNumber())
      return eq::Error{eq::ErrorCode::InvalidArgument, std::string("quad mesh parameter '") + key + "' must be a number, got " + typeName(v)};
    const double d = v.as<double>();
    if (!std::isfinite(d) || d != std::floor(d) || d < lo || d > hi)
      return eq::Error{eq::ErrorCode::InvalidArgument, std::string("quad mesh parameter '") + key + "' must be an integer in " +
                                                           val(lo).call<std::string>("toString") + ".." + val(hi).call<std::string>("toString") +
                                                           ", got " + val(d).call<std::string>("toString")};
    return static_cast<int>(d);
  }

  static eq::Result<QuadSpec> quadSpecFrom(const val& spec, const eq::PersistenceHierarchy& h) {
    if (spec.isUndefined() || spec.isNull() || spec.typeOf().as<std::string>() != "object" || spec.isArray())
      return eq::Error{eq::ErrorCode::InvalidArgument, "quad mesh parameters must be an object such as {d: 12}, got " + typeName(spec)};
    const val keys = val::global("Object").call<val>("keys", spec);
    const int count = keys["length"].as<int>();
    for (int i = 0; i < count; ++i) {
      const std::string key = keys[i].as<std::string>();
      if (key != "level" && key != "d" && key != "relax" && key != "orthogonalize" && key != "subdivide" && key != "fixExtraordinary" && key != "snap" &&
          key != "fit")
        return eq::Error{eq::ErrorCode::InvalidArgument,
                         "unknown quad mesh parameter '" + key + "' (known: level, d, relax, orthogonalize, subdivide, fixExtraordinary, snap, fit)"};
    }
    QuadSpec q;
    const std::size_t m = h.cancellations.size();
    const int autoLevel = static_cast<int>(eq::autoSteps(h).steps);
    auto level = quadInt(spec, "level", 0, static_cast<double>(m), &autoLevel);
    if (!level) return level.error();
    auto d = quadInt(spec, "d", 1, 256, nullptr);
    if (!d) return d.error();
    const int zero = 0;
    auto relax = quadInt(spec, "relax", 0, 100000, &zero);
    if (!relax) return relax.error();
    auto orthogonalize = quadInt(spec, "orthogonalize", 0, 100000, &zero);
    if (!orthogonalize) return orthogonalize.error();
    auto subdivide = quadInt(spec, "subdivide", 0, 6, &zero);
    if (!subdivide) return subdivide.error();
    auto fit = quadInt(spec, "fit", 0, eq::kMaxFitRounds, &zero);
    if (!fit) return fit.error();
    const val fix = spec["fixExtraordinary"];
    if (!fix.isUndefined()) {
      if (!fix.isTrue() && !fix.isFalse())
        return eq::Error{eq::ErrorCode::InvalidArgument, "quad mesh parameter 'fixExtraordinary' must be a boolean, got " + typeName(fix)};
      q.fixExtraordinary = fix.isTrue();
    }
    const val snap = spec["snap"];
    if (!snap.isUndefined()) {
      const double t = snap.isNumber() ? snap.as<double>() : -1;
      if (!(t >= 0 && t <= eq::kMaxSnapTolerance))
        return eq::Error{eq::ErrorCode::InvalidArgument, "quad mesh parameter 'snap' must be a number in 0.." + val(eq::kMaxSnapTolerance).call<std::string>("toString") +
                                                             " (a fraction of the bounding-box diagonal), got " +
                                                             (snap.isNumber() ? val(t).call<std::string>("toString") : typeName(snap))};
      q.snap = t;
    }
    q.steps = static_cast<std::size_t>(*level);
    q.d = *d;
    q.relax = *relax;
    q.orthogonalize = *orthogonalize;
    q.subdivide = *subdivide;
    q.fit = *fit;
    return q;
  }

  // The multi-saddle split of Sec. 3.1 as the core records it: a vertex whose link changes sign
  // 2m times holds m - 1 simple saddles (critical edges of its lower star), all with that
  // `vertex` (morse_smale.hpp). multiplicity[i] is the number of simple saddles at saddle i's
  // vertex (>= 2: one piece of a split multi-saddle), 1 for every other critical point.
  struct MultiSaddles {
    std::vector<int8_t> multiplicity;
    int splitSaddles = 0;  // saddles with multiplicity >= 2
    int multiSaddles = 0;  // vertices holding them
  };

  static MultiSaddles multiSaddlesOf(const eq::MorseSmaleComplex& c) {
    MultiSaddles out;
    const std::size_t n = c.criticalPoints.size();
    out.multiplicity.assign(n, 1);
    // Saddles are in vertex order (morse_smale.hpp), so the pieces of one vertex are adjacent;
    // sorting indices by vertex does not rely on it.
    std::vector<int32_t> saddles;
    for (std::size_t i = 0; i < n; ++i)
      if (c.criticalPoints[i].type == eq::CriticalType::Saddle) saddles.push_back(static_cast<int32_t>(i));
    std::stable_sort(saddles.begin(), saddles.end(), [&](int32_t a, int32_t b) { return c.criticalPoints[a].vertex < c.criticalPoints[b].vertex; });
    for (std::size_t lo = 0; lo < saddles.size();) {
      std::size_t hi = lo + 1;
      while (hi < saddles.size() && c.criticalPoints[saddles[hi]].vertex == c.criticalPoints[saddles[lo]].vertex) ++hi;
      const auto m = static_cast<int8_t>(std::min<std::size_t>(hi - lo, 127));
      if (hi - lo >= 2) {
        out.multiSaddles += 1;
        out.splitSaddles += static_cast<int>(hi - lo);
        for (std::size_t k = lo; k < hi; ++k) out.multiplicity[saddles[k]] = m;
      }
      lo = hi;
    }
    return out;
  }

  static val complexValue(const eq::MorseSmaleComplex& c, const eq::PersistenceHierarchy& h, const eq::Eigenbasis& b, int field,
                          bool cached) {
    val out = okValue();
    out.set("cached", cached);
    out.set("index", field);
    val raw = val::object();
    raw.set("minima", c.minima);
    raw.set("saddles", c.saddles);
    raw.set("maxima", c.maxima);
    raw.set("cells", static_cast<double>(c.cells.size()));
    out.set("raw", raw);
    out.set("eulerCharacteristic", c.eulerCharacteristic);
    out.set("valueMin", c.valueMin);
    out.set("valueMax", c.valueMax);
    const int col = b.column(field);
    const auto rows = static_cast<std::size_t>(b.vectors.rows());
    out.set("field", copyOut(b.vectors.data() + rows * static_cast<std::size_t>(col), rows));

    const std::size_t n = c.criticalPoints.size();
    std::vector<int32_t> vertex(n), node(n);
    std::vector<int8_t> type(n);
    std::vector<double> value(n), positions(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& cp = c.criticalPoints[i];
      vertex[i] = cp.vertex;
      node[i] = cp.node;
      type[i] = static_cast<int8_t>(cp.type);
      value[i] = cp.value;
      for (int k = 0; k < 3; ++k) positions[3 * i + k] = c.subdivision.positions[3 * static_cast<std::size_t>(cp.node) + k];
    }
    const MultiSaddles split = multiSaddlesOf(c);
    val cps = val::object();
    cps.set("vertex", copyOut(vertex));
    cps.set("type", copyOut(type));
    cps.set("node", copyOut(node));
    cps.set("value", copyOut(value));
    cps.set("positions", copyOut(positions));
    cps.set("multiplicity", copyOut(split.multiplicity));
    out.set("criticalPoints", cps);
    out.set("positions", cps["positions"]);
    raw.set("splitSaddles", split.splitSaddles);
    raw.set("multiSaddles", split.multiSaddles);

    const std::size_t m = h.cancellations.size();
    out.set("steps", static_cast<double>(m));
    std::vector<int32_t> saddle(m), extremum(m), survivor(m);
    std::vector<int8_t> ptype(m);
    std::vector<double> persistence(m), effective(m);
    for (std::size_t i = 0; i < m; ++i) {
      const auto& k = h.cancellations[i];
      saddle[i] = k.saddle;
      extremum[i] = k.extremum;
      survivor[i] = k.survivor;
      ptype[i] = static_cast<int8_t>(k.type);
      persistence[i] = k.persistence;
      effective[i] = k.effectivePersistence;
    }
    val pairs = val::object();
    pairs.set("saddle", copyOut(saddle));
    pairs.set("extremum", copyOut(extremum));
    pairs.set("survivor", copyOut(survivor));
    pairs.set("type", copyOut(ptype));
    pairs.set("persistence", copyOut(persistence));
    pairs.set("effectivePersistence", copyOut(effective));
    out.set("pairs", pairs);

    const auto& s = c.subdivision;
    std::vector<float> sp(s.positions.begin(), s.positions.end());
    std::vector<uint32_t> st(s.triangles.begin(), s.triangles.end());
    val sub = val::object();
    sub.set("positions", copyOut(sp));
    sub.set("triangles", copyOut(st));
    sub.set("vertices", s.vertexCount);
    sub.set("edges", s.edgeCount);
    sub.set("faces", s.faceCount);
    out.set("subdivision", sub);
    return out;
  }

  static eq::Result<double> numberKey(const val& spec, const char* key) {
    const val v = spec[key];
    if (!v.isNumber())
      return eq::Error{eq::ErrorCode::InvalidArgument, std::string("level spec '") + key + "' must be a number, got " + typeName(v)};
    const double d = v.as<double>();
    if (!std::isfinite(d))
      return eq::Error{eq::ErrorCode::InvalidArgument, std::string("level spec '") + key + "' must be finite, got " + val(d).call<std::string>("toString")};
    return d;
  }

  static eq::Result<double> integerKey(const val& spec, const char* key) {
    auto d = numberKey(spec, key);
    if (!d) return d;
    if (*d != std::floor(*d) || *d < 0)
      return eq::Error{eq::ErrorCode::InvalidArgument,
                       std::string("level spec '") + key + "' must be an integer >= 0, got " + val(*d).call<std::string>("toString")};
    return d;
  }

  static eq::Result<eq::LevelChoice> levelChoiceFrom(const val& spec, const eq::PersistenceHierarchy& h) {
    const char* usage = "a level spec is one of {steps}, {persistence}, {cells}, {auto: true}";
    if (spec.isUndefined() || spec.isNull() || spec.typeOf().as<std::string>() != "object" || spec.isArray())
      return eq::Error{eq::ErrorCode::InvalidArgument, std::string(usage) + ", got " + typeName(spec)};
    const val keys = val::global("Object").call<val>("keys", spec);
    const int count = keys["length"].as<int>();
    if (count != 1) return eq::Error{eq::ErrorCode::InvalidArgument, std::string(usage) + ", got " + std::to_string(count) + " keys"};
    const std::string key = keys[0].as<std::string>();
    const std::size_t m = h.cancellations.size();
    if (key == "steps") {
      auto d = integerKey(spec, "steps");
      if (!d) return d.error();
      if (*d > static_cast<double>(m))
        return eq::Error{eq::ErrorCode::InvalidArgument, "level spec 'steps' is " + val(*d).call<std::string>("toString") +
                                                             " but the hierarchy has " + std::to_string(m) + " cancellations"};
      eq::LevelChoice c;
      c.steps = static_cast<std::size_t>(*d);
      c.threshold = c.steps > 0 ? h.cancellations[c.steps - 1].effectivePersistence : 0;
      c.smallestRemaining = c.steps < m ? h.cancellations[c.steps].effectivePersistence : 1;
      return c;
    }
    if (key == "persistence") {
      auto d = numberKey(spec, "persistence");
      if (!d) return d.error();
      return eq::stepsForPersistence(h, *d);
    }
    if (key == "cells") {
      auto d = integerKey(spec, "cells");
      if (!d) return d.error();
      return eq::stepsForCells(h, *d > 2e9 ? 2000000000L : static_cast<long>(*d));
    }
    if (key == "auto") {
      if (!spec["auto"].strictlyEquals(val(true)))
        return eq::Error{eq::ErrorCode::InvalidArgument, "level spec 'auto' must be true, got " + typeName(spec["auto"])};
      return eq::autoSteps(h);
    }
    return eq::Error{eq::ErrorCode::InvalidArgument, "unknown level spec key '" + key + "': " + usage};
  }

  static val levelValue(const eq::MorseSmaleComplex& raw, const eq::SimplifiedComplex& l, const eq::LevelChoice& choice,
                        const std::vector<int8_t>& multiplicity, bool labels) {
    val out = okValue();
    int split = 0;  // surviving saddles that are pieces of a split multi-saddle (see multiSaddlesOf)
    for (int32_t r : l.criticalPoints) split += static_cast<std::size_t>(r) < multiplicity.size() && multiplicity[r] >= 2;
    out.set("splitSaddles", split);
    out.set("steps", static_cast<double>(l.steps));
    out.set("threshold", choice.threshold);
    out.set("smallestRemaining", choice.smallestRemaining);
    out.set("minima", l.minima);
    out.set("saddles", l.saddles);
    out.set("maxima", l.maxima);
    out.set("cells", static_cast<double>(l.cells.size()));
    out.set("survivors", copyOut(l.criticalPoints));

    const std::size_t a = l.arcs.size();
    std::vector<int8_t> kind(a);
    std::vector<int32_t> saddle(a), extremum(a), offsets(a + 1, 0);
    std::vector<float> points;
    for (std::size_t i = 0; i < a; ++i) {
      kind[i] = static_cast<int8_t>(l.arcs[i].kind);
      saddle[i] = l.arcs[i].saddle;
      extremum[i] = l.arcs[i].extremum;
      for (int32_t nd : eq::arcNodes(raw, l, i))
        for (int k = 0; k < 3; ++k) points.push_back(static_cast<float>(raw.subdivision.positions[3 * static_cast<std::size_t>(nd) + k]));
      offsets[i + 1] = static_cast<int32_t>(points.size() / 3);
    }
    val arcs = val::object();
    arcs.set("kind", copyOut(kind));
    arcs.set("saddle", copyOut(saddle));
    arcs.set("extremum", copyOut(extremum));
    arcs.set("offsets", copyOut(offsets));
    arcs.set("points", copyOut(points));
    out.set("arcs", arcs);

    std::vector<int32_t> corners(4 * l.cells.size());
    for (std::size_t i = 0; i < l.cells.size(); ++i) {
      const auto& c = l.cells[i];
      corners[4 * i] = c.minimum;
      corners[4 * i + 1] = c.maximum;
      corners[4 * i + 2] = c.saddles[0];
      corners[4 * i + 3] = c.saddles[1];
    }
    out.set("cellCorners", copyOut(corners));
    if (labels) out.set("cellOfTriangle", copyOut(l.cellOfTriangle));
    return out;
  }

  static val basisValue(const eq::Eigenbasis& b, const eq::Operators& op, const eq::EigenParams& p, bool cached) {
    val out = okValue();
    out.set("cached", cached);
    out.set("laplacian", std::string(eq::laplacianName(p.laplacian)));
    out.set("mode", std::string(p.band >= 0 ? "band" : "full"));
    out.set("firstIndex", b.firstIndex);
    out.set("values", copyOut(b.values));
    out.set("residuals", copyOut(b.residuals));
    out.set("maxResidual", b.maxResidual);
    val timings = val::object();
    timings.set("factorization", b.timings.factorization);
    timings.set("iterations", b.timings.iterations);
    timings.set("residuals", b.timings.residuals);
    timings.set("total", b.timings.total);
    out.set("timings", timings);
    out.set("shift", b.shift);
    out.set("ncv", b.ncv);
    out.set("factorizations", b.factorizations);
    out.set("iterations", static_cast<double>(b.iterations));
    out.set("operations", static_cast<double>(b.operations));
    out.set("dense", b.dense);
    out.set("threads", b.threads);
    val o = val::object();
    o.set("area", op.area);
    o.set("edges", static_cast<double>(op.edges));
    o.set("negativeWeightsBefore", static_cast<double>(op.negativeWeightsBefore));
    o.set("negativeWeightsAfter", static_cast<double>(op.negativeWeightsAfter));
    o.set("flips", static_cast<double>(op.flips));
    out.set("operator", o);
    return out;
  }

  eq::Pipeline pipeline_;
  std::shared_ptr<const eq::Eigenbasis> current_;  // the last eigenbasis returned, for eigenfield()
  // The last complex returned and its hierarchy, for level(); stale once the pipeline's differs.
  std::shared_ptr<const eq::MorseSmaleComplex> complex_;
  std::shared_ptr<const eq::PersistenceHierarchy> hierarchy_;
  int field_ = -1;                         // the eigenfield of complex_
  std::vector<int8_t> multiplicity_;       // multiSaddlesOf(*complex_).multiplicity
  std::string meshName_;                   // the file name of the loaded mesh
  nlohmann::ordered_json cleanup_ = nlohmann::ordered_json::object();  // what load() removed
  std::vector<std::pair<std::string, double>> timings_;  // see recordTimings; pipeline order
};

std::string version() { return "0.1.0"; }

}  // namespace

EMSCRIPTEN_BINDINGS(eigenquad) {
  emscripten::function("loadMesh", &loadMesh);
  emscripten::function("sampleMesh", &sampleMesh);
  emscripten::function("version", &version);
  emscripten::function("estimateHeapBytes", &estimateHeapBytes);
  emscripten::function("heapMaxBytes", &heapMaxBytes);
  emscripten::function("exhaustMemoryForTest", &exhaustMemoryForTest);
  emscripten::class_<Session>("Session")
      .constructor<>()
      // Overloaded by argument count: (bytes, fileName) and (bytes, fileName, options).
      .function("load", emscripten::select_overload<val(const std::string&, const std::string&)>(&Session::load))
      .function("load", emscripten::select_overload<val(const std::string&, const std::string&, const val&)>(&Session::load))
      .function("eigenbasis", &Session::eigenbasis)
      .function("eigenfield", &Session::eigenfield)
      .function("complex", &Session::complex)
      .function("level", &Session::level)
      .function("quadMesh", &Session::quadMesh)
      .function("parameterization", &Session::parameterization)
      .function("componentsQuadMesh", &Session::componentsQuadMesh)
      .function("log", &Session::log)
      .function("clearLog", &Session::clearLog);
}
