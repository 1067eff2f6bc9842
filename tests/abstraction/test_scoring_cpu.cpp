// Tests of the CPU candidate scorer (coab/abstraction/scoring.h; paper eq. 2 and 3): hand-made
// cases with known answers, an independent reference over all points and samples, culling and
// thread-count independence, validation; and the internal pieces it is built from
// (engine/abstraction/src/scoring_index.h): the fast surface samples, distances and exp, the
// coverage grid and the borderline margin.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../../engine/abstraction/src/scoring_index.h"
#include "abstraction/scoring_test_support.h"
#include "coab/abstraction/scoring.h"
#include "coab/core/random.h"
#include "coab/implicit/primitive.h"

namespace coab::abstraction {
namespace {

using implicit::Frame;
using implicit::Primitive;
using testing::chairBoxes;
using testing::pointsOnBoxes;
using testing::randomPool;
using testing::randomPrimitive;
using testing::referenceScore;

const double kInvE = std::exp(-1.0);

ScoringPoints makePoints(std::vector<glm::dvec3> positions, std::vector<double> radius,
                         std::vector<double> impact) {
  ScoringPoints p;
  p.positions = std::move(positions);
  p.radius = std::move(radius);
  p.impact = std::move(impact);
  return p;
}

Primitive cube(double half) {
  return Primitive::box(Frame{}, glm::dvec3(half));
}

CandidateScore scoreOne(const ScoringPoints& points, const Primitive& p, ScoringOptions o = {}) {
  Result<CandidateScore> r = scoreCandidate(points, p, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? *r : CandidateScore{};
}

std::vector<CandidateScore> scoreAll(const ScoringPoints& points,
                                     const std::vector<Primitive>& pool, const ScoringOptions& o) {
  auto scorer = createCpuScorer(o);
  EXPECT_TRUE(scorer.ok());
  std::vector<CandidateScore> out(pool.size());
  if (!scorer.ok()) return out;
  Status s = (*scorer)->setPoints(points);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  s = (*scorer)->score(pool, out);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return out;
}

TEST(ScoringCpu, PointOnABoxFaceHasTheFullAlpha) {
  // d = 0 on the +x face: alpha = exp(0) - exp(-1) = 1 - 1/e, times P = 0.7.
  const ScoringPoints pts = makePoints({{0.2, 0.05, -0.03}}, {0.05}, {0.7});
  const CandidateScore s = scoreOne(pts, cube(0.2));
  EXPECT_NEAR(s.alpha_sum, 0.7 * (1.0 - kInvE), 1e-15);
  EXPECT_DOUBLE_EQ(s.score, std::pow(s.coverage, 3.0) * s.alpha_sum);
}

TEST(ScoringCpu, AlphaDecaysToZeroAtTheRadius) {
  // eq. 3 with R = 0.05 against a cube of half extent 0.2: d = R / 2 outside (alpha =
  // e^-1/4 - e^-1), d = R / 2 inside (the same: d is the unsigned distance), d = R (alpha = 0, up
  // to rounding of d), d = 1.5 R (outside the sphere: 0).
  const Primitive c = cube(0.2);
  auto alpha = [&](const glm::dvec3& x) {
    return scoreOne(makePoints({x}, {0.05}, {1.0}), c).alpha_sum;
  };
  EXPECT_NEAR(alpha({0.225, 0.0, 0.0}), std::exp(-0.25) - kInvE, 1e-14);
  EXPECT_NEAR(alpha({0.0, 0.175, 0.0}), std::exp(-0.25) - kInvE, 1e-14);
  EXPECT_NEAR(alpha({0.0, 0.0, -0.25}), 0.0, 1e-14);
  EXPECT_EQ(alpha({0.275, 0.0, 0.0}), 0.0);
  // A corner point at distance 0.6 R from the corner (outside, in the corner region).
  const double t = 0.6 * 0.05 / std::sqrt(3.0);
  EXPECT_NEAR(alpha({0.2 + t, 0.2 + t, -0.2 - t}), std::exp(-0.36) - kInvE, 1e-14);
}

TEST(ScoringCpu, BoxInsideOneSphereIsFullyCovered) {
  // Every sample of a cube of half extent 0.2 is within 0.2 sqrt(3) < 1 of its centre: coverage
  // is exactly 1, so S = alpha with d = 0.2 (centre to faces).
  const ScoringPoints pts = makePoints({{0.0, 0.0, 0.0}}, {1.0}, {1.0});
  const CandidateScore s = scoreOne(pts, cube(0.2));
  EXPECT_EQ(s.coverage, 1.0);
  EXPECT_NEAR(s.alpha_sum, std::exp(-0.04) - kInvE, 1e-15);
  EXPECT_EQ(s.score, s.alpha_sum);
  EXPECT_EQ(s.score_lo, s.score);
  EXPECT_EQ(s.score_hi, s.score);
}

TEST(ScoringCpu, AreaExponentWeighsTheCoveredFraction) {
  // Cube of half extent 0.1, 64 samples: 12 per face on a 3 x 4 grid (x = 0.1 face: y in
  // {0, +-1/15}, z in {+-0.025, +-0.075}). A sphere at (1.1, 0, 0) with R = 1.015 holds the whole
  // +x face (farthest sample at 1.005) and no other sample (nearest at 1.0299), so
  // A_sp / A_p = 1/6 exactly, and alpha = exp(-(1 / 1.015)^2) - 1/e from d = 1.
  const ScoringPoints pts = makePoints({{1.1, 0.0, 0.0}}, {1.015}, {1.0});
  const double alpha = std::exp(-(1.0 / 1.015) * (1.0 / 1.015)) - kInvE;
  for (double k : {0.0, 1.0, 3.0}) {
    ScoringOptions o;
    o.area_exponent = k;
    const CandidateScore s = scoreOne(pts, cube(0.1), o);
    EXPECT_NEAR(s.coverage, 1.0 / 6.0, 1e-15);
    EXPECT_NEAR(s.alpha_sum, alpha, 1e-15);
    EXPECT_NEAR(s.score, std::pow(1.0 / 6.0, k) * alpha, 1e-15) << "k = " << k;
  }
}

TEST(ScoringCpu, BorderlineSampleGivesBounds) {
  // 8 samples on a cube of half extent 0.1: one at each face centre (6). The sphere at
  // (0.15, 0, 0), R = 0.05, passes through the +x sample (0.1, 0, 0) (|s - x| = R up to
  // rounding): covered exactly, but within the borderline margin, so score_lo counts it
  // uncovered (coverage 0: score_lo = 0) and score_hi covered (coverage 1/6). The point on the
  // -x face gives alpha = 1 - 1/e and covers no sample (nearest at 0.07 > 0.01).
  const ScoringPoints pts =
      makePoints({{0.15, 0.0, 0.0}, {-0.1, 0.05, 0.05}}, {0.05, 0.01}, {1.0, 1.0});
  ScoringOptions o;
  o.coverage_samples = 8;
  const CandidateScore s = scoreOne(pts, cube(0.1), o);
  EXPECT_NEAR(s.coverage, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(s.alpha_sum, 1.0 - kInvE, 1e-14);
  EXPECT_NEAR(s.score, std::pow(1.0 / 6.0, 3.0) * s.alpha_sum, 1e-15);
  EXPECT_EQ(s.score_lo, 0.0);
  EXPECT_EQ(s.score_hi, s.score);
}

// Checks the scores against the reference (default options): coverage bit for bit, alpha and the
// score to rounding (1e-12 relative). Returns how many scores are positive.
int expectReferenceScores(const ScoringPoints& pts, const std::vector<Primitive>& pool,
                          const std::vector<CandidateScore>& got) {
  int nonzero = 0;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    const CandidateScore ref = referenceScore(pts, pool[i], {});
    EXPECT_EQ(got[i].coverage, ref.coverage) << "candidate " << i;
    EXPECT_NEAR(got[i].alpha_sum, ref.alpha_sum, 1e-12 * ref.alpha_sum + 1e-300)
        << "candidate " << i;
    EXPECT_NEAR(got[i].score, ref.score, 1e-12 * ref.score + 1e-300) << "candidate " << i;
    if (got[i].score > 0.0) ++nonzero;
  }
  return nonzero;
}

TEST(ScoringCpu, MatchesTheReferenceAndCullingChangesNoBit) {
  // The reference (scoring_test_support.h) sums over every point and tests every sphere with
  // implicit::signedDistance and std::exp. The scorer's coverage must be the same bits (the same
  // samples and the same sphere test, or a cell proven full or empty with a margin); alpha agrees
  // to rounding (1e-12). Without culling the scorer must give the same bits as with it.
  Rng rng(7);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 3000, 0.05, rng);
  const std::vector<Primitive> pool = randomPool(pts, 160, 0.02, 0.4, rng);
  ScoringOptions o;
  const std::vector<CandidateScore> fast = scoreAll(pts, pool, o);
  o.culling = false;
  const std::vector<CandidateScore> full = scoreAll(pts, pool, o);
  EXPECT_GT(expectReferenceScores(pts, pool, fast), 100);  // the case is not vacuous
  for (std::size_t i = 0; i < pool.size(); ++i) {
    EXPECT_EQ(fast[i].score, full[i].score) << "candidate " << i;
    EXPECT_EQ(fast[i].alpha_sum, full[i].alpha_sum) << "candidate " << i;
    EXPECT_EQ(fast[i].coverage, full[i].coverage) << "candidate " << i;
    EXPECT_EQ(fast[i].score_lo, full[i].score_lo) << "candidate " << i;
    EXPECT_EQ(fast[i].score_hi, full[i].score_hi) << "candidate " << i;
    EXPECT_LE(fast[i].score_lo, fast[i].score);
    EXPECT_GE(fast[i].score_hi, fast[i].score);
  }
}

TEST(ScoringCpu, ResultsDoNotDependOnTheThreadCount) {
  // Each candidate is scored by one thread with sums in a fixed order: the same bits for 1, 2, 3
  // and 8 threads.
  Rng rng(11);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 2000, 0.05, rng);
  const std::vector<Primitive> pool = randomPool(pts, 300, 0.02, 0.4, rng);
  ScoringOptions o;
  o.threads = 1;
  const std::vector<CandidateScore> one = scoreAll(pts, pool, o);
  for (int threads : {2, 3, 8}) {
    o.threads = threads;
    const std::vector<CandidateScore> many = scoreAll(pts, pool, o);
    for (std::size_t i = 0; i < pool.size(); ++i) {
      ASSERT_EQ(one[i].score, many[i].score) << threads << " threads, candidate " << i;
      ASSERT_EQ(one[i].score_lo, many[i].score_lo);
      ASSERT_EQ(one[i].score_hi, many[i].score_hi);
      ASSERT_EQ(one[i].alpha_sum, many[i].alpha_sum);
    }
  }
}

// scoreBest(count) against score(): the prefix it reports is at least min(count, n) long, its
// sorted prefix is the full sort's prefix field for field, and every entry left out of the
// prefix holds a score at least the true one (a bound or the exact score). Returns the prefix.
std::size_t expectBestIsPrefixOfFull(const ScoringPoints& points,
                                     const std::vector<Primitive>& pool, std::size_t count,
                                     const ScoringOptions& o = {}) {
  const std::vector<CandidateScore> full = scoreAll(points, pool, o);
  auto scorer = createCpuScorer(o);
  EXPECT_TRUE(scorer.ok());
  if (!scorer.ok()) return 0;
  EXPECT_TRUE((*scorer)->setPoints(points).ok());
  std::vector<CandidateScore> best(pool.size());
  std::size_t prefix = 0;
  Status s = (*scorer)->scoreBest(pool, best, count, prefix);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  EXPECT_GE(prefix, std::min(count, pool.size()));
  EXPECT_LE(prefix, pool.size());
  auto sorted = [&](const std::vector<CandidateScore>& v) {
    std::vector<std::size_t> order(v.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return v[a].score > v[b].score; });
    return order;
  };
  const std::vector<std::size_t> a = sorted(full), b = sorted(best);
  for (std::size_t r = 0; r < prefix && r < pool.size(); ++r) {
    EXPECT_EQ(a[r], b[r]) << "rank " << r;
    const CandidateScore& x = full[a[r]];
    const CandidateScore& y = best[b[r]];
    EXPECT_EQ(x.score, y.score) << "rank " << r;
    EXPECT_EQ(x.alpha_sum, y.alpha_sum) << "rank " << r;
    EXPECT_EQ(x.coverage, y.coverage) << "rank " << r;
    EXPECT_EQ(x.score_lo, y.score_lo) << "rank " << r;
    EXPECT_EQ(x.score_hi, y.score_hi) << "rank " << r;
  }
  for (std::size_t i = 0; i < pool.size(); ++i)
    EXPECT_GE(best[i].score, full[i].score) << "candidate " << i;
  return prefix;
}

TEST(ScoringCpu, BestScoresArePrefixOfTheFullOrder) {
  // A chair-like point set with random impacts and a pool of all four types: the prefix of the
  // exact order must come out the same whatever count asks for. For the small counts some of the
  // pool must have been bounded instead of scored (a prefix shorter than the pool), or the test
  // would not exercise the bound.
  Rng rng(21);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 4000, 0.05, rng);
  const std::vector<Primitive> pool = randomPool(pts, 2000, 0.02, 0.4, rng);
  for (std::size_t count : {std::size_t{1}, std::size_t{10}, std::size_t{80}, std::size_t{700}}) {
    SCOPED_TRACE(count);
    const std::size_t prefix = expectBestIsPrefixOfFull(pts, pool, count);
    if (count <= 80) {
      EXPECT_LT(prefix, pool.size());
    }
  }
  // count >= n scores everything.
  EXPECT_EQ(expectBestIsPrefixOfFull(pts, pool, pool.size()), pool.size());
  // k = 1 and no culling (the bound walks the culled cells either way).
  ScoringOptions o;
  o.area_exponent = 1.0;
  o.culling = false;
  expectBestIsPrefixOfFull(pts, pool, 40, o);
}

TEST(ScoringCpu, BestScoresWithTiesAndZeros) {
  // Ties at the threshold: every candidate appears four times, so the count-th best has equal
  // copies on both sides of any cut; the lower indices must come first as in the full sort.
  Rng rng(5);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 1500, 0.05, rng);
  const std::vector<Primitive> few = randomPool(pts, 300, 0.02, 0.4, rng);
  std::vector<Primitive> pool;
  for (int copy = 0; copy < 4; ++copy)
    pool.insert(pool.end(), few.begin(), few.end());
  for (std::size_t count : {std::size_t{3}, std::size_t{50}})
    expectBestIsPrefixOfFull(pts, pool, count);
  // All impacts zero: every score is 0, the threshold is 0, so every bound (>= 0) must be
  // scored and the prefix is the whole pool.
  ScoringPoints zero = pts;
  for (double& w : zero.impact)
    w = 0.0;
  EXPECT_EQ(expectBestIsPrefixOfFull(zero, few, 10), few.size());
}

TEST(ScoringCpu, ZeroImpactsScoreZero) {
  // sum_i P_i alpha_i = 0 when every P_i is 0, whatever the coverage.
  Rng rng(3);
  ScoringPoints pts = pointsOnBoxes(chairBoxes(), 500, 0.05, rng);
  for (double& w : pts.impact)
    w = 0.0;
  const std::vector<Primitive> pool = randomPool(pts, 40, 0.05, 0.3, rng);
  int covered = 0;
  for (const CandidateScore& s : scoreAll(pts, pool, {})) {
    EXPECT_EQ(s.score, 0.0);
    EXPECT_EQ(s.alpha_sum, 0.0);
    covered += s.coverage > 0.0;
  }
  EXPECT_GT(covered, 0);  // the spheres still cover: only the alpha index is empty
}

TEST(ScoringCpu, PointsWithoutImpactLeaveTheAlphaIndexButStillCover) {
  // A point with P_i = 0 adds P_i alpha_i = 0 to every sum, so the alpha index leaves it out (a
  // late level has most points matched, T_i = 0); its sphere still counts for the coverage term.
  // Zeroing every other impact: the index holds the other half, the coverage is the reference's
  // bit for bit (every sphere), and alpha agrees with the reference over all points to rounding.
  Rng rng(31);
  ScoringPoints pts = pointsOnBoxes(chairBoxes(), 3000, 0.05, rng);
  std::size_t positive = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i % 2 == 1) pts.impact[i] = 0.0;
    positive += pts.impact[i] > 0.0;
  }
  auto bins = detail::buildPointBins(pts);
  ASSERT_TRUE(bins.ok());
  EXPECT_EQ(bins->point_count, positive);
  const std::vector<Primitive> pool = randomPool(pts, 120, 0.02, 0.4, rng);
  const std::vector<CandidateScore> fast = scoreAll(pts, pool, {});
  EXPECT_GT(expectReferenceScores(pts, pool, fast), 60);  // the case is not vacuous
}

TEST(ScoringCpu, ValidationErrors) {
  auto expectInvalid = [](const Status& s, const std::string& part) {
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(s.error().message.find(part), std::string::npos) << s.error().message;
  };
  const ScoringPoints good = makePoints({{0, 0, 0}, {0.1, 0, 0}}, {0.05, 0.05}, {0.5, 0.5});
  EXPECT_TRUE(validateScoringPoints(good).ok());
  ScoringPoints p = good;
  p.radius.pop_back();
  expectInvalid(validateScoringPoints(p), "must be equal");
  expectInvalid(validateScoringPoints(ScoringPoints{}), "none");
  p = good;
  p.positions[1].y = std::numeric_limits<double>::quiet_NaN();
  expectInvalid(validateScoringPoints(p), "point 1 coordinate 1");
  p = good;
  p.positions[0].z = 2e3;
  expectInvalid(validateScoringPoints(p), "point 0 coordinate 2");
  for (double r : {0.0, -1.0, 2e3, std::numeric_limits<double>::infinity()}) {
    p = good;
    p.radius[1] = r;
    expectInvalid(validateScoringPoints(p), "point 1 radius");
  }
  p = good;
  p.impact[0] = -1e-9;
  expectInvalid(validateScoringPoints(p), "point 0 impact");

  ScoringOptions o;
  EXPECT_TRUE(validateScoringOptions(o).ok());
  for (double k : {-0.5, 16.5, std::numeric_limits<double>::quiet_NaN()}) {
    o = {};
    o.area_exponent = k;
    expectInvalid(validateScoringOptions(o), "area_exponent");
  }
  for (int n : {7, 4097}) {
    o = {};
    o.coverage_samples = n;
    expectInvalid(validateScoringOptions(o), "coverage_samples");
  }
  for (int t : {-1, 257}) {
    o = {};
    o.threads = t;
    expectInvalid(validateScoringOptions(o), "threads");
  }
  o = {};
  o.threads = -1;
  EXPECT_FALSE(createCpuScorer(o).ok());

  auto scorer = createCpuScorer();
  ASSERT_TRUE(scorer.ok());
  std::vector<Primitive> pool = {cube(0.1)};
  std::vector<CandidateScore> out(1);
  expectInvalid((*scorer)->score(pool, out), "no points");
  expectInvalid((*scorer)->setPoints(p), "point 0 impact");
  ASSERT_TRUE((*scorer)->setPoints(good).ok());
  std::vector<CandidateScore> two(2);
  expectInvalid((*scorer)->score(pool, two), "1 candidates but 2 results");
  pool.push_back(Primitive::box(Frame{}, {0.1, -0.1, 0.1}));
  expectInvalid((*scorer)->score(pool, two), "candidate 1");
  EXPECT_TRUE((*scorer)->score({}, {}).ok());
  EXPECT_STREQ((*scorer)->backendName(), "cpu");
  // A failed setPoints leaves no points set.
  expectInvalid((*scorer)->setPoints(p), "impact");
  expectInvalid((*scorer)->score(std::span(pool).first(1), std::span(out)), "no points");
}

TEST(ScoringCpu, BestCandidateTakesTheLargestScoreAndTheLowestIndexOnTies) {
  std::vector<CandidateScore> s(4);
  EXPECT_EQ(bestCandidate(std::span<const CandidateScore>()), -1);
  EXPECT_EQ(bestCandidate(s), 0);  // all 0: the first
  s[1].score = 0.5;
  s[3].score = 0.5;
  EXPECT_EQ(bestCandidate(s), 1);
  s[2].score = 0.75;
  EXPECT_EQ(bestCandidate(s), 2);
}

// --- The internal pieces (scoring_index.h). ---

TEST(ScoringIndex, FastSamplesAreSurfaceSamplesBitForBit) {
  // The scorers' coverage samples come from implicit::surfaceSamplePositions: the samples of
  // implicit::surfaceSamples without the normals, so the same positions and areas, bit for bit,
  // in the same order (one sampler serves both; this checks the two sinks and the reused
  // buffers).
  Rng rng(5);
  std::vector<glm::dvec4> fast;
  std::vector<double> trig;
  for (int i = 0; i < 200; ++i) {
    const Primitive p = randomPrimitive(i % 4, {rng.uniform(-1, 1), 0.3, -0.2}, 1e-3, 0.7, rng);
    for (int n : {8, 64, 333}) {
      const std::vector<implicit::SurfaceSample> ref = implicit::surfaceSamples(p, n);
      implicit::surfaceSamplePositions(p, n, fast, trig);
      ASSERT_EQ(fast.size(), ref.size()) << "primitive " << i << " n " << n;
      for (std::size_t k = 0; k < ref.size(); ++k) {
        ASSERT_EQ(fast[k].x, ref[k].position.x) << "primitive " << i << " sample " << k;
        ASSERT_EQ(fast[k].y, ref[k].position.y);
        ASSERT_EQ(fast[k].z, ref[k].position.z);
        ASSERT_EQ(fast[k].w, ref[k].area);
      }
    }
  }
}

TEST(ScoringIndex, SquaredDistanceMatchesSignedDistance) {
  // distance2 is |signedDistance|^2 by the same formulas up to rounding: within 1e-14 of the
  // primitive's size, on points near every face, edge and apex and far away.
  Rng rng(9);
  for (int i = 0; i < 400; ++i) {
    const Primitive p = randomPrimitive(i % 4, {0.1, -0.2, 0.05}, 0.01, 0.5, rng);
    const detail::PreparedPrimitive q = detail::prepare(p);
    const std::vector<implicit::SurfaceSample> samples = implicit::surfaceSamples(p, 40);
    for (int k = 0; k < 60; ++k) {
      glm::dvec3 x;
      if (k < 40) {
        const implicit::SurfaceSample& s = samples[static_cast<std::size_t>(k) % samples.size()];
        x = s.position + s.normal * rng.uniform(-0.3, 0.3);
      } else {
        x = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
      }
      const double ref = std::fabs(implicit::signedDistance(p, x));
      const double got = std::sqrt(detail::distance2(q, x));
      ASSERT_NEAR(got, ref, 1e-14 * (1.0 + ref)) << "primitive " << i << " point " << k;
    }
  }
}

TEST(ScoringIndex, AlphaKernelEqualsItsScalarDefinition) {
  // The vector kernel (AVX-512, AVX2 or SSE2, chosen at load time) against the definition of
  // kLanes in scalar code: lane j mod 8 accumulates P_j (exp(-d_j^2 / R_j^2) - 1/e) over the
  // points with d_j^2 <= R_j^2, in the bins' order. The same bits: every operation is IEEE and
  // none is fused.
  Rng rng(23);
  const ScoringPoints pts = pointsOnBoxes(chairBoxes(), 2500, 0.05, rng);
  auto bins = detail::buildPointBins(pts);
  ASSERT_TRUE(bins.ok());
  const std::vector<Primitive> pool = randomPool(pts, 80, 0.01, 0.4, rng);
  for (std::size_t i = 0; i < pool.size(); ++i) {
    const detail::PreparedPrimitive q = detail::prepare(pool[i]);
    double lane[detail::kLanes] = {};
    for (std::size_t j = 0; j < bins->point_count; ++j) {
      const double d2 = detail::distance2(q, {bins->x[j], bins->y[j], bins->z[j]});
      if (!(d2 <= bins->radius2[j])) continue;
      const double t2 = std::min(d2 * bins->inv_radius2[j], 1.0);
      const double alpha = std::max(detail::expUnitInterval(-t2) - detail::kInvE, 0.0);
      lane[j % detail::kLanes] += bins->impact[j] * alpha;
    }
    const double expected =
        ((lane[0] + lane[1]) + (lane[2] + lane[3])) + ((lane[4] + lane[5]) + (lane[6] + lane[7]));
    EXPECT_EQ(detail::alphaSum(*bins, q, true), expected) << "candidate " << i;
    EXPECT_EQ(detail::alphaSum(*bins, q, false), expected) << "candidate " << i;
  }
}

TEST(ScoringIndex, ExpMatchesStdExpOnTheUnitInterval) {
  // The kernel's exp on [-1, 0]: within 4 ulp of std::exp (truncation < 1e-18).
  for (int i = 0; i <= 20000; ++i) {
    const double x = -static_cast<double>(i) / 20000.0;
    const double ref = std::exp(x);
    ASSERT_NEAR(detail::expUnitInterval(x), ref, 4.0 * 0x1p-52 * ref) << "x = " << x;
  }
}

TEST(ScoringIndex, CoverageGridAgreesWithTestingEverySphere) {
  // Samples anywhere near the points, and samples placed at |s - x_i| = R_i (1 +- 1e-7) and
  // exactly at R_i from random centres: the grid (full, empty or listed cells) must give the
  // same three answers as testing every sphere.
  Rng rng(13);
  ScoringPoints pts = pointsOnBoxes(chairBoxes(), 1500, 0.05, rng);
  pts.positions.push_back(pts.positions[0]);  // an exact duplicate (removed by the grid)
  pts.radius.push_back(pts.radius[0]);
  pts.impact.push_back(1.0);
  auto grid = detail::buildCoverageGrid(pts, std::size_t{1} << 18);
  ASSERT_TRUE(grid.ok());
  EXPECT_EQ(grid->spheres.size(), pts.size() - 1);
  int borderline = 0, covered = 0;
  for (int k = 0; k < 30000; ++k) {
    glm::dvec3 s;
    if (k % 2 == 0) {
      s = {rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-0.45, 0.45)};
    } else {
      const std::size_t i = rng.below(pts.size());
      const glm::dvec3 dir = glm::normalize(
          glm::dvec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) + 1e-9);
      const double scale = k % 6 == 1 ? 1.0 : 1.0 + rng.uniform(-1e-7, 1e-7);
      s = pts.positions[i] + dir * (pts.radius[i] * scale);
    }
    const detail::SampleCoverage a = detail::classifySample(*grid, s);
    const detail::SampleCoverage b = detail::classifySampleExhaustive(*grid, s);
    ASSERT_EQ(a.exact, b.exact) << "sample " << k;
    ASSERT_EQ(a.sure, b.sure) << "sample " << k;
    ASSERT_EQ(a.possible, b.possible) << "sample " << k;
    EXPECT_TRUE(!a.sure || a.exact);
    EXPECT_TRUE(!a.exact || a.possible);
    if (a.possible && !a.sure) ++borderline;
    if (a.exact) ++covered;
  }
  // Most samples on one sphere are inside a neighbour: a few hundred stay on the boundary.
  EXPECT_GT(borderline, 200);
  EXPECT_GT(covered, 5000);
}

TEST(ScoringIndex, Float32AgreesOutsideTheBorderlineMargin) {
  // What the GPU computes: |float(s) - float(x)|^2 <= float(R)^2 in float32 (with or without
  // fused multiply-adds). Outside the margin it must agree with the exact double test.
  Rng rng(17);
  int tested = 0;
  for (int k = 0; k < 200000; ++k) {
    const double scale = k % 3 == 0 ? 1.0 : (k % 3 == 1 ? 0.1 : 10.0);
    const glm::dvec3 x(rng.uniform(-1, 1) * scale, rng.uniform(-1, 1) * scale,
                       rng.uniform(-1, 1) * scale);
    const double r = std::exp(rng.uniform(std::log(1e-3), std::log(0.5))) * scale;
    const glm::dvec3 dir = glm::normalize(
        glm::dvec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) + 1e-9);
    const double s_inf_guess = detail::maxAbs(x) + r;
    const double margin = detail::borderMargin(r, s_inf_guess, detail::maxAbs(x));
    const glm::dvec3 s = x + dir * (r + rng.uniform(-4.0, 4.0) * margin);
    const double dist = glm::length(s - x);
    if (std::fabs(dist - r) <= detail::borderMargin(r, detail::maxAbs(s), detail::maxAbs(x))) {
      continue;
    }
    ++tested;
    const glm::dvec3 v = s - x;
    const bool exact = v.x * v.x + v.y * v.y + v.z * v.z <= r * r;
    const glm::vec3 d = glm::vec3(s) - glm::vec3(x);
    const float rf = static_cast<float>(r);
    const bool plain = d.x * d.x + d.y * d.y + d.z * d.z <= rf * rf;
    const bool fused = std::fma(d.z, d.z, std::fma(d.y, d.y, d.x * d.x)) <= rf * rf;
    ASSERT_EQ(plain, exact) << "case " << k;
    ASSERT_EQ(fused, exact) << "case " << k;
  }
  EXPECT_GT(tested, 50000);
}

}  // namespace
}  // namespace coab::abstraction
