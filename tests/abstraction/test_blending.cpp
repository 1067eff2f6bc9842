// Blending where a natural continuity is found (blending.h), on hand-made junctions whose answer
// is known: a wall standing on a slab, the model's surface either meeting it in a sharp crease or
// running on through a round fillet.
//
// The geometry before the element is the slab [-1, 1] x [-1, 0] x [-0.5, 0.5] (its top face at
// y = 0); the element is an upright wall over x in [x0, x1], y in [0, 1]. The point sets are
// profiles in the (x, y) plane, repeated at nine z in [-0.4, 0.4], every point with R_i = 0.05:
//   - sharp: the slab's top outside the wall and the wall's sides, meeting at right angles. Every
//     point lies on the sharp union, so E(0) is 0 and any blend, which moves the surface at the
//     crease, can only raise E: the junction must stay sharp.
//   - filleted: the same, with each concave corner replaced by a quarter circle of radius r = 0.06.
//     The sharp union misses the arc by up to 0.29 r along the corner's bisector; the quadratic
//     smooth minimum of radius k passes k / 4 from the corner there, so k near 1.2 r fits the arc,
//     and of the ladder's radii (0.5, 1, 2, 4) x 0.05 those within [r / 2, 2 r] (0.05, 0.1) are the
//     ones that can fit it.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "coab/abstraction/blending.h"
#include "coab/abstraction/incremental_field.h"
#include "coab/implicit/geometry.h"

namespace coab::abstraction {
namespace {

using implicit::Element;
using implicit::Frame;
using implicit::Primitive;
using implicit::Subvolume;

constexpr double kR = 0.05;       // every point's influence radius
constexpr double kFillet = 0.06;  // r of the filleted profile

Element boxElement(const glm::dvec3& center, const glm::dvec3& half) {
  Frame f;
  f.origin = center;
  Element e;
  e.subvolume = Subvolume::fromPrimitive(Primitive::box(f, half));
  return e;
}

Element slab() {
  return boxElement({0.0, -0.5, 0.0}, {1.0, 0.5, 0.5});
}
Element wall(double x0, double x1) {
  return boxElement({0.5 * (x0 + x1), 0.5, 0.0}, {0.5 * (x1 - x0), 0.5, 0.5});
}

struct Junction {
  std::vector<glm::dvec3> points;
  std::vector<double> radius;
  std::vector<FieldSample> before;  // the slab's F at the points
};

// The profile of the slab's top with walls over [x0, x1] on it (concave corners with fillets of
// radius `fillet`, 0 = sharp), extruded along z by junctionOf.
struct Span {
  double x0, x1;
};
std::vector<glm::dvec2> wallProfile(const std::vector<Span>& walls, double fillet) {
  std::vector<glm::dvec2> profile;
  const double step = 0.005;
  for (double x = -1.0; x <= 1.0; x += step) {  // the slab's top, outside the walls and fillets
    bool free = true;
    for (const Span& w : walls)
      free = free && (x < w.x0 - fillet || x > w.x1 + fillet);
    if (free) profile.push_back({x, 0.0});
  }
  for (const Span& w : walls) {
    for (double y = fillet; y <= 1.0; y += step) {  // the wall's sides, above the fillets
      profile.push_back({w.x0, y});
      profile.push_back({w.x1, y});
    }
    if (fillet > 0.0) {
      const int n = 40;
      for (int i = 0; i <= n; ++i) {  // quarter circles centred at (x0 - r, r) and (x1 + r, r)
        const double a = 0.5 * M_PI * i / n;
        profile.push_back({w.x0 - fillet + fillet * std::cos(a), fillet - fillet * std::sin(a)});
        profile.push_back({w.x1 + fillet - fillet * std::cos(a), fillet - fillet * std::sin(a)});
      }
    }
  }
  return profile;
}

Junction junctionOf(const std::vector<glm::dvec2>& profile) {
  Result<FoldElement> base = FoldElement::make(slab());
  EXPECT_TRUE(base.ok());
  Junction j;
  for (int iz = 0; iz < 9; ++iz) {
    const double z = -0.4 + 0.1 * iz;
    for (const glm::dvec2& p : profile) {
      const glm::dvec3 x(p.x, p.y, z);
      j.points.push_back(x);
      j.radius.push_back(kR);
      j.before.push_back(base->fold(FieldSample{}, x));
    }
  }
  return j;
}

BlendChoice choose(const Junction& j, const Element& e, const BlendOptions& o = {}) {
  Result<BlendChoice> c = chooseBlendRadius(j.points, j.radius, j.before, e, o);
  EXPECT_TRUE(c.ok()) << c.error().message;
  return c.ok() ? *c : BlendChoice{};
}

TEST(Blending, ASharpCreaseStaysSharp) {
  const std::vector<glm::dvec2> profile = wallProfile({{-0.2, 0.2}}, 0.0);
  const BlendChoice c = choose(junctionOf(profile), wall(-0.2, 0.2));
  EXPECT_GT(c.junction_points, 100);  // the slab's top near the wall and the wall's feet
  EXPECT_LT(c.sharp_error, 1e-9);     // every point is on the sharp union
  EXPECT_EQ(c.radius, 0.0);
  EXPECT_EQ(c.error, c.sharp_error);
}

TEST(Blending, AFilletIsBlendedAtAboutItsSize) {
  const std::vector<glm::dvec2> profile = wallProfile({{-0.2, 0.2}}, kFillet);
  const BlendChoice c = choose(junctionOf(profile), wall(-0.2, 0.2));
  EXPECT_GT(c.junction_points, 100);
  EXPECT_GT(c.sharp_error, 0.0);
  EXPECT_GE(c.radius, 0.5 * kFillet);
  EXPECT_LE(c.radius, 2.0 * kFillet);
  EXPECT_LE(c.error, 0.9 * c.sharp_error);  // the 10% rule
  // The choice is the geometry's: folded at the chosen radius, the points are nearer G's surface
  // than with the sharp junction, point for point on average.
  Element blended = wall(-0.2, 0.2);
  blended.blend_radius = c.radius;
  Result<implicit::AbstractionGeometry> g =
      implicit::AbstractionGeometry::build(std::vector<Element>{slab(), blended});
  Result<implicit::AbstractionGeometry> sharp =
      implicit::AbstractionGeometry::build(std::vector<Element>{slab(), wall(-0.2, 0.2)});
  ASSERT_TRUE(g.ok() && sharp.ok());
  double sum_blended = 0.0, sum_sharp = 0.0;
  for (const glm::dvec2& p : profile) {
    if (std::abs(p.x) < 0.2 - kR || std::abs(p.x) > 0.2 + kFillet + kR || p.y > kFillet + kR)
      continue;  // only the corners
    sum_blended += std::abs(g->evaluate({p.x, p.y, 0.0}));
    sum_sharp += std::abs(sharp->evaluate({p.x, p.y, 0.0}));
  }
  EXPECT_LT(sum_blended, 0.5 * sum_sharp);
}

TEST(Blending, AMirroredPairIsJudgedAtBothHalves) {
  // Walls over [0.4, 0.6] and its mirror image [-0.6, -0.4] in the plane x = 0, both filleted: the
  // element is the right wall, mirrored. Without its image the left wall's points would be far
  // from the element, and half the junction would be missing.
  const std::vector<glm::dvec2> profile = wallProfile({{-0.6, -0.4}, {0.4, 0.6}}, kFillet);
  Element e = wall(0.4, 0.6);
  e.mirrored = true;
  e.mirror.normal = {1.0, 0.0, 0.0};
  e.mirror.offset = 0.0;
  const BlendChoice pair = choose(junctionOf(profile), e);
  Element single = wall(0.4, 0.6);
  const BlendChoice one = choose(junctionOf(profile), single);
  EXPECT_GT(pair.junction_points, one.junction_points + 100);
  // Given the direct half's values (as the builder passes them), the choice is the same, field for
  // field.
  const Junction j = junctionOf(profile);
  Result<FoldElement> fold = FoldElement::make(e);
  ASSERT_TRUE(fold.ok());
  std::vector<FieldSample> direct;
  for (const glm::dvec3& x : j.points)
    direct.push_back(subvolumeSample(fold->subvolume(), x));
  Result<BlendChoice> given = chooseBlendRadius(j.points, j.radius, j.before, e, {}, direct);
  ASSERT_TRUE(given.ok());
  EXPECT_EQ(given->radius, pair.radius);
  EXPECT_EQ(given->junction_points, pair.junction_points);
  EXPECT_EQ(given->sharp_error, pair.sharp_error);
  EXPECT_EQ(given->error, pair.error);
  EXPECT_GE(pair.radius, 0.5 * kFillet);
  EXPECT_LE(pair.radius, 2.0 * kFillet);
}

TEST(Blending, DisabledEmptyOrTinyJunctionsStaySharp) {
  const std::vector<glm::dvec2> profile = wallProfile({{-0.2, 0.2}}, kFillet);
  const Junction j = junctionOf(profile);
  BlendOptions off;
  off.enabled = false;
  EXPECT_EQ(choose(j, wall(-0.2, 0.2), off).radius, 0.0);
  // G empty (the first element): no junction.
  Junction empty = j;
  for (FieldSample& f : empty.before)
    f = FieldSample{};
  const BlendChoice e = choose(empty, wall(-0.2, 0.2));
  EXPECT_EQ(e.junction_points, 0);
  EXPECT_EQ(e.radius, 0.0);
  // A junction under min_junction_points is kept sharp.
  BlendOptions strict;
  strict.min_junction_points = 1000000;
  EXPECT_EQ(choose(j, wall(-0.2, 0.2), strict).radius, 0.0);
}

TEST(Blending, BadArgumentsAreRejected) {
  const std::vector<glm::dvec2> profile = wallProfile({{-0.2, 0.2}}, 0.0);
  Junction j = junctionOf(profile);
  BlendOptions o;
  o.ladder[2] = 0.0;
  EXPECT_EQ(chooseBlendRadius(j.points, j.radius, j.before, wall(-0.2, 0.2), o).error().code,
            ErrorCode::kInvalidArgument);
  o = BlendOptions{};
  o.min_improvement = 1.0;
  EXPECT_FALSE(validateBlendOptions(o).ok());
  j.radius.pop_back();
  EXPECT_EQ(
      chooseBlendRadius(j.points, j.radius, j.before, wall(-0.2, 0.2), BlendOptions{}).error().code,
      ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace coab::abstraction
