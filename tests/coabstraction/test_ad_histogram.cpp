// Tests of the angle-distance histograms (coab/coabstraction/ad_histogram.h): hand-made point sets
// whose histogram is known exactly, normalization, independence of the thread count, a reference
// count over ordered pairs, the eq. 7 distance and its metric properties, meshes whose histograms
// must differ or agree, the tessellated level path against the mesh path, and refused input.
#include "coab/coabstraction/ad_histogram.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "coab/abstraction/point_set.h"
#include "coab/core/random.h"
#include "coab/implicit/geometry.h"
#include "coab/implicit/primitive.h"
#include "coab/implicit/subvolume.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::coabstraction {
namespace {

int nonZeroBins(const AdHistogram& h) {
  int count = 0;
  for (float v : h.bins)
    count += v != 0.0f ? 1 : 0;
  return count;
}

double binSum(const AdHistogram& h) {
  double sum = 0.0;
  for (float v : h.bins)
    sum += v;
  return sum;
}

// n random points in the box [-0.5, 0.5]^3 with random unit normals.
std::pair<std::vector<glm::dvec3>, std::vector<glm::dvec3>> randomPoints(int n,
                                                                         std::uint64_t seed) {
  Rng rng(seed);
  std::vector<glm::dvec3> p(n), q(n);
  for (int i = 0; i < n; ++i) {
    p[i] = {rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
    glm::dvec3 v;
    do {
      v = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    } while (glm::length(v) < 0.1 || glm::length(v) > 1.0);
    q[i] = glm::normalize(v);
  }
  return {std::move(p), std::move(q)};
}

// A random histogram: non-negative bins summing to 1, a quarter of them zero.
AdHistogram randomHistogram(Rng& rng) {
  AdHistogram h;
  h.bins.resize(kAdBins);
  double sum = 0.0;
  for (float& v : h.bins) {
    v = rng.uniform() < 0.25 ? 0.0f : static_cast<float>(rng.uniform());
    sum += v;
  }
  for (float& v : h.bins)
    v = static_cast<float>(v / sum);
  return h;
}

AdHistogram histogramWith(std::vector<std::pair<int, float>> mass) {
  AdHistogram h;
  h.bins.assign(kAdBins, 0.0f);
  for (const auto& [bin, value] : mass)
    h.bins[bin] = value;
  return h;
}

mesh::TriangleMesh buildMesh(mesh::RawMesh raw) {
  Result<mesh::TriangleMesh> m = mesh::buildTriangleMesh(std::move(raw));
  EXPECT_TRUE(m.ok()) << m.error().message;
  return m.ok() ? std::move(m).value() : mesh::TriangleMesh{};
}

// The box [-h, h] as 12 outward triangles.
mesh::TriangleMesh boxMesh(const glm::vec3& h) {
  mesh::RawMesh raw;
  for (int i = 0; i < 8; ++i)
    raw.positions.push_back({(i & 1) ? h.x : -h.x, (i & 2) ? h.y : -h.y, (i & 4) ? h.z : -h.z});
  const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                 {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    raw.triangles.push_back({f[0], f[1], f[2]});
    raw.triangles.push_back({f[0], f[2], f[3]});
  }
  return buildMesh(std::move(raw));
}

// A latitude-longitude sphere of radius 1 (48 slices, 24 stacks).
mesh::TriangleMesh sphereMesh() {
  constexpr int kSlices = 48, kStacks = 24;
  mesh::RawMesh raw;
  raw.positions.push_back({0, 0, 1});
  for (int s = 1; s < kStacks; ++s) {
    const double theta = std::numbers::pi * s / kStacks;
    for (int k = 0; k < kSlices; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / kSlices;
      raw.positions.push_back({static_cast<float>(std::sin(theta) * std::cos(phi)),
                               static_cast<float>(std::sin(theta) * std::sin(phi)),
                               static_cast<float>(std::cos(theta))});
    }
  }
  raw.positions.push_back({0, 0, -1});
  const std::uint32_t south = static_cast<std::uint32_t>(raw.positions.size() - 1);
  auto ring = [](int s, int k) {
    return static_cast<std::uint32_t>(1 + (s - 1) * kSlices + (k % kSlices));
  };
  for (int k = 0; k < kSlices; ++k) {
    raw.triangles.push_back({0, ring(1, k), ring(1, k + 1)});
    raw.triangles.push_back({south, ring(kStacks - 1, k + 1), ring(kStacks - 1, k)});
  }
  for (int s = 1; s + 1 < kStacks; ++s) {
    for (int k = 0; k < kSlices; ++k) {
      raw.triangles.push_back({ring(s, k), ring(s + 1, k), ring(s + 1, k + 1)});
      raw.triangles.push_back({ring(s, k), ring(s + 1, k + 1), ring(s, k + 1)});
    }
  }
  return buildMesh(std::move(raw));
}

implicit::ModelTransform normalizing(const mesh::TriangleMesh& m) {
  Result<implicit::ModelTransform> t = abstraction::normalizingTransform(m.bbox);
  EXPECT_TRUE(t.ok());
  return t.ok() ? *t : implicit::ModelTransform{};
}

AdHistogram meshHistogram(const mesh::TriangleMesh& m, std::uint64_t seed) {
  AdOptions o;
  o.seed = seed;
  Result<AdHistogram> h = meshAdHistogram(m, normalizing(m), o);
  EXPECT_TRUE(h.ok()) << h.error().message;
  return h.ok() ? std::move(h).value() : AdHistogram{};
}

// A one-level spectrum whose only element is the positive box [-h, h] (identity frame).
implicit::Spectrum boxSpectrum(const glm::dvec3& h) {
  implicit::Spectrum s;
  s.bbox.min = -h;
  s.bbox.max = h;
  implicit::Element e;
  e.subvolume = implicit::Subvolume::fromPrimitive(implicit::Primitive::box({}, h));
  s.levels.push_back({{e}});
  return s;
}

TEST(AdHistogram, TwoPointsFillOneKnownBin) {
  // Distance 0.3 -> distance bin floor(0.3 * 128) = floor(38.4) = 38; |n0 . n1| = 0.8 -> angle bin
  // floor(0.8 * 32) = floor(25.6) = 25. Both ordered pairs fall there, so that bin holds 1.
  const std::vector<glm::dvec3> p = {{0.1, 0.2, 0.0}, {0.1, 0.2, 0.3}};
  const std::vector<glm::dvec3> n = {{0, 0, 1}, {0, 0.6, 0.8}};
  Result<AdHistogram> h = computeAdHistogram(p, n, 1);
  ASSERT_TRUE(h.ok()) << h.error().message;
  ASSERT_EQ(h->bins.size(), static_cast<std::size_t>(kAdBins));
  EXPECT_EQ(h->at(38, 25), 1.0f);
  EXPECT_EQ(nonZeroBins(*h), 1);
  // Perpendicular normals give |n0 . n1| = 0: angle bin 0; a zero normal too.
  const std::vector<glm::dvec3> across = {{1, 0, 0}, {0, 1, 0}};
  Result<AdHistogram> perpendicular = computeAdHistogram(p, across, 1);
  ASSERT_TRUE(perpendicular.ok());
  EXPECT_EQ(perpendicular->at(38, 0), 1.0f);
  const std::vector<glm::dvec3> none = {{0, 0, 0}, {0, 1, 0}};
  Result<AdHistogram> zero = computeAdHistogram(p, none, 1);
  ASSERT_TRUE(zero.ok());
  EXPECT_EQ(zero->at(38, 0), 1.0f);
}

TEST(AdHistogram, ThreeCollinearPointsWithParallelNormals) {
  // Points at x = 0, 0.2, 0.6 with the same normal: |n . n| = 1 is the upper end of the angle
  // range, so the last angle bin (31). Distances 0.2, 0.4, 0.6 -> bins floor(25.6) = 25,
  // floor(51.2) = 51, floor(76.8) = 76; each unordered pair is 2 of the 6 ordered pairs: 1/3.
  const std::vector<glm::dvec3> p = {{0, 0, 0}, {0.2, 0, 0}, {0.6, 0, 0}};
  const std::vector<glm::dvec3> n(3, glm::dvec3(0, 1, 0));
  Result<AdHistogram> h = computeAdHistogram(p, n, 1);
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_FLOAT_EQ(h->at(25, 31), 1.0f / 3.0f);
  EXPECT_FLOAT_EQ(h->at(51, 31), 1.0f / 3.0f);
  EXPECT_FLOAT_EQ(h->at(76, 31), 1.0f / 3.0f);
  EXPECT_EQ(nonZeroBins(*h), 3);
  // Antiparallel normals have |n . n'| = 1 too: the same histogram.
  const std::vector<glm::dvec3> alternating = {{0, 1, 0}, {0, -1, 0}, {0, 1, 0}};
  Result<AdHistogram> flipped = computeAdHistogram(p, alternating, 1);
  ASSERT_TRUE(flipped.ok());
  EXPECT_EQ(flipped->bins, h->bins);
}

TEST(AdHistogram, DistancesAtOrBeyondOneGoToTheLastBin) {
  // Pairs: (0, 1) at distance exactly 1 with |n . n| = 1; (0, 2) at distance 5 and (1, 2) at
  // distance 4, both with the zero normal (angle bin 0). All are at or past the upper end of the
  // distance range: bin 127. So (127, 31) holds 1/3 and (127, 0) holds 2/3.
  const std::vector<glm::dvec3> p = {{0, 0, 0}, {1, 0, 0}, {5, 0, 0}};
  const std::vector<glm::dvec3> n = {{1, 0, 0}, {-1, 0, 0}, {0, 0, 0}};
  Result<AdHistogram> h = computeAdHistogram(p, n, 1);
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_FLOAT_EQ(h->at(127, 31), 1.0f / 3.0f);
  EXPECT_FLOAT_EQ(h->at(127, 0), 2.0f / 3.0f);
  EXPECT_EQ(nonZeroBins(*h), 2);
  // A coordinate far beyond the float range (clamped to 1e30) is still just "far": last bin,
  // with no NaN anywhere.
  const std::vector<glm::dvec3> huge = {{0, 0, 0}, {1e300, -1e300, 0}};
  Result<AdHistogram> far = computeAdHistogram(huge, std::span(n).first(2), 1);
  ASSERT_TRUE(far.ok());
  EXPECT_EQ(far->at(127, 31), 1.0f);
}

TEST(AdHistogram, SumsToOneAndEveryBinIsAPairCountOverThePairs) {
  // 2048 random points: the counts are integers over n (n - 1) / 2 unordered pairs, so every bin
  // times that number is an integer (to float rounding) and they add up to 1.
  auto [p, n] = randomPoints(kAdSamples, 7);
  Result<AdHistogram> h = computeAdHistogram(p, n, 2);
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_NEAR(binSum(*h), 1.0, 1e-5);
  const double pairs = kAdSamples * (kAdSamples - 1) / 2.0;
  for (float v : h->bins) {
    EXPECT_GE(v, 0.0f);
    const double c = v * pairs;
    EXPECT_NEAR(c, std::round(c), 1e-3 + 1e-6 * c);  // float rounding: 6e-8 relative
  }
}

TEST(AdHistogram, IndependentOfTheThreadCount) {
  // Integer counting: the same bits for 1, 2, 3 and 8 threads (3 splits the rows unevenly; 8 on
  // a small set gives some threads a handful of rows), and for 0 (hardware concurrency).
  for (int size : {kAdSamples, 37}) {
    auto [p, n] = randomPoints(size, 11);
    Result<AdHistogram> one = computeAdHistogram(p, n, 1);
    ASSERT_TRUE(one.ok());
    for (int threads : {2, 3, 8, 0, 100}) {
      Result<AdHistogram> other = computeAdHistogram(p, n, threads);
      ASSERT_TRUE(other.ok());
      EXPECT_EQ(other->bins, one->bins) << size << " points, " << threads << " threads";
    }
  }
}

TEST(AdHistogram, IndependentOfThePointOrder) {
  // The histogram is defined over the set of ordered pairs, so permuting the points changes
  // nothing. Reversing them also changes which pairs are computed as (i, j) or (j, i) and which
  // fall in the four-wide part of a row or in its scalar tail (row lengths change parity), so
  // equal bits also show that both paths and both orders bin a pair identically.
  auto [p, n] = randomPoints(1001, 13);
  Result<AdHistogram> forward = computeAdHistogram(p, n, 2);
  std::reverse(p.begin(), p.end());
  std::reverse(n.begin(), n.end());
  Result<AdHistogram> backward = computeAdHistogram(p, n, 2);
  ASSERT_TRUE(forward.ok());
  ASSERT_TRUE(backward.ok());
  EXPECT_EQ(forward->bins, backward->bins);
  // A rotation by one position moves every point to another row length modulo 4.
  std::rotate(p.begin(), p.begin() + 1, p.end());
  std::rotate(n.begin(), n.begin() + 1, n.end());
  Result<AdHistogram> rotated = computeAdHistogram(p, n, 1);
  ASSERT_TRUE(rotated.ok());
  EXPECT_EQ(forward->bins, rotated->bins);
}

TEST(AdHistogram, MatchesAReferenceCountOverOrderedPairs) {
  // The definition, literally: every ordered pair i != j, binned in double precision. The engine
  // bins in float, so a pair within float rounding of a bin edge may land in the neighbouring bin;
  // with 300 points (89,700 ordered pairs) that happens to a few pairs at most, so the L1
  // difference is at most a few pairs' mass (10 ordered pairs allowed), while a counting or
  // indexing error would move whole rows.
  constexpr int kN = 300;
  auto [p, n] = randomPoints(kN, 5);
  std::vector<double> ref(kAdBins, 0.0);
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      if (i == j) continue;
      const int x = std::min(static_cast<int>(glm::length(p[i] - p[j]) * kAdDistanceBins),
                             kAdDistanceBins - 1);
      const int y = std::min(static_cast<int>(std::fabs(glm::dot(n[i], n[j])) * kAdAngleBins),
                             kAdAngleBins - 1);
      ref[x * kAdAngleBins + y] += 1.0 / (kN * (kN - 1.0));
    }
  }
  Result<AdHistogram> h = computeAdHistogram(p, n, 3);
  ASSERT_TRUE(h.ok());
  double l1 = 0.0;
  for (int b = 0; b < kAdBins; ++b)
    l1 += std::fabs(h->bins[b] - ref[b]);
  EXPECT_LE(l1, 10.0 / (kN * (kN - 1.0)));
}

TEST(AdDistance, ZeroOnIdenticalSymmetricAndTriangleInequality) {
  // D is a sum of Euclidean norms of row differences: a metric (D(a, a) = 0, symmetry, triangle
  // inequality per row and so for the sum), at most 2 for histograms of total mass 1.
  Rng rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const AdHistogram a = randomHistogram(rng);
    const AdHistogram b = randomHistogram(rng);
    const AdHistogram c = randomHistogram(rng);
    EXPECT_EQ(adDistance(a, a), 0.0);
    EXPECT_EQ(adDistance(a, b), adDistance(b, a));
    EXPECT_GT(adDistance(a, b), 0.0);
    EXPECT_LE(adDistance(a, c), adDistance(a, b) + adDistance(b, c) + 1e-12);
    EXPECT_LE(adDistance(a, b), 2.0);
  }
}

TEST(AdDistance, HandComputedValues) {
  // a: all mass at (0, 0). b: 0.5 at (0, 1) and 0.5 at (3, 0). Row 0 differs by (1, -0.5):
  // sqrt(1.25); row 3 by 0.5. D = sqrt(1.25) + 0.5.
  const AdHistogram a = histogramWith({{0, 1.0f}});
  const AdHistogram b = histogramWith({{1, 0.5f}, {3 * kAdAngleBins, 0.5f}});
  EXPECT_DOUBLE_EQ(adDistance(a, b), std::sqrt(1.25) + 0.5);
  // Mass in different rows only: each row contributes its whole mass, D = 1 + 1 = 2, the upper
  // bound.
  const AdHistogram c = histogramWith({{5 * kAdAngleBins + 5, 1.0f}});
  EXPECT_DOUBLE_EQ(adDistance(a, c), 2.0);
  // Same row, different angle bins: sqrt(1 + 1).
  const AdHistogram d = histogramWith({{7, 1.0f}});
  EXPECT_DOUBLE_EQ(adDistance(a, d), std::sqrt(2.0));
  // Wrong sizes have no distance.
  EXPECT_TRUE(std::isnan(adDistance(a, AdHistogram{})));
  EXPECT_TRUE(std::isnan(adDistance(AdHistogram{}, a)));
}

TEST(AdHistogram, CubeAndSphereDifferWhileSeedsAgree) {
  // A cube's triangle normals are axis-aligned, so |n_i . n_j| is exactly 0 or 1: all mass in
  // angle bins 0 and 31. On a sphere |n_i . n_j| = |1 - 2 (d / diameter)^2| varies with the
  // distance, so its mass spreads over all angle bins along that curve. Two seeds of the same
  // mesh differ only by sampling noise, which the stratified (systematic) sampler keeps small:
  // every triangle gets the same number of samples whatever the seed. Measured over seeds 1..10
  // (against seed + 100): same mesh at most 0.016 (cube) and 0.008 (sphere); cube vs sphere at
  // least 0.944. The thresholds 0.05 and 0.6 leave a margin of 3 and 1.5 to those values and
  // sit an order of magnitude apart.
  const mesh::TriangleMesh cube = boxMesh(glm::vec3(1.0f));
  const mesh::TriangleMesh sphere = sphereMesh();
  const AdHistogram cube1 = meshHistogram(cube, 1);
  const AdHistogram cube2 = meshHistogram(cube, 2);
  const AdHistogram sphere1 = meshHistogram(sphere, 1);
  const AdHistogram sphere2 = meshHistogram(sphere, 2);
  ASSERT_FALSE(cube1.empty());
  ASSERT_FALSE(sphere1.empty());
  double cube_mass = 0.0, sphere_mass = 0.0;
  for (int x = 0; x < kAdDistanceBins; ++x) {
    cube_mass += cube1.at(x, 0) + cube1.at(x, kAdAngleBins - 1);
    sphere_mass += sphere1.at(x, 0) + sphere1.at(x, kAdAngleBins - 1);
  }
  EXPECT_NEAR(cube_mass, 1.0, 1e-5);
  EXPECT_LT(sphere_mass, 0.2);        // 2 of 32 angle bins, which the curve crosses steeply
  EXPECT_NE(cube1.bins, cube2.bins);  // the seeds do give other samples
  EXPECT_LT(adDistance(cube1, cube2), 0.05);
  EXPECT_LT(adDistance(sphere1, sphere2), 0.05);
  EXPECT_GT(adDistance(cube1, sphere1), 0.6);
  EXPECT_GT(adDistance(cube2, sphere2), 0.6);
}

TEST(AdHistogram, LevelOfABoxSpectrumMatchesTheBoxMesh) {
  // A box of half extents proportional to (3, 2, 1), scaled to diagonal 1 (its own normalized
  // frame). The one-box spectrum's level 1 is that box; tessellated at resolution 96 its faces are
  // exact planes and only the edges are chamfered, by less than a cell (1/96 of the longest side),
  // so its histogram differs from the mesh's by a little more than sampling noise. Measured over
  // seeds 1..10: level vs mesh at most 0.076 (mesh vs mesh with another seed: 0.022), while the
  // level vs the cube, a box of another shape, is at least 0.348 and vs the sphere 0.848. The
  // threshold 0.15 is twice the first and under half the second.
  const glm::dvec3 h = glm::dvec3(3, 2, 1) / (2.0 * std::sqrt(14.0));
  const mesh::TriangleMesh box = boxMesh(glm::vec3(h));
  const implicit::Spectrum spectrum = boxSpectrum(h);
  Result<AdHistogram> level = levelAdHistogram(spectrum, 1);
  ASSERT_TRUE(level.ok()) << level.error().message;
  EXPECT_NEAR(binSum(*level), 1.0, 1e-5);
  const AdHistogram mesh1 = meshHistogram(box, 1);
  const AdHistogram mesh2 = meshHistogram(box, 2);
  EXPECT_LT(adDistance(*level, mesh1), 0.15);
  EXPECT_LT(adDistance(*level, mesh2), 0.15);
  // And it is far from another box's and from a sphere's.
  EXPECT_GT(adDistance(*level, meshHistogram(boxMesh(glm::vec3(1.0f)), 1)), 0.3);
  EXPECT_GT(adDistance(*level, meshHistogram(sphereMesh(), 1)), 0.6);
}

TEST(AdHistogram, RefusesBadInput) {
  const std::vector<glm::dvec3> two = {{0, 0, 0}, {0.5, 0, 0}};
  const std::vector<glm::dvec3> up(2, glm::dvec3(0, 0, 1));
  EXPECT_EQ(computeAdHistogram(std::span(two).first(1), std::span(up).first(1)).error().code,
            ErrorCode::kInvalidArgument);  // one point has no pair
  EXPECT_EQ(computeAdHistogram(two, std::span(up).first(1)).error().code,
            ErrorCode::kInvalidArgument);  // sizes differ
  std::vector<glm::dvec3> bad = two;
  bad[1].y = NAN;
  Result<AdHistogram> nan = computeAdHistogram(bad, up);
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(nan.error().message.find("position 1"), std::string::npos);
  bad = up;
  bad[0].z = INFINITY;
  Result<AdHistogram> inf = computeAdHistogram(two, bad);
  ASSERT_FALSE(inf.ok());
  EXPECT_NE(inf.error().message.find("normal 0"), std::string::npos);
  EXPECT_EQ(computeAdHistogram(two, up, -1).error().code, ErrorCode::kInvalidArgument);

  // Options out of range: each error names the option.
  const mesh::TriangleMesh cube = boxMesh(glm::vec3(1.0f));
  const implicit::Spectrum spectrum = boxSpectrum(glm::dvec3(0.3, 0.2, 0.1));
  auto expectRefused = [&](const AdOptions& o, const std::string& name) {
    Result<AdHistogram> m = meshAdHistogram(cube, normalizing(cube), o);
    ASSERT_FALSE(m.ok()) << name;
    EXPECT_EQ(m.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(m.error().message.find(name), std::string::npos) << m.error().message;
    Result<AdHistogram> l = levelAdHistogram(spectrum, 1, o);
    ASSERT_FALSE(l.ok()) << name;
    EXPECT_NE(l.error().message.find(name), std::string::npos) << l.error().message;
  };
  AdOptions o;
  o.samples = 1;
  expectRefused(o, "samples");
  o.samples = kAdMaxPoints + 1;
  expectRefused(o, "samples");
  o = {};
  o.resolution = 15;
  expectRefused(o, "resolution");
  o.resolution = 513;
  expectRefused(o, "resolution");
  o = {};
  o.threads = -1;
  expectRefused(o, "threads");

  // Levels outside 1..levelCount(), and a transform of zero scale for the mesh.
  EXPECT_EQ(levelAdHistogram(spectrum, 0).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(levelAdHistogram(spectrum, 2).error().code, ErrorCode::kInvalidArgument);
  implicit::ModelTransform degenerate;
  degenerate.scale = 0.0;
  EXPECT_EQ(meshAdHistogram(cube, degenerate).error().code, ErrorCode::kInvalidArgument);
  // A level with no surface at the resolution: a slab 2e-5 thick. The grid is centred on it with
  // 3 cells of about 1.25 / 16 across it, so its vertices lie 0.5 and 1.5 cells from the slab's
  // middle: none inside, no cell edge changes sign, and tessellate finds no surface (kEmpty).
  Result<AdHistogram> thin =
      levelAdHistogram(boxSpectrum(glm::dvec3(0.5, 0.5, 1e-5)), 1, AdOptions{.resolution = 16});
  ASSERT_FALSE(thin.ok());
  EXPECT_EQ(thin.error().code, ErrorCode::kEmpty);
}

}  // namespace
}  // namespace coab::coabstraction
