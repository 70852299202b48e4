// Morse-Smale complex extraction time versus mesh size. Prints JSON lines; never fails on time.
//   eq_bench_complex [--runs N] [SUBDIVISIONS...]   (icospheres; default 6 7 8: 41k, 164k, 655k vertices)
// The field is a smooth function with about 100 critical points (a sum of a few plane waves),
// so the timing is that of the extraction, not of an eigensolve.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "eigenquad/generate.hpp"
#include "eigenquad/morse_smale.hpp"
#include "eigenquad/platform.hpp"

using namespace eigenquad;

int main(int argc, char** argv) {
  configureAllocator();
  int runs = 3;
  std::vector<int> levels;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) runs = std::max(1, std::atoi(argv[++i]));
    else levels.push_back(std::atoi(argv[i]));
  }
  if (levels.empty()) levels = {6, 7, 8};
  for (int s : levels) {
    const Mesh m = makeIcosphere(s);
    std::vector<double> f(m.vertexCount());
    for (std::size_t v = 0; v < f.size(); ++v) {
      const double x = m.positions[3 * v], y = m.positions[3 * v + 1], z = m.positions[3 * v + 2];
      f[v] = std::sin(4 * x + 1) * std::cos(3 * y) + std::sin(5 * z - 2 * x);
    }
    std::vector<double> t;
    int saddles = 0;
    for (int r = 0; r < runs; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      auto c = extractMorseSmaleComplex(m, f);
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (!c) {
        std::printf("{\"input\": \"icosphere%d\", \"error\": \"%s\"}\n", s, c.error().message.c_str());
        return 1;
      }
      saddles = c->saddles;
    }
    std::sort(t.begin(), t.end());
    std::printf("{\"input\": \"icosphere%d\", \"vertices\": %zu, \"saddles\": %d, \"runs\": %d, \"complex_s_median\": %.4f}\n", s,
                m.vertexCount(), saddles, runs, t[t.size() / 2]);
    std::fflush(stdout);
  }
  return 0;
}
