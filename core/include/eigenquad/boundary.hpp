// eigenquad/boundary.hpp: open surfaces (issue 7). The Morse-Smale complex of an eigenfield is
// a quadrangulation of a *closed* surface (paper Sec. 3.1); a surface with holes is brought to
// that case and back, with every boundary loop kept as a boundary:
//
// 1. capBoundaries closes every boundary loop with a cap: concentric rings shrunk towards the
//    loop's centroid, about one loop edge apart, each with as many vertices as keeps its edges
//    about one loop edge long, zipped into triangles, a fan at the centre; lifted into a dome
//    of height r / 2 (r the loop's mean radius) along the loop's normal, on the side away from
//    the surface near the loop (a flat cap on a flat surface would put two sheets in one place
//    and make "which sheet is this point on" meaningless). The capped mesh is a
//    closed surface of genus g (a sphere with b holes becomes a sphere), consistently oriented
//    with the input, whose cotangent Laplacian is well defined (every cap triangle has a
//    positive area). The input's vertices and faces come first and keep their indices.
// 2. The closed capped surface is quadrangulated by the spectral method (remesh.hpp).
// 3. reopenBoundaries removes the quads that cover a cap: every quad with a vertex whose
//    closest point on the capped mesh lies on a cap, grown (through quads sharing a vertex)
//    by those with a vertex within 0.5 h of the loop (h the mean quad edge), so no kept
//    vertex is closer than half a quad to the boundary. The kept region is then made a
//    surface with one boundary loop per hole: a vertex where the kept quads meet in two fans
//    (a pinch) loses its kept quads, kept pieces cut off from the largest one are removed,
//    until neither remains. Each removed region must be a disk (Euler characteristic 1, one
//    boundary loop) holding one cap only; otherwise the error names the loops (two holes
//    closer than a quad, or a hole around a handle thinner than a quad).
//    The gap between each kept loop (k_0 .. k_{N-1}, the kept quads on its left) and its hole's
//    input loop (the input's faces on the left too: the same sense of rotation) is closed by
//    one ring of N quads (k_{i+1}, k_i, b_i, b_{i+1}), where b_i is the point of the input loop
//    at arc-length fraction u_i: the mean of the closest point of k_i (made non-decreasing by
//    pool-adjacent-violators) and o + s_i, s_i the kept loop's own arc-length fraction at k_i
//    and o fitted to the closest points (when those do not wind once around the loop: the o
//    that minimizes sum |k_i - b_i|^2, searched on 8 max(N, m) values). The b_i nearest to each
//    corner of the input loop (boundaryCorners at the ring's spacing) is moved onto it. So every new
//    boundary vertex lies on the input's boundary polyline, in order; its
//    valence is 3 (two ring quads: a regular boundary vertex); the output has exactly the
//    input's boundary loops, none closed, none added. A later relaxation against the open
//    input (boundary vertices fixed) evens out the ring.
// Cost: O(m^2 / h) per cap of m loop vertices; reopening O(V k) for the closest points (a
// triangle grid), O(N max(N, m)) per loop for the offset.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

// The boundary loops of a triangle mesh, each in the direction of its faces' half-edges (the
// surface on the left), starting at its smallest vertex index, loops ordered by that vertex.
// Errors: NonManifold when a boundary vertex starts two boundary edges (naming it).
Result<std::vector<std::vector<int32_t>>> boundaryLoops(const Mesh& triangles);

// The corners of a closed polyline: vertices where it turns by more than kCornerDegrees both
// between its neighbouring vertices and between the points `scale` before and after it along
// the polyline (so a zigzag finer than `scale`, as on a boundary cut out of a triangle mesh,
// has no corners at that scale, while a square's corners are corners at every scale).
constexpr double kCornerDegrees = 40;
std::vector<std::array<double, 3>> boundaryCorners(const std::vector<std::array<double, 3>>& loop, double scale);

struct CappedMesh {
  Mesh mesh;                               // closed; the input's vertices and faces first
  std::size_t inputVertices = 0, inputFaces = 0;
  std::vector<int32_t> faceLoop;           // per face of `mesh`: -1 an input face, else its cap's loop
  std::vector<std::vector<int32_t>> loops; // the input's boundary loops (as boundaryLoops)
};

// Errors: InvalidArgument for a mesh that is not a triangle mesh or has no face; NonManifold
// as boundaryLoops; a mesh without boundary is returned unchanged (no loops).
Result<CappedMesh> capBoundaries(const Mesh& open);

struct ReopenStats {
  std::size_t loops = 0;
  std::size_t removedQuads = 0;   // cap quads and the band around them
  std::size_t ringQuads = 0;      // quads added between the kept loops and the input loops
  std::size_t repairRounds = 0;   // rounds of pinch / island removal
};

// `quads`: a closed quad mesh of capped.mesh (same orientation). The result has one boundary
// loop per input loop, all its new boundary vertices on the input's boundary polylines.
// Errors: InvalidArgument (not a degree-4 mesh, no loops); Unsupported naming the loops when
// a removed region is not a disk with one cap (see above), or nothing is left.
Result<Mesh> reopenBoundaries(const Mesh& quads, const CappedMesh& capped, ReopenStats* stats = nullptr);

}  // namespace eigenquad
