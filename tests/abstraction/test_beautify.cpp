// Tests of primitive beautification (coab/abstraction/beautify.h; paper section 3.3.1, eq. 4):
// option and input validation, gathering and nearest-face assignment, exact recovery of known
// polynomial faces (a quadratic top, a tilted plane, a bulging cylinder, an offset face of every
// primitive type) in the face coordinates of implicit/face.h, the 10% degree rule, robustness to
// outliers against plain least squares (the paper's figure 9), the clip-box rule, determinism,
// and that the beautified F_s passes through the points.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "coab/abstraction/beautify.h"
#include "coab/implicit/face.h"
#include "coab/implicit/subvolume.h"

namespace coab::abstraction {
namespace {

using implicit::FaceFrame;
using implicit::Frame;
using implicit::Primitive;
using implicit::Subvolume;

// A rotated, translated frame, so that nothing relies on the local frame being the world's.
Frame tiltedFrame() {
  Frame f;
  f.origin = {0.1, -0.05, 0.2};
  const glm::dquat q = glm::angleAxis(0.7, glm::normalize(glm::dvec3(1.0, 2.0, -0.5)));
  f.axes = glm::mat3_cast(q);
  return f;
}

// The world point with face coordinates (s, t, w) of a planar face (face.h: local = origin +
// s scale_u u + t scale_v v + w n).
glm::dvec3 planarPoint(const Primitive& p, int face, double s, double t, double w) {
  const FaceFrame f = implicit::faceFrame(p, face);
  return p.frame.toWorld(f.origin + s * f.scale_u * f.u + t * f.scale_v * f.v + w * f.n);
}

// The world point at height t (z = t hz), angle phi and radius rho of a round primitive.
glm::dvec3 lateralPoint(const Primitive& p, double t, double phi, double rho) {
  return p.frame.toWorld({rho * std::cos(phi), rho * std::sin(phi), t * p.halfHeight()});
}

// Appends the primitive's own surface samples except those of face `skip` (-1: none).
void addSurface(const Primitive& p, int count, int skip, std::vector<glm::dvec3>& out) {
  for (const implicit::SurfaceSample& s : implicit::surfaceSamples(p, count)) {
    if (s.face != skip) out.push_back(s.position);
  }
}

struct Outcome {
  Subvolume subvolume;
  BeautifyReport report;
};

Outcome run(const Primitive& p, const std::vector<glm::dvec3>& points, double radius,
            std::uint64_t seed = 1, const BeautifyOptions& options = {}) {
  const std::vector<double> r(points.size(), radius);
  Rng rng(seed);
  Outcome out;
  Result<Subvolume> s = beautify(p, points, r, rng, options, &out.report);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  if (s.ok()) out.subvolume = s.value();
  EXPECT_TRUE(implicit::validateSubvolume(out.subvolume).ok());
  return out;
}

// The largest |F_s(x)| / L over the points: an upper bound on their distance to the surface F_s = 0
// (subvolume.h's Lipschitz contract).
double worstSurfaceDistance(const Subvolume& sv, const std::vector<glm::dvec3>& points) {
  Result<implicit::CompiledSubvolume> c = implicit::compileSubvolume(sv);
  EXPECT_TRUE(c.ok());
  if (!c.ok()) return 1e300;
  double worst = 0.0;
  for (const glm::dvec3& x : points) {
    worst = std::max(
        worst, std::abs(implicit::evaluateSubvolume(c.value(), x, nullptr)) / c.value().lipschitz);
  }
  return worst;
}

bool isDefault(const implicit::FacePolynomial& p) {
  if (p.degree != 1) return false;
  for (double c : p.coefficients) {
    if (c != 0.0) return false;
  }
  return true;
}

TEST(BeautifyOptions, Validation) {
  EXPECT_TRUE(validateBeautifyOptions({}).ok());
  auto bad = [](auto change) {
    BeautifyOptions o;
    change(o);
    const Status s = validateBeautifyOptions(o);
    EXPECT_FALSE(s.ok());
    if (!s.ok()) {
      EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
    }
  };
  bad([](BeautifyOptions& o) { o.trials = 0; });
  bad([](BeautifyOptions& o) { o.trials = 100001; });
  bad([](BeautifyOptions& o) { o.max_degree = 0; });
  bad([](BeautifyOptions& o) { o.max_degree = 5; });
  bad([](BeautifyOptions& o) { o.min_improvement = -0.01; });
  bad([](BeautifyOptions& o) { o.min_improvement = 1.5; });
  bad([](BeautifyOptions& o) { o.min_improvement = std::nan(""); });
  bad([](BeautifyOptions& o) { o.min_points = 0; });
  BeautifyOptions edge;
  edge.trials = 1;
  edge.max_degree = 4;
  edge.min_improvement = 1.0;
  edge.min_points = 1;
  EXPECT_TRUE(validateBeautifyOptions(edge).ok());
}

TEST(Beautify, RejectsBadInput) {
  const Primitive box = Primitive::box(Frame{}, {0.5, 0.5, 0.5});
  const std::vector<glm::dvec3> points = {{0.0, 0.0, 0.5}, {0.1, 0.0, 0.5}};
  Rng rng(1);
  auto code = [&](const Primitive& p, const std::vector<glm::dvec3>& x,
                  const std::vector<double>& r, const BeautifyOptions& o = {}) {
    Result<Subvolume> s = beautify(p, x, r, rng, o);
    return s.ok() ? std::string("ok") : std::string(errorCodeName(s.error().code));
  };
  const std::string invalid = errorCodeName(ErrorCode::kInvalidArgument);
  EXPECT_EQ(code(box, points, {0.1, 0.1}), "ok");
  EXPECT_EQ(code(box, points, {0.1}), invalid);  // sizes differ
  EXPECT_EQ(code(Primitive::box(Frame{}, {0.5, -0.5, 0.5}), points, {0.1, 0.1}), invalid);
  EXPECT_EQ(code(box, points, {0.1, 0.0}), invalid);           // radius not positive
  EXPECT_EQ(code(box, points, {0.1, std::nan("")}), invalid);  // radius not finite
  EXPECT_EQ(code(box, {{0.0, 0.0, 0.5}, {0.0, std::nan(""), 0.0}}, {0.1, 0.1}), invalid);
  BeautifyOptions o;
  o.trials = 0;
  EXPECT_EQ(code(box, points, {0.1, 0.1}, o), invalid);
}

TEST(Beautify, NoPointsGiveThePrimitiveAndDrawOneNumber) {
  // With nothing gathered every face keeps the primitive's plane; beautify draws exactly one
  // number from the caller's generator (beautify.h), so a copy advanced once matches it.
  const Primitive cyl = Primitive::cylinder(tiltedFrame(), 0.3, 0.4);
  Rng rng(7), expected(7);
  BeautifyReport report;
  Result<Subvolume> s = beautify(cyl, {}, {}, rng, {}, &report);
  ASSERT_TRUE(s.ok());
  for (const implicit::FacePolynomial& f : s.value().faces)
    EXPECT_TRUE(isDefault(f));
  EXPECT_EQ(report.gathered, 0);
  expected.next();
  EXPECT_EQ(rng.next(), expected.next());
}

TEST(Beautify, GathersAndAssignsToTheNearestFacePatch) {
  // Box of half extents (0.5, 0.3, 0.2), identity frame, R = 0.1:
  //  - (0.45, 0, 0) is inside, 0.05 from the +x patch and 0.2 from +-z: face 0 (+x), though the
  //    z faces are nearer than most of the box's volume (a deep point goes to its nearest face);
  //  - (0, 0, -0.15): 0.05 from the -z patch (face 5), 0.3 from +-y;
  //  - (0.55, 0.35, 0): outside, 0.05 beyond x and y, so sqrt(2) 0.05 = 0.071 <= R from the +x and
  //    the +y patch alike (their shared edge): the tie goes to the first face, +x, but its face
  //    coordinate s = y / 0.3 = 1.17 is beyond the patch, so it joins no cluster;
  //  - (0, 0, 0.35): 0.15 above the top, beyond R: not gathered.
  const Primitive box = Primitive::box(Frame{}, {0.5, 0.3, 0.2});
  const std::vector<glm::dvec3> points = {
      {0.45, 0.0, 0.0}, {0.0, 0.0, -0.15}, {0.55, 0.35, 0.0}, {0.0, 0.0, 0.35}};
  const Outcome r = run(box, points, 0.1);
  EXPECT_EQ(r.report.gathered, 2);
  EXPECT_EQ(r.report.faces[0].points, 1);
  EXPECT_EQ(r.report.faces[5].points, 1);
  for (int f : {1, 2, 3, 4})
    EXPECT_EQ(r.report.faces[f].points, 0) << f;
  // Too few points everywhere (min_points 8): all faces keep the plane.
  for (const implicit::FacePolynomial& f : r.subvolume.faces)
    EXPECT_TRUE(isDefault(f));
}

TEST(Beautify, QuadraticTopIsRecoveredAtDegreeTwo) {
  // Box of half extents (0.5, 0.4, 0.5) in a tilted frame. Its +z face (face 4) has u = +x,
  // v = +y, n = +z and scales (hx, hy) (face.h), so s = x / hx and the surface z = hz + a x^2 is
  // w = a hx^2 s^2: with a = 0.4, w = 0.1 s^2, the s^2 coefficient (index 3) is 0.1 in face units.
  // The points are exactly on that surface (built from the explicit local formula, not from the
  // face frame), and the other five faces' points exactly on the box. Degree 1 cannot fit a
  // parabola, degree 2 fits it exactly (E ~ 0, far more than 10% better), and degree 3 cannot
  // improve on ~0 by the floor, so degree 2 is kept. Max w = 0.1 < the clip slab's 0.25 hz.
  const double hx = 0.5, hy = 0.4, hz = 0.5, a = 0.4;
  const Primitive box = Primitive::box(tiltedFrame(), {hx, hy, hz});
  std::vector<glm::dvec3> top;
  for (int i = 0; i < 15; ++i) {
    for (int j = 0; j < 15; ++j) {
      const double x = hx * (-0.95 + 1.9 * i / 14.0), y = hy * (-0.95 + 1.9 * j / 14.0);
      top.push_back(box.frame.toWorld({x, y, hz + a * x * x}));
    }
  }
  std::vector<glm::dvec3> points = top;
  addSurface(box, 600, 4, points);
  const Outcome r = run(box, points, 0.15);

  const FaceFit& fit = r.report.faces[4];
  EXPECT_EQ(fit.points, static_cast<int>(top.size()));
  EXPECT_TRUE(fit.fitted);
  EXPECT_EQ(fit.degree, 2);
  EXPECT_LT(fit.error, 1e-6);
  // Eq. 4 for the primitive's plane w = 0: E = sum 1 - exp(-|w| / R) over the top's points.
  double expected_primitive = 0.0;
  for (const glm::dvec3& x : top) {
    const double w = box.frame.toLocal(x).z - hz;
    expected_primitive += 1.0 - std::exp(-std::abs(w) / 0.15);
  }
  EXPECT_NEAR(fit.error_primitive, expected_primitive, 1e-12 * expected_primitive);
  EXPECT_GT(fit.error_primitive, 10.0);  // the plane misses by up to 0.1 = 0.67 R
  const implicit::FacePolynomial& p = r.subvolume.faces[4];
  ASSERT_EQ(p.degree, 2);
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(p.coefficients[k], k == 3 ? 0.1 : 0.0, 1e-9) << k;
  for (int f : {0, 1, 2, 3, 5}) {
    EXPECT_FALSE(r.report.faces[f].fitted) << f;  // already exact: nothing beats the plane
    EXPECT_TRUE(isDefault(r.subvolume.faces[f])) << f;
  }
  EXPECT_EQ(r.report.gathered, static_cast<int>(points.size()));
  EXPECT_LT(worstSurfaceDistance(r.subvolume, points), 1e-9);
}

TEST(Beautify, QuarticTopIsRecoveredAtDegreeFour) {
  // w = 0.03 s + 0.04 s t + 0.03 s^3 - 0.04 s^2 t^2 on a 17 x 17 grid (exact). Each degree up to 4
  // removes a term the lower ones cannot represent, so E drops far more than 10% at every step
  // and the exact degree-4 fit (E ~ 0) is reached. In face.h's order the coefficients are s (1),
  // s t (4), s^3 (6) and s^2 t^2 (12); all others 0. Over the points |w| <= 0.108 < R = 0.15 (all
  // gathered), and over the whole patch w is in [-0.14, 0.07], inside the clip slab
  // [-2.25 hz, 0.25 hz] = [-1.125, 0.125], so no clamping is involved.
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.4, 0.5});
  std::vector<glm::dvec3> points;
  for (int i = 0; i < 17; ++i) {
    for (int j = 0; j < 17; ++j) {
      const double s = -0.9 + 1.8 * i / 16.0, t = -0.9 + 1.8 * j / 16.0;
      const double w = 0.03 * s + 0.04 * s * t + 0.03 * s * s * s - 0.04 * s * s * t * t;
      points.push_back(planarPoint(box, 4, s, t, w));
    }
  }
  const Outcome r = run(box, points, 0.15);
  const FaceFit& fit = r.report.faces[4];
  EXPECT_TRUE(fit.fitted);
  EXPECT_EQ(fit.degree, 4);
  EXPECT_LT(fit.error, 1e-6);
  const implicit::FacePolynomial& p = r.subvolume.faces[4];
  for (int k = 0; k < implicit::kMaxCoefficients; ++k) {
    const double expected = k == 1 ? 0.03 : k == 4 ? 0.04 : k == 6 ? 0.03 : k == 12 ? -0.04 : 0.0;
    EXPECT_NEAR(p.coefficients[k], expected, 1e-8) << k;
  }
  EXPECT_LT(worstSurfaceDistance(r.subvolume, points), 1e-8);
}

TEST(Beautify, TiltedPlaneKeepsDegreeOne) {
  // +z face of a box, points on the plane w = 0.04 + 0.03 s - 0.02 t. Exact points: the degree-1
  // fit is exact (E ~ 0) and no higher degree can improve it by the floor. Noisy points (uniform
  // +-0.002, R = 0.1): the noise does not depend on (s, t), so no smoother-than-noise surface of
  // degree 2 follows it, and the 10% rule stops at degree 1 (over several seeds).
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.4, 0.5});
  const double c0 = 0.04, c1 = 0.03, c2 = -0.02;
  for (double noise : {0.0, 0.002}) {
    std::mt19937 gen(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<glm::dvec3> points;
    for (int i = 0; i < 400; ++i) {
      const double s = 0.97 * u(gen), t = 0.97 * u(gen);
      points.push_back(planarPoint(box, 4, s, t, c0 + c1 * s + c2 * t + noise * u(gen)));
    }
    for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
      const Outcome r = run(box, points, 0.1, seed);
      const FaceFit& fit = r.report.faces[4];
      EXPECT_TRUE(fit.fitted) << noise << " " << seed;
      EXPECT_EQ(fit.degree, 1) << noise << " " << seed;
      const implicit::FacePolynomial& p = r.subvolume.faces[4];
      const double tol = noise == 0.0 ? 1e-9 : 2.0 * noise;
      EXPECT_NEAR(p.coefficients[0], c0, tol);
      EXPECT_NEAR(p.coefficients[1], c1, tol);
      EXPECT_NEAR(p.coefficients[2], c2, tol);
      if (noise == 0.0) {
        EXPECT_LT(worstSurfaceDistance(r.subvolume, points), 1e-9);
      }
    }
  }
}

TEST(Beautify, TheTenPercentRuleStopsASmallImprovement) {
  // A nearly flat face: w = 0.04 + 0.03 s + 0.004 s^2 + noise (uniform +-0.004), R = 0.1. The
  // curvature is a tenth of the noise, so a degree-2 fit lowers E, but only by a few percent
  // (measured: 2-3% on these points): with min_improvement 0 (any improvement) degree 2 (or
  // more) is taken, with the default 10% the face stays at degree 1. Degree 1 draws the same
  // subsets in both runs (same seed), so the second run's E is the first run's degree-1 E, and the
  // ratio of the two shows the improvement that was refused.
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.4, 0.5});
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<glm::dvec3> points;
  for (int i = 0; i < 400; ++i) {
    const double s = 0.97 * u(gen), t = 0.97 * u(gen);
    points.push_back(planarPoint(box, 4, s, t, 0.04 + 0.03 * s + 0.004 * s * s + 0.004 * u(gen)));
  }
  BeautifyOptions any;
  any.min_improvement = 0.0;
  for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
    const Outcome loose = run(box, points, 0.1, seed, any);
    const Outcome strict = run(box, points, 0.1, seed);
    const FaceFit& a = loose.report.faces[4];
    const FaceFit& b = strict.report.faces[4];
    EXPECT_GE(a.degree, 2) << seed;
    EXPECT_EQ(b.degree, 1) << seed;
    EXPECT_LT(a.error, b.error) << seed;
    EXPECT_GT(a.error, 0.9 * b.error) << seed;
  }
}

TEST(Beautify, ThePrimitivesPlaneIsTheDegreeOneSurfaceToBeat) {
  // Six points on w = -0.1 s^2 (min_points 6): three on the line s = 0, which lie on the
  // primitive's plane w = 0, and three off it (no conic of the (s, t) plane passes through all
  // six, so the degree-2 interpolation is unique). With six points every subset is the whole
  // cluster: degree 1 is the plain least-squares plane, which passes near none of them, so with
  // R = 0.01 its E is above the primitive's (whose three points on s = 0 cost nothing): with
  // max_degree 1 the face keeps its plane. Degree 2 interpolates all six (E ~ 0): it must still be
  // tried, against the primitive's plane as the degree-1 surface, and is taken (s^2 coefficient
  // -0.1).
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.4, 0.5});
  const double st[6][2] = {{0.0, -0.6}, {0.0, 0.0},   {0.0, 0.6},
                           {0.8, 0.3},  {-0.7, -0.2}, {0.5, -0.7}};
  std::vector<glm::dvec3> points;
  for (const auto& p : st)
    points.push_back(planarPoint(box, 4, p[0], p[1], -0.1 * p[0] * p[0]));
  BeautifyOptions o;
  o.min_points = 6;
  o.max_degree = 1;
  const Outcome planar = run(box, points, 0.01, 1, o);
  EXPECT_FALSE(planar.report.faces[4].fitted);
  EXPECT_TRUE(isDefault(planar.subvolume.faces[4]));
  o.max_degree = 4;
  const Outcome full = run(box, points, 0.01, 1, o);
  const FaceFit& fit = full.report.faces[4];
  EXPECT_TRUE(fit.fitted);
  EXPECT_EQ(fit.degree, 2);
  EXPECT_LT(fit.error, 1e-9);
  EXPECT_NEAR(full.subvolume.faces[4].coefficients[3], -0.1, 1e-9);
}

TEST(Beautify, BulgingCylinderGetsALateralProfile) {
  // Cylinder r = 0.3, hz = 0.4; lateral points on rho = 0.3 + 0.05 (1 - t^2). In face.h's
  // convention rho = base0 + base1 t + P(t) with base0 = r, base1 = 0, so P(t) = 0.05 - 0.05 t^2:
  // coefficients (0.05, 0, -0.05) at degree 2. The caps' points lie on the caps. The bulge's
  // largest radius 0.35 stays within the clamp range 1.25 r = 0.375.
  const Primitive cyl = Primitive::cylinder(tiltedFrame(), 0.3, 0.4);
  std::vector<glm::dvec3> lateral;
  for (int i = 0; i < 20; ++i) {
    const double t = -0.95 + 1.9 * i / 19.0;
    for (int j = 0; j < 24; ++j) {
      lateral.push_back(
          lateralPoint(cyl, t, 0.1 + 6.283185307179586 * j / 24.0, 0.3 + 0.05 * (1.0 - t * t)));
    }
  }
  std::vector<glm::dvec3> points = lateral;
  addSurface(cyl, 400, 0, points);
  const Outcome r = run(cyl, points, 0.1);
  const FaceFit& fit = r.report.faces[0];
  EXPECT_EQ(fit.points, static_cast<int>(lateral.size()));
  EXPECT_TRUE(fit.fitted);
  EXPECT_EQ(fit.degree, 2);
  const implicit::FacePolynomial& p = r.subvolume.faces[0];
  EXPECT_NEAR(p.coefficients[0], 0.05, 1e-9);
  EXPECT_NEAR(p.coefficients[1], 0.0, 1e-9);
  EXPECT_NEAR(p.coefficients[2], -0.05, 1e-9);
  EXPECT_TRUE(isDefault(r.subvolume.faces[1]));
  EXPECT_TRUE(isDefault(r.subvolume.faces[2]));
  EXPECT_LT(worstSurfaceDistance(r.subvolume, points), 1e-9);
}

TEST(Beautify, OffsetFaceOfEveryPrimitiveType) {
  // Each type's own surface samples, with face 0's moved out by delta = 0.01: along the face
  // normal for a planar face 0 (box +x, prism side0), which is w = delta, and radially for a
  // lateral face 0 (cylinder, cone), which is rho = base0 + base1 t + delta. Either way face 0's
  // polynomial is the constant delta (coefficient 0; every other coefficient 0) at degree 1, and
  // the other faces, whose points lie on the primitive, keep their plane.
  const double delta = 0.01;
  const Frame frame = tiltedFrame();
  const std::vector<Primitive> prims = {
      Primitive::box(frame, {0.4, 0.3, 0.25}),
      Primitive::triangularPrism(frame, {{{-0.3, -0.2}, {0.35, -0.25}, {0.0, 0.3}}}, 0.25),
      Primitive::cylinder(frame, 0.3, 0.35),
      Primitive::truncatedCone(frame, 0.2, 0.35, 0.3),
  };
  for (const Primitive& p : prims) {
    SCOPED_TRACE(std::string(implicit::primitiveTypeName(p.type)));
    std::vector<glm::dvec3> points;
    int moved = 0;
    for (const implicit::SurfaceSample& s : implicit::surfaceSamples(p, 900)) {
      if (s.face != 0) {
        points.push_back(s.position);
      } else if (implicit::faceKind(p.type, 0) == implicit::FaceKind::kPlanar) {
        points.push_back(s.position + delta * s.normal);
        ++moved;
      } else {
        glm::dvec3 q = p.frame.toLocal(s.position);
        const double rho = std::hypot(q.x, q.y);
        q.x *= (rho + delta) / rho;
        q.y *= (rho + delta) / rho;
        points.push_back(p.frame.toWorld(q));
        ++moved;
      }
    }
    const Outcome r = run(p, points, 0.05);
    EXPECT_EQ(r.report.faces[0].points, moved);
    EXPECT_TRUE(r.report.faces[0].fitted);
    EXPECT_EQ(r.report.faces[0].degree, 1);
    const implicit::FacePolynomial& f0 = r.subvolume.faces[0];
    for (int k = 0; k < implicit::kMaxCoefficients; ++k)
      EXPECT_NEAR(f0.coefficients[k], k == 0 ? delta : 0.0, 1e-9) << k;
    for (int f = 1; f < implicit::faceCount(p.type); ++f)
      EXPECT_TRUE(isDefault(r.subvolume.faces[f])) << f;
    EXPECT_LT(worstSurfaceDistance(r.subvolume, points), 1e-9);
  }
}

// Plain least squares of w = c0 + c1 s + c2 t over all points (normal equations, Cramer's rule):
// the "conventional regression" of the paper's figure 9b.
std::array<double, 3> planeLeastSquares(const std::vector<glm::dvec3>& stw) {
  double m[3][3] = {}, r[3] = {};
  for (const glm::dvec3& p : stw) {
    const double row[3] = {1.0, p.x, p.y};
    for (int i = 0; i < 3; ++i) {
      r[i] += row[i] * p.z;
      for (int j = 0; j < 3; ++j)
        m[i][j] += row[i] * row[j];
    }
  }
  auto det = [](const double a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  const double d = det(m);
  std::array<double, 3> c{};
  for (int k = 0; k < 3; ++k) {
    double mk[3][3];
    std::memcpy(mk, m, sizeof m);
    for (int i = 0; i < 3; ++i)
      mk[i][k] = r[i];
    c[k] = det(mk) / d;
  }
  return c;
}

TEST(Beautify, OutliersDoNotPullTheFit) {
  // The paper's figure 9: the roof (inliers, 80%: the plane w = 0.02 + 0.04 s on a 16 x 16 grid)
  // and headrests inside the cabin (outliers, 20%: 64 points at w = -0.15 near the middle, which
  // are nearer to the +z face than to any other). Plain least squares on all points is pulled
  // down by about 0.2 * 0.17 = 0.034; eq. 4's error saturates for far points, so the minimizer
  // over random subsets is an all-inlier subset's exact plane (with 6-point subsets, 0.8^6 = 26%
  // of the 200 subsets are all inliers): the fitted surface passes through every inlier.
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.5, 0.5});
  std::vector<glm::dvec3> points, stw, inliers;
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 16; ++j) {
      const double s = -0.95 + 1.9 * i / 15.0, t = -0.95 + 1.9 * j / 15.0;
      stw.push_back({s, t, 0.02 + 0.04 * s});
      inliers.push_back(planarPoint(box, 4, s, t, stw.back().z));
    }
  }
  points = inliers;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      const double s = -0.4 + 0.8 * i / 7.0, t = -0.4 + 0.8 * j / 7.0;
      stw.push_back({s, t, -0.15});
      points.push_back(planarPoint(box, 4, s, t, -0.15));
    }
  }
  const Outcome r = run(box, points, 0.1);
  const FaceFit& fit = r.report.faces[4];
  EXPECT_EQ(fit.points, 320);
  EXPECT_TRUE(fit.fitted);
  EXPECT_EQ(fit.degree, 1);  // a surface through all inliers is that plane at any degree
  const implicit::FacePolynomial& p = r.subvolume.faces[4];
  const std::array<double, 3> ls = planeLeastSquares(stw);
  double worst_ours = 0.0, worst_ls = 0.0;
  for (int i = 0; i < 256; ++i) {
    const double s = stw[i].x, t = stw[i].y;
    worst_ours = std::max(worst_ours,
                          std::abs(stw[i].z - implicit::evaluatePlanar(p, s, t, nullptr, nullptr)));
    worst_ls = std::max(worst_ls, std::abs(stw[i].z - (ls[0] + ls[1] * s + ls[2] * t)));
  }
  EXPECT_LT(worst_ours, 1e-9);
  EXPECT_GT(worst_ls, 0.02);
  EXPECT_LT(worstSurfaceDistance(r.subvolume, inliers), 1e-9);
}

TEST(Beautify, TooFewPointsKeepThePlane) {
  // Five points on a curved top: under min_points (8) the face keeps the primitive's plane even
  // though a fit would match them; with min_points 5 it is fitted (degree 1 only: degree 2 needs
  // at least 6 points for its 6 coefficients).
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.5, 0.5});
  std::vector<glm::dvec3> points;
  for (int i = 0; i < 5; ++i) {
    const double s = -0.8 + 0.4 * i, t = 0.3 * std::sin(i);
    points.push_back(planarPoint(box, 4, s, t, 0.03 + 0.05 * s * s));
  }
  const Outcome a = run(box, points, 0.1);
  EXPECT_EQ(a.report.faces[4].points, 5);
  EXPECT_FALSE(a.report.faces[4].fitted);
  EXPECT_TRUE(isDefault(a.subvolume.faces[4]));
  EXPECT_EQ(a.report.faces[4].error, a.report.faces[4].error_primitive);
  BeautifyOptions o;
  o.min_points = 5;
  const Outcome b = run(box, points, 0.1, 1, o);
  EXPECT_TRUE(b.report.faces[4].fitted);
  EXPECT_EQ(b.report.faces[4].degree, 1);
  EXPECT_LT(b.report.faces[4].error, b.report.faces[4].error_primitive);
}

TEST(Beautify, ClipBoxRule) {
  // A thin box, hz = 0.1: the +z face's clamp range along n is [-2.25 hz, 0.25 hz] =
  // [-0.225, 0.025]. Points at w = 0.05 over the whole face would be fitted exactly by w = 0.05,
  // but that surface is above the clip box everywhere (F_s is cut by the box there, the face would
  // do nothing), so the fit is inadmissible and the face keeps its plane. Points on w = 0.1 s
  // leave the range only for s > 0.25: that fit is admissible (clipping handles the rest), and
  // its E counts the clipped part, d = 0.1 s - 0.025, so E > 0 yet below the plane's.
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.5, 0.1});
  std::vector<glm::dvec3> high, tilted;
  for (int i = 0; i < 12; ++i) {
    for (int j = 0; j < 12; ++j) {
      const double s = -0.95 + 1.9 * i / 11.0, t = -0.95 + 1.9 * j / 11.0;
      high.push_back(planarPoint(box, 4, s, t, 0.05));
      tilted.push_back(planarPoint(box, 4, s, t, 0.1 * s));
    }
  }
  const Outcome a = run(box, high, 0.15);
  EXPECT_EQ(a.report.faces[4].points, 144);
  EXPECT_FALSE(a.report.faces[4].fitted);
  EXPECT_TRUE(isDefault(a.subvolume.faces[4]));

  const Outcome b = run(box, tilted, 0.15);
  const FaceFit& fit = b.report.faces[4];
  EXPECT_TRUE(fit.fitted);
  EXPECT_EQ(fit.degree, 1);
  EXPECT_NEAR(b.subvolume.faces[4].coefficients[1], 0.1, 1e-9);
  EXPECT_GT(fit.error, 1.0);
  EXPECT_LT(fit.error, fit.error_primitive);
}

// A level-sized cluster: ~5,000 points on a box whose top is w = 0.06 s^2 - 0.03 t, with noise
// (uniform +-0.002) on every face and 10% of the top's points as interior outliers.
std::vector<glm::dvec3> levelSizedCloud(const Primitive& box) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<glm::dvec3> points;
  for (int face = 0; face < 6; ++face) {
    for (int i = 0; i < 830; ++i) {
      const double s = 0.97 * u(gen), t = 0.97 * u(gen), noise = 0.002 * u(gen);
      if (face == 4 && i % 10 == 0) {
        points.push_back(planarPoint(box, face, 0.5 * s, 0.5 * t, -0.12));
      } else {
        const double w = face == 4 ? 0.06 * s * s - 0.03 * t : 0.0;
        points.push_back(planarPoint(box, face, s, t, w + noise));
      }
    }
  }
  return points;
}

TEST(Beautify, LevelSizedClusterIsDeterministicAndFast) {
  // The noisy curved top needs degree 2 (the s^2 term is 0.06, 30 times the noise; degree 1
  // leaves a systematic error of up to ~0.03 = 0.3 R), and degree 3 cannot follow noise that is
  // independent of (s, t). The fit's s^2 and t coefficients are within a few noise amplitudes of
  // (0.06, -0.03). Two runs with the same seed give the same bits and leave the generators in
  // the same state. The time of one call is recorded (no bound is asserted: sanitizer builds).
  const Primitive box = Primitive::box(tiltedFrame(), {0.5, 0.4, 0.45});
  const std::vector<glm::dvec3> points = levelSizedCloud(box);
  const std::vector<double> radius(points.size(), 0.1);
  Rng rng1(42), rng2(42);
  BeautifyReport report;
  const auto start = std::chrono::steady_clock::now();
  Result<Subvolume> a = beautify(box, points, radius, rng1, {}, &report);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  Result<Subvolume> b = beautify(box, points, radius, rng2, {});
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok());
  RecordProperty("beautify_ms", std::to_string(ms));
  std::printf("beautify of %zu points: %.2f ms\n", points.size(), ms);
  EXPECT_EQ(std::memcmp(a.value().faces.data(), b.value().faces.data(),
                        sizeof(implicit::FacePolynomial) * implicit::kMaxFaces),
            0);
  EXPECT_EQ(rng1.next(), rng2.next());

  EXPECT_EQ(report.gathered, static_cast<int>(points.size()));
  const FaceFit& top = report.faces[4];
  EXPECT_TRUE(top.fitted);
  EXPECT_EQ(top.degree, 2);
  const implicit::FacePolynomial& p = a.value().faces[4];
  EXPECT_NEAR(p.coefficients[3], 0.06, 0.006);
  EXPECT_NEAR(p.coefficients[2], -0.03, 0.006);
  for (int f : {0, 1, 2, 3, 5}) {
    // Noisy flat faces: whatever is kept is degree 1 within the noise of the plane.
    EXPECT_EQ(report.faces[f].degree, 1) << f;
    EXPECT_LE(report.faces[f].error, report.faces[f].error_primitive) << f;
    EXPECT_NEAR(a.value().faces[f].coefficients[0], 0.0, 0.002) << f;
  }
}

}  // namespace
}  // namespace coab::abstraction
