// A cell of a base complex, cut open along the arcs: a triangulated disk with local vertices.
// Shared by optimize.cpp (to test a move) and quadrangulate.cpp (to parameterize).
//
// Corners (t, i) of the cell's sub-triangles are glued across every edge that joins two
// triangles of the cell and is not on an arc; a node thus gets one local vertex per wedge
// (two for a node on a slit). The boundary is every half-edge not glued. The cell is a disk
// when every local vertex has at most one outgoing boundary half-edge, the boundary is one
// loop and V - E + F = 1.
#pragma once

#include <cstdint>
#include <vector>

#include "detail/union_find.hpp"

namespace eigenquad::detail {

struct CellDisk {
  std::vector<int32_t> localNode;  // local vertex -> subdivision node
  std::vector<int32_t> tris;       // 3 local vertices per triangle, in the cell's order
  std::vector<int32_t> loop;       // the boundary loop (local vertices), interior on the left
  std::vector<int32_t> cornerAt;   // positions in `loop` of critical nodes, ascending
  bool disk = false;
};

// `cellTris`: the cell's sub-triangles. `scratch`: one int per sub-triangle, all -1 on entry
// and on return. `arcEdge[3t + i] > 0` when edge (v[i], v[i+1]) of t lies on an arc.
// `isCritical(node)` tells the corners.
template <class IsCritical>
CellDisk buildCellDisk(const std::vector<int32_t>& cellTris, const int32_t* triangles, const int32_t* adjacency,
                       const int32_t* arcEdge, std::vector<int32_t>& scratch, IsCritical&& isCritical) {
  CellDisk d;
  const std::size_t n = cellTris.size();
  for (std::size_t k = 0; k < n; ++k) scratch[cellTris[k]] = static_cast<int32_t>(k);
  UnionFind uf(3 * n);
  std::size_t boundaryHalfEdges = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const int32_t t = cellTris[k];
    for (int i = 0; i < 3; ++i) {
      const int32_t o = adjacency[3 * t + i];
      const int32_t ko = o >= 0 ? scratch[o] : -1;
      if (ko < 0 || arcEdge[3 * t + i] > 0) {
        ++boundaryHalfEdges;
        continue;
      }
      if (o < t) continue;  // glue each interior edge once
      const int32_t a = triangles[3 * t + i], b = triangles[3 * t + (i + 1) % 3];
      for (int j = 0; j < 3; ++j) {
        const int32_t c = triangles[3 * o + j];
        if (c == a) uf.unite(3 * k + i, 3 * static_cast<std::size_t>(ko) + j);
        if (c == b) uf.unite(3 * k + (i + 1) % 3, 3 * static_cast<std::size_t>(ko) + j);
      }
    }
  }
  std::vector<int32_t> local(3 * n, -1);
  d.tris.resize(3 * n);
  for (std::size_t c = 0; c < 3 * n; ++c) {
    const std::size_t r = uf.find(c);
    if (local[r] < 0) {
      local[r] = static_cast<int32_t>(d.localNode.size());
      d.localNode.push_back(triangles[3 * cellTris[c / 3] + c % 3]);
    }
    d.tris[c] = local[r];
  }
  // Boundary half-edges: from local(t, i) to local(t, i + 1).
  std::vector<int32_t> next(d.localNode.size(), -1);
  bool manifold = true;
  for (std::size_t k = 0; k < n; ++k) {
    const int32_t t = cellTris[k];
    for (int i = 0; i < 3; ++i) {
      const int32_t o = adjacency[3 * t + i];
      if (!(o < 0 || scratch[o] < 0 || arcEdge[3 * t + i] > 0)) continue;
      const int32_t from = d.tris[3 * k + i], to = d.tris[3 * k + (i + 1) % 3];
      if (next[from] >= 0) manifold = false;
      next[from] = to;
    }
  }
  for (int32_t t : cellTris) scratch[t] = -1;
  const long edges = static_cast<long>((3 * n + boundaryHalfEdges) / 2);
  const long chi = static_cast<long>(d.localNode.size()) - edges + static_cast<long>(n);
  if (!manifold || chi != 1 || boundaryHalfEdges == 0) return d;
  int32_t start = -1;
  for (std::size_t v = 0; v < next.size() && start < 0; ++v)
    if (next[v] >= 0) start = static_cast<int32_t>(v);
  int32_t v = start;
  do {
    d.loop.push_back(v);
    v = next[v];
  } while (v >= 0 && v != start && d.loop.size() <= boundaryHalfEdges);
  if (v != start || d.loop.size() != boundaryHalfEdges) return d;
  for (std::size_t i = 0; i < d.loop.size(); ++i)
    if (isCritical(d.localNode[d.loop[i]])) d.cornerAt.push_back(static_cast<int32_t>(i));
  d.disk = true;
  return d;
}

}  // namespace eigenquad::detail
