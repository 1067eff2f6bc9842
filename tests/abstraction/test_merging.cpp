// Tests of surface merging (coab/abstraction/merging.h; paper section 3.3.2): G's flat faces as
// planes (a box's six, a mirrored pair's twelve, curved faces left out), a plane written as a
// face's degree-1 polynomial (exact, and refused beyond the angle), and beautify's merge rule on
// hand-made clusters whose errors are worked out in the comments.
#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "coab/abstraction/beautify.h"
#include "coab/abstraction/merging.h"
#include "coab/implicit/face.h"
#include "coab/implicit/subvolume.h"

namespace coab::abstraction {
namespace {

using implicit::Element;
using implicit::Frame;
using implicit::Primitive;

Frame tiltedFrame() {
  Frame f;
  f.origin = {0.1, -0.05, 0.2};
  f.axes = glm::mat3_cast(glm::angleAxis(0.7, glm::normalize(glm::dvec3(1.0, 2.0, -0.5))));
  return f;
}

// The plane through the local point `local` of `frame` with local normal `normal`, in world terms.
SurfacePlane worldPlane(const Frame& frame, const glm::dvec3& local, const glm::dvec3& normal) {
  const glm::dvec3 n = glm::normalize(frame.directionToWorld(normal));
  return {n, glm::dot(n, frame.toWorld(local))};
}

double planeDistance(const SurfacePlane& p, const glm::dvec3& x) {
  return glm::dot(p.normal, x) - p.offset;
}

TEST(Merging, FlatFacePlanesOfABox) {
  // A box's faces are the planes +-e_k . p = h_k in its frame (face.h's order +x, -x, +y, ...):
  // each world plane has normal +-axes e_k and passes through the face centre.
  const Frame frame = tiltedFrame();
  const glm::dvec3 h(0.3, 0.2, 0.1);
  Element e;
  e.subvolume = implicit::Subvolume::fromPrimitive(Primitive::box(frame, h));
  const std::vector<SurfacePlane> planes = flatFacePlanes(std::span<const Element>(&e, 1));
  ASSERT_EQ(planes.size(), 6u);
  for (int f = 0; f < 6; ++f) {
    const int k = f / 2;
    const double side = f % 2 == 0 ? 1.0 : -1.0;
    glm::dvec3 axis(0.0);
    axis[k] = side;
    glm::dvec3 centre(0.0);
    centre[k] = side * h[k];
    EXPECT_NEAR(glm::dot(planes[f].normal, frame.directionToWorld(axis)), 1.0, 1e-12) << f;
    EXPECT_NEAR(planeDistance(planes[f], frame.toWorld(centre)), 0.0, 1e-12) << f;
  }
}

TEST(Merging, FlatFacePlanesOfATiltedFaceAMirroredPairAndACurvedFace) {
  // The +z face of a box raised and tilted, w = 0.02 + 0.01 s - 0.03 t: its plane holds every
  // point of that surface. Its mirror image in x = 0.05 follows it. The +x face at degree 2 is
  // curved and left out: 5 planes of the box, each with its image, 10 in all.
  const Frame frame = tiltedFrame();
  const Primitive box = Primitive::box(frame, {0.3, 0.2, 0.1});
  Element e;
  e.subvolume = implicit::Subvolume::fromPrimitive(box);
  e.subvolume.faces[4].coefficients[0] = 0.02;
  e.subvolume.faces[4].coefficients[1] = 0.01;
  e.subvolume.faces[4].coefficients[2] = -0.03;
  e.subvolume.faces[0].degree = 2;
  e.subvolume.faces[0].coefficients[3] = 0.01;
  e.mirrored = true;
  e.mirror.normal = {1.0, 0.0, 0.0};
  e.mirror.offset = 0.05;
  const std::vector<SurfacePlane> planes = flatFacePlanes(std::span<const Element>(&e, 1));
  ASSERT_EQ(planes.size(), 10u);
  // Faces 1..5 in order, each followed by its image: face 4 is planes[6], its image planes[7].
  const implicit::FaceFrame ff = implicit::faceFrame(box, 4);
  for (double s : {-1.0, 0.0, 0.7}) {
    for (double t : {-1.0, 0.3, 1.0}) {
      const double w = 0.02 + 0.01 * s - 0.03 * t;
      const glm::dvec3 x =
          frame.toWorld(ff.origin + s * ff.scale_u * ff.u + t * ff.scale_v * ff.v + w * ff.n);
      EXPECT_NEAR(planeDistance(planes[6], x), 0.0, 1e-12);
      EXPECT_NEAR(planeDistance(planes[7], e.mirror.reflect(x)), 0.0, 1e-12);
    }
  }
  // The curved face contributes nothing; an empty G has no planes.
  EXPECT_TRUE(flatFacePlanes({}).empty());
}

TEST(Merging, PlaneOnFaceIsExactAndRefusedBeyondTheAngle) {
  const Primitive box = Primitive::box(tiltedFrame(), {0.3, 0.2, 0.1});
  const implicit::FaceFrame ff = implicit::faceFrame(box, 2);  // +y
  // A local plane 5 degrees off the face's normal, 0.01 beyond its origin: every point of the
  // polynomial's surface w = P(s, t) lies on it (substitution, merging.h).
  const glm::dvec3 m = glm::normalize(ff.n + std::tan(5.0 * std::numbers::pi / 180.0) * ff.u);
  const SurfacePlane local{m, glm::dot(m, ff.origin + 0.01 * ff.n)};
  const std::optional<implicit::FacePolynomial> p =
      planeOnFace(ff, local, std::cos(10.0 * std::numbers::pi / 180.0));
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->degree, 1);
  for (double s : {-1.0, -0.2, 1.0}) {
    for (double t : {-1.0, 0.5, 1.0}) {
      const double w = implicit::evaluatePlanar(*p, s, t, nullptr, nullptr);
      const glm::dvec3 q = ff.origin + s * ff.scale_u * ff.u + t * ff.scale_v * ff.v + w * ff.n;
      EXPECT_NEAR(glm::dot(m, q) - local.offset, 0.0, 1e-12);
    }
  }
  // The same plane in the other orientation is the same surface.
  const std::optional<implicit::FacePolynomial> flipped =
      planeOnFace(ff, {-m, -local.offset}, std::cos(10.0 * std::numbers::pi / 180.0));
  ASSERT_TRUE(flipped.has_value());
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(flipped->coefficients[k], p->coefficients[k], 1e-12);
  // 5 degrees off is beyond a 4-degree limit; a lateral face takes no plane.
  EXPECT_FALSE(planeOnFace(ff, local, std::cos(4.0 * std::numbers::pi / 180.0)).has_value());
  const Primitive cyl = Primitive::cylinder(tiltedFrame(), 0.2, 0.3);
  EXPECT_FALSE(planeOnFace(implicit::faceFrame(cyl, 0), local, 0.0).has_value());
}

// Beautify's merge rule on a box of half extents (0.3, 0.25, 0.2) in a tilted frame, R = 0.05 at
// every point: its own surface except the top (+z, face 4), plus a top cluster of 80 points on a
// 10 x 8 grid at local height z_i (inside the top's patch and nearer the top than any side).
struct TopCluster {
  Primitive box = Primitive::box(tiltedFrame(), {0.3, 0.25, 0.2});
  std::vector<glm::dvec3> points;

  explicit TopCluster(double (*height)(int i)) {
    for (const implicit::SurfaceSample& s : implicit::surfaceSamples(box, 600)) {
      if (s.face != 4) points.push_back(s.position);
    }
    for (int i = 0; i < 80; ++i) {
      const double x = -0.25 + 0.5 * (i % 10) / 9.0;
      const double y = -0.2 + 0.4 * (i / 10) / 7.0;
      points.push_back(box.frame.toWorld({x, y, height(i)}));
    }
  }
  SurfacePlane top(double z) const { return worldPlane(box.frame, {0, 0, z}, {0, 0, 1}); }

  BeautifyReport run(const std::vector<SurfacePlane>& planes, const BeautifyOptions& o = {},
                     implicit::Subvolume* out = nullptr) const {
    const std::vector<double> r(points.size(), 0.05);
    Rng rng(7);
    BeautifyReport report;
    Result<implicit::Subvolume> s = beautify(box, points, r, rng, o, &report, planes);
    EXPECT_TRUE(s.ok());
    if (s.ok() && out) *out = *s;
    return report;
  }
};

TEST(Merging, BeautifyMergesOntoAPlaneThePointsCannotTellFromTheirFit) {
  // The top cluster lies on z = 0.19, with 16 of its 80 points 0.005-0.03 below it (points of a
  // neighbouring surface the face claims). The fit recovers z = 0.19 (a subset of 6 inliers is
  // exact); G's plane z = 0.19 has the same E, within rounding, so the face is merged onto it.
  // Decoys: a plane 20 degrees off (beyond 10), and z = 0.21 (every inlier 0.4 R off: E up by
  // 64 (1 - e^-0.4) = 21 against E(S) of about 4.6). The box's +x face plane is also given: the
  // points of that face lie on it exactly, so that face merges too (merged onto planes[0]).
  const TopCluster c([](int i) { return i % 5 == 0 ? 0.19 - 0.005 * (1 + i % 6) : 0.19; });
  const glm::dvec3 tilted(std::sin(20.0 * std::numbers::pi / 180.0), 0.0,
                          std::cos(20.0 * std::numbers::pi / 180.0));
  const std::vector<SurfacePlane> planes = {worldPlane(c.box.frame, {0.3, 0, 0}, {1, 0, 0}),
                                            worldPlane(c.box.frame, {0, 0, 0.19}, tilted),
                                            c.top(0.21), c.top(0.19)};
  implicit::Subvolume sv;
  const BeautifyReport r = c.run(planes, {}, &sv);
  EXPECT_EQ(r.faces[4].merged_plane, 3);
  EXPECT_EQ(r.faces[0].merged_plane, 0);
  EXPECT_EQ(r.merged, 2);
  // The merged top is G's plane: the inliers are on the subvolume's surface.
  Result<implicit::CompiledSubvolume> cs = implicit::compileSubvolume(sv);
  ASSERT_TRUE(cs.ok());
  const std::size_t first_top = c.points.size() - 80;
  for (std::size_t i = first_top; i < c.points.size(); i += 3) {
    if ((i - first_top) % 5 == 0) continue;  // the points below
    EXPECT_NEAR(implicit::evaluateSubvolume(*cs, c.points[i], nullptr), 0.0, 1e-9);
  }
  // Without planes nothing is merged.
  EXPECT_EQ(c.run({}).merged, 0);
}

TEST(Merging, BeautifyKeepsARealStepApart) {
  // Every top point is on z = 0.19 exactly, so E(S) = 0 (within rounding); G's plane z = 0.195 is
  // R / 10 away from all 80: E = 80 (1 - e^-0.1) = 7.6, and the face keeps its own fit.
  const TopCluster c([](int) { return 0.19; });
  implicit::Subvolume sv;
  const BeautifyReport r = c.run({c.top(0.195)}, {}, &sv);
  EXPECT_EQ(r.faces[4].merged_plane, -1);
  EXPECT_EQ(r.merged, 0);
  EXPECT_TRUE(r.faces[4].fitted);
  EXPECT_NEAR(r.faces[4].error, 0.0, 1e-6);
}

TEST(Merging, BeautifyJudgesAMergeByThePointsTheFaceClaims) {
  // The 80 top points on z = 0.19 and 50 more inside the box at z = 0.09 (|x| <= 0.15,
  // |y| <= 0.1: nearer the top than any side, so in the top's cluster, 2 R below the fit; fewer
  // than the 80, so the fit stays on z = 0.19). Over the whole cluster, E(S) = 50 (1 - e^-2) =
  // 43.2 and G's plane z = 0.192 has 80 (1 - e^-0.04) + 50 (1 - e^-2.04) = 3.1 + 43.5 = 46.6,
  // within 10% (47.6): the inner points would let through a plane 0.04 R off all 80 of the face's
  // own points. Over the points S claims (within R of it: the 80), E(S) = 0 and the plane's 3.1:
  // not merged.
  TopCluster c([](int) { return 0.19; });
  for (int i = 0; i < 50; ++i) {
    const double x = -0.15 + 0.3 * (i % 10) / 9.0;
    const double y = -0.1 + 0.2 * (i / 10) / 4.0;
    c.points.push_back(c.box.frame.toWorld({x, y, 0.09}));
  }
  const BeautifyReport r = c.run({c.top(0.192)});
  EXPECT_EQ(r.faces[4].points, 130);
  EXPECT_NEAR(r.faces[4].error, 50.0 * (1.0 - std::exp(-2.0)), 1e-6);
  EXPECT_EQ(r.faces[4].merged_plane, -1);
  // The plane the points do lie on is still taken.
  EXPECT_EQ(c.run({c.top(0.192), c.top(0.19)}).faces[4].merged_plane, 1);
}

TEST(Merging, BeautifyToleranceDecidesBetweenCloseCandidates) {
  // 48 top points on z = 0.19 and 32 on z = 0.18 (a step of R / 5). The fit's E(S) is at most
  // that of the majority plane, 32 (1 - e^-0.2) = 5.80 (the fit found a slightly better tilted
  // plane, 5.54). A horizontal plane of G at height z has E(z) = sum 1 - exp(-|z_i - z| / R), e.g.
  //   z = 0.1898: 48 (1 - e^-0.004) + 32 (1 - e^-0.196) = 0.19 + 5.70 = 5.89,
  //   z = 0.186:  48 (1 - e^-0.08) + 32 (1 - e^-0.12) = 3.69 + 3.62 = 7.31,
  // and is merged exactly when E(z) < (1 + tolerance) E(S) (+ the 1e-9 |Psi_f| floor).
  const auto height = [](int i) { return i % 5 < 3 ? 0.19 : 0.18; };
  const TopCluster c(height);
  auto error = [&](double z) {
    double e = 0.0;
    for (int i = 0; i < 80; ++i)
      e += 1.0 - std::exp(-std::abs(height(i) - z) / 0.05);
    return e;
  };
  const double es = c.run({}).faces[4].error;
  ASSERT_LE(es, 5.81);
  ASSERT_GE(es, 5.0);  // no plane does much better than the majority's (each side costs)
  for (double tolerance : {0.1, 0.25, 0.5}) {
    BeautifyOptions o;
    o.merge_tolerance = tolerance;
    for (double z : {0.1898, 0.186}) {
      const double bar = (1.0 + tolerance) * es;
      ASSERT_GT(std::abs(error(z) - bar), 0.02 * bar) << "the case sits on the rule's edge";
      EXPECT_EQ(c.run({c.top(z)}, o).faces[4].merged_plane, error(z) < bar ? 0 : -1)
          << "tolerance " << tolerance << ", z = " << z;
    }
    // Both under the bar (tolerance 0.5): the one of least E, 0.1898, listed second.
    if (error(0.186) < (1.0 + tolerance) * es) {
      EXPECT_EQ(c.run({c.top(0.186), c.top(0.1898)}, o).faces[4].merged_plane, 1);
    }
  }
  BeautifyOptions narrow;  // a plane 0 degrees off is within a 0-degree limit (up to rounding)
  narrow.merge_max_angle_degrees = 0.0;
  EXPECT_EQ(c.run({c.top(0.1898)}, narrow).faces[4].merged_plane, 0);
}

TEST(Merging, OptionValidation) {
  auto bad = [](auto change) {
    BeautifyOptions o;
    change(o);
    EXPECT_FALSE(validateBeautifyOptions(o).ok());
  };
  bad([](BeautifyOptions& o) { o.merge_tolerance = -0.1; });
  bad([](BeautifyOptions& o) { o.merge_tolerance = 11.0; });
  bad([](BeautifyOptions& o) { o.merge_tolerance = std::nan(""); });
  bad([](BeautifyOptions& o) { o.merge_max_angle_degrees = -1.0; });
  bad([](BeautifyOptions& o) { o.merge_max_angle_degrees = 46.0; });
}

}  // namespace
}  // namespace coab::abstraction
