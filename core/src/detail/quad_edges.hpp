// The edges of a quad mesh, by one sort of its corners: shared by the quad operations
// (Catmull-Clark, relaxation; quad_ops.cpp) and the fitting (fit.cpp).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad::detail {

// Quad connectivity with edges: cornerEdge[4f + k] is the edge from corner k to corner k+1 of
// face f; edge e joins ends[2e] < ends[2e+1] and is used by faceCount[e] faces.
struct QuadEdges {
  std::vector<uint32_t> cornerEdge;
  std::vector<int32_t> ends;
  std::vector<uint8_t> faceCount;
  std::size_t edgeCount() const { return ends.size() / 2; }
};

// One sort of the corners by undirected edge. NonManifold when an edge has more than 2 faces.
inline Result<QuadEdges> buildEdges(const Mesh& m, const std::string& name) {
  const std::size_t corners = m.indices.size();
  std::vector<std::pair<uint64_t, uint32_t>> keyed(corners);
  for (std::size_t c = 0; c < corners; ++c) {
    const std::size_t f = c / 4;
    const int k = static_cast<int>(c % 4);
    const uint32_t a = static_cast<uint32_t>(m.corner(f, k)), b = static_cast<uint32_t>(m.corner(f, (k + 1) % 4));
    keyed[c] = {(static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b), static_cast<uint32_t>(c)};
  }
  std::sort(keyed.begin(), keyed.end());
  QuadEdges out;
  out.cornerEdge.resize(corners);
  for (std::size_t i = 0; i < corners;) {
    std::size_t j = i;
    while (j < corners && keyed[j].first == keyed[i].first) ++j;
    const int32_t a = static_cast<int32_t>(keyed[i].first >> 32), b = static_cast<int32_t>(keyed[i].first & 0xffffffffu);
    if (j - i > 2)
      return Error{ErrorCode::NonManifold, name + ": the edge between vertices " + std::to_string(a) + " and " +
                                               std::to_string(b) + " is shared by " + std::to_string(j - i) +
                                               " faces (at most 2 allowed)"};
    const uint32_t e = static_cast<uint32_t>(out.faceCount.size());
    for (std::size_t k = i; k < j; ++k) out.cornerEdge[keyed[k].second] = e;
    out.ends.push_back(a);
    out.ends.push_back(b);
    out.faceCount.push_back(static_cast<uint8_t>(j - i));
    i = j;
  }
  return out;
}

}  // namespace eigenquad::detail
