// Synthetic collections for tests and benchmarks of the co-abstraction objective (entropy.h) and
// the level search (optimizer.h): per-model individual entropies and histogram distances with
// the structure real spectra have, without building any spectrum.
//
// What it models:
//   - Individual entropy (eq. 6). Level 1 is 1-3 subvolumes of normalized volume V uniform in
//     [0.15, 0.6] (H^n_1 = sum -log V: about 0.5-5 nats); every later level adds -log V for one
//     subvolume with V log-uniform in [1e-3, 0.2] (1.6-6.9 nats), so H^n increases strictly
//     with the level, as in real spectra.
//   - Shape signatures. Each level's and each original's histogram is a point of a
//     `dimensions`-dimensional signature space, and D (the eq. 7 denominator) is the Euclidean
//     distance there: a metric, so every distance table respects the triangle inequality like
//     adDistance's does. Models come in `clusters` groups of similar shapes: cluster centres lie
//     about `cluster_distance` apart (root mean square), originals about `cluster_radius` from
//     their centre. A model's spectrum runs on a straight path from its most abstract form
//     b_i = o_i + g_i e_i (g_i = abstraction_distance times a factor uniform in [0.7, 1.3],
//     e_i a unit direction that mixes a direction shared by the cluster with a model's own, so
//     the coarse forms of similar models look alike, like the seat-and-back blocks of chairs)
//     towards its original o_i: level a sits at o_i + r_a (b_i - o_i), r_1 = 1, decreasing to a
//     residual r_N uniform in [0.02, 0.1] (the finest level is still not the mesh). Each step of
//     r is proportional to the square root of the level's subvolume volume (large subvolumes
//     change the shape more), so D(level, original) decreases strictly with the level.
//   - Not modelled: levels that move away from the original, or histogram noise.
// Deterministic: one coab::Rng seeded by `seed` drives every draw.
#pragma once

#include <cstdint>
#include <vector>

#include "coab/coabstraction/entropy.h"
#include "coab/core/result.h"

namespace coab::coabstraction {

struct SyntheticCollectionOptions {
  int models = 10;                    // k, [1, 100000]
  int min_levels = 7;                 // each model's N uniform in [min_levels, max_levels],
  int max_levels = 20;                //   1 <= min_levels <= max_levels <= 4096
  int clusters = 3;                   // groups of similar models, [1, models]; model i is in
                                      //   cluster i mod clusters
  int dimensions = 6;                 // of the signature space, [1, 64]
  double cluster_distance = 1.0;      // > 0; RMS distance between cluster centres
  double cluster_radius = 0.08;       // >= 0; RMS distance of an original from its centre
  double abstraction_distance = 0.5;  // > 0; typical D(level 1, original)
  double shared_direction = 0.7;      // [0, 1]; weight of the cluster's shared direction in e_i
  bool pair_tables = true;            // fill Distances::pair_tables (kPaper): O(k^2 N^2) doubles
  std::uint64_t seed = 1;
};

struct SyntheticCollection {
  std::vector<std::vector<double>> individual;  // H^n of levels 1..N_i per model
  CoabstractionObjective::Distances distances;  // for buildFromDistances (all three filled, the
                                                // pair tables only with options.pair_tables)
  std::vector<int> cluster;                     // the cluster of each model
  int dimensions = 0;
  std::vector<std::vector<double>> original_points;  // per model, `dimensions` coordinates
  std::vector<std::vector<double>> level_points;     // per model, N_i x dimensions, row major
};

// Errors: kInvalidArgument (an option out of range, naming it); kLimitExceeded (pair tables over
// 2^28 entries: ask for pair_tables = false).
Result<SyntheticCollection> makeSyntheticCollection(const SyntheticCollectionOptions& options);

// Histograms for CoabstractionObjective::build() that realize a synthetic collection's
// signature points: the histogram of a point x is the mixture sum_m w_m B_m of `dimensions`
// fixed basis histograms B_m (each a smooth bump of mass 1 over the 128 x 32 bins at its own
// place), with weights w_m proportional to exp(2 x_m). D between such histograms is not the
// Euclidean distance of the points, but it grows with it near each point and is a metric; these
// inputs exist to time and test build() on realistic sizes. Memory: 16 KiB per level.
std::vector<ModelEntropyInput> syntheticModelInputs(const SyntheticCollection& collection);

}  // namespace coab::coabstraction
