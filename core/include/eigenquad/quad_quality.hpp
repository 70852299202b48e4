// eigenquad/quad_quality.hpp: how good a quad mesh is, as numbers a test or a UI can read.
//
// measureQuadMesh computes, for a mesh of degree 4 (the output of the quadrangulation):
//   topology      faces, closed, manifold, oriented, genus, boundary loops, Euler
//                 characteristic (from analyzeMesh)
//   valence       histogram valence -> vertex count over vertices referenced by faces, where the
//                 valence of a vertex is its number of distinct incident edges;
//                 irregular vertices: an interior vertex is irregular when its valence != 4; a
//                 boundary vertex (one on an edge used by exactly one face) is irregular when its
//                 valence != 3, so the corners of a square grid (valence 2) are irregular and the
//                 vertices along its sides (valence 3) are not; valence2Vertices counts every
//                 vertex of valence 2 (boundary corners and interior "doublet" vertices alike)
//   angles        the 4 corner angles of every quad, each between its two edges in 3D, in
//                 degrees: mean |theta - 90|, min, max
//   scaled Jacobian  per corner (e_next x e_prev) . n / (|e_next| |e_prev|), where n is the unit
//                 principal-axes normal X1 x X2 (X1 = p1 - p0 + p2 - p3, X2 = p3 - p0 + p2 - p1,
//                 as in Verdict): sin(theta) signed by orientation, 1 for a rectangle, negative
//                 at a reflex (non-convex) or inverted corner; -1 for a quad whose axes are
//                 (nearly) parallel (a bowtie, a degenerate quad) or a corner with a zero-length
//                 edge; min over all corners and the fraction of quads
//                 whose smallest corner value is below 0.3 (the usual "bad element" threshold)
//   edge lengths  edgeLengthVariation = population stddev / mean over the distinct edges
//   distances     when `reference` (a triangle mesh) is given, the two-sided Hausdorff and RMS
//                 distances between the two surfaces as fractions of the reference's bounding-box
//                 diagonal, the quad mesh's surface being its quads split into 2 triangles along
//                 their 0-2 diagonals. Each one-sided maximum is over every point of one surface
//                 (not only its vertices) to the other, exact to within 1e-4 of the diagonal: a
//                 branch and bound that splits a triangle only where its corners' distances do
//                 not already bound its interior (the distance is 1-Lipschitz, and its distance
//                 to any one triangle of the other surface is convex), measuring the midpoints;
//                 on surfaces that nearly coincide a budget of 4 queries per vertex + 100 000
//                 (at most a million) may end it first, leaving the largest distance measured.
//                 Distances to a surface are exact point-triangle distances, the nearest
//                 triangle found through a uniform grid holding each triangle in the cells its
//                 bounding box overlaps. hausdorff = max of the two one-sided maxima (also
//                 reported on their own: input_to_output_max, output_to_input_max); rms = max of
//                 the two one-sided RMS distances, each over its surface's area (a
//                 triangle by its corners, a quad by its corners, 1/12 each, and the middle of
//                 its 0-2 diagonal, 2/3).
// A triangle mesh (degree 3) is not an error: pureQuad = false, topology, valence (with the quad
// rule above), edge lengths and distances are reported, the quad-only angle and scaled-Jacobian
// fields are empty (null in JSON).
//
// Complexity: O(F log F) for topology and edges, O(F) for angles; distances O((S + T) * k) with
// S the vertices and measured midpoints (at most 4 V + 100 000 a side), T triangles and k the
// triangles in the grid cells around a sample (a handful for samples near the surface): 32k
// quads against 30k triangles takes about 0.2 s. The grid is
// tuned for what this measures, two surfaces close to each other; a sample many cells away
// from the other surface visits every cell within its distance (a reference displaced by a
// few bounding-box diagonals takes seconds at that size, not minutes).
// Preconditions (else InvalidArgument with a sentence): degree 3 or 4, at least one face, indices
// in range, finite positions; the reference, when given, has degree 3, at least one face, indices
// in range, finite positions and a non-zero bounding box.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>

#include "eigenquad/mesh.hpp"
#include "eigenquad/reference_surface.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

struct QuadQuality {
  std::size_t faces = 0;
  bool pureQuad = false;  // degree 4
  bool closed = false;
  bool manifold = false;
  bool oriented = false;
  long genus = 0;
  std::size_t boundaryLoops = 0;
  long eulerCharacteristic = 0;

  std::map<int, std::size_t> valenceHistogram;  // valence -> number of vertices
  std::size_t irregularVertices = 0;            // see the boundary rule above
  std::size_t valence2Vertices = 0;
  std::size_t boundaryVertices = 0;

  // Quad-only (empty for a triangle mesh).
  std::optional<double> angleMeanDeviationDeg;  // mean |theta - 90| over all corners
  std::optional<double> angleMinDeg;
  std::optional<double> angleMaxDeg;
  std::optional<double> scaledJacobianMin;
  std::optional<double> scaledJacobianBelow03;  // fraction of quads whose min corner SJ < 0.3

  double edgeLengthVariation = 0;  // stddev / mean of distinct edge lengths

  // Only with a reference mesh; fractions of the reference's bounding-box diagonal.
  std::optional<double> hausdorff;
  std::optional<double> rms;
  std::optional<double> inputToOutputMax;   // the one-sided maxima: the reference's surface -> quads
  std::optional<double> outputToInputMax;   // the quads' surface -> reference
};

// See the header comment. `reference` may be null (no distances). The two one-sided distances
// are measured at once on two threads where the machine has two cores (the same figures).
Result<QuadQuality> measureQuadMesh(const Mesh& quads, const Mesh* reference = nullptr);
// The same against a prepared reference (its closest-point grid is not built again).
Result<QuadQuality> measureQuadMesh(const Mesh& quads, const ReferenceSurface& reference);

// QuadQuality::angleMeanDeviationDeg alone (the same sum in the same order, so the same bits),
// without the rest of the report: for showing what a stage changed. NaN unless degree 4 with
// faces; indices must be in range (measureQuadMesh checks them).
double meanAngleDeviationDeg(const Mesh& quads);

// Keys: faces, pure_quad, closed, manifold, oriented, genus, boundary_loops,
// euler_characteristic, valence_histogram ({"3": n, ...}),
// irregular_vertices, valence2_vertices, angle_mean_deviation_deg, angle_min_deg, angle_max_deg,
// scaled_jacobian_min, scaled_jacobian_below_0_3, edge_length_variation, hausdorff, rms,
// input_to_output_max, output_to_input_max
// (absent values are null).
std::string qualityToJson(const QuadQuality& quality, int indent = 2);

}  // namespace eigenquad
