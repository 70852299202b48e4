// The real meshes of ../shared/meshes (CGAL's data set): read and report, checked against
// the table in shared/README.md. Skipped where the folder is absent (a user's machine).
#include <gtest/gtest.h>

#include <filesystem>

#include "eigenquad/mesh_io.hpp"
#include "eigenquad/mesh_report.hpp"

using namespace eigenquad;

namespace {

struct Expected {
  const char* file;
  std::size_t vertices;
  long genus;
  std::size_t boundaryLoops;
  std::size_t components;
};

// From shared/README.md.
const Expected kMeshes[] = {
    {"cow.off", 2904, 0, 0, 1},     {"knot1.off", 3200, 1, 0, 1},    {"eight.off", 315, 2, 0, 1},
    {"elephant.off", 2775, 3, 0, 1}, {"bunny00.off", 37706, 0, 0, 1}, {"fandisk.off", 6475, 0, 0, 1},
    {"sphere966.off", 926, 0, 0, 1}, {"3torus.off", 19, 3, 0, 1},     {"mushroom.off", 2337, 0, 1, 1},
    {"holes.off", 4291, 0, 7, 1},    {"bones.off", 2154, 0, 0, 26},
};

// Printed by gtest in test names and failures.
void PrintTo(const Expected& e, std::ostream* os) { *os << e.file; }

class SharedMesh : public ::testing::TestWithParam<Expected> {};

}  // namespace

TEST_P(SharedMesh, ReportMatchesTheTable) {
  const Expected& e = GetParam();
  const std::string path = std::string(EQ_SHARED_MESHES) + "/" + e.file;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
  auto read = readMeshFile(path);
  ASSERT_TRUE(read.ok()) << read.error().message;
  auto r = analyzeMesh(read->mesh);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->vertices, e.vertices);
  EXPECT_EQ(r->genus, e.genus);
  EXPECT_EQ(r->boundaryLoops, e.boundaryLoops);
  EXPECT_EQ(r->components, e.components);
  EXPECT_TRUE(r->manifold());
  EXPECT_TRUE(r->oriented);
}

INSTANTIATE_TEST_SUITE_P(Cgal, SharedMesh, ::testing::ValuesIn(kMeshes), [](const auto& info) {
  std::string name = info.param.file;
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return name;
});
