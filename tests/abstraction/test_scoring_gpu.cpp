// Tests of the GPU candidate scorer (compute_shaders/scoring.comp) against its specification, the
// CPU scorer (coab/abstraction/scoring.h): random pools of the four primitive types, adversarial
// cases (points exactly on faces, edges and corners, cone apexes, tiny and huge primitives, zero
// impacts, pools split over several dispatches and batches) and small real meshes. Every test runs
// with Vulkan validation on and fails on any validation message (gpu/gpu_test_support.h).
//
// Agreement (scoring.h): each GPU score lies in the CPU's [score_lo, score_hi] widened by 1e-4
// relative (plus 1e-9 absolute for scores that are zero up to rounding), the alpha sums agree to
// 1e-4, and both pick the same best candidate unless the two best are within that tolerance.
// Failures list the first mismatches with both sides' values, then the count.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "abstraction/scoring_test_support.h"
#include "coab/abstraction/scoring.h"
#include "coab/core/random.h"
#include "coab/mesh/mesh_io.h"
#include "gpu/gpu_test_support.h"

namespace coab::abstraction {
namespace {

using gpu::testing::GpuTest;
using implicit::Frame;
using implicit::Primitive;
using testing::chairBoxes;
using testing::pointsOnBoxes;
using testing::randomPool;
using testing::randomPrimitive;

constexpr double kRelative = 1e-4;
constexpr double kAbsolute = 1e-9;

class ScoringGpu : public GpuTest {
 protected:
  std::unique_ptr<CandidateScorer> makeGpu(const ScoringOptions& o = {},
                                           const GpuScorerLimits& limits = {}) {
    auto s = createGpuScorer(context(), o, limits);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
    return s.ok() ? std::move(s).value() : nullptr;
  }

  // Scores `pool` on both backends and checks the agreement; returns the GPU scores.
  std::vector<CandidateScore> compare(const ScoringPoints& points,
                                      const std::vector<Primitive>& pool, const std::string& what,
                                      const ScoringOptions& o = {},
                                      const GpuScorerLimits& limits = {}) {
    std::vector<CandidateScore> cpu(pool.size()), gpu(pool.size());
    auto c = createCpuScorer(o);
    EXPECT_TRUE(c.ok());
    auto g = makeGpu(o, limits);
    if (!c.ok() || g == nullptr) return gpu;
    Status s = (*c)->setPoints(points);
    EXPECT_TRUE(s.ok()) << s.error().message;
    s = (*c)->score(pool, cpu);
    EXPECT_TRUE(s.ok()) << s.error().message;
    s = g->setPoints(points);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
    if (!s.ok()) return gpu;
    s = g->score(pool, gpu);
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
    if (!s.ok()) return gpu;
    EXPECT_STREQ(g->backendName(), "gpu");

    int mismatches = 0;
    std::string report;
    for (std::size_t i = 0; i < pool.size(); ++i) {
      const CandidateScore& a = cpu[i];
      const CandidateScore& b = gpu[i];
      const double lo = std::min(a.score_lo, a.score), hi = std::max(a.score_hi, a.score);
      const bool score_ok = b.score >= lo * (1.0 - kRelative) - kAbsolute &&
                            b.score <= hi * (1.0 + kRelative) + kAbsolute;
      const bool alpha_ok =
          std::fabs(b.alpha_sum - a.alpha_sum) <= kRelative * a.alpha_sum + kAbsolute;
      if (score_ok && alpha_ok) continue;
      if (++mismatches <= 8) {
        char line[400];
        std::snprintf(line, sizeof line,
                      "  candidate %zu (%s): cpu score %.9g [%.9g, %.9g] coverage %.9g alpha "
                      "%.9g; gpu score %.9g coverage %.9g alpha %.9g\n",
                      i, std::string(implicit::primitiveTypeName(pool[i].type)).c_str(), a.score,
                      a.score_lo, a.score_hi, a.coverage, a.alpha_sum, b.score, b.coverage,
                      b.alpha_sum);
        report += line;
      }
    }
    EXPECT_EQ(mismatches, 0) << what << ": " << mismatches << " of " << pool.size()
                             << " candidates disagree; the first:\n"
                             << report;
    const int bc = bestCandidate(cpu), bg = bestCandidate(gpu);
    if (bc >= 0 && bc != bg) {
      // Only a near tie may differ: the GPU's pick must be within tolerance of the CPU's best.
      const CandidateScore& best = cpu[static_cast<std::size_t>(bc)];
      const CandidateScore& other = cpu[static_cast<std::size_t>(bg)];
      EXPECT_GE(std::max(other.score_hi, other.score) * (1.0 + 2 * kRelative) + 2 * kAbsolute,
                std::min(best.score_lo, best.score))
          << what << ": best candidate cpu " << bc << " (" << best.score << "), gpu " << bg
          << " (cpu score " << other.score << ")";
    }
    return gpu;
  }
};

TEST_F(ScoringGpu, MatchesTheCpuOnRandomPools) {
  // Chair-like points with two radii (0.05 and 0.05 x the part's diagonal) against pools of all
  // four types, at three size ranges.
  Rng rng(21);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 4000, 0.05, rng);
  compare(pts, randomPool(pts, 400, 0.02, 0.4, rng), "sizes 0.02-0.4");
  compare(pts, randomPool(pts, 120, 0.005, 0.05, rng), "sizes 0.005-0.05");
  ScoringOptions o;
  o.area_exponent = 1.0;
  o.coverage_samples = 300;
  compare(pts, randomPool(pts, 120, 0.05, 0.5, rng), "k = 1, 300 samples", o);
}

TEST_F(ScoringGpu, PointsExactlyOnFacesEdgesAndCorners) {
  // Points on a lattice over the surface of the box [-0.3, 0.3] x [-0.25, 0.25] x [-0.2, 0.2]
  // (faces, edges and corners included), scored against that very box, copies moved by tiny
  // amounts, and boxes sharing one face: d_i = 0 exactly for many points, and samples that
  // coincide with points.
  const glm::dvec3 h(0.3, 0.25, 0.2);
  ScoringPoints pts;
  const int n = 8;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      for (int k = 0; k <= n; ++k) {
        if (i != 0 && i != n && j != 0 && j != n && k != 0 && k != n) continue;
        pts.positions.push_back(
            {h.x * (2.0 * i / n - 1.0), h.y * (2.0 * j / n - 1.0), h.z * (2.0 * k / n - 1.0)});
        pts.radius.push_back((i + j + k) % 3 == 0 ? 0.05 : 0.03);
        pts.impact.push_back(1.0 + 0.1 * ((i * 7 + j * 3 + k) % 5));
      }
    }
  }
  std::vector<Primitive> pool;
  pool.push_back(Primitive::box(Frame{}, h));
  for (double eps : {1e-7, 1e-5, 1e-3, -1e-5}) {
    pool.push_back(Primitive::box(Frame{}, h + eps));
    Frame f;
    f.origin = {eps, -eps, 0.5 * eps};
    pool.push_back(Primitive::box(f, h));
  }
  Frame side;
  side.origin = {h.x + 0.1, 0.0, 0.0};
  pool.push_back(Primitive::box(side, {0.1, h.y, h.z}));  // shares the +x face
  // A cylinder through the four +z corners' ring and a prism on the -y face.
  Frame top;
  top.origin = {0.0, 0.0, h.z};
  pool.push_back(Primitive::cylinder(top, glm::length(glm::dvec2(h.x, h.y)), 0.05));
  Frame bottom;
  bottom.origin = {0.0, -h.y, 0.0};
  bottom.axes = glm::dmat3(glm::dvec3(1, 0, 0), glm::dvec3(0, 0, 1), glm::dvec3(0, -1, 0));
  pool.push_back(
      Primitive::triangularPrism(bottom, {glm::dvec2{-h.x, -h.z}, {h.x, -h.z}, {0, h.z}}, 0.05));
  compare(pts, pool, "lattice on a box");
}

TEST_F(ScoringGpu, ConeApexesAndAxes) {
  // Points at cone apexes, along the axes and on the rims; cones (one zero radius) whose apex or
  // rim passes through them, cylinders along the same axes.
  Rng rng(5);
  ScoringPoints pts;
  std::vector<Primitive> pool;
  for (int c = 0; c < 12; ++c) {
    const Frame f = testing::randomFrame(
        {rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)}, rng);
    const double r = rng.uniform(0.05, 0.2), hz = rng.uniform(0.05, 0.2);
    const Primitive cone = Primitive::truncatedCone(f, r, 0.0, hz);
    pool.push_back(cone);
    pool.push_back(Primitive::truncatedCone(f, 0.0, r, hz));
    pool.push_back(Primitive::truncatedCone(f, r, 0.5 * r, hz));
    pool.push_back(Primitive::cylinder(f, r, hz));
    for (int k = 0; k <= 10; ++k) {
      // Apex, axis points and rim points.
      pts.positions.push_back(f.toWorld({0.0, 0.0, hz - 0.2 * hz * k}));
      const double phi = 0.6 * k;
      pts.positions.push_back(f.toWorld({r * std::cos(phi), r * std::sin(phi), -hz}));
      for (int e = 0; e < 2; ++e) {
        pts.radius.push_back(e == 0 ? 0.04 : 0.02);
        pts.impact.push_back(rng.uniform(0.1, 1.0));
      }
    }
  }
  compare(pts, pool, "cone apexes");
}

TEST_F(ScoringGpu, TinyAndHugePrimitives) {
  // Half sizes 1e-5 to 1e-3 (samples far closer together than the radii) and 2 to 50 (most
  // samples far outside the point cloud and its grid).
  Rng rng(8);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 2000, 0.05, rng);
  std::vector<Primitive> pool = randomPool(pts, 80, 1e-5, 1e-3, rng);
  const std::vector<Primitive> huge = randomPool(pts, 40, 2.0, 50.0, rng);
  pool.insert(pool.end(), huge.begin(), huge.end());
  compare(pts, pool, "tiny and huge");
}

TEST_F(ScoringGpu, ZeroImpactsScoreZero) {
  Rng rng(4);
  ScoringPoints pts = pointsOnBoxes(chairBoxes(), 1000, 0.05, rng);
  for (double& w : pts.impact)
    w = 0.0;
  const std::vector<CandidateScore> gpu =
      compare(pts, randomPool(pts, 60, 0.05, 0.3, rng), "zero impacts");
  for (const CandidateScore& s : gpu) {
    EXPECT_EQ(s.score, 0.0);
    EXPECT_EQ(s.alpha_sum, 0.0);
  }
}

TEST_F(ScoringGpu, PoolsSplitOverDispatchesAndBatchesGiveTheSameBits) {
  // 7 workgroups per dispatch and 30 candidates per batch: each candidate is still one workgroup
  // running the same code on the same data, so the scores are the same bits as in one dispatch.
  Rng rng(31);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 1500, 0.05, rng);
  const std::vector<Primitive> pool = randomPool(pts, 100, 0.02, 0.3, rng);
  GpuScorerLimits small;
  small.max_groups_per_dispatch = 7;
  small.max_candidates_per_batch = 30;
  const std::vector<CandidateScore> split = compare(pts, pool, "split pool", {}, small);
  auto whole = makeGpu();
  ASSERT_NE(whole, nullptr);
  ASSERT_TRUE(whole->setPoints(pts).ok());
  std::vector<CandidateScore> one(pool.size());
  ASSERT_TRUE(whole->score(pool, one).ok());
  for (std::size_t i = 0; i < pool.size(); ++i) {
    EXPECT_EQ(split[i].score, one[i].score) << "candidate " << i;
    EXPECT_EQ(split[i].alpha_sum, one[i].alpha_sum) << "candidate " << i;
  }
  // Scoring again gives the same bits (reused buffers, no state carried over).
  std::vector<CandidateScore> again(pool.size());
  ASSERT_TRUE(whole->score(pool, again).ok());
  for (std::size_t i = 0; i < pool.size(); ++i)
    EXPECT_EQ(again[i].score, one[i].score);
}

// Points on a real mesh: its vertices and area-uniform samples on its triangles, in a frame whose
// bounding box is centred with diagonal 1.
ScoringPoints meshPoints(const mesh::TriangleMesh& m, int samples, Rng& rng) {
  const glm::dvec3 c = m.bbox.center();
  const double scale = 1.0 / m.bbox.diagonal();
  auto frame = [&](const glm::vec3& p) { return (glm::dvec3(p) - c) * scale; };
  ScoringPoints pts;
  for (const glm::vec3& p : m.positions)
    pts.positions.push_back(frame(p));
  std::vector<double> cumulative;
  double total = 0.0;
  for (const glm::uvec3& t : m.triangles) {
    const glm::dvec3 a = frame(m.positions[t.x]), b = frame(m.positions[t.y]),
                     cc = frame(m.positions[t.z]);
    total += 0.5 * glm::length(glm::cross(b - a, cc - a));
    cumulative.push_back(total);
  }
  for (int i = 0; i < samples; ++i) {
    const double pick = rng.uniform() * total;
    const std::size_t t = static_cast<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    const glm::uvec3 tri = m.triangles[std::min(t, m.triangles.size() - 1)];
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const glm::dvec3 a = frame(m.positions[tri.x]);
    pts.positions.push_back(a + u * (frame(m.positions[tri.y]) - a) +
                            v * (frame(m.positions[tri.z]) - a));
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts.radius.push_back(i % 3 == 0 ? 0.05 : 0.02);
    pts.impact.push_back(1.0 / static_cast<double>(pts.size()));
  }
  return pts;
}

TEST_F(ScoringGpu, MatchesTheCpuOnRealMeshes) {
  // The test collection's cube and square pyramid: vertices (corners, exactly on the faces of
  // the fitted box) and samples on the triangles; random candidates at the points and the
  // boxes, prisms and cones that fit them.
  const std::filesystem::path data(COAB_TEST_DATA_DIR);
  for (const char* file : {"good/obj/cube_quads.obj", "good/cli/square_pyramid.obj"}) {
    auto loaded = mesh::loadMesh(data / file);
    ASSERT_TRUE(loaded.ok()) << file << ": " << loaded.error().message;
    Rng rng(3);
    const ScoringPoints pts = meshPoints(loaded->mesh, 1500, rng);
    std::vector<Primitive> pool = randomPool(pts, 200, 0.02, 0.5, rng);
    glm::dvec3 lo(1e9), hi(-1e9);
    for (const glm::dvec3& p : pts.positions) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    Frame f;
    f.origin = 0.5 * (lo + hi);
    pool.push_back(Primitive::box(f, 0.5 * (hi - lo)));  // the fitted box
    // The pyramid's frame has y up: a cone around +y with its apex at the top.
    Frame up = f;
    up.axes = glm::dmat3(glm::dvec3(0, 0, 1), glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0));
    const glm::dvec3 half = 0.5 * (hi - lo);
    pool.push_back(Primitive::truncatedCone(up, half.x, 0.0, half.y));
    pool.push_back(Primitive::truncatedCone(up, half.x * std::sqrt(2.0), 0.0, half.y));
    pool.push_back(Primitive::triangularPrism(
        up, {glm::dvec2{-half.z, -half.x}, {half.z, -half.x}, {0.0, half.x}}, half.y));
    compare(pts, pool, file);
  }
}

TEST_F(ScoringGpu, Errors) {
  auto g = makeGpu();
  ASSERT_NE(g, nullptr);
  std::vector<Primitive> pool = {Primitive::box(Frame{}, glm::dvec3(0.1))};
  std::vector<CandidateScore> out(1);
  Status s = g->score(pool, out);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  ScoringPoints bad;
  bad.positions = {{0, 0, 0}};
  bad.radius = {-1.0};
  bad.impact = {1.0};
  s = g->setPoints(bad);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  bad.radius = {0.05};
  ASSERT_TRUE(g->setPoints(bad).ok());
  pool.push_back(Primitive::cylinder(Frame{}, -1.0, 0.1));
  std::vector<CandidateScore> two(2);
  s = g->score(pool, two);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("candidate 1"), std::string::npos) << s.error().message;
  ScoringOptions o;
  o.coverage_samples = 2;
  EXPECT_FALSE(createGpuScorer(context(), o).ok());
}

}  // namespace
}  // namespace coab::abstraction
