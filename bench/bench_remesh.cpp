// The whole remesh on real meshes: the field and d that --target-quads picks, then --runs
// fresh runs of that remesh (new Pipeline each time), with the median seconds of every stage
// and the quality of the result next to the figures of other tools on the same meshes (the
// ones issue 5 quotes). Prints one JSON object per mesh; never fails on time.
//   eq_bench_remesh [--runs 5] [--target-quads 10000] [--snap S] [--fit F] [--orthogonalize K] MESH...
// Meshes under 3000 vertices are midpoint-refined first, as `eigenquad remesh` does.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eigenquad/mesh_io.hpp"
#include "eigenquad/pipeline.hpp"
#include "eigenquad/platform.hpp"
#include "eigenquad/remesh.hpp"

using namespace eigenquad;
using nlohmann::ordered_json;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Other tools at about 10k quads (issue 5): irregular vertices (TTK, QuadriFlow), QuadriFlow's
// mean |angle - 90| in degrees and its max input-to-output distance in % of the bbox diagonal.
ordered_json reference(const std::string& stem) {
  if (stem == "bunny00")
    return {{"ttk_irregular", 20}, {"quadriflow_irregular", 50}, {"quadriflow_angle_dev_deg", 6}, {"quadriflow_distance_pct", 0.4}};
  if (stem == "fandisk")
    return {{"ttk_irregular", nullptr}, {"quadriflow_irregular", 58}, {"quadriflow_angle_dev_deg", 8}, {"quadriflow_distance_pct", 1.4}};
  if (stem == "elephant")
    return {{"ttk_irregular", 30}, {"quadriflow_irregular", 124}, {"quadriflow_angle_dev_deg", 7}, {"quadriflow_distance_pct", 0.7}};
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  configureAllocator();
  int runs = 5;
  long target = 10000;
  double snap = 0;  // the CLI's --snap and --fit for the measured runs (the search runs without)
  int fit = 0;
  int orthogonalize = RemeshParams{}.orthogonalize;  // the CLI's --orthogonalize (search and runs)
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (std::strcmp(argv[i], "--target-quads") == 0 && i + 1 < argc) target = std::max(1L, std::atol(argv[++i]));
    else if (std::strcmp(argv[i], "--snap") == 0 && i + 1 < argc) snap = std::atof(argv[++i]);
    else if (std::strcmp(argv[i], "--fit") == 0 && i + 1 < argc) fit = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--orthogonalize") == 0 && i + 1 < argc) orthogonalize = std::atoi(argv[++i]);
    else files.emplace_back(argv[i]);
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: eq_bench_remesh [--runs 5] [--target-quads 10000] [--snap 0.005] [--fit 3] [--orthogonalize K] MESH...\n");
    return 2;
  }
  for (const std::string& file : files) {
    const std::string stem = std::filesystem::path(file).stem().string();
    ordered_json out;
    out["mesh"] = stem;
    auto read = readMeshFile(file);
    if (!read) {
      out["error"] = read.error().message;
      std::printf("%s\n", out.dump().c_str());
      continue;
    }
    int levels = 0;
    const Mesh mesh = refineCoarseMesh(read->mesh, 3000, levels);
    out["vertices"] = mesh.vertexCount();
    out["refined_levels"] = levels;
    // The choice, once (its own time is reported too).
    Pipeline search;
    if (auto st = search.setMesh(mesh); !st) {
      out["error"] = st.error().message;
      std::printf("%s\n", out.dump().c_str());
      continue;
    }
    TargetOptions t;
    t.targetQuads = target;
    const auto t0 = std::chrono::steady_clock::now();
    RemeshParams base;
    base.orthogonalize = orthogonalize;
    auto chosen = remeshToTarget(search, t, base);
    const double searchSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!chosen) {
      out["error"] = chosen.error().message;
      std::printf("%s\n", out.dump().c_str());
      continue;
    }
    RemeshParams params = base;
    params.field = chosen->best.field;
    params.d = chosen->best.d;
    params.snap = snap;
    params.fit = fit;
    out["target_quads"] = target;
    out["snap"] = snap;
    out["fit"] = fit;
    out["field"] = params.field;
    out["d"] = params.d;
    out["target_search_seconds"] = searchSeconds;
    // Fresh runs of the chosen remesh.
    std::map<std::string, std::vector<double>> stage;
    std::vector<double> remeshTimes, totals;
    RemeshResult last;
    for (int r = 0; r < runs; ++r) {
      Pipeline p;
      const auto r0 = std::chrono::steady_clock::now();
      if (auto st = p.setMesh(mesh); !st) return 1;
      auto one = remesh(p, params);
      totals.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count());
      if (!one) {
        out["error"] = one.error().message;
        break;
      }
      std::map<std::string, double> sum;
      for (const auto& e : one->timings) sum[e.stage] += e.seconds;
      for (const auto& [name, s] : sum) stage[name].push_back(s);
      remeshTimes.push_back(sum["work mesh"] + sum["optimize"] + sum["parameterize"] + sum["resample"] + sum["relax"] + sum["orthogonalize"] + sum["snap"] + sum["diagonals"] + sum["fit"]);
      last = std::move(one.value());
    }
    if (out.contains("error")) {
      std::printf("%s\n", out.dump().c_str());
      continue;
    }
    ordered_json med;
    for (const auto& [name, v] : stage) med[name] = median(v);
    out["runs"] = runs;
    out["median_seconds"] = med;
    out["median_remesh_after_eigenfield_seconds"] = median(remeshTimes);  // optimize + parameterize + resample + relax + orthogonalize + diagonals (+ snap, fit)
    out["median_total_seconds"] = median(totals);
    const QuadQuality& q = last.quality;
    out["quality"] = {{"valid", last.valid},
                      {"faces", q.faces},
                      {"irregular_vertices", q.irregularVertices},
                      {"angle_mean_deviation_deg", q.angleMeanDeviationDeg.value_or(-1)},
                      {"scaled_jacobian_min", q.scaledJacobianMin.value_or(-1)},
                      {"hausdorff_pct", 100 * q.hausdorff.value_or(-1)},
                      {"input_to_output_max_pct", 100 * q.inputToOutputMax.value_or(-1)},
                      {"output_to_input_max_pct", 100 * q.outputToInputMax.value_or(-1)},
                      {"rms_pct", 100 * q.rms.value_or(-1)}};
    if (last.base) out["base"] = ordered_json::parse(baseComplexJson(*last.base));
    out["reference"] = reference(stem);
    std::printf("%s\n", out.dump().c_str());
    std::fflush(stdout);
  }
  return 0;
}
