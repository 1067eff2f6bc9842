// The level search (coabstraction/optimizer.h): exhaustive search on hand-made objectives, the
// genetic search against the exhaustive optimum on small synthetic collections, the paper's
// figure-12 effects of the entropy terms, determinism, and option validation.
#include "coab/coabstraction/optimizer.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "coab/coabstraction/entropy.h"
#include "coab/coabstraction/synthetic_collection.h"

namespace coab::coabstraction {
namespace {

using Distances = CoabstractionObjective::Distances;

CoabstractionObjective objectiveOf(const SyntheticCollection& c, const EntropyOptions& o) {
  Result<CoabstractionObjective> r =
      CoabstractionObjective::buildFromDistances(c.individual, c.distances, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return std::move(r).value();
}

SyntheticCollection synthetic(int models, int min_levels, int max_levels, std::uint64_t seed,
                              int clusters = 2) {
  SyntheticCollectionOptions so;
  so.models = models;
  so.min_levels = min_levels;
  so.max_levels = max_levels;
  so.clusters = clusters;
  so.seed = seed;
  Result<SyntheticCollection> c = makeSyntheticCollection(so);
  EXPECT_TRUE(c.ok());
  return std::move(c).value();
}

OptimizerOptions forced(SearchMethod m, std::uint64_t seed = 1) {
  OptimizerOptions o;
  o.method = m;
  o.seed = seed;
  return o;
}

OptimizerResult run(const CoabstractionObjective& obj, const OptimizerOptions& o) {
  Result<OptimizerResult> r = optimizeLevels(obj, o);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return std::move(r).value();
}

// A hand-made 2-model objective (fixed scales 1, weights (1, 0, 1)): H^n {1, 3} and {2, 5};
// H^t(a) = T_n + T_m. (1,1): 1.5 + 1 = 2.5; (2,1): 2.5 + 1 = 3.5; (1,2): 3 + 4 = 7;
// (2,2): 4 + 2 = 6. The minimum is (1, 1).
CoabstractionObjective handMade(EntropyWeights w = {1.0, 0.0, 1.0}) {
  const std::vector<std::vector<double>> individual = {{1.0, 3.0}, {2.0, 5.0}};
  Distances d;
  d.level_to_original = {{0.4, 0.1}, {0.6, 0.2}};
  d.original_distance = {0.0, 0.5, 0.5, 0.0};
  EntropyOptions o;
  o.weights = w;
  o.normalization = Normalization::kFixed;
  o.scales = {1.0, 1.0, 1.0, 1.0};
  Result<CoabstractionObjective> r = CoabstractionObjective::buildFromDistances(individual, d, o);
  EXPECT_TRUE(r.ok());
  return std::move(r).value();
}

TEST(OptimizerExhaustive, FindsTheHandComputedMinimum) {
  const CoabstractionObjective obj = handMade();
  const OptimizerResult r = run(obj, forced(SearchMethod::kExhaustive));
  EXPECT_EQ(r.levels, (std::vector<int>{1, 1}));
  EXPECT_DOUBLE_EQ(r.total, 2.5);
  EXPECT_EQ(r.method, SearchMethod::kExhaustive);
  EXPECT_EQ(r.evaluations, 4u);  // 2 x 2 combinations
  EXPECT_EQ(r.generations, 0);
  // With T_m alone ((1,1): 1, (2,1): 1, (1,2): 4, (2,2): 2) two choices tie at 1: odometer order
  // visits (1,1) first (model 0 fastest), and the first minimum wins.
  const OptimizerResult m = run(handMade({0.0, 0.0, 1.0}), forced(SearchMethod::kExhaustive));
  EXPECT_EQ(m.levels, (std::vector<int>{1, 1}));
  // With the relative term alone (anchored, (u_0 + u_1) / 0.5, u decreasing), the most detailed
  // levels (2, 2) win: (0.1 + 0.2) / 0.5 = 0.6.
  const OptimizerResult rel = run(handMade({0.0, 1.0, 0.0}), forced(SearchMethod::kExhaustive));
  EXPECT_EQ(rel.levels, (std::vector<int>{2, 2}));
  EXPECT_DOUBLE_EQ(rel.total, 0.6);
}

TEST(OptimizerExhaustive, AllEqualKeepsTheFirstChoice) {
  // Zero weights make every choice 0: the first one visited, all level 1, is kept, and every
  // combination (3 x 4 x 2 = 24) is evaluated.
  const std::vector<std::vector<double>> individual = {{1, 2, 3}, {1, 2, 3, 4}, {5, 6}};
  Distances d;
  d.level_to_original = {{3, 2, 1}, {4, 3, 2, 1}, {2, 1}};
  d.original_distance = std::vector<double>(9, 1.0);
  EntropyOptions o;
  o.weights = {0.0, 0.0, 0.0};
  Result<CoabstractionObjective> obj = CoabstractionObjective::buildFromDistances(individual, d, o);
  ASSERT_TRUE(obj.ok());
  const OptimizerResult r = run(*obj, forced(SearchMethod::kExhaustive));
  EXPECT_EQ(r.levels, (std::vector<int>{1, 1, 1}));
  EXPECT_EQ(r.evaluations, 24u);
}

TEST(OptimizerExhaustive, AutoPicksByLevelSpace) {
  // 2 x 2 = 4 combinations: exhaustive when the limit is at least 4, genetic below.
  const CoabstractionObjective obj = handMade();
  OptimizerOptions o;
  o.exhaustive_limit = 4.0;
  EXPECT_EQ(run(obj, o).method, SearchMethod::kExhaustive);
  o.exhaustive_limit = 3.0;
  const OptimizerResult g = run(obj, o);
  EXPECT_EQ(g.method, SearchMethod::kGenetic);
  EXPECT_EQ(g.levels, (std::vector<int>{1, 1}));  // four choices: the GA finds the best
  // 100 models of 4096 levels: the product (4096^100) does not fit any integer; it must not
  // wrap around to a small number and send kAuto to an exhaustive search, even with no limit.
  const std::vector<std::vector<double>> individual(100, std::vector<double>(4096, 1.0));
  Distances d;
  d.level_to_original.assign(100, std::vector<double>(4096, 0.5));
  d.original_distance.assign(100 * 100, 1.0);
  Result<CoabstractionObjective> big =
      CoabstractionObjective::buildFromDistances(individual, d, EntropyOptions{});
  ASSERT_TRUE(big.ok());
  o.exhaustive_limit = INFINITY;
  o.genetic.max_generations = 1;
  o.genetic.polish = false;  // its coordinate rounds would cost 409,600 evaluations each
  const OptimizerResult b = run(*big, o);
  EXPECT_EQ(b.method, SearchMethod::kGenetic);
  EXPECT_EQ(b.generations, 1);
}

TEST(OptimizerGenetic, ReachesTheExhaustiveOptimum) {
  // Level spaces of 10^3 - 10^6 (4-6 models of 3-10 levels), both relative terms, three GA
  // seeds each: the GA's best must equal the true minimum (same value; the levels can differ
  // only where two choices tie exactly). The cases are the first four seeds, not picked: the
  // default search misses the optimum in about 0.4% of such runs (optimizer.h), the paper-literal
  // GA in 6.7%, and the latter misses here (case 3 and 4, anchored: the detailed basin).
  struct Case {
    int models, min_levels, max_levels;
    std::uint64_t seed;
  };
  const Case cases[] = {{4, 5, 10, 1}, {5, 4, 8, 2}, {6, 3, 6, 3}, {6, 5, 10, 4}};
  for (const Case& cs : cases) {
    const SyntheticCollection c = synthetic(cs.models, cs.min_levels, cs.max_levels, cs.seed);
    double space = 1.0;
    for (const std::vector<double>& h : c.individual)
      space *= static_cast<double>(h.size());
    ASSERT_LE(space, 1e6);
    for (RelativeTerm rt : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
      EntropyOptions eo;
      eo.relative = rt;
      const CoabstractionObjective obj = objectiveOf(c, eo);
      const OptimizerResult ex = run(obj, forced(SearchMethod::kExhaustive));
      EXPECT_EQ(ex.evaluations, static_cast<std::uint64_t>(space));
      for (std::uint64_t seed : {1u, 2u, 3u}) {
        const OptimizerResult ga = run(obj, forced(SearchMethod::kGenetic, seed));
        EXPECT_EQ(ga.total, ex.total)
            << "case seed " << cs.seed << ", " << relativeTermName(rt) << ", GA seed " << seed;
        EXPECT_EQ(ga.total, obj.evaluate(ga.levels));
        // Evaluations: 60 initial + 60 per restart + 58 per generation (2 elites keep their
        // fitness) + the polish's. Each of the 1 + 2 runs lasts at least the stall window.
        EXPECT_EQ(ga.restarts, 2);
        EXPECT_EQ(ga.evaluations, 60u * (1u + static_cast<std::uint64_t>(ga.restarts)) +
                                      58u * static_cast<std::uint64_t>(ga.generations) +
                                      ga.polish_evaluations);
        EXPECT_GE(ga.generations, 150);
        EXPECT_LE(ga.generations, 1000);
      }
    }
  }
}

TEST(OptimizerGenetic, PaperLiteralSearch) {
  // With the three additions off, the search is the paper's GA: one run, no polish, 60 + 58 per
  // generation evaluations, at least the 50-generation stall window; its result can be no
  // better than the exhaustive minimum, and its total is the objective's value of its levels.
  const SyntheticCollection c = synthetic(5, 4, 8, 2);
  const CoabstractionObjective obj = objectiveOf(c, EntropyOptions{});
  OptimizerOptions o = forced(SearchMethod::kGenetic);
  o.genetic.distinct_children = false;
  o.genetic.restarts = 0;
  o.genetic.polish = false;
  const OptimizerResult ga = run(obj, o);
  EXPECT_EQ(ga.restarts, 0);
  EXPECT_EQ(ga.polish_evaluations, 0u);
  EXPECT_EQ(ga.evaluations, 60u + 58u * static_cast<std::uint64_t>(ga.generations));
  EXPECT_GE(ga.generations, 50);
  EXPECT_EQ(ga.total, obj.evaluate(ga.levels));
  EXPECT_GE(ga.total, run(obj, forced(SearchMethod::kExhaustive)).total);
}

TEST(OptimizerGenetic, IsDeterministicAndIndependentOfThreads) {
  // One Rng seeded by `seed` drives every draw and ties break by index: the same seed gives the
  // same run; the objective's bits do not depend on its build threads (entropy.h), so neither
  // does the GA.
  const SyntheticCollection c = synthetic(30, 6, 14, 11, 4);
  EntropyOptions eo;
  eo.relative = RelativeTerm::kPaper;
  eo.threads = 1;
  const CoabstractionObjective one = objectiveOf(c, eo);
  eo.threads = 3;
  const CoabstractionObjective three = objectiveOf(c, eo);
  const OptimizerResult a = run(one, forced(SearchMethod::kGenetic, 5));
  const OptimizerResult b = run(one, forced(SearchMethod::kGenetic, 5));
  const OptimizerResult t = run(three, forced(SearchMethod::kGenetic, 5));
  EXPECT_EQ(a.levels, b.levels);
  EXPECT_EQ(a.total, b.total);
  EXPECT_EQ(a.generations, b.generations);
  EXPECT_EQ(a.levels, t.levels);
  EXPECT_EQ(a.total, t.total);
  EXPECT_EQ(a.evaluations, t.evaluations);
  // Another seed is another run (a different search path, so a different evaluation count, with
  // overwhelming likelihood on a level space of about 10^30).
  const OptimizerResult other = run(one, forced(SearchMethod::kGenetic, 6));
  EXPECT_TRUE(other.evaluations != a.evaluations || other.levels != a.levels);
}

TEST(OptimizerGenetic, SingleModelAndGenerationCap) {
  // One model: the child copies its first parent (no cut exists) and mutation explores; the
  // individual term alone is smallest at level 1.
  const std::vector<std::vector<double>> individual = {{1.0, 2.0, 4.0, 8.0}};
  Distances d;
  d.level_to_original = {{0.4, 0.3, 0.2, 0.1}};
  Result<CoabstractionObjective> obj =
      CoabstractionObjective::buildFromDistances(individual, d, EntropyOptions{});
  ASSERT_TRUE(obj.ok());
  OptimizerOptions o = forced(SearchMethod::kGenetic);
  const OptimizerResult r = run(*obj, o);
  EXPECT_EQ(r.levels, std::vector<int>{1});
  // The cap stops the search: 3 generations at most.
  o.genetic.max_generations = 3;
  o.genetic.stall_generations = 1000;
  EXPECT_EQ(run(*obj, o).generations, 3);
}

// ---------------------------------------------------------------------------------------------
// Figure 12 of the paper: (b) individual entropy alone gives every model its most abstract
// level; (c) the relative term alone keeps detail unevenly (inconsistent levels); (d) all three
// terms balance: a smaller spread of the chosen individual entropies than (c), and levels above
// 1 where models are similar (the anchored term).

struct Spread {
  double min = 1e300, max = -1e300;
  double width() const { return max - min; }
};

Spread entropySpread(const SyntheticCollection& c, const std::vector<int>& levels) {
  Spread s;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const double h = c.individual[i][levels[i] - 1];
    s.min = std::min(s.min, h);
    s.max = std::max(s.max, h);
  }
  return s;
}

TEST(OptimizerFigure12, EntropyTermsHaveThePapersEffects) {
  // 12 models in 3 clusters of similar shapes: level space about 10^12, so the GA runs.
  // Measured (seed 21; H^n spread = max - min of the chosen individual entropies):
  //   weights (1,0,0), both terms: all level 1, spread 3.1 nats
  //   anchored (0,1,0): every model at its last level, spread 38.5
  //   anchored (1,1,1): levels 5-8, spread 4.4 (20.2-24.6 nats)
  //   paper (0,1,0): levels 1 1 1 11 1 1 9 12 9 1 11 1, spread 52.8: the paper's "one model to
  //     its most abstract form, while the other remains more complex"
  //   paper (1,1,1): all level 1, as the DESIGN.md prototype found with eq. 7 (coarse levels
  //     are far apart in signature space, so eq. 7 rewards abstraction).
  for (std::uint64_t seed : {21u, 22u, 23u}) {
    const SyntheticCollection c = synthetic(12, 7, 16, seed, 3);
    for (RelativeTerm rt : {RelativeTerm::kAnchored, RelativeTerm::kPaper}) {
      EntropyOptions eo;
      eo.relative = rt;
      eo.weights = {1.0, 0.0, 0.0};
      const OptimizerResult individual = run(objectiveOf(c, eo), OptimizerOptions{});
      // (b) H^n increases with the level, so level 1 everywhere is the minimum.
      EXPECT_EQ(individual.levels, std::vector<int>(12, 1));
      eo.weights = {0.0, 1.0, 0.0};
      const OptimizerResult relative = run(objectiveOf(c, eo), OptimizerOptions{});
      eo.weights = {1.0, 1.0, 1.0};
      const OptimizerResult all = run(objectiveOf(c, eo), OptimizerOptions{});
      const Spread sr = entropySpread(c, relative.levels), sa = entropySpread(c, all.levels);
      // (c) vs (d): the relative term alone leaves the collection's detail far less uniform.
      EXPECT_LT(sa.width(), sr.width()) << relativeTermName(rt) << " seed " << seed;
      // (c) keeps more detail than (d) on the whole.
      double hr = 0.0, ha = 0.0;
      for (int i = 0; i < 12; ++i) {
        hr += c.individual[i][relative.levels[i] - 1];
        ha += c.individual[i][all.levels[i] - 1];
      }
      EXPECT_GT(hr, ha) << relativeTermName(rt) << " seed " << seed;
      if (rt == RelativeTerm::kPaper) {
        // (c) with eq. 7: some models at level 1, others in the upper half of their spectrum.
        int abstract = 0, detailed = 0;
        for (int i = 0; i < 12; ++i) {
          abstract += relative.levels[i] == 1;
          detailed += 2 * relative.levels[i] > static_cast<int>(c.individual[i].size());
        }
        EXPECT_GE(abstract, 1) << "seed " << seed;
        EXPECT_GE(detailed, 1) << "seed " << seed;
      }
      if (rt == RelativeTerm::kAnchored) {
        // (d) with the anchored term: models with near neighbours in their cluster keep detail
        // (D(a_i, o_i) / D(o_i, o_j) is large for similar originals), so not all take level 1.
        const int above = static_cast<int>(
            std::count_if(all.levels.begin(), all.levels.end(), [](int a) { return a > 1; }));
        EXPECT_GE(above, 6) << "seed " << seed;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------

TEST(OptimizerValidation, RejectsBadOptions) {
  const CoabstractionObjective obj = handMade();
  auto code = [&](const OptimizerOptions& o) {
    Result<OptimizerResult> r = optimizeLevels(obj, o);
    return r.ok() ? std::string("ok") : std::string(errorCodeName(r.error().code));
  };
  const std::string bad = errorCodeName(ErrorCode::kInvalidArgument);
  EXPECT_EQ(code({}), "ok");
  OptimizerOptions o;
  o.genetic.population = 3;
  EXPECT_EQ(code(o), bad);
  o = {};
  o.genetic.population = 100001;
  EXPECT_EQ(code(o), bad);
  o = {};
  o.genetic.elitism = 60;  // at most population - 1
  EXPECT_EQ(code(o), bad);
  o = {};
  o.genetic.elitism = -1;
  EXPECT_EQ(code(o), bad);
  o = {};
  o.genetic.mutation_rate = 1.5;
  EXPECT_EQ(code(o), bad);
  o = {};
  o.genetic.mutation_rate = std::nan("");
  EXPECT_EQ(code(o), bad);
  o = {};
  o.genetic.stall_generations = 0;
  EXPECT_EQ(code(o), bad);
  o = {};
  o.genetic.max_generations = 0;
  EXPECT_EQ(code(o), bad);
  o = {};
  o.exhaustive_limit = -1.0;
  EXPECT_EQ(code(o), bad);
  o = {};
  o.exhaustive_limit = std::nan("");
  EXPECT_EQ(code(o), bad);
  // A forced exhaustive search over 10 models of 10 levels (10^10 > 10^9) is refused up front.
  const SyntheticCollection c = synthetic(10, 10, 10, 1);
  const CoabstractionObjective big = objectiveOf(c, EntropyOptions{});
  Result<OptimizerResult> r = optimizeLevels(big, forced(SearchMethod::kExhaustive));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kLimitExceeded);
  EXPECT_EQ(searchMethodName(SearchMethod::kAuto), "auto");
  EXPECT_EQ(searchMethodName(SearchMethod::kGenetic), "genetic");
  EXPECT_EQ(searchMethodName(SearchMethod::kExhaustive), "exhaustive");
}

}  // namespace
}  // namespace coab::coabstraction
