#include "eigenquad/reference_surface.hpp"

#include "detail/reference_index.hpp"
#include "detail/validate_mesh.hpp"

namespace eigenquad {

ReferenceSurface::ReferenceSurface(const Mesh& mesh, std::unique_ptr<const Index> index) : mesh_(&mesh), index_(std::move(index)) {}
ReferenceSurface::~ReferenceSurface() = default;

Result<std::shared_ptr<const ReferenceSurface>> ReferenceSurface::build(const Mesh& mesh) { return make(mesh, nullptr); }

Result<std::shared_ptr<const ReferenceSurface>> ReferenceSurface::build(std::shared_ptr<const Mesh> mesh) {
  if (!mesh) return Error{ErrorCode::InvalidArgument, "no reference mesh"};
  const Mesh& m = *mesh;
  return make(m, std::move(mesh));
}

Result<std::shared_ptr<const ReferenceSurface>> ReferenceSurface::make(const Mesh& mesh, std::shared_ptr<const Mesh> owner) {
  if (Status s = detail::validateMesh(mesh, "the reference mesh", 3); !s) return s.error();
  auto surface = std::make_shared<ReferenceSurface>(mesh, std::make_unique<const Index>(mesh));
  surface->owner_ = std::move(owner);  // not yet const: it becomes so below
  return std::shared_ptr<const ReferenceSurface>(std::move(surface));
}

}  // namespace eigenquad
