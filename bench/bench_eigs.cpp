// Eigensolver benchmark: time per phase versus mesh size, k and band mode. Prints one JSON
// object per line (medians over --runs); never fails on time.
//   eq_bench_eigs [--runs N] [--k 20,60,100] [--band 60] [--laplacian cotan] [--export DIR] [MESH...]
// Without meshes: icospheres of 10k, 40k and 160k vertices; gen:icosphere:S, gen:torus:NU:NV and
// gen:genus:G:RES:SMOOTH name generated meshes, PATH@N a mesh file midpoint-subdivided N times. --export DIR writes each operator
// as DIR/<name>.L.mtx and DIR/<name>.M.mtx (Matrix Market) so bench/arpack_compare.py can
// solve the very same matrices with scipy's ARPACK.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "eigenquad/eigenbasis.hpp"
#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/operators.hpp"
#include "eigenquad/platform.hpp"

using namespace eigenquad;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return 0;
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

std::vector<int> parseList(const char* s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

bool exportMtx(const Operators& op, const std::string& base) {
  FILE* f = std::fopen((base + ".L.mtx").c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "%%%%MatrixMarket matrix coordinate real general\n%ld %ld %ld\n", static_cast<long>(op.L.rows()),
               static_cast<long>(op.L.cols()), static_cast<long>(op.L.nonZeros()));
  for (int c = 0; c < op.L.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(op.L, c); it; ++it)
      std::fprintf(f, "%ld %d %.17g\n", static_cast<long>(it.row()) + 1, c + 1, it.value());
  std::fclose(f);
  f = std::fopen((base + ".M.mtx").c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "%%%%MatrixMarket matrix coordinate real general\n%ld %ld %ld\n", static_cast<long>(op.mass.size()),
               static_cast<long>(op.mass.size()), static_cast<long>(op.mass.size()));
  for (int i = 0; i < op.mass.size(); ++i) std::fprintf(f, "%d %d %.17g\n", i + 1, i + 1, op.mass[i]);
  std::fclose(f);
  return true;
}

void run(const std::string& name, const Mesh& mesh, LaplacianKind kind, const std::vector<int>& ks, const std::vector<int>& bands,
         int runs, const std::string& exportDir) {
  std::vector<double> assembly;
  Operators op;
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    auto built = buildOperators(mesh, kind);
    assembly.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    if (!built) {
      std::printf("{\"input\": \"%s\", \"error\": \"%s\"}\n", name.c_str(), built.error().message.c_str());
      return;
    }
    op = std::move(built.value());
  }
  if (!exportDir.empty() && !exportMtx(op, exportDir + "/" + name))
    std::fprintf(stderr, "cannot write matrices to %s\n", exportDir.c_str());
  auto one = [&](const char* mode, int kOrBand) {
    EigenOptions o;
    if (const char* e = std::getenv("EQ_NCV")) o.ncv = std::atoi(e);
    if (const char* e = std::getenv("EQ_EXTRA")) o.extra = std::atoi(e);
    if (const char* e = std::getenv("EQ_SLICE")) o.sliceWidth = std::atoi(e);
    if (const char* e = std::getenv("EQ_BAND_WIDTH")) o.bandWidth = std::atoi(e);
    if (const char* e = std::getenv("EQ_THREADS")) o.threads = std::atoi(e);
    if (std::getenv("EQ_EIGEN_LDLT")) o.compactFactor = false;  // Eigen's SimplicialLDLT, for A/B runs
    if (std::strcmp(mode, "band") == 0) o.band = kOrBand;
    else o.k = kOrBand;
    std::vector<double> fact, iter, total;
    Eigenbasis last;
    for (int r = 0; r < runs; ++r) {
      auto b = computeEigenbasis(op, o);
      if (!b) {
        std::printf("{\"input\": \"%s\", \"mode\": \"%s\", \"error\": \"%s\"}\n", name.c_str(), mode, b.error().message.c_str());
        return;
      }
      fact.push_back(b->timings.factorization);
      iter.push_back(b->timings.iterations);
      total.push_back(b->timings.total);
      last = std::move(b.value());
    }
    std::printf("{\"input\": \"%s\", \"vertices\": %ld, \"laplacian\": \"%s\", \"mode\": \"%s\", \"%s\": %d, \"runs\": %d, "
                "\"assembly_s\": %.4f, \"factorization_s\": %.4f, \"iterations_s\": %.4f, \"solve_s\": %.4f, "
                "\"total_s\": %.4f, \"factorizations\": %d, \"operations\": %ld, \"ncv\": %d, \"max_residual\": %.2e, "
                "\"first_index\": %d, \"count\": %d, \"retries\": %d, \"repairs\": %d, \"threads\": %d, "
                "\"compact_factor\": %s}\n",
                name.c_str(), static_cast<long>(op.L.rows()), laplacianName(kind), mode, std::strcmp(mode, "band") == 0 ? "band" : "k",
                kOrBand, runs, median(assembly), median(fact), median(iter), median(total), median(assembly) + median(total),
                last.factorizations, last.operations, last.ncv, last.maxResidual, last.firstIndex, last.count(), last.retries, last.repairs, last.threads,
                last.compactFactor ? "true" : "false");
    std::fflush(stdout);
  };
  for (int k : ks) one("full", k);
  for (int j : bands) one("band", j);
}

}  // namespace

int main(int argc, char** argv) {
  eigenquad::configureAllocator();
  int runs = 3;
  std::vector<int> ks = {20, 60, 100}, bands = {60};
  LaplacianKind kind = LaplacianKind::Cotan;
  std::string exportDir;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else if (a == "--k" && i + 1 < argc) ks = parseList(argv[++i]);
    else if (a == "--band" && i + 1 < argc) bands = parseList(argv[++i]);
    else if (a == "--export" && i + 1 < argc) exportDir = argv[++i];
    else if (a == "--laplacian" && i + 1 < argc) {
      auto k = parseLaplacianKind(argv[++i]);
      if (!k) { std::fprintf(stderr, "%s\n", k.error().message.c_str()); return 2; }
      kind = *k;
    } else files.push_back(a);
  }
  if (files.empty()) {
    for (int s : {5, 6, 7}) run("icosphere" + std::to_string(s), makeIcosphere(s), kind, ks, bands, runs, exportDir);
    return 0;
  }
  for (const auto& path : files) {
    if (path.rfind("gen:", 0) == 0) {  // gen:icosphere:S, gen:torus:NU:NV, gen:genus:G:RES:SMOOTH
      std::vector<int> a;
      std::string gen = path.substr(4, path.find(':', 4) - 4);
      for (std::size_t p = path.find(':', 4); p != std::string::npos; p = path.find(':', p + 1))
        a.push_back(std::atoi(path.c_str() + p + 1));
      Mesh m;
      if (gen == "icosphere" && a.size() == 1) m = makeIcosphere(a[0]);
      else if (gen == "torus" && a.size() == 2) m = makeTorus(a[0], a[1]);
      else if (gen == "genus" && a.size() == 3) m = makeGenusSurface(a[0], a[1], a[2]);
      else { std::printf("{\"input\": \"%s\", \"error\": \"unknown generator\"}\n", path.c_str()); continue; }
      std::string name = path.substr(4);
      for (char& c : name) if (c == ':') c = '_';
      run(name, m, kind, ks, bands, runs, exportDir);
      continue;
    }
    // PATH@N: the mesh midpoint-subdivided N times (same surface, 4^N x the faces).
    const std::size_t at = path.find('@');
    const std::string file = path.substr(0, at);
    auto read = readMeshFile(file);
    if (!read) { std::printf("{\"input\": \"%s\", \"error\": \"%s\"}\n", path.c_str(), read.error().message.c_str()); continue; }
    Mesh mesh = read->mesh;
    const int levels = at == std::string::npos ? 0 : std::atoi(path.c_str() + at + 1);
    for (int l = 0; l < levels; ++l) mesh = subdivideMidpoint(mesh);
    std::string name = file.substr(file.find_last_of('/') + 1);
    name = name.substr(0, name.find('.'));
    if (levels > 0) name += "_sub" + std::to_string(levels);
    run(name, mesh, kind, ks, bands, runs, exportDir);
  }
  return 0;
}
