// Choosing one level per model (paper section 4.1, "Genetic Optimization"; DESIGN.md section 6):
// minimizes the total entropy of a CoabstractionObjective (entropy.h, eq. 5).
//
// Genetic optimization, as the paper gives it: a solution is a vector of genes q_i in [0, 1];
// gene q maps linearly to level min(N_i, 1 + floor(q N_i)) of model i. A population of 60 random
// individuals; every generation keeps the 2 best unchanged (elitism) and fills the rest with
// children of parents chosen by binary tournament (the paper does not name a selection; a
// tournament needs no fitness scaling), by one-point crossover (a cut uniform in 1..k-1; with
// one model the child copies its first parent) and mutation (each gene replaced by a uniform one
// with probability 5%). It stops after 50 generations without a strictly better best, or after
// 1,000 generations. The result is the best individual seen. Deterministic: one coab::Rng seeded
// by `seed` drives every draw, and fitness ties are broken by the individual's index.
//
// Three additions to the paper's GA, on by default (all off gives the paper-literal search):
//   - distinct children: a child whose levels repeat those of an individual already in the new
//     generation gets one more gene replaced by a uniform one, up to 10 times, so the population
//     does not collapse into copies of the elites;
//   - restarts: when a run stalls, the search starts again from a fresh random population (the
//     same random stream goes on), `restarts` times; each run has its own stall count, all of
//     them share the generation cap, and the result is the best of all runs;
//   - polish: a deterministic local search from the best individual, repeated while it improves:
//     every model's level shifted by the same amount (each shift in [-(max N - 1), max N - 1],
//     clamped to 1..N_i; the best is kept), then each model in turn set to its best level with
//     the others fixed. O(max N + sum N_i) evaluations a round.
// Why: the mutual term couples every pair of models, so a better choice often needs several
// levels to move together, which single mutations of a converged population rarely find; with
// the anchored term and collection normalization the landscape has a basin of consistently
// abstract and one of consistently detailed choices, and a run settles in one of them (the
// shift of the polish moves between them). Measured on 160 small synthetic collections (3-6
// models of 3-11 levels, level spaces up to 10^6) x both relative terms x both normalizations x
// GA seeds 1-3 (1,920 runs), against the exhaustive optimum:
//   search                            misses (of 1,920)  worst miss   evaluations (mean)
//   paper-literal                     128 (6.7%)         31% above    3,300
//   distinct children                  42 (2.2%)         9.4%         3,300
//   restarts 2                         33 (1.7%)         9.5%         9,800
//   polish                             65 (3.4%)         9.4%         3,300
//   distinct + polish                  22 (1.1%)         9.4%         3,300
//   distinct + restarts 2              12 (0.6%)         5.6%         9,800
//   distinct + restarts 1 + polish      9 (0.5%)         2.9%         6,600
//   distinct + restarts 2 + polish      7 (0.4%)         2.9%         9,900   <- the default
//   distinct + restarts 3 + polish      6 (0.3%)         2.9%        13,100
// The paper-literal misses are 121 with the anchored term and collection normalization, 5 paper
// + collection, 1 each with fixed scales; every miss of the others is anchored + collection.
//
// Exhaustive search: every combination of levels, in odometer order (model 0 fastest), keeping
// the first of equal minima. kAuto uses it when the level space (the product of N_i, computed
// without overflow) has at most `exhaustive_limit` combinations and at most 10^9; otherwise the
// genetic search. Cost: the product of N_i evaluations (10^6 evaluations of a 5-model objective
// take well under a second).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "coab/coabstraction/entropy.h"
#include "coab/core/result.h"

namespace coab::coabstraction {

enum class SearchMethod : std::uint8_t { kAuto = 0, kGenetic = 1, kExhaustive = 2 };

struct GeneticOptions {
  int population = 60;            // [4, 100000]
  int elitism = 2;                // [0, population - 1]
  double mutation_rate = 0.05;    // per gene, [0, 1]
  int stall_generations = 50;     // stop after this many without improvement, >= 1
  int max_generations = 1000;     // >= 1; restarts do not count as generations
  bool distinct_children = true;  // see above; false: paper-literal
  int restarts = 2;               // [0, 1000]; 0: paper-literal
  bool polish = true;             // see above; false: paper-literal
};

struct OptimizerOptions {
  SearchMethod method = SearchMethod::kAuto;
  GeneticOptions genetic;
  double exhaustive_limit = 1e6;  // kAuto: exhaustive when the product of N_i is at most this;
                                  // >= 0
  std::uint64_t seed = 1;
};

struct OptimizerResult {
  std::vector<int> levels;                       // the chosen level of each model, 1-based
  double total = 0.0;                            // objective.evaluate(levels)
  SearchMethod method = SearchMethod::kGenetic;  // the method that ran (never kAuto)
  int generations = 0;                           // genetic: generations run; exhaustive: 0
  int restarts = 0;                              // genetic: restarts done
  // Objective evaluations: genetic population (1 + restarts) + generations (population -
  // elitism) (elites keep their fitness) + polish_evaluations; exhaustive the product of N_i.
  std::uint64_t evaluations = 0;
  std::uint64_t polish_evaluations = 0;  // genetic: those of the polish
};

// Errors: kInvalidArgument (options out of range, naming the option); kLimitExceeded (kExhaustive
// forced on a level space over 10^9 combinations; no memory for the population).
Result<OptimizerResult> optimizeLevels(const CoabstractionObjective& objective,
                                       const OptimizerOptions& options = {});

std::string searchMethodName(SearchMethod method);  // "auto" / "genetic" / "exhaustive"

}  // namespace coab::coabstraction
