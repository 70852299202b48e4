// eigenquad/generate.hpp: meshes of known topology and geometry, made in code.
//
// Used by tests (analytic checks need exact topology), benchmarks (any size) and the web
// app's built-in samples. All are closed, manifold and consistently oriented (outward
// normals) unless their name says otherwise.
#pragma once

#include "eigenquad/mesh.hpp"

namespace eigenquad {

// Unit sphere: icosahedron subdivided `subdivisions` times, vertices projected to the
// sphere. V = 10*4^s + 2, F = 20*4^s.
Mesh makeIcosphere(int subdivisions);

// Torus with major radius R and minor radius r, a regular nu x nv grid (each quad split in
// two triangles). V = nu*nv, F = 2*nu*nv. Requires nu, nv >= 3.
Mesh makeTorus(int nu, int nv, double majorRadius = 1.0, double minorRadius = 0.4);

// Closed surface of the given genus (>= 0): the boundary of a slab of unit cubes with
// `genus` square holes in a row, each cube face split into `resolution` x `resolution`
// squares (2 triangles each), then smoothed by `smoothingSteps` of Laplacian smoothing.
Mesh makeGenusSurface(int genus, int resolution = 4, int smoothingSteps = 0);

// Open square disk [0,1]^2 in the z = 0 plane, n x n squares (one boundary loop).
Mesh makeGridDisk(int n);

// 1-to-4 midpoint subdivision of a triangle mesh: same surface, 4x the faces
// (V' = V + E). Shared edges get one midpoint, so the result stays conforming.
Mesh subdivideMidpoint(const Mesh& triangles);

// Two meshes side by side (indices of the second shifted), e.g. two components.
Mesh concatenate(const Mesh& a, const Mesh& b, double shiftX = 3.0);

// Two triangles sharing one vertex only (a bow-tie: one non-manifold vertex).
Mesh makeBowTie();

// Three triangles sharing one edge (one non-manifold edge).
Mesh makeFin();

}  // namespace eigenquad
