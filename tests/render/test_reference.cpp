// The Embree reference renderer (reference_renderer.h) on analytic scenes, the image styles
// (shading.h: composeImage), and the cross-check of the reference against the CPU twin of the ray
// marcher (render_scene.h: marchCpu) on depth and normals away from silhouettes.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "coab/implicit/spectrum.h"
#include "coab/implicit/spectrum_file.h"
#include "coab/render/camera.h"
#include "coab/render/contact_sheet.h"
#include "coab/render/reference_renderer.h"
#include "coab/render/render_scene.h"
#include "coab/render/shading.h"
#include "render/raymarch_test_support.h"

namespace coab::render {
namespace {

using implicit::Element;
using implicit::Frame;
using implicit::Primitive;
using implicit::Scene;
using implicit::SceneInstance;
using implicit::Spectrum;
using implicit::Subvolume;

constexpr double kPi = 3.14159265358979323846;

std::filesystem::path examplesDir() {
  return std::filesystem::path(COAB_TEST_DATA_DIR) / ".." / ".." / "scenes" / "examples";
}

Spectrum loadExample(const std::string& name) {
  Result<Spectrum> s = implicit::readSpectrum(examplesDir() / name);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? std::move(s).value() : Spectrum{};
}

// A one-level spectrum: the axis-aligned box [-half, half] in its frame.
Spectrum boxSpectrum(const glm::dvec3& half) {
  Spectrum s;
  s.source = "box";
  s.bbox = {-half, half};
  Element e;
  e.subvolume = Subvolume::fromPrimitive(Primitive::box(Frame{}, half));
  s.levels.push_back({{e}});
  return s;
}

glm::dmat3 rotationY(double degrees) {
  const double a = degrees * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  glm::dmat3 r(1.0);
  r[0] = {c, 0.0, -s};  // image of x
  r[2] = {s, 0.0, c};   // image of z
  return r;
}

RenderScene build(const Scene& scene, LevelChoice levels = {}) {
  Result<RenderScene> rs = buildRenderScene(scene, levels);
  EXPECT_TRUE(rs.ok()) << (rs.ok() ? "" : rs.error().message);
  return rs.ok() ? std::move(rs).value() : RenderScene{};
}

ReferenceOptions smallOptions(int w, int h) {
  ReferenceOptions o;
  o.width = w;
  o.height = h;
  o.threads = 2;
  return o;
}

// --- Reference on analytic scenes ---------------------------------------------------------------

// One box instance under a spectrum transform (scale 1.5, offset) and an instance transform
// (scale 2, 90 degrees about y, a translation). The world box is axis-aligned again (a quarter
// turn swaps x and z), so the exact depth and face normal of every pixel follow from the slab
// test; a flat face is meshed exactly by marching cubes (F is affine across it), so depth agrees
// to float precision (1e-4 relative) and the grad F normals are exact on the face's interior.
TEST(Reference, OneTransformedBoxHasAnalyticDepthAndNormals) {
  const glm::dvec3 half(0.3, 0.2, 0.25);
  Scene scene;
  scene.spectra.push_back(boxSpectrum(half));
  scene.spectra[0].transform.scale = 1.5;
  scene.spectra[0].transform.offset = {0.1, 0.0, 0.0};
  SceneInstance inst;
  inst.scale = 2.0;
  inst.rotation = rotationY(90.0);
  inst.translation = {0.0, 0.5, 0.0};
  scene.instances.push_back(inst);
  const RenderScene rs = build(scene);
  ASSERT_EQ(rs.instances.size(), 1u);

  // World box: centre 2 R (0.1, 0, 0) + t = (0, 0.5, -0.2); half extents 3 (hz, hy, hx).
  const glm::dvec3 centre(0.0, 0.5, -0.2);
  const glm::dvec3 whalf = 3.0 * glm::dvec3(half.z, half.y, half.x);
  const glm::dvec3 lo = centre - whalf, hi = centre + whalf;

  Camera camera;
  camera.eye = {2.5, 3.0, 6.0};
  camera.target = centre;
  const int w = 96, h = 72;
  ReferenceBuildOptions bo;
  bo.resolution = 48;
  Result<RenderBuffers> rb = renderReference(rs, camera, smallOptions(w, h), bo);
  ASSERT_TRUE(rb.ok()) << rb.error().message;
  const RenderBuffers& b = *rb;
  ASSERT_EQ(b.width, w);
  ASSERT_EQ(b.height, h);
  // Margin: a few tessellation cells (the box's world extent over 48 cells is about 0.04).
  const double cell = 2.0 * glm::length(whalf) / 48.0;
  int hits = 0, misses = 0, checked_faces[3] = {0, 0, 0};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      const Ray ray = primaryRay(camera, x, y, w, h);
      double t = 0.0, margin = 0.0;
      glm::dvec3 n;
      const bool hit = testing::hitBox(ray, lo, hi, t, n, margin);
      if (hit && margin > 2.0 * cell) {
        ++hits;
        ASSERT_EQ(b.instance[i], 0u) << x << ", " << y;
        EXPECT_NEAR(b.depth[i], t, 1e-4 * t) << x << ", " << y;
        EXPECT_GT(glm::dot(glm::dvec3(b.normal[i]), n), std::cos(1e-3)) << x << ", " << y;
        for (int k = 0; k < 3; ++k)
          checked_faces[k] += n[k] != 0.0;
      } else if (!hit) {
        // The ray misses the box; it must miss the mesh too unless it grazes the box within a
        // cell (the ray passes the box at a distance; test: the box grown by a cell is missed).
        double tg, mg;
        glm::dvec3 ng;
        if (!testing::hitBox(ray, lo - cell, hi + cell, tg, ng, mg)) {
          ++misses;
          EXPECT_EQ(b.instance[i], kNoInstance) << x << ", " << y;
          EXPECT_TRUE(std::isinf(b.depth[i]));
          EXPECT_EQ(b.light[i], 0.0f);
          EXPECT_EQ(glm::length(b.normal[i]), 0.0f);
        }
      }
    }
  }
  // The view from (+x, +y, +z) sees three faces; each must have been checked.
  EXPECT_GT(hits, 300);
  EXPECT_GT(misses, 500);
  for (int k = 0; k < 3; ++k)
    EXPECT_GT(checked_faces[k], 30) << "face axis " << k;
}

// A lone convex box: no ray leaving its surface can hit it again, so every shadow and AO ray
// escapes and the light is lightAt(n, 1, 1) exactly on every face (float rounding only).
TEST(Reference, ConvexBoxIsNeitherShadowedNorOccluded) {
  Scene scene;
  scene.spectra.push_back(boxSpectrum({0.3, 0.3, 0.3}));
  scene.instances.push_back({});
  const RenderScene rs = build(scene);
  const Camera camera = frameBounds(rs.bounds, 1.0);
  ReferenceBuildOptions bo;
  bo.resolution = 32;
  ReferenceOptions o = smallOptions(48, 48);
  Result<RenderBuffers> rb = renderReference(rs, camera, o, bo);
  ASSERT_TRUE(rb.ok()) << rb.error().message;
  int hits = 0;
  for (std::size_t i = 0; i < rb->depth.size(); ++i) {
    if (rb->instance[i] == kNoInstance) continue;
    ++hits;
    const double expected = lightAt(glm::dvec3(rb->normal[i]), 1.0, 1.0, o.shading);
    EXPECT_NEAR(rb->light[i], expected, 1e-6) << i;
  }
  EXPECT_GT(hits, 200);
}

// A small box floating above a wide slab, the key light at 45 degrees toward +x: a slab point p
// is in the box's shadow when p + s (1, 1, 0) meets the box (x, z in [-0.2, 0.2], y in
// [0.4, 0.8]), i.e. for p.x in [-0.95, -0.15] and |p.z| < 0.2 on the slab's top (y = 0.05), so
// there light = ambient only; points with p.x > 0.2 are lit (light = key + ambient). AO is off,
// so the ambient term is exact.
TEST(Reference, HardShadowUnderAnOccluder) {
  Scene scene;
  // The slab is thick (0.4, several cells) so that every grid vertex within a cell of its top
  // face sees the top plane's F, which marching cubes then interpolates exactly.
  scene.spectra.push_back(boxSpectrum({1.0, 0.2, 1.0}));  // slab
  scene.spectra.push_back(boxSpectrum({0.2, 0.2, 0.2}));  // occluder
  SceneInstance slab;
  slab.translation = {0.0, -0.15, 0.0};  // top at y = 0.05
  scene.instances.push_back(slab);
  SceneInstance above;
  above.spectrum = 1;
  above.translation = {0.0, 0.6, 0.0};
  scene.instances.push_back(above);
  const RenderScene rs = build(scene);
  Camera camera;
  camera.eye = {0.0, 4.0, 1.5};
  camera.target = {0.0, 0.0, 0.0};
  ReferenceOptions o = smallOptions(64, 64);
  o.ambient_occlusion = false;
  o.shading.key_light = {1.0, 1.0, 0.0};
  ReferenceBuildOptions bo;
  bo.resolution = 32;
  Result<ReferenceScene> ref = ReferenceScene::build(rs, bo);
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  EXPECT_EQ(ref->stats().instances, 2u);
  Result<RenderBuffers> rb = ref->render(camera, o);
  ASSERT_TRUE(rb.ok()) << rb.error().message;
  const glm::dvec3 up(0.0, 1.0, 0.0);
  const double lit = lightAt(up, 1.0, 1.0, o.shading), dark = lightAt(up, 0.0, 1.0, o.shading);
  ASSERT_GT(lit - dark, 0.4);
  int shadowed = 0, lighted = 0;
  for (int y = 0; y < o.height; ++y) {
    for (int x = 0; x < o.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * o.width + x;
      if (rb->instance[i] != 0u) continue;
      const Ray ray = primaryRay(camera, x, y, o.width, o.height);
      const glm::dvec3 p = ray.origin + static_cast<double>(rb->depth[i]) * ray.direction;
      // The slab's top face (its mesh lies within a small fraction of a cell of y = 0.05).
      if (rb->normal[i].y < 0.9999f || std::fabs(p.y - 0.05) > 0.01) continue;
      if (p.x > -0.85 && p.x < -0.25 && std::fabs(p.z) < 0.15) {  // the shadow's core
        ++shadowed;
        EXPECT_NEAR(rb->light[i], dark, 1e-5) << x << ", " << y;
      } else if (p.x > 0.3 && p.x < 0.9 && std::fabs(p.z) < 0.9) {
        ++lighted;
        EXPECT_NEAR(rb->light[i], lit, 1e-5) << x << ", " << y;
      }
    }
  }
  EXPECT_GT(shadowed, 20);
  EXPECT_GT(lighted, 200);
}

// Every pixel depends on its own rays only: one thread and three give the same buffers.
TEST(Reference, SameBuffersForAnyThreadCount) {
  Scene scene;
  scene.spectra.push_back(loadExample("box_with_hole.json"));
  scene.instances.push_back({});
  scene.instances[0].level = 2;
  const RenderScene rs = build(scene);
  const Camera camera = frameBounds(rs.bounds, 4.0 / 3.0);
  ReferenceBuildOptions bo;
  bo.resolution = 40;
  Result<ReferenceScene> ref = ReferenceScene::build(rs, bo);
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  ReferenceOptions o = smallOptions(48, 36);
  o.threads = 1;
  Result<RenderBuffers> a = ref->render(camera, o);
  o.threads = 3;
  Result<RenderBuffers> b = ref->render(camera, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->depth, b->depth);
  EXPECT_EQ(a->light, b->light);
  EXPECT_EQ(a->instance, b->instance);
  ASSERT_EQ(a->normal.size(), b->normal.size());
  for (std::size_t i = 0; i < a->normal.size(); ++i)
    ASSERT_EQ(a->normal[i], b->normal[i]) << i;
}

TEST(Reference, RejectsBadOptions) {
  Scene scene;
  scene.spectra.push_back(boxSpectrum({0.3, 0.3, 0.3}));
  scene.instances.push_back({});
  const RenderScene rs = build(scene);
  ReferenceBuildOptions bo;
  bo.resolution = 2;  // below implicit::kMinResolution
  EXPECT_EQ(ReferenceScene::build(rs, bo).error().code, ErrorCode::kInvalidArgument);
  bo.resolution = 16;
  Result<ReferenceScene> ref = ReferenceScene::build(rs, bo);
  ASSERT_TRUE(ref.ok());
  ReferenceOptions o = smallOptions(0, 10);
  EXPECT_EQ(ref->render(frameBounds(rs.bounds, 1.0), o).error().code, ErrorCode::kInvalidArgument);
  o = smallOptions(8, 8);
  Camera bad;
  bad.eye = bad.target;
  EXPECT_EQ(ref->render(bad, o).error().code, ErrorCode::kInvalidArgument);
}

// --- composeImage ---------------------------------------------------------------------------

RenderBuffers emptyBuffers(int w, int h) {
  RenderBuffers b;
  b.width = w;
  b.height = h;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  b.depth.assign(n, std::numeric_limits<float>::infinity());
  b.normal.assign(n, glm::vec3(0.0f));
  b.light.assign(n, 0.0f);
  b.instance.assign(n, kNoInstance);
  return b;
}

void setHit(RenderBuffers& b, int x, int y, float depth, glm::vec3 n, float light,
            std::uint32_t id = 0) {
  const std::size_t i = static_cast<std::size_t>(y) * b.width + x;
  b.depth[i] = depth;
  b.normal[i] = n;
  b.light[i] = light;
  b.instance[i] = id;
}

std::uint8_t grey(const Image& im, int x, int y) {
  return im.rgb[3 * (static_cast<std::size_t>(y) * im.width + x)];
}

TEST(Compose, RejectsInconsistentBuffersAndOptions) {
  RenderBuffers b = emptyBuffers(8, 6);
  b.light.pop_back();
  EXPECT_EQ(composeImage(b, Style::kShaded).error().code, ErrorCode::kInvalidArgument);
  b = emptyBuffers(8, 6);
  ShadingOptions o;
  o.hatch_spacing = 1;
  EXPECT_EQ(composeImage(b, Style::kPen, o).error().code, ErrorCode::kInvalidArgument);
  o = {};
  o.key_light = glm::dvec3(0.0);
  EXPECT_EQ(composeImage(b, Style::kShaded, o).error().code, ErrorCode::kInvalidArgument);
}

// Shaded: a miss shows the sky gradient at its row, a hit albedo * light (shading.h).
TEST(Compose, ShadedIsAlbedoTimesLightOverTheSky) {
  RenderBuffers b = emptyBuffers(10, 20);
  setHit(b, 3, 7, 1.0f, {0, 0, 1}, 0.5f);
  ShadingOptions o;
  Result<Image> im = composeImage(b, Style::kShaded, o);
  ASSERT_TRUE(im.ok());
  ASSERT_EQ(im->width, 10);
  ASSERT_EQ(im->height, 20);
  ASSERT_EQ(im->rgb.size(), 10u * 20u * 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(im->rgb[3 * (7 * 10 + 3) + k], std::lround(255.0 * o.albedo[k] * 0.5));
    const float t0 = 0.5f / 20.0f, t19 = 19.5f / 20.0f;
    EXPECT_EQ(im->rgb[3 * 0 + k],
              std::lround(255.0 * (kSkyTop[k] + (kSkyBottom[k] - kSkyTop[k]) * t0)));
    EXPECT_EQ(im->rgb[3 * (19 * 10) + k],
              std::lround(255.0 * (kSkyTop[k] + (kSkyBottom[k] - kSkyTop[k]) * t19)));
  }
}

// Pen: a fully lit square on paper gets a one-pixel black outline on its own border pixels (the
// nearer side of each hit/miss edge), white inside, white paper outside.
TEST(Compose, PenOutlinesASilhouetteAndLeavesLitAreasWhite) {
  RenderBuffers b = emptyBuffers(20, 20);
  for (int y = 5; y < 15; ++y)
    for (int x = 5; x < 15; ++x)
      setHit(b, x, y, 2.0f, {0, 0, 1}, 1.0f);
  Result<Image> im = composeImage(b, Style::kPen);
  ASSERT_TRUE(im.ok());
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 20; ++x) {
      const bool inside = x >= 5 && x < 15 && y >= 5 && y < 15;
      const bool border = inside && (x == 5 || x == 14 || y == 5 || y == 14);
      EXPECT_EQ(grey(*im, x, y), border ? kInk : 255) << x << ", " << y;
    }
  }
}

// Pen with the camera: a plane seen at a grazing angle (its normal 84 degrees from the view
// axis) has neighbouring depths several percent apart, which the plain relative test inks
// across the whole face; with the camera each pixel lies on its neighbour's tangent plane, so
// no pixel is inked. Two fronto-parallel planes of one instance at depths 5 and 8 (an occluding
// edge) are still outlined with the camera.
TEST(Compose, PenWithTheCameraOutlinesOccludersButNotSteepFaces) {
  // A narrow view (10 degrees) keeps every ray in front of the plane: n . r < 0 across it.
  constexpr int kW = 32, kH = 32;
  Camera camera;
  camera.eye = glm::dvec3(0.0);
  camera.target = glm::dvec3(0.0, 0.0, -1.0);
  camera.fov_y_degrees = 10.0;
  auto count = [&](const RenderBuffers& b, const Camera* c) {
    Result<Image> im = composeImage(b, Style::kPen, {}, c);
    EXPECT_TRUE(im.ok());
    int inked = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        inked += im.ok() && grey(*im, x, y) == kInk;
    return inked;
  };
  // The plane n . p = n . p0 through p0 = (0, 0, -5): the ray t r meets it at t = n.p0 / n.r.
  const double angle = 84.0 * 3.14159265358979323846 / 180.0;
  const glm::dvec3 n(std::sin(angle), 0.0, std::cos(angle));
  RenderBuffers steep = emptyBuffers(kW, kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const glm::dvec3 r = primaryRay(camera, x, y, kW, kH).direction;
      const double t = glm::dot(n, glm::dvec3(0.0, 0.0, -5.0)) / glm::dot(n, r);
      const glm::dvec3 facing = glm::dot(n, r) < 0.0 ? n : -n;
      setHit(steep, x, y, static_cast<float>(t), glm::vec3(facing), 1.0f);
    }
  }
  EXPECT_GT(count(steep, nullptr), kW * kH / 2);
  EXPECT_EQ(count(steep, &camera), 0);

  RenderBuffers step = emptyBuffers(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      setHit(step, x, y, x < kW / 2 ? 5.0f : 8.0f, {0, 0, 1}, 1.0f);
  EXPECT_EQ(count(step, &camera), kH);  // the nearer column of the edge
  EXPECT_EQ(count(step, nullptr), kH);
}

// Pen edges between two hits: a different instance, a depth jump, or a crease ink the nearer
// pixel; a small normal change (10 degrees < 40) and a small depth change (1% < 2%) do not.
TEST(Compose, PenMarksInstanceChangesDepthJumpsAndCreases) {
  auto column = [](float depth_right, glm::vec3 n_right, std::uint32_t id_right) {
    RenderBuffers b = emptyBuffers(8, 4);
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 8; ++x) {
        if (x < 4) {
          setHit(b, x, y, 1.0f, {0, 0, 1}, 1.0f, 0);
        } else {
          setHit(b, x, y, depth_right, n_right, 1.0f, id_right);
        }
      }
    }
    Result<Image> im = composeImage(b, Style::kPen);
    EXPECT_TRUE(im.ok());
    int inked = 0;
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 8; ++x)
        inked += grey(*im, x, y) == kInk;
    return std::make_pair(inked, im.ok() ? grey(*im, 3, 1) == kInk : false);
  };
  const float s10 = static_cast<float>(std::sin(10.0 * kPi / 180.0)),
              c10 = static_cast<float>(std::cos(10.0 * kPi / 180.0));
  // Another instance at the same depth: the tie goes to the left pixel (row-major first).
  EXPECT_EQ(column(1.0f, {0, 0, 1}, 1), std::make_pair(4, true));
  // Depth 1 vs 1.5: the left (nearer) column is inked.
  EXPECT_EQ(column(1.5f, {0, 0, 1}, 0), std::make_pair(4, true));
  // Depth 1 vs 0.5: the right column (nearer) is inked, the left is not.
  EXPECT_EQ(column(0.5f, {0, 0, 1}, 0), std::make_pair(4, false));
  // A 90 degree crease.
  EXPECT_EQ(column(1.0f, {1, 0, 0}, 0), std::make_pair(4, true));
  // Below the thresholds: nothing.
  EXPECT_EQ(column(1.01f, {s10, 0, c10}, 0), std::make_pair(0, false));
}

// Hatching follows the tone exactly as specified: tone 0.4 draws only the strokes x + y = 0
// (mod s); tone 0.9 draws all four families; light 1 draws none.
TEST(Compose, PenHatchingDensityFollowsTheTone) {
  const int w = 30, h = 24, s = 6;
  auto render = [&](float light) {
    RenderBuffers b = emptyBuffers(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        setHit(b, x, y, 1.0f, {0, 0, 1}, light);
    ShadingOptions o;
    o.hatch_spacing = s;
    Result<Image> im = composeImage(b, Style::kPen, o);
    EXPECT_TRUE(im.ok());
    return std::move(im).value();
  };
  const Image light = render(1.0f), mid = render(0.6f), dark = render(0.1f);
  int mid_count = 0, dark_count = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      EXPECT_EQ(grey(light, x, y), 255);
      const bool a0 = (x + y) % s == 0;
      EXPECT_EQ(grey(mid, x, y), a0 ? kHatchInk : 255) << x << ", " << y;
      const int a = (x + y) % s, d = ((x - y) % s + s) % s;
      const bool any = a == 0 || a == s / 2 || d == 0 || d == s / 2;
      EXPECT_EQ(grey(dark, x, y), any ? kHatchInk : 255) << x << ", " << y;
      mid_count += grey(mid, x, y) != 255;
      dark_count += grey(dark, x, y) != 255;
    }
  }
  EXPECT_GT(dark_count, 2 * mid_count);
}

// The pen image of a rendered box: outlines exist, and it is mostly white paper; the same buffers
// give the same bytes.
TEST(Compose, PenImageOfARenderedBoxIsMostlyPaperAndDeterministic) {
  Scene scene;
  scene.spectra.push_back(loadExample("house.json"));
  scene.instances.push_back({});
  scene.instances[0].level = 2;
  const RenderScene rs = build(scene);
  const Camera camera = frameBounds(rs.bounds, 4.0 / 3.0);
  ReferenceBuildOptions bo;
  bo.resolution = 48;
  Result<RenderBuffers> rb = renderReference(rs, camera, smallOptions(80, 60), bo);
  ASSERT_TRUE(rb.ok()) << rb.error().message;
  Result<Image> a = composeImage(*rb, Style::kPen);
  Result<Image> b = composeImage(*rb, Style::kPen);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->rgb, b->rgb);
  std::size_t white = 0, ink = 0;
  for (std::size_t i = 0; i < a->rgb.size(); i += 3) {
    white += a->rgb[i] == 255;
    ink += a->rgb[i] == kInk;
  }
  const std::size_t n = a->rgb.size() / 3;
  EXPECT_GT(white, n * 6 / 10);
  EXPECT_GT(ink, 50u);
  Result<Image> shaded = composeImage(*rb, Style::kShaded);
  ASSERT_TRUE(shaded.ok());
  EXPECT_NE(shaded->rgb, a->rgb);
}

// --- Cross-check: Embree reference vs the ray marcher's CPU twin --------------------------------

// A pixel is away from silhouettes when its 3 x 3 neighbourhood, in both images, shows only its
// own instance (no miss, no other instance).
bool interior(const RenderBuffers& a, const RenderBuffers& b, int x, int y) {
  const std::uint32_t id = a.instance[static_cast<std::size_t>(y) * a.width + x];
  if (id == kNoInstance) return false;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= a.width || yy >= a.height) return false;
      const std::size_t j = static_cast<std::size_t>(yy) * a.width + xx;
      if (a.instance[j] != id || b.instance[j] != id) return false;
    }
  }
  return true;
}

struct Agreement {
  int interior = 0;
  int agree = 0;
  double worst_depth = 0.0;  // relative
  double worst_degrees = 0.0;
  int mismatches = 0;
  std::string first_mismatches;  // the first 10, one line each
};

// Depth within `depth_tol` times the hit instance's world diagonal, normals within
// `angle_degrees`. On failure (< 99%) a diff image goes to TempDir: red = depth, green = normal.
Agreement compare(const RenderScene& rs, const RenderBuffers& ref, const RenderBuffers& march,
                  double depth_tol, double angle_degrees, const std::string& name) {
  Agreement out;
  Image diff;
  diff.width = ref.width;
  diff.height = ref.height;
  diff.rgb.assign(3 * static_cast<std::size_t>(ref.width) * ref.height, 255);
  const double cos_tol = std::cos(angle_degrees * kPi / 180.0);
  for (int y = 0; y < ref.height; ++y) {
    for (int x = 0; x < ref.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * ref.width + x;
      if (!interior(ref, march, x, y)) {
        diff.rgb[3 * i] = diff.rgb[3 * i + 1] = diff.rgb[3 * i + 2] = 200;
        continue;
      }
      ++out.interior;
      const double diag = glm::length(rs.instances[ref.instance[i]].world_bounds.max -
                                      rs.instances[ref.instance[i]].world_bounds.min);
      const double dd = std::fabs(static_cast<double>(ref.depth[i]) - march.depth[i]) / diag;
      const double c = std::clamp(static_cast<double>(glm::dot(glm::normalize(ref.normal[i]),
                                                               glm::normalize(march.normal[i]))),
                                  -1.0, 1.0);
      out.worst_depth = std::max(out.worst_depth, dd);
      out.worst_degrees = std::max(out.worst_degrees, std::acos(c) * 180.0 / kPi);
      const bool depth_ok = dd <= depth_tol, normal_ok = c >= cos_tol;
      if (depth_ok && normal_ok) ++out.agree;
      if (!(depth_ok && normal_ok) && ++out.mismatches <= 10) {
        char line[96];
        std::snprintf(line, sizeof(line),
                      "  pixel (%d, %d): depth %.4f diagonals, normal %.1f deg\n", x, y, dd,
                      std::acos(c) * 180.0 / kPi);
        out.first_mismatches += line;
      }
      diff.rgb[3 * i] = depth_ok ? 0 : 255;
      diff.rgb[3 * i + 1] = normal_ok ? 0 : 255;
      diff.rgb[3 * i + 2] = 0;
    }
  }
  if (out.agree < 0.99 * out.interior) {
    const std::filesystem::path p =
        std::filesystem::path(::testing::TempDir()) / ("reference_vs_march_" + name + ".png");
    if (writePng(p, diff).ok()) ADD_FAILURE() << "diff image: " << p.string();
  }
  return out;
}

void crossCheck(const Scene& scene, const std::string& name, int w = 120, int h = 90,
                int resolution = 256) {
  const RenderScene rs = build(scene);
  ASSERT_FALSE(rs.instances.empty());
  const Camera camera = frameBounds(rs.bounds, static_cast<double>(w) / h);
  ReferenceOptions ro = smallOptions(w, h);
  ro.ambient_occlusion = false;
  ReferenceBuildOptions bo;
  bo.resolution = resolution;
  Result<RenderBuffers> ref = renderReference(rs, camera, ro, bo);
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  MarchOptions mo;
  mo.width = w;
  mo.height = h;
  mo.shadows = false;
  mo.ambient_occlusion = false;
  mo.threads = 2;
  Result<RenderBuffers> march = marchCpu(rs, camera, mo);
  ASSERT_TRUE(march.ok()) << march.error().message;
  // Tolerances. Depth: the tessellation at 256 cells per longest side is within a cell (under
  // 1/256 of the instance's diagonal; 1/160 at 160 cells) of the surface, and the marcher stops
  // within hit_epsilon (1e-4) of the scene's diagonal and then refines: 0.01 of the instance's
  // diagonal covers both with a margin for grazing angles (measured worst: 0.0025). Normals: grad F
  // at the marcher's hit against grad F blended from mesh vertices under a cell away, 5 degrees;
  // across a crease the two may pick different faces within a cell of the edge, which is what the
  // 1% allows.
  const Agreement a = compare(rs, *ref, *march, 0.01, 5.0, name);
  // Enough of the image is compared (the objects cover about a tenth of it).
  EXPECT_GT(a.interior, 600) << name;
  ::testing::Test::RecordProperty(name + "_agreeing", a.agree);
  ::testing::Test::RecordProperty(name + "_interior", a.interior);
  std::printf("%s: %d of %d interior pixels agree (worst depth %.4f diagonals, normal %.2f deg)\n",
              name.c_str(), a.agree, a.interior, a.worst_depth, a.worst_degrees);
  EXPECT_GE(a.agree, 0.99 * a.interior)
      << name << ": " << a.agree << " of " << a.interior << " interior pixels agree; worst depth "
      << a.worst_depth << " diagonals, worst normal " << a.worst_degrees << " degrees; first "
      << "mismatches:\n"
      << a.first_mismatches;
  // Away from silhouettes both must see the same instance: interior() asked that already; the
  // unlit lighting (no shadow, no AO in either) must agree where the normals do.
}

TEST(CrossCheck, BoxWithHoleReferenceAgreesWithTheMarcher) {
  Scene scene;
  scene.spectra.push_back(loadExample("box_with_hole.json"));
  SceneInstance inst;
  inst.level = 2;
  inst.rotation = rotationY(25.0);
  scene.instances.push_back(inst);
  crossCheck(scene, "box_with_hole");
}

TEST(CrossCheck, FourInstanceSceneReferenceAgreesWithTheMarcher) {
  Scene scene;
  for (const char* name :
       {"house.json", "blended_box_cone.json", "mirrored_pair.json", "domed_box.json"}) {
    scene.spectra.push_back(loadExample(name));
  }
  for (std::uint32_t s = 0; s < 4; ++s) {
    SceneInstance inst;
    inst.spectrum = s;
    inst.level = scene.spectra[s].levelCount();
    inst.scale = 0.8 + 0.15 * s;
    inst.rotation = rotationY(40.0 * s - 30.0);
    inst.translation = {1.4 * (s % 2), 0.1 * s, -1.4 * (s / 2)};
    scene.instances.push_back(inst);
  }
  crossCheck(scene, "four_instances");
}

// Real co-abstracted collections (tests/data/scenes/README.md: coabstract collection on the
// bundled chairs and on the street and table-top placements), every instance at its chosen level,
// framed by frameBounds. Larger images than the example scenes: the models cover less of them.
void crossCheckFile(const std::string& file) {
  Result<Scene> scene =
      implicit::readScene(std::filesystem::path(COAB_TEST_DATA_DIR) / "scenes" / file);
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  scene->views.clear();  // the framing of the bounds, as for the example scenes
  // 160 cells: the street's 14 geometries tessellate in a third of the time of 256 cells.
  crossCheck(*scene, file, 240, 135, 256);
}

TEST(CrossCheck, RealChairsReferenceAgreesWithTheMarcher) {
  crossCheckFile("default_chairs.coabscene");
}

TEST(CrossCheck, RealStreetReferenceAgreesWithTheMarcher) {
  crossCheckFile("street.coabscene");
}

TEST(CrossCheck, RealTableTopReferenceAgreesWithTheMarcher) {
  crossCheckFile("table_top.coabscene");
}

}  // namespace
}  // namespace coab::render
