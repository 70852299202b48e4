// ReferenceSurface's prepared queries (eigenquad/reference_surface.hpp).
#pragma once

#include "detail/triangle_grid.hpp"
#include "eigenquad/reference_surface.hpp"

namespace eigenquad {

struct ReferenceSurface::Index {
  explicit Index(const Mesh& mesh) : grid(detail::trianglesOf(mesh)), walk(grid.triangles(), mesh.indices) {}
  detail::TriangleGrid grid;  // the mesh's faces, in face order
  detail::SurfaceWalk walk;   // over grid's triangles
};

}  // namespace eigenquad
