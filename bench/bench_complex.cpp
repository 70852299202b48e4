// Morse-Smale complex extraction, persistence hierarchy and level-change times versus mesh
// size. Prints JSON lines (medians over --runs); never fails on time.
//   eq_bench_complex [--runs N] [SUBDIVISIONS...] [--torus NUxNV]...
// Icospheres by subdivision level (default 6 7 8: 41k, 164k, 655k vertices); a torus of any
// size with --torus (1000x1000: 1M vertices, between icosphere levels 8 and 9).
// Times are wall-clock medians; complex_plus_hierarchy_cpu_s is the process CPU time of the same
// two stages (single-threaded, so less disturbed than wall time on a shared machine).
// The field is a smooth function with about 100 critical points (a sum of a few plane waves),
// so the timing is that of the extraction, not of an eigensolve.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "eigenquad/generate.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/platform.hpp"
#include "eigenquad/simplify.hpp"

using namespace eigenquad;

int main(int argc, char** argv) {
  configureAllocator();
  int runs = 3;
  struct Input {
    std::string name;
    int level, nu, nv;  // an icosphere level, or a torus nu x nv (level < 0)
  };
  std::vector<Input> inputs;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--torus") == 0 && i + 1 < argc) {
      int nu = 0, nv = 0;
      if (std::sscanf(argv[++i], "%dx%d", &nu, &nv) != 2 || nu < 3 || nv < 3) {
        std::fprintf(stderr, "eq_bench_complex: --torus wants NUxNV with both >= 3, got '%s'\n", argv[i]);
        return 2;
      }
      inputs.push_back({"torus" + std::to_string(nu) + "x" + std::to_string(nv), -1, nu, nv});
    } else {
      inputs.push_back({"icosphere" + std::string(argv[i]), std::atoi(argv[i]), 0, 0});
    }
  }
  if (inputs.empty())
    for (int s : {6, 7, 8}) inputs.push_back({"icosphere" + std::to_string(s), s, 0, 0});
  for (const Input& in : inputs) {
    const Mesh m = in.level >= 0 ? makeIcosphere(in.level) : makeTorus(in.nu, in.nv);
    const char* name = in.name.c_str();
    std::vector<double> f(m.vertexCount());
    for (std::size_t v = 0; v < f.size(); ++v) {
      const double x = m.positions[3 * v], y = m.positions[3 * v + 1], z = m.positions[3 * v + 2];
      f[v] = std::sin(4 * x + 1) * std::cos(3 * y) + std::sin(5 * z - 2 * x);
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    std::vector<double> tComplex, tHierarchy, tLevel, cpuBoth;
    int saddles = 0;
    std::size_t steps = 0;
    for (int r = 0; r < runs; ++r) {
      const std::clock_t cpu0 = std::clock();
      const auto t0 = std::chrono::steady_clock::now();
      auto c = extractMorseSmaleComplex(m, f);
      const auto t1 = std::chrono::steady_clock::now();
      if (!c) {
        std::printf("{\"input\": \"%s\", \"error\": \"%s\"}\n", name, c.error().message.c_str());
        return 1;
      }
      auto h = buildPersistenceHierarchy(*c);
      const auto t2 = std::chrono::steady_clock::now();
      cpuBoth.push_back(static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC);
      if (!h) {
        std::printf("{\"input\": \"%s\", \"error\": \"%s\"}\n", name, h.error().message.c_str());
        return 1;
      }
      // A slider move: the complex at another level, from the hierarchy alone.
      steps = h->cancellations.size();
      for (std::size_t level : {steps / 2, steps, std::size_t{0}}) {
        const auto t3 = std::chrono::steady_clock::now();
        auto l = complexAtLevel(*h, level);
        tLevel.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t3).count());
        if (!l) return 1;
      }
      tComplex.push_back(std::chrono::duration<double>(t1 - t0).count());
      tHierarchy.push_back(std::chrono::duration<double>(t2 - t1).count());
      saddles = c->saddles;
    }
    std::printf("{\"input\": \"%s\", \"vertices\": %zu, \"saddles\": %d, \"cancellations\": %zu, \"runs\": %d, "
                "\"complex_s\": %.4f, \"hierarchy_s\": %.4f, \"complex_plus_hierarchy_s\": %.4f, \"complex_plus_hierarchy_cpu_s\": %.4f, \"level_ms\": %.3f}\n",
                name, m.vertexCount(), saddles, steps, runs, median(tComplex), median(tHierarchy), median(tComplex) + median(tHierarchy), median(cpuBoth),
                1e3 * median(tLevel));
    std::fflush(stdout);
  }
  return 0;
}
