// eigenquad/reference_surface.hpp: a triangle mesh prepared once for the closest-point queries
// of the stages that work against the input after the quad mesh exists (relaxation, feature
// snapping, diagonal alignment; quad_ops.hpp): its triangles in a uniform grid and their
// adjacency for local descents. Building it costs about what one of those stages spent on it
// before (bunny00, 75k triangles: ~13 ms); a snapping run relaxes and aligns once per round, a
// remesh relaxes and aligns once, the web app again at every change of d or the relaxation.
// Immutable, so threads may share one (each query brings its own scratch). It refers to the
// mesh it was built from, which must outlive it unless it was built from a shared_ptr.
#pragma once

#include <memory>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad {

class ReferenceSurface {
 public:
  // Checks `mesh` as the stages do (triangles, finite coordinates, indices in range, at least
  // one face): InvalidArgument naming "the reference mesh" otherwise.
  static Result<std::shared_ptr<const ReferenceSurface>> build(const Mesh& mesh);
  // The same, keeping the mesh alive with the surface.
  static Result<std::shared_ptr<const ReferenceSurface>> build(std::shared_ptr<const Mesh> mesh);

  const Mesh& mesh() const { return *mesh_; }
  struct Index;  // the grid and the walk (core/src/detail/reference_index.hpp)
  const Index& index() const { return *index_; }

  ReferenceSurface(const Mesh& mesh, std::unique_ptr<const Index> index);
  ~ReferenceSurface();
  ReferenceSurface(const ReferenceSurface&) = delete;
  ReferenceSurface& operator=(const ReferenceSurface&) = delete;

 private:
  // Both build()s: checks `mesh`, builds the index; `owner` (may be null) keeps it alive.
  static Result<std::shared_ptr<const ReferenceSurface>> make(const Mesh& mesh, std::shared_ptr<const Mesh> owner);
  const Mesh* mesh_;
  std::shared_ptr<const Mesh> owner_;  // set by build(shared_ptr)
  std::unique_ptr<const Index> index_;
};

}  // namespace eigenquad
