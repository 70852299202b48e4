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
//                              is copied out.
#include <emscripten/bind.h>
#include <emscripten/val.h>

#include <cmath>
#include <exception>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/operators.hpp"
#include "eigenquad/pipeline.hpp"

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
eq::Result<eq::ReadResult> readBytes(const std::string& bytes, const std::string& fileName) {
  auto format = eq::formatFromPath(fileName);
  if (!format) format = eq::sniffFormat(bytes);
  if (!format) return format.error();
  return eq::readMesh(bytes, *format);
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
  p.k = *k;
  p.band = *band;
  p.bandWidth = *width;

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

// ---- Session -------------------------------------------------------------------------------

class Session {
 public:
  // Reads a mesh file and makes it the session's mesh (every stage result becomes stale).
  // The reply is the same as loadMesh's. A failed load keeps the previous mesh and results.
  val load(const std::string& bytes, const std::string& fileName) {
    return guarded("reading " + fileName, [&] {
      auto read = readBytes(bytes, fileName);
      if (!read) return errorValue(read.error());
      const eq::ReadInfo info = read->info;
      if (auto st = pipeline_.setMesh(std::move(read.value().mesh)); !st) return errorValue(st.error());
      current_.reset();
      return meshValue(*pipeline_.mesh(), *pipeline_.report(), info);
    });
  }

  // params: {laplacian, k, band, bandWidth, tolerance}, any key may be missing (EigenParams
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
};

std::string version() { return "0.1.0"; }

}  // namespace

EMSCRIPTEN_BINDINGS(eigenquad) {
  emscripten::function("loadMesh", &loadMesh);
  emscripten::function("version", &version);
  emscripten::class_<Session>("Session")
      .constructor<>()
      .function("load", &Session::load)
      .function("eigenbasis", &Session::eigenbasis)
      .function("eigenfield", &Session::eigenfield)
      .function("log", &Session::log)
      .function("clearLog", &Session::clearLog);
}
