// The faces around each vertex of a mesh, as CSR: the faces of vertex v are
// faces[start[v] .. start[v + 1]), in increasing face order (a face once per corner that is v).
// Shared by the relaxation and feature snapping (quad_ops.cpp) and the reopening (boundary.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "eigenquad/mesh.hpp"

namespace eigenquad::detail {

struct VertexFaces {
  std::vector<uint32_t> start;  // vertexCount + 1
  std::vector<uint32_t> faces;  // one per corner
};

inline VertexFaces vertexFaces(const Mesh& m) {
  const std::size_t nv = m.vertexCount(), corners = m.indices.size();
  const auto degree = static_cast<std::size_t>(m.degree);
  VertexFaces out;
  out.start.assign(nv + 1, 0);
  for (int32_t v : m.indices) ++out.start[static_cast<std::size_t>(v) + 1];
  for (std::size_t v = 0; v < nv; ++v) out.start[v + 1] += out.start[v];
  out.faces.resize(corners);
  std::vector<uint32_t> fill(out.start.begin(), out.start.end() - 1);
  for (std::size_t c = 0; c < corners; ++c) out.faces[fill[static_cast<std::size_t>(m.indices[c])]++] = static_cast<uint32_t>(c / degree);
  return out;
}

}  // namespace eigenquad::detail
