// Input checks of a mesh handed to a quad-mesh operation (relaxation, snapping, fitting): the
// face degree, the counts, the index range, repeated corners and finite positions.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include "eigenquad/mesh.hpp"
#include "eigenquad/result.hpp"

namespace eigenquad::detail {

// Degree, counts, index range, repeated corners and finite positions; `name` starts messages.
inline Status validateMesh(const Mesh& m, const std::string& name, int degree) {
  if (m.degree != degree)
    return Status{ErrorCode::InvalidArgument,
                  name + " must have face degree " + std::to_string(degree) + ", got " + std::to_string(m.degree)};
  if (m.positions.size() % 3 != 0)
    return Status{ErrorCode::InvalidArgument,
                  name + " has " + std::to_string(m.positions.size()) + " coordinates, not a multiple of 3"};
  if (m.indices.size() % static_cast<std::size_t>(degree) != 0)
    return Status{ErrorCode::InvalidArgument, name + " has " + std::to_string(m.indices.size()) +
                                                  " indices, not a multiple of the face degree " + std::to_string(degree)};
  if (m.faceCount() == 0) return Status{ErrorCode::InvalidArgument, name + " has no faces"};
  const std::size_t nv = m.vertexCount();
  if (nv > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
    return Status{ErrorCode::InvalidArgument, name + " has " + std::to_string(nv) + " vertices, more than 32-bit indices allow"};
  for (std::size_t f = 0; f < m.faceCount(); ++f)
    for (int k = 0; k < degree; ++k) {
      const int32_t v = m.corner(f, k);
      if (v < 0 || static_cast<std::size_t>(v) >= nv)
        return Status{ErrorCode::InvalidArgument, name + ": face " + std::to_string(f) + " references vertex " +
                                                      std::to_string(v) + " but the mesh has " + std::to_string(nv) + " vertices"};
      for (int j = 0; j < k; ++j)
        if (m.corner(f, j) == v)
          return Status{ErrorCode::InvalidArgument,
                        name + ": face " + std::to_string(f) + " uses vertex " + std::to_string(v) + " twice"};
    }
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    if (!std::isfinite(m.positions[i]))
      return Status{ErrorCode::InvalidArgument, name + ": vertex " + std::to_string(i / 3) + " has a non-finite coordinate"};
  return Status::success();
}

}  // namespace eigenquad::detail
