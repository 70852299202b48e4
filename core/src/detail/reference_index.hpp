// ReferenceSurface's prepared queries (eigenquad/reference_surface.hpp).
#pragma once

#include "detail/triangle_grid.hpp"
#include "eigenquad/reference_surface.hpp"

namespace eigenquad {

struct ReferenceSurface::Index {
  explicit Index(const Mesh& mesh) : grid(detail::trianglesOf(mesh)), walk(grid.triangles(), mesh.indices) {}
  // walk refers to grid's triangles: a copy or move would refer to the original's.
  Index(const Index&) = delete;
  Index& operator=(const Index&) = delete;
  detail::TriangleGrid grid;  // the mesh's faces, in face order
  detail::SurfaceWalk walk;   // over grid's triangles
};

}  // namespace eigenquad
