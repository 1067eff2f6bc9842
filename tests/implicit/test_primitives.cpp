// Tests of the basic primitives (coab/implicit/primitive.h): closed-form volume and area against
// hand-computed values and against the tessellated mesh, the stratified surface samples, the
// exact signed distance, and validation.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "coab/implicit/primitive.h"
#include "coab/implicit/subvolume.h"
#include "coab/implicit/tessellate.h"
#include "implicit/implicit_test_support.h"

namespace coab::implicit {
namespace {

using testing::Rng;
constexpr double kPi = std::numbers::pi;

Frame rotatedFrame(Rng& rng) {
  Frame f;
  f.origin = rng.inBox(glm::dvec3(-0.3), glm::dvec3(0.3));
  f.axes = rng.rotation();
  return f;
}

// One primitive of each type, in general position.
std::vector<Primitive> onePerType() {
  Rng rng(7);
  return {
      Primitive::box(rotatedFrame(rng), {0.3, 0.2, 0.1}),
      Primitive::triangularPrism(rotatedFrame(rng), {{{-0.2, -0.1}, {0.3, -0.15}, {0.05, 0.25}}},
                                 0.15),
      Primitive::cylinder(rotatedFrame(rng), 0.2, 0.25),
      Primitive::truncatedCone(rotatedFrame(rng), 0.25, 0.1, 0.2),
  };
}

TEST(Primitive, ClosedFormsMatchHandComputedValues) {
  const Frame f;
  // Box 0.6 x 0.4 x 0.2: V = 0.048, A = 2 (0.24 + 0.08 + 0.12) = 0.88.
  EXPECT_NEAR(volume(Primitive::box(f, {0.3, 0.2, 0.1})), 0.048, 1e-15);
  EXPECT_NEAR(surfaceArea(Primitive::box(f, {0.3, 0.2, 0.1})), 0.88, 1e-15);
  // Right triangle with legs 0.3, 0.4 (hypotenuse 0.5), height 0.2: V = 0.06 * 0.2 = 0.012,
  // A = 2 * 0.06 + (0.3 + 0.4 + 0.5) * 0.2 = 0.36.
  const Primitive tri = Primitive::triangularPrism(f, {{{0, 0}, {0.3, 0}, {0, 0.4}}}, 0.1);
  EXPECT_NEAR(volume(tri), 0.012, 1e-15);
  EXPECT_NEAR(surfaceArea(tri), 0.36, 1e-15);
  // Cylinder r = 0.2, height 0.5: V = pi 0.04 0.5, A = 2 pi 0.04 + 2 pi 0.2 0.5.
  EXPECT_NEAR(volume(Primitive::cylinder(f, 0.2, 0.25)), kPi * 0.02, 1e-15);
  EXPECT_NEAR(surfaceArea(Primitive::cylinder(f, 0.2, 0.25)), kPi * 0.28, 1e-15);
  // Frustum r = 0.3 -> 0.1 over height 0.4 (slant 0.2 sqrt 5):
  // V = pi 0.4 / 3 (0.09 + 0.03 + 0.01), A = pi (0.09 + 0.01) + pi 0.4 * 0.2 sqrt 5.
  const Primitive cone = Primitive::truncatedCone(f, 0.3, 0.1, 0.2);
  EXPECT_NEAR(volume(cone), kPi * 0.4 / 3.0 * 0.13, 1e-15);
  EXPECT_NEAR(surfaceArea(cone), kPi * 0.1 + kPi * 0.4 * 0.2 * std::sqrt(5.0), 1e-15);
  // A full cone (top radius 0): V = pi r^2 h / 3, A = pi r^2 + pi r s.
  const Primitive full = Primitive::truncatedCone(f, 0.3, 0.0, 0.2);
  EXPECT_NEAR(volume(full), kPi * 0.09 * 0.4 / 3.0, 1e-15);
  EXPECT_NEAR(surfaceArea(full), kPi * 0.09 + kPi * 0.3 * 0.5, 1e-15);
}

// Marching cubes at resolution 256 (cells of 1/256 of the longest side of the grid, which spans
// the clip box: about 1/170 of these primitives' largest extent). Volume: smooth parts move by
// O(h^2 curvature) and each sharp edge loses a sliver of cross-section O(h^2), so the error is
// second order: measured -0.44% (triangular prism) at resolution 64 and under 0.03% at 256.
// Area: the facets chamfer every sharp edge, losing about 0.3 h of area per unit edge length,
// so the error is first order: measured -2.7% at 64, -1.4% at 128, -0.92% at 192 and at most
// -0.68% at 256 (the prism, with the most edge per area). Resolution 256 is the lowest power of
// two with room under 1% for both.
TEST(Primitive, VolumeAndAreaAgreeWithTheTessellatedMeshWithinOnePercent) {
  TessellationOptions options;
  options.resolution = 256;
  options.normals = false;
  options.optimize = false;
  for (const Primitive& p : onePerType()) {
    SCOPED_TRACE(std::string(primitiveTypeName(p.type)));
    const Element e = testing::elementOf(p);
    Result<AbstractionGeometry> g = AbstractionGeometry::build({&e, 1});
    ASSERT_TRUE(g.ok()) << g.error().message;
    Result<Tessellation> t = tessellate(*g, options);
    ASSERT_TRUE(t.ok()) << t.error().message;
    const double v = enclosedVolume(t->positions, t->triangles);
    const double a = testing::meshArea(t->positions, t->triangles);
    EXPECT_NEAR(v / volume(p), 1.0, 0.01);
    EXPECT_NEAR(a / surfaceArea(p), 1.0, 0.01);
  }
}

TEST(Primitive, SurfaceSamplesAreStratifiedOnTheSurfaceAndCarryTheExactArea) {
  for (const Primitive& p : onePerType()) {
    SCOPED_TRACE(std::string(primitiveTypeName(p.type)));
    const std::vector<SurfaceSample> samples = surfaceSamples(p, 500);
    // The count follows the target (rounding per face and per grid).
    EXPECT_GT(samples.size(), 400u);
    EXPECT_LT(samples.size(), 620u);
    double area = 0.0;
    std::vector<int> per_face(static_cast<std::size_t>(faceCount(p.type)), 0);
    for (const SurfaceSample& s : samples) {
      area += s.area;
      ++per_face[static_cast<std::size_t>(s.face)];
      // On the surface, with the outward unit normal: a step along it leaves the solid.
      EXPECT_NEAR(signedDistance(p, s.position), 0.0, 1e-12);
      EXPECT_NEAR(glm::length(s.normal), 1.0, 1e-12);
      EXPECT_NEAR(signedDistance(p, s.position + 1e-3 * s.normal), 1e-3, 1e-9);
    }
    // Every cell's area is exact (rectangles, congruent sub-triangles, equal-area ring sectors,
    // frustum bands), so the sum is the closed form up to rounding.
    EXPECT_NEAR(area, surfaceArea(p), 1e-12);
    for (int count : per_face)
      EXPECT_GT(count, 0);
  }
  // Deterministic.
  const Primitive p = onePerType()[3];
  const auto a = surfaceSamples(p, 300);
  const auto b = surfaceSamples(p, 300);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(a[i].position, b[i].position);
}

TEST(Primitive, SignedDistanceIsTheDistanceToTheSurface) {
  // The distance to the surface is at most the distance to any surface sample, and at least the
  // distance to the nearest sample minus the sample spacing. Inside/outside agrees with the base
  // subvolume F_s (an independent implementation: half-spaces of the faces).
  Rng rng(11);
  for (const Primitive& p : onePerType()) {
    SCOPED_TRACE(std::string(primitiveTypeName(p.type)));
    const std::vector<SurfaceSample> samples = surfaceSamples(p, 20000);
    double spacing = 0.0;
    for (const SurfaceSample& s : samples)
      spacing = std::max(spacing, std::sqrt(s.area));
    Result<CompiledSubvolume> sv = compileSubvolume(Subvolume::fromPrimitive(p));
    ASSERT_TRUE(sv.ok());
    const LocalBox b = localBounds(p);
    for (int i = 0; i < 200; ++i) {
      const glm::dvec3 local = rng.inBox(b.center - 1.5 * b.half, b.center + 1.5 * b.half);
      const glm::dvec3 x = p.frame.toWorld(local);
      const double d = signedDistance(p, x);
      double nearest = std::numeric_limits<double>::infinity();
      for (const SurfaceSample& s : samples)
        nearest = std::min(nearest, glm::length(x - s.position));
      EXPECT_LE(std::abs(d), nearest + 1e-12);
      EXPECT_GE(std::abs(d), nearest - spacing);
      const double f = evaluateSubvolume(*sv, x, nullptr);
      if (std::abs(f) > 1e-9) {
        EXPECT_EQ(d < 0.0, f < 0.0) << "point " << i;
      }
      EXPECT_EQ(contains(p, x), d < 0.0);
    }
  }
}

TEST(Primitive, DistanceInsideAlongTheAxisIsToTheNearestCap) {
  // On the axis of a frustum, at height z, the nearest surface point is on a cap when the caps
  // are closer than the slant: for r = 0.3 -> 0.1, h = 0.2, at z = 0.15 the top cap is 0.05 away
  // while the slant is farther (the local radius 0.125 times the cosine 0.89 of the half-angle,
  // about 0.11).
  const Primitive cone = Primitive::truncatedCone(Frame{}, 0.3, 0.1, 0.2);
  EXPECT_NEAR(signedDistance(cone, {0, 0, 0.15}), -0.05, 1e-15);
  // Far outside along +z, the nearest point is the top cap's disk: distance z - h.
  EXPECT_NEAR(signedDistance(cone, {0, 0, 1.2}), 1.0, 1e-15);
  // Beside the box's edge the distance is Euclidean, not max-norm: (0.5, 0.5) from corner
  // (0.3, 0.2) of a 0.6 x 0.4 box is hypot(0.2, 0.3).
  const Primitive box = Primitive::box(Frame{}, {0.3, 0.2, 0.1});
  EXPECT_NEAR(signedDistance(box, {0.5, 0.5, 0.0}), std::hypot(0.2, 0.3), 1e-15);
}

TEST(Primitive, ValidationRejectsDegenerateOrMalformedPrimitives) {
  const Frame f;
  EXPECT_TRUE(validatePrimitive(Primitive::box(f, {0.1, 0.1, 0.1})).ok());
  EXPECT_FALSE(validatePrimitive(Primitive::box(f, {0.1, 0.0, 0.1})).ok());
  EXPECT_FALSE(validatePrimitive(Primitive::box(f, {0.1, -0.1, 0.1})).ok());
  EXPECT_FALSE(validatePrimitive(Primitive::box(f, {0.1, NAN, 0.1})).ok());
  EXPECT_FALSE(validatePrimitive(Primitive::box(f, {0.1, 1e7, 0.1})).ok());
  // Clockwise and collinear triangles.
  EXPECT_FALSE(
      validatePrimitive(Primitive::triangularPrism(f, {{{0, 0}, {0, 1}, {1, 0}}}, 0.1)).ok());
  EXPECT_FALSE(
      validatePrimitive(Primitive::triangularPrism(f, {{{0, 0}, {1, 0}, {2, 1e-9}}}, 0.1)).ok());
  EXPECT_TRUE(
      validatePrimitive(Primitive::triangularPrism(f, {{{0, 0}, {1, 0}, {0, 1}}}, 0.1)).ok());
  // A cone may have one zero radius, not two.
  EXPECT_TRUE(validatePrimitive(Primitive::truncatedCone(f, 0.1, 0.0, 0.1)).ok());
  EXPECT_FALSE(validatePrimitive(Primitive::truncatedCone(f, 0.0, 0.0, 0.1)).ok());
  // Unused parameters must be zero.
  Primitive c = Primitive::cylinder(f, 0.1, 0.1);
  c.params[4] = 1.0;
  EXPECT_FALSE(validatePrimitive(c).ok());
  // Frames: not orthonormal, left-handed, not finite.
  Frame skew;
  skew.axes[0] = {1.0, 1e-3, 0.0};
  EXPECT_FALSE(validateFrame(skew).ok());
  Frame left;
  left.axes[2] = {0.0, 0.0, -1.0};
  EXPECT_FALSE(validateFrame(left).ok());
  Frame inf;
  inf.origin.x = INFINITY;
  EXPECT_FALSE(validateFrame(inf).ok());
  // float32 rounding of a rotation stays within the tolerance.
  Rng rng(3);
  Frame rounded;
  rounded.axes = rng.rotation();
  for (int k = 0; k < 3; ++k) {
    for (int r = 0; r < 3; ++r)
      rounded.axes[k][r] = static_cast<float>(rounded.axes[k][r]);
  }
  EXPECT_TRUE(validateFrame(rounded).ok());
}

}  // namespace
}  // namespace coab::implicit
