// Tests of polynomial faces and subvolumes (coab/implicit/face.h, subvolume.h): the coefficient
// layout, derivatives and slope bounds, the face frames of every primitive type, the base
// subvolume against the primitive, beautified faces moving the surface, the gradient, and the
// Lipschitz bound on random samples.
#include <cmath>

#include <gtest/gtest.h>

#include "coab/implicit/face.h"
#include "coab/implicit/subvolume.h"
#include "implicit/implicit_test_support.h"

namespace coab::implicit {
namespace {

using testing::Rng;

FacePolynomial randomPolynomial(Rng& rng, FaceKind kind, int degree, double magnitude) {
  FacePolynomial p;
  p.degree = degree;
  for (int k = 0; k < coefficientCount(kind, degree); ++k) {
    p.coefficients[k] = rng.uniform(-magnitude, magnitude);
  }
  return p;
}

TEST(FacePolynomial, CoefficientCountsAndMonomialOrder) {
  // (d+1)(d+2)/2 planar and d+1 lateral coefficients (the 3, 6, 10, 15).
  EXPECT_EQ(coefficientCount(FaceKind::kPlanar, 1), 3);
  EXPECT_EQ(coefficientCount(FaceKind::kPlanar, 2), 6);
  EXPECT_EQ(coefficientCount(FaceKind::kPlanar, 3), 10);
  EXPECT_EQ(coefficientCount(FaceKind::kPlanar, 4), 15);
  EXPECT_EQ(coefficientCount(FaceKind::kLateral, 1), 2);
  EXPECT_EQ(coefficientCount(FaceKind::kLateral, 4), 5);
  EXPECT_EQ(coefficientCount(FaceKind::kPlanar, 0), 0);
  EXPECT_EQ(coefficientCount(FaceKind::kPlanar, 5), 0);
  // 1, s, t, s^2, s t, t^2, s^3, s^2 t, s t^2, t^3, s^4, ..., t^4.
  const int expected[15][2] = {{0, 0}, {1, 0}, {0, 1}, {2, 0}, {1, 1}, {0, 2}, {3, 0}, {2, 1},
                               {1, 2}, {0, 3}, {4, 0}, {3, 1}, {2, 2}, {1, 3}, {0, 4}};
  for (int k = 0; k < 15; ++k) {
    EXPECT_EQ(planarMonomialPowers(k)[0], expected[k][0]) << k;
    EXPECT_EQ(planarMonomialPowers(k)[1], expected[k][1]) << k;
  }
  // Coefficient 7 is s^2 t: at (s, t) = (2, 3) it contributes 4 * 3 = 12 per unit.
  FacePolynomial p;
  p.degree = 3;
  p.coefficients[7] = 1.0;
  EXPECT_DOUBLE_EQ(evaluatePlanar(p, 2.0, 3.0, nullptr, nullptr), 12.0);
}

TEST(FacePolynomial, DerivativesMatchCentralDifferences) {
  Rng rng(5);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const FacePolynomial p = randomPolynomial(rng, FaceKind::kPlanar, rng.integer(1, 4), 1.0);
    const double s = rng.uniform(-1.3, 1.3), t = rng.uniform(-1.3, 1.3);
    double ds, dt;
    evaluatePlanar(p, s, t, &ds, &dt);
    const double fd_s = (evaluatePlanar(p, s + h, t, nullptr, nullptr) -
                         evaluatePlanar(p, s - h, t, nullptr, nullptr)) /
                        (2 * h);
    const double fd_t = (evaluatePlanar(p, s, t + h, nullptr, nullptr) -
                         evaluatePlanar(p, s, t - h, nullptr, nullptr)) /
                        (2 * h);
    EXPECT_NEAR(ds, fd_s, 1e-7);
    EXPECT_NEAR(dt, fd_t, 1e-7);
    const FacePolynomial q = randomPolynomial(rng, FaceKind::kLateral, rng.integer(1, 4), 1.0);
    double dq;
    evaluateProfile(q, t, &dq);
    EXPECT_NEAR(dq,
                (evaluateProfile(q, t + h, nullptr) - evaluateProfile(q, t - h, nullptr)) / (2 * h),
                1e-7);
  }
}

TEST(FacePolynomial, DerivativeAndGradientBoundsHoldAndTheGradientBoundIsTight) {
  Rng rng(9);
  for (int trial = 0; trial < 40; ++trial) {
    const FacePolynomial p = randomPolynomial(rng, FaceKind::kPlanar, rng.integer(1, 4), 1.0);
    const double s_lo = rng.uniform(-1.6, -0.2), s_hi = rng.uniform(0.2, 1.6);
    const double t_lo = rng.uniform(-1.6, -0.2), t_hi = rng.uniform(0.2, 1.6);
    const double su = rng.uniform(0.1, 0.5), sv = rng.uniform(0.1, 0.5);
    const double smax = std::max(-s_lo, s_hi), tmax = std::max(-t_lo, t_hi);
    const double bs = planarDerivativeBound(p, 1, 0, smax, tmax);
    const double bt = planarDerivativeBound(p, 0, 1, smax, tmax);
    const double gb = planarGradientBound(p, s_lo, s_hi, t_lo, t_hi, su, sv);
    // Sampled on a finer grid whose interior nodes mostly differ from the bound's own (64).
    double sampled = 0.0;
    for (int i = 0; i <= 131; ++i) {
      for (int j = 0; j <= 131; ++j) {
        double ds, dt;
        evaluatePlanar(p, s_lo + (s_hi - s_lo) * i / 131, t_lo + (t_hi - t_lo) * j / 131, &ds, &dt);
        EXPECT_LE(std::abs(ds), bs + 1e-12);
        EXPECT_LE(std::abs(dt), bt + 1e-12);
        sampled = std::max(sampled, std::hypot(ds / su, dt / sv));
      }
    }
    EXPECT_LE(sampled, gb + 1e-12);
    // Tight: within 20% of the sampled maximum (measured at most 13% for these random quartics
    // with coefficients up to 1; the triangle inequality alone is often 2-3x).
    EXPECT_LE(gb, 1.2 * sampled + 1e-9) << "trial " << trial;
  }
  // P = -3 s^3 t over |s| <= 2, |t| <= 1: dP/ds = -9 s^2 t reaches 36 at the corner; the
  // triangle-inequality bound is exactly 36. dP/dt = -3 s^3 reaches 24.
  FacePolynomial m;
  m.degree = 4;
  m.coefficients[11] = -3.0;
  EXPECT_DOUBLE_EQ(planarDerivativeBound(m, 1, 0, 2.0, 1.0), 36.0);
  EXPECT_DOUBLE_EQ(planarDerivativeBound(m, 0, 1, 2.0, 1.0), 24.0);
  // Corners are grid nodes, so the gradient bound is at least the corner value hypot(36, 24).
  EXPECT_GE(planarGradientBound(m, -2.0, 2.0, -1.0, 1.0, 1.0, 1.0), std::hypot(36.0, 24.0));
  // Profile 2 t^4 over |t| <= 1.25: P' = 8 t^3 reaches 8 * 1.953125 = 15.625 at the ends.
  FacePolynomial r;
  r.degree = 4;
  r.coefficients[4] = 2.0;
  EXPECT_DOUBLE_EQ(profileDerivativeBound(r, 1, 1.25), 15.625);
  EXPECT_GE(profileSlopeBound(r, -1.25, 1.25), 15.625);
  EXPECT_LE(profileSlopeBound(r, -1.25, 1.25), 15.625 * 1.05);
}

TEST(FaceFrame, PlanarFramesAreRightHandedAndSitOnTheirFaces) {
  Rng rng(21);
  for (int type = 0; type < kPrimitiveTypeCount; ++type) {
    const Primitive p = testing::randomPrimitive(rng, static_cast<PrimitiveType>(type));
    SCOPED_TRACE(std::string(primitiveTypeName(p.type)));
    for (int f = 0; f < faceCount(p.type); ++f) {
      SCOPED_TRACE(std::string(faceName(p.type, f)));
      const FaceFrame ff = faceFrame(p, f);
      if (ff.kind == FaceKind::kLateral) {
        // The base profile is the primitive's radius: r_bottom at t = -1, r_top at t = +1.
        EXPECT_NEAR(ff.base0 - ff.base1, p.radiusBottom(), 1e-15);
        EXPECT_NEAR(ff.base0 + ff.base1, p.radiusTop(), 1e-15);
        continue;
      }
      EXPECT_NEAR(glm::length(ff.u), 1.0, 1e-12);
      EXPECT_NEAR(glm::length(ff.v), 1.0, 1e-12);
      EXPECT_NEAR(glm::dot(ff.u, ff.v), 0.0, 1e-12);
      EXPECT_NEAR(glm::length(glm::cross(ff.u, ff.v) - ff.n), 0.0, 1e-12);
      // The origin is on the surface and n points out of the solid there. (Cone caps of zero
      // radius are a point: skip.)
      if ((f == 1 && p.type != PrimitiveType::kBox && p.type != PrimitiveType::kTriangularPrism &&
           p.radiusTop() == 0.0) ||
          (f == 2 && p.type == PrimitiveType::kTruncatedCone && p.radiusBottom() == 0.0)) {
        continue;
      }
      // For a triangle cap the bounding-box centre may lie outside the triangle; step to the
      // centroid along the face instead.
      glm::dvec3 on_face = ff.origin;
      if (p.type == PrimitiveType::kTriangularPrism && f >= 3) {
        const glm::dvec2 c = (p.corner(0) + p.corner(1) + p.corner(2)) / 3.0;
        on_face = {c.x, c.y, ff.origin.z};
      }
      const glm::dvec3 world = p.frame.toWorld(on_face);
      EXPECT_NEAR(signedDistance(p, world), 0.0, 1e-12);
      EXPECT_NEAR(signedDistance(p, world + 1e-4 * p.frame.directionToWorld(ff.n)), 1e-4, 1e-10);
      // Coordinates: the origin is (0, 0, 0); one scale along u is s = 1.
      const glm::dvec3 c = faceCoordinates(ff, ff.origin + ff.scale_u * ff.u + 0.5 * ff.n);
      EXPECT_NEAR(c.x, 1.0, 1e-12);
      EXPECT_NEAR(c.y, 0.0, 1e-12);
      EXPECT_NEAR(c.z, 0.5, 1e-12);
    }
  }
}

TEST(Subvolume, TheBaseSubvolumeIsThePrimitive) {
  // All faces at degree 1 with zero coefficients: F_s < 0 exactly where the primitive contains
  // the point; for a box F_s is the max-norm offset max_k(|p_k| - h_k) inside the clip box.
  Rng rng(31);
  for (int type = 0; type < kPrimitiveTypeCount; ++type) {
    const Primitive p = testing::randomPrimitive(rng, static_cast<PrimitiveType>(type));
    Result<CompiledSubvolume> sv = compileSubvolume(Subvolume::fromPrimitive(p));
    ASSERT_TRUE(sv.ok()) << sv.error().message;
    const LocalBox b = localBounds(p);
    for (int i = 0; i < 500; ++i) {
      const glm::dvec3 local = rng.inBox(b.center - 1.6 * b.half, b.center + 1.6 * b.half);
      const glm::dvec3 x = p.frame.toWorld(local);
      const double f = evaluateSubvolume(*sv, x, nullptr);
      const double d = signedDistance(p, x);
      if (std::abs(d) > 1e-9) {
        EXPECT_EQ(f < 0.0, d < 0.0) << primitiveTypeName(p.type);
      }
      // |F_s| / L never exceeds the distance (the Lipschitz contract; a cone's radial offset
      // rho - r(z) exceeds the distance to its slant by up to sqrt(1 + r'^2), which is its L).
      EXPECT_LE(std::abs(f), sv->lipschitz * std::abs(d) + 1e-12) << primitiveTypeName(p.type);
      if (p.type == PrimitiveType::kBox &&
          glm::all(glm::lessThanEqual(glm::abs(local), 1.25 * b.half))) {
        const glm::dvec3 q = glm::abs(local) - p.halfExtents();
        EXPECT_NEAR(f, std::max({q.x, q.y, q.z}), 1e-12);
      }
    }
  }
}

TEST(Subvolume, AFacePolynomialMovesThatFaceOnly) {
  // Box 1 x 0.8 x 0.6. The +z face (u = x / 0.5, v = y / 0.4) gets P = 0.03 + 0.02 s^2 - 0.015 t
  // (at most 0.065: inside the clip box, which reaches z = 1.25 * 0.3 = 0.375): the top surface
  // is z = 0.3 + P(x / 0.5, y / 0.4), so F_s vanishes there.
  Subvolume sv = Subvolume::fromPrimitive(Primitive::box(Frame{}, {0.5, 0.4, 0.3}));
  FacePolynomial& top = sv.faces[4];
  top.degree = 2;
  top.coefficients[0] = 0.03;
  top.coefficients[3] = 0.02;
  top.coefficients[2] = -0.015;
  Result<CompiledSubvolume> c = compileSubvolume(sv);
  ASSERT_TRUE(c.ok());
  for (double x : {-0.4, 0.0, 0.3}) {
    for (double y : {-0.3, 0.1}) {
      const double s = x / 0.5, t = y / 0.4;
      const double z = 0.3 + 0.03 + 0.02 * s * s - 0.015 * t;
      EXPECT_NEAR(evaluateSubvolume(*c, {x, y, z}, nullptr), 0.0, 1e-15);
      EXPECT_LT(evaluateSubvolume(*c, {x, y, z - 1e-3}, nullptr), 0.0);
      EXPECT_GT(evaluateSubvolume(*c, {x, y, z + 1e-3}, nullptr), 0.0);
    }
  }
  // The bottom is unchanged: z = -0.3.
  EXPECT_NEAR(evaluateSubvolume(*c, {0.1, 0.1, -0.3}, nullptr), 0.0, 1e-15);
  // A cylinder's lateral profile P = 0.05 t^2 widens it to r = 0.2 + 0.05 (z / 0.4)^2.
  Subvolume cyl = Subvolume::fromPrimitive(Primitive::cylinder(Frame{}, 0.2, 0.4));
  cyl.faces[0].degree = 2;
  cyl.faces[0].coefficients[2] = 0.05;
  Result<CompiledSubvolume> cc = compileSubvolume(cyl);
  ASSERT_TRUE(cc.ok());
  const double z = 0.3, r = 0.2 + 0.05 * (z / 0.4) * (z / 0.4);
  EXPECT_NEAR(evaluateSubvolume(*cc, {r * 0.6, r * 0.8, z}, nullptr), 0.0, 1e-15);
}

TEST(Subvolume, GradientMatchesCentralDifferencesAwayFromKinks) {
  // F_s is a max of smooth terms: where the forward and backward differences agree the point is
  // not at a kink, and there the analytic gradient must equal the central difference.
  Rng rng(41);
  const double h = 1e-6;
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const auto type = static_cast<PrimitiveType>(trial % kPrimitiveTypeCount);
    Subvolume s = Subvolume::fromPrimitive(testing::randomPrimitive(rng, type));
    testing::randomizeFaces(rng, s, 0.05);
    Result<CompiledSubvolume> c = compileSubvolume(s);
    ASSERT_TRUE(c.ok());
    const LocalBox b = localBounds(s.primitive);
    for (int i = 0; i < 25; ++i) {
      const glm::dvec3 x =
          s.primitive.frame.toWorld(rng.inBox(b.center - 1.5 * b.half, b.center + 1.5 * b.half));
      glm::dvec3 g;
      const double f0 = evaluateSubvolume(*c, x, &g);
      bool smooth = true;
      glm::dvec3 central;
      for (int k = 0; k < 3; ++k) {
        glm::dvec3 e(0.0);
        e[k] = h;
        const double fp = evaluateSubvolume(*c, x + e, nullptr);
        const double fm = evaluateSubvolume(*c, x - e, nullptr);
        smooth = smooth && std::abs((fp - f0) - (f0 - fm)) < 1e-10;
        central[k] = (fp - fm) / (2 * h);
      }
      if (!smooth) continue;
      ++checked;
      EXPECT_NEAR(glm::length(g - central), 0.0, 1e-6) << "trial " << trial << " point " << i;
    }
  }
  EXPECT_GT(checked, 800);  // most random points are away from kinks
}

// |F_s(x) - F_s(y)| <= L |x - y| on random pairs: close pairs near the surface (where the
// gradient is largest), pairs straddling the clip box, and far pairs, for subvolumes of every
// type with random faces of degree up to 4 and large coefficients (slopes up to several units).
TEST(Subvolume, LipschitzBoundIsNeverViolated) {
  Rng rng(51);
  double worst_ratio = 0.0;  // max |dF| / (L |dx|) observed
  for (int trial = 0; trial < 60; ++trial) {
    const auto type = static_cast<PrimitiveType>(trial % kPrimitiveTypeCount);
    Subvolume s = Subvolume::fromPrimitive(testing::randomPrimitive(rng, type));
    testing::randomizeFaces(rng, s, trial < 30 ? 0.05 : 0.4);
    Result<CompiledSubvolume> c = compileSubvolume(s);
    ASSERT_TRUE(c.ok());
    const double lipschitz = c->lipschitz;
    const LocalBox b = clipBox(s.primitive);
    for (int i = 0; i < 400; ++i) {
      const double spread = i % 3 == 0 ? 1.0 : (i % 3 == 1 ? 1.3 : 3.0);
      const glm::dvec3 x = s.primitive.frame.toWorld(
          rng.inBox(b.center - spread * b.half, b.center + spread * b.half));
      const double step = i % 2 == 0 ? 1e-3 : rng.uniform(0.01, 1.0);
      const glm::dvec3 y = x + step * rng.unitVector();
      const double df =
          std::abs(evaluateSubvolume(*c, x, nullptr) - evaluateSubvolume(*c, y, nullptr));
      const double dx = glm::length(x - y);
      EXPECT_LE(df, lipschitz * dx + 1e-12) << "trial " << trial;
      worst_ratio = std::max(worst_ratio, df / (lipschitz * dx));
    }
  }
  // The bound is not vacuous: some pair comes within a factor 2 of it.
  EXPECT_GT(worst_ratio, 0.5);
}

TEST(Subvolume, LipschitzBoundIsTightForAKnownSlope) {
  // Box 1 x 0.8 x 0.6 with the +z face P = 0.05 s^2 (s = x / 0.5). Over the clip box s spans
  // [-1.25, 1.25], where |dP/dx| = 2 * 0.05 * |s| / 0.5 peaks at 0.25: L = sqrt(1 + 0.25^2).
  Subvolume sv = Subvolume::fromPrimitive(Primitive::box(Frame{}, {0.5, 0.4, 0.3}));
  sv.faces[4].degree = 2;
  sv.faces[4].coefficients[3] = 0.05;
  Result<CompiledSubvolume> c = compileSubvolume(sv);
  ASSERT_TRUE(c.ok());
  const double exact = std::sqrt(1.0 + 0.25 * 0.25);
  EXPECT_GE(c->lipschitz, exact);
  EXPECT_LE(c->lipschitz, exact * 1.005);
  EXPECT_NEAR(c->faces[4].s_lo, -1.25, 1e-15);
  EXPECT_NEAR(c->faces[4].s_hi, 1.25, 1e-15);
  EXPECT_NEAR(c->faces[4].t_lo, -1.25, 1e-15);
}

TEST(Subvolume, ValidationNamesTheFace) {
  Subvolume s = Subvolume::fromPrimitive(Primitive::box(Frame{}, {0.1, 0.1, 0.1}));
  s.faces[2].degree = 5;
  Status st = validateSubvolume(s);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("face 2 (+y)"), std::string::npos) << st.error().message;
  s.faces[2].degree = 1;
  s.faces[2].coefficients[3] = 0.1;  // beyond degree 1's three coefficients
  EXPECT_FALSE(validateSubvolume(s).ok());
  s.faces[2].coefficients[3] = 0.0;
  s.faces[2].coefficients[0] = 2e6;
  EXPECT_FALSE(validateSubvolume(s).ok());
  // A cylinder has 3 faces: face 3 must stay at its default.
  Subvolume c = Subvolume::fromPrimitive(Primitive::cylinder(Frame{}, 0.1, 0.1));
  c.faces[3].degree = 2;
  EXPECT_FALSE(validateSubvolume(c).ok());
}

}  // namespace
}  // namespace coab::implicit
