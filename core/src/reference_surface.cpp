#include "eigenquad/reference_surface.hpp"

#include "detail/reference_index.hpp"
#include "detail/validate_mesh.hpp"

namespace eigenquad {

ReferenceSurface::ReferenceSurface(const Mesh& mesh, std::unique_ptr<const Index> index) : mesh_(&mesh), index_(std::move(index)) {}
ReferenceSurface::~ReferenceSurface() = default;

Result<std::shared_ptr<const ReferenceSurface>> ReferenceSurface::build(const Mesh& mesh) {
  if (Status s = detail::validateMesh(mesh, "the reference mesh", 3); !s) return s.error();
  return std::make_shared<const ReferenceSurface>(mesh, std::make_unique<const Index>(mesh));
}

Result<std::shared_ptr<const ReferenceSurface>> ReferenceSurface::build(std::shared_ptr<const Mesh> mesh) {
  if (!mesh) return Error{ErrorCode::InvalidArgument, "no reference mesh"};
  auto built = build(*mesh);
  if (!built) return built.error();
  auto surface = std::const_pointer_cast<ReferenceSurface>(built.value());
  surface->owner_ = std::move(mesh);
  return std::shared_ptr<const ReferenceSurface>(std::move(surface));
}

}  // namespace eigenquad
