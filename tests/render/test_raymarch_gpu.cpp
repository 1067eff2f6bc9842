// The GPU ray marcher (compute_shaders/raymarch.comp, render/gpu_raymarch.h)
// against its CPU twin marchCpu (render/render_scene.h), on lavapipe with
// validation on (gpu/gpu_test_support.h: any validation message fails the
// test): random scenes and adversarial ones (many instances, thin parts, a
// camera inside the scene's bounds, instances far apart), and marches split
// over many dispatches and bands.
//
// Tolerances. Both compute the same float32 arithmetic, but the device may fuse
// multiply-adds and round sqrt / division differently, so a march can take a
// slightly different step and stop a rounding earlier or later. Away from
// silhouettes (pixels whose 3 x 3 neighbourhood on the CPU side shows one
// instance only), >= 99% of the pixels must have the same instance, depth
// within 1e-3 of the scene diagonal and normals within 3 degrees, and >= 95%
// light within 0.05 (shadow and AO thresholds can flip on rounding). Over all
// pixels, hit / miss must agree on >= 98%. Failures print the first mismatches
// with both sides' values.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "coab/render/gpu_raymarch.h"
#include "coab/render/render_scene.h"
#include "gpu/gpu_test_support.h"
#include "render/raymarch_test_support.h"

namespace coab::render {
namespace {

using gpu::testing::GpuTest;
using implicit::Frame;
using implicit::Primitive;
using testing::instanceOf;
using testing::randomScene;
using testing::spectrumOf;

struct Agreement {
  double core_fraction = 1.0;   // non-silhouette pixels agreeing on instance, depth, normal
  double light_fraction = 1.0;  // non-silhouette hits with light within 0.05
  double hit_fraction = 1.0;    // all pixels agreeing on hit / miss
  int core_pixels = 0;
  int hits = 0;
  std::string report;
};

Agreement compare(const RenderBuffers& cpu, const RenderBuffers& gpu, double diagonal) {
  Agreement a;
  const int w = cpu.width, h = cpu.height;
  int core = 0, core_ok = 0, lit = 0, lit_ok = 0, same_hit = 0, reported = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const bool hc = cpu.instance[i] != kNoInstance, hg = gpu.instance[i] != kNoInstance;
      if (hc == hg) ++same_hit;
      if (hc) ++a.hits;
      if (!hc) continue;
      bool silhouette = false;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          if (cpu.instance[static_cast<std::size_t>(yy) * w + xx] != cpu.instance[i])
            silhouette = true;
        }
      }
      if (silhouette) continue;
      ++core;
      const double dd = std::abs(static_cast<double>(cpu.depth[i]) - gpu.depth[i]);
      const double cosine = glm::dot(glm::dvec3(cpu.normal[i]), glm::dvec3(gpu.normal[i]));
      const bool ok = cpu.instance[i] == gpu.instance[i] && dd <= 1e-3 * diagonal &&
                      cosine >= std::cos(3.0 * 3.14159265358979323846 / 180.0);
      if (ok) ++core_ok;
      if (!ok && reported < 5) {
        ++reported;
        char line[256];
        std::snprintf(line, sizeof line,
                      "  (%d,%d) instance cpu %u gpu %u, depth cpu %.6g gpu "
                      "%.6g, normal cos %.6f\n",
                      x, y, cpu.instance[i], gpu.instance[i], cpu.depth[i], gpu.depth[i], cosine);
        a.report += line;
      }
      if (cpu.instance[i] == gpu.instance[i]) {
        ++lit;
        if (std::abs(cpu.light[i] - gpu.light[i]) <= 0.05f) ++lit_ok;
      }
    }
  }
  a.core_pixels = core;
  a.core_fraction = core > 0 ? static_cast<double>(core_ok) / core : 1.0;
  a.light_fraction = lit > 0 ? static_cast<double>(lit_ok) / lit : 1.0;
  a.hit_fraction = static_cast<double>(same_hit) / (static_cast<double>(w) * h);
  return a;
}

class RayMarchGpu : public GpuTest {
 protected:
  // Renders on both sides, checks the agreement above and that enough of the
  // image is covered for the comparison to mean something; returns the GPU
  // buffers.
  RenderBuffers check(const implicit::Scene& scene, const Camera& camera, MarchOptions o,
                      const std::string& what, const GpuMarchLimits& limits = {},
                      GpuMarchStats* stats = nullptr, int min_hits = 50) {
    SCOPED_TRACE(what);
    Result<RenderScene> rs = buildRenderScene(scene, {});
    EXPECT_TRUE(rs.ok()) << (rs.ok() ? "" : rs.error().message);
    if (!rs.ok()) return {};
    o.threads = 2;
    Result<RenderBuffers> cpu = marchCpu(*rs, camera, o);
    EXPECT_TRUE(cpu.ok()) << (cpu.ok() ? "" : cpu.error().message);
    Result<GpuRayMarcher> marcher = GpuRayMarcher::create(context(), limits);
    EXPECT_TRUE(marcher.ok()) << (marcher.ok() ? "" : marcher.error().message);
    if (!cpu.ok() || !marcher.ok()) return {};
    Result<RenderBuffers> gpu = marcher->render(*rs, camera, o, stats);
    EXPECT_TRUE(gpu.ok()) << (gpu.ok() ? "" : gpu.error().message);
    if (!gpu.ok()) return {};
    const Agreement a = compare(*cpu, *gpu, rs->bounds.diagonal());
    EXPECT_GE(a.hits, min_hits) << "too few hits to compare";
    EXPECT_GE(a.core_fraction, 0.99) << a.core_pixels << " core pixels; first mismatches:\n"
                                     << a.report;
    EXPECT_GE(a.light_fraction, 0.95);
    EXPECT_GE(a.hit_fraction, 0.98);
    return std::move(gpu).value();
  }
};

MarchOptions options(int w = 64, int h = 48) {
  MarchOptions o;
  o.width = w;
  o.height = h;
  return o;
}

TEST_F(RayMarchGpu, RandomScenesMatchTheCpuTwin) {
  // Random spectra (boxes, prisms, cylinders, cones with bent faces, blends,
  // negative and mirrored elements) in random poses, framed by frameBounds.
  // Bent faces have coefficients beyond the linear ones, so these scenes run
  // the kernel's general evaluation (not the affine one).
  int general = 0;
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const implicit::Scene scene = randomScene(seed, 3, 6, 1.0);
    Result<RenderScene> rs = buildRenderScene(scene, {});
    ASSERT_TRUE(rs.ok());
    const Camera cam = frameBounds(rs->bounds, 64.0 / 48.0, 30.0 + 40.0 * seed, 20.0);
    GpuMarchStats stats;
    check(scene, cam, options(), "seed " + std::to_string(seed), {}, &stats);
    if (!stats.affine_faces) ++general;
  }
  EXPECT_GT(general, 0) << "no random scene exercised the general evaluation";
}

TEST_F(RayMarchGpu, AffineFacedScenesMatchTheCpuTwin) {
  // Flat boxes, a prism, straight cylinders and cones, a box with a hole (a
  // negative element), a blend and a mirrored pair: every planar face has at
  // most 3 coefficients and every lateral face at most 2, so the kernel
  // evaluates the faces folded into g = A . q + b (raymarch.h). The twin
  // evaluates the general form; the two are the same function up to float32
  // rounding, so the usual tolerances hold, shadows and AO included.
  using implicit::Sign;
  implicit::Scene scene;
  Frame up;  // local z along world y
  up.axes[0] = {1.0, 0.0, 0.0};
  up.axes[1] = {0.0, 0.0, -1.0};
  up.axes[2] = {0.0, 1.0, 0.0};
  scene.spectra.push_back(spectrumOf(Primitive::box(Frame{}, {0.35, 0.3, 0.25})));
  implicit::Element hole = implicit::testing::elementOf(Primitive::cylinder(Frame{}, 0.12, 0.4));
  hole.sign = Sign::kNegative;
  scene.spectra.back().levels[0].elements.push_back(hole);
  scene.spectra.push_back(spectrumOf(Primitive::box(Frame{}, {0.3, 0.15, 0.3})));
  Frame column = up;
  column.origin = {0.0, 0.3, 0.0};
  implicit::Element cap = implicit::testing::elementOf(Primitive::cylinder(column, 0.12, 0.2));
  cap.blend_radius = 0.08;
  scene.spectra.back().levels[0].elements.push_back(cap);
  scene.spectra.push_back(spectrumOf(Primitive::truncatedCone(up, 0.3, 0.1, 0.3)));
  Frame side;
  side.origin = {0.25, 0.0, 0.0};
  implicit::Element pair = implicit::testing::elementOf(Primitive::triangularPrism(
      side, {glm::dvec2(-0.15, -0.2), glm::dvec2(0.15, -0.2), glm::dvec2(0.0, 0.2)}, 0.2));
  pair.mirrored = true;
  pair.mirror.normal = {1.0, 0.0, 0.0};
  pair.mirror.offset = 0.0;
  scene.spectra.push_back(spectrumOf(Primitive::box(Frame{}, {0.1, 0.3, 0.1})));
  scene.spectra.back().levels[0].elements.push_back(pair);
  for (int i = 0; i < 12; ++i) {
    scene.instances.push_back(instanceOf(static_cast<std::uint32_t>(i % 4), 0.8 + 0.1 * (i % 3),
                                         testing::rotationAbout({0, 1, 0}, 37.0 * i),
                                         {1.2 * (i % 4), 0.0, -1.2 * (i / 4)}));
  }
  Result<RenderScene> rs = buildRenderScene(scene, {});
  ASSERT_TRUE(rs.ok()) << rs.error().message;
  const Camera cam = frameBounds(rs->bounds, 64.0 / 48.0, 35.0, 30.0);
  GpuMarchStats stats;
  const RenderBuffers a = check(scene, cam, options(), "affine faces", {}, &stats);
  EXPECT_TRUE(stats.affine_faces);
  // Deterministic: the walk lists each subgroup's pixels in a run of their own,
  // so a second render (other thread timings) gives the same bits.
  Result<GpuRayMarcher> marcher = GpuRayMarcher::create(context());
  ASSERT_TRUE(marcher.ok());
  Result<RenderBuffers> b = marcher->render(*rs, cam, options());
  ASSERT_TRUE(b.ok());
  ASSERT_EQ(a.depth.size(), b->depth.size());
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    ASSERT_TRUE(a.depth[i] == b->depth[i] || (std::isinf(a.depth[i]) && std::isinf(b->depth[i])));
    ASSERT_EQ(a.normal[i], b->normal[i]) << "pixel " << i;
    ASSERT_EQ(a.light[i], b->light[i]) << "pixel " << i;
    ASSERT_EQ(a.instance[i], b->instance[i]) << "pixel " << i;
  }
}

TEST_F(RayMarchGpu, AdversarialScenes) {
  {
    // Many instances: 150 small random models in a 6-unit cube (a deep BVH).
    const implicit::Scene scene = randomScene(11, 4, 150, 3.0);
    Result<RenderScene> rs = buildRenderScene(scene, {});
    ASSERT_TRUE(rs.ok());
    check(scene, frameBounds(rs->bounds, 64.0 / 48.0), options(), "many instances");
    // The camera inside the scene's bounds, among the instances.
    Camera inside;
    inside.eye = {0.2, 0.1, 0.3};
    inside.target = {2.0, -0.5, -1.0};
    inside.fov_y_degrees = 70.0;
    check(scene, inside, options(), "camera inside the bounds");
  }
  {
    // Thin parts: slabs 0.004 thick seen at grazing angles, with shadows
    // falling across them.
    implicit::Scene scene;
    scene.spectra.push_back(spectrumOf(Primitive::box(Frame{}, {0.5, 0.002, 0.5})));
    scene.spectra.push_back(spectrumOf(Primitive::cylinder(Frame{}, 0.004, 0.3)));
    scene.instances.push_back(instanceOf(0));
    scene.instances.push_back(
        instanceOf(0, 1.0, testing::rotationAbout({1, 0, 0}, 80.0), {0.2, 0.3, -0.3}));
    scene.instances.push_back(instanceOf(1, 1.0, glm::dmat3(1.0), {-0.2, 0.1, 0.0}));
    Camera cam;
    cam.eye = {0.0, 0.12, 1.6};
    cam.target = {0.0, 0.0, 0.0};
    cam.fov_y_degrees = 40.0;
    MarchOptions o = options();
    o.max_steps = 1024;
    check(scene, cam, o, "thin parts");
  }
  {
    // Instances far apart: two groups 2000 units away from each other, seen
    // from one of them (world coordinates of 1e3 in float32: the frame
    // transform's rounding is what is tested).
    implicit::Scene scene = randomScene(5, 2, 8, 1.0);
    for (std::size_t i = 4; i < scene.instances.size(); ++i)
      scene.instances[i].translation += glm::dvec3(2000.0, 0.0, 0.0);
    Camera cam;
    cam.eye = {0.0, 1.0, 4.0};
    cam.target = {0.0, 0.0, 0.0};
    cam.fov_y_degrees = 50.0;
    check(scene, cam, options(), "far apart", {}, nullptr, 20);
    cam.eye = {2000.0, 1.0, 4.0};
    cam.target = {2000.0, 0.0, 0.0};
    check(scene, cam, options(), "far apart, far group", {}, nullptr, 20);
  }
}

TEST_F(RayMarchGpu, MarchesSplitOverDispatchesAndBandsAgree) {
  // A heavy scene: 12 overlapping instances of a 3-level spectrum with 10
  // mirrored level-1 elements: one pixel's march costs far more than 65,535
  // loop iterations, so it must take several dispatches at the default budget
  // (lavapipe would otherwise silently stop the loops). The same scene with a
  // budget barely above one evaluation, and in bands of 7 rows, must give
  // bit-identical buffers: the saved state is all a dispatch resumes from.
  implicit::testing::Rng rng(21);
  implicit::Scene scene;
  implicit::Spectrum sp = implicit::testing::randomSpectrum(rng, 3, 10);
  for (implicit::Level& level : sp.levels) {
    for (implicit::Element& e : level.elements) {
      e.mirrored = true;
      e.mirror.normal = {1.0, 0.0, 0.0};
      e.mirror.offset = 0.0;
    }
  }
  sp.transform = {};
  scene.spectra.push_back(sp);
  for (int i = 0; i < 12; ++i) {
    scene.instances.push_back(
        instanceOf(0, 1.0, rng.rotation(), rng.inBox(glm::dvec3(-0.3), glm::dvec3(0.3)), 3));
  }
  implicit::quantizeToFloat32(scene);
  Result<RenderScene> rs = buildRenderScene(scene, {});
  ASSERT_TRUE(rs.ok());
  const Camera cam = frameBounds(rs->bounds, 32.0 / 24.0);
  const MarchOptions o = options(32, 24);
  GpuMarchStats full;
  const RenderBuffers a = check(scene, cam, o, "default budget", {}, &full, 20);
  // The walk, then more than one march dispatch.
  EXPECT_GT(full.dispatches, 2u) << "the scene was meant to need several dispatches";
  GpuMarchStats split;
  GpuMarchLimits limits;
  limits.loop_budget = 3000;
  limits.band_rows = 7;
  const RenderBuffers b = check(scene, cam, o, "small budget, bands", limits, &split, 20);
  EXPECT_EQ(split.bands, 4u);  // ceil(24 / 7)
  EXPECT_GT(split.dispatches, full.dispatches);
  ASSERT_EQ(a.depth.size(), b.depth.size());
  int differ = 0;
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    const bool same =
        (a.depth[i] == b.depth[i] || (std::isinf(a.depth[i]) && std::isinf(b.depth[i]))) &&
        a.normal[i] == b.normal[i] && a.light[i] == b.light[i] && a.instance[i] == b.instance[i];
    if (!same && ++differ <= 5) {
      ADD_FAILURE() << "pixel " << i << ": depth " << a.depth[i] << " vs " << b.depth[i]
                    << ", light " << a.light[i] << " vs " << b.light[i] << ", instance "
                    << a.instance[i] << " vs " << b.instance[i];
    }
  }
  EXPECT_EQ(differ, 0);
  // A budget below one evaluation cannot make progress: an error, not a hang.
  limits.loop_budget = 50;
  Result<GpuRayMarcher> tiny = GpuRayMarcher::create(context(), limits);
  ASSERT_TRUE(tiny.ok());
  Result<RenderBuffers> fails = tiny->render(*rs, cam, o);
  ASSERT_FALSE(fails.ok());
  EXPECT_EQ(fails.error().code, ErrorCode::kLimitExceeded);
}

}  // namespace
}  // namespace coab::render
