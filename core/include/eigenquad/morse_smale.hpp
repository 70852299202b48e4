// eigenquad/morse_smale.hpp: the Morse-Smale complex of a scalar field on a closed triangle
// mesh (paper Sec. 3.1, 4.2; Edelsbrunner et al. 2003, Bremer et al. 2004).
//
// Method. Vertices are ordered by (value, index): simulation of simplicity, so ties are
// broken by vertex index and every result is deterministic. A discrete gradient is built by
// ProcessLowerStars (Robins, Wood & Sheppard 2011): in the lower star of each vertex,
// cells are paired greedily in filtration order. Its critical cells are exactly the PL
// critical points: a vertex whose link is all above is a minimum (a critical vertex); all
// below, a maximum (a critical triangle in its lower star); a link whose sign changes 2m
// times holds m-1 simple saddles (critical edges in its lower star): the multi-saddle split
// of Sec. 3.1. So #min - #saddles + #max = chi holds exactly.
// Separatrices are gradient paths, which merge but never split: from each saddle edge two
// descending paths along mesh edges (vertex -> paired edge -> lower vertex) to minima, and
// two ascending paths across the dual (triangle -> paired edge -> next triangle) to maxima.
// Descending paths use edges paired with vertices, ascending ones cross edges paired with
// triangles, so paths of opposite direction never cross (they meet only at saddles).
// Geometry lives on the barycentric subdivision of the mesh (vertices: mesh vertices, edge
// midpoints, triangle centres; 6 sub-triangles per triangle) where every arc is an edge path
// and the cells are sets of sub-triangles: minima sit at vertices, saddles at the midpoints
// of their edges, maxima at the centres of their triangles.
//
// Checks run on every extraction (a failure is ErrorCode::Internal naming the check):
// Morse relation, 4 arcs per saddle ending at extrema of the right kind, cells = 2 x saddles,
// every sub-triangle in exactly one cell, every cell a disk (connected, Euler characteristic
// 1, not pinched at any node) with a minimum, a maximum and one or two saddles whose arcs
// reach them, cells meeting only along arcs, and arcs of opposite direction sharing no node
// but a saddle. Arcs of one direction may merge. An extremum reached by a single arc lies
// inside one cell: that arc is a slit with the same cell on both sides (paper Fig. 6b).
// Preconditions: a closed, manifold, consistently oriented triangle mesh, one component, one
// finite value per vertex, not constant. Cost: O(F log F).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

enum class CriticalType : int8_t { Minimum = 0, Saddle = 1, Maximum = 2 };

const char* criticalTypeName(CriticalType t);  // "min", "saddle", "max"

struct CriticalPoint {
  CriticalType type;
  int32_t vertex;   // the mesh vertex whose lower star holds the critical cell
  int32_t cell;     // the critical cell: vertex (min), edge (saddle), triangle (max) index
  int32_t node;     // its vertex in the barycentric subdivision
  double value;     // field value at `vertex`
};

enum class ArcKind : int8_t { Descending = 0, Ascending = 1 };  // saddle -> min, saddle -> max

struct Arc {
  ArcKind kind;
  int32_t saddle;               // index into MorseSmaleComplex::criticalPoints
  int32_t extremum;             // index into MorseSmaleComplex::criticalPoints
  std::vector<int32_t> nodes;   // subdivision vertices from the saddle to the extremum
  // Descending arcs also list their mesh vertices (saddle edge's endpoint ... minimum).
  std::vector<int32_t> vertices;
};

struct Cell {
  int32_t minimum, maximum;     // critical point indices
  int32_t saddles[2];           // the two saddles (equal for a strangulated cell)
  int32_t triangles = 0;        // sub-triangles in the cell
};

// The barycentric subdivision the complex lives on.
struct Subdivision {
  // Node n: mesh vertex n (n < V), midpoint of edge n - V (n < V + E), centre of triangle
  // n - V - E. Sub-triangle 6f + 2k + s lies in triangle f at its corner k, on the side s of
  // the edge from corner k to corner k+1 (s = 0 next to corner k, s = 1 next to corner k+1).
  std::vector<double> positions;     // #nodes * 3
  std::vector<int32_t> triangles;    // 6F * 3, oriented like the mesh
  std::vector<int32_t> edgeVertices; // E * 2: the mesh edges, lower index first
  std::vector<int32_t> faceEdges;    // F * 3: the edge of side k of face f
  std::vector<int32_t> sideTwin;     // F * 3: side k of face f is side sideTwin % 3 of face sideTwin / 3
  int32_t vertexCount = 0, edgeCount = 0, faceCount = 0;

  // The sub-triangle across side `side` (0: the half mesh edge, 1: the half dual edge to the
  // centre, 2: the spoke from the mesh vertex to the centre) of sub-triangle `sub`.
  int32_t neighbour(int32_t sub, int side) const;
};

struct MorseSmaleComplex {
  std::vector<CriticalPoint> criticalPoints;  // minima, then saddles, then maxima (each by vertex order)
  std::vector<Arc> arcs;                      // 4 per saddle: descending 0, 1, ascending 0, 1
  std::vector<Cell> cells;
  std::vector<int32_t> cellOfTriangle;        // per sub-triangle (-1 everywhere when there is no saddle)
  Subdivision subdivision;
  int minima = 0, saddles = 0, maxima = 0;
  int eulerCharacteristic = 0;
  double valueMin = 0, valueMax = 0;
  bool preparedTopology = false;              // extracted with a prepared topology (prepareTopology), not its own
};

// The mesh's edges and sides as the extraction numbers them (opaque, immutable): a function of
// the mesh alone, which the Pipeline prepares once for every field of it (bunny00: 9 of the
// extraction's 35 ms). The same errors as the extraction for a mesh that is not a closed,
// oriented triangle surface of one component.
struct MeshTopology;
Result<std::shared_ptr<const MeshTopology>> prepareTopology(const Mesh& mesh);

// The complex of `field` (one value per vertex) on `mesh`. `topology` (may be null): prepared
// from this mesh; one of another mesh (its counts or the edges of a face differ) is not used,
// the topology is built here as without one. The result is the same either way.
Result<MorseSmaleComplex> extractMorseSmaleComplex(const Mesh& mesh, const std::vector<double>& field,
                                                   const MeshTopology* topology = nullptr);

// The subdivision alone: a function of the mesh, the same as every complex of it has (the
// optimizer's work mesh is built from it once per mesh, see prepareWorkMesh); `topology` as
// for the extraction. The same errors as the extraction for a mesh that is not a closed,
// oriented triangle surface.
Result<Subdivision> subdivideMesh(const Mesh& mesh, const MeshTopology* topology = nullptr);

// Re-runs the structural checks listed above (used by tests and by later stages).
Status validateComplex(const MorseSmaleComplex& complex);

}  // namespace eigenquad
