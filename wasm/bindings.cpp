// The only Embind code of the project: flat typed arrays and plain objects in and out.
// Arrays leave the heap as copies (typed_memory_view(...).slice()), never as views, because
// memory growth detaches views. Errors come back as {ok:false, code, message}; the JS wrapper
// (eigenquad.js) turns them into EigenquadError. Nothing here throws into JS.
#include <emscripten/bind.h>
#include <emscripten/val.h>

#include <exception>
#include <new>
#include <string>

#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"

using emscripten::val;
namespace eq = eigenquad;

namespace {

template <class T>
val copyOut(const std::vector<T>& v) {
  return val(emscripten::typed_memory_view(v.size(), v.data())).call<val>("slice");
}

val errorValue(eq::ErrorCode code, const std::string& message) {
  val out = val::object();
  out.set("ok", false);
  out.set("code", std::string(eq::errorCodeName(code)));
  out.set("message", message);
  return out;
}

val errorValue(const eq::Error& e) { return errorValue(e.code, e.message); }

// bytes: the file's bytes (Embind copies a Uint8Array into the std::string).
// fileName: used for the format (extension); content sniffing when it has none.
val loadMesh(const std::string& bytes, const std::string& fileName) {
  try {
    auto format = eq::formatFromPath(fileName);
    if (!format) format = eq::sniffFormat(bytes);
    if (!format) return errorValue(format.error());
    auto read = eq::readMesh(bytes, *format);
    if (!read) return errorValue(read.error());
    auto report = eq::analyzeMesh(read->mesh);
    if (!report) return errorValue(report.error());
    val out = val::object();
    out.set("ok", true);
    out.set("positions", copyOut(read->mesh.positions));
    out.set("indices", copyOut(read->mesh.indices));
    out.set("report", eq::reportToJson(*report, -1));
    val info = val::object();
    info.set("format", std::string(eq::formatName(read->info.format)));
    info.set("polygons_read", static_cast<double>(read->info.polygonsRead));
    info.set("polygons_triangulated", static_cast<double>(read->info.polygonsTriangulated));
    info.set("vertices_welded", static_cast<double>(read->info.verticesWelded));
    out.set("info", info);
    return out;
  } catch (const std::bad_alloc&) {
    return errorValue(eq::ErrorCode::TooLarge, "out of memory while reading " + fileName);
  } catch (const std::exception& e) {
    return errorValue(eq::ErrorCode::Internal, std::string("internal error: ") + e.what());
  }
}

std::string version() { return "0.1.0"; }

}  // namespace

EMSCRIPTEN_BINDINGS(eigenquad) {
  emscripten::function("loadMesh", &loadMesh);
  emscripten::function("version", &version);
}
