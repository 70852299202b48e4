// eigenquad/mesh_report.hpp: what a mesh is, topologically and geometrically.
//
// analyzeMesh computes, in O(F log F):
//   counts (vertices that faces reference, faces, undirected edges), connected components
//   (faces connected through shared vertices), boundary loops, Euler characteristic and genus
//   per component, non-manifold edges (more than two faces) and vertices (the faces around the
//   vertex form more than one fan: bow-ties), orientation (every interior edge used once in
//   each direction), orientability, degenerate faces (repeated index or zero area) and
//   duplicate faces (same vertex set), unreferenced vertices, bounding box.
// Genus of a component: orientable g = (2 - chi - b) / 2; a non-orientable component reports
// its non-orientable genus 2 - chi - b and orientable = false.
// checkSurface is the one gate the later stages call: it names the first requirement that
// fails (and where), so "closed, manifold, oriented" is checked in one place.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

struct ComponentReport {
  std::size_t vertices = 0;
  std::size_t edges = 0;
  std::size_t faces = 0;
  std::size_t boundaryLoops = 0;
  long eulerCharacteristic = 0;
  long genus = 0;         // orientable genus, or non-orientable genus if !orientable
  bool orientable = true;
  bool manifold = true;
};

struct MeshReport {
  std::size_t vertices = 0;  // vertices referenced by at least one face
  std::size_t faces = 0;
  std::size_t edges = 0;
  std::size_t components = 0;
  std::size_t boundaryLoops = 0;
  std::size_t boundaryEdges = 0;
  long eulerCharacteristic = 0;
  long genus = 0;  // sum over components
  std::vector<ComponentReport> perComponent;

  std::size_t nonManifoldEdges = 0;
  std::size_t nonManifoldVertices = 0;
  std::size_t inconsistentEdges = 0;  // interior edges whose two faces traverse it the same way
  bool oriented = true;               // no inconsistent edge (and no non-manifold edge)
  bool orientable = true;             // a consistent orientation exists
  std::size_t degenerateFaces = 0;    // repeated vertex index or zero area
  std::size_t duplicateFaces = 0;     // faces beyond the first with the same vertex set
  std::size_t unreferencedVertices = 0;
  std::size_t nonFiniteVertices = 0;  // only possible for meshes built in code

  std::array<double, 3> bboxMin{0, 0, 0};
  std::array<double, 3> bboxMax{0, 0, 0};
  double bboxDiagonal = 0;
  double surfaceArea = 0;

  // First few offenders of each kind (indices into the mesh), for messages and the UI.
  std::vector<std::array<int, 2>> nonManifoldEdgeSamples;
  std::vector<int> nonManifoldVertexSamples;
  std::vector<int> degenerateFaceSamples;

  bool closed() const { return boundaryEdges == 0; }
  bool manifold() const { return nonManifoldEdges == 0 && nonManifoldVertices == 0; }
};

// Faces must have indices in range (readers guarantee it); out-of-range indices are an
// InvalidArgument error, not undefined behaviour.
Result<MeshReport> analyzeMesh(const Mesh& mesh);

// The axis-aligned bounding box of the vertices that faces reference, skipping non-finite
// coordinates and out-of-range indices (all zero when no vertex qualifies): the box of
// MeshReport, without the rest of analyzeMesh. O(V + F).
struct BoundingBox {
  std::array<double, 3> min{0, 0, 0};
  std::array<double, 3> max{0, 0, 0};
  double diagonal = 0;
};
BoundingBox boundingBox(const Mesh& mesh);

struct SurfaceRequirements {
  bool closed = true;
  bool manifold = true;
  bool oriented = true;
  bool singleComponent = false;
  bool noDegenerateFaces = false;
};

// Ok, or the first failed requirement with a sentence such as
// "the mesh is not closed: 3 boundary loops (12 boundary edges)".
Status checkSurface(const MeshReport& report, const SurfaceRequirements& requirements);

// Clean-up before remeshing (issue 7): faces with a repeated vertex index (no triangle at all)
// and every later copy of a face (the same vertex set, in any order or orientation: the same
// triangle twice, which makes its edges non-manifold) are removed, the first copy kept. The
// surface is unchanged; vertices keep their indices. `samples` holds some removed faces'
// indices (in the input), ascending.
struct FaceCleanup {
  std::size_t repeatedIndexFaces = 0;
  std::size_t duplicateFaces = 0;
  std::vector<int> samples;
  std::size_t removed() const { return repeatedIndexFaces + duplicateFaces; }
};
Mesh removeRepeatedFaces(const Mesh& mesh, FaceCleanup& cleanup);

// The report as JSON text (keys snake_case, see README), shared by the CLI and the WASM module.
std::string reportToJson(const MeshReport& report, int indent = 2);

}  // namespace eigenquad
