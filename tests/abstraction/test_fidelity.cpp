// The exact nearest-point index and the fidelity metrics (abstraction/fidelity.h).
#include "coab/abstraction/fidelity.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "coab/abstraction/point_set.h"
#include "coab/core/random.h"

namespace coab::abstraction {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The specification: a scan over all finite points, first minimum of |p - q|^2 (so the lowest
// index on exact ties), optionally only those within max_distance.
double bruteNearest(const std::vector<glm::dvec3>& points, const glm::dvec3& q, std::size_t* index,
                    double max_distance = kInf) {
  double best2 = kInf;
  bool found = false;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::dvec3& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const glm::dvec3 d = p - q;
    const double d2 = glm::dot(d, d);
    if (d2 > max_distance * max_distance) continue;
    if (!found || d2 < best2) {
      best2 = d2;
      *index = i;
      found = true;
    }
  }
  return found ? std::sqrt(best2) : kInf;
}

glm::dvec3 uniformIn(Rng& rng, double lo, double hi) {
  return {rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)};
}

// Every query answered as the brute-force scan answers it: the same distance bits and index.
void expectMatchesBruteForce(const std::vector<glm::dvec3>& points,
                             const std::vector<glm::dvec3>& queries, const std::string& name) {
  const NearestPointIndex index(points);
  ASSERT_EQ(index.size(), points.size());
  for (std::size_t k = 0; k < queries.size(); ++k) {
    std::size_t expected_index = 0, got_index = 0;
    const double expected = bruteNearest(points, queries[k], &expected_index);
    const double got = index.nearest(queries[k], &got_index);
    ASSERT_EQ(got, expected) << name << ", query " << k;
    if (expected < kInf) {
      ASSERT_EQ(got_index, expected_index) << name << ", query " << k;
    }
  }
}

TEST(NearestPointIndex, MatchesBruteForceOnRandomPoints) {
  // Uniform points in a cube; queries inside, around and far outside it.
  Rng rng(11);
  std::vector<glm::dvec3> points, queries;
  for (int i = 0; i < 3000; ++i)
    points.push_back(uniformIn(rng, -0.5, 0.5));
  for (int i = 0; i < 1500; ++i)
    queries.push_back(uniformIn(rng, -0.7, 0.7));
  for (int i = 0; i < 100; ++i)
    queries.push_back(uniformIn(rng, -50.0, 50.0));
  expectMatchesBruteForce(points, queries, "uniform cube");
}

TEST(NearestPointIndex, MatchesBruteForceOnClusteredAndDegenerateSets) {
  Rng rng(12);
  std::vector<glm::dvec3> queries;
  for (int i = 0; i < 800; ++i)
    queries.push_back(uniformIn(rng, -1.2, 1.2));
  for (int i = 0; i < 50; ++i)
    queries.push_back(uniformIn(rng, -1e4, 1e4));

  // Three tight clusters far apart plus a few outliers: most of the grid is empty.
  std::vector<glm::dvec3> clusters;
  const glm::dvec3 centres[] = {{-1, -1, -1}, {1, 0.9, -0.5}, {0.2, 1, 1}};
  for (const glm::dvec3& c : centres) {
    for (int i = 0; i < 700; ++i)
      clusters.push_back(c + uniformIn(rng, -1e-3, 1e-3));
  }
  for (int i = 0; i < 5; ++i)
    clusters.push_back(uniformIn(rng, -1, 1));
  // Queries inside the clusters too.
  std::vector<glm::dvec3> cluster_queries = queries;
  for (int i = 0; i < 200; ++i)
    cluster_queries.push_back(centres[i % 3] + uniformIn(rng, -2e-3, 2e-3));
  expectMatchesBruteForce(clusters, cluster_queries, "clusters");

  // A planar set (zero extent in z) and a set on a line (zero extent in y and z): the grid is
  // flat; the cell size must still adapt.
  std::vector<glm::dvec3> plane, line;
  for (int i = 0; i < 2000; ++i)
    plane.push_back({rng.uniform(-1, 1), rng.uniform(-1, 1), 0.25});
  for (int i = 0; i < 1000; ++i)
    line.push_back({rng.uniform(-1, 1), -0.5, 0.5});
  expectMatchesBruteForce(plane, queries, "plane");
  expectMatchesBruteForce(line, queries, "line");

  // Surface samples of a sphere-like shell (the engine's use).
  std::vector<glm::dvec3> shell;
  for (int i = 0; i < 4000; ++i) {
    const glm::dvec3 p = uniformIn(rng, -1, 1);
    if (glm::length(p) > 1e-3) shell.push_back(glm::normalize(p));
  }
  expectMatchesBruteForce(shell, queries, "shell");

  // Exact duplicates: ties go to the lowest index. All points equal: a one-cell grid.
  std::vector<glm::dvec3> dup = {{0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {1, 0, 0}, {0.5, 0, 0}};
  expectMatchesBruteForce(dup, queries, "duplicates");
  expectMatchesBruteForce(std::vector<glm::dvec3>(50, glm::dvec3(0.3, -0.2, 0.1)), queries,
                          "all equal");
  expectMatchesBruteForce({glm::dvec3(2, 3, 4)}, queries, "one point");
  // An extent beyond the double range (1e308 - (-1e308) overflows): one cell, still exact.
  expectMatchesBruteForce({{-1e308, 0, 0}, {1e308, 0, 0}, {0.5, 0, 0}, {0, 0.25, 0}}, queries,
                          "overflowing extent");
}

TEST(NearestPointIndex, HandlesEmptyAndNonFiniteInput) {
  // No point: +infinity and the index untouched. Non-finite points are skipped (their index is
  // never returned); a non-finite query finds nothing.
  const NearestPointIndex empty(std::vector<glm::dvec3>{});
  std::size_t index = 99;
  EXPECT_EQ(empty.nearest({0, 0, 0}, &index), kInf);
  EXPECT_EQ(index, 99u);
  EXPECT_FALSE(empty.hasPointWithin({0, 0, 0}, 1e9));

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<glm::dvec3> points = {{nan, 0, 0}, {3, 0, 0}, {0, kInf, 0}, {1, 0, 0}};
  const NearestPointIndex index_of(points);
  EXPECT_EQ(index_of.nearest({0, 0, 0}, &index), 1.0);
  EXPECT_EQ(index, 3u);
  EXPECT_EQ(index_of.nearest({nan, 0, 0}), kInf);
  expectMatchesBruteForce(points, {{0, 0, 0}, {5, 5, 5}, {-100, 0, 0}}, "non-finite points");

  const NearestPointIndex none(std::vector<glm::dvec3>{{nan, nan, nan}});
  EXPECT_EQ(none.nearest({0, 0, 0}), kInf);
}

TEST(NearestPointIndex, BoundedQueriesMatchBruteForce) {
  // nearestWithin: the nearest point if it is within the bound (inclusive), else +infinity;
  // hasPointWithin: whether there is one.
  Rng rng(13);
  std::vector<glm::dvec3> points, queries;
  for (int i = 0; i < 2000; ++i)
    points.push_back(uniformIn(rng, 0, 1));
  for (int i = 0; i < 1000; ++i)
    queries.push_back(uniformIn(rng, -0.2, 1.2));
  const NearestPointIndex index(points);
  for (const double r : {0.0, 0.005, 0.02, 0.1, 2.0}) {
    for (std::size_t k = 0; k < queries.size(); ++k) {
      std::size_t expected_index = 0, got_index = 0;
      const double expected = bruteNearest(points, queries[k], &expected_index, r);
      const double got = index.nearestWithin(queries[k], r, &got_index);
      ASSERT_EQ(got, expected) << "r " << r << " query " << k;
      if (expected < kInf) {
        ASSERT_EQ(got_index, expected_index);
      }
      ASSERT_EQ(index.hasPointWithin(queries[k], r), expected < kInf) << "r " << r;
    }
  }
  // anyWithin visits exactly the points within the radius (each once) until told to stop; an
  // index with a minimum cell size (fewer, fuller cells) answers the same.
  const NearestPointIndex coarse(points, 0.05);
  for (const double r : {0.0, 0.01, 0.05, 0.3}) {
    for (std::size_t k = 0; k < 200; ++k) {
      std::vector<int> expected(points.size(), 0);
      int expected_count = 0;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const glm::dvec3 d = points[i] - queries[k];
        expected[i] = glm::dot(d, d) <= r * r;
        expected_count += expected[i];
      }
      for (const NearestPointIndex* idx : {&index, &coarse}) {
        std::vector<int> seen(points.size(), 0);
        EXPECT_FALSE(idx->anyWithin(queries[k], r, [&](std::size_t i) {
          ++seen[i];
          return false;
        }));
        ASSERT_EQ(seen, expected) << "r " << r << " query " << k;
        int calls = 0;
        EXPECT_EQ(idx->anyWithin(queries[k], r,
                                 [&](std::size_t) {
                                   ++calls;
                                   return true;
                                 }),
                  expected_count > 0);
        EXPECT_EQ(calls, expected_count > 0 ? 1 : 0);
      }
      std::size_t i1 = 0, i2 = 0;
      ASSERT_EQ(coarse.nearest(queries[k], &i1), index.nearest(queries[k], &i2));
      ASSERT_EQ(i1, i2);
    }
  }

  // Inclusive bound: a point at exactly the bound's distance (0.5 is exact in binary) counts.
  const NearestPointIndex two(std::vector<glm::dvec3>{{0.5, 0, 0}, {3, 0, 0}});
  EXPECT_EQ(two.nearestWithin({0, 0, 0}, 0.5), 0.5);
  EXPECT_TRUE(two.hasPointWithin({0, 0, 0}, 0.5));
  EXPECT_FALSE(two.hasPointWithin({0, 0, 0}, 0.49));
  EXPECT_EQ(two.nearestWithin({0, 0, 0}, -1.0), kInf);
}

TEST(NearestRankPercentile, FollowsTheNearestRankRule) {
  // k = ceil(p n / 100): 20 values -> the 19th smallest for p = 95; 10 values -> ceil(9.5) = 10th;
  // 100 values -> the 95th; 3 values at p = 50 -> ceil(1.5) = 2nd; one value -> itself.
  std::vector<double> twenty;
  for (int i = 20; i >= 1; --i)
    twenty.push_back(i);
  EXPECT_EQ(nearestRankPercentile(twenty, 95), 19.0);
  std::vector<double> ten = {7, 3, 10, 1, 9, 2, 8, 4, 6, 5};
  EXPECT_EQ(nearestRankPercentile(ten, 95), 10.0);
  std::vector<double> hundred;
  for (int i = 0; i < 100; ++i)
    hundred.push_back((i * 37) % 100 + 1);  // a permutation of 1..100
  EXPECT_EQ(nearestRankPercentile(hundred, 95), 95.0);
  std::vector<double> three = {3, 1, 2};
  EXPECT_EQ(nearestRankPercentile(three, 50), 2.0);
  std::vector<double> one = {0.25};
  EXPECT_EQ(nearestRankPercentile(one, 95), 0.25);
  std::vector<double> none;
  EXPECT_TRUE(std::isnan(nearestRankPercentile(none, 95)));
}

TEST(MeasureFidelity, IdenticalSetsHaveZeroDistance) {
  Rng rng(14);
  std::vector<glm::dvec3> a;
  for (int i = 0; i < 1000; ++i)
    a.push_back(uniformIn(rng, -0.5, 0.5));
  Result<Fidelity> f = measureFidelity(a, a);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f->chamfer, 0.0);
  EXPECT_EQ(f->hausdorff95, 0.0);
}

TEST(MeasureFidelity, HandMadeSets) {
  // A = {0}, B = {0, e_x}: d(a, B) = 0; d(b, A) = 0 and 1. Chamfer = (0 / 1 + 1 / 2) / 2 = 1/4.
  // The three distances {0, 0, 1}: the 95th percentile is the ceil(2.85) = 3rd smallest = 1.
  const std::vector<glm::dvec3> a = {{0, 0, 0}};
  const std::vector<glm::dvec3> b = {{0, 0, 0}, {1, 0, 0}};
  Result<Fidelity> f = measureFidelity(a, b);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->chamfer, 0.25);
  EXPECT_EQ(f->hausdorff95, 1.0);
  // Symmetric in its arguments.
  Result<Fidelity> g = measureFidelity(b, a);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->chamfer, 0.25);
  EXPECT_EQ(g->hausdorff95, 1.0);
}

TEST(MeasureFidelity, ParallelSquaresAtDistanceOneTenth) {
  // Two unit squares 0.1 apart. On the same 50 x 50 grid every point's nearest is its twin on the
  // other square, at 0.1 (up to the rounding of z): Chamfer and the 95th percentile are 0.1.
  std::vector<glm::dvec3> lower, upper;
  for (int i = 0; i < 50; ++i) {
    for (int j = 0; j < 50; ++j) {
      lower.push_back({i / 49.0, j / 49.0, 0.0});
      upper.push_back({i / 49.0, j / 49.0, 0.1});
    }
  }
  Result<Fidelity> grid = measureFidelity(lower, upper);
  ASSERT_TRUE(grid.ok());
  EXPECT_NEAR(grid->chamfer, 0.1, 1e-12);  // summing 2,500 distances rounds
  EXPECT_NEAR(grid->hausdorff95, 0.1, 1e-15);

  // Dense independent area-uniform samples (10,000 each): a point's nearest on the other square
  // is 0.1 away vertically and t sideways, t the distance to the nearest of the other square's
  // samples (mean square 1 / (pi n) for a Poisson set of n on the unit square), so the distance
  // is sqrt(0.1^2 + t^2) = 0.1 + 5 t^2 on average 0.10016; a little more near the borders.
  const std::vector<glm::vec3> square = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  std::vector<glm::vec3> square_up = square;
  for (glm::vec3& p : square_up)
    p.z = 0.1f;
  const std::vector<glm::uvec3> tris = {{0, 1, 2}, {0, 2, 3}};
  Result<PointSet> sa = sampleTriangles(square, tris, 10000, 1);
  Result<PointSet> sb = sampleTriangles(square_up, tris, 10000, 2);
  ASSERT_TRUE(sa.ok() && sb.ok());
  Result<Fidelity> dense = measureFidelity(sa->positions, sb->positions);
  ASSERT_TRUE(dense.ok());
  EXPECT_GE(dense->chamfer, 0.1 - 1e-6);  // float z of 0.1 is 0.1 - 1.5e-9
  EXPECT_LE(dense->chamfer, 0.1005);
  EXPECT_GE(dense->hausdorff95, dense->chamfer);
  EXPECT_LE(dense->hausdorff95, 0.102);
}

TEST(MeasureFidelity, RejectsEmptyOrNonFiniteSets) {
  const std::vector<glm::dvec3> ok = {{0, 0, 0}};
  const std::vector<glm::dvec3> empty;
  const std::vector<glm::dvec3> bad = {{0, 0, 0}, {0, std::nan(""), 0}};
  for (const auto& [a, b] : {std::pair{&ok, &empty}, std::pair{&empty, &ok}, std::pair{&ok, &bad},
                             std::pair{&bad, &ok}}) {
    Result<Fidelity> f = measureFidelity(*a, *b);
    ASSERT_FALSE(f.ok());
    EXPECT_EQ(f.error().code, ErrorCode::kInvalidArgument);
  }
}

}  // namespace
}  // namespace coab::abstraction
