// Tests of the mesh bounds-and-area reduction (coab/gpu/mesh_reduce.h): the CPU twin against
// hand-computed values, and the GPU kernels against the CPU twin on random meshes (sizes at the
// workgroup boundaries, and large enough to need several position bindings and more than 65,535
// workgroups), adversarial coordinates, invalid input, and determinism.
//
// Tolerances (see mesh_reduce.h): bounds are compared for exact equality: both sides take min
// and max of the same float32 values, which involves no rounding. Areas are compared to a
// relative 1e-5: the GPU computes each triangle's area in float32 (a few ulps of 2^-24) and adds
// the areas in a tree of depth at most log2(n) + K + a few (about 35 at 5M triangles), each
// addition rounding by at most 2^-24 relative (all terms are positive, so relative errors do not
// grow through cancellation): about 35 * 6e-8 = 2e-6 worst case, well under 1e-5. The CPU twin
// sums doubles (error near 1e-16 * n, negligible).
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "coab/gpu/mesh_reduce.h"
#include "coab/mesh/triangle_mesh.h"
#include "gpu/gpu_test_support.h"

namespace coab::gpu {
namespace {

using testing::GpuTest;

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;
};

// splitmix64 (Steele, Lea, Flood 2014): small, well mixed, and deterministic across platforms,
// unlike std:: distributions. Written out in the loops below: the 5M-triangle test generates
// 51M numbers, and calls are expensive in Debug builds.
constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;
inline std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// `triangles` triangles with random corners among `vertices` random points in [lo, hi]^3
// (24 random bits per coordinate).
Mesh randomMesh(std::size_t vertices, std::size_t triangles, std::uint64_t seed, float lo = -10.0f,
                float hi = 10.0f) {
  Mesh mesh;
  mesh.positions.resize(vertices);
  mesh.triangles.resize(triangles);
  std::uint64_t state = seed;
  float* coordinates = &mesh.positions.data()->x;  // glm::vec3 is three tightly packed floats
  const float scale = (hi - lo) * 0x1p-24f;
  for (std::size_t i = 0; i < 3 * vertices; ++i) {
    coordinates[i] = lo + scale * static_cast<float>(mix(state += kGolden) >> 40);
  }
  std::uint32_t* indices = &mesh.triangles.data()->x;
  for (std::size_t i = 0; i < 3 * triangles; ++i) {
    indices[i] = static_cast<std::uint32_t>(mix(state += kGolden) % vertices);
  }
  return mesh;
}

MeshBoundsArea cpu(const Mesh& mesh) {
  auto result = reduceMeshBoundsAreaCpu(mesh.positions, mesh.triangles);
  EXPECT_TRUE(result.ok()) << result.error().message;
  return result.ok() ? *result : MeshBoundsArea{};
}

void expectAgree(const MeshBoundsArea& gpu, const MeshBoundsArea& expected) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(gpu.min[k], expected.min[k]) << "min axis " << k;
    EXPECT_EQ(gpu.max[k], expected.max[k]) << "max axis " << k;
  }
  if (expected.area == 0.0) {
    EXPECT_EQ(gpu.area, 0.0);
  } else {
    EXPECT_LE(std::abs(gpu.area - expected.area), 1e-5 * expected.area)
        << "gpu " << gpu.area << " cpu " << expected.area;
  }
}

class MeshReduceTest : public GpuTest {
 protected:
  MeshReducer reducer(const MeshReduceTuning& tuning = {}) {
    auto made = MeshReducer::create(context(), tuning);
    EXPECT_TRUE(made.ok()) << made.error().message;
    return std::move(made).value();
  }
  MeshBoundsArea gpu(const MeshReducer& r, const Mesh& mesh, MeshReduceStats* stats = nullptr) {
    auto result = r.reduce(mesh.positions, mesh.triangles, stats);
    EXPECT_TRUE(result.ok()) << result.error().message;
    return result.ok() ? *result : MeshBoundsArea{};
  }
};

// ---------------------------------------------------------------------------------------------
// The CPU twin (the specification), against values computed by hand.

TEST(MeshReduceCpu, HandComputedBoundsAndArea) {
  // Two right triangles with legs (2, 3) and (4, 1): areas 3 and 2. Vertex 5 at (100, 100, 100)
  // belongs to no triangle, so the bounds ignore it.
  const std::vector<glm::vec3> positions = {{0, 0, 0}, {2, 0, 0},       {0, 3, 0}, {-1, 0, 5},
                                            {3, 0, 5}, {100, 100, 100}, {-1, 1, 5}};
  const std::vector<glm::uvec3> triangles = {{0, 1, 2}, {3, 4, 6}};
  auto result = reduceMeshBoundsAreaCpu(positions, triangles);
  ASSERT_TRUE(result.ok()) << result.error().message;
  EXPECT_EQ(result->min, glm::dvec3(-1, 0, 0));
  EXPECT_EQ(result->max, glm::dvec3(3, 3, 5));
  EXPECT_DOUBLE_EQ(result->area, 5.0);
}

TEST(MeshReduceCpu, AgreesWithTheMeshLayersDefinitions) {
  // The twin's bounds and area are those buildTriangleMesh stores (TriangleMesh::bbox and
  // surface_area, both in double): the same definitions. Triangle i uses vertices 3i, 3i+1,
  // 3i+2 at random points, so every vertex is referenced and (with probability ~1) no triangle
  // is degenerate: finalization keeps everything.
  Mesh random = randomMesh(3'000, 1'000, 77);
  for (std::uint32_t i = 0; i < 1'000; ++i)
    random.triangles[i] = {3 * i, 3 * i + 1, 3 * i + 2};
  mesh::RawMesh raw;
  raw.positions = random.positions;
  raw.triangles = random.triangles;
  auto built = mesh::buildTriangleMesh(raw);
  ASSERT_TRUE(built.ok()) << built.error().message;
  ASSERT_EQ(built->triangleCount(), random.triangles.size());
  const MeshBoundsArea twin = cpu(random);
  EXPECT_EQ(twin.min, built->bbox.min);
  EXPECT_EQ(twin.max, built->bbox.max);
  EXPECT_NEAR(twin.area, built->surface_area, 1e-12 * twin.area);
  double sum = 0.0;
  for (const glm::uvec3& t : random.triangles) {
    sum += mesh::triangleArea(random.positions[t.x], random.positions[t.y], random.positions[t.z]);
  }
  EXPECT_EQ(twin.area, sum);  // the same formula, term for term, in the same order
}

TEST(MeshReduceCpu, ErrorsNameTheFirstBadTriangle) {
  const std::vector<glm::vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  auto empty = reduceMeshBoundsAreaCpu(positions, {});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::kEmpty);

  const std::vector<glm::uvec3> out_of_range = {{0, 1, 2}, {0, 3, 1}, {7, 0, 1}};
  auto bad = reduceMeshBoundsAreaCpu(positions, out_of_range);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(bad.error().message, "triangle 1: vertex index 3 out of range (3 vertices)");

  std::vector<glm::vec3> nan_positions = positions;
  nan_positions[2].y = std::numeric_limits<float>::quiet_NaN();
  auto nan = reduceMeshBoundsAreaCpu(nan_positions, std::vector<glm::uvec3>{{0, 1, 2}});
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error().message, "triangle 0: vertex 2 has a non-finite coordinate");
}

// ---------------------------------------------------------------------------------------------
// GPU against the CPU twin on random meshes.

TEST_F(MeshReduceTest, RandomMeshesAtWorkgroupBoundaries) {
  // With 64 invocations folding 4 triangles each, a workgroup covers 256 triangles: 255, 256
  // and 257 are one group short, exactly one, and one triangle into a second group. The default
  // tuning (128 x 4 = 512 per group) sees them as one partial group. 1 is the smallest mesh.
  const MeshReducer small_groups = reducer({.workgroup_size = 64, .items_per_invocation = 4});
  const MeshReducer defaults = reducer();
  for (std::size_t n : {1u, 255u, 256u, 257u, 511u, 512u, 513u}) {
    SCOPED_TRACE("triangles " + std::to_string(n));
    const Mesh mesh = randomMesh(n + 2, n, 1000 + n);
    const MeshBoundsArea expected = cpu(mesh);
    MeshReduceStats stats;
    expectAgree(gpu(small_groups, mesh, &stats), expected);
    EXPECT_EQ(stats.pass1_groups, (n + 255) / 256);
    expectAgree(gpu(defaults, mesh), expected);
  }
}

TEST_F(MeshReduceTest, RandomMesh100kTriangles) {
  const Mesh mesh = randomMesh(50'000, 100'000, 42);
  MeshReduceStats stats;
  expectAgree(gpu(reducer(), mesh, &stats), cpu(mesh));
  EXPECT_GE(stats.combine_levels, 1u);  // 100k / 512 = 196 partials: a second pass is needed
}

TEST_F(MeshReduceTest, SmallBindingsSplitPositionsAndTrianglesWithSameResultBits) {
  // 1,000-vertex bindings (12,000 bytes) for 3,500 vertices: 4 position pages, the most the
  // kernel has; 1,000-triangle chunks: 100 chunks; at most 3 groups per dispatch: each chunk's
  // 8 groups (64 x 2 per group) take 3 dispatches. The values agree with the CPU, and the bits
  // agree with an unsplit run of the same tuning on the same pages: splitting dispatches does
  // not change the reduction tree.
  const Mesh mesh = randomMesh(3'500, 100'000, 7, -1000.0f, 3.0f);
  MeshReduceTuning tuning{
      .workgroup_size = 64, .items_per_invocation = 2, .max_binding_bytes = 12'000};
  MeshReduceStats unsplit_stats;
  const MeshBoundsArea unsplit = gpu(reducer(tuning), mesh, &unsplit_stats);
  tuning.max_groups_per_dispatch = 3;
  MeshReduceStats stats;
  const MeshBoundsArea split = gpu(reducer(tuning), mesh, &stats);
  expectAgree(split, cpu(mesh));
  EXPECT_EQ(stats.position_pages, 4u);
  EXPECT_EQ(stats.triangle_chunks, 100u);
  EXPECT_EQ(stats.pass1_groups, 800u);
  EXPECT_GE(stats.dispatches, 300u);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(split.area), std::bit_cast<std::uint64_t>(unsplit.area));
  EXPECT_EQ(split.min, unsplit.min);
  EXPECT_EQ(split.max, unsplit.max);

  // One vertex more than 4 pages hold is refused, not truncated.
  Mesh too_many = mesh;
  too_many.positions.resize(4'001, glm::vec3(0.0f));
  auto refused = reducer(tuning).reduce(too_many.positions, too_many.triangles);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::kLimitExceeded);
}

TEST_F(MeshReduceTest, RepeatedRunsGiveTheSameBits) {
  // A fixed tree and no float atomics: the same input gives the same bits every time.
  const Mesh mesh = randomMesh(20'000, 60'000, 99);
  const MeshReducer r = reducer();
  const MeshBoundsArea first = gpu(r, mesh);
  for (int run = 0; run < 3; ++run) {
    const MeshBoundsArea again = gpu(r, mesh);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(again.area), std::bit_cast<std::uint64_t>(first.area));
    EXPECT_EQ(again.min, first.min);
    EXPECT_EQ(again.max, first.max);
  }
}

TEST_F(MeshReduceTest, FiveMillionTrianglesOverDeviceLimits) {
  // 5M triangles over 12M vertices: the positions (144 MB) exceed one 128 MiB binding (the
  // Vulkan minimum of maxStorageBufferRange, and lavapipe's value), and with one triangle per
  // invocation of 64-wide groups pass 1 needs 78,125 workgroups, more than the 65,535 one
  // dispatch may have on lavapipe (the Vulkan minimum). Devices with larger limits need fewer
  // pages and dispatches; the stats checks adapt to the device's limits.
  const std::size_t kVertices = 12'000'000, kTriangles = 5'000'000;
  const Mesh mesh = randomMesh(kVertices, kTriangles, 5);
  const MeshReduceTuning tuning{.workgroup_size = 64, .items_per_invocation = 1};
  MeshReduceStats stats;
  expectAgree(gpu(reducer(tuning), mesh, &stats), cpu(mesh));

  const DeviceLimits& limits = context().limits();
  const std::uint64_t binding =
      std::min(limits.max_storage_buffer_range, limits.max_memory_allocation_size);
  EXPECT_EQ(stats.position_pages,
            (kVertices * 12 + (binding / 12) * 12 - 1) / ((binding / 12) * 12));
  EXPECT_EQ(stats.pass1_groups, (kTriangles + 63) / 64);
  EXPECT_GE(stats.dispatches, stats.pass1_groups / limits.max_compute_work_group_count[0] + 1);
  EXPECT_LE(stats.largest_binding_bytes, limits.max_storage_buffer_range);
  if (binding == std::uint64_t{1} << 27) {
    EXPECT_EQ(stats.position_pages, 2u);  // lavapipe and other minimum-limit devices
  }
}

// ---------------------------------------------------------------------------------------------
// Adversarial inputs.

TEST_F(MeshReduceTest, AllCornersAtOnePoint) {
  // Every corner of every triangle is (3, -2, 5): the bounds are that point and the area is 0.
  Mesh mesh;
  mesh.positions.assign(10, glm::vec3(3.0f, -2.0f, 5.0f));
  for (std::uint32_t i = 0; i < 1000; ++i)
    mesh.triangles.push_back({i % 10, (i + 3) % 10, (i * 7) % 10});
  const MeshBoundsArea result = gpu(reducer(), mesh);
  EXPECT_EQ(result.min, glm::dvec3(3, -2, 5));
  EXPECT_EQ(result.max, glm::dvec3(3, -2, 5));
  EXPECT_EQ(result.area, 0.0);
  expectAgree(result, cpu(mesh));
}

TEST_F(MeshReduceTest, HugeCoordinatesNearTheFloatLimit) {
  // Corners at +-3e38: edge vectors (6e38) overflow float32 and the area (2e77) is far beyond
  // it; the kernel halves the corners and keeps the area as mantissa and exponent.
  // Triangle 0 is right-angled with legs 2h: area 2h^2. Triangle 1 has edges u = (0, 2h, h) and
  // v = (-2h, 2h, 0), u x v = (-2h^2, -2h^2, 4h^2), |u x v| = sqrt(24) h^2: area sqrt(6) h^2.
  const float h = 3e38f;
  Mesh mesh;
  mesh.positions = {{-h, -h, 0}, {h, -h, 0}, {-h, h, 0}, {h, h, h}};
  mesh.triangles = {{0, 1, 2}, {1, 3, 2}};
  const MeshBoundsArea expected = cpu(mesh);
  const double hd = h;
  EXPECT_NEAR(expected.area, (2.0 + std::sqrt(6.0)) * hd * hd, 1e-14 * expected.area);
  expectAgree(gpu(reducer(), mesh), expected);
  EXPECT_EQ(expected.max, glm::dvec3(h, h, h));
}

TEST_F(MeshReduceTest, TinyCoordinates) {
  // A random mesh scaled into [0, 1e-30]^3: areas near 1e-61, below float32's smallest normal
  // (1.2e-38) and even its denormals; the exponent is carried separately, so relative accuracy
  // is that of any other mesh.
  Mesh mesh = randomMesh(1'000, 5'000, 11, 0.0f, 1.0f);
  for (glm::vec3& p : mesh.positions)
    p *= 1e-30f;
  const MeshBoundsArea expected = cpu(mesh);
  ASSERT_GT(expected.area, 0.0);
  ASSERT_LT(expected.area, 1e-55);
  expectAgree(gpu(reducer(), mesh), expected);
}

TEST_F(MeshReduceTest, DenormalCoordinatesKeepExactBounds) {
  // Corners with denormal coordinates (below 1.2e-38), which devices may flush to zero in
  // arithmetic. The bounds compare float bits as integers, so they stay exact, sign of zero
  // included in the ordering (-0 < +0, both equal to 0.0 as doubles). The area, about 1e-80,
  // is under the 2^-60-of-the-edge-scale cut or flushed: the GPU may report 0 for it.
  const float d = std::numeric_limits<float>::denorm_min();
  Mesh mesh;
  mesh.positions = {{d, 0.0f, -0.0f}, {-7 * d, 3 * d, 0.0f}, {5 * d, -2 * d, 1e-39f}};
  mesh.triangles = {{0, 1, 2}};
  const MeshBoundsArea expected = cpu(mesh);
  const MeshBoundsArea result = gpu(reducer(), mesh);
  EXPECT_EQ(result.min, expected.min);
  EXPECT_EQ(result.max, expected.max);
  EXPECT_EQ(result.min.x, -7.0 * static_cast<double>(d));
  EXPECT_LE(std::abs(result.area - expected.area), 1e-70);
}

TEST_F(MeshReduceTest, NegativeCoordinates) {
  // Everything in [-5000, -4000]^3: the bounds' signs and the key ordering of negative floats.
  const Mesh mesh = randomMesh(2'000, 10'000, 13, -5000.0f, -4000.0f);
  const MeshBoundsArea expected = cpu(mesh);
  EXPECT_LT(expected.max.x, -4000.0 + 1.0);
  expectAgree(gpu(reducer(), mesh), expected);
}

TEST_F(MeshReduceTest, DegenerateTrianglesAddNoAreaButCountInBounds) {
  // Repeated indices and exactly collinear corners have zero area in both computations (the
  // cross product of parallel integer-valued edges is exactly 0), but their corners are
  // triangle corners, so they extend the bounds (to -50 and 60 here).
  Mesh mesh;
  mesh.positions = {{0, 0, 0},   {1, 0, 0}, {0, 1, 0},  // a unit right triangle, area 0.5
                    {-50, 7, 7}, {2, 2, 2}, {4, 4, 4}, {60, 60, 60}};
  mesh.triangles = {{0, 1, 2}, {3, 3, 3}, {3, 0, 3}, {4, 5, 6}, {0, 4, 5}};
  const MeshBoundsArea expected = cpu(mesh);
  EXPECT_EQ(expected.area, 0.5);
  EXPECT_EQ(expected.min, glm::dvec3(-50, 0, 0));
  EXPECT_EQ(expected.max, glm::dvec3(60, 60, 60));
  const MeshBoundsArea result = gpu(reducer(), mesh);
  expectAgree(result, expected);
  EXPECT_EQ(result.area, 0.5);  // 0.5 * |(1,0,0) x (0,1,0)| is exact in float32
}

TEST_F(MeshReduceTest, MixedScalesAndOffsetCluster) {
  // One triangle of area ~1e12 plus many of area ~1e-6 far from the origin (1e5, where the
  // float spacing is 0.0078): small terms below the large term's rounding vanish on both sides
  // within the relative tolerance.
  Mesh mesh = randomMesh(1'000, 20'000, 17, 100000.0f, 100000.01f);
  mesh.positions.push_back({-1e6f, 0, 0});
  mesh.positions.push_back({1e6f, 0, 0});
  mesh.positions.push_back({0, 1e6f, 0});
  const auto n = static_cast<std::uint32_t>(mesh.positions.size());
  mesh.triangles.push_back({n - 3, n - 2, n - 1});
  expectAgree(gpu(reducer(), mesh), cpu(mesh));
}

// ---------------------------------------------------------------------------------------------
// Invalid input: the GPU reports what the CPU twin reports.

TEST_F(MeshReduceTest, InvalidInputGivesTheCpuTwinsError) {
  Mesh mesh = randomMesh(100, 3'000, 23);
  // Two bad triangles; both sides must name the first (the GPU takes the minimum index).
  mesh.triangles[2'500] = {0, 1, 100};
  mesh.triangles[1'700] = {5, 4000, 6};
  const MeshReducer r = reducer();
  auto gpu_result = r.reduce(mesh.positions, mesh.triangles);
  auto cpu_result = reduceMeshBoundsAreaCpu(mesh.positions, mesh.triangles);
  ASSERT_FALSE(gpu_result.ok());
  ASSERT_FALSE(cpu_result.ok());
  EXPECT_EQ(gpu_result.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(gpu_result.error().message,
            "triangle 1700: vertex index 4000 out of range (100 vertices)");
  EXPECT_EQ(gpu_result.error().message, cpu_result.error().message);

  // An infinite coordinate (readers refuse them, but this API trusts nothing either).
  mesh = randomMesh(100, 3'000, 29);
  mesh.positions[mesh.triangles[900].y].z = std::numeric_limits<float>::infinity();
  gpu_result = r.reduce(mesh.positions, mesh.triangles);
  cpu_result = reduceMeshBoundsAreaCpu(mesh.positions, mesh.triangles);
  ASSERT_FALSE(gpu_result.ok());
  ASSERT_FALSE(cpu_result.ok());
  EXPECT_EQ(gpu_result.error().message, cpu_result.error().message);

  // No triangles; no positions at all.
  auto empty = r.reduce(mesh.positions, {});
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::kEmpty);
  const std::vector<glm::uvec3> one = {{0, 0, 0}};
  auto no_positions = r.reduce({}, one);
  ASSERT_FALSE(no_positions.ok());
  EXPECT_EQ(no_positions.error().message, reduceMeshBoundsAreaCpu({}, one).error().message);
}

TEST_F(MeshReduceTest, TuningIsChecked) {
  auto odd = MeshReducer::create(context(), {.workgroup_size = 100});
  ASSERT_FALSE(odd.ok());
  EXPECT_EQ(odd.error().code, ErrorCode::kInvalidArgument);
  auto many = MeshReducer::create(context(), {.items_per_invocation = 5000});
  ASSERT_FALSE(many.ok());
  EXPECT_EQ(many.error().code, ErrorCode::kInvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// Measurement, not a test: run with --gtest_also_run_disabled_tests (in a Release build).

TEST_F(MeshReduceTest, DISABLED_MeasureFiveMillionTriangles) {
  const Mesh mesh = randomMesh(2'500'000, 5'000'000, 3);
  const MeshReducer r = reducer();
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::duration d) {
    return std::chrono::duration<double, std::milli>(d).count();
  };
  for (int run = 0; run < 3; ++run) {
    const auto t0 = Clock::now();
    const MeshBoundsArea expected = cpu(mesh);
    const auto t1 = Clock::now();
    MeshReduceStats stats;
    const MeshBoundsArea result = gpu(r, mesh, &stats);
    const auto t2 = Clock::now();
    expectAgree(result, expected);
    std::printf("5M triangles: cpu %.1f ms, gpu %.1f ms end to end (device %.1f ms, %llu groups)\n",
                ms(t1 - t0), ms(t2 - t1), stats.device_ns * 1e-6,
                static_cast<unsigned long long>(stats.pass1_groups));
  }
}

}  // namespace
}  // namespace coab::gpu
