// eigenquad: the command-line face of the library. Thin by design: parse flags, call the
// core, print. Every failure prints "eigenquad: error: <sentence>" on stderr and exits with
// eigenquad::exitCode(code) (10 + the error code, see result.hpp); CLI11 usage errors exit
// with CLI11's own codes (100+).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <new>
#include <nlohmann/json.hpp>
#include <string>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/operators.hpp"
#include "eigenquad/pipeline.hpp"
#include "eigenquad/platform.hpp"
#include "eigenquad/quad_ops.hpp"
#include "eigenquad/quad_quality.hpp"
#include "eigenquad/remesh.hpp"
#include "eigenquad/simplify.hpp"

namespace eq = eigenquad;

namespace {

int fail(const eq::Error& e) {
  std::cerr << "eigenquad: error: " << e.message << " [" << eq::errorCodeName(e.code) << "]\n";
  return eq::exitCode(e.code);
}

// --max-vertices and --max-memory, shared by every subcommand that reads a mesh.
struct Limits {
  std::size_t maxVertices = eq::ReadLimits{}.maxVertices;
  std::size_t maxMemoryMB = 0;  // 0: no limit
};
Limits gLimits;

// What the process is doing, for main()'s out-of-memory message ("while reading x.obj").
std::string gActivity;

// Every mesh the CLI reads goes through here: the readers get --max-vertices (and a triangle
// cap that grows with it, so raising the vertex cap is enough), and an error over the cap
// names the flag that raises it.
eq::Result<eq::ReadResult> readInput(const std::string& path) {
  eq::ReadLimits limits;
  limits.maxVertices = gLimits.maxVertices;
  limits.maxFaces = std::max(limits.maxFaces, 2 * gLimits.maxVertices);
  const std::string before = gActivity;
  gActivity = "reading " + path;
  auto read = eq::readMeshFile(path, limits);
  if (!read) {
    eq::Error e = read.error();
    if (e.code == eq::ErrorCode::TooLarge && e.message.find("vertices") != std::string::npos) e.message += "; raise the limit with --max-vertices";
    return e;
  }
  gActivity = before + " (" + std::to_string(read->mesh.vertexCount()) + " vertices)";
  return read;
}

// CLI11 2.3 reads integers with strtoll's base 0: "010" would be 8, "0x10" 16 and "08" an
// error. This CLI's integers are decimal: leading zeros are dropped ("010" is 10); anything but
// digits after a sign is an error naming the value.
CLI::Option* decimal(CLI::Option* opt) {
  return opt->transform(CLI::Validator(
      [](std::string& s) -> std::string {
        const std::size_t sign = !s.empty() && (s[0] == '-' || s[0] == '+') ? 1 : 0;
        if (sign == s.size() || !std::all_of(s.begin() + static_cast<std::ptrdiff_t>(sign), s.end(),
                                             [](unsigned char c) { return std::isdigit(c) != 0; }))
          return "'" + s + "' is not a whole number";
        const std::size_t first = std::min(s.find_first_not_of('0', sign), s.size() - 1);
        s = s.substr(0, sign) + s.substr(first);
        return std::string();
      },
      "", "decimal"));
}

// --threads, shared by the subcommands that solve for eigenfields.
void addThreadsOption(CLI::App* cmd, int& threads) {
  decimal(cmd->add_option("--threads", threads, "eigensolver threads (1 or 2; 0: 2 on a machine with two cores; 1 for batch runs in parallel)"))
      ->check(CLI::Range(0, eq::kMaxSolverThreads))
      ->capture_default_str();
}

void addLimitOptions(CLI::App* cmd) {
  decimal(cmd->add_option("--max-vertices", gLimits.maxVertices, "refuse a mesh file of more than N vertices (and 2N triangles)"))
      ->type_name("N")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  decimal(cmd->add_option("--max-memory", gLimits.maxMemoryMB,
                          "cap the process's memory (its address space, Linux) at MB megabytes: beyond it the command stops with an "
                          "'out of memory' error (default: no cap)"))
      ->type_name("MB")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 30));
}

std::string yesNo(bool b) { return b ? "yes" : "no"; }

std::string formatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void printReport(const std::string& path, const eq::ReadInfo& info, const eq::MeshReport& r) {
  std::printf("%s (%s)\n", path.c_str(), eq::formatName(info.format));
  std::printf("  vertices              %zu\n", r.vertices);
  std::printf("  faces                 %zu", r.faces);
  if (info.polygonsTriangulated > 0)
    std::printf("  (from %zu polygons, %zu fan-triangulated)", info.polygonsRead, info.polygonsTriangulated);
  std::printf("\n  edges                 %zu\n", r.edges);
  std::printf("  components            %zu\n", r.components);
  std::printf("  boundary loops        %zu (%zu edges)\n", r.boundaryLoops, r.boundaryEdges);
  std::printf("  Euler characteristic  %ld\n", r.eulerCharacteristic);
  std::printf("  genus                 %ld%s\n", r.genus, r.orientable ? "" : " (non-orientable)");
  std::printf("  closed                %s\n", yesNo(r.closed()).c_str());
  std::printf("  manifold              %s (%zu non-manifold edges, %zu non-manifold vertices)\n", yesNo(r.manifold()).c_str(),
              r.nonManifoldEdges, r.nonManifoldVertices);
  std::printf("  oriented              %s (%zu inconsistent edges)\n", yesNo(r.oriented).c_str(), r.inconsistentEdges);
  std::printf("  degenerate faces      %zu\n", r.degenerateFaces);
  std::printf("  duplicate faces       %zu\n", r.duplicateFaces);
  std::printf("  unreferenced vertices %zu\n", r.unreferencedVertices);
  if (info.verticesWelded > 0) std::printf("  welded STL corners    %zu\n", info.verticesWelded);
  std::printf("  bounding box          [%g %g %g] - [%g %g %g], diagonal %g\n", r.bboxMin[0], r.bboxMin[1], r.bboxMin[2],
              r.bboxMax[0], r.bboxMax[1], r.bboxMax[2], r.bboxDiagonal);
  std::printf("  surface area          %g\n", r.surfaceArea);
  if (r.components > 1 && r.components <= 64) {
    std::printf("  per component (vertices faces boundary-loops genus):\n");
    for (std::size_t c = 0; c < r.perComponent.size(); ++c) {
      const auto& pc = r.perComponent[c];
      std::printf("    %3zu: %zu %zu %zu %ld\n", c, pc.vertices, pc.faces, pc.boundaryLoops, pc.genus);
    }
  }
}

int runInfo(const std::string& path, bool json) {
  auto read = readInput(path);
  if (!read) return fail(read.error());
  auto report = eq::analyzeMesh(read->mesh);
  if (!report) return fail(report.error());
  if (json) {
    auto j = nlohmann::ordered_json::parse(eq::reportToJson(*report));
    j["file"] = path;
    j["format"] = eq::formatName(read->info.format);
    j["read"] = {{"polygons_read", read->info.polygonsRead},
                 {"polygons_triangulated", read->info.polygonsTriangulated},
                 {"vertices_welded", read->info.verticesWelded}};
    std::cout << j.dump(2) << "\n";
  } else {
    printReport(path, read->info, *report);
  }
  return 0;
}

int runConvert(const std::string& in, const std::string& out, bool plyAscii) {
  auto read = readInput(in);
  if (!read) return fail(read.error());
  eq::WriteOptions options;
  options.plyEncoding = plyAscii ? eq::PlyEncoding::Ascii : eq::PlyEncoding::BinaryLittleEndian;
  if (auto st = eq::writeMeshFile(read->mesh, out, options); !st) return fail(st.error());
  std::cerr << "wrote " << out << ": " << read->mesh.vertexCount() << " vertices, " << read->mesh.faceCount() << " faces\n";
  return 0;
}


struct EigsArgs {
  std::string mesh;
  int k = 20;
  std::string laplacian = "cotan";
  int band = -1;
  int bandWidth = eigenquad::EigenOptions{}.bandWidth;
  double tolerance = 1e-10;
  int threads = 0;
  std::string jsonOut;
  int field = -1;
  std::string fieldOut;
  bool quiet = false;
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A field file: one value per vertex, vertex order, 17 significant digits (exact round trip).
eq::Status writeField(const std::string& path, const double* values, std::size_t n) {
  std::string text;
  text.reserve(n * 25);
  char buf[40];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.17g\n", values[i]);
    text += buf;
  }
  return eq::writeFileAtomically(path, text);
}

int runEigs(const EigsArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  auto kind = eq::parseLaplacianKind(a.laplacian);
  if (!kind) return fail(kind.error());
  auto read = readInput(a.mesh);
  if (!read) return fail(read.error());
  const double readSeconds = secondsSince(t0);
  const auto t1 = std::chrono::steady_clock::now();
  auto op = eq::buildOperators(read->mesh, *kind);
  if (!op) return fail(op.error());
  const double assemblySeconds = secondsSince(t1);

  eq::EigenOptions o;
  o.k = a.k;
  o.band = a.band;
  o.bandWidth = a.bandWidth;
  o.tolerance = a.tolerance;
  o.threads = a.threads;
  double lastPrint = -1;
  if (!a.quiet) {
    o.progress = [&](const eq::SolverProgress& p) {
      if (p.seconds - lastPrint >= 0.5 || std::string(p.phase) != "iterations") {
        std::fprintf(stderr, "eigs: %-13s %6ld solves  %7.2f s\n", p.phase, p.operations, p.seconds);
        lastPrint = p.seconds;
      }
      return true;
    };
  }
  auto basis = eq::computeEigenbasis(*op, o);
  if (!basis) return fail(basis.error());
  const eq::Eigenbasis& b = *basis;

  if (a.field >= 0 || !a.fieldOut.empty()) {
    if (a.field < 0 || a.fieldOut.empty()) return fail({eq::ErrorCode::InvalidArgument, "--field and --field-out go together"});
    const int c = b.column(a.field);
    if (c < 0)
      return fail({eq::ErrorCode::InvalidArgument, "eigenfield " + std::to_string(a.field) + " is not among the computed indices " +
                                                       std::to_string(b.firstIndex) + ".." + std::to_string(b.firstIndex + b.count() - 1) +
                                                       "; use --k " + std::to_string(a.field + 1) + " or --band " + std::to_string(a.field)});
    const Eigen::VectorXd x = b.vectors.col(c);
    if (auto st = writeField(a.fieldOut, x.data(), static_cast<std::size_t>(x.size())); !st) return fail(st.error());
  }

  nlohmann::ordered_json j;
  j["mesh"] = a.mesh;
  j["vertices"] = read->mesh.vertexCount();
  j["first_index"] = b.firstIndex;
  j["eigenvalues"] = std::vector<double>(b.values.data(), b.values.data() + b.count());
  j["residuals"] = std::vector<double>(b.residuals.data(), b.residuals.data() + b.count());
  j["max_residual"] = b.maxResidual;
  j["timings"] = {{"read", readSeconds},
                  {"assembly", assemblySeconds},
                  {"factorization", b.timings.factorization},
                  {"iterations", b.timings.iterations},
                  {"residuals", b.timings.residuals},
                  {"total", assemblySeconds + b.timings.total}};
  j["huge_pages"] = eq::hugePagesRequested();
  j["settings"] = {{"laplacian", eq::laplacianName(*kind)},
                   {"mode", a.band >= 0 ? "band" : "full"},
                   {"k", a.band >= 0 ? b.count() : a.k},
                   {"band", a.band},
                   {"band_width", a.bandWidth},
                   {"tolerance", a.tolerance},
                   {"shift", b.shift},
                   {"ncv", b.ncv},
                   {"threads", b.threads},
                   {"dense", b.dense},
                   {"compact_factor", b.compactFactor}};
  j["solver"] = {{"factorizations", b.factorizations}, {"restarts", b.iterations}, {"operations", b.operations}, {"retries", b.retries}, {"repairs", b.repairs}};
  j["operator"] = {{"area", op->area},
                   {"edges", op->edges},
                   {"negative_weights_before", op->negativeWeightsBefore},
                   {"negative_weights_after", op->negativeWeightsAfter},
                   {"flips", op->flips}};
  if (!a.jsonOut.empty()) {
    if (auto st = eq::writeFileAtomically(a.jsonOut, j.dump(2) + "\n"); !st) return fail(st.error());
  }
  if (!a.quiet || a.jsonOut.empty()) {
    std::printf("%s: %zu vertices, %s Laplacian, %s\n", a.mesh.c_str(), read->mesh.vertexCount(), eq::laplacianName(*kind),
                a.band >= 0 ? ("band around " + std::to_string(a.band)).c_str() : ("k = " + std::to_string(a.k)).c_str());
    for (int i = 0; i < b.count(); ++i)
      std::printf("  %4d  %.12g  (residual %.1e)\n", b.firstIndex + i, b.values[i], b.residuals[i]);
    std::printf("max residual %.2e; assembly %.3f s, factorization %.3f s, iterations %.3f s, total %.3f s\n", b.maxResidual,
                assemblySeconds, b.timings.factorization, b.timings.iterations, assemblySeconds + b.timings.total);
  }
  return 0;
}

struct ComplexArgs {
  std::string mesh;
  int field = 10;
  std::string laplacian = "cotan";
  int threads = 0;
  std::string jsonOut;
  std::string fieldOut;
  bool quiet = false;
  // Simplification level: at most one of the three; none means --auto.
  double persistence = 0;
  bool byPersistence = false;
  long cells = 0;
  bool byCells = false;
};

// The counts both the raw and the simplified complex start with.
template <class Complex>
nlohmann::ordered_json countsToJson(const Complex& c) {
  nlohmann::ordered_json j;
  j["minima"] = c.minima;
  j["saddles"] = c.saddles;
  j["maxima"] = c.maxima;
  j["cells"] = c.cells.size();
  j["euler_characteristic"] = c.eulerCharacteristic;
  return j;
}

const char* arcKindName(eq::ArcKind kind) { return kind == eq::ArcKind::Descending ? "descending" : "ascending"; }

nlohmann::ordered_json complexToJson(const eq::MorseSmaleComplex& c) {
  nlohmann::ordered_json j = countsToJson(c);
  nlohmann::ordered_json cps = nlohmann::ordered_json::array();
  for (const auto& p : c.criticalPoints)
    cps.push_back({{"vertex", p.vertex}, {"type", eq::criticalTypeName(p.type)}, {"value", p.value}});
  j["critical_points"] = cps;
  nlohmann::ordered_json arcs = nlohmann::ordered_json::array();
  for (const auto& a : c.arcs)
    arcs.push_back({{"kind", arcKindName(a.kind)},
                    {"saddle", a.saddle},
                    {"extremum", a.extremum},
                    {"nodes", a.nodes.size()}});
  j["arcs"] = arcs;
  nlohmann::ordered_json cells = nlohmann::ordered_json::array();
  for (const auto& cell : c.cells)
    cells.push_back({{"min", cell.minimum}, {"max", cell.maximum}, {"saddles", {cell.saddles[0], cell.saddles[1]}}, {"sub_triangles", cell.triangles}});
  j["cell_list"] = cells;
  return j;
}

// The simplified level in the shape of complexToJson; arcs and cells refer to positions in
// its own critical_points list, each of which names its "raw" index as well.
nlohmann::ordered_json simplifiedToJson(const eq::MorseSmaleComplex& raw, const eq::SimplifiedComplex& c) {
  std::vector<int32_t> position(raw.criticalPoints.size(), -1);
  for (std::size_t i = 0; i < c.criticalPoints.size(); ++i) position[c.criticalPoints[i]] = static_cast<int32_t>(i);
  nlohmann::ordered_json j = countsToJson(c);
  nlohmann::ordered_json cps = nlohmann::ordered_json::array();
  for (int32_t r : c.criticalPoints) {
    const auto& p = raw.criticalPoints[r];
    cps.push_back({{"vertex", p.vertex}, {"type", eq::criticalTypeName(p.type)}, {"value", p.value}, {"raw", r}});
  }
  j["critical_points"] = cps;
  nlohmann::ordered_json arcs = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < c.arcs.size(); ++i) {
    const auto& a = c.arcs[i];
    arcs.push_back({{"kind", arcKindName(a.kind)},
                    {"saddle", position[a.saddle]},
                    {"extremum", position[a.extremum]},
                    {"segments", a.segmentCount},
                    {"nodes", eq::arcNodes(raw, c, i).size()}});
  }
  j["arcs"] = arcs;
  nlohmann::ordered_json cells = nlohmann::ordered_json::array();
  for (const auto& cell : c.cells)
    cells.push_back({{"min", position[cell.minimum]},
                     {"max", position[cell.maximum]},
                     {"saddles", {position[cell.saddles[0]], position[cell.saddles[1]]}},
                     {"sub_triangles", cell.triangles}});
  j["cell_list"] = cells;
  return j;
}

int runComplex(const ComplexArgs& a) {
  auto kind = eq::parseLaplacianKind(a.laplacian);
  if (!kind) return fail(kind.error());
  // Level parameters are checked before any work (the same rules as the core's).
  if (a.byPersistence && !(a.persistence >= 0 && a.persistence <= 1))
    return fail({eq::ErrorCode::InvalidArgument, "--persistence is a fraction of the field's range and must lie in [0, 1], not " +
                                                     formatNumber(a.persistence)});
  if (a.byCells && a.cells < 0) return fail({eq::ErrorCode::InvalidArgument, "--cells must be >= 0, not " + std::to_string(a.cells)});
  auto read = readInput(a.mesh);
  if (!read) return fail(read.error());
  if (a.field < 0) return fail({eq::ErrorCode::InvalidArgument, "--field must be >= 0"});
  // The stages as the web app runs them: the pipeline solves band mode around the field,
  // extracts the complex and records the whole hierarchy.
  eq::Pipeline pipeline;
  if (auto st = pipeline.setMesh(std::move(read->mesh)); !st) return fail(st.error());
  eq::EigenParams params;
  params.laplacian = *kind;
  params.threads = a.threads;
  params.band = a.field;
  auto complex = pipeline.complex(params, a.field);
  if (!complex) return fail(complex.error());
  auto basis = pipeline.eigenbasis(params);  // cached by complex()
  if (!basis) return fail(basis.error());
  const int col = basis.value()->column(a.field);
  const double eigenvalue = basis.value()->values[col];
  const std::shared_ptr<const eq::PersistenceHierarchy> hierarchy = pipeline.hierarchy();
  double solveSeconds = 0, complexSeconds = 0, hierarchySeconds = 0;
  for (const auto& e : pipeline.log()) {
    if (e.stage == "operators" || e.stage == "eigenbasis") solveSeconds += e.seconds;
    if (e.stage == "complex") complexSeconds = e.seconds;
    if (e.stage == "hierarchy") hierarchySeconds = e.seconds;
  }
  if (!a.fieldOut.empty()) {
    const Eigen::VectorXd x = basis.value()->vectors.col(col);
    if (auto st = writeField(a.fieldOut, x.data(), static_cast<std::size_t>(x.size())); !st) return fail(st.error());
  }
  eq::LevelChoice choice;
  const char* rule = "auto";
  if (a.byPersistence) {
    auto c = eq::stepsForPersistence(*hierarchy, a.persistence);
    if (!c) return fail(c.error());
    choice = *c;
    rule = "persistence";
  } else if (a.byCells) {
    auto c = eq::stepsForCells(*hierarchy, a.cells);
    if (!c) return fail(c.error());
    choice = *c;
    rule = "cells";
  } else {
    choice = eq::autoSteps(*hierarchy);
  }
  const auto t3 = std::chrono::steady_clock::now();
  auto level = eq::complexAtLevel(*hierarchy, choice.steps);
  if (!level) return fail(level.error());
  const double levelSeconds = secondsSince(t3);
  if (auto st = eq::validateSimplified(*level, *complex.value()); !st) return fail(st.error());

  nlohmann::ordered_json j;
  j["mesh"] = a.mesh;
  j["field"] = a.field;
  j["eigenvalue"] = eigenvalue;
  j["raw"] = complexToJson(*complex.value());
  j["simplified"] = simplifiedToJson(*complex.value(), *level);
  j["level_rule"] = rule;
  j["threshold"] = choice.threshold;
  j["smallest_remaining_persistence"] = choice.smallestRemaining;
  j["steps"] = choice.steps;
  j["hierarchy_steps"] = hierarchy->cancellations.size();
  nlohmann::ordered_json pairs = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < choice.steps; ++i) {
    const auto& c = hierarchy->cancellations[i];
    pairs.push_back({{"saddle", complex.value()->criticalPoints[c.saddle].vertex},
                     {"extremum", complex.value()->criticalPoints[c.extremum].vertex},
                     {"type", eq::criticalTypeName(c.type)},
                     {"persistence", c.persistence},
                     {"effective_persistence", c.effectivePersistence}});
  }
  j["pairs"] = pairs;
  j["timings"] = {{"eigenfield", solveSeconds}, {"complex", complexSeconds}, {"hierarchy", hierarchySeconds}, {"level", levelSeconds}};
  j["huge_pages"] = eq::hugePagesRequested();
  if (a.jsonOut == "-") std::cout << j.dump(1) << "\n";
  else if (!a.jsonOut.empty())
    if (auto st = eq::writeFileAtomically(a.jsonOut, j.dump(1) + "\n"); !st) return fail(st.error());
  const bool quiet = a.quiet || a.jsonOut == "-";  // stdout holds the JSON alone
  if (!quiet)
    std::printf("%s field %d (lambda %.6g): %d minima, %d saddles, %d maxima, %zu cells (chi %d); eigenfield %.3f s, complex %.3f s\n",
                a.mesh.c_str(), a.field, eigenvalue, complex.value()->minima, complex.value()->saddles, complex.value()->maxima,
                complex.value()->cells.size(), complex.value()->eulerCharacteristic, solveSeconds, complexSeconds);
  if (!quiet)
    std::printf("simplified (%s): %zu of %zu cancellations, threshold %.3g%%, smallest remaining %.3g%%: %d minima, %d saddles, %d maxima, "
                "%zu cells\n",
                rule, choice.steps, hierarchy->cancellations.size(), 100 * choice.threshold, 100 * choice.smallestRemaining, level->minima,
                level->saddles, level->maxima, level->cells.size());
  return 0;
}


struct RemeshArgs {
  std::string mesh;
  std::string out;
  int field = 10;
  bool byField = false;
  long targetQuads = 0;
  bool byTarget = false;
  int lastField = 0;  // the target search's; 0: eq::autoLastField
  std::string laplacian = "cotan";
  int threads = 0;
  double persistence = 0;
  bool byPersistence = false;
  int d = 8;
  int relax = eq::RemeshParams{}.relax;
  double relaxStep = eq::RemeshParams{}.relaxStep;
  int orthogonalize = eq::RemeshParams{}.orthogonalize;
  double orthogonalWeight = eq::RemeshParams{}.orthogonalWeight;
  bool fixExtraordinary = false;
  int subdivide = 0;
  double snap = 0;
  int fit = 0;
  double sliverRatio = eq::OptimizeOptions{}.sliverRatio;
  long minVertices = 3000;
  std::string reportOut;
  bool quiet = false;
  bool keepGoing = false;
};

// Several components: each one remeshed on its own (remeshComponents), the quads concatenated.
nlohmann::ordered_json cleanupJson(const eq::FaceCleanup& c) {
  return {{"duplicate_faces_removed", c.duplicateFaces}, {"repeated_vertex_faces_removed", c.repeatedIndexFaces}, {"first_removed", c.samples}};
}

int runRemeshComponents(const RemeshArgs& a, const eq::Mesh& mesh, const eq::RemeshParams& params, double readSeconds,
                        const eq::FaceCleanup& cleanup) {
  const auto t0 = std::chrono::steady_clock::now();
  eq::ComponentsOptions options;
  options.byTarget = a.byTarget;
  options.target.targetQuads = a.byTarget ? a.targetQuads : options.target.targetQuads;
  options.target.lastField = a.lastField;
  options.params = params;
  options.minVertices = a.minVertices;
  options.keepGoing = a.keepGoing;
  if (!a.quiet)
    std::fprintf(stderr, "%s", eq::splitComponents(mesh).size() > 1 ? "eigenquad: the mesh has several components: each is remeshed on its own\n"
                                                                     : "eigenquad: the mesh has boundary loops: each is capped, the capped surface remeshed, the caps cut out again\n");
  auto r = eq::remeshComponents(mesh, options);
  if (!r) return fail(r.error());
  if (!a.quiet)
    for (const auto& c : r->components)
      std::fprintf(stderr, "eigenquad: component %-4zu %6zu vertices  %s\n", c.index, c.vertices,
                   c.ok ? ("field " + std::to_string(c.field) + ", d " + std::to_string(c.d) + ": " + std::to_string(c.quads) + " quads").c_str()
                        : ("FAILED: " + c.error).c_str());
  if (auto st = eq::writeMeshFile(r->mesh, a.out); !st) return fail(st.error());
  std::size_t failed = 0;
  for (const auto& c : r->components) failed += !c.ok;
  if (!a.reportOut.empty()) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(eq::qualityToJson(r->quality));
    j["valid"] = r->valid;
    j["mesh"] = a.mesh;
    j["relax"] = a.relax;
    j["orthogonalize"] = a.orthogonalize;
    j["snap"] = a.snap;
    j["fit"] = a.fit;
    j["subdivide"] = a.subdivide;
    j["sliver_ratio"] = a.sliverRatio;
    j["components"] = nlohmann::ordered_json::parse(eq::componentsJson(*r));
    j["failed_components"] = failed;
    j["cleanup"] = cleanupJson(cleanup);
    j["timings"] = {{"read", readSeconds}, {"total", readSeconds + secondsSince(t0)}};
    if (auto st = eq::writeFileAtomically(a.reportOut, j.dump(2) + "\n"); !st) return fail(st.error());
  }
  if (!a.quiet)
    std::printf("%s: %zu component%s (%zu failed): %zu quads, %zu boundary loop%s kept, %zu irregular vertices, mean |angle - 90| %.2f deg, min scaled Jacobian %.3f, hausdorff %.3f%%%s; wrote %s\n",
                a.mesh.c_str(), r->components.size(), r->components.size() == 1 ? "" : "s", failed, r->quality.faces,
                r->quality.boundaryLoops, r->quality.boundaryLoops == 1 ? "" : "s", r->quality.irregularVertices,
                r->quality.angleMeanDeviationDeg.value_or(0), r->quality.scaledJacobianMin.value_or(0),
                100 * r->quality.hausdorff.value_or(0), r->valid ? "" : " (NOT valid)", a.out.c_str());
  return 0;
}

int runRemesh(const RemeshArgs& a) {
  auto kind = eq::parseLaplacianKind(a.laplacian);
  if (!kind) return fail(kind.error());
  if (a.byPersistence && !(a.persistence >= 0 && a.persistence <= 1))
    return fail({eq::ErrorCode::InvalidArgument, "--persistence is a fraction of the field's range and must lie in [0, 1], not " +
                                                     formatNumber(a.persistence)});
  if (a.d < 1 || a.d > 256) return fail({eq::ErrorCode::InvalidArgument, "--d must lie in [1, 256], not " + std::to_string(a.d)});
  if (a.field < 1) return fail({eq::ErrorCode::InvalidArgument, "--field must be >= 1 (field 0 is the constant)"});
  if (a.byTarget && a.targetQuads < 1) return fail({eq::ErrorCode::InvalidArgument, "--target-quads must be >= 1"});
  const auto t0 = std::chrono::steady_clock::now();
  auto read = readInput(a.mesh);
  if (!read) return fail(read.error());
  const double readSeconds = secondsSince(t0);
  auto progress = [&](const std::string& stage, double seconds, const std::string& detail) {
    if (!a.quiet) std::fprintf(stderr, "eigenquad: %-13s %8.3f s  %s\n", stage.c_str(), seconds, detail.c_str());
  };
  progress("read", readSeconds, std::to_string(read->mesh.vertexCount()) + " vertices");
  // Faces with a repeated vertex and repeated faces cover nothing new: removed, and said so.
  eq::FaceCleanup cleanup;
  const eq::Mesh input = eq::removeRepeatedFaces(read->mesh, cleanup);
  if (cleanup.removed() > 0)
    progress("clean-up", 0, "removed " + std::to_string(cleanup.duplicateFaces) + " duplicate faces and " +
                                std::to_string(cleanup.repeatedIndexFaces) + " faces with a repeated vertex (first: face " +
                                std::to_string(cleanup.samples.front()) + ")");
  eq::RemeshParams params;
  params.field = a.field;
  params.autoLevel = !a.byPersistence;
  params.persistence = a.persistence;
  params.d = a.d;
  params.relax = a.relax;
  params.relaxStep = a.relaxStep;
  params.orthogonalize = a.orthogonalize;
  params.orthogonalWeight = a.orthogonalWeight;
  params.fixExtraordinary = a.fixExtraordinary;
  params.subdivide = a.subdivide;
  params.snap = a.snap;
  params.fit = a.fit;
  params.optimize.sliverRatio = a.sliverRatio;
  params.eigen.laplacian = *kind;
  params.eigen.threads = a.threads;
  eq::Pipeline pipeline;
  if (auto st = pipeline.setMesh(input); !st) return fail(st.error());
  if (pipeline.report()->components > 1 || pipeline.report()->boundaryLoops > 0)
    return runRemeshComponents(a, input, params, readSeconds, cleanup);
  eq::SurfaceRequirements req;
  req.singleComponent = true;
  if (auto st = eq::checkSurface(*pipeline.report(), req); !st) return fail(st.error());
  // A coarse input has few eigenfields and no room for the arcs: refine it by midpoint
  // subdivision (the surface is unchanged) until it has a.minVertices vertices.
  if (static_cast<long>(input.vertexCount()) < a.minVertices) {
    int levels = 0;
    eq::Mesh fine = eq::refineCoarseMesh(input, a.minVertices, levels);
    progress("refine", 0, std::to_string(levels) + " midpoint subdivisions: " + std::to_string(fine.vertexCount()) + " vertices");
    if (auto st = pipeline.setMesh(std::move(fine)); !st) return fail(st.error());
  }
  eq::RemeshResult r;
  nlohmann::ordered_json tried = nlohmann::ordered_json::array();
  if (a.byTarget) {
    eq::TargetOptions target;
    target.targetQuads = a.targetQuads;
    target.lastField = a.lastField;
    auto t = eq::remeshToTarget(pipeline, target, params);
    for (const auto& e : pipeline.log()) progress(e.stage, e.seconds, e.detail);
    if (!t) return fail(t.error());
    for (const auto& x : t->tried)
      if (x.remeshed || x.error.empty() || x.cells > 0)
        tried.push_back({{"field", x.field}, {"cells", x.cells}, {"d", x.d}, {"remeshed", x.remeshed}, {"valid", x.valid},
                         {"angle_mean_deviation_deg", x.angleMeanDeviationDeg}, {"scaled_jacobian_min", x.scaledJacobianMin},
                         {"hausdorff", x.hausdorff}, {"irregular_vertices", x.irregularVertices},
                         {"skipped", x.error}});
    r = std::move(t.value().best);
  } else {
    auto one = eq::remesh(pipeline, params);
    for (const auto& e : pipeline.log()) progress(e.stage, e.seconds, e.detail);
    if (!one) return fail(one.error());
    r = std::move(one.value());
  }
  // The stages after the pipeline's (the pipeline log above has the others).
  for (const auto& e : r.timings)
    if (e.stage == "relax" || e.stage == "orthogonalize" || e.stage == "snap" || e.stage == "fit" || e.stage == "diagonals" || e.stage == "subdivide" || e.stage == "quality") progress(e.stage, e.seconds, e.detail);
  if (auto st = eq::writeMeshFile(r.mesh, a.out); !st) return fail(st.error());

  if (!a.reportOut.empty()) {
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(eq::qualityToJson(r.quality));
    j["valid"] = r.valid;
    j["mesh"] = a.mesh;
    j["field"] = r.field;
    j["d"] = r.d;
    j["relax"] = a.relax;
    j["relax_extra"] = r.relaxExtra;
    j["orthogonalize"] = a.orthogonalize;
    j["angle_mean_deviation_before_orthogonalize_deg"] = r.angleBeforeOrthogonalizeDeg ? nlohmann::ordered_json(*r.angleBeforeOrthogonalizeDeg) : nlohmann::ordered_json();
    j["snap"] = a.snap;
    j["snapped"] = r.snapped;
    j["fit"] = a.fit;
    if (r.fitted.rounds > 0)
      j["fitted"] = nlohmann::ordered_json::parse(eq::fitStatsJson(r.fitted));
    j["rotated_quads"] = r.rotatedQuads;
    j["subdivide"] = a.subdivide;
    j["threshold"] = r.threshold;
    j["sliver_ratio"] = a.sliverRatio;
    j["collapsed_doublets"] = r.collapsedDoublets;
    j["cleanup"] = cleanupJson(cleanup);
    if (r.base) j.update(nlohmann::ordered_json::parse(eq::baseComplexJson(*r.base)));
    if (a.byTarget) j["target"] = {{"quads", a.targetQuads}, {"fields", tried}};
    // Seconds per stage for the result (with --target-quads: of the winning field's run; the
    // search's total is under "total").
    nlohmann::ordered_json t;
    t["read"] = readSeconds;
    for (const auto& e : r.timings) t[e.stage] = t.contains(e.stage) ? t[e.stage].get<double>() + e.seconds : e.seconds;
    double eigen = 0;
    for (const auto& e : pipeline.log())
      if (e.stage == "operators" || e.stage == "eigenbasis") eigen += e.seconds;
    t["eigenfield"] = eigen;
    t["total"] = secondsSince(t0);
    j["timings"] = t;
    j["huge_pages"] = eq::hugePagesRequested();  // malloc asked for transparent huge pages (platform.hpp)
    if (auto st = eq::writeFileAtomically(a.reportOut, j.dump(2) + "\n"); !st) return fail(st.error());
  }
  if (!a.quiet)
    std::printf("%s: field %d, %zu cells, d = %d: %zu quads, %zu irregular vertices, mean |angle - 90| %.2f deg, min scaled Jacobian %.3f, hausdorff %.3f%%%s; wrote %s\n",
                a.mesh.c_str(), r.field, r.cells, r.d, r.quality.faces, r.quality.irregularVertices, r.quality.angleMeanDeviationDeg.value_or(0),
                r.quality.scaledJacobianMin.value_or(0), 100 * r.quality.hausdorff.value_or(0), r.valid ? "" : " (NOT valid: inverted quads)", a.out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  eigenquad::preferHugePages(argv);
  eigenquad::configureAllocator();
  CLI::App app{"eigenquad: spectral surface quadrangulation (Dong et al. 2006)", "eigenquad"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "eigenquad 0.1.0");

  std::string infoPath;
  bool infoJson = false;
  auto* info = app.add_subcommand("info", "Read a mesh (OBJ, OFF, PLY, STL) and print its report");
  info->add_option("MESH", infoPath, "mesh file")->required();
  info->add_flag("--json", infoJson, "print the report as JSON");

  std::string convIn, convOut;
  bool plyAscii = false;
  auto* convert = app.add_subcommand("convert", "Convert a mesh between formats (by extension: .obj .off .ply)");
  convert->add_option("IN", convIn, "input mesh (OBJ, OFF, PLY, STL)")->required();
  convert->add_option("OUT", convOut, "output mesh (OBJ, OFF, PLY)")->required();
  convert->add_flag("--ply-ascii", plyAscii, "write PLY as ASCII instead of binary little endian");

  EigsArgs eigs;
  auto* eigsCmd = app.add_subcommand("eigs", "Laplacian eigenpairs (eigenfields) of a mesh: L x = lambda M x");
  eigsCmd->add_option("MESH", eigs.mesh, "mesh file")->required();
  decimal(eigsCmd->add_option("--k", eigs.k, "number of eigenpairs, indices 0..k-1 (index 0 is the constant)"))->capture_default_str();
  eigsCmd->add_option("--laplacian", eigs.laplacian, "cotan | intrinsic (intrinsic Delaunay) | plain (M = I) | graph")
      ->capture_default_str();
  decimal(eigsCmd->add_option("--band", eigs.band, "band mode: only the eigenpairs around index J"))->type_name("J");
  decimal(eigsCmd->add_option("--band-width", eigs.bandWidth, "band mode: eigenpairs per window"))->capture_default_str();
  eigsCmd->add_option("--tolerance", eigs.tolerance, "Lanczos convergence tolerance")->capture_default_str();
  addThreadsOption(eigsCmd, eigs.threads);
  eigsCmd->add_option("--json", eigs.jsonOut, "write eigenvalues, residuals, timings and settings as JSON")->type_name("OUT");
  decimal(eigsCmd->add_option("--field", eigs.field, "eigenfield index to write with --field-out"))->type_name("J");
  eigsCmd->add_option("--field-out", eigs.fieldOut, "write eigenfield J, one value per vertex (17 digits)")->type_name("F.txt");
  eigsCmd->add_flag("--quiet", eigs.quiet, "no progress on stderr (and no table when --json is given)");

  ComplexArgs cx;
  auto* complexCmd = app.add_subcommand("complex", "Morse-Smale complex of an eigenfield: raw, and simplified by persistence");
  complexCmd->add_option("MESH", cx.mesh, "closed triangle mesh")->required();
  decimal(complexCmd->add_option("--field", cx.field, "eigenfield index (0 is the constant)"))->capture_default_str();
  complexCmd->add_option("--laplacian", cx.laplacian, "cotan | intrinsic | plain | graph")->capture_default_str();
  addThreadsOption(complexCmd, cx.threads);
  complexCmd->add_option("--json", cx.jsonOut, "write the raw and the simplified complex (critical points, arcs, cells, cancelled pairs) as JSON (- for stdout, instead of the summary)")->type_name("OUT");
  complexCmd->add_option("--field-out", cx.fieldOut, "write the field used, one value per vertex (17 digits)")->type_name("F.txt");
  complexCmd->add_flag("--quiet", cx.quiet, "print nothing on success");
  auto* persistenceOpt = complexCmd->add_option("--persistence", cx.persistence,
                                                "simplify: cancel every pair of persistence <= P (a fraction of the field's range, 0..1)")
                             ->type_name("P");
  auto* cellsOpt = decimal(complexCmd->add_option("--cells", cx.cells, "simplify: the fewest cancellations leaving at most N cells"))->type_name("N");
  auto* autoOpt = complexCmd->add_flag("--auto", "simplify at the largest gap in log persistence (the default)");
  persistenceOpt->excludes(cellsOpt)->excludes(autoOpt);
  cellsOpt->excludes(autoOpt);

  RemeshArgs rm;
  auto* remeshCmd = app.add_subcommand("remesh", "Quadrangulate: eigenfield -> Morse-Smale complex -> base complex -> d x d quads per cell");
  remeshCmd->add_option("MESH", rm.mesh, "closed triangle mesh")->required();
  remeshCmd->add_option("-o,--output", rm.out, "output quad mesh (.obj .off .ply)")->required()->type_name("OUT");
  auto* rmField = decimal(remeshCmd->add_option("--field", rm.field, "eigenfield index"))->capture_default_str();
  auto* rmTarget = decimal(remeshCmd->add_option("--target-quads", rm.targetQuads, "choose the eigenfield and d to land near N quads (best valid mesh of a few candidates)"))->type_name("N");
  rmField->excludes(rmTarget);
  remeshCmd->add_option("--last-field", rm.lastField,
                        "the last eigenfield the target search considers (0: about N / " + std::to_string(eq::kQuadsPerLastField) +
                            " for N quads, within " + std::to_string(eq::kMinLastField) + ".." + std::to_string(eq::kMaxLastField) + ")")
      ->check(CLI::Range(0, 100000))
      ->needs(rmTarget)
      ->type_name("J")
      ->capture_default_str();
  remeshCmd->add_option("--laplacian", rm.laplacian, "cotan | intrinsic | plain | graph")->capture_default_str();
  addThreadsOption(remeshCmd, rm.threads);
  auto* rmPersistence = remeshCmd->add_option("--persistence", rm.persistence, "cancel pairs of persistence <= P (0..1)")->type_name("P");
  auto* rmAuto = remeshCmd->add_flag("--auto", "simplify at the largest gap in log persistence (the default)");
  rmPersistence->excludes(rmAuto);
  decimal(remeshCmd->add_option("--d", rm.d, "grid resolution: d x d quads per cell"))->capture_default_str();
  decimal(remeshCmd->add_option("--relax", rm.relax, "tangential relaxation iterations, projected onto the input (0: off, the paper's plain resampling)"))->capture_default_str();
  remeshCmd->add_option("--relax-step", rm.relaxStep, "relaxation step: fraction of the umbrella move (over 1: over-relaxation, faster convergence)")
      ->check(CLI::Range(0.01, 1.99))
      ->capture_default_str();
  remeshCmd->add_option("--orthogonalize", rm.orthogonalize, "after the relaxation, this many iterations that pull corner angles towards 90 degrees")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  remeshCmd->add_option("--orthogonal-weight", rm.orthogonalWeight, "weight of even spacing against right angles in those iterations")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  remeshCmd->add_option("--sliver-ratio", rm.sliverRatio,
                         "merge the saddles of cells whose saddle diagonal is shorter than this fraction of their extremum diagonal (0: off)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  remeshCmd->add_flag("--fix-extraordinary", rm.fixExtraordinary, "relaxation keeps vertices of valence != 4 in place");
  remeshCmd->add_option("--snap", rm.snap,
                         "after the relaxation, pull quad corners onto input vertices farther than this fraction of the bounding-box "
                         "diagonal from the quads (tips and rims the quads cut), e.g. 0.004 (0: off; closed components only)")
      ->check(CLI::Range(0.0, eq::kMaxSnapTolerance))
      ->capture_default_str();
  decimal(remeshCmd->add_option("--fit", rm.fit,
                                 "then move the vertices along their normals, this many least-squares rounds, so the quads fit the input "
                                 "closer (vertices leave the surface by a fraction of an edge, boundary vertices stay; e.g. 3; 0: off)"))
      ->check(CLI::Range(0, eq::kMaxFitRounds))
      ->capture_default_str();
  decimal(remeshCmd->add_option("--subdivide", rm.subdivide, "Catmull-Clark levels applied to the result (0..6)"))->capture_default_str();
  decimal(remeshCmd->add_option("--min-vertices", rm.minVertices, "refine coarser inputs by midpoint subdivision (same surface) to this many vertices first"))->capture_default_str();
  remeshCmd->add_option("--report", rm.reportOut, "write the quality report and timings as JSON")->type_name("OUT.json");
  remeshCmd->add_flag("--keep-going", rm.keepGoing, "with several components: write the ones that work and list the others (default: fail naming them)");
  remeshCmd->add_flag("--quiet", rm.quiet, "no progress on stderr, no summary");

  for (CLI::App* cmd : {info, convert, eigsCmd, complexCmd, remeshCmd}) addLimitOptions(cmd);

  CLI11_PARSE(app, argc, argv);
  rm.byPersistence = rmPersistence->count() > 0;
  rm.byTarget = rmTarget->count() > 0;
  cx.byPersistence = persistenceOpt->count() > 0;
  cx.byCells = cellsOpt->count() > 0;
  if (gLimits.maxMemoryMB > 0)
    if (auto st = eq::limitAddressSpace(gLimits.maxMemoryMB << 20); !st) return fail(st.error());
  // Out of memory anywhere below (the core allocates with new and Eigen, both of which throw
  // std::bad_alloc) is one clean error: outputs are written atomically (temporary file, then
  // rename) and only after the computation, so no half-written file is left behind.
  try {
    if (*remeshCmd) {
      gActivity = "remeshing " + rm.mesh;
      return runRemesh(rm);
    }
    if (*complexCmd) {
      gActivity = "computing the complex of " + cx.mesh;
      return runComplex(cx);
    }
    if (*eigsCmd) {
      gActivity = "computing the eigenpairs of " + eigs.mesh;
      return runEigs(eigs);
    }
    if (*info) {
      gActivity = "analysing " + infoPath;
      return runInfo(infoPath, infoJson);
    }
    if (*convert) {
      gActivity = "converting " + convIn;
      return runConvert(convIn, convOut, plyAscii);
    }
  } catch (const std::bad_alloc&) {
    eq::restoreAddressSpace();  // reporting must not run out of memory too
    const std::string cap = gLimits.maxMemoryMB > 0 ? " (the --max-memory limit is " + std::to_string(gLimits.maxMemoryMB) + " MB)" : "";
    return fail({eq::ErrorCode::TooLarge, "out of memory" + cap + (gActivity.empty() ? "" : " while " + gActivity)});
  }
  return 0;
}
