// Tests of tessellation and mesh export (coab/implicit/tessellate.h): the meshes are closed and
// outward oriented, the examples' volumes match their closed forms, F's sign agrees with Embree
// ray-parity inside tests on the exported mesh, ambiguous cells and random geometries stay
// closed, the output does not depend on the thread count, and exported files read back.
#include <embree3/rtcore.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "coab/implicit/spectrum_file.h"
#include "coab/implicit/tessellate.h"
#include "coab/mesh/mesh_io.h"
#include "implicit/implicit_test_support.h"

namespace coab::implicit {
namespace {

namespace fs = std::filesystem;
using testing::Rng;
constexpr double kPi = std::numbers::pi;

// Normals and meshoptimizer reordering are off unless a test needs them (they cost time and
// change no topology or volume).
Tessellation mesh(const AbstractionGeometry& g, int resolution, int threads = 0,
                  bool full = false) {
  TessellationOptions options;
  options.resolution = resolution;
  options.threads = threads;
  options.normals = full;
  options.optimize = full;
  Result<Tessellation> t = tessellate(g, options);
  if (!t.ok()) throw std::runtime_error(t.error().message);
  return std::move(t).value();
}

AbstractionGeometry level(const char* example, int l) {
  return *geometryAtLevel(testing::loadExample(example), l);
}

// Outward: the enclosed volume is positive and the triangles face along grad F.
void expectClosedAndOutward(const AbstractionGeometry& g, const Tessellation& t) {
  EXPECT_EQ(testing::closednessProblem(t.triangles), "");
  EXPECT_GT(enclosedVolume(t.positions, t.triangles), 0.0);
  std::size_t along = 0;
  for (const glm::uvec3& tri : t.triangles) {
    const glm::dvec3 a(t.positions[tri.x]), b(t.positions[tri.y]), c(t.positions[tri.z]);
    glm::dvec3 grad;
    g.evaluate((a + b + c) / 3.0, &grad);
    if (glm::dot(glm::cross(b - a, c - a), grad) > 0.0) ++along;
  }
  EXPECT_GT(static_cast<double>(along), 0.99 * static_cast<double>(t.triangles.size()));
}

TEST(Tessellate, ExampleMeshesAreClosedAndOutward) {
  for (const char* name : {"box_with_hole.json", "blended_box_cone.json", "mirrored_pair.json",
                           "domed_box.json", "house.json"}) {
    SCOPED_TRACE(name);
    const Spectrum s = testing::loadExample(name);
    for (int l = 1; l <= s.levelCount(); ++l) {
      const AbstractionGeometry g = *geometryAtLevel(s, l);
      expectClosedAndOutward(g, mesh(g, 40));
    }
  }
}

// Closed forms (scenes/examples/README.md):
//   box_with_hole      1, and 1 - pi 0.2^2 (the hole runs through the unit cube);
//   blended_box_cone   1.44 (box 1.2 x 1.2 x 1), then + the frustum above the box
//                      (radii 0.35 -> 0.2 over 0.6: 0.0465 pi) + the fillet (test_geometry.cpp);
//   mirrored_pair      0.24, then + 2 cylinders' outer parts (pi 0.15^2 x 0.3 each);
//   domed_box          8 * 0.5 * 0.4 * 0.3 + 4 * 0.06 * 0.5 * 0.4 / 3 (the dome's integral);
//   house              0.48, then + the roof above the box (a triangle of width 0.75 and
//                      height 0.3 at z = 0.3, times 0.8).
// At resolution 80 (cells of 1/80 of the longest side of each level's grid) the measured errors
// are at most 0.29% (the mirrored pair's small cylinders: 7 cells per radius; 0.22% at 96,
// 0.09% at 128), because marching cubes' volume error is second order in the cell size on smooth
// parts and each sharp edge loses a sliver of cross-section O(h^2); at 64 they reach 0.8%. 1% is
// the test's bound.
TEST(Tessellate, ExampleVolumesMatchTheirClosedFormsWithinOnePercent) {
  const double fillet = 2.0 * kPi * (0.35 * 0.01 / 6.0 + 0.75 * 0.001 / 30.0);
  const struct {
    const char* name;
    std::vector<double> volumes;
  } examples[] = {
      {"box_with_hole.json", {1.0, 1.0 - 0.04 * kPi}},
      {"blended_box_cone.json", {1.44, 1.44 + 0.0465 * kPi + fillet}},
      {"mirrored_pair.json", {0.24, 0.24 + 2.0 * kPi * 0.0225 * 0.3}},
      {"domed_box.json", {0.48 + 4.0 * 0.06 * 0.5 * 0.4 / 3.0}},
      {"house.json", {0.48, 0.57}},
  };
  for (const auto& e : examples) {
    const Spectrum s = testing::loadExample(e.name);
    ASSERT_EQ(static_cast<std::size_t>(s.levelCount()), e.volumes.size());
    for (int l = 1; l <= s.levelCount(); ++l) {
      const Tessellation t = mesh(*geometryAtLevel(s, l), 80);
      EXPECT_NEAR(
          enclosedVolume(t.positions, t.triangles) / e.volumes[static_cast<std::size_t>(l - 1)],
          1.0, 0.01)
          << e.name << " level " << l;
    }
  }
}

// Counts the crossings of the ray from `origin` along `dir` with the mesh (Embree, robust mode).
class RayCounter {
 public:
  explicit RayCounter(const Tessellation& t) {
    device_ = rtcNewDevice(nullptr);
    scene_ = rtcNewScene(device_);
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), t.positions.size()));
    for (std::size_t i = 0; i < t.positions.size(); ++i) {
      for (int k = 0; k < 3; ++k)
        v[3 * i + k] = t.positions[i][k];
    }
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), t.triangles.size()));
    for (std::size_t i = 0; i < t.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k)
        idx[3 * i + k] = t.triangles[i][k];
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);
  }
  ~RayCounter() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  RayCounter(const RayCounter&) = delete;
  RayCounter& operator=(const RayCounter&) = delete;

  int crossings(const glm::dvec3& origin, const glm::dvec3& dir) const {
    int count = 0;
    float tnear = 0.0f;
    for (int guard = 0; guard < 10000; ++guard) {
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      RTCRayHit rh{};
      rh.ray.org_x = static_cast<float>(origin.x);
      rh.ray.org_y = static_cast<float>(origin.y);
      rh.ray.org_z = static_cast<float>(origin.z);
      rh.ray.dir_x = static_cast<float>(dir.x);
      rh.ray.dir_y = static_cast<float>(dir.y);
      rh.ray.dir_z = static_cast<float>(dir.z);
      rh.ray.tnear = tnear;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xFFFFFFFFu;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene_, &context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
      ++count;
      tnear = rh.ray.tfar * (1.0f + 1e-6f) + 1e-7f;
    }
    return count;
  }

  // Inside by majority over three ray directions (one unlucky ray through an edge is outvoted).
  bool inside(const glm::dvec3& x) const {
    static const glm::dvec3 dirs[3] = {glm::normalize(glm::dvec3(0.31, 0.57, 0.76)),
                                       glm::normalize(glm::dvec3(-0.62, 0.23, -0.75)),
                                       glm::normalize(glm::dvec3(0.48, -0.81, 0.33))};
    int votes = 0;
    for (const glm::dvec3& d : dirs)
      votes += crossings(x, d) % 2;
    return votes >= 2;
  }

 private:
  RTCDevice device_;
  RTCScene scene_;
};

// Points at least 2 cells from the surface by the distance bound |F| / L (so the mesh, within a
// cell of the surface, cannot be between the point and its side) must be inside the mesh by ray
// parity exactly when F < 0.
TEST(Tessellate, FSignAgreesWithRayParityOnTheExportedMesh) {
  Rng rng(201);
  std::vector<AbstractionGeometry> geometries = {
      level("box_with_hole.json", 2), level("blended_box_cone.json", 2),
      level("mirrored_pair.json", 2), level("house.json", 2)};
  // Random geometries: three positive elements, then one of either sign (rotated frames, blends,
  // mirrored pairs). Their faces stay flat: random polynomial coefficients on small faces make L
  // large, and then |F| / L certifies few points as far from the surface.
  for (int i = 0; i < 3; ++i) {
    std::vector<Element> elements;
    for (int e = 0; e < 4; ++e)
      elements.push_back(testing::randomElement(rng, e < 3, 0.0));
    geometries.push_back(*AbstractionGeometry::build(elements));
  }
  for (std::size_t gi = 0; gi < geometries.size(); ++gi) {
    const AbstractionGeometry& g = geometries[gi];
    const Tessellation t = mesh(g, 48);
    const RayCounter rays(t);
    const glm::dvec3 c = g.bounds().center(), half = 0.5 * g.bounds().extent();
    int tested = 0, inside = 0;
    for (int i = 0; i < 400; ++i) {
      const glm::dvec3 x = rng.inBox(c - 1.1 * half, c + 1.1 * half);
      const double f = g.evaluate(x);
      if (std::abs(f) / g.lipschitz() < 2.0 * t.cell_size) continue;
      ++tested;
      inside += f < 0.0 ? 1 : 0;
      EXPECT_EQ(rays.inside(x), f < 0.0) << "geometry " << gi << " point " << i << " F " << f;
    }
    EXPECT_GT(tested, 100) << "geometry " << gi;
    if (gi < 4) {
      EXPECT_GT(inside, 20) << "geometry " << gi;  // the examples are mostly solid
    }
  }
}

TEST(Tessellate, AmbiguousFacesAndRandomGeometriesStayClosed) {
  // Two boxes meeting along an edge (diagonal inside corners on the faces of the cells along
  // that edge: the ambiguous configurations), at a resolution that puts the edge inside cells.
  Frame a, b;
  a.origin = {-0.25, -0.25, 0.0};
  b.origin = {0.25, 0.25, 0.0};
  std::vector<Element> edge = {testing::elementOf(Primitive::box(a, {0.25, 0.25, 0.4})),
                               testing::elementOf(Primitive::box(b, {0.25, 0.25, 0.4}))};
  const AbstractionGeometry touching = *AbstractionGeometry::build(edge);
  for (int res : {7, 16, 33}) {
    const Tessellation t = mesh(touching, res);
    EXPECT_EQ(testing::closednessProblem(t.triangles), "") << res;
  }
  // Random geometries (thin parts, negatives, blends, mirrors, bent faces) at low resolutions,
  // where many cells see several sheets of surface.
  Rng rng(202);
  for (int trial = 0; trial < 8; ++trial) {
    std::vector<Element> elements;
    for (int e = 0; e < 5; ++e)
      elements.push_back(testing::randomElement(rng, e == 0, 0.1));
    const AbstractionGeometry g = *AbstractionGeometry::build(elements);
    for (int res : {8, 21}) {
      Result<Tessellation> t = tessellate(g, {res, 1, true, false});
      if (!t.ok() && t.error().code == ErrorCode::kEmpty) continue;  // all cut away
      ASSERT_TRUE(t.ok()) << t.error().message;
      EXPECT_EQ(testing::closednessProblem(t->triangles), "")
          << "trial " << trial << " res " << res;
      EXPECT_GT(enclosedVolume(t->positions, t->triangles), 0.0);
    }
  }
}

TEST(Tessellate, OutputDoesNotDependOnTheThreadCount) {
  const AbstractionGeometry g = level("blended_box_cone.json", 2);
  const Tessellation one = mesh(g, 40, 1, /*full=*/true);
  const Tessellation four = mesh(g, 40, 4, /*full=*/true);
  EXPECT_EQ(one.positions, four.positions);
  EXPECT_EQ(one.triangles, four.triangles);
  EXPECT_EQ(one.normals, four.normals);
}

TEST(Tessellate, CullingEvaluatesFarFewerPointsThanTheGrid) {
  // Boxes of cells whose centre value proves them empty (|F| > L r) are not evaluated, down to
  // boxes of 2^3 cells, so the evaluations grow with the surface area (resolution^2), not with
  // the grid (resolution^3). Measured on the box with a hole: 36% of the grid's vertices at 64,
  // 19% at 128, 4.0 times as many at 128 as at 64 (not 8), about 5.6 per mesh vertex.
  const AbstractionGeometry g = level("box_with_hole.json", 2);
  const Tessellation coarse = mesh(g, 64);
  const Tessellation fine = mesh(g, 128);
  const double grid = (fine.cells.x + 1.0) * (fine.cells.y + 1.0) * (fine.cells.z + 1.0);
  EXPECT_LT(static_cast<double>(fine.evaluations), 0.25 * grid);
  EXPECT_LT(static_cast<double>(fine.evaluations), 5.0 * static_cast<double>(coarse.evaluations));
  EXPECT_LT(static_cast<double>(fine.evaluations),
            8.0 * static_cast<double>(fine.positions.size()));
}

TEST(Tessellate, RejectsBadResolutionsAndEmptyGeometry) {
  const AbstractionGeometry g = level("box_with_hole.json", 1);
  EXPECT_EQ(tessellate(g, {3}).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(tessellate(g, {kMaxResolution + 1}).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(tessellate(AbstractionGeometry{}, {32}).error().code, ErrorCode::kEmpty);
}

TEST(Export, EveryFormatReadsBackAsTheSameClosedMesh) {
  const fs::path dir =
      fs::temp_directory_path() / ("coab_export_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Spectrum s = testing::loadExample("box_with_hole.json");
  s.transform.scale = 2.0;
  s.transform.offset = {10.0, 0.0, -1.0};
  TessellationOptions options;
  options.resolution = 32;
  const Tessellation reference = [&] {
    Tessellation t = mesh(*geometryAtLevel(s, 2), 32, 0, /*full=*/true);
    applyTransform(s.transform, t);
    return t;
  }();
  for (const mesh::MeshFormat format :
       {mesh::MeshFormat::kObj, mesh::MeshFormat::kGltf, mesh::MeshFormat::kGlb}) {
    const fs::path path = dir / ("hole." + std::string(mesh::formatName(format)));
    ASSERT_TRUE(exportLevel(s, 2, options, format, path).ok());
    Result<mesh::LoadedMesh> loaded = mesh::loadMesh(path);
    ASSERT_TRUE(loaded.ok()) << loaded.error().message;
    EXPECT_EQ(loaded->report.format, format);
    EXPECT_EQ(loaded->mesh.positions, reference.positions) << mesh::formatName(format);
    EXPECT_EQ(loaded->mesh.triangles, reference.triangles) << mesh::formatName(format);
    EXPECT_EQ(loaded->report.dropped_degenerate, 0u);
    EXPECT_EQ(testing::closednessProblem(loaded->mesh.triangles), "");
    // In model units: volume scaled by 2^3, box [9, 11] x [-1, 1] x [-2, 0]. (Vertices on the
    // box faces are exact up to the crossing clamp, 1e-3 of a cell.)
    EXPECT_NEAR(enclosedVolume(loaded->mesh.positions, loaded->mesh.triangles) / 8.0,
                1.0 - 0.04 * kPi, 0.02);
    EXPECT_NEAR(loaded->mesh.bbox.min.x, 9.0, 1e-4);
    EXPECT_NEAR(loaded->mesh.bbox.max.z, 0.0, 1e-4);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace coab::implicit
