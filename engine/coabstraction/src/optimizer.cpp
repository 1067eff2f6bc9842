// The level search (optimizer.h; paper section 4.1, "Genetic Optimization"; DESIGN.md section 6).
#include "coab/coabstraction/optimizer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>
#include <numeric>
#include <span>
#include <string>
#include <vector>

#include "coab/core/random.h"

namespace coab::coabstraction {

namespace {

constexpr double kMaxForcedExhaustive = 1e9;

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, "level search: " + message);
}

Status checkOptions(const OptimizerOptions& o) {
  if (o.method != SearchMethod::kAuto && o.method != SearchMethod::kGenetic &&
      o.method != SearchMethod::kExhaustive) {
    return invalid("unknown method");
  }
  const GeneticOptions& g = o.genetic;
  if (g.population < 4 || g.population > 100000) {
    return invalid("population " + std::to_string(g.population) + " outside [4, 100000]");
  }
  if (g.elitism < 0 || g.elitism > g.population - 1) {
    return invalid("elitism " + std::to_string(g.elitism) +
                   " outside [0, population - 1 = " + std::to_string(g.population - 1) + "]");
  }
  if (!(g.mutation_rate >= 0.0 && g.mutation_rate <= 1.0)) {
    return invalid("mutation_rate " + std::to_string(g.mutation_rate) + " outside [0, 1]");
  }
  if (g.stall_generations < 1) {
    return invalid("stall_generations " + std::to_string(g.stall_generations) + " below 1");
  }
  if (g.restarts < 0 || g.restarts > 1000) {
    return invalid("restarts " + std::to_string(g.restarts) + " outside [0, 1000]");
  }
  if (g.max_generations < 1) {
    return invalid("max_generations " + std::to_string(g.max_generations) + " below 1");
  }
  if (std::isnan(o.exhaustive_limit) || o.exhaustive_limit < 0.0) {
    return invalid("exhaustive_limit " + std::to_string(o.exhaustive_limit) +
                   " is negative or not a number");
  }
  return Status::Ok();
}

// The product of N_i, saturated at 2^62 (so no overflow whatever the count of models).
std::uint64_t levelSpace(const CoabstractionObjective& objective) {
  constexpr std::uint64_t kCap = std::uint64_t{1} << 62;
  std::uint64_t product = 1;
  for (int i = 0; i < objective.modelCount(); ++i) {
    const auto n = static_cast<std::uint64_t>(objective.levelCount(i));
    if (product > kCap / n) return kCap;
    product *= n;
  }
  return product;
}

OptimizerResult exhaustive(const CoabstractionObjective& objective) {
  const int k = objective.modelCount();
  std::vector<int> levels(static_cast<std::size_t>(k), 1), n(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i)
    n[i] = objective.levelCount(i);
  OptimizerResult r;
  r.method = SearchMethod::kExhaustive;
  r.levels = levels;
  r.total = std::numeric_limits<double>::infinity();
  for (;;) {
    const double v = objective.evaluate(levels);
    ++r.evaluations;
    if (v < r.total) {
      r.total = v;
      r.levels = levels;
    }
    int i = 0;  // odometer, model 0 fastest
    while (i < k && levels[i] == n[i]) {
      levels[i] = 1;
      ++i;
    }
    if (i == k) break;
    ++levels[i];
  }
  return r;
}

// Gene q in [0, 1] -> level min(N, 1 + floor(q N)).
int geneLevel(double q, int n) {
  const int a = 1 + static_cast<int>(std::floor(q * n));
  return std::clamp(a, 1, n);
}

// The final local search (GeneticOptions::polish): repeated until nothing improves, (1) a line
// search along the consistency direction: every model's level shifted by the same d (clamped to
// 1..N_i), for every d in [-max N, max N], keeping the best; (2) coordinate descent: each model
// in turn takes its best level with the others fixed. Strict improvements only, so it ends.
double polishLevels(const CoabstractionObjective& objective, std::vector<int>& levels, double best,
                    std::uint64_t& evaluations) {
  const int k = objective.modelCount();
  int max_n = 1;
  for (int i = 0; i < k; ++i)
    max_n = std::max(max_n, objective.levelCount(i));
  std::vector<int> trial(levels.size()), best_shift(levels.size());
  bool improved = true;
  while (improved) {
    improved = false;
    best_shift = levels;
    for (int d = -(max_n - 1); d <= max_n - 1; ++d) {
      if (d == 0) continue;
      for (int i = 0; i < k; ++i)
        trial[i] = std::clamp(levels[i] + d, 1, objective.levelCount(i));
      if (trial == levels) continue;
      const double v = objective.evaluate(trial);
      ++evaluations;
      if (v < best) {
        best = v;
        best_shift = trial;
        improved = true;
      }
    }
    levels = best_shift;
    for (int i = 0; i < k; ++i) {
      const int keep = levels[i];
      int best_level = keep;
      for (int a = 1; a <= objective.levelCount(i); ++a) {
        if (a == keep) continue;
        levels[i] = a;
        const double v = objective.evaluate(levels);
        ++evaluations;
        if (v < best) {
          best = v;
          best_level = a;
          improved = true;
        }
      }
      levels[i] = best_level;
    }
  }
  return best;
}

// FNV-1a over a level vector (for the distinct-children check; equal hashes are confirmed by
// comparing the levels).
std::uint64_t hashLevels(const int* levels, std::size_t k) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t i = 0; i < k; ++i) {
    h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(levels[i]));
    h *= 0x100000001b3ull;
  }
  return h;
}

OptimizerResult genetic(const CoabstractionObjective& objective, const GeneticOptions& g,
                        std::uint64_t seed) {
  const int k = objective.modelCount();
  const auto ks = static_cast<std::size_t>(k);
  const int pop = g.population;
  const auto pops = static_cast<std::size_t>(pop);
  std::vector<int> n(ks);
  for (int i = 0; i < k; ++i)
    n[i] = objective.levelCount(i);
  Rng rng(seed);

  // Genes, their levels and hashes, and fitness of the current and the next generation.
  std::vector<double> genes(pops * ks), next(pops * ks);
  std::vector<int> levels(pops * ks), next_levels(pops * ks);
  std::vector<std::uint64_t> hashes(pops), next_hashes(pops);
  std::vector<double> fitness(pops), next_fitness(pops);
  OptimizerResult r;
  r.method = SearchMethod::kGenetic;

  auto toLevels = [&](const double* q, int* out) {
    for (int i = 0; i < k; ++i)
      out[i] = geneLevel(q[i], n[i]);
  };
  auto evaluate = [&](const int* lv) {
    ++r.evaluations;
    return objective.evaluate(std::span<const int>(lv, ks));
  };
  auto randomize = [&](std::size_t p) {
    for (std::size_t i = 0; i < ks; ++i)
      genes[p * ks + i] = rng.uniform();
    toLevels(&genes[p * ks], &levels[p * ks]);
    hashes[p] = hashLevels(&levels[p * ks], ks);
    fitness[p] = evaluate(&levels[p * ks]);
  };
  for (std::size_t p = 0; p < pops; ++p)
    randomize(p);

  // Ranking: lower fitness first, ties by index.
  auto better = [&](int a, int b) {
    return fitness[a] < fitness[b] || (fitness[a] == fitness[b] && a < b);
  };
  std::vector<int> order(pops);
  auto rank = [&] {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), better);
  };
  rank();
  std::vector<int> best_levels(levels.begin() + static_cast<std::ptrdiff_t>(order[0] * ks),
                               levels.begin() + static_cast<std::ptrdiff_t>((order[0] + 1) * ks));
  double best = fitness[order[0]];

  auto tournament = [&] {
    const int a = static_cast<int>(rng.below(pops));
    const int b = static_cast<int>(rng.below(pops));
    return better(a, b) ? a : b;
  };
  // Whether next-generation individual c repeats one of 0..c-1.
  auto repeats = [&](std::size_t c) {
    const int* lv = &next_levels[c * ks];
    for (std::size_t o = 0; o < c; ++o) {
      if (next_hashes[o] == next_hashes[c] && std::equal(lv, lv + ks, &next_levels[o * ks])) {
        return true;
      }
    }
    return false;
  };

  // `run_best`: the best of the current run (the stall count's reference); `best`: of all runs.
  double run_best = best;
  int stall = 0;
  while (r.generations < g.max_generations) {
    if (stall >= g.stall_generations) {
      if (r.restarts >= g.restarts) break;
      ++r.restarts;  // an independent run from a fresh random population
      stall = 0;
      for (std::size_t p = 0; p < pops; ++p)
        randomize(p);
      rank();
      run_best = fitness[order[0]];
      if (run_best < best) {
        best = run_best;
        std::copy_n(&levels[static_cast<std::size_t>(order[0]) * ks], ks, best_levels.begin());
      }
      continue;
    }
    // Elites, in rank order.
    for (int e = 0; e < g.elitism; ++e) {
      const auto src = static_cast<std::size_t>(order[e]), dst = static_cast<std::size_t>(e);
      std::copy_n(&genes[src * ks], ks, &next[dst * ks]);
      std::copy_n(&levels[src * ks], ks, &next_levels[dst * ks]);
      next_hashes[dst] = hashes[src];
      next_fitness[dst] = fitness[src];
    }
    for (int cc = g.elitism; cc < pop; ++cc) {
      const auto c = static_cast<std::size_t>(cc);
      const double* pa = &genes[static_cast<std::size_t>(tournament()) * ks];
      const double* pb = &genes[static_cast<std::size_t>(tournament()) * ks];
      double* child = &next[c * ks];
      const std::size_t cut = k > 1 ? 1 + static_cast<std::size_t>(rng.below(ks - 1)) : ks;
      std::copy_n(pa, cut, child);
      std::copy(pb + cut, pb + ks, child + cut);
      for (std::size_t i = 0; i < ks; ++i) {
        if (rng.uniform() < g.mutation_rate) child[i] = rng.uniform();
      }
      int* lv = &next_levels[c * ks];
      toLevels(child, lv);
      next_hashes[c] = hashLevels(lv, ks);
      if (g.distinct_children) {
        for (int tries = 0; tries < 10 && repeats(c); ++tries) {
          const std::size_t i = static_cast<std::size_t>(rng.below(ks));
          child[i] = rng.uniform();
          lv[i] = geneLevel(child[i], n[i]);
          next_hashes[c] = hashLevels(lv, ks);
        }
      }
      next_fitness[c] = evaluate(lv);
    }
    genes.swap(next);
    levels.swap(next_levels);
    hashes.swap(next_hashes);
    fitness.swap(next_fitness);
    ++r.generations;
    rank();
    if (fitness[order[0]] < run_best) {
      run_best = fitness[order[0]];
      stall = 0;
    } else {
      ++stall;
    }
    if (run_best < best) {
      best = run_best;
      std::copy_n(&levels[static_cast<std::size_t>(order[0]) * ks], ks, best_levels.begin());
    }
  }
  r.levels = std::move(best_levels);
  r.total = best;  // the fitness of best_levels: evaluate() is deterministic
  if (g.polish) {
    std::uint64_t before = r.evaluations;
    r.total = polishLevels(objective, r.levels, r.total, r.evaluations);
    r.polish_evaluations = r.evaluations - before;
  }
  return r;
}

}  // namespace

Result<OptimizerResult> optimizeLevels(const CoabstractionObjective& objective,
                                       const OptimizerOptions& options) {
  COAB_TRY(checkOptions(options));
  const std::uint64_t space = levelSpace(objective);
  SearchMethod method = options.method;
  if (method == SearchMethod::kAuto) {
    const double s = static_cast<double>(space);
    method = s <= options.exhaustive_limit && s <= kMaxForcedExhaustive ? SearchMethod::kExhaustive
                                                                        : SearchMethod::kGenetic;
  }
  if (method == SearchMethod::kExhaustive) {
    if (static_cast<double>(space) > kMaxForcedExhaustive) {
      return makeError(ErrorCode::kLimitExceeded, "level search: exhaustive search over " +
                                                      std::to_string(space) +
                                                      " combinations (at most 10^9)");
    }
    return exhaustive(objective);
  }
  try {
    return genetic(objective, options.genetic, options.seed);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "level search: out of memory for a population of " +
                                                    std::to_string(options.genetic.population) +
                                                    " x " + std::to_string(objective.modelCount()) +
                                                    " genes");
  }
}

std::string searchMethodName(SearchMethod method) {
  switch (method) {
    case SearchMethod::kAuto:
      return "auto";
    case SearchMethod::kGenetic:
      return "genetic";
    case SearchMethod::kExhaustive:
      return "exhaustive";
  }
  return "unknown";
}

}  // namespace coab::coabstraction
