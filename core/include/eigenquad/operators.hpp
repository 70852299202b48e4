// eigenquad/operators.hpp: the discrete Laplacian of a triangle mesh and its mass matrix
// (paper Sec. 3.2; Pinkall & Polthier 1993, Meyer et al. 2003).
//
// Sign convention: L is symmetric positive semidefinite, L * 1 = 0:
//   L_ij = -w_ij (i != j, i and j joined by an edge),  L_ii = sum_j w_ij,
//   cotangent weight w_ij = (cot alpha_ij + cot beta_ij) / 2, the angles opposite edge ij.
// M is the lumped (diagonal) barycentric mass matrix: M_ii = (sum of incident triangle
// areas) / 3, so sum_i M_ii = surface area. The eigenproblem of the method is L x = lambda M x.
//
// Kinds:
//   Cotan              the cotangent weights of the mesh as it is (negative on obtuse pairs);
//   IntrinsicDelaunay  cotangent weights after intrinsic edge flips (Fisher et al. 2007, Sharp &
//                      Crane 2020): edges are flipped on their lengths until every edge is
//                      locally Delaunay, so every weight is >= 0; the surface geometry (its
//                      metric) is unchanged, only the intrinsic triangulation. M uses the
//                      intrinsic triangles' areas (the same total area);
//   Plain              the paper's form: cotangent L with M = I (eigenvectors of L alone);
//   Graph              the combinatorial Laplacian: w_ij = 1 for every edge, M = I.
// Cost: O(F) assembly; intrinsic flips take O(F) in practice (each flip a queue pop).
// Preconditions: triangles (degree 3), indices in range; Cotan and IntrinsicDelaunay need a
// manifold, consistently oriented mesh (checked: errors NonManifold / NotOriented), and no
// face of zero area after flipping (error BadFace naming the face). Unreferenced vertices are an
// error (they would make M singular): the message names the first one.
#pragma once

#include <Eigen/Sparse>
#include <cstddef>
#include <string>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

enum class LaplacianKind { Cotan, IntrinsicDelaunay, Plain, Graph };

const char* laplacianName(LaplacianKind kind);  // "cotan", "intrinsic", "plain", "graph"
Result<LaplacianKind> parseLaplacianKind(const std::string& name);

struct Operators {
  LaplacianKind kind = LaplacianKind::Cotan;
  Eigen::SparseMatrix<double> L;  // #V by #V, symmetric PSD, L*1 = 0 (column-major, full storage)
  Eigen::VectorXd mass;           // #V, diagonal of M (all ones for Plain and Graph)
  bool identityMass = false;      // true for Plain and Graph: the problem is L x = lambda x
  double area = 0;                // surface area (sum of triangle areas)
  std::size_t edges = 0;          // undirected edges of the (intrinsic) triangulation
  std::size_t negativeWeightsBefore = 0;  // cotangent weights < 0 on the input triangulation
  std::size_t negativeWeightsAfter = 0;   // ... on the triangulation L was built from
  std::size_t flips = 0;                  // intrinsic edge flips performed
};

struct MeshReport;

// `report`, when the caller has one (analyzeMesh of this mesh, as the Pipeline keeps), saves
// computing it again (~0.05 s at 40k vertices).
Result<Operators> buildOperators(const Mesh& mesh, LaplacianKind kind, const MeshReport* report = nullptr);

// The same from intrinsic data only: triangle corners (#F*3) and the length of every side,
// sideLengths[3f+k] = |corner k -> corner k+1| of face f (both faces of an edge must agree).
// Lets tests use metrics no 3D mesh has, such as the flat torus.
Result<Operators> buildOperatorsFromLengths(const std::vector<int32_t>& triangles, std::size_t vertexCount,
                                            const std::vector<double>& sideLengths, LaplacianKind kind,
                                            const MeshReport* report = nullptr);

}  // namespace eigenquad
