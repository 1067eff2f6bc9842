// The point set M and the normalized frame (abstraction/point_set.h): the normalizing transform,
// area-uniform stratified surface samples, the paper-literal vertex point set, and the sampler on
// tessellations.
#include "coab/abstraction/point_set.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "coab/core/random.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::abstraction {
namespace {

mesh::TriangleMesh buildMesh(std::vector<glm::vec3> positions, std::vector<glm::uvec3> triangles) {
  mesh::RawMesh raw;
  raw.positions = std::move(positions);
  raw.triangles = std::move(triangles);
  Result<mesh::TriangleMesh> m = mesh::buildTriangleMesh(std::move(raw));
  EXPECT_TRUE(m.ok());
  return m.ok() ? std::move(m).value() : mesh::TriangleMesh{};
}

// The right triangle (0,0)-(2,0)-(0,1) (area 1) split at (0.5, 0) into T0 = (0,0)-(0.5,0)-(0,1)
// (area 1/2 * 0.5 * 1 = 1/4) and T1 = (0.5,0)-(2,0)-(0,1) (area 1/2 * 1.5 * 1 = 3/4), at z = 0.
mesh::TriangleMesh quarterAndThreeQuarters() {
  return buildMesh({{0, 0, 0}, {0.5f, 0, 0}, {2, 0, 0}, {0, 1, 0}}, {{0, 1, 3}, {1, 2, 3}});
}

// T0 is the part of the big triangle left of the line from (0.5, 0) to (0, 1): x + y / 2 < 1/2.
bool inQuarterTriangle(const glm::dvec3& p) {
  return p.x + 0.5 * p.y < 0.5;
}

implicit::ModelTransform identity() {
  return implicit::ModelTransform{};
}

TEST(NormalizingTransform, MapsTheBoxToDiagonalOneCentredAtTheOrigin) {
  // Box (1,2,3)-(4,6,3): extent (3, 4, 0), diagonal 5, centre (2.5, 4, 3). In the frame the box is
  // (-0.3,-0.4,0)-(0.3,0.4,0): diagonal 1, centre 0; and apply() maps its corners back.
  mesh::Aabb box;
  box.min = {1, 2, 3};
  box.max = {4, 6, 3};
  Result<implicit::ModelTransform> t = normalizingTransform(box);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_DOUBLE_EQ(t->scale, 5.0);
  EXPECT_EQ(t->offset, glm::dvec3(2.5, 4.0, 3.0));
  const mesh::Aabb frame = normalizedBounds(box, *t);
  EXPECT_NEAR(frame.diagonal(), 1.0, 1e-15);
  EXPECT_NEAR(glm::length(frame.center()), 0.0, 1e-15);
  EXPECT_NEAR(frame.min.x, -0.3, 1e-15);
  EXPECT_NEAR(frame.max.y, 0.4, 1e-15);
  EXPECT_NEAR(glm::length(t->apply(frame.min) - box.min), 0.0, 1e-14);
  EXPECT_NEAR(glm::length(t->apply(frame.max) - box.max), 0.0, 1e-14);
}

TEST(NormalizingTransform, RejectsBoxesItCannotNormalize) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    glm::dvec3 min, max;
    ErrorCode code;
  };
  const Case cases[] = {
      {{1, 1, 1}, {1, 1, 1}, ErrorCode::kInvalidArgument},        // zero diagonal
      {{0, 0, 0}, {nan, 1, 1}, ErrorCode::kInvalidArgument},      // not finite
      {{-inf, 0, 0}, {1, 1, 1}, ErrorCode::kInvalidArgument},     // not finite
      {{0, 2, 0}, {1, 1, 1}, ErrorCode::kInvalidArgument},        // min > max
      {{0, 0, 0}, {2e9, 0, 0}, ErrorCode::kLimitExceeded},        // diagonal over 1e9
      {{5e9, 0, 0}, {5e9 + 1, 1, 1}, ErrorCode::kLimitExceeded},  // centre over 1e9
  };
  for (const Case& c : cases) {
    mesh::Aabb box;
    box.min = c.min;
    box.max = c.max;
    Result<implicit::ModelTransform> t = normalizingTransform(box);
    ASSERT_FALSE(t.ok());
    EXPECT_EQ(t.error().code, c.code) << t.error().message;
  }
}

TEST(SampleSurface, TrianglesGetTheirAreaShare) {
  // Stratified along the area CDF: T0 holds the CDF interval [0, 1/4), so of the samples
  // u_k = (k + xi) / n exactly those with k + xi < n / 4 land in it: n / 4 when 4 divides n, and
  // floor(n / 4) or ceil(n / 4) otherwise. Every sample lies in the big triangle, has the
  // triangle's normal (0, 0, +-1) and weight 1 / n.
  const mesh::TriangleMesh m = quarterAndThreeQuarters();
  for (const int n : {4, 1000, 1001, 1003, 20000}) {
    for (const std::uint64_t seed : {1u, 2u, 77u}) {
      Result<PointSet> s = sampleSurface(m, identity(), n, seed);
      ASSERT_TRUE(s.ok()) << s.error().message;
      ASSERT_EQ(s->size(), static_cast<std::size_t>(n));
      ASSERT_EQ(s->normals.size(), s->size());
      ASSERT_EQ(s->weights.size(), s->size());
      int in_quarter = 0;
      for (std::size_t i = 0; i < s->size(); ++i) {
        const glm::dvec3& p = s->positions[i];
        EXPECT_GE(p.x, 0.0);
        EXPECT_GE(p.y, 0.0);
        EXPECT_LE(p.x + 2.0 * p.y, 2.0 + 1e-12);
        EXPECT_EQ(p.z, 0.0);
        EXPECT_EQ(std::abs(s->normals[i].z), 1.0);
        EXPECT_EQ(s->weights[i], 1.0 / n);
        in_quarter += inQuarterTriangle(p);
      }
      EXPECT_GE(in_quarter, n / 4) << "n " << n << " seed " << seed;
      EXPECT_LE(in_quarter, (n + 3) / 4) << "n " << n << " seed " << seed;
    }
  }
}

TEST(SampleSurface, EveryTriangleGetsFloorOrCeilOfItsShare) {
  // 300 triangles of random sizes, each in its own slot x in [3t, 3t + 2], so a sample's triangle
  // is floor(x / 3). Systematic sampling along the CDF gives each triangle floor(n s) or
  // ceil(n s) samples (s its area share); independent jitter per stratum would give some triangle
  // one more or one less (each of the 300 has a fair chance of it).
  Rng rng(5);
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;
  std::vector<double> areas;
  for (int t = 0; t < 300; ++t) {
    const float x0 = 3.0f * static_cast<float>(t);
    const glm::vec3 a(x0, 0, 0);
    const glm::vec3 b(x0 + static_cast<float>(rng.uniform(0.1, 2.0)), 0, 0);
    const glm::vec3 c(x0 + static_cast<float>(rng.uniform(0.0, 1.0)),
                      static_cast<float>(rng.uniform(0.05, 2.0)),
                      static_cast<float>(rng.uniform(-1.0, 1.0)));
    const auto base = static_cast<unsigned>(positions.size());
    positions.insert(positions.end(), {a, b, c});
    triangles.push_back({base, base + 1, base + 2});
    areas.push_back(mesh::triangleArea(a, b, c));
  }
  const mesh::TriangleMesh m = buildMesh(positions, triangles);
  ASSERT_EQ(m.triangleCount(), 300u);
  double total = 0.0;
  for (const double a : areas)
    total += a;
  const int n = 7919;
  Result<PointSet> s = sampleSurface(m, identity(), n, 3);
  ASSERT_TRUE(s.ok()) << s.error().message;
  std::vector<int> count(300, 0);
  for (const glm::dvec3& p : s->positions)
    ++count[static_cast<int>(std::floor(p.x / 3.0))];
  for (int t = 0; t < 300; ++t) {
    const double expected = n * areas[t] / total;
    EXPECT_GE(count[t], std::floor(expected - 1e-6)) << "triangle " << t;
    EXPECT_LE(count[t], std::ceil(expected + 1e-6)) << "triangle " << t;
  }
}

TEST(SampleSurface, IsUniformInsideATriangle) {
  // The midpoints split a triangle into four triangles of equal area: a uniform sampler puts a
  // quarter of the samples in each (the naive mapping without the square root would put 1/2 in
  // the corner triangle at vertex a and 1/4 in the middle one). The sample mean is the centroid.
  const mesh::TriangleMesh m = buildMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  const int n = 20000;
  Result<PointSet> s = sampleSurface(m, identity(), n, 9);
  ASSERT_TRUE(s.ok());
  int corner_a = 0, corner_b = 0, corner_c = 0, middle = 0;
  glm::dvec3 mean(0.0);
  for (const glm::dvec3& p : s->positions) {
    mean += p / static_cast<double>(n);
    if (p.x + p.y < 0.5) {
      ++corner_a;
    } else if (p.x > 0.5) {
      ++corner_b;
    } else if (p.y > 0.5) {
      ++corner_c;
    } else {
      ++middle;
    }
  }
  // Binomial standard deviation sqrt(n / 4 * 3 / 4) = 61 samples; 5% of 5000 = 250.
  for (const int c : {corner_a, corner_b, corner_c, middle})
    EXPECT_NEAR(c, n / 4, 250);
  EXPECT_NEAR(mean.x, 1.0 / 3.0, 0.005);
  EXPECT_NEAR(mean.y, 1.0 / 3.0, 0.005);
}

TEST(SampleSurface, IsDeterministicPerSeed) {
  // Same (mesh, transform, count, seed): the same bits; another seed: other points.
  const mesh::TriangleMesh m = quarterAndThreeQuarters();
  Result<PointSet> a = sampleSurface(m, identity(), 500, 42);
  Result<PointSet> b = sampleSurface(m, identity(), 500, 42);
  Result<PointSet> c = sampleSurface(m, identity(), 500, 43);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->positions, b->positions);
  EXPECT_EQ(a->normals, b->normals);
  EXPECT_EQ(a->weights, b->weights);
  int same = 0;
  for (std::size_t i = 0; i < a->size(); ++i)
    same += a->positions[i] == c->positions[i];
  EXPECT_EQ(same, 0);
}

TEST(SampleSurface, WorksInTheNormalizedFrame) {
  // A mesh far from the origin and large: in the frame of its normalizing transform every sample
  // lies in the normalized box (diagonal 1 at the origin), and maps back onto the mesh's plane.
  const mesh::TriangleMesh m =
      buildMesh({{1000, 2000, 500}, {1300, 2000, 500}, {1300, 2400, 500}, {1000, 2400, 500}},
                {{0, 1, 2}, {0, 2, 3}});
  Result<implicit::ModelTransform> t = normalizingTransform(m.bbox);
  ASSERT_TRUE(t.ok());
  EXPECT_DOUBLE_EQ(t->scale, 500.0);  // extent (300, 400, 0)
  const mesh::Aabb frame = normalizedBounds(m.bbox, *t);
  Result<PointSet> s = sampleSurface(m, *t, 2000, 1);
  ASSERT_TRUE(s.ok());
  for (const glm::dvec3& p : s->positions) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p[a], frame.min[a] - 1e-12);
      EXPECT_LE(p[a], frame.max[a] + 1e-12);
    }
    EXPECT_NEAR(t->apply(p).z, 500.0, 1e-9);
  }
}

TEST(SampleSurface, RejectsBadInput) {
  const mesh::TriangleMesh m = quarterAndThreeQuarters();
  for (const int n : {0, -5, 10'000'001}) {
    Result<PointSet> s = sampleSurface(m, identity(), n, 1);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  }
  implicit::ModelTransform zero_scale;
  zero_scale.scale = 0.0;
  EXPECT_FALSE(sampleSurface(m, zero_scale, 10, 1).ok());
  const mesh::TriangleMesh empty;
  Result<PointSet> s = sampleSurface(empty, identity(), 10, 1);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_TRUE(sampleSurface(m, identity(), 1, 1).ok());  // the smallest count
}

TEST(SampleTriangles, SkipsZeroAreaTrianglesAndRejectsBadInput) {
  // A degenerate triangle (three collinear points) between two real ones gets no sample; the
  // halves of the unit square get half each (n even: exactly).
  const std::vector<glm::vec3> positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}};
  const std::vector<glm::uvec3> triangles = {{0, 1, 2}, {0, 1, 4}, {0, 2, 3}};
  Result<PointSet> s = sampleTriangles(positions, triangles, 1000, 4);
  ASSERT_TRUE(s.ok()) << s.error().message;
  int lower = 0;
  for (const glm::dvec3& p : s->positions) {
    EXPECT_GE(p.x, 0.0);
    EXPECT_LE(p.x, 1.0);
    EXPECT_GE(p.y, 0.0);
    EXPECT_LE(p.y, 1.0);
    lower += p.y < p.x;
  }
  EXPECT_EQ(lower, 500);

  EXPECT_FALSE(sampleTriangles(positions, {{0, 1, 5}}, 10, 1).ok());  // index out of range
  EXPECT_FALSE(sampleTriangles(positions, {{0, 1, 4}}, 10, 1).ok());  // zero area
  EXPECT_FALSE(sampleTriangles(positions, {}, 10, 1).ok());           // no triangle
  std::vector<glm::vec3> bad = positions;
  bad[3].y = std::numeric_limits<float>::infinity();
  Result<PointSet> r = sampleTriangles(bad, triangles, 10, 1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
}

TEST(VertexPoints, AreTheVerticesWithNormalsAndVoronoiAreas) {
  // The paper-literal M: one point per vertex, in the frame, with the mesh's normal and normalized
  // Voronoi area (which sum to 1).
  const mesh::TriangleMesh m = quarterAndThreeQuarters();
  Result<implicit::ModelTransform> t = normalizingTransform(m.bbox);
  ASSERT_TRUE(t.ok());
  Result<PointSet> v = vertexPoints(m, *t);
  ASSERT_TRUE(v.ok()) << v.error().message;
  ASSERT_EQ(v->size(), m.vertexCount());
  double sum = 0.0;
  for (std::size_t i = 0; i < v->size(); ++i) {
    EXPECT_NEAR(glm::length(t->apply(v->positions[i]) - glm::dvec3(m.positions[i])), 0.0, 1e-12);
    EXPECT_EQ(v->normals[i], glm::dvec3(m.normals[i]));
    EXPECT_EQ(v->weights[i], m.voronoi_areas[i]);
    sum += v->weights[i];
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);

  mesh::TriangleMesh broken = m;
  broken.voronoi_areas.pop_back();
  EXPECT_FALSE(vertexPoints(broken, *t).ok());
  EXPECT_FALSE(vertexPoints(mesh::TriangleMesh{}, *t).ok());
}

}  // namespace
}  // namespace coab::abstraction
