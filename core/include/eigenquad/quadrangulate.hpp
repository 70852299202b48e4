// eigenquad/quadrangulate.hpp: the base complex's cells onto the unit square, and a d x d
// grid per cell back onto the surface: a conforming, pure-quad, semi-regular mesh (Sec. 6).
//
// Parameterization. Each cell, cut open along the arcs (a disk, see optimize.hpp), is mapped
// to [0,1]^2 with its corners min -> (0,0), saddleA -> (1,0), max -> (1,1), saddleB -> (0,1)
// (the counter-clockwise order on the surface, so the map keeps the orientation). Boundary
// nodes go to the square's sides by arc length along each side; interior nodes by symmetrized
// mean value weights s_ij = (w_ij + w_ji) / 2, with Floater's w_ij = (tan(a/2) + tan(b/2)) /
// |x_j - x_i| (Floater 2003; a, b the angles at i beside edge ij). The weights are positive,
// so every interior node is a convex combination of its neighbours and with the convex
// boundary the map is one-to-one (Floater's theorem); being symmetric, one sparse Cholesky
// (LDLT) per cell solves it: 4x faster than the LU of the plain mean value system on bunny00,
// with the same quality after relaxation (README, Numbers).
//
// Resampling. Grid point (i/d, j/d) of a cell: its 4 corners are the critical points, points
// on the sides are the arc's own samples at arc-length fractions k/d from the saddle (one
// vertex per shared point: both cells of an arc use the same vertices, so the mesh is
// conforming with no T-junction or crack), interior points are located in the parameterized
// triangles (a bucket grid) and interpolated barycentrically from the subdivision's 3D
// positions. Quads (i,j) (i+1,j) (i+1,j+1) (i,j+1) are counter-clockwise in the square, so
// faces keep the input's orientation. Extraordinary vertices lie only at extrema (valence =
// arcs ending there); saddles and arc points have valence 4 — except around an extremum
// reached by 2 arcs: such a vertex (valence 2, a "doublet") is removed and its two quads
// (M, a, q, b), (M, b, q', a) merged into (a, q, b, q'), so a and b (the first grid points on
// its two arcs) get valence 3; repeated while any vertex has valence 2. No vertex of the
// output has valence 2.
// Cost: parameterization O(S^1.5) for S sub-triangles (sparse LDLT per cell), resampling
// O(cells * d^2) plus the bucket grids.
#pragma once

#include <cstdint>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/optimize.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

struct CellPatch {
  std::vector<int32_t> nodes;      // local vertex -> subdivision node (a node on a slit appears twice)
  std::vector<int32_t> triangles;  // local vertex indices, 3 per triangle: the cell's sub-triangles, with
                                   // mesh faces far from the arcs merged (parameterizeCells)
  std::vector<double> uv;          // 2 per local vertex, in [0,1]^2
};

struct CellParameterization {
  std::vector<CellPatch> patches;  // one per OptimizedComplex::cells entry
};

Result<CellParameterization> parameterizeCells(const OptimizedComplex& base);

enum class QuadVertexKind : int8_t { Interior = 0, Arc = 1, Saddle = 2, Minimum = 3, Maximum = 4 };

struct QuadMesh {
  Mesh mesh;                              // degree 4
  int d = 0;                              // grid resolution per cell
  std::vector<QuadVertexKind> vertexKind; // per vertex
  std::vector<int32_t> faceCell;          // per quad: the base cell it came from
  std::vector<int32_t> criticalVertex;    // per base critical point: its vertex (-1 if collapsed)
  // Per vertex: a face of the input mesh the vertex lies on or next to (that of a subdivision
  // node of the triangle or arc segment it was placed on), -1 if none is known: where the
  // relaxation's first projection of the vertex starts its local search (RelaxOptions::startFaces).
  std::vector<int32_t> faceHint;
  int collapsedDoublets = 0;              // vertices of valence 2 removed (see below)
};

// Errors: InvalidArgument unless 1 <= d <= 256 and the quads stay under 50 million;
// Internal when a grid point cannot be located (a failed self-check).
Result<QuadMesh> resampleCells(const OptimizedComplex& base, const CellParameterization& param, int d);

}  // namespace eigenquad
