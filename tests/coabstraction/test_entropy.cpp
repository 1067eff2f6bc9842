// The co-abstraction objective (coabstraction/entropy.h; paper eq. 5-8) and the synthetic
// collections (coabstraction/synthetic_collection.h) the objective and optimizer tests use.
//
// Hand-made 2- and 3-model collections check every term and both normalizations against values
// worked out by hand (in the comments); random synthetic collections check evaluate() against a
// brute-force O(k^2) reference, the collection bounds against a brute-force per-pair search,
// and that normalized terms stay in [0, 1] over every choice.
#include "coab/coabstraction/entropy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "coab/coabstraction/ad_histogram.h"
#include "coab/coabstraction/synthetic_collection.h"
#include "coab/core/random.h"

namespace coab::coabstraction {
namespace {

using Distances = CoabstractionObjective::Distances;

EntropyOptions optionsFor(RelativeTerm relative, Normalization normalization,
                          EntropyWeights weights = {}) {
  EntropyOptions o;
  o.relative = relative;
  o.normalization = normalization;
  o.weights = weights;
  return o;
}

CoabstractionObjective buildOrDie(const std::vector<std::vector<double>>& individual,
                                  const Distances& d, const EntropyOptions& o) {
  Result<CoabstractionObjective> r = CoabstractionObjective::buildFromDistances(individual, d, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return std::move(r).value();
}

// ---------------------------------------------------------------------------------------------
// Two models. H^n: model 0 {1, 3}, model 1 {2, 5}. Anchored: u_0 = {0.4, 0.1}, u_1 = {0.6, 0.2},
// D(o_0, o_1) = 0.5. Paper: D(a, b) = {0.5, 0.25, 1, 2} (row a of model 0, column b of model 1),
// so 1 / D = {2, 4, 1, 0.5}.
struct TwoModels {
  std::vector<std::vector<double>> individual = {{1.0, 3.0}, {2.0, 5.0}};
  Distances d;
  TwoModels() {
    d.level_to_original = {{0.4, 0.1}, {0.6, 0.2}};
    d.original_distance = {0.0, 0.5, 0.5, 0.0};
    d.pair_tables = {{0.5, 0.25, 1.0, 2.0}};
  }
};

TEST(EntropyHandMade, TwoModelsAnchoredCollection) {
  TwoModels m;
  const EntropyWeights w{1.0, 2.0, 0.5};
  const CoabstractionObjective obj = buildOrDie(
      m.individual, m.d, optionsFor(RelativeTerm::kAnchored, Normalization::kCollection, w));
  EXPECT_EQ(obj.modelCount(), 2);
  EXPECT_EQ(obj.levelCount(0), 2);
  EXPECT_EQ(obj.pairCount(), 1u);
  const std::vector<int> a = {1, 2};  // H^n 1 and 5
  const EntropyTerms t = obj.terms(a);
  // T_n = (1 + 5) / 2 = 3; bounds (1 + 2) / 2 = 1.5 and (3 + 5) / 2 = 4, so N_n = 1.5 / 2.5.
  EXPECT_DOUBLE_EQ(t.individual, 3.0);
  EXPECT_DOUBLE_EQ(t.individual_normalized, 0.6);
  // T_r = (u_0(1) + u_1(2)) / D(o_0, o_1) = (0.4 + 0.2) / 0.5 = 1.2; the pair's own bounds are
  // (0.1 + 0.2) / 0.5 = 0.6 and (0.4 + 0.6) / 0.5 = 2, so N_r = 0.6 / 1.4 = 3 / 7.
  EXPECT_DOUBLE_EQ(t.relative, 1.2);
  EXPECT_DOUBLE_EQ(t.relative_normalized, 3.0 / 7.0);
  // T_m = |1 - 5| = 4; over {1, 3} x {2, 5} the smallest |x - y| is 1 (1-2 and 3-2), the
  // largest 4, so N_m = 3 / 3 = 1.
  EXPECT_DOUBLE_EQ(t.mutual, 4.0);
  EXPECT_DOUBLE_EQ(t.mutual_normalized, 1.0);
  // H^t = 1 * 0.6 + 2 * 3/7 + 0.5 * 1.
  EXPECT_DOUBLE_EQ(t.total, 0.6 + 6.0 / 7.0 + 0.5);
  EXPECT_DOUBLE_EQ(obj.evaluate(a), t.total);
  // The bounds, as worked out above.
  EXPECT_DOUBLE_EQ(obj.lowerBounds().individual, 1.5);
  EXPECT_DOUBLE_EQ(obj.upperBounds().individual, 4.0);
  EXPECT_DOUBLE_EQ(obj.lowerBounds().relative, 0.6);
  EXPECT_DOUBLE_EQ(obj.upperBounds().relative, 2.0);
  EXPECT_DOUBLE_EQ(obj.lowerBounds().mutual, 1.0);
  EXPECT_DOUBLE_EQ(obj.upperBounds().mutual, 4.0);
  EXPECT_DOUBLE_EQ(obj.lowerBounds().total, 0.0);
  EXPECT_DOUBLE_EQ(obj.upperBounds().total, 3.5);  // 1 + 2 + 0.5
}

TEST(EntropyHandMade, TwoModelsPaperCollection) {
  TwoModels m;
  const CoabstractionObjective obj =
      buildOrDie(m.individual, m.d, optionsFor(RelativeTerm::kPaper, Normalization::kCollection));
  // Choice (1, 2): 1 / D(a_0 = 1, a_1 = 2) = 1 / 0.25 = 4, the table's largest of {2, 4, 1, 0.5},
  // so N_r = (4 - 0.5) / (4 - 0.5) = 1.
  const std::vector<int> a = {1, 2};
  EntropyTerms t = obj.terms(a);
  EXPECT_DOUBLE_EQ(t.relative, 4.0);
  EXPECT_DOUBLE_EQ(t.relative_normalized, 1.0);
  EXPECT_DOUBLE_EQ(obj.lowerBounds().relative, 0.5);
  EXPECT_DOUBLE_EQ(obj.upperBounds().relative, 4.0);
  // Choice (2, 1): 1 / D = 1 / 1 = 1, N_r = 0.5 / 3.5; H^n 3 and 2: T_n = 2.5, N_n = 1 / 2.5;
  // T_m = 1 = its lower bound, N_m = 0.
  const std::vector<int> b = {2, 1};
  t = obj.terms(b);
  EXPECT_DOUBLE_EQ(t.relative, 1.0);
  EXPECT_DOUBLE_EQ(t.relative_normalized, 0.5 / 3.5);
  EXPECT_DOUBLE_EQ(t.individual_normalized, 0.4);
  EXPECT_DOUBLE_EQ(t.mutual, 1.0);
  EXPECT_DOUBLE_EQ(t.mutual_normalized, 0.0);
  EXPECT_DOUBLE_EQ(t.total, 0.4 + 0.5 / 3.5);
}

TEST(EntropyHandMade, TwoModelsFixedScales) {
  TwoModels m;
  EntropyOptions o = optionsFor(RelativeTerm::kAnchored, Normalization::kFixed);
  o.scales = {10.0, 4.0, 2.0, 8.0};  // individual, relative_paper, relative_anchored, mutual
  const CoabstractionObjective anchored = buildOrDie(m.individual, m.d, o);
  const std::vector<int> a = {1, 2};
  // N = T / S: 3 / 10, 1.2 / 2 (the anchored scale), 4 / 8.
  EntropyTerms t = anchored.terms(a);
  EXPECT_DOUBLE_EQ(t.individual_normalized, 0.3);
  EXPECT_DOUBLE_EQ(t.relative_normalized, 0.6);
  EXPECT_DOUBLE_EQ(t.mutual_normalized, 0.5);
  EXPECT_DOUBLE_EQ(t.total, 1.4);
  // Fixed bounds are 0 and the scales.
  EXPECT_DOUBLE_EQ(anchored.lowerBounds().relative, 0.0);
  EXPECT_DOUBLE_EQ(anchored.upperBounds().relative, 2.0);
  EXPECT_DOUBLE_EQ(anchored.upperBounds().individual, 10.0);
  EXPECT_DOUBLE_EQ(anchored.upperBounds().mutual, 8.0);
  // The paper term uses relative_paper: 4 / 4.
  o.relative = RelativeTerm::kPaper;
  const CoabstractionObjective paper = buildOrDie(m.individual, m.d, o);
  t = paper.terms(a);
  EXPECT_DOUBLE_EQ(t.relative_normalized, 1.0);
  EXPECT_DOUBLE_EQ(paper.upperBounds().relative, 4.0);
}

// ---------------------------------------------------------------------------------------------
// Three models. H^n: {0, 2}, {1}, {3, 4, 6}. Anchored: u = {0.3, 0.1}, {0.2}, {0.9, 0.5, 0.05};
// D(o_0, o_1) = 0.5, D(o_0, o_2) = 1, D(o_1, o_2) = 2 (the lower triangle holds 99s, which the
// objective must not read). Paper distances: pair (0, 1) 2 x 1 {0.5, 0.25}; (0, 2) 2 x 3
// {1, 2, 4, 0.5, 0.25, 0.125}; (1, 2) 1 x 3 {1, 0.5, 2}.
struct ThreeModels {
  std::vector<std::vector<double>> individual = {{0.0, 2.0}, {1.0}, {3.0, 4.0, 6.0}};
  Distances d;
  ThreeModels() {
    d.level_to_original = {{0.3, 0.1}, {0.2}, {0.9, 0.5, 0.05}};
    d.original_distance = {0.0, 0.5, 1.0, 99.0, 0.0, 2.0, 99.0, 99.0, 0.0};
    d.pair_tables = {{0.5, 0.25}, {1.0, 2.0, 4.0, 0.5, 0.25, 0.125}, {1.0, 0.5, 2.0}};
  }
};

TEST(EntropyHandMade, ThreeModelsAllTerms) {
  ThreeModels m;
  const std::vector<int> a = {2, 1, 3};  // H^n 2, 1, 6
  const CoabstractionObjective anchored = buildOrDie(
      m.individual, m.d, optionsFor(RelativeTerm::kAnchored, Normalization::kCollection));
  EntropyTerms t = anchored.terms(a);
  // T_n = (2 + 1 + 6) / 3 = 3 = its upper bound (2 + 1 + 6) / 3; lower (0 + 1 + 3) / 3; N_n = 1.
  EXPECT_DOUBLE_EQ(t.individual, 3.0);
  EXPECT_DOUBLE_EQ(t.individual_normalized, 1.0);
  // T_m = (|2 - 1| + |2 - 6| + |1 - 6|) / 3 = 10 / 3. Per-pair bounds: (0,1) {0,2} x {1}: 1, 1;
  // (0,2) {0,2} x {3,4,6}: 1, 6; (1,2) {1} x {3,4,6}: 2, 5. lo = 4 / 3, hi = 12 / 3, so
  // N_m = (10 - 4) / (12 - 4) = 0.75.
  EXPECT_DOUBLE_EQ(t.mutual, 10.0 / 3.0);
  EXPECT_DOUBLE_EQ(anchored.lowerBounds().mutual, 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(anchored.upperBounds().mutual, 4.0);
  EXPECT_DOUBLE_EQ(t.mutual_normalized, 0.75);
  // Anchored pairs: (0,1) (0.1 + 0.2) / 0.5 = 0.6; (0,2) (0.1 + 0.05) / 1 = 0.15;
  // (1,2) (0.2 + 0.05) / 2 = 0.125: T_r = 0.875 / 3, and each is its pair's minimum, so N_r = 0.
  // Pair maxima: (0.3 + 0.2) / 0.5 = 1, (0.3 + 0.9) / 1 = 1.2, (0.2 + 0.9) / 2 = 0.55.
  EXPECT_DOUBLE_EQ(t.relative, 0.875 / 3.0);
  EXPECT_DOUBLE_EQ(anchored.lowerBounds().relative, 0.875 / 3.0);
  EXPECT_DOUBLE_EQ(anchored.upperBounds().relative, 2.75 / 3.0);
  EXPECT_NEAR(t.relative_normalized, 0.0, 1e-15);
  EXPECT_NEAR(t.total, 1.75, 1e-15);

  const CoabstractionObjective paper =
      buildOrDie(m.individual, m.d, optionsFor(RelativeTerm::kPaper, Normalization::kCollection));
  t = paper.terms(a);
  // Paper pairs: (0,1) cell (1, 0) D = 0.25 -> 4; (0,2) cell (1, 2) D = 0.125 -> 8; (1,2) cell
  // (0, 2) D = 2 -> 0.5. T_r = 12.5 / 3. Pair bounds of 1 / D: (0,1) 2..4; (0,2) 0.25..8;
  // (1,2) 0.5..2: lo = 2.75 / 3, hi = 14 / 3, N_r = 9.75 / 11.25.
  EXPECT_DOUBLE_EQ(t.relative, 12.5 / 3.0);
  EXPECT_DOUBLE_EQ(paper.lowerBounds().relative, 2.75 / 3.0);
  EXPECT_DOUBLE_EQ(paper.upperBounds().relative, 14.0 / 3.0);
  EXPECT_DOUBLE_EQ(t.relative_normalized, 9.75 / 11.25);
  EXPECT_DOUBLE_EQ(t.total, 1.0 + 9.75 / 11.25 + 0.75);
}

TEST(EntropyHandMade, SingleModelHasNoPairTerms) {
  // One model: P = 0, the pair terms and their bounds are 0, N_n = (H - 1) / (4 - 1).
  const std::vector<std::vector<double>> individual = {{1.0, 2.5, 4.0}};
  Distances d;
  d.level_to_original = {{0.3, 0.2, 0.1}};
  for (RelativeTerm r : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
    const CoabstractionObjective obj =
        buildOrDie(individual, d, optionsFor(r, Normalization::kCollection));
    const std::vector<int> a = {2};
    const EntropyTerms t = obj.terms(a);
    EXPECT_DOUBLE_EQ(t.individual_normalized, 0.5);
    EXPECT_DOUBLE_EQ(t.relative, 0.0);
    EXPECT_DOUBLE_EQ(t.mutual, 0.0);
    EXPECT_DOUBLE_EQ(t.total, 0.5);
    EXPECT_DOUBLE_EQ(obj.upperBounds().relative, 0.0);
    EXPECT_DOUBLE_EQ(obj.upperBounds().relative_normalized, 0.0);  // hi = lo: N = 0
  }
}

TEST(EntropyHandMade, TinyDistancesAreClamped) {
  // D = 0 in a denominator is taken as kMinAdDistance = 1e-6: the paper term becomes 1e6, and
  // the anchored term (u_0 + u_1) / 1e-6 for identical originals.
  const std::vector<std::vector<double>> individual = {{1.0}, {1.0}};
  Distances d;
  d.level_to_original = {{0.25}, {0.5}};
  d.original_distance = {0.0, 0.0, 0.0, 0.0};
  d.pair_tables = {{0.0}};
  const std::vector<int> a = {1, 1};
  const CoabstractionObjective paper =
      buildOrDie(individual, d, optionsFor(RelativeTerm::kPaper, Normalization::kFixed));
  EXPECT_DOUBLE_EQ(paper.terms(a).relative, 1e6);
  const CoabstractionObjective anchored =
      buildOrDie(individual, d, optionsFor(RelativeTerm::kAnchored, Normalization::kFixed));
  EXPECT_DOUBLE_EQ(anchored.terms(a).relative, 0.75e6);
}

TEST(EntropyHandMade, ConsumingBuildEqualsCopyingBuild) {
  // buildFromDistances(Distances&&) reads the same input as the copying overload: the same
  // objective, for both terms.
  ThreeModels m;
  const std::vector<int> a = {2, 1, 3};
  for (RelativeTerm r : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
    const EntropyOptions o = optionsFor(r, Normalization::kCollection);
    const CoabstractionObjective copied = buildOrDie(m.individual, m.d, o);
    Distances moved = m.d;
    Result<CoabstractionObjective> consumed =
        CoabstractionObjective::buildFromDistances(m.individual, std::move(moved), o);
    ASSERT_TRUE(consumed.ok());
    EXPECT_EQ(consumed->evaluate(a), copied.evaluate(a));
    EXPECT_EQ(consumed->upperBounds().relative, copied.upperBounds().relative);
  }
}

TEST(EntropyHandMade, PairIndexIsRowMajor) {
  // k = 4: (0,1) (0,2) (0,3) (1,2) (1,3) (2,3) are pairs 0..5.
  int p = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      EXPECT_EQ(CoabstractionObjective::pairIndex(i, j, 4), static_cast<std::size_t>(p++));
  EXPECT_EQ(relativeTermName(RelativeTerm::kPaper), "paper");
  EXPECT_EQ(relativeTermName(RelativeTerm::kAnchored), "anchored");
  EXPECT_EQ(normalizationName(Normalization::kCollection), "collection");
  EXPECT_EQ(normalizationName(Normalization::kFixed), "fixed");
}

// build() from histograms: one-hot histograms make D exact. h_A: all mass in bin (0, 0);
// h_B: in bin (1, 0); h_C: half in (0, 0), half in (0, 1). D(A, B) = 1 + 1 = 2 (rows 0 and 1
// each differ by a unit vector); D(A, C) = sqrt(0.5^2 + 0.5^2) = sqrt(0.5); D(B, C) = 1 (row 1)
// + sqrt(0.5^2 + 0.5^2) (row 0) = 1 + sqrt(0.5).
AdHistogram oneHot(std::vector<std::pair<int, float>> mass) {
  AdHistogram h;
  h.bins.assign(kAdBins, 0.0f);
  for (const auto& [bin, m] : mass)
    h.bins[static_cast<std::size_t>(bin)] = m;
  return h;
}

TEST(EntropyHandMade, BuildFromHistogramsMatchesDistances) {
  const AdHistogram A = oneHot({{0, 1.0f}}), B = oneHot({{kAdAngleBins, 1.0f}}),
                    C = oneHot({{0, 0.5f}, {1, 0.5f}});
  // Model 0: levels {A, C}, original B; model 1: levels {B}, original A.
  std::vector<ModelEntropyInput> models(2);
  models[0].individual = {1.0, 2.0};
  models[0].histograms = {A, C};
  models[0].original = B;
  models[1].individual = {1.5};
  models[1].histograms = {B};
  models[1].original = A;
  const double s = std::sqrt(0.5);
  Distances d;
  d.level_to_original = {{2.0, 1.0 + s}, {2.0}};
  d.original_distance = {0.0, 2.0, 2.0, 0.0};
  d.pair_tables = {{2.0, 1.0 + s}};  // D(A, B), D(C, B)
  const std::vector<std::vector<double>> individual = {models[0].individual, models[1].individual};
  for (RelativeTerm r : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
    const EntropyOptions o = optionsFor(r, Normalization::kCollection);
    Result<CoabstractionObjective> built = CoabstractionObjective::build(models, o);
    ASSERT_TRUE(built.ok()) << built.error().message;
    const CoabstractionObjective ref = buildOrDie(individual, d, o);
    for (int a = 1; a <= 2; ++a) {
      const std::vector<int> levels = {a, 1};
      const EntropyTerms x = built->terms(levels), y = ref.terms(levels);
      EXPECT_NEAR(x.relative, y.relative, 1e-12);
      EXPECT_NEAR(x.total, y.total, 1e-12);
    }
  }
  // Anchored, choice (2, 1): (D(C, B) + D(B, A)) / D(B, A) = (1 + s + 2) / 2.
  Result<CoabstractionObjective> built = CoabstractionObjective::build(
      models, optionsFor(RelativeTerm::kAnchored, Normalization::kFixed));
  ASSERT_TRUE(built.ok());
  const std::vector<int> levels = {2, 1};
  EXPECT_NEAR(built->terms(levels).relative, (3.0 + s) / 2.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Brute force: the terms straight from the definitions, pair by pair (O(k^2)), and the bounds by
// scanning every cell of every pair.

double clampD(double v) {
  return std::max(v, kMinAdDistance);
}

struct Reference {
  const SyntheticCollection& c;
  EntropyOptions o;

  std::size_t k() const { return c.individual.size(); }
  double pairs() const { return static_cast<double>(k() * (k() - 1) / 2); }

  // Raw terms of one choice.
  void raw(const std::vector<int>& a, double& tn, double& tr, double& tm) const {
    tn = tr = tm = 0.0;
    for (std::size_t i = 0; i < k(); ++i)
      tn += c.individual[i][a[i] - 1];
    tn /= static_cast<double>(k());
    std::size_t p = 0;
    for (std::size_t i = 0; i < k(); ++i) {
      for (std::size_t j = i + 1; j < k(); ++j, ++p) {
        tm += std::fabs(c.individual[i][a[i] - 1] - c.individual[j][a[j] - 1]);
        if (o.relative == RelativeTerm::kAnchored) {
          tr += (c.distances.level_to_original[i][a[i] - 1] +
                 c.distances.level_to_original[j][a[j] - 1]) /
                clampD(c.distances.original_distance[i * k() + j]);
        } else {
          const std::size_t nj = c.individual[j].size();
          tr += 1.0 / clampD(c.distances.pair_tables[p][(a[i] - 1) * nj + (a[j] - 1)]);
        }
      }
    }
    if (k() > 1) {
      tr /= pairs();
      tm /= pairs();
    }
  }

  // Bounds by brute force over every cell of every pair.
  void bounds(double lo[3], double hi[3]) const {
    for (int t = 0; t < 3; ++t)
      lo[t] = hi[t] = 0.0;
    for (std::size_t i = 0; i < k(); ++i) {
      lo[0] += *std::min_element(c.individual[i].begin(), c.individual[i].end());
      hi[0] += *std::max_element(c.individual[i].begin(), c.individual[i].end());
    }
    lo[0] /= static_cast<double>(k());
    hi[0] /= static_cast<double>(k());
    std::size_t p = 0;
    for (std::size_t i = 0; i < k(); ++i) {
      for (std::size_t j = i + 1; j < k(); ++j, ++p) {
        double rmin = std::numeric_limits<double>::infinity(), rmax = 0.0;
        double mmin = std::numeric_limits<double>::infinity(), mmax = 0.0;
        const std::size_t ni = c.individual[i].size(), nj = c.individual[j].size();
        for (std::size_t a = 0; a < ni; ++a) {
          for (std::size_t b = 0; b < nj; ++b) {
            const double m = std::fabs(c.individual[i][a] - c.individual[j][b]);
            mmin = std::min(mmin, m);
            mmax = std::max(mmax, m);
            const double r =
                o.relative == RelativeTerm::kAnchored
                    ? (c.distances.level_to_original[i][a] + c.distances.level_to_original[j][b]) /
                          clampD(c.distances.original_distance[i * k() + j])
                    : 1.0 / clampD(c.distances.pair_tables[p][a * nj + b]);
            rmin = std::min(rmin, r);
            rmax = std::max(rmax, r);
          }
        }
        lo[1] += rmin;
        hi[1] += rmax;
        lo[2] += mmin;
        hi[2] += mmax;
      }
    }
    for (int t = 1; t < 3 && k() > 1; ++t) {
      lo[t] /= pairs();
      hi[t] /= pairs();
    }
  }
};

void expectRelNear(double x, double y, double rel, const char* what) {
  EXPECT_LE(std::fabs(x - y), rel * std::max(std::fabs(y), 1e-300))
      << what << ": " << x << " vs " << y;
}

std::vector<int> randomChoice(const SyntheticCollection& c, Rng& rng) {
  std::vector<int> a(c.individual.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    a[i] = 1 + static_cast<int>(rng.below(c.individual[i].size()));
  return a;
}

TEST(EntropyBruteForce, EvaluateMatchesReferenceOnSyntheticCollections) {
  // The objective's O(k) anchored form, O(k log k) mutual form and flat paper tables must give
  // the pairwise definitions' values up to rounding (1e-12 relative on the raw terms; the
  // normalized terms and the total, which are at most 1 and 3, to 1e-11 absolute).
  for (int k : {2, 3, 7, 40}) {
    SyntheticCollectionOptions so;
    so.models = k;
    so.min_levels = 3;
    so.max_levels = 9;
    so.clusters = std::min(k, 3);
    so.seed = 100 + static_cast<std::uint64_t>(k);
    Result<SyntheticCollection> c = makeSyntheticCollection(so);
    ASSERT_TRUE(c.ok()) << c.error().message;
    for (RelativeTerm r : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
      for (Normalization n : {Normalization::kCollection, Normalization::kFixed}) {
        const EntropyOptions o = optionsFor(r, n, {0.7, 1.3, 0.9});
        const CoabstractionObjective obj = buildOrDie(c->individual, c->distances, o);
        const Reference ref{*c, o};
        double lo[3], hi[3];
        ref.bounds(lo, hi);
        if (n == Normalization::kCollection) {
          expectRelNear(obj.lowerBounds().individual, lo[0], 1e-12, "lo_n");
          expectRelNear(obj.upperBounds().individual, hi[0], 1e-12, "hi_n");
          expectRelNear(obj.lowerBounds().relative, lo[1], 1e-12, "lo_r");
          expectRelNear(obj.upperBounds().relative, hi[1], 1e-12, "hi_r");
          expectRelNear(obj.lowerBounds().mutual, lo[2], 1e-12, "lo_m");
          expectRelNear(obj.upperBounds().mutual, hi[2], 1e-12, "hi_m");
        }
        Rng rng(7);
        for (int trial = 0; trial < 50; ++trial) {
          const std::vector<int> a = randomChoice(*c, rng);
          double tn, tr, tm;
          ref.raw(a, tn, tr, tm);
          const EntropyTerms t = obj.terms(a);
          expectRelNear(t.individual, tn, 1e-12, "T_n");
          expectRelNear(t.relative, tr, 1e-12, "T_r");
          expectRelNear(t.mutual, tm, 1e-12, "T_m");
          auto norm = [&](double v, int term, double scale) {
            if (n == Normalization::kFixed) return v / scale;
            return hi[term] > lo[term] ? (v - lo[term]) / (hi[term] - lo[term]) : 0.0;
          };
          const double s_r =
              r == RelativeTerm::kPaper ? o.scales.relative_paper : o.scales.relative_anchored;
          const double nn = norm(tn, 0, o.scales.individual), nr = norm(tr, 1, s_r),
                       nm = norm(tm, 2, o.scales.mutual);
          EXPECT_NEAR(t.individual_normalized, nn, 1e-11);
          EXPECT_NEAR(t.relative_normalized, nr, 1e-11);
          EXPECT_NEAR(t.mutual_normalized, nm, 1e-11);
          const double total = 0.7 * nn + 1.3 * nr + 0.9 * nm;
          EXPECT_NEAR(obj.evaluate(a), total, 1e-11 * std::max(1.0, std::fabs(total)));
          EXPECT_EQ(obj.evaluate(a), t.total);  // one code path
        }
      }
    }
  }
}

// Every choice of a small collection (3 models of 3-6 levels: at most 216 choices).
template <typename Fn>
void forEachChoice(const CoabstractionObjective& obj, Fn&& fn) {
  const int k = obj.modelCount();
  std::vector<int> a(static_cast<std::size_t>(k), 1);
  for (;;) {
    fn(a);
    int i = 0;
    while (i < k && a[i] == obj.levelCount(i)) {
      a[i] = 1;
      ++i;
    }
    if (i == k) return;
    ++a[i];
  }
}

TEST(EntropyBruteForce, CollectionNormalizedTermsStayInUnitRange) {
  // The collection bounds hold for every choice (each pair's term lies within its own minimum
  // and maximum, so their means do), so every normalized term is in [0, 1] up to rounding; the
  // individual bounds are exact, so both ends are reached (all level-1 and all top levels, H^n
  // increasing with the level).
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SyntheticCollectionOptions so;
    so.models = 3;
    so.min_levels = 3;
    so.max_levels = 6;
    so.seed = seed;
    Result<SyntheticCollection> c = makeSyntheticCollection(so);
    ASSERT_TRUE(c.ok());
    for (RelativeTerm r : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
      const CoabstractionObjective obj =
          buildOrDie(c->individual, c->distances, optionsFor(r, Normalization::kCollection));
      double min_n = 1e300, max_n = -1e300;
      int choices = 0;
      forEachChoice(obj, [&](const std::vector<int>& a) {
        ++choices;
        const EntropyTerms t = obj.terms(a);
        for (double v : {t.individual_normalized, t.relative_normalized, t.mutual_normalized}) {
          EXPECT_GE(v, -1e-12);
          EXPECT_LE(v, 1.0 + 1e-12);
        }
        EXPECT_GE(t.total, -3e-12);
        EXPECT_LE(t.total, 3.0 + 3e-12);
        min_n = std::min(min_n, t.individual_normalized);
        max_n = std::max(max_n, t.individual_normalized);
      });
      EXPECT_GE(choices, 27);
      EXPECT_NEAR(min_n, 0.0, 1e-12);
      EXPECT_NEAR(max_n, 1.0, 1e-12);
    }
  }
}

TEST(EntropyDeterminism, ResultsDoNotDependOnThreadCount) {
  // Tables are filled item by item and summed in a fixed order, so 1, 2 and 5 threads give the
  // same bits (for distances and for histograms).
  SyntheticCollectionOptions so;
  so.models = 12;
  so.min_levels = 4;
  so.max_levels = 8;
  Result<SyntheticCollection> c = makeSyntheticCollection(so);
  ASSERT_TRUE(c.ok());
  const std::vector<ModelEntropyInput> inputs = syntheticModelInputs(*c);
  for (RelativeTerm r : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
    EntropyOptions o = optionsFor(r, Normalization::kCollection);
    std::vector<CoabstractionObjective> objs;
    for (int threads : {1, 2, 5}) {
      o.threads = threads;
      objs.push_back(buildOrDie(c->individual, c->distances, o));
      Result<CoabstractionObjective> h = CoabstractionObjective::build(inputs, o);
      ASSERT_TRUE(h.ok()) << h.error().message;
      objs.push_back(std::move(h).value());
    }
    Rng rng(3);
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<int> a = randomChoice(*c, rng);
      for (std::size_t t = 2; t < objs.size(); ++t) {
        EXPECT_EQ(objs[t].evaluate(a), objs[t % 2].evaluate(a));
      }
    }
    for (std::size_t t = 2; t < objs.size(); ++t) {
      EXPECT_EQ(objs[t].lowerBounds().relative, objs[t % 2].lowerBounds().relative);
      EXPECT_EQ(objs[t].upperBounds().mutual, objs[t % 2].upperBounds().mutual);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Validation.

TEST(EntropyValidation, RejectsBadOptionsAndInputs) {
  TwoModels m;
  auto code = [&](const std::vector<std::vector<double>>& ind, const Distances& d,
                  const EntropyOptions& o) {
    Result<CoabstractionObjective> r = CoabstractionObjective::buildFromDistances(ind, d, o);
    return r.ok() ? std::string("ok") : std::string(errorCodeName(r.error().code));
  };
  const std::string bad = errorCodeName(ErrorCode::kInvalidArgument);
  const EntropyOptions good = optionsFor(RelativeTerm::kAnchored, Normalization::kCollection);
  EXPECT_EQ(code(m.individual, m.d, good), "ok");
  EntropyOptions o = good;
  o.weights.relative = -1.0;  // weights must be >= 0
  EXPECT_EQ(code(m.individual, m.d, o), bad);
  o = good;
  o.weights.mutual = std::nan("");
  EXPECT_EQ(code(m.individual, m.d, o), bad);
  o = good;
  o.scales.relative_anchored = 0.0;  // scales must be > 0
  EXPECT_EQ(code(m.individual, m.d, o), bad);
  o = good;
  o.threads = -1;
  EXPECT_EQ(code(m.individual, m.d, o), bad);
  EXPECT_EQ(code({}, m.d, good), bad);                             // no model
  EXPECT_EQ(code({{1.0}, {}}, m.d, good), bad);                    // a model without levels
  EXPECT_EQ(code({{1.0, INFINITY}, {2.0, 5.0}}, m.d, good), bad);  // non-finite entropy
  EXPECT_EQ(code({std::vector<double>(4097, 1.0), {2.0, 5.0}}, m.d, good), bad);  // > 4096
  Distances d = m.d;
  d.level_to_original[1].pop_back();  // wrong count
  EXPECT_EQ(code(m.individual, d, good), bad);
  d = m.d;
  d.level_to_original[0][0] = -0.1;  // negative distance
  EXPECT_EQ(code(m.individual, d, good), bad);
  d = m.d;
  d.original_distance = {0.0, 0.5};  // not k x k
  EXPECT_EQ(code(m.individual, d, good), bad);
  d = m.d;
  d.original_distance[1] = std::nan("");
  EXPECT_EQ(code(m.individual, d, good), bad);
  // The paper term reads the pair tables only.
  const EntropyOptions paper = optionsFor(RelativeTerm::kPaper, Normalization::kCollection);
  d = m.d;
  d.level_to_original.clear();
  d.original_distance.clear();
  EXPECT_EQ(code(m.individual, d, paper), "ok");
  d.pair_tables[0].pop_back();
  EXPECT_EQ(code(m.individual, d, paper), bad);
  d = m.d;
  d.pair_tables[0][2] = -1.0;
  EXPECT_EQ(code(m.individual, d, paper), bad);
  d.pair_tables.clear();
  EXPECT_EQ(code(m.individual, d, paper), bad);
  // Paper tables over 2^28 entries: 20 models of 4096 levels need 190 x 4096^2 > 2^28; refused
  // before any table is read.
  const std::vector<std::vector<double>> big(20, std::vector<double>(4096, 1.0));
  EXPECT_EQ(code(big, Distances{}, paper), errorCodeName(ErrorCode::kLimitExceeded));
}

TEST(EntropyValidation, BuildChecksHistograms) {
  const AdHistogram h = oneHot({{0, 1.0f}});
  std::vector<ModelEntropyInput> models(2);
  for (ModelEntropyInput& in : models) {
    in.individual = {1.0, 2.0};
    in.histograms = {h, h};
    in.original = h;
  }
  const EntropyOptions anchored = optionsFor(RelativeTerm::kAnchored, Normalization::kCollection);
  const EntropyOptions paper = optionsFor(RelativeTerm::kPaper, Normalization::kCollection);
  EXPECT_TRUE(CoabstractionObjective::build(models, anchored).ok());
  std::vector<ModelEntropyInput> bad = models;
  bad[1].histograms.pop_back();  // one histogram per level
  EXPECT_FALSE(CoabstractionObjective::build(bad, anchored).ok());
  bad = models;
  bad[0].histograms[1].bins.resize(10);  // wrong size
  Result<CoabstractionObjective> r = CoabstractionObjective::build(bad, paper);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("model 0 level 2"), std::string::npos) << r.error().message;
  bad = models;
  bad[1].original = AdHistogram{};  // anchored needs the original's; paper does not
  EXPECT_FALSE(CoabstractionObjective::build(bad, anchored).ok());
  EXPECT_TRUE(CoabstractionObjective::build(bad, paper).ok());
  EXPECT_FALSE(CoabstractionObjective::build({}, paper).ok());
}

// ---------------------------------------------------------------------------------------------
// Synthetic collections.

TEST(SyntheticCollection, HasTheModelledStructure) {
  SyntheticCollectionOptions so;
  so.models = 12;
  so.clusters = 3;
  so.seed = 5;
  Result<SyntheticCollection> r = makeSyntheticCollection(so);
  ASSERT_TRUE(r.ok());
  const SyntheticCollection& c = *r;
  ASSERT_EQ(c.individual.size(), 12u);
  const std::size_t k = 12;
  double within = 0.0, across = 0.0;
  int n_within = 0, n_across = 0;
  for (std::size_t i = 0; i < k; ++i) {
    const std::vector<double>& h = c.individual[i];
    ASSERT_GE(h.size(), 7u);
    ASSERT_LE(h.size(), 20u);
    EXPECT_EQ(c.cluster[i], static_cast<int>(i % 3));
    // Level 1: 1-3 subvolumes of V in [0.15, 0.6]: -log V in [0.51, 1.9] each.
    EXPECT_GE(h[0], -std::log(0.6) - 1e-12);
    EXPECT_LE(h[0], -3.0 * std::log(0.15) + 1e-12);
    // Each later level adds -log V, V in [1e-3, 0.2]: between 1.6 and 6.9 nats.
    for (std::size_t a = 1; a < h.size(); ++a) {
      EXPECT_GE(h[a] - h[a - 1], -std::log(0.2) - 1e-9);
      EXPECT_LE(h[a] - h[a - 1], -std::log(1e-3) + 1e-9);
    }
    // D(level, original) decreases strictly and ends at the residual (2-10% of level 1's).
    const std::vector<double>& u = c.distances.level_to_original[i];
    for (std::size_t a = 1; a < u.size(); ++a)
      EXPECT_LT(u[a], u[a - 1]);
    EXPECT_GE(u.back() / u.front(), 0.02 - 1e-12);
    EXPECT_LE(u.back() / u.front(), 0.1 + 1e-12);
    for (std::size_t j = i + 1; j < k; ++j) {
      const double d = c.distances.original_distance[i * k + j];
      EXPECT_EQ(d, c.distances.original_distance[j * k + i]);
      if (c.cluster[i] == c.cluster[j]) {
        within += d;
        ++n_within;
      } else {
        across += d;
        ++n_across;
      }
    }
  }
  // Originals: RMS 0.08 from their centre, centres RMS 1 apart.
  EXPECT_LT(within / n_within, 0.3 * (across / n_across));
}

TEST(SyntheticCollection, PairTablesAreEuclideanDistances) {
  // Every table entry is |p_i(a) - p_j(b)| of the stored points, so the triangle inequality holds
  // through the originals: D(a_i, b_j) <= D(a_i, o_i) + D(o_i, o_j) + D(o_j, b_j), and
  // D(a_i, b_j) >= D(o_i, o_j) - D(a_i, o_i) - D(o_j, b_j).
  SyntheticCollectionOptions so;
  so.models = 6;
  so.min_levels = 2;
  so.max_levels = 5;
  so.seed = 9;
  Result<SyntheticCollection> r = makeSyntheticCollection(so);
  ASSERT_TRUE(r.ok());
  const SyntheticCollection& c = *r;
  const std::size_t k = 6, d = static_cast<std::size_t>(c.dimensions);
  std::size_t p = 0;
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t j = i + 1; j < k; ++j, ++p) {
      const std::size_t ni = c.individual[i].size(), nj = c.individual[j].size();
      ASSERT_EQ(c.distances.pair_tables[p].size(), ni * nj);
      for (std::size_t a = 0; a < ni; ++a) {
        for (std::size_t b = 0; b < nj; ++b) {
          const double v = c.distances.pair_tables[p][a * nj + b];
          double s = 0.0;
          for (std::size_t m = 0; m < d; ++m) {
            const double t = c.level_points[i][a * d + m] - c.level_points[j][b * d + m];
            s += t * t;
          }
          EXPECT_NEAR(v, std::sqrt(s), 1e-12);
          const double ui = c.distances.level_to_original[i][a];
          const double uj = c.distances.level_to_original[j][b];
          const double oij = c.distances.original_distance[i * k + j];
          EXPECT_LE(v, ui + oij + uj + 1e-12);
          EXPECT_GE(v, oij - ui - uj - 1e-12);
        }
      }
    }
  }
}

TEST(SyntheticCollection, IsDeterministicAndValidatesOptions) {
  // One Rng seeded by `seed` drives every draw: the same seed gives the same bits, another seed
  // another collection.
  SyntheticCollectionOptions so;
  so.models = 5;
  Result<SyntheticCollection> a = makeSyntheticCollection(so), b = makeSyntheticCollection(so);
  so.seed = 2;
  Result<SyntheticCollection> c = makeSyntheticCollection(so);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->individual, b->individual);
  EXPECT_EQ(a->distances.pair_tables, b->distances.pair_tables);
  EXPECT_EQ(a->distances.original_distance, b->distances.original_distance);
  EXPECT_NE(a->individual, c->individual);
  // Without pair tables the rest is unchanged.
  so.seed = 1;
  so.pair_tables = false;
  Result<SyntheticCollection> d = makeSyntheticCollection(so);
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d->distances.pair_tables.empty());
  EXPECT_EQ(d->individual, a->individual);

  auto fails = [](SyntheticCollectionOptions o) { return !makeSyntheticCollection(o).ok(); };
  SyntheticCollectionOptions o;
  o.models = 0;
  EXPECT_TRUE(fails(o));
  o = {};
  o.min_levels = 5;
  o.max_levels = 4;
  EXPECT_TRUE(fails(o));
  o = {};
  o.clusters = 11;  // more clusters than models
  EXPECT_TRUE(fails(o));
  o = {};
  o.dimensions = 0;
  EXPECT_TRUE(fails(o));
  o = {};
  o.abstraction_distance = 0.0;
  EXPECT_TRUE(fails(o));
  o = {};
  o.shared_direction = 1.5;
  EXPECT_TRUE(fails(o));
  o = {};
  o.cluster_radius = -1.0;
  EXPECT_TRUE(fails(o));
}

TEST(SyntheticCollection, HistogramsAreNormalizedAndOrdered) {
  // Mixture histograms sum to 1 (a convex combination of unit-mass bumps), and D from the
  // original shrinks from level 1 to the last level as the signature point approaches it.
  SyntheticCollectionOptions so;
  so.models = 3;
  so.min_levels = 5;
  so.max_levels = 5;
  Result<SyntheticCollection> c = makeSyntheticCollection(so);
  ASSERT_TRUE(c.ok());
  const std::vector<ModelEntropyInput> in = syntheticModelInputs(*c);
  ASSERT_EQ(in.size(), 3u);
  for (const ModelEntropyInput& m : in) {
    ASSERT_EQ(m.histograms.size(), 5u);
    double sum = 0.0;
    for (float v : m.histograms[2].bins)
      sum += v;
    EXPECT_NEAR(sum, 1.0, 1e-5);
    EXPECT_LT(adDistance(m.histograms.back(), m.original),
              adDistance(m.histograms.front(), m.original));
  }
}

}  // namespace
}  // namespace coab::coabstraction
