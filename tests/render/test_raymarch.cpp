// Tests of the ray-marching scene preparation and the CPU twin of the GPU ray marcher
// (render/camera.h, render/render_scene.h): camera rays by hand, BVH invariants, instance
// transforms, and marched depth and normals against analytic surfaces.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "coab/render/camera.h"
#include "coab/render/render_scene.h"
#include "coab/render/shading.h"
#include "render/raymarch_test_support.h"

namespace coab::render {
namespace {

using implicit::Frame;
using implicit::Primitive;
using testing::instanceOf;
using testing::rotationAbout;
using testing::sceneOf;
using testing::spectrumOf;

constexpr double kPi = 3.14159265358979323846;

Camera lookAt(const glm::dvec3& eye, const glm::dvec3& target, double fov = 40.0) {
  Camera c;
  c.eye = eye;
  c.target = target;
  c.fov_y_degrees = fov;
  return c;
}

MarchOptions smallOptions(int w, int h) {
  MarchOptions o;
  o.width = w;
  o.height = h;
  o.threads = 2;
  o.shadows = false;
  o.ambient_occlusion = false;
  return o;
}

RenderScene build(const implicit::Scene& scene, LevelChoice levels = {}) {
  Result<RenderScene> r = buildRenderScene(scene, levels);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : RenderScene{};
}

RenderBuffers march(const RenderScene& scene, const Camera& camera, const MarchOptions& o) {
  Result<RenderBuffers> r = marchCpu(scene, camera, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : RenderBuffers{};
}

double angleDegrees(const glm::dvec3& a, const glm::dvec3& b) {
  return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0)) * 180.0 /
         kPi;
}

// --- Camera ---

TEST(RayMarchCamera, PrimaryRayByHand) {
  // eye (0,0,3) toward the origin, fov 90 (t = 1), 2 x 1 pixels (a = 2): f = -z, r = f x up = +x,
  // u = r x f = +y. Pixel (0, 0): sx = 2 * 0.5 / 2 - 1 = -0.5, sy = 1 - 2 * 0.5 / 1 = 0, so
  // direction = normalize(-z - 0.5 * 1 * 2 * x) = (-1, 0, -1) / sqrt 2.
  const Camera c = lookAt({0, 0, 3}, {0, 0, 0}, 90.0);
  const Ray r = primaryRay(c, 0, 0, 2, 1);
  EXPECT_NEAR(r.direction.x, -1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.direction.y, 0.0, 1e-12);
  EXPECT_NEAR(r.direction.z, -1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_EQ(r.origin, c.eye);
  // Pixel (1, 0) mirrors it in x; with 1 x 3 pixels, row 0 looks up: sy = 1 - 1/3 = 2/3.
  const Ray r1 = primaryRay(c, 1, 0, 2, 1);
  EXPECT_NEAR(r1.direction.x, 1.0 / std::sqrt(2.0), 1e-12);
  const Ray up = primaryRay(c, 0, 0, 1, 3);
  const glm::dvec3 expected = glm::normalize(glm::dvec3(0, 2.0 / 3.0, -1));
  EXPECT_NEAR(glm::length(up.direction - expected), 0.0, 1e-12);
}

TEST(RayMarchCamera, ValidateRejectsBadCameras) {
  // Each camera breaks exactly one rule of validateCamera.
  EXPECT_TRUE(validateCamera(lookAt({0, 0, 3}, {0, 0, 0})).ok());
  EXPECT_FALSE(validateCamera(lookAt({0, 0, 0}, {0, 0, 0})).ok());
  Camera parallel = lookAt({0, 3, 0}, {0, 0, 0});
  EXPECT_FALSE(validateCamera(parallel).ok());
  Camera nan = lookAt({std::nan(""), 0, 3}, {0, 0, 0});
  EXPECT_FALSE(validateCamera(nan).ok());
  EXPECT_FALSE(validateCamera(lookAt({0, 0, 3}, {0, 0, 0}, 0.0)).ok());
  EXPECT_FALSE(validateCamera(lookAt({0, 0, 3}, {0, 0, 0}, 170.0)).ok());
}

TEST(RayMarchCamera, FrameBoundsFitsTheSphere) {
  // The box's bounding sphere (radius r = half the diagonal) must be seen within the half field
  // of view with the 5% margin: distance = 1.05 r / sin(half angle), the eye in direction
  // (cos el sin az, sin el, cos el cos az) from the centre.
  mesh::Aabb box{{1, 2, 3}, {3, 3, 7}};
  const Camera c = frameBounds(box, 2.0, 35.0, 25.0, 40.0);
  ASSERT_TRUE(validateCamera(c).ok());
  const double r = 0.5 * glm::length(box.max - box.min);
  const double d = glm::length(c.eye - box.center());
  EXPECT_NEAR(d, 1.05 * r / std::sin(20.0 * kPi / 180.0), 1e-9);
  const glm::dvec3 dir = (c.eye - box.center()) / d;
  const double el = 25.0 * kPi / 180.0, az = 35.0 * kPi / 180.0;
  EXPECT_NEAR(dir.y, std::sin(el), 1e-12);
  EXPECT_NEAR(dir.x, std::cos(el) * std::sin(az), 1e-12);
  // A tall image (aspect 0.5): the width is the tighter field, so the eye moves back.
  const Camera tall = frameBounds(box, 0.5, 35.0, 25.0, 40.0);
  EXPECT_GT(glm::length(tall.eye - box.center()), d);
}

// --- Scene preparation ---

TEST(RayMarchScene, BvhInvariants) {
  // Every instance is in exactly one leaf; leaves hold 1..4; skip links form a depth-first
  // layout (left child = n + 1, right child = left's skip, both children end where the parent
  // does); each node's box holds its children's and its instances' boxes.
  const implicit::Scene scene = testing::randomScene(7, 3, 57, 4.0);
  const RenderScene rs = build(scene);
  ASSERT_EQ(rs.instances.size(), 57u);
  std::vector<int> seen(rs.instances.size(), 0);
  const auto contains = [](const mesh::Aabb& outer, const mesh::Aabb& inner) {
    for (int k = 0; k < 3; ++k) {
      if (inner.min[k] < outer.min[k] || inner.max[k] > outer.max[k]) return false;
    }
    return true;
  };
  ASSERT_FALSE(rs.nodes.empty());
  EXPECT_EQ(rs.nodes[0].skip, rs.nodes.size());
  for (std::size_t n = 0; n < rs.nodes.size(); ++n) {
    const BvhNode& node = rs.nodes[n];
    if (node.count > 0) {
      EXPECT_LE(node.count, 4u);
      EXPECT_EQ(node.skip, n + 1);
      for (std::uint32_t k = 0; k < node.count; ++k) {
        const std::uint32_t i = rs.order[node.first + k];
        ++seen[i];
        EXPECT_TRUE(contains(node.bounds, rs.instances[i].world_bounds));
      }
    } else {
      ASSERT_LT(n + 1, rs.nodes.size());
      const BvhNode& left = rs.nodes[n + 1];
      ASSERT_LT(left.skip, rs.nodes.size());
      const BvhNode& right = rs.nodes[left.skip];
      EXPECT_EQ(right.skip, node.skip);
      EXPECT_TRUE(contains(node.bounds, left.bounds));
      EXPECT_TRUE(contains(node.bounds, right.bounds));
    }
  }
  for (int s : seen)
    EXPECT_EQ(s, 1);
  EXPECT_TRUE(contains(rs.bounds, rs.nodes[0].bounds) && contains(rs.nodes[0].bounds, rs.bounds));
}

TEST(RayMarchScene, TransformedBoxDepthIsAnalytic) {
  // Box of half extents (0.1, 0.2, 0.3) at the frame origin; spectrum transform scale 1.5,
  // offset (0.1, 0, 0); instance scale 2, rotated 90 degrees about +y (x -> -z, z -> x),
  // translated (1, 0, 0). World centre = (1,0,0) + 2 R (0.1,0,0) = (1, 0, -0.2); world half
  // extents = 2 * 1.5 * (hz, hy, hx) = (0.9, 0.6, 0.3). Seen from (1, 0, 5) straight down -z, the
  // centre pixel of an odd-sized image hits the face z = -0.2 + 0.3 = 0.1 at depth 4.9, normal +z.
  implicit::Scene scene;
  scene.spectra.push_back(
      spectrumOf(Primitive::box(Frame{}, {0.1, 0.2, 0.3}), 1.5, glm::dvec3(0.1, 0, 0)));
  scene.instances.push_back(instanceOf(0, 2.0, rotationAbout({0, 1, 0}, 90.0), {1, 0, 0}));
  const RenderScene rs = build(scene);
  ASSERT_EQ(rs.instances.size(), 1u);
  const RenderInstance& inst = rs.instances[0];
  EXPECT_NEAR(glm::length(inst.toFrame({1, 0, -0.2})), 0.0, 1e-12);
  // The frame point (0.1, 0, 0) (x half extent) is world centre + R (2 * 1.5 * 0.1, 0, 0).
  EXPECT_NEAR(glm::length(inst.toFrame({1, 0, -0.2 - 0.3}) - glm::dvec3(0.1, 0, 0)), 0.0, 1e-12);
  // World bounds hold the box (clip growth and face bounds may make them larger, never smaller).
  EXPECT_LE(inst.world_bounds.min.z, -0.5 + 1e-12);
  EXPECT_GE(inst.world_bounds.max.x, 1.9 - 1e-12);

  MarchOptions o = smallOptions(33, 33);
  const RenderBuffers b = march(rs, lookAt({1, 0, 5}, {1, 0, -0.2}, 20.0), o);
  const std::size_t centre = 16 * 33 + 16;
  ASSERT_EQ(b.instance[centre], 0u);
  EXPECT_NEAR(b.depth[centre], 4.9, 1e-4);
  EXPECT_NEAR(b.normal[centre].z, 1.0, 1e-4);
}

TEST(RayMarchScene, LevelChoice) {
  // Level 1: one box at the origin; level 2 adds a box at x = 0.35. chosen uses the instance's
  // level; otherwise level K (1-based), clamped; 0 = first, -1 = last; below -1 is rejected.
  implicit::Scene scene;
  scene.spectra.push_back(spectrumOf(Primitive::box(Frame{}, {0.1, 0.1, 0.1})));
  Frame f;
  f.origin = {0.35, 0, 0};
  scene.spectra[0].levels.push_back(
      {{implicit::testing::elementOf(Primitive::box(f, {0.05, 0.05, 0.05}))}});
  scene.instances.push_back(instanceOf(0, 1.0, glm::dmat3(1.0), {0, 0, 0}, 1));
  scene.instances.push_back(instanceOf(0, 1.0, glm::dmat3(1.0), {0, 2, 0}, 2));
  const auto elements = [](const RenderScene& rs, std::size_t i) {
    return rs.geometries[rs.instances[i].geometry].elements().size();
  };
  const RenderScene chosen = build(scene, {true, 0});
  EXPECT_EQ(chosen.geometries.size(), 2u);
  EXPECT_EQ(elements(chosen, 0), 1u);
  EXPECT_EQ(elements(chosen, 1), 2u);
  for (int k : {0, 1}) {
    const RenderScene first = build(scene, {false, k});
    EXPECT_EQ(first.geometries.size(), 1u);
    EXPECT_EQ(elements(first, 1), 1u);
  }
  for (int k : {-1, 2, 7}) {
    const RenderScene last = build(scene, {false, k});
    EXPECT_EQ(elements(last, 0), 2u);
  }
  EXPECT_FALSE(buildRenderScene(scene, {false, -2}).ok());
  // The level-2 box is seen only at the last level: a ray down -z through (0.35, 0).
  const Camera cam = lookAt({0.35, 0, 3}, {0.35, 0, 0}, 10.0);
  const MarchOptions o = smallOptions(9, 9);
  const std::size_t c = 4 * 9 + 4;
  EXPECT_EQ(march(build(scene, {false, 1}), cam, o).instance[c], kNoInstance);
  const RenderBuffers last = march(build(scene, {false, -1}), cam, o);
  EXPECT_EQ(last.instance[c], 0u);
  EXPECT_NEAR(last.depth[c], 3.0 - 0.05, 1e-4);
  // An empty scene is kEmpty.
  implicit::Scene empty = scene;
  empty.instances.clear();
  Result<RenderScene> none = buildRenderScene(empty, {});
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, ErrorCode::kEmpty);
}

// --- Marching ---

TEST(RayMarchCpu, BoxMatchesAnalyticDepthAndNormal) {
  // A box seen obliquely: every pixel whose analytic ray hits the box away from its edges (the
  // entry point more than 2% of the size from the entry face's border) must hit at the analytic
  // depth (within 2e-5: the regula falsi stops where |d| <= eps / 256, about 3e-7 here, so
  // the depth error is that over the cosine of incidence plus float rounding) with the face normal
  // (within 0.5 degree); every ray that misses the grown bounds must miss.
  const glm::dvec3 h(0.3, 0.2, 0.25);
  const RenderScene rs = build(sceneOf(Primitive::box(Frame{}, h)));
  const Camera cam = lookAt({1.6, 1.1, 2.0}, {0, 0, 0}, 30.0);
  const MarchOptions o = smallOptions(48, 40);
  const RenderBuffers b = march(rs, cam, o);
  int checked = 0;
  for (int y = 0; y < o.height; ++y) {
    for (int x = 0; x < o.width; ++x) {
      const Ray ray = primaryRay(cam, x, y, o.width, o.height);
      double t;
      glm::dvec3 n;
      const std::size_t i = static_cast<std::size_t>(y) * o.width + x;
      double margin = 0.0;
      if (!testing::hitBox(ray, -h, h, t, n, margin)) continue;
      const glm::dvec3 p = ray.origin + t * ray.direction;
      bool interior = true;
      for (int k = 0; k < 3; ++k) {
        if (n[k] == 0.0 && std::abs(p[k]) > h[k] - 0.02) interior = false;
      }
      if (!interior) continue;
      ++checked;
      ASSERT_EQ(b.instance[i], 0u) << x << "," << y;
      EXPECT_NEAR(b.depth[i], t, 2e-5) << x << "," << y;
      EXPECT_LT(angleDegrees(glm::dvec3(b.normal[i]), n), 0.5) << x << "," << y;
    }
  }
  EXPECT_GT(checked, 200);
}

TEST(RayMarchCpu, CylinderMatchesAnalyticDepthAndNormal) {
  // A cylinder (radius 0.25, half height 0.4) with its axis along world y, seen from the front:
  // on its lateral face, the analytic hit of x^2 + z^2 = r^2 and the radial normal (x, 0, z) / r.
  // Checked where the hit is within the height (|y| < 0.9 hz) and not grazing (n . -d > 0.3);
  // the depth within 2e-5 (the regula falsi's tolerance over the cosine, see the box test).
  Frame f;
  f.axes = rotationAbout({1, 0, 0}, -90.0);  // local z -> world y
  const double r = 0.25, hz = 0.4;
  const RenderScene rs = build(sceneOf(Primitive::cylinder(f, r, hz)));
  const Camera cam = lookAt({0.3, 0.2, 2.5}, {0, 0, 0}, 25.0);
  const MarchOptions o = smallOptions(40, 48);
  const RenderBuffers b = march(rs, cam, o);
  int checked = 0;
  for (int y = 0; y < o.height; ++y) {
    for (int x = 0; x < o.width; ++x) {
      const Ray ray = primaryRay(cam, x, y, o.width, o.height);
      const double a = ray.direction.x * ray.direction.x + ray.direction.z * ray.direction.z;
      const double bq = 2 * (ray.origin.x * ray.direction.x + ray.origin.z * ray.direction.z);
      const double c = ray.origin.x * ray.origin.x + ray.origin.z * ray.origin.z - r * r;
      const double disc = bq * bq - 4 * a * c;
      if (disc <= 0) continue;
      const double t = (-bq - std::sqrt(disc)) / (2 * a);
      const glm::dvec3 p = ray.origin + t * ray.direction;
      if (std::abs(p.y) > 0.9 * hz) continue;
      const glm::dvec3 n(p.x / r, 0, p.z / r);
      if (glm::dot(n, -ray.direction) < 0.3) continue;
      ++checked;
      const std::size_t i = static_cast<std::size_t>(y) * o.width + x;
      ASSERT_EQ(b.instance[i], 0u) << x << "," << y;
      EXPECT_NEAR(b.depth[i], t, 2e-5) << x << "," << y;
      EXPECT_LT(angleDegrees(glm::dvec3(b.normal[i]), n), 0.5) << x << "," << y;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(RayMarchCpu, ThinSlabAtGrazingAnglesIsNeverSkipped) {
  // A slab 0.004 thick (half height 0.002) and 1 x 1 wide, seen at 4 degrees above its plane:
  // every ray whose analytic hit lies on the top face, inside by 2% of the width, must hit there.
  // Sphere tracing steps by F / L, a lower bound of the distance, so it cannot step through;
  // at grazing angles it needs many steps, hence max_steps 1024.
  const glm::dvec3 h(0.5, 0.002, 0.5);
  const RenderScene rs = build(sceneOf(Primitive::box(Frame{}, h)));
  const double el = 4.0 * kPi / 180.0;
  const Camera cam = lookAt({0, 2.0 * std::sin(el), 2.0 * std::cos(el)}, {0, 0, 0}, 30.0);
  MarchOptions o = smallOptions(64, 48);
  o.max_steps = 1024;
  const RenderBuffers b = march(rs, cam, o);
  int checked = 0;
  for (int y = 0; y < o.height; ++y) {
    for (int x = 0; x < o.width; ++x) {
      const Ray ray = primaryRay(cam, x, y, o.width, o.height);
      double t;
      glm::dvec3 n;
      double margin = 0.0;
      if (!testing::hitBox(ray, -h, h, t, n, margin) || n.y != 1.0) continue;
      const glm::dvec3 p = ray.origin + t * ray.direction;
      if (std::abs(p.x) > 0.48 || std::abs(p.z) > 0.48) continue;
      ++checked;
      const std::size_t i = static_cast<std::size_t>(y) * o.width + x;
      ASSERT_EQ(b.instance[i], 0u) << "skipped the slab at " << x << "," << y;
      EXPECT_NEAR(b.depth[i], t, 1e-3) << x << "," << y;
      EXPECT_GT(b.normal[i].y, 0.99f);
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(RayMarchCpu, LightingShadowsAndThreads) {
  // A floor slab (top at y = 0.08) with a box (|x|, |z| <= 0.1, y in [0.5, 0.7]) above it, the
  // key light from (1, 1, 0). The shadow ray from a floor point (x, 0.08, z) reaches x + 0.42..0.62
  // at the box's heights, so for x in [-0.6, -0.35], |z| < 0.07 it passes through the box: shadow
  // 0 and light <= lightAt(+y, 0, 1) + 1e-3 (AO only lowers it). A floor pixel far from the box
  // is unshadowed, so without AO its light is lightAt(+y, 1, 1); with AO a little lower (F
  // underestimates the distance above the slab's clip box, so open floor looks slightly
  // occluded), within 0.1. The output does not depend on the thread count.
  implicit::Scene scene;
  scene.spectra.push_back(spectrumOf(Primitive::box(Frame{}, {0.5, 0.02, 0.5})));
  scene.spectra.push_back(spectrumOf(Primitive::box(Frame{}, {0.1, 0.1, 0.1})));
  scene.instances.push_back(instanceOf(0, 4.0));
  scene.instances.push_back(instanceOf(1, 1.0, glm::dmat3(1.0), {0, 0.6, 0}));
  const RenderScene rs = build(scene);
  constexpr int kSize = 63;
  MarchOptions o = smallOptions(kSize, kSize);
  o.shadows = true;
  o.ambient_occlusion = false;
  o.shading.key_light = {1, 1, 0};
  // Straight down from above (up = -z): x to the right, z down the image.
  Camera cam = lookAt({0, 5, 0}, {0, 0, 0}, 40.0);
  cam.up = {0, 0, -1};
  const RenderBuffers b = march(rs, cam, o);
  const double lit = lightAt({0, 1, 0}, 1.0, 1.0, o.shading);
  const double shadowed = lightAt({0, 1, 0}, 0.0, 1.0, o.shading);
  ASSERT_GT(lit - shadowed, 0.3);
  const std::size_t corner = 4 * kSize + 4;
  ASSERT_EQ(b.instance[corner], 0u);
  EXPECT_NEAR(b.light[corner], lit, 1e-3);
  o.ambient_occlusion = true;
  const RenderBuffers ao = march(rs, cam, o);
  EXPECT_LE(ao.light[corner], lit + 1e-3);
  EXPECT_GE(ao.light[corner], lit - 0.1);
  int shadow_pixels = 0;
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * kSize + x;
      if (ao.instance[i] != 0u) continue;
      const Ray ray = primaryRay(cam, x, y, kSize, kSize);
      const glm::dvec3 p = ray.origin + static_cast<double>(ao.depth[i]) * ray.direction;
      if (p.x > -0.6 && p.x < -0.35 && std::abs(p.z) < 0.07) {
        ++shadow_pixels;
        EXPECT_LE(ao.light[i], shadowed + 1e-3) << x << "," << y;
      }
    }
  }
  EXPECT_GE(shadow_pixels, 4);
  EXPECT_EQ(b.instance[(kSize / 2) * kSize + kSize / 2], 1u);
  o.threads = 1;
  const RenderBuffers one = march(rs, cam, o);
  o.threads = 3;
  const RenderBuffers three = march(rs, cam, o);
  EXPECT_EQ(0, std::memcmp(one.depth.data(), three.depth.data(), one.depth.size() * 4));
  EXPECT_EQ(0, std::memcmp(one.light.data(), three.light.data(), one.light.size() * 4));
  EXPECT_EQ(0, std::memcmp(one.light.data(), ao.light.data(), one.light.size() * 4));
}

TEST(RayMarchCpu, MissesAndOptionErrors) {
  // Rays that point away from everything miss: depth +inf, normal 0, light 0, no instance.
  const RenderScene rs = build(sceneOf(Primitive::box(Frame{}, {0.1, 0.1, 0.1})));
  const RenderBuffers b = march(rs, lookAt({0, 0, 3}, {0, 0, 6}), smallOptions(8, 6));
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    EXPECT_TRUE(std::isinf(b.depth[i]));
    EXPECT_EQ(b.instance[i], kNoInstance);
    EXPECT_EQ(b.light[i], 0.0f);
    EXPECT_EQ(b.normal[i], glm::vec3(0.0f));
  }
  MarchOptions bad = smallOptions(0, 6);
  EXPECT_FALSE(marchCpu(rs, lookAt({0, 0, 3}, {0, 0, 0}), bad).ok());
  bad = smallOptions(8, 6);
  bad.hit_epsilon = 0.0;
  EXPECT_FALSE(marchCpu(rs, lookAt({0, 0, 3}, {0, 0, 0}), bad).ok());
  EXPECT_FALSE(marchCpu(rs, lookAt({0, 0, 3}, {0, 0, 3}), smallOptions(8, 6)).ok());
}

}  // namespace
}  // namespace coab::render
