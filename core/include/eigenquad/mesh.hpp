// eigenquad/mesh.hpp: the flat, indexed surface mesh every stage reads.
//
// Layout (like manifold's MeshGL): plain arrays, no pointers, cheap to copy across the
// WASM boundary.
//   positions  #V*3 doubles, vertex i at positions[3i .. 3i+2]
//   indices    #F*degree vertex indices, face f at indices[degree*f ...], counter-clockwise
//              seen from outside (right-hand rule gives the outward normal)
//   degree     3 for triangle meshes, 4 for quad meshes (every face has the same degree)
// A Mesh is a value: stages take it by const reference and never modify it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace eigenquad {

struct Mesh {
  std::vector<double> positions;
  std::vector<int32_t> indices;
  int degree = 3;

  std::size_t vertexCount() const { return positions.size() / 3; }
  std::size_t faceCount() const { return degree > 0 ? indices.size() / static_cast<std::size_t>(degree) : 0; }
  std::array<double, 3> position(std::size_t v) const {
    return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
  }
  int32_t corner(std::size_t face, int k) const { return indices[static_cast<std::size_t>(degree) * face + k]; }
};

}  // namespace eigenquad
