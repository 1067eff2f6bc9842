// Tests of the abstraction geometry (coab/implicit/geometry.h): the smooth minimum's stated
// properties, sharp CSG semantics, mirrored pairs, the gradient, the Lipschitz bound of G on
// random samples and against the distance to a fine tessellation, the bounds, and the fillet
// volume of the blended example against its closed form.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "coab/implicit/geometry.h"
#include "coab/implicit/spectrum.h"
#include "coab/implicit/tessellate.h"
#include "implicit/implicit_test_support.h"

namespace coab::implicit {
namespace {

using testing::Rng;

Element boxElement(const glm::dvec3& center, const glm::dvec3& half, Sign sign = Sign::kPositive,
                   double blend = 0.0) {
  Frame f;
  f.origin = center;
  Element e;
  e.subvolume = Subvolume::fromPrimitive(Primitive::box(f, half));
  e.sign = sign;
  e.blend_radius = blend;
  return e;
}

AbstractionGeometry build(const std::vector<Element>& elements) {
  Result<AbstractionGeometry> g = AbstractionGeometry::build(elements);
  if (!g.ok()) throw std::runtime_error(g.error().message);
  return std::move(g).value();
}

std::vector<Element> randomElements(Rng& rng, int count, double face_magnitude) {
  std::vector<Element> out;
  for (int i = 0; i < count; ++i)
    out.push_back(testing::randomElement(rng, i == 0, face_magnitude));
  return out;
}

TEST(SmoothMin, MatchesItsStatedProperties) {
  Rng rng(1);
  for (int i = 0; i < 2000; ++i) {
    const double a = rng.uniform(-1, 1), b = rng.uniform(-1, 1), k = rng.uniform(0, 0.5);
    double w;
    const double m = smoothMin(a, b, k, &w);
    // min - k/4 <= smin <= min, equal to min when |a - b| >= k.
    EXPECT_LE(m, std::min(a, b) + 1e-15);
    EXPECT_GE(m, std::min(a, b) - k / 4 - 1e-15);
    if (std::abs(a - b) >= k) {
      EXPECT_EQ(m, std::min(a, b));
    }
    // The weight is the partial derivative with respect to a, in [0, 1].
    EXPECT_GE(w, 0.0);
    EXPECT_LE(w, 1.0);
    const double h = 1e-7;
    if (std::abs(std::abs(a - b) - k) > 1e-5) {
      EXPECT_NEAR((smoothMin(a + h, b, k, nullptr) - smoothMin(a - h, b, k, nullptr)) / (2 * h), w,
                  1e-6);
      EXPECT_NEAR((smoothMin(a, b + h, k, nullptr) - smoothMin(a, b - h, k, nullptr)) / (2 * h),
                  1.0 - w, 1e-6);
    }
    // 1-Lipschitz in the max norm of (a, b): the property that keeps L_G = max L_s.
    const double a2 = a + rng.uniform(-0.2, 0.2), b2 = b + rng.uniform(-0.2, 0.2);
    EXPECT_LE(std::abs(smoothMin(a2, b2, k, nullptr) - m),
              std::max(std::abs(a2 - a), std::abs(b2 - b)) + 1e-15);
    // smax is the mirror image.
    EXPECT_EQ(smoothMax(a, b, k, nullptr), -smoothMin(-a, -b, k, nullptr));
  }
  // At a = b the blend is deepest: min - k/4. Continuous at |a - b| = k: the correction vanishes.
  EXPECT_DOUBLE_EQ(smoothMin(0.3, 0.3, 0.2, nullptr), 0.25);
  EXPECT_DOUBLE_EQ(smoothMin(0.0, 0.2, 0.2, nullptr), 0.0);
  EXPECT_EQ(smoothMin(0.1, 0.5, 0.0, nullptr), 0.1);
}

TEST(Geometry, SharpUnionAndDifference) {
  // Box A = [-0.5, 0.5]^3, box B = [0.3, 0.9] x [-0.1, 0.1]^2 added, box C = [-0.2, 0.2]^3 cut.
  const std::vector<Element> e = {boxElement({0, 0, 0}, glm::dvec3(0.5)),
                                  boxElement({0.6, 0, 0}, {0.3, 0.1, 0.1}),
                                  boxElement({0, 0, 0}, glm::dvec3(0.2), Sign::kNegative)};
  const AbstractionGeometry g = build(e);
  EXPECT_LT(g.evaluate({0.4, 0.4, 0.4}), 0.0);  // in A only
  EXPECT_LT(g.evaluate({0.8, 0.0, 0.0}), 0.0);  // in B only
  EXPECT_GT(g.evaluate({0.8, 0.3, 0.0}), 0.0);  // in neither
  EXPECT_GT(g.evaluate({0.0, 0.0, 0.0}), 0.0);  // cut out by C
  EXPECT_GT(g.evaluate({0.1, 0.1, 0.1}), 0.0);
  // Sharp CSG of max-norm offsets: F = max(min(F_A, F_B), -F_C); at the centre -F_C = 0.2.
  EXPECT_DOUBLE_EQ(g.evaluate({0, 0, 0}), 0.2);
  // The first element must be positive; an empty geometry is +infinity everywhere.
  std::vector<Element> bad = {boxElement({0, 0, 0}, glm::dvec3(0.5), Sign::kNegative)};
  EXPECT_FALSE(AbstractionGeometry::build(bad).ok());
  AbstractionGeometry empty;
  EXPECT_TRUE(std::isinf(empty.evaluate({0, 0, 0})));
}

TEST(Geometry, BlendingAddsMaterialOnlyNearTheJunction) {
  // Two boxes meeting at the plane x = 0.5 with a blend radius 0.2: points in the corner where
  // both offsets are small become inside; far from the junction nothing changes.
  std::vector<Element> e = {boxElement({0, 0, 0}, glm::dvec3(0.5)),
                            boxElement({0.7, 0, 0}, {0.2, 0.1, 0.1}, Sign::kPositive, 0.2)};
  const AbstractionGeometry blended = build(e);
  e[1].blend_radius = 0.0;
  const AbstractionGeometry sharp = build(e);
  // Just outside the big box's +x face, beside the small box: offsets 0.02 and 0.03.
  const glm::dvec3 corner(0.52, 0.13, 0.0);
  EXPECT_GT(sharp.evaluate(corner), 0.0);
  EXPECT_LT(blended.evaluate(corner), 0.0);
  const glm::dvec3 far(0.0, 0.0, 0.7);
  EXPECT_EQ(sharp.evaluate(far), blended.evaluate(far));
  // The blend only adds: blended <= sharp everywhere.
  Rng rng(2);
  for (int i = 0; i < 500; ++i) {
    const glm::dvec3 x = rng.inBox(glm::dvec3(-1), glm::dvec3(1));
    EXPECT_LE(blended.evaluate(x), sharp.evaluate(x) + 1e-15);
  }
}

TEST(Geometry, AMirroredPairIsSymmetricInItsPlane) {
  // A centred box and a mirrored element reflected in x = 0: G is symmetric, F(x) = F(M x).
  Element wing = boxElement({0.6, 0.1, 0.0}, {0.2, 0.05, 0.05});
  wing.mirrored = true;
  wing.mirror.normal = {1.0, 0.0, 0.0};
  wing.mirror.offset = 0.0;
  const AbstractionGeometry g = build({boxElement({0, 0, 0}, glm::dvec3(0.5)), wing});
  EXPECT_LT(g.evaluate({0.7, 0.1, 0.0}), 0.0);
  EXPECT_LT(g.evaluate({-0.7, 0.1, 0.0}), 0.0);  // the mirror image
  EXPECT_GT(g.evaluate({-0.7, -0.1, 0.0}), 0.0);
  Rng rng(3);
  for (int i = 0; i < 300; ++i) {
    const glm::dvec3 x = rng.inBox(glm::dvec3(-1), glm::dvec3(1));
    EXPECT_NEAR(g.evaluate(x), g.evaluate(wing.mirror.reflect(x)), 1e-15);
  }
  // The bounds hold both halves.
  EXPECT_LE(g.bounds().min.x, -0.8 * 1.0);
  EXPECT_GE(g.bounds().max.x, 0.8);
}

TEST(Geometry, GradientMatchesCentralDifferencesAwayFromKinks) {
  Rng rng(4);
  const double h = 1e-6;
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const AbstractionGeometry g = build(randomElements(rng, 4, 0.05));
    for (int i = 0; i < 40; ++i) {
      const glm::dvec3 x = rng.inBox(g.bounds().min, g.bounds().max);
      glm::dvec3 grad;
      const double f0 = g.evaluate(x, &grad);
      bool smooth = true;
      glm::dvec3 central;
      for (int k = 0; k < 3; ++k) {
        glm::dvec3 e(0.0);
        e[k] = h;
        const double fp = g.evaluate(x + e), fm = g.evaluate(x - e);
        smooth = smooth && std::abs((fp - f0) - (f0 - fm)) < 1e-10;
        central[k] = (fp - fm) / (2 * h);
      }
      if (!smooth) continue;
      ++checked;
      EXPECT_NEAR(glm::length(grad - central), 0.0, 1e-6) << "trial " << trial;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Geometry, LipschitzBoundIsNeverViolated) {
  // Random geometries of 5 elements (signs, blends, mirrored pairs, beautified faces with slopes
  // up to tens of units), random pairs near and far.
  Rng rng(5);
  auto worstRatio = [&rng](const AbstractionGeometry& g) {
    double worst = 0.0;  // max |dF| / (L |dx|)
    const glm::dvec3 c = g.bounds().center(), half = 0.5 * g.bounds().extent();
    for (int i = 0; i < 400; ++i) {
      const glm::dvec3 x = rng.inBox(c - 1.5 * half, c + 1.5 * half);
      const double step = i % 2 == 0 ? 1e-3 : rng.uniform(0.01, 1.0);
      const glm::dvec3 y = x + step * rng.unitVector();
      const double df = std::abs(g.evaluate(x) - g.evaluate(y));
      const double dx = glm::length(x - y);
      EXPECT_LE(df, g.lipschitz() * dx + 1e-12);
      worst = std::max(worst, df / (g.lipschitz() * dx));
    }
    return worst;
  };
  for (int trial = 0; trial < 25; ++trial) {
    worstRatio(build(randomElements(rng, 5, trial < 12 ? 0.05 : 0.3)));
  }
  // Not vacuous: on the examples, whose faces are planes and cylinders (L = 1, or sqrt(1 + 1/16)
  // for the cone's slant), pairs come close to the bound.
  for (const char* name : {"box_with_hole.json", "blended_box_cone.json", "mirrored_pair.json"}) {
    const Spectrum s = testing::loadExample(name);
    EXPECT_GT(worstRatio(*geometryAtLevel(s, s.levelCount())), 0.9) << name;
  }
}

TEST(Geometry, BoundsHoldTheSolid) {
  // Outside bounds() F is positive (bounds include the blend growth).
  Rng rng(6);
  for (int trial = 0; trial < 20; ++trial) {
    const AbstractionGeometry g = build(randomElements(rng, 4, 0.05));
    const mesh::Aabb& b = g.bounds();
    for (int i = 0; i < 200; ++i) {
      glm::dvec3 x = rng.inBox(b.min - glm::dvec3(0.5), b.max + glm::dvec3(0.5));
      const int axis = rng.integer(0, 2);
      x[axis] =
          rng.coin() ? b.min[axis] - rng.uniform(1e-6, 0.5) : b.max[axis] + rng.uniform(1e-6, 0.5);
      EXPECT_GT(g.evaluate(x), 0.0) << "trial " << trial;
    }
  }
}

// F(x) / L never exceeds the distance to the surface. The reference distance is measured on a
// marching-cubes mesh at resolution 40: every mesh point lies in a cell the surface crosses, so
// the true distance is at most the mesh distance plus one cell diagonal sqrt(3) h.
TEST(Geometry, DistanceBoundNeverOvershootsTheSurface) {
  Rng rng(7);
  std::vector<AbstractionGeometry> geometries;
  geometries.push_back(*geometryAtLevel(testing::loadExample("box_with_hole.json"), 2));
  geometries.push_back(*geometryAtLevel(testing::loadExample("blended_box_cone.json"), 2));
  geometries.push_back(build(randomElements(rng, 4, 0.05)));
  for (std::size_t gi = 0; gi < geometries.size(); ++gi) {
    const AbstractionGeometry& g = geometries[gi];
    TessellationOptions options;
    options.resolution = 40;
    options.normals = false;
    Result<Tessellation> t = tessellate(g, options);
    ASSERT_TRUE(t.ok()) << t.error().message;
    const double slack = std::sqrt(3.0) * t->cell_size;
    const glm::dvec3 c = g.bounds().center(), half = 0.5 * g.bounds().extent();
    int tight = 0;
    for (int i = 0; i < 60; ++i) {
      const glm::dvec3 x = rng.inBox(c - 1.3 * half, c + 1.3 * half);
      const double bound = std::abs(g.evaluate(x)) / g.lipschitz();
      const double d = testing::pointMeshDistance(x, t->positions, t->triangles);
      EXPECT_LE(bound, d + slack) << "geometry " << gi << ", point " << i;
      if (bound > 0.5 * d) ++tight;
    }
    // On the examples (L close to 1) the bound is a useful distance estimate, not a vacuous one.
    if (gi < 2) {
      EXPECT_GT(tight, 30) << "geometry " << gi;
    }
  }
}

TEST(Geometry, FilletVolumeOfTheBlendedExampleMatchesTheClosedForm) {
  Spectrum s = testing::loadExample("blended_box_cone.json");
  const AbstractionGeometry blended = *geometryAtLevel(s, 2);
  s.levels[1].elements[0].blend_radius = 0.0;
  const AbstractionGeometry sharp = *geometryAtLevel(s, 2);
  const double k = 0.1, rj = 0.35, slope = -0.25;
  const double expected =
      2.0 * std::numbers::pi * (rj * k * k / 6.0 + (1.0 + slope) * k * k * k / 30.0);
  // The window rho in [0.3, 0.47], z in [0.49, 0.62] holds the fillet (rho <= r_j + k,
  // z <= 0.5 + k).
  const int n = 300;
  const double r0 = 0.3, r1 = 0.47, z0 = 0.49, z1 = 0.62;
  const double dr = (r1 - r0) / n, dz = (z1 - z0) / n;
  double volume = 0.0;
  for (int i = 0; i < n; ++i) {
    const double rho = r0 + (i + 0.5) * dr;
    for (int j = 0; j < n; ++j) {
      const glm::dvec3 x(rho, 0.0, z0 + (j + 0.5) * dz);
      const int added = (blended.evaluate(x) < 0.0 ? 1 : 0) - (sharp.evaluate(x) < 0.0 ? 1 : 0);
      volume += added * 2.0 * std::numbers::pi * rho * dr * dz;
    }
  }
  EXPECT_NEAR(volume / expected, 1.0, 0.02) << volume << " vs " << expected;
}

}  // namespace
}  // namespace coab::implicit
