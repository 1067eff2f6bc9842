// The co-abstraction objective (paper section 4.1, eq. 5-8; DESIGN.md section 6): the total
// entropy of a collection for one choice of level per model.
//
// For k models, model i with N_i levels, and a choice a = (a_1..a_k), a_i in 1..N_i:
//   individual  T_n(a) = (1/k) sum_i H^n_i(a_i)                         (eq. 6 per model)
//   relative    T_r(a) = mean over unordered pairs i < j of H^r_ij(a_i, a_j)
//   mutual      T_m(a) = mean over unordered pairs i < j of |H^n_i(a_i) - H^n_j(a_j)|   (eq. 8)
//   total       H^t(a) = w_n N_n(T_n) + w_r N_r(T_r) + w_m N_m(T_m)                     (eq. 5)
// with N_* the normalization of each term (below). Eq. 5 divides the sums over ordered pairs by
// k^2 / 2, i.e. 2 (k - 1) / k times the mean over unordered pairs: a constant factor per
// collection, which the collection normalization removes and the fixed scales absorb. With one
// model the pair terms are 0.
//
// Relative term H^r_ij, with D the eq. 7 denominator (ad_histogram.h), h(a_i) the histogram of
// model i's level a_i and h(o_i) that of its original mesh:
//   RelativeTerm::kPaper     H^r_ij = 1 / D(h(a_i), h(a_j))                          (eq. 7)
//   RelativeTerm::kAnchored  H^r_ij = [D(h(a_i), h(o_i)) + D(h(a_j), h(o_j))] / D(h(o_i), h(o_j))
//                            (DESIGN.md section 6: small when each abstraction stays near its own
//                            original compared with how far the originals are apart).
// Every D in a denominator below kMinAdDistance is taken as kMinAdDistance (identical
// histograms would otherwise divide by 0).
// The anchored term is separable: T_r = (1/P) sum_i u_i(a_i) C_i with u_i(a) = D(h(a), h(o_i)),
// C_i = sum_{j != i} 1 / D(h(o_i), h(o_j)) and P the number of pairs, so it needs no pairwise
// level table and costs O(k) per evaluation. The paper term needs, for every pair of models, the
// N_i x N_j table of 1 / D: O(k^2 N^2) histogram distances to build (in parallel over pairs),
// O(k^2 N^2) doubles of memory (8 bytes each: 1,000 models of 10 levels take 400 MB) and O(k^2)
// table look-ups per evaluation.
// The mutual term costs O(k log k) per evaluation: with the k chosen entropies sorted,
// s_1 <= ... <= s_k, sum_{i<j} |s_i - s_j| = sum_{m=1}^{k-1} (s_{m+1} - s_m) m (k - m), a sum of
// non-negative terms (no cancellation).
//
// Normalization:
//   Normalization::kCollection  N(T) = (T - lo) / (hi - lo), lo and hi bounds of T over all level
//     choices of this collection (paper: "range-normalization for each of the three entropy
//     terms"): for T_n the exact minimum and maximum (the mean of each model's smallest and
//     largest H^n); for the pair terms the mean over pairs of each pair's own minimum and maximum
//     over its N_i x N_j choices (bounds that the joint choice may not reach, but that hold for
//     every choice). N = 0 when hi = lo. N is not clamped: it lies in [0, 1] up to rounding
//     (a few ulps; lo and T are summed in different orders).
//   Normalization::kFixed  N(T) = T / S with collection-independent scales S (FixedScales), so a
//     term keeps its meaning across collections: a mixed collection's relative term stays small
//     where per-collection normalization would stretch it to [0, 1] like a similar collection's.
//
// Determinism: every sum is taken in a fixed order (models, then pairs i < j in row-major
// order), whatever the thread count, so build() and evaluate() give the same bits for the same
// input on any number of threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "coab/coabstraction/ad_histogram.h"
#include "coab/core/result.h"

namespace coab::coabstraction {

enum class RelativeTerm : std::uint8_t { kPaper = 0, kAnchored = 1 };
enum class Normalization : std::uint8_t { kCollection = 0, kFixed = 1 };

inline constexpr double kMinAdDistance = 1e-6;

// The per-model input: individual entropies (eq. 6) of levels 1..N (non-decreasing is expected
// but not required) and, for the relative term, the histogram of every level and of the original.
struct ModelEntropyInput {
  std::vector<double> individual;       // H^n of levels 1..N; N >= 1; finite
  std::vector<AdHistogram> histograms;  // one per level
  AdHistogram original;                 // the original mesh's
};

struct EntropyWeights {
  double individual = 1.0;  // w_n
  double relative = 1.0;    // w_r
  double mutual = 1.0;      // w_m
};

// Scales of Normalization::kFixed, in the units of each term (nats for H^n and H^m): about the
// range each term spans over the levels of a development chair or car (H^n of a finest level is
// 20-80 nats; the anchored ratio moves by about 1 between a model's first and last level; 1 / D
// of similar abstractions is 3-10), so that the three terms weigh alike in any collection.
struct FixedScales {
  double individual = 50.0;
  double relative_paper = 10.0;
  double relative_anchored = 1.0;
  double mutual = 50.0;
};

// Defaults: the anchored relative term with fixed scales, chosen by the quality metrics on the
// development collections (docs/COABSTRACTION.md): the paper's eq. 7 sent every model of every
// collection to level 1, and fixed scales matched identities better than per-collection ranges.
struct EntropyOptions {
  EntropyWeights weights;  // each finite and >= 0
  RelativeTerm relative = RelativeTerm::kAnchored;
  Normalization normalization = Normalization::kFixed;
  FixedScales scales;  // each finite and > 0
  int threads = 0;     // building the tables; 0 = hardware concurrency
};

// The raw and normalized terms of one choice.
struct EntropyTerms {
  double individual = 0.0;  // T_n
  double relative = 0.0;    // T_r
  double mutual = 0.0;      // T_m
  double individual_normalized = 0.0;
  double relative_normalized = 0.0;
  double mutual_normalized = 0.0;
  double total = 0.0;  // H^t
};

// The objective for one collection, with everything that does not depend on the choice
// precomputed. Immutable after build; evaluate() is thread-safe.
class CoabstractionObjective {
 public:
  // Builds the tables. Errors (kInvalidArgument, naming the model): no model; a model with no
  // level or over 4096 levels; a non-finite entropy; histograms missing or of the wrong size for
  // the chosen relative term (kPaper needs every level's; kAnchored every level's and the
  // original's); invalid weights or scales, a negative thread count. kLimitExceeded: kPaper
  // tables over 2^28 entries in all.
  static Result<CoabstractionObjective> build(std::span<const ModelEntropyInput> models,
                                              const EntropyOptions& options);

  // Builds from precomputed distances instead of histograms (synthetic collections, tests):
  // `individual[i]` = H^n of model i's levels 1..N_i; `level_to_original[i][a]` =
  // D(h(a_i = a + 1), h(o_i)) (N_i values); `original_distance` the k x k matrix (row major) of
  // D(h(o_i), h(o_j)), of which only the upper triangle (i < j) is read; and, for kPaper, the
  // distances D(h(a_i = a + 1), h(a_j = b + 1)) as dense tables:
  // pair_tables[pairIndex(i, j, k)][a * N_j + b] for i < j (the objective stores 1 / D).
  // kAnchored reads level_to_original and original_distance, kPaper reads pair_tables; the input
  // a term does not read may be empty. Every distance must be finite and >= 0. Errors: those of
  // build(), and kInvalidArgument for distances of the wrong count or value (naming them).
  struct Distances {
    std::vector<std::vector<double>> level_to_original;
    std::vector<double> original_distance;
    std::vector<std::vector<double>> pair_tables;
  };
  static Result<CoabstractionObjective> buildFromDistances(
      std::span<const std::vector<double>> individual, const Distances& distances,
      const EntropyOptions& options);
  // The same, consuming `distances` (no copy of the pair tables: large paper-term collections);
  // `distances` is left in a valid but unspecified state.
  static Result<CoabstractionObjective> buildFromDistances(
      std::span<const std::vector<double>> individual, Distances&& distances,
      const EntropyOptions& options);

  int modelCount() const;
  int levelCount(int model) const;  // N_i
  // Levels are 1-based: levels[i] in 1..N_i (checked with assertions only; evaluate is hot).
  double evaluate(std::span<const int> levels) const;
  EntropyTerms terms(std::span<const int> levels) const;
  // The normalization bounds of each term: the raw fields (individual, relative, mutual) hold lo
  // and hi (kCollection) or 0 and the scale S (kFixed); the normalized fields hold N(lo) = 0 and
  // N(hi) (1, or 0 where hi = lo); total holds the weighted sum of the normalized fields.
  EntropyTerms lowerBounds() const;
  EntropyTerms upperBounds() const;

  const EntropyOptions& options() const;
  // The index of pair (i, j), 0 <= i < j < model_count, in row-major order over i < j:
  // i (2k - i - 1) / 2 + (j - i - 1).
  static std::size_t pairIndex(int i, int j, int model_count);
  // Pairs P = k (k - 1) / 2.
  std::size_t pairCount() const;

  struct Impl;  // the precomputed tables (opaque; defined in entropy.cpp)

 private:
  std::shared_ptr<const Impl> impl_;
};

std::string relativeTermName(RelativeTerm term);             // "paper" / "anchored"
std::string normalizationName(Normalization normalization);  // "collection" / "fixed"

}  // namespace coab::coabstraction
