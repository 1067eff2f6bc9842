// Global reflective symmetry planes (abstraction/symmetry.h): hand-made shapes with known
// symmetries, an asymmetric one, and the four chairs of scenes/default.
//
// Measured on the chairs (20,000 samples, seeds 1-4, each chair also turned by yaw/tilt
// (30, 0), (37, 10), (60, -20) degrees; Release build on the shared 2-core development machine):
//   chair              symmetric?  plane found (frame)       error of the plane's normal
//   bs0_chair2         yes         x = 0, score 1.0000       0.0019 mean, 0.0037 max degrees
//   bsby_chair3        yes         x = 0, score 1.0000       0.0043 mean, 0.0056 max
//   bsby_plaidChair    yes (*)     x = 0, score 1.0000       0.053 (its best plane is ~0.06 off x)
//   scopia_chair4      yes         x = 0, score 1.0000       0.0008 mean, 0.0012 max
// (*) its vertices do not mirror onto vertices (up to 1.9% of the diagonal apart: the two sides
// are tessellated differently), but its surface mirrors onto itself to within 1%.
// Each chair has exactly one symmetry plane: a chair's left and right sides mirror, its front and
// back (and top and bottom) do not; the other candidates score 0.08-0.55. Without the ICP
// refinement the plane of a turned chair is the raw principal axis, off by 0.1-0.3 degrees
// (0.73 at worst). findSymmetryPlanes takes 30-80 ms for 20,000 points (depending on the load of
// the machine; sampling them takes 0.26 ms).
#include "coab/abstraction/symmetry.h"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "coab/mesh/mesh_io.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::abstraction {
namespace {

double angleDegrees(const glm::dvec3& a, const glm::dvec3& b) {
  const double c = std::abs(glm::dot(glm::normalize(a), glm::normalize(b)));
  return std::acos(std::min(1.0, c)) * 180.0 / std::numbers::pi;
}

// Appends the closed surface of the axis-aligned box [lo, hi] (12 triangles).
void addBox(mesh::RawMesh* raw, const glm::vec3& lo, const glm::vec3& hi) {
  const auto base = static_cast<unsigned>(raw->positions.size());
  for (int i = 0; i < 8; ++i) {
    raw->positions.emplace_back((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y,
                                (i & 4) ? hi.z : lo.z);
  }
  const unsigned quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                                {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (const auto& q : quads) {
    raw->triangles.push_back({base + q[0], base + q[1], base + q[2]});
    raw->triangles.push_back({base + q[0], base + q[2], base + q[3]});
  }
}

// Samples of a mesh in its normalized frame.
PointSet samplesOf(const mesh::TriangleMesh& m, int count = 20000, std::uint64_t seed = 1) {
  Result<implicit::ModelTransform> t = normalizingTransform(m.bbox);
  EXPECT_TRUE(t.ok());
  Result<PointSet> s = sampleSurface(m, t.ok() ? *t : implicit::ModelTransform{}, count, seed);
  EXPECT_TRUE(s.ok());
  return s.ok() ? std::move(s).value() : PointSet{};
}

mesh::TriangleMesh build(mesh::RawMesh raw) {
  Result<mesh::TriangleMesh> m = mesh::buildTriangleMesh(std::move(raw));
  EXPECT_TRUE(m.ok());
  return m.ok() ? std::move(m).value() : mesh::TriangleMesh{};
}

// An L (a vertical bar and half of the bottom) mirrored at x = 0.6 into a U: bars [0, 0.2] and
// [1, 1.2] in x, 1 high, joined by a bottom [0.2, 1] x [0, 0.2]; extruded over z in [0, 0.3].
// Its box is [0, 1.2] x [0, 1] x [0, 0.3], centre (0.6, 0.5, 0.15): in the normalized frame the
// U is symmetric under x -> -x (the mirror that made it) and z -> -z (the extrusion), and not
// under y -> -y (the bottom is at one end).
mesh::TriangleMesh uShape() {
  mesh::RawMesh raw;
  addBox(&raw, {0.0f, 0.0f, 0.0f}, {0.2f, 1.0f, 0.3f});
  addBox(&raw, {0.2f, 0.0f, 0.0f}, {1.0f, 0.2f, 0.3f});
  addBox(&raw, {1.0f, 0.0f, 0.0f}, {1.2f, 1.0f, 0.3f});
  return build(std::move(raw));
}

// Three bars of different lengths (1, 0.6, 0.35) along x, y and z from one corner: a mirror would
// have to map a bar onto a bar of the same length, and there is none, so no plane is a symmetry.
mesh::TriangleMesh tripod() {
  mesh::RawMesh raw;
  addBox(&raw, {0.0f, 0.0f, 0.0f}, {1.0f, 0.1f, 0.1f});
  addBox(&raw, {0.0f, 0.1f, 0.0f}, {0.1f, 0.6f, 0.1f});
  addBox(&raw, {0.0f, 0.0f, 0.1f}, {0.1f, 0.1f, 0.35f});
  return build(std::move(raw));
}

TEST(Symmetry, MirroredLShapeHasItsMirrorPlane) {
  const PointSet m = samplesOf(uShape());
  const std::vector<SymmetryPlane> planes = findSymmetryPlanes(m);
  ASSERT_EQ(planes.size(), 2u);
  // Both true symmetries map the surface exactly onto itself, so every mirrored sample lies on the
  // surface; it misses only where M's disks leave a gap (probability about exp(-4 n pi tol^2 / A)
  // = exp(-20) for the U's area A = 1.25 in the frame).
  bool found_x = false, found_z = false;
  for (const SymmetryPlane& p : planes) {
    EXPECT_GE(p.score, 0.999);
    EXPECT_NEAR(p.plane.offset, 0.0, 1e-4);  // both planes pass through the box centre
    found_x |= angleDegrees(p.plane.normal, {1, 0, 0}) < 0.01;
    found_z |= angleDegrees(p.plane.normal, {0, 0, 1}) < 0.01;
  }
  EXPECT_TRUE(found_x);
  EXPECT_TRUE(found_z);
  EXPECT_LT(symmetryScore(m, implicit::MirrorPlane{{0, 1, 0}, 0.0}, 0.01), 0.9);
  EXPECT_GE(symmetryScore(m, implicit::MirrorPlane{{1, 0, 0}, 0.0}, 0.01), 0.999);
  // A non-unit normal is normalized: (2, 0, 0) . x = 0 is the same plane.
  EXPECT_EQ(symmetryScore(m, implicit::MirrorPlane{{2, 0, 0}, 0.0}, 0.01),
            symmetryScore(m, implicit::MirrorPlane{{1, 0, 0}, 0.0}, 0.01));
}

TEST(Symmetry, AsymmetricShapeHasNone) {
  const PointSet m = samplesOf(tripod());
  EXPECT_TRUE(findSymmetryPlanes(m).empty());
  // Even the best candidate stays well under 0.9 (only the parts near a plane mirror onto M).
  SymmetryOptions all;
  all.min_score = 0.0;
  const std::vector<SymmetryPlane> candidates = findSymmetryPlanes(m, all);
  ASSERT_FALSE(candidates.empty());
  EXPECT_LT(candidates.front().score, 0.8);
  for (std::size_t i = 1; i < candidates.size(); ++i) {
    EXPECT_LE(candidates[i].score, candidates[i - 1].score);  // best first
  }
}

TEST(Symmetry, DisksCloseTheGapsBetweenSamples) {
  // Without normals each point stands only for itself, and a mirrored sample counts only when a
  // sample lies within 1%: for n = 8,000 points on the U (area 1.25 in the frame) a point of the
  // surface has none with probability about exp(-n pi tol^2 / A) = exp(-2.0) = 0.13 (stratified
  // sampling does a little better: 0.10 measured), so the exact symmetries score about 0.9 --
  // on the edge of min_score. With normals (disks of radius tol) the gaps close: over 0.999.
  PointSet m = samplesOf(uShape(), 8000, 3);
  const implicit::MirrorPlane x_plane{{1, 0, 0}, 0.0};
  EXPECT_GE(symmetryScore(m, x_plane, 0.01), 0.999);
  const std::vector<SymmetryPlane> with = findSymmetryPlanes(m);
  ASSERT_EQ(with.size(), 2u);
  PointSet bare = m;
  bare.normals.clear();
  const double bare_score = symmetryScore(bare, x_plane, 0.01);
  EXPECT_GT(bare_score, 0.8);
  EXPECT_LT(bare_score, 0.95);
}

TEST(Symmetry, WorksWithoutNormalsAndIsDeterministic) {
  // Without normals the raw candidates are used (no ICP): the U's planes are exact frame planes
  // (through the sample's centroid) and, at n = 20,000, score about 1 - exp(-5) = 0.993 (0.996
  // measured). The same input gives the same planes, bit for bit.
  PointSet m = samplesOf(uShape(), 20000, 3);
  const std::vector<SymmetryPlane> a = findSymmetryPlanes(m);
  const std::vector<SymmetryPlane> b = findSymmetryPlanes(m);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].plane.normal, b[i].plane.normal);
    EXPECT_EQ(a[i].plane.offset, b[i].plane.offset);
    EXPECT_EQ(a[i].score, b[i].score);
    EXPECT_EQ(a[i].mean_distance, b[i].mean_distance);
  }
  m.normals.clear();
  const std::vector<SymmetryPlane> raw = findSymmetryPlanes(m);
  ASSERT_EQ(raw.size(), 2u);
  for (const SymmetryPlane& p : raw) {
    EXPECT_TRUE(p.plane.normal == glm::dvec3(1, 0, 0) || p.plane.normal == glm::dvec3(0, 0, 1));
    EXPECT_GT(p.score, 0.99);
    EXPECT_NEAR(p.plane.offset, 0.0, 2e-3);
  }
}

TEST(Symmetry, RejectsInvalidInput) {
  PointSet m = samplesOf(uShape(), 2000);
  SymmetryOptions bad;
  bad.tolerance = 0.0;
  EXPECT_TRUE(findSymmetryPlanes(m, bad).empty());
  bad = {};
  bad.min_score = 1.5;
  EXPECT_TRUE(findSymmetryPlanes(m, bad).empty());
  EXPECT_EQ(symmetryScore(m, implicit::MirrorPlane{{0, 0, 0}, 0.0}, 0.01), 0.0);
  EXPECT_EQ(symmetryScore(m, implicit::MirrorPlane{{1, 0, 0}, 0.0}, -1.0), 0.0);
  PointSet mismatched = m;
  mismatched.weights.pop_back();
  EXPECT_TRUE(findSymmetryPlanes(mismatched).empty());
  PointSet zero = m;
  for (double& w : zero.weights)
    w = 0.0;
  EXPECT_TRUE(findSymmetryPlanes(zero).empty());
  PointSet nan = m;
  nan.positions[5].y = std::nan("");
  EXPECT_TRUE(findSymmetryPlanes(nan).empty());
  EXPECT_TRUE(findSymmetryPlanes(PointSet{}).empty());
}

mesh::TriangleMesh loadChair(const std::string& name) {
  const std::filesystem::path path = std::filesystem::path(COAB_SCENES_DIR) / "default" / name;
  Result<mesh::LoadedMesh> loaded = mesh::loadMesh(path);
  EXPECT_TRUE(loaded.ok()) << (loaded.ok() ? "" : loaded.error().message);
  return loaded.ok() ? std::move(loaded).value().mesh : mesh::TriangleMesh{};
}

TEST(Symmetry, DefaultChairsAreLeftRightSymmetric) {
  // See the table at the top: each of the four chairs has exactly one symmetry plane, x = 0 in
  // its frame (the chairs are modelled facing z with the seat's left-right axis along x).
  for (const char* name :
       {"bs0_chair2.obj", "bsby_chair3.obj", "bsby_plaidChair.obj", "scopia_chair4.obj"}) {
    const PointSet m = samplesOf(loadChair(name));
    const std::vector<SymmetryPlane> planes = findSymmetryPlanes(m);
    ASSERT_EQ(planes.size(), 1u) << name;
    EXPECT_LT(angleDegrees(planes[0].plane.normal, {1, 0, 0}), 0.1) << name;
    EXPECT_NEAR(planes[0].plane.offset, 0.0, 2e-3) << name;
    EXPECT_GE(planes[0].score, 0.999) << name;
  }
}

TEST(Symmetry, RefinementFindsTheExactPlaneOfATurnedChair) {
  // bs0_chair2 turned by yaw 37 and tilt 10 degrees: no frame axis is near its plane, and the
  // principal axis of this sample is 0.28 degrees off (measured); the refined plane is within
  // 0.0037 degrees of the turned x axis (the chair mirrors onto itself to 3e-4 of its diagonal).
  const mesh::TriangleMesh chair = loadChair("bs0_chair2.obj");
  const double yaw = 37.0 * std::numbers::pi / 180.0, tilt = 10.0 * std::numbers::pi / 180.0;
  auto turn = [&](const glm::dvec3& p) {
    const glm::dvec3 q(std::cos(yaw) * p.x + std::sin(yaw) * p.z, p.y,
                       -std::sin(yaw) * p.x + std::cos(yaw) * p.z);
    return glm::dvec3(std::cos(tilt) * q.x - std::sin(tilt) * q.y,
                      std::sin(tilt) * q.x + std::cos(tilt) * q.y, q.z);
  };
  mesh::RawMesh raw;
  raw.triangles = chair.triangles;
  for (const glm::vec3& p : chair.positions)
    raw.positions.push_back(glm::vec3(turn(p)));
  const PointSet m = samplesOf(build(std::move(raw)));
  const std::vector<SymmetryPlane> planes = findSymmetryPlanes(m);
  ASSERT_EQ(planes.size(), 1u);
  EXPECT_LT(angleDegrees(planes[0].plane.normal, turn({1, 0, 0})), 0.01);
  EXPECT_GE(planes[0].score, 0.999);
}

}  // namespace
}  // namespace coab::abstraction
