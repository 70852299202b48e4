// Reading + report throughput. Prints one JSON object per input; never fails on time.
//   eq_bench_io [--runs N] FILE...      (default: generated icospheres)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "eigenquad/generate.hpp"
#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"

using namespace eigenquad;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

void bench(const std::string& name, const std::string& bytes, MeshFormat format, int runs) {
  std::vector<double> readT, reportT;
  std::size_t nv = 0, nf = 0;
  for (int i = 0; i < runs; ++i) {
    auto t0 = Clock::now();
    auto r = readMesh(bytes, format);
    auto t1 = Clock::now();
    if (!r) {
      std::printf("{\"input\": \"%s\", \"error\": \"%s\"}\n", name.c_str(), r.error().message.c_str());
      return;
    }
    auto rep = analyzeMesh(r->mesh);
    auto t2 = Clock::now();
    nv = r->mesh.vertexCount();
    nf = r->mesh.faceCount();
    readT.push_back(std::chrono::duration<double>(t1 - t0).count());
    reportT.push_back(std::chrono::duration<double>(t2 - t1).count());
  }
  std::printf("{\"input\": \"%s\", \"format\": \"%s\", \"bytes\": %zu, \"vertices\": %zu, \"faces\": %zu, \"runs\": %d, "
              "\"read_s_median\": %.6f, \"report_s_median\": %.6f, \"read_MB_per_s\": %.1f}\n",
              name.c_str(), formatName(format), bytes.size(), nv, nf, runs, median(readT), median(reportT),
              bytes.size() / 1e6 / std::max(median(readT), 1e-9));
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else files.push_back(argv[i]);
  }
  if (files.empty()) {
    for (int s : {5, 6, 7}) {
      const Mesh m = makeIcosphere(s);
      for (MeshFormat f : {MeshFormat::Obj, MeshFormat::Off, MeshFormat::Ply}) {
        auto bytes = writeMesh(m, f);
        if (bytes) bench("icosphere" + std::to_string(s), *bytes, f, runs);
      }
    }
    return 0;
  }
  for (const auto& path : files) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    auto fmt = formatFromPath(path);
    if (!fmt) {
      std::printf("{\"input\": \"%s\", \"error\": \"%s\"}\n", path.c_str(), fmt.error().message.c_str());
      continue;
    }
    bench(path, ss.str(), *fmt, runs);
  }
  return 0;
}
