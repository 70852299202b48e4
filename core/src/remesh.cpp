#include "eigenquad/remesh.hpp"

#include <algorithm>
#include <sstream>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "detail/union_find.hpp"
#include "eigenquad/boundary.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_report.hpp"
#include "eigenquad/quad_ops.hpp"

namespace eigenquad {
namespace {

// The target search counts a Hausdorff distance below this fraction of the diagonal as this one.
constexpr double kCloseEnough = 0.005;
// The target search's third criterion: each doubling of the irregular vertices over the fewest
// among the valid candidates costs kIrregularWeight (half of what the straightest or the closest
// candidate's own ratio counts); counts under kFewIrregular (a cube's 8 corners) count as that.
constexpr double kIrregularWeight = 0.5;
constexpr std::size_t kFewIrregular = 8;

// The vertices marked in `mask` (one entry per vertex, or empty: none) and every vertex that
// shares a quad with one of them.
std::vector<char> withQuadNeighbours(const Mesh& quads, const std::vector<char>& mask) {
  if (mask.empty()) return mask;
  std::vector<char> grown = mask;
  for (std::size_t f = 0; f < quads.faceCount(); ++f) {
    bool touches = false;
    for (int k = 0; k < 4; ++k) touches = touches || mask[static_cast<std::size_t>(quads.corner(f, k))] != 0;
    if (touches)
      for (int k = 0; k < 4; ++k) grown[static_cast<std::size_t>(quads.corner(f, k))] = 1;
  }
  return grown;
}

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool isValid(const QuadQuality& q) {
  return q.pureQuad && q.closed && q.manifold && q.oriented && q.valence2Vertices == 0 && q.scaledJacobianMin.value_or(-1) > 0;
}

// A quad mesh of a surface with `loops` boundary loops and Euler characteristic `chi`: as
// isValid, with the input's boundary loops and topology instead of "closed".
bool isValidFor(const QuadQuality& q, std::size_t loops, long chi) {
  return q.pureQuad && q.manifold && q.oriented && q.valence2Vertices == 0 && q.scaledJacobianMin.value_or(-1) > 0 &&
         q.boundaryLoops == loops && q.eulerCharacteristic == chi && q.closed == (loops == 0);
}

}  // namespace

Mesh refineCoarseMesh(const Mesh& mesh, long minVertices, int& levels) {
  Mesh fine = mesh;
  levels = 0;
  while (static_cast<long>(fine.vertexCount()) < minVertices && levels < 8 && fine.faceCount() < 20000000) {
    fine = subdivideMidpoint(fine);
    ++levels;
  }
  return fine;
}

RelaxOptions relaxOptionsOf(const RemeshParams& params) {
  RelaxOptions ro;
  ro.iterations = params.relax;
  ro.fixExtraordinary = params.fixExtraordinary;
  ro.step = params.relaxStep;
  ro.repairIterations = params.relaxRepair;
  return ro;
}

bool runsOrthogonalize(const RemeshParams& params) { return params.orthogonalize > 0 && params.relax > 0; }

Result<Mesh> orthogonalizeStage(const Mesh& quads, const ReferenceSurface& surface, const RemeshParams& params,
                                const std::vector<char>& snappedCorners, bool slideBoundary, double* angleBeforeDeg,
                                const std::vector<int32_t>* startFaces) {
  if (!runsOrthogonalize(params)) return quads;
  if (angleBeforeDeg) *angleBeforeDeg = meanAngleDeviationDeg(quads);
  RelaxOptions ro = orthogonalOptionsOf(params);
  ro.slideBoundary = slideBoundary;
  ro.startFaces = startFaces;
  return relaxQuadMesh(quads, surface, withQuadNeighbours(quads, snappedCorners), ro);
}

RelaxOptions orthogonalOptionsOf(const RemeshParams& params) {
  RelaxOptions ro = relaxOptionsOf(params);
  ro.iterations = 0;
  ro.repairIterations = 0;
  ro.orthogonalIterations = params.orthogonalize;
  ro.orthogonalWeight = params.orthogonalWeight;
  return ro;
}

SnapOptions snapOptionsOf(const RemeshParams& params, const std::vector<int32_t>* startFaces) {
  SnapOptions so;
  so.tolerance = params.snap;
  so.rounds = 5;
  so.minScaledJacobian = 0.05;
  so.relax = relaxOptionsOf(params);
  so.relax.iterations = 20;
  so.relax.startFaces = startFaces;
  so.alignedDiagonals = params.alignDiagonals;
  return so;
}

FitOptions fitOptionsOf(const RemeshParams& params) {
  FitOptions fo;
  fo.rounds = params.fit;
  return fo;
}

std::string fitStatsJson(const FitStats& s) {
  nlohmann::ordered_json j;
  j["rounds"] = s.rounds;
  j["rms_before"] = s.rmsBefore;
  j["rms_after"] = s.rmsAfter;
  j["max_offset"] = s.maxOffset;
  j["limited_vertices"] = s.limitedVertices;
  return j.dump();
}

namespace {

// The fitting of a remesh result against `reference`, its figures and its log entry.
Status fitStage(RemeshResult& r, const Mesh& reference, const RemeshParams& params) {
  const auto t0 = Clock::now();
  auto fitted = fitToReference(r.mesh, reference, fitOptionsOf(params), &r.fitted);
  if (!fitted) return fitted.error();
  r.mesh = std::move(fitted.value());
  std::ostringstream detail;
  detail << r.fitted.rounds << " rounds, RMS normal residual " << 100 * r.fitted.rmsBefore << " -> " << 100 * r.fitted.rmsAfter
         << " % of the diagonal";
  r.timings.push_back({"fit", since(t0), detail.str()});
  return Status::success();
}

// The diagonal alignment of a remesh result against `reference` (alignDiagonals), after the
// last tangential move (relaxation, snapping) and before the fit: its count and its log entry.
template <class Reference>  // a Mesh, or a ReferenceSurface prepared from it
Status diagonalStage(RemeshResult& r, const Reference& reference) {
  const auto t0 = Clock::now();
  DiagonalStats ds;
  auto aligned = alignDiagonals(r.mesh, reference, &ds);
  if (!aligned) return aligned.error();
  r.mesh = std::move(aligned.value());
  r.rotatedQuads = ds.rotated;
  r.timings.push_back({"diagonals", since(t0), std::to_string(ds.rotated) + " quads start at their other diagonal"});
  return Status::success();
}

}  // namespace

Status finishStages(const QuadMesh& quads, const ReferenceSurface* surface, const Mesh& input, const RemeshParams& params,
                    RemeshResult& out, const std::function<void(const char*)>& onStage) {
  return finishStages(quads.mesh, &quads.faceHint, false, surface, input, params, out, onStage);
}

Status finishStages(const Mesh& quads, const std::vector<int32_t>* startFaces, bool slideBoundary, const ReferenceSurface* surface,
                    const Mesh& input, const RemeshParams& params, RemeshResult& out, const std::function<void(const char*)>& onStage) {
  auto starting = [&](const char* stage) {
    if (onStage) onStage(stage);
    return Clock::now();
  };
  if ((params.relax > 0 || params.snap > 0 || params.alignDiagonals) && surface == nullptr)
    return Error{ErrorCode::InvalidArgument, "the relaxation, snapping and diagonal alignment need the input's prepared surface"};
  if (params.snap > 0 && slideBoundary)
    return Error{ErrorCode::InvalidArgument, "feature snapping needs a closed surface; this quad mesh has a boundary"};
  out.mesh = quads;
  RelaxStats rs;  // its lastFaces start the snapping's and the orthogonality steps' projections
  if (params.relax > 0) {
    const auto t0 = starting("relax");
    RelaxOptions ro = relaxOptionsOf(params);
    ro.startFaces = startFaces;
    ro.slideBoundary = slideBoundary;
    auto relaxed = relaxQuadMesh(out.mesh, *surface, {}, ro, &rs);
    if (!relaxed) return relaxed.error();
    out.mesh = std::move(relaxed.value());
    out.relaxExtra = rs.extraIterations;
    out.timings.push_back({"relax", since(t0), std::to_string(params.relax) + " iterations" +
                                                   (rs.extraIterations > 0 ? " + " + std::to_string(rs.extraIterations) + " to undo inverted quads" : "")});
  }
  std::vector<char> snappedCorners;  // empty: none
  if (params.snap > 0) {
    const auto t0 = starting("snap");
    SnapStats ss;
    auto snapped = snapToFeatures(out.mesh, *surface, snapOptionsOf(params, rs.lastFaces.empty() ? startFaces : &rs.lastFaces), &ss);
    if (!snapped) return snapped.error();
    snappedCorners = std::move(ss.lockedCorners);
    out.mesh = std::move(snapped.value());
    out.snapped = ss.snapped;
    out.timings.push_back({"snap", since(t0), std::to_string(ss.snapped) + " corners onto input vertices in " + std::to_string(ss.rounds) + " rounds"});
  }
  if (runsOrthogonalize(params)) {
    const auto t0 = starting("orthogonalize");
    double before = 0;
    auto orthogonal = orthogonalizeStage(out.mesh, *surface, params, snappedCorners, slideBoundary, &before, &rs.lastFaces);
    if (!orthogonal) return orthogonal.error();
    out.angleBeforeOrthogonalizeDeg = before;
    out.mesh = std::move(orthogonal.value());
    out.timings.push_back({"orthogonalize", since(t0), std::to_string(params.orthogonalize) + " iterations"});
  }
  if (params.alignDiagonals) {
    starting("diagonals");
    if (Status st = diagonalStage(out, *surface); !st) return st.error();
  }
  if (params.fit > 0) {
    starting("fit");
    if (Status st = fitStage(out, input, params); !st) return st.error();
  }
  if (params.subdivide > 0) {
    const auto t0 = starting("subdivide");
    auto sub = catmullClark(out.mesh, params.subdivide);
    if (!sub) return sub.error();
    out.mesh = std::move(sub.value());
    out.timings.push_back({"subdivide", since(t0), std::to_string(params.subdivide) + " Catmull-Clark levels"});
  }
  return Status::success();
}

Result<RemeshResult> remesh(Pipeline& pipeline, const RemeshParams& params) {
  if (!pipeline.mesh()) return Error{ErrorCode::InvalidArgument, "no mesh is loaded"};
  if (params.field < 1) return Error{ErrorCode::InvalidArgument, "the eigenfield index must be >= 1 (field 0 is the constant)"};
  if (params.relax < 0 || params.relax > 10000)
    return Error{ErrorCode::InvalidArgument, "relax must lie in [0, 10000], not " + std::to_string(params.relax)};
  if (params.orthogonalize < 0 || params.orthogonalize > 100000)
    return Error{ErrorCode::InvalidArgument, "orthogonalize must lie in [0, 100000] iterations, not " + std::to_string(params.orthogonalize)};
  if (!(params.orthogonalWeight >= 0 && params.orthogonalWeight <= 10))
    return Error{ErrorCode::InvalidArgument, "the orthogonality spacing weight must lie in [0, 10], not " + std::to_string(params.orthogonalWeight)};
  if (params.subdivide < 0 || params.subdivide > 6)
    return Error{ErrorCode::InvalidArgument, "subdivide must lie in [0, 6], not " + std::to_string(params.subdivide)};
  if (!(params.snap >= 0 && params.snap <= kMaxSnapTolerance))
    return Error{ErrorCode::InvalidArgument, (std::ostringstream{} << "the snapping tolerance must lie in [0, " << kMaxSnapTolerance
                                                                   << "] (a fraction of the bounding-box diagonal), not " << params.snap)
                                                 .str()};
  if (params.fit < 0 || params.fit > kMaxFitRounds)
    return Error{ErrorCode::InvalidArgument, "fit must lie in [0, " + std::to_string(kMaxFitRounds) + "] rounds, not " + std::to_string(params.fit)};
  if (!params.autoLevel && !(params.persistence >= 0 && params.persistence <= 1))
    return Error{ErrorCode::InvalidArgument, "the persistence threshold is a fraction of the field's range and must lie in [0, 1]"};
  const std::size_t logStart = pipeline.log().size();
  EigenParams eigen = params.eigen;
  if (!(eigen.band < 0 && eigen.k > params.field) && eigen.band != params.field) {
    eigen.band = params.field;
  }
  auto complex = pipeline.complex(eigen, params.field);
  if (!complex) return complex.error();
  LevelChoice choice;
  if (params.autoLevel) {
    choice = autoSteps(*pipeline.hierarchy());
  } else {
    auto c = stepsForPersistence(*pipeline.hierarchy(), params.persistence);
    if (!c) return c.error();
    choice = *c;
  }
  // The input's closest-point grid for the stages after the quad mesh, built meanwhile on the
  // second core (the optimizer runs on one).
  const bool againstInput = params.relax > 0 || params.snap > 0 || params.alignDiagonals;
  if (againstInput) pipeline.prepareReferenceSurface();
  auto quads = pipeline.quadMesh(choice.steps, params.d, params.optimize);
  if (!quads) return quads.error();
  RemeshResult out;
  out.field = params.field;
  out.d = params.d;
  out.steps = choice.steps;
  out.threshold = choice.threshold;
  out.base = pipeline.optimized(choice.steps, params.optimize).value();
  out.cells = out.base->cells.size();
  out.collapsedDoublets = quads.value()->collapsedDoublets;
  out.timings.assign(pipeline.log().begin() + static_cast<std::ptrdiff_t>(logStart), pipeline.log().end());
  const Mesh& input = *pipeline.mesh();
  std::shared_ptr<const ReferenceSurface> surface;
  if (againstInput) {
    auto prepared = pipeline.referenceSurface();
    if (!prepared) return prepared.error();
    surface = prepared.value();
  }
  if (Status st = finishStages(*quads.value(), surface.get(), input, params, out); !st) return st.error();
  const auto t0 = Clock::now();
  auto quality = surface ? measureQuadMesh(out.mesh, *surface) : measureQuadMesh(out.mesh, &input);
  if (!quality) return quality.error();
  out.quality = std::move(quality.value());
  out.valid = isValid(out.quality);
  out.timings.push_back({"quality", since(t0), std::to_string(out.quality.faces) + " quads"});
  return out;
}

int preferredMaxD(const TargetOptions& target) {
  return std::max(target.minD, static_cast<int>(std::lround(std::sqrt(static_cast<double>(target.targetQuads) / kPreferredCells))));
}

int autoLastField(long targetQuads) {
  return static_cast<int>(std::clamp<long>((targetQuads + kQuadsPerLastField / 2) / kQuadsPerLastField, kMinLastField, kMaxLastField));
}

Result<TargetResult> remeshToTarget(Pipeline& pipeline, const TargetOptions& target, const RemeshParams& base) {
  if (!pipeline.mesh()) return Error{ErrorCode::InvalidArgument, "no mesh is loaded"};
  if (target.targetQuads < 1 || target.targetQuads > 50000000)
    return Error{ErrorCode::InvalidArgument, "the target quad count must lie in [1, 50000000], not " + std::to_string(target.targetQuads)};
  const int requestedLast = target.lastField == 0 ? autoLastField(target.targetQuads) : target.lastField;
  if (target.firstField < 1 || requestedLast < target.firstField)
    return Error{ErrorCode::InvalidArgument, "the target search's fields " + std::to_string(target.firstField) + ".." + std::to_string(requestedLast) +
                                                 " are no range of positive indices (its last field must be at least its first)"};
  if (target.candidates < 1 || target.minD < 1)
    return Error{ErrorCode::InvalidArgument, "the candidate count and minimum d of the target search must be positive"};
  const long n = static_cast<long>(pipeline.mesh()->vertexCount());
  const int lastField = static_cast<int>(std::min<long>(requestedLast, n - 2));
  if (lastField < target.firstField)
    return Error{ErrorCode::InvalidArgument, "the mesh has " + std::to_string(n) + " vertices: too few eigenfields to choose from"};
  EigenParams eigen = base.eigen;
  eigen.band = -1;
  eigen.k = lastField + 1;
  TargetResult out;
  out.eigen = eigen;
  struct Option {
    int field;
    std::size_t cells;
    int d;
    double distance;
  };
  std::vector<Option> options;
  auto stepsOf = [&](const PersistenceHierarchy& h) -> Result<std::size_t> {
    if (base.autoLevel) return autoSteps(h).steps;
    auto c = stepsForPersistence(h, base.persistence);
    if (!c) return c.error();
    return c->steps;
  };
  auto fields = pipeline.fieldCells(eigen, target.firstField, lastField, stepsOf);
  if (!fields) return fields.error();
  for (const Pipeline::FieldCells& f : *fields) {
    const int j = f.field;
    if (f.error) {  // (the extraction takes no progress callback: nothing here is a cancellation)
      out.tried.push_back({j, 0, 0, false, false, 0, 0, 0, f.error->message});
      continue;
    }
    const std::size_t cells = f.cells;
    if (cells == 0) {
      out.tried.push_back({j, 0, 0, false, false, 0, 0, 0, "no cells at its level"});
      continue;
    }
    const int d = std::clamp(static_cast<int>(std::lround(std::sqrt(static_cast<double>(target.targetQuads) / cells))), target.minD, 64);
    const double quads = static_cast<double>(cells) * d * d;
    const double distance = std::abs(quads - target.targetQuads) / target.targetQuads;
    out.tried.push_back({j, cells, d, false, false, 0, 0, 0, distance <= target.tolerance ? "" : "quad count too far from the target"});
    if (distance <= target.tolerance) options.push_back({j, cells, d, distance});
  }
  // Coarse layouts last: a field of fewer than kPreferredCells cells needs a large d, and its
  // big cells bend their grids over the surface's features (fandisk at 10k quads: field 4,
  // 4 cells, d = 50, 10.8 deg; field 27, 34 cells, d = 17, 5.2 deg), however exactly its quad
  // count meets the target. They stay candidates when no finer field is.
  const int dPreferred = preferredMaxD(target);
  auto coarse = [&](const Option& o) { return o.d > dPreferred; };
  std::stable_sort(options.begin(), options.end(), [&](const Option& a, const Option& b) {
    if (coarse(a) != coarse(b)) return coarse(b);
    return a.distance < b.distance;
  });
  // The candidates alternate between that order and the finest layouts first: most cells among
  // the quad counts in the same kTargetBand-wide band of distance (a finer base complex follows
  // more of the surface: elephant at 10k quads, field 35's 68 cells at d = 12 come 1.4 % of the
  // diagonal from the input, the fields whose counts land nearer, 26 and 37 with 44 and 60
  // cells, 3.8 and 4.2 %).
  {
    auto band = [](const Option& o) { return static_cast<long>(o.distance / kTargetBand); };
    std::vector<Option> finest = options;
    std::stable_sort(finest.begin(), finest.end(), [&](const Option& a, const Option& b) {
      if (coarse(a) != coarse(b)) return coarse(b);
      if (band(a) != band(b)) return band(a) < band(b);
      return a.cells > b.cells;
    });
    std::vector<Option> both;
    std::vector<char> taken(static_cast<std::size_t>(lastField) + 1, 0);
    for (std::size_t i = 0; i < options.size(); ++i)
      for (const Option* o : {&options[i], &finest[i]})
        if (!taken[static_cast<std::size_t>(o->field)]) taken[static_cast<std::size_t>(o->field)] = 1, both.push_back(*o);
    options = std::move(both);
  }
  bool anyValid = false;
  std::vector<RemeshResult> results;
  int remeshed = 0;
  for (const Option& o : options) {
    // The first `candidates`; more (up to 3x) only while none of them is valid.
    if (remeshed >= target.candidates && (anyValid || remeshed >= 3 * target.candidates)) break;
    RemeshParams p = base;
    p.field = o.field;
    p.d = o.d;
    p.eigen = eigen;
    p.snap = 0;  // candidates compete unsnapped and unfitted; the winner is snapped and fitted below
    p.fit = 0;
    auto r = remesh(pipeline, p);
    auto& t = *std::find_if(out.tried.begin(), out.tried.end(), [&](const TargetResult::Tried& x) { return x.field == o.field; });
    if (!r) {
      if (r.error().code == ErrorCode::Cancelled) return r.error();
      t.error = r.error().message;
      continue;
    }
    ++remeshed;
    t.remeshed = true;
    t.valid = r->valid;
    t.angleMeanDeviationDeg = r->quality.angleMeanDeviationDeg.value_or(0);
    t.scaledJacobianMin = r->quality.scaledJacobianMin.value_or(-1);
    t.hausdorff = r->quality.hausdorff.value_or(1);
    t.irregularVertices = r->quality.irregularVertices;
    anyValid = anyValid || r->valid;
    results.push_back(std::move(r.value()));
  }
  if (results.empty()) {
    std::string why;
    for (const auto& t : out.tried)
      if (!t.error.empty() && t.cells > 0) {
        why = " (field " + std::to_string(t.field) + ": " + t.error + ")";
        break;
      }
    return Error{ErrorCode::Unsupported, "no eigenfield in " + std::to_string(target.firstField) + ".." + std::to_string(lastField) +
                                             " gives a quad mesh near " + std::to_string(target.targetQuads) + " quads" + why};
  }
  // Among valid meshes, the one of the smallest sum of its mean angle deviation over the best
  // one's and its Hausdorff distance over the closest one's (distances under 0.5 % of the
  // diagonal count as 0.5 %: close enough, angles decide): no threshold for a small change of
  // either to cross (a band of 1.25 x the closest distance, until session 21, dropped bunny00's
  // field 30, 2.65 deg at 1.135 %, for field 36, 5.10 deg at 0.942 %, when a relaxation change
  // moved it 2 % farther). Without a valid one, the least inverted wins.
  double closest = std::numeric_limits<double>::infinity(), straightest = std::numeric_limits<double>::infinity();
  double fewest = std::numeric_limits<double>::infinity();
  auto irregular = [](const QuadQuality& q) { return static_cast<double>(std::max(q.irregularVertices, kFewIrregular)); };
  for (const RemeshResult& r : results)
    if (r.valid) {
      closest = std::min(closest, std::max(r.quality.hausdorff.value_or(1), kCloseEnough));
      straightest = std::min(straightest, r.quality.angleMeanDeviationDeg.value_or(180));
      fewest = std::min(fewest, irregular(r.quality));
    }
  straightest = std::max(straightest, 1e-6);
  auto score = [&](const QuadQuality& q) {
    return q.angleMeanDeviationDeg.value_or(180) / straightest + std::max(q.hausdorff.value_or(1), kCloseEnough) / closest +
           kIrregularWeight * std::log2(irregular(q) / fewest);
  };
  std::size_t pick = results.size();
  for (std::size_t i = 0; i < results.size(); ++i) {
    const QuadQuality& q = results[i].quality;
    if (anyValid) {
      if (!results[i].valid) continue;
      if (pick == results.size() || score(q) < score(results[pick].quality)) pick = i;
    } else if (pick == results.size() || q.scaledJacobianMin.value_or(-1) > results[pick].quality.scaledJacobianMin.value_or(-1)) {
      pick = i;
    }
  }
  out.best = std::move(results[pick]);
  if (base.snap > 0 || base.fit > 0) {
    RemeshParams p = base;
    p.field = out.best.field;
    p.d = out.best.d;
    p.eigen = eigen;
    auto snapped = remesh(pipeline, p);
    if (!snapped) return snapped.error();
    out.best = std::move(snapped.value());
  }
  return out;
}

std::vector<Mesh> splitComponents(const Mesh& mesh) {
  const std::size_t nv = mesh.vertexCount(), nf = mesh.faceCount();
  const int deg = mesh.degree;
  detail::UnionFind sets(nv);  // vertices, joined through faces
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 1; k < deg; ++k) sets.unite(static_cast<std::size_t>(mesh.corner(f, 0)), static_cast<std::size_t>(mesh.corner(f, k)));
  std::vector<int32_t> componentOfRoot(nv, -1), local(nv, -1);
  std::vector<Mesh> out;
  for (std::size_t f = 0; f < nf; ++f) {
    const std::size_t root = sets.find(static_cast<std::size_t>(mesh.corner(f, 0)));
    if (componentOfRoot[root] < 0) {
      componentOfRoot[root] = static_cast<int32_t>(out.size());
      out.emplace_back();
      out.back().degree = deg;
    }
    Mesh& m = out[componentOfRoot[root]];
    for (int k = 0; k < deg; ++k) {
      const int32_t v = mesh.corner(f, k);
      if (local[v] < 0) {
        local[v] = static_cast<int32_t>(m.vertexCount());
        for (int a = 0; a < 3; ++a) m.positions.push_back(mesh.positions[3 * static_cast<std::size_t>(v) + a]);
      }
      m.indices.push_back(local[v]);
    }
  }
  return out;
}

namespace {

// One component (`report` its analysis): refined if coarse; with boundary loops, capped,
// remeshed closed, reopened and relaxed against the open surface (boundary.hpp). `share`: its
// part of the target.
Result<RemeshResult> remeshComponent(const Mesh& part, const MeshReport& report, ComponentOutcome& o, const ComponentsOptions& options,
                                     double share) {
  const Mesh fine = refineCoarseMesh(part, options.minVertices, o.refineLevels);  // same loops and chi as `part`
  const bool open = report.boundaryLoops > 0;
  CappedMesh capped;
  if (open) {
    auto c = capBoundaries(fine);
    if (!c) return c.error();
    capped = std::move(c.value());
  }
  Pipeline p;
  if (Status set = p.setMesh(open ? capped.mesh : fine); !set) return set.error();
  // The caps' quads are cut away again, so the capped surface is asked for more in proportion.
  const double areaScale = open && report.surfaceArea > 0 ? p.report()->surfaceArea / report.surfaceArea : 1.0;
  auto targetFor = [&](int doublings) {
    return std::max(options.minQuadsPerComponent, std::lround(share * areaScale * static_cast<double>(options.target.targetQuads)))
           << doublings;
  };
  RemeshParams params = options.params;
  if (open) params.subdivide = 0;  // the reopened mesh is subdivided below
  if (open) params.snap = 0;       // snapping would pull corners onto the caps (closed components only)
  if (open) params.fit = 0;        // fitted once reopened, against the open surface (finishOpen)
  if (open) params.alignDiagonals = false;  // aligned once reopened and relaxed (reopening follows corner order)
  // An open component's quad mesh of the capped surface: reopened, relaxed against the open
  // input (boundary vertices sliding along it), subdivided, measured.
  auto finishOpen = [&](RemeshResult res, int attempt) -> Result<RemeshResult> {
    ReopenStats st;
    auto reopened = reopenBoundaries(res.mesh, capped, &st);
    if (!reopened) return reopened.error();
    o.removedQuads = st.removedQuads;
    o.ringQuads = st.ringQuads;
    o.targetDoublings = attempt;
    res.mesh = std::move(reopened.value());
    // The open input's closest-point index, once for the stages after the reopening
    // (relaxation and orthogonality steps with boundary vertices sliding along its loops, the
    // alignment, the fit, which keeps boundary vertices on them, Catmull-Clark) and the quality report.
    auto surface = ReferenceSurface::build(fine);
    if (!surface) return surface.error();
    RemeshParams after = options.params;
    after.snap = 0;  // closed components only
    const Mesh reopenedMesh = std::move(res.mesh);
    if (Status finished = finishStages(reopenedMesh, nullptr, true, surface.value().get(), fine, after, res); !finished) return finished.error();
    auto quality = measureQuadMesh(res.mesh, *surface.value());
    if (!quality) return quality.error();
    res.quality = std::move(quality.value());
    res.valid = isValidFor(res.quality, report.boundaryLoops, report.eulerCharacteristic);
    return res;
  };
  if (!open) {
    if (!options.byTarget) return remesh(p, params);
    TargetOptions t = options.target;
    t.targetQuads = targetFor(0);
    auto best = remeshToTarget(p, t, params);
    if (!best) return best.error();
    return std::move(best->best);
  }
  if (!options.byTarget) {
    auto r = remesh(p, params);
    if (!r) return r.error();
    return finishOpen(std::move(r.value()), 0);
  }
  // With a target: the target search's winner, reopened; when that is not valid, the search's
  // other valid candidates (best angles first) until one is. Holes closer to each other than
  // a quad cannot be cut out apart: then the quads are made smaller (twice as many, at most
  // twice) before giving up.
  Result<RemeshResult> first = Error{ErrorCode::Internal, "not run"};
  for (int attempt = 0; attempt <= 2; ++attempt) {
    TargetOptions t = options.target;
    t.targetQuads = targetFor(attempt);
    auto search = remeshToTarget(p, t, params);
    if (!search) return search.error();
    const int winner = search->best.field;
    auto done = finishOpen(std::move(search->best), attempt);
    if (done && done->valid) return done;
    std::vector<TargetResult::Tried> others;
    for (const auto& x : search->tried)
      if (x.remeshed && x.valid && x.field != winner) others.push_back(x);
    std::stable_sort(others.begin(), others.end(), [](const auto& u, const auto& v) { return u.angleMeanDeviationDeg < v.angleMeanDeviationDeg; });
    for (const auto& x : others) {
      RemeshParams q = params;
      q.field = x.field;
      q.d = x.d;
      q.eigen = search->eigen;  // the search's eigenbasis, cached in `p`
      auto alt = remesh(p, q);
      if (!alt) continue;
      auto altDone = finishOpen(std::move(alt.value()), attempt);
      if (altDone && altDone->valid) return altDone;
    }
    if (done) return done;  // reopened but not valid: reported as such
    first = done.error();
    if (done.error().code != ErrorCode::Unsupported) break;
  }
  return first;
}

}  // namespace

Result<ComponentsResult> remeshComponents(const Mesh& input, const ComponentsOptions& options) {
  if (input.degree != 3) return Error{ErrorCode::InvalidArgument, "remeshing needs a triangle mesh"};
  const std::vector<Mesh> parts = splitComponents(input);
  if (parts.empty()) return Error{ErrorCode::Empty, "the mesh has no faces"};
  std::vector<Result<MeshReport>> reports;
  double total = 0;
  for (const Mesh& part : parts) {
    reports.push_back(analyzeMesh(part));
    if (reports.back()) total += reports.back()->surfaceArea;
  }
  ComponentsResult out;
  out.mesh.degree = 4;
  std::string firstError;
  ErrorCode firstCode = ErrorCode::Unsupported;
  std::size_t expectedLoops = 0;
  long expectedChi = 0;
  const std::size_t n = parts.size();
  for (std::size_t c = 0; c < n; ++c) {
    const Mesh& part = parts[c];
    ComponentOutcome o;
    o.index = c;
    o.vertices = part.vertexCount();
    o.faces = part.faceCount();
    const Result<MeshReport>& report = reports[c];
    o.area = report ? report->surfaceArea : 0.0;
    auto fail = [&](const Error& e) {
      const std::string& why = e.message;
      o.error = why;
      if (!firstError.empty()) return;
      firstCode = e.code;
      firstError = "component " + std::to_string(c) + " of " + std::to_string(n) + " (" + std::to_string(o.vertices) + " vertices, " +
                   std::to_string(o.faces) + " faces): " + why;
    };
    SurfaceRequirements req;
    req.singleComponent = true;
    req.closed = false;  // boundary loops are capped and reopened (boundary.hpp)
    Status surface = report ? checkSurface(*report, req) : Status(report.error());
    if (!surface) {
      fail(surface.error());
    } else {
      o.boundaryLoops = report->boundaryLoops;
      Result<RemeshResult> r = remeshComponent(part, *report, o, options, total > 0 ? o.area / total : 1.0 / static_cast<double>(n));
      if (!r) {
        if (r.error().code == ErrorCode::Cancelled) return r.error();
        fail(r.error());
      } else {
        o.ok = true;
        o.field = r->field;
        o.d = r->d;
        o.quads = r->mesh.faceCount();
        o.valid = r->valid;
        o.snapped = r->snapped;
        o.fitted = r->fitted;
        o.rotatedQuads = r->rotatedQuads;
        expectedLoops += report->boundaryLoops;
        expectedChi += report->eulerCharacteristic;
        const auto offset = static_cast<int32_t>(out.mesh.vertexCount());
        out.mesh.positions.insert(out.mesh.positions.end(), r->mesh.positions.begin(), r->mesh.positions.end());
        for (int32_t v : r->mesh.indices) out.mesh.indices.push_back(v + offset);
      }
    }
    if (!o.ok && !options.keepGoing) return Error{firstCode, firstError};
    out.components.push_back(std::move(o));
  }
  if (out.mesh.faceCount() == 0) return Error{firstCode, "no component could be quadrangulated; " + firstError};
  auto quality = measureQuadMesh(out.mesh, &input);
  if (!quality) return quality.error();
  out.quality = std::move(quality.value());
  out.valid = isValidFor(out.quality, expectedLoops, expectedChi);
  return out;
}

std::string componentsJson(const ComponentsResult& result) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const ComponentOutcome& c : result.components) {
    list.push_back({{"index", c.index}, {"vertices", c.vertices}, {"faces", c.faces}, {"area", c.area},
                    {"refine_levels", c.refineLevels}, {"boundary_loops", c.boundaryLoops},
                    {"reopen", {{"removed_quads", c.removedQuads}, {"ring_quads", c.ringQuads}, {"target_doublings", c.targetDoublings}}}, {"ok", c.ok}, {"error", c.error}, {"field", c.field},
                    {"d", c.d}, {"quads", c.quads}, {"valid", c.valid}, {"snapped", c.snapped}, {"rotated_quads", c.rotatedQuads}});
    if (c.fitted.rounds > 0) list.back()["fitted"] = nlohmann::ordered_json::parse(fitStatsJson(c.fitted));
  }
  return list.dump();
}

std::string baseComplexJson(const OptimizedComplex& b) {
  int merged = 0;
  for (const BaseCriticalPoint& p : b.criticalPoints) merged += p.type == CriticalType::Saddle && p.valence > 4;
  const OptimizeStats& s = b.stats;
  nlohmann::ordered_json j;
  j["cells"] = b.cells.size();
  j["critical_points"] = {{"minima", b.minima}, {"saddles", b.saddles}, {"maxima", b.maxima}, {"merged_saddles", merged}};
  j["optimize"] = {{"cleanup_cancellations", s.cleanupCancellations}, {"passes", s.passes},
                   {"moved_arcs", s.movedArcs}, {"quick_moves", s.quickMoves}, {"rejected_moves", s.rejectedMoves}, {"saddle_order_refusals", s.saddleOrderRefusals}, {"searches", s.searches}, {"unenterable_searches", s.unenterable}, {"kept_after_losses", s.keptAfterLosses},
                   {"split_edges", s.splitEdges}, {"refined_extrema", s.refinedNodes}, {"near_path_moves", s.corridorMoves},
                   {"merged_slivers", s.mergedSlivers},
                   {"smallest_sliver_ratio", std::isfinite(s.smallestSliverRatio) ? nlohmann::ordered_json(s.smallestSliverRatio) : nullptr},
                   {"arc_length_before", s.lengthBefore}, {"arc_length_after", s.lengthAfter}};
  return j.dump();
}

}  // namespace eigenquad
