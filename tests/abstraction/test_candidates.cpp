// The candidate constructions (candidates.h) on hand-placed points whose primitive is known, the
// alias table's frequencies, and the pool's shares, validity and determinism.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "coab/abstraction/candidates.h"

namespace coab::abstraction {
namespace {

using implicit::Primitive;
using implicit::PrimitiveType;

constexpr double kPi = 3.14159265358979323846;

TEST(Candidates, PaperBoxFromFourPoints) {
  // a = corner, b - a = height (0.3 along z); c projects to the edge (0.2, 0, 0); d projects to
  // (0.05, 0.1, 0), which orthogonalized against the first edge is (0, 0.1, 0). So the box is
  // [0, 0.2] x [0, 0.1] x [0, 0.3]: centre (0.1, 0.05, 0.15), volume 0.006.
  const std::vector<glm::dvec3> p = {{0, 0, 0}, {0, 0, 0.3}, {0.2, 0, 0.1}, {0.05, 0.1, 0.2}};
  const std::vector<glm::dvec3> n(4, glm::dvec3(0, 0, 1));
  Result<Primitive> box = construct(Construction::kPaperBox, p, n);
  ASSERT_TRUE(box.ok()) << box.error().message;
  EXPECT_EQ(box->type, PrimitiveType::kBox);
  EXPECT_NEAR(implicit::volume(*box), 0.006, 1e-12);
  EXPECT_NEAR(glm::length(box->frame.origin - glm::dvec3(0.1, 0.05, 0.15)), 0.0, 1e-12);
  EXPECT_TRUE(implicit::contains(*box, {0.19, 0.09, 0.29}));
  EXPECT_FALSE(implicit::contains(*box, {0.21, 0.05, 0.15}));
}

TEST(Candidates, PaperPrismKeepsTheSkewedBase) {
  // Same draws: the base triangle is a, a + (0.2, 0, 0), a + (0.05, 0.1, 0) (not orthogonalized),
  // area 0.2 * 0.1 / 2 = 0.01, extruded by 0.3: volume 0.003.
  const std::vector<glm::dvec3> p = {{0, 0, 0}, {0, 0, 0.3}, {0.2, 0, 0.1}, {0.05, 0.1, 0.2}};
  const std::vector<glm::dvec3> n(4, glm::dvec3(0, 0, 1));
  Result<Primitive> prism = construct(Construction::kPaperPrism, p, n);
  ASSERT_TRUE(prism.ok()) << prism.error().message;
  EXPECT_EQ(prism->type, PrimitiveType::kTriangularPrism);
  EXPECT_NEAR(implicit::volume(*prism), 0.003, 1e-12);
  EXPECT_TRUE(implicit::contains(*prism, {0.06, 0.03, 0.1}));   // inside the triangle
  EXPECT_FALSE(implicit::contains(*prism, {0.01, 0.09, 0.1}));  // beyond the slanted edge
}

TEST(Candidates, OrientedBoxSpansTheDrawsOnTheNormalAxes) {
  // Normals x and y give the axes x, y, z; the box is the bounding box of the four points on them:
  // [0, 0.4] x [0, 0.2] x [0, 0.1].
  const std::vector<glm::dvec3> p = {{0, 0.1, 0.05}, {0.2, 0, 0.1}, {0.4, 0.2, 0}, {0.1, 0.1, 0.1}};
  const std::vector<glm::dvec3> n = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 1}};
  Result<Primitive> box = construct(Construction::kOrientedBox, p, n);
  ASSERT_TRUE(box.ok()) << box.error().message;
  EXPECT_NEAR(implicit::volume(*box), 0.4 * 0.2 * 0.1, 1e-12);
  EXPECT_NEAR(glm::length(box->frame.origin - glm::dvec3(0.2, 0.1, 0.05)), 0.0, 1e-12);
  // Every draw lies on the surface (distance 0) or inside.
  for (const glm::dvec3& q : p)
    EXPECT_LE(implicit::signedDistance(*box, q), 1e-12);
}

TEST(Candidates, RoofPrismFromTwoPlanesAndABase) {
  // Roof planes y - x = 0.25 (normal (-1, 1, 0)/sqrt 2) and y + x = 0.25 (normal (1, 1, 0)/sqrt 2)
  // meet in the ridge x = 0, y = 0.25 along z; the base plane through c is y = 0. Cross-section:
  // the triangle (0, 0.25), (-0.25, 0), (0.25, 0), area 0.0625; extrusion over z in [0, 0.3]:
  // volume 0.01875.
  const double s = 1.0 / std::sqrt(2.0);
  const std::vector<glm::dvec3> p = {{-0.1, 0.15, 0}, {0.1, 0.15, 0.3}, {0, 0, 0.15}};
  const std::vector<glm::dvec3> n = {{-s, s, 0}, {s, s, 0}, {0, -1, 0}};
  Result<Primitive> roof = construct(Construction::kRoofPrism, p, n);
  ASSERT_TRUE(roof.ok()) << roof.error().message;
  EXPECT_EQ(roof->type, PrimitiveType::kTriangularPrism);
  EXPECT_NEAR(implicit::volume(*roof), 0.0625 * 0.3, 1e-12);
  EXPECT_TRUE(implicit::contains(*roof, {0, 0.2, 0.1}));
  EXPECT_FALSE(implicit::contains(*roof, {0.1, 0.2, 0.1}));  // above the right roof plane
  EXPECT_NEAR(implicit::signedDistance(*roof, {0, 0.25, 0.15}), 0.0, 1e-12);  // on the ridge
}

TEST(Candidates, CylinderAfterSchnabel) {
  // Points on the cylinder of radius 0.1 about the vertical line through (0.3, 0.2) with their
  // radial normals; heights 0, 0.1 and 0.25: axis z, radius 0.1, height 0.25.
  const glm::dvec3 c(0.3, 0.2, 0.0);
  const std::vector<glm::dvec3> p = {c + glm::dvec3(0.1, 0, 0), c + glm::dvec3(0, 0.1, 0.1),
                                     c + glm::dvec3(-0.1, 0, 0.25)};
  const std::vector<glm::dvec3> n = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  Result<Primitive> cyl = construct(Construction::kCylinder, p, n);
  ASSERT_TRUE(cyl.ok()) << cyl.error().message;
  EXPECT_EQ(cyl->type, PrimitiveType::kCylinder);
  EXPECT_NEAR(cyl->radiusBottom(), 0.1, 1e-12);
  EXPECT_NEAR(cyl->halfHeight(), 0.125, 1e-12);
  EXPECT_NEAR(std::abs(cyl->frame.axes[2].z), 1.0, 1e-12);
  EXPECT_NEAR(glm::length(cyl->frame.origin - glm::dvec3(0.3, 0.2, 0.125)), 0.0, 1e-12);
}

TEST(Candidates, CylinderRejectsDisagreeingRadii) {
  // The normal lines meet at (0, 0) but the points are 0.1 and 0.2 from it: not one cylinder.
  const std::vector<glm::dvec3> p = {{0.1, 0, 0}, {0, 0.2, 0.1}, {0, 0, 0.2}};
  const std::vector<glm::dvec3> n = {{1, 0, 0}, {0, 1, 0}, {1, 0, 0}};
  EXPECT_FALSE(construct(Construction::kCylinder, p, n).ok());
}

TEST(Candidates, TruncatedConeAfterSchnabel) {
  // Cone with apex at (0, 0, -0.1), axis +z, half angle 30 degrees. A surface point at slant
  // distance t along azimuth phi is apex + t (sin 30 r(phi) + cos 30 z); its outward normal is
  // cos 30 r(phi) - sin 30 z. Draws at slant distances 0.2, 0.3, 0.4, 0.25, 0.5: the truncation
  // spans axial heights t cos 30 from 0.2 cos 30 to 0.5 cos 30, radii t sin 30: 0.1 and 0.25.
  const double th = 30.0 * kPi / 180.0;
  const glm::dvec3 apex(0, 0, -0.1);
  auto point = [&](double t, double phi) {
    const glm::dvec3 r(std::cos(phi), std::sin(phi), 0);
    return apex + t * (std::sin(th) * r + std::cos(th) * glm::dvec3(0, 0, 1));
  };
  auto normal = [&](double phi) {
    const glm::dvec3 r(std::cos(phi), std::sin(phi), 0);
    return std::cos(th) * r - std::sin(th) * glm::dvec3(0, 0, 1);
  };
  const std::vector<glm::dvec3> p = {point(0.2, 0.0), point(0.3, 2.0), point(0.4, 4.0),
                                     point(0.25, 1.0), point(0.5, 5.0)};
  const std::vector<glm::dvec3> n = {normal(0.0), normal(2.0), normal(4.0), normal(1.0),
                                     normal(5.0)};
  Result<Primitive> cone = construct(Construction::kTruncatedCone, p, n);
  ASSERT_TRUE(cone.ok()) << cone.error().message;
  EXPECT_EQ(cone->type, PrimitiveType::kTruncatedCone);
  EXPECT_NEAR(cone->radiusBottom(), 0.1, 1e-9);
  EXPECT_NEAR(cone->radiusTop(), 0.25, 1e-9);
  EXPECT_NEAR(cone->halfHeight(), 0.15 * std::cos(th), 1e-9);
  for (const glm::dvec3& q : p)
    EXPECT_NEAR(implicit::signedDistance(*cone, q), 0.0, 1e-9);
}

TEST(Candidates, DegenerateDrawsAreRejected) {
  const std::vector<glm::dvec3> n(5, glm::dvec3(0, 0, 1));
  // A height of 0.001 is under 1% of the diagonal.
  EXPECT_FALSE(
      construct(Construction::kPaperBox,
                std::vector<glm::dvec3>{{0, 0, 0}, {0, 0, 0.001}, {0.2, 0, 0}, {0, 0.2, 0}}, n)
          .ok());
  // Parallel normals give no axis.
  EXPECT_FALSE(construct(Construction::kCylinder,
                         std::vector<glm::dvec3>{{0.1, 0, 0}, {0, 0.1, 0.1}, {0, 0, 0.2}}, n)
                   .ok());
  EXPECT_FALSE(
      construct(Construction::kOrientedBox,
                std::vector<glm::dvec3>{{0, 0, 0}, {0.1, 0.1, 0.1}, {0.2, 0, 0}, {0, 0.2, 0}}, n)
          .ok());
  // Too few points.
  EXPECT_FALSE(construct(Construction::kTruncatedCone, std::vector<glm::dvec3>{{0, 0, 0}}, n).ok());
}

TEST(AliasTableTest, FrequenciesFollowTheWeights) {
  // Weights 0, 1, 2, 3, 4 (sum 10): 200,000 draws give frequencies within 1% absolute of
  // 0, 0.1, 0.2, 0.3, 0.4 (the standard deviation of each is at most sqrt(0.25 / 200000) =
  // 0.0011), and the zero-weight index is never drawn.
  const std::vector<double> w = {0, 1, 2, 3, 4};
  Result<AliasTable> t = AliasTable::build(w);
  ASSERT_TRUE(t.ok());
  Rng rng(7);
  std::vector<int> count(w.size(), 0);
  const int draws = 200000;
  for (int i = 0; i < draws; ++i)
    ++count[t->draw(rng)];
  EXPECT_EQ(count[0], 0);
  for (std::size_t i = 1; i < w.size(); ++i) {
    EXPECT_NEAR(count[i] / static_cast<double>(draws), w[i] / 10.0, 0.01) << i;
  }
  EXPECT_FALSE(AliasTable::build(std::vector<double>{}).ok());
  EXPECT_FALSE(AliasTable::build(std::vector<double>{0, 0}).ok());
  EXPECT_FALSE(AliasTable::build(std::vector<double>{1, -1}).ok());
  EXPECT_FALSE(AliasTable::build(std::vector<double>{1, NAN}).ok());
}

// Points with normals on the six faces of the box [-0.3, 0.3] x [-0.2, 0.2] x [-0.1, 0.1], on a
// regular grid per face.
void boxPoints(std::vector<glm::dvec3>& p, std::vector<glm::dvec3>& n) {
  const glm::dvec3 h(0.3, 0.2, 0.1);
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = -1; side <= 1; side += 2) {
      for (int i = 0; i < 10; ++i) {
        for (int j = 0; j < 10; ++j) {
          glm::dvec3 q(0.0), nn(0.0);
          q[axis] = side * h[axis];
          q[(axis + 1) % 3] = h[(axis + 1) % 3] * (-0.9 + 0.2 * i);
          q[(axis + 2) % 3] = h[(axis + 2) % 3] * (-0.9 + 0.2 * j);
          nn[axis] = side;
          p.push_back(q);
          n.push_back(nn);
        }
      }
    }
  }
}

TEST(CandidatePool, SharesValidityAndDeterminism) {
  std::vector<glm::dvec3> p, n;
  boxPoints(p, n);
  Result<AliasTable> t = AliasTable::build(std::vector<double>(p.size(), 1.0));
  ASSERT_TRUE(t.ok());
  PoolOptions o;
  o.pool_size = 3000;
  Rng a(5), b(5);
  Result<std::vector<Candidate>> pa = generatePool(p, n, *t, o, a);
  Result<std::vector<Candidate>> pb = generatePool(p, n, *t, o, b);
  ASSERT_TRUE(pa.ok() && pb.ok());
  ASSERT_EQ(pa->size(), pb->size());
  // Every slot is tried; most constructions succeed on a box (normals on 3 axes).
  EXPECT_GT(pa->size(), 1500u);
  EXPECT_LE(pa->size(), 3000u);
  int per[kConstructionCount] = {};
  for (std::size_t i = 0; i < pa->size(); ++i) {
    const Candidate& c = (*pa)[i];
    EXPECT_TRUE(implicit::validatePrimitive(c.primitive).ok());
    ++per[static_cast<int>(c.construction)];
    EXPECT_EQ(c.construction, (*pb)[i].construction);
    EXPECT_EQ(c.primitive.params, (*pb)[i].primitive.params);
  }
  // Oriented boxes from face normals always find a box with faces on drawn points; the roof prism
  // needs non-parallel normals on opposite sides of a ridge, which this box also has.
  EXPECT_GT(per[static_cast<int>(Construction::kOrientedBox)], 0);
  EXPECT_GT(per[static_cast<int>(Construction::kPaperBox)], 0);
  // Disabling a construction removes it.
  PoolOptions only_boxes = o;
  for (double& s : only_boxes.shares)
    s = 0.0;
  only_boxes.shares[static_cast<int>(Construction::kOrientedBox)] = 1.0;
  Rng c(5);
  Result<std::vector<Candidate>> pc = generatePool(p, n, *t, only_boxes, c);
  ASSERT_TRUE(pc.ok());
  for (const Candidate& x : *pc)
    EXPECT_EQ(x.construction, Construction::kOrientedBox);
}

TEST(CandidatePool, OptionsAreValidated) {
  PoolOptions o;
  o.pool_size = 0;
  EXPECT_FALSE(validatePoolOptions(o).ok());
  o = PoolOptions{};
  for (double& s : o.shares)
    s = 0.0;
  EXPECT_FALSE(validatePoolOptions(o).ok());
  o = PoolOptions{};
  o.min_extent = 2.0;
  EXPECT_FALSE(validatePoolOptions(o).ok());
  EXPECT_TRUE(validatePoolOptions(PoolOptions{}).ok());
}

}  // namespace
}  // namespace coab::abstraction
