// The pipeline recomputes a stage only when its parameters or an upstream result change.
#include <gtest/gtest.h>

#include "eigenquad/generate.hpp"
#include "eigenquad/pipeline.hpp"

using namespace eigenquad;

namespace {

std::vector<std::string> stages(const Pipeline& p) {
  std::vector<std::string> out;
  for (const auto& e : p.log()) out.push_back(e.stage);
  return out;
}

}  // namespace

TEST(Pipeline, CachesEachStageByItsParameters) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeTorus(30, 15)).ok());
  EigenParams params;
  params.k = 10;
  auto a = p.eigenbasis(params);
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = p.eigenbasis(params);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a.value().get(), b.value().get());  // the same immutable result
  EXPECT_EQ(stages(p), (std::vector<std::string>{"mesh", "operators", "eigenbasis"}));

  params.k = 12;  // new solve, same operators
  ASSERT_TRUE(p.eigenbasis(params).ok());
  EXPECT_EQ(stages(p), (std::vector<std::string>{"mesh", "operators", "eigenbasis", "eigenbasis"}));

  params.laplacian = LaplacianKind::IntrinsicDelaunay;  // new operators and solve
  ASSERT_TRUE(p.eigenbasis(params).ok());
  EXPECT_EQ(p.log().size(), 6u);
  EXPECT_EQ(a.value()->count(), 10);  // an earlier result is untouched

  ASSERT_TRUE(p.setMesh(makeIcosphere(2)).ok());  // new mesh: everything stale
  p.clearLog();
  ASSERT_TRUE(p.eigenbasis(params).ok());
  EXPECT_EQ(stages(p), (std::vector<std::string>{"operators", "eigenbasis"}));
}

TEST(Pipeline, FailuresCacheNothing) {
  Pipeline p;
  EXPECT_FALSE(p.eigenbasis({}).ok());  // no mesh
  ASSERT_TRUE(p.setMesh(makeIcosphere(3)).ok());
  EigenParams params;
  params.k = 30;
  int calls = 0;
  auto cancelled = p.eigenbasis(params, [&](const SolverProgress&) { return ++calls < 2; });
  ASSERT_FALSE(cancelled.ok());
  EXPECT_EQ(cancelled.error().code, ErrorCode::Cancelled);
  auto ok = p.eigenbasis(params);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok.value()->count(), 30);
}

TEST(Pipeline, NewThresholdsReuseTheComplex) {
  Pipeline p;
  ASSERT_TRUE(p.setMesh(makeGenusSurface(2, 6, 3)).ok());
  EigenParams params;
  params.k = 16;
  auto c = p.complex(params, 15);
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_NE(p.hierarchy(), nullptr);
  const std::size_t steps = p.hierarchy()->cancellations.size();
  p.clearLog();
  for (std::size_t s = 0; s <= steps; ++s) {
    auto level = p.level(s);
    ASSERT_TRUE(level.ok()) << level.error().message;
    EXPECT_TRUE(validateSimplified(*level, *c.value()).ok());
  }
  for (const auto& e : p.log()) EXPECT_EQ(e.stage, "level");  // no eigensolve, no extraction
  auto again = p.complex(params, 15);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().get(), c.value().get());
  auto missing = p.complex(params, 40);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("0..15"), std::string::npos) << missing.error().message;
}
