// Tests of mesh finalization (engine/mesh/src/triangle_mesh.cpp) on tiny hand-made meshes whose
// answers can be worked out on paper; each test says how.
#include <cmath>
#include <numeric>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include "coab/mesh/triangle_mesh.h"

namespace coab::mesh {
namespace {

RawMesh makeRaw(std::vector<glm::vec3> positions, std::vector<glm::uvec3> triangles) {
  RawMesh raw;
  raw.positions = std::move(positions);
  raw.triangles = std::move(triangles);
  return raw;
}

TEST(MixedVoronoi, RightTriangle) {
  // Right isosceles triangle with legs 1: the right angle is not obtuse, so the Voronoi formula
  // applies. At the right-angle corner: (|e|^2 cot 45 + |e|^2 cot 45) / 8 = (1 + 1) / 8 = 1/4.
  // At each 45-degree corner: (|hyp|^2 cot 90 + |leg|^2 cot 45) / 8 = (0 + 1) / 8 = 1/8.
  // They sum to the area 1/2 (the circumcenter lies on the hypotenuse).
  const std::vector<double> a = mixedVoronoiAreas({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  ASSERT_EQ(a.size(), 3u);
  EXPECT_NEAR(a[0], 0.25, 1e-15);
  EXPECT_NEAR(a[1], 0.125, 1e-15);
  EXPECT_NEAR(a[2], 0.125, 1e-15);
}

TEST(MixedVoronoi, EquilateralSplitsEvenly) {
  // By symmetry each corner of an equilateral triangle gets a third of its area sqrt(3)/4.
  const float h = std::sqrt(3.0f) / 2.0f;
  const std::vector<double> a =
      mixedVoronoiAreas({{0, 0, 0}, {1, 0, 0}, {0.5f, h, 0}}, {{0, 1, 2}});
  const double third = std::sqrt(3.0) / 12.0;
  for (double v : a)
    EXPECT_NEAR(v, third, 1e-7);
}

TEST(MixedVoronoi, ObtuseTriangleUsesHalfAndQuarters) {
  // Base 4, apex height 0.5: the apex angle is 2 atan(2 / 0.5) > 90 degrees, so Meyer et al.'s
  // mixed rule gives area/2 to the apex and area/4 to the base corners; area = 4 * 0.5 / 2 = 1.
  const std::vector<double> a =
      mixedVoronoiAreas({{0, 0, 0}, {4, 0, 0}, {2, 0.5f, 0}}, {{0, 1, 2}});
  EXPECT_DOUBLE_EQ(a[0], 0.25);
  EXPECT_DOUBLE_EQ(a[1], 0.25);
  EXPECT_DOUBLE_EQ(a[2], 0.5);
}

TEST(BuildTriangleMesh, CubeAreaBoxAndNormalizedAreas) {
  // A closed cube of side 2 centered at the origin: area 6 * 4 = 24, box [-1, 1]^3.
  std::vector<glm::vec3> p;
  for (int i = 0; i < 8; ++i)
    p.push_back({i & 1 ? 1.f : -1.f, i & 2 ? 1.f : -1.f, i & 4 ? 1.f : -1.f});
  const std::vector<glm::uvec3> t = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6},
                                     {0, 1, 4}, {1, 5, 4}, {2, 6, 3}, {3, 6, 7},
                                     {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  BuildStats stats;
  Result<TriangleMesh> m = buildTriangleMesh(makeRaw(p, t), &stats);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_DOUBLE_EQ(m->surface_area, 24.0);
  EXPECT_EQ(m->bbox.min, glm::dvec3(-1.0));
  EXPECT_EQ(m->bbox.max, glm::dvec3(1.0));
  EXPECT_DOUBLE_EQ(m->bbox.diagonal(), std::sqrt(12.0));
  EXPECT_EQ(stats.dropped_degenerate, 0u);
  EXPECT_EQ(stats.unreferenced_vertices, 0u);
  // The right-triangle halves of each face are non-obtuse, so the areas partition the surface:
  // normalized they sum to 1.
  EXPECT_NEAR(std::accumulate(m->voronoi_areas.begin(), m->voronoi_areas.end(), 0.0), 1.0, 1e-12);
  // Every corner normal of a consistently oriented convex cube points away from the center: the
  // area-weighted mean of outward face normals has a positive dot product with the corner.
  for (std::size_t i = 0; i < m->positions.size(); ++i) {
    EXPECT_GT(glm::dot(m->normals[i], m->positions[i]), 0.5f) << "vertex " << i;
    EXPECT_NEAR(glm::length(m->normals[i]), 1.0f, 1e-6f);
  }
}

TEST(BuildTriangleMesh, NormalsAreAreaWeighted) {
  // Vertex 0 is shared by a triangle in the xy plane (normal +z, area 2) and one in the xz plane
  // (normal -y, area 0.5), so its normal is (0, -0.5, 2) normalized.
  const RawMesh raw =
      makeRaw({{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {1, 0, 0}, {0, 0, 1}}, {{0, 1, 2}, {0, 3, 4}});
  Result<TriangleMesh> m = buildTriangleMesh(raw);
  ASSERT_TRUE(m.ok());
  const glm::vec3 expected = glm::normalize(glm::vec3(0, -0.5f, 2));
  EXPECT_NEAR(m->normals[0].x, expected.x, 1e-6f);
  EXPECT_NEAR(m->normals[0].y, expected.y, 1e-6f);
  EXPECT_NEAR(m->normals[0].z, expected.z, 1e-6f);
  EXPECT_NEAR(m->normals[2].z, 1.0f, 1e-6f);  // only in the xy triangle
}

TEST(BuildTriangleMesh, DropsDegenerateAndUnreferenced) {
  // Vertices 0-2 form a real triangle; (0, 0, 1) repeats an index; (0, 1, 3) is collinear because
  // vertex 3 lies on the segment 0-1; vertex 4 is used by nothing. After dropping, vertex 3 is
  // unreferenced too, so 2 degenerate triangles and 2 unreferenced vertices, and the surviving
  // vertices keep their order.
  const RawMesh raw = makeRaw({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.5f, 0, 0}, {9, 9, 9}},
                              {{0, 0, 1}, {0, 1, 2}, {0, 1, 3}});
  BuildStats stats;
  Result<TriangleMesh> m = buildTriangleMesh(raw, &stats);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(stats.input_vertices, 5u);
  EXPECT_EQ(stats.input_triangles, 3u);
  EXPECT_EQ(stats.dropped_degenerate, 2u);
  EXPECT_EQ(stats.unreferenced_vertices, 2u);
  ASSERT_EQ(m->triangleCount(), 1u);
  EXPECT_EQ(m->triangles[0], glm::uvec3(0, 1, 2));
  EXPECT_EQ(m->bbox.max, glm::dvec3(1, 1, 0));  // the unreferenced (9, 9, 9) is not in the box
}

TEST(BuildTriangleMesh, NeedleIsKeptSliverIsDropped) {
  // A needle 1000 long and 1e-3 high has area/longest^2 = 5e-7, far above the 1e-10 threshold, so
  // it is a real triangle; one 1e-9 high (ratio 5e-13) counts as zero-area.
  Result<TriangleMesh> needle =
      buildTriangleMesh(makeRaw({{0, 0, 0}, {1000, 0, 0}, {500, 1e-3f, 0}}, {{0, 1, 2}}));
  EXPECT_TRUE(needle.ok());
  Result<TriangleMesh> sliver =
      buildTriangleMesh(makeRaw({{0, 0, 0}, {1000, 0, 0}, {500, 1e-9f, 0}}, {{0, 1, 2}}));
  ASSERT_FALSE(sliver.ok());
  EXPECT_EQ(sliver.error().code, ErrorCode::kEmpty);
}

TEST(BuildTriangleMesh, RejectsBadInput) {
  Result<TriangleMesh> empty = buildTriangleMesh(makeRaw({{0, 0, 0}}, {}));
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::kEmpty);
  EXPECT_THAT(empty.error().message, testing::HasSubstr("no triangles"));

  Result<TriangleMesh> range = buildTriangleMesh(makeRaw({{0, 0, 0}, {1, 0, 0}}, {{0, 1, 2}}));
  ASSERT_FALSE(range.ok());
  EXPECT_EQ(range.error().code, ErrorCode::kParseError);
  EXPECT_THAT(range.error().message, testing::HasSubstr("out of range"));

  Result<TriangleMesh> nan =
      buildTriangleMesh(makeRaw({{0, 0, 0}, {1, 0, 0}, {0, NAN, 0}}, {{0, 1, 2}}));
  ASSERT_FALSE(nan.ok());
  EXPECT_THAT(nan.error().message, testing::HasSubstr("non-finite"));
}

TEST(BuildTriangleMesh, RandomSoupInvariants) {
  // Invariants that hold for any input: normalized areas sum to 1 and are non-negative, every index
  // is in range, every vertex is referenced, the box holds every position.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> coord(-10.f, 10.f);
  std::uniform_int_distribution<unsigned> pick(0, 199);
  RawMesh raw;
  for (int i = 0; i < 200; ++i)
    raw.positions.push_back({coord(rng), coord(rng), coord(rng)});
  for (int i = 0; i < 300; ++i)
    raw.triangles.push_back({pick(rng), pick(rng), pick(rng)});
  Result<TriangleMesh> m = buildTriangleMesh(raw);
  ASSERT_TRUE(m.ok());
  double sum = 0.0;
  for (double a : m->voronoi_areas) {
    EXPECT_GE(a, 0.0);
    sum += a;
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  std::vector<bool> used(m->vertexCount(), false);
  for (const glm::uvec3& t : m->triangles) {
    for (unsigned k = 0; k < 3; ++k) {
      ASSERT_LT(t[k], m->vertexCount());
      used[t[k]] = true;
    }
  }
  for (std::size_t i = 0; i < used.size(); ++i) {
    EXPECT_TRUE(used[i]) << "vertex " << i;
    const glm::dvec3 p(m->positions[i]);
    EXPECT_TRUE(glm::all(glm::greaterThanEqual(p, m->bbox.min)));
    EXPECT_TRUE(glm::all(glm::lessThanEqual(p, m->bbox.max)));
  }
}

}  // namespace
}  // namespace coab::mesh
