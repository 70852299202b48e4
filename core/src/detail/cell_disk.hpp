// A cell of a base complex, cut open along the arcs: a triangulated disk with local vertices.
// Shared by optimize.cpp (to test a move) and quadrangulate.cpp (to parameterize).
//
// Corners (t, i) of the cell's sub-triangles are glued across every edge that joins two
// triangles of the cell and is not on an arc; a node thus gets one local vertex per wedge
// (two for a node on a slit). The boundary is every half-edge not glued. The cell is a disk
// when every local vertex has at most one outgoing boundary half-edge, the boundary is one
// loop and V - E + F = 1.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "union_find.hpp"

namespace eigenquad::detail {

struct CellDisk {
  std::vector<int32_t> localNode;  // local vertex -> subdivision node
  std::vector<int32_t> tris;       // 3 local vertices per triangle, in the cell's order
  std::vector<int32_t> loop;       // the boundary loop (local vertices), interior on the left
  std::vector<int32_t> cornerAt;   // positions in `loop` of critical nodes, ascending
  bool disk = false;
};

// The Euler characteristic check and the boundary loop of buildCellDisk.
template <class IsCritical>
CellDisk closeCellDisk(CellDisk d, std::vector<int32_t> next, std::size_t n, std::size_t boundaryHalfEdges, bool manifold,
                       IsCritical&& isCritical) {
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

// `cellTris`: the cell's sub-triangles. `scratch`: one int per sub-triangle, all -1 on entry
// and on return. `arcEdge[3t + i] > 0` when edge (v[i], v[i+1]) of t lies on an arc.
// `isCritical(node)` tells the corners.
// `nodeLocal` (optional; one int per node, all -1 on entry and on return) takes a shortcut
// with the same result: where no node has two outgoing boundary half-edges (no slit, no
// pinch), each node the cell touches is one local vertex, numbered in the same order (first
// corner first), and the corners need no union-find (bunny00's cells: 453k sub-triangles).
template <class IsCritical>
CellDisk buildCellDisk(const std::vector<int32_t>& cellTris, const int32_t* triangles, const int32_t* adjacency,
                       const int32_t* arcEdge, std::vector<int32_t>& scratch, IsCritical&& isCritical,
                       std::vector<int32_t>* nodeLocal = nullptr) {
  CellDisk d;
  const std::size_t n = cellTris.size();
  for (std::size_t k = 0; k < n; ++k) scratch[cellTris[k]] = static_cast<int32_t>(k);
  std::size_t boundaryHalfEdges = 0;
  // Half-edge i of t is on the cell's boundary: across it another cell, no triangle, or an arc.
  auto boundary = [&](int32_t t, int i) {
    const int32_t o = adjacency[3 * t + i];
    return o < 0 || scratch[o] < 0 || arcEdge[3 * t + i] > 0;
  };
  if (nodeLocal) {
    // Outgoing boundary half-edges per node (counted in nodeLocal from -1), then reset.
    std::vector<int32_t>& count = *nodeLocal;
    bool single = true;
    for (std::size_t k = 0; k < n; ++k) {
      const int32_t t = cellTris[k];
      for (int i = 0; i < 3; ++i) {
        if (!boundary(t, i)) continue;
        ++boundaryHalfEdges;
        if (++count[triangles[3 * t + i]] > 0) single = false;
      }
    }
    for (std::size_t k = 0; k < n; ++k) {
      const int32_t t = cellTris[k];
      for (int i = 0; i < 3; ++i) count[triangles[3 * t + i]] = -1;
    }
    if (single) {
      std::vector<int32_t>& local = *nodeLocal;
      d.tris.resize(3 * n);
      for (std::size_t c = 0; c < 3 * n; ++c) {
        const int32_t node = triangles[3 * cellTris[c / 3] + c % 3];
        if (local[node] < 0) {
          local[node] = static_cast<int32_t>(d.localNode.size());
          d.localNode.push_back(node);
        }
        d.tris[c] = local[node];
      }
      for (int32_t node : d.localNode) local[node] = -1;
      std::vector<int32_t> next(d.localNode.size(), -1);
      for (std::size_t k = 0; k < n; ++k) {
        const int32_t t = cellTris[k];
        for (int i = 0; i < 3; ++i)
          if (boundary(t, i)) next[d.tris[3 * k + i]] = d.tris[3 * k + (i + 1) % 3];
      }
      for (int32_t t : cellTris) scratch[t] = -1;
      return closeCellDisk(std::move(d), std::move(next), n, boundaryHalfEdges, true, isCritical);
    }
    boundaryHalfEdges = 0;
  }
  UnionFind uf(3 * n);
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
      if (!boundary(t, i)) continue;
      const int32_t from = d.tris[3 * k + i], to = d.tris[3 * k + (i + 1) % 3];
      if (next[from] >= 0) manifold = false;
      next[from] = to;
    }
  }
  for (int32_t t : cellTris) scratch[t] = -1;
  return closeCellDisk(std::move(d), std::move(next), n, boundaryHalfEdges, manifold, isCritical);
}

// Whether a cell is a disk, and its corners in loop order, without building its local
// vertices: the same answer as buildCellDisk(...).disk and the critical nodes of its loop,
// at a fraction of the cost (the optimizer asks it for every tried move). Around a node the
// cell's triangles, glued across non-arc edges, form fans; a closed fan is one local vertex,
// open fans one each, and every open fan has exactly one outgoing boundary half-edge. So
// V = sum over nodes of max(1, outgoing boundary half-edges), E = (3F + B) / 2, and the loop
// is walked by turning around each end node inside the cell to its next boundary half-edge.
// `inCell` (per sub-triangle) is 0 on entry and on return; `nodeCount` (per node) likewise.
struct CellShape {
  bool disk = false;
  std::vector<int32_t> corners;  // critical nodes along the boundary loop (interior on the left)
};

template <class IsCritical>
CellShape traceCell(const std::vector<int32_t>& cellTris, const int32_t* triangles, const int32_t* adjacency, const int32_t* arcEdge,
                    std::vector<char>& inCell, std::vector<int32_t>& nodeCount, IsCritical&& isCritical) {
  CellShape out;
  for (int32_t t : cellTris) inCell[t] = 1;
  auto boundary = [&](int32_t t, int i) {
    const int32_t o = adjacency[3 * t + i];
    return o < 0 || !inCell[o] || arcEdge[3 * t + i] > 0;
  };
  // nodeCount: 1 for a node the cell touches, 2 once it has an outgoing boundary half-edge.
  // V = sum over nodes of max(1, b) = nodes + B - (nodes with b > 0).
  std::size_t boundaryHalfEdges = 0;
  int32_t startT = -1;
  int startI = 0;
  long vertices = 0;
  for (int32_t t : cellTris)
    for (int i = 0; i < 3; ++i) {
      int32_t& c = nodeCount[triangles[3 * t + i]];
      if (c == 0) c = 1, ++vertices;
      if (boundary(t, i)) {
        if (c == 1) c = 2, --vertices;
        ++vertices;
        ++boundaryHalfEdges;
        if (startT < 0) startT = t, startI = i;
      }
    }
  for (int32_t t : cellTris)
    for (int i = 0; i < 3; ++i) nodeCount[triangles[3 * t + i]] = 0;
  const long n = static_cast<long>(cellTris.size());
  const long chi = vertices - static_cast<long>((3 * n + static_cast<long>(boundaryHalfEdges)) / 2) + n;
  bool ok = chi == 1 && boundaryHalfEdges > 0 && (3 * n + static_cast<long>(boundaryHalfEdges)) % 2 == 0;
  if (ok) {
    // Walk the loop from (startT, startI); it must come back after every boundary half-edge.
    int32_t t = startT;
    int i = startI;
    std::size_t walked = 0;
    const std::size_t turnLimit = 3 * cellTris.size() + 3;
    do {
      const int32_t from = triangles[3 * t + i];
      if (isCritical(from)) out.corners.push_back(from);
      ++walked;
      // Turn around v = the half-edge's end, inside the cell, to the next boundary half-edge.
      const int32_t v = triangles[3 * t + (i + 1) % 3];
      int j = (i + 1) % 3;  // edge v -> w of t
      std::size_t turns = 0;
      while (!boundary(t, j) && ++turns <= turnLimit) {
        const int32_t o = adjacency[3 * t + j];
        int k = 0;
        while (k < 3 && triangles[3 * o + (k + 1) % 3] != v) ++k;  // the edge w -> v of o
        if (k == 3) {
          ok = false;
          break;
        }
        t = o;
        j = (k + 1) % 3;
      }
      if (!ok || turns > turnLimit) {
        ok = false;
        break;
      }
      i = j;
    } while ((t != startT || i != startI) && walked <= boundaryHalfEdges);
    ok = ok && t == startT && i == startI && walked == boundaryHalfEdges;
  }
  for (int32_t t : cellTris) inCell[t] = 0;
  out.disk = ok;
  if (!ok) out.corners.clear();
  return out;
}

}  // namespace eigenquad::detail
