// Candidate scoring (paper section 3.3.1, eq. 2 and 3; DESIGN.md section 5, step 6), on the CPU
// (the specification) and on the GPU (compute_shaders/scoring.comp).
//
// For a basic primitive p and the points i of M (normalized frame) with influence radius R_i > 0
// and impact factor P_i >= 0 (eq. 1):
//   d_i     = |signedDistance(p, x_i)|  (implicit/primitive.h: the exact Euclidean distance from
//             x_i to p's surface)
//   alpha_i = exp(-(d_i / R_i)^2) - exp(-1)  when d_i <= R_i, else 0                  (eq. 3)
//   S_p     = (A_sp / A_p)^k * sum_i P_i alpha_i                                      (eq. 2)
// with k = ScoringOptions::area_exponent (3 by default, DESIGN.md; the paper's k = 1 as an
// option). A_sp / A_p, the fraction of p's surface inside some influence sphere, is estimated on
// the fixed stratified samples implicit::surfaceSamples(p, coverage_samples): the total area of
// the samples s with |s - x_i| <= R_i for some i, over the total area of all samples.
//
// The CPU path (scoring_cpu.cpp) is the specification, in double precision: alpha sums over a
// uniform grid of the points with P_i > 0 that skips only cells proven to add zero, in a fixed
// order (8 lanes by point index, see engine/abstraction/src/scoring_index.h), with exp evaluated
// by a polynomial within 4 ulp and (d / R)^2 as d^2 / R^2; coverage by an exact grid of the
// spheres (of every point, whatever its P_i).
// Results are deterministic: the same bits for any thread count and on every x86-64 instruction
// set (SSE2, AVX2, AVX-512 kernels are chosen at load time and use no fused multiply-add).
//
// Borderline samples: a coverage sample s is borderline for sphere i when
// ||s - x_i| - R_i| <= 1e-5 R_i + 2^-20 (|s|_inf + |x_i|_inf + R_i), a margin 16 times the worst
// float32 rounding of that test. score_lo counts the borderline samples as uncovered (unless
// another sphere covers them beyond the margin), score_hi as covered; score is the exact test.
//
// Agreement (tested on random pools, adversarial cases and real meshes): the GPU computes in
// float32 what the CPU computes in double, so every GPU score lies within [score_lo, score_hi]
// widened by 1e-4 relative (plus 1e-9 absolute, for scores that are zero up to rounding), and
// its alpha sum within 1e-4 relative. Both pick the same best candidate unless the two best are
// within that tolerance of each other. The GPU path generates the coverage samples on the CPU
// (the same set) and uploads them with the candidates.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/primitive.h"

namespace coab::gpu {
class Context;
}

namespace coab::abstraction {

// The points of M as the scorer sees them (one level's state): positions in the normalized
// frame, influence radii R_i > 0 and impact factors P_i >= 0 (any sum; the builder passes eq. 1's
// normalized P).
struct ScoringPoints {
  std::vector<glm::dvec3> positions;
  std::vector<double> radius;
  std::vector<double> impact;

  std::size_t size() const { return positions.size(); }
};

// Ok when the three arrays have the same size (at least 1, at most 16M), every position is
// finite with |component| <= 1e3, every radius finite in (0, 1e3], every impact finite >= 0.
// Errors: kInvalidArgument naming the first bad point by index.
Status validateScoringPoints(const ScoringPoints& points);

struct ScoringOptions {
  double area_exponent = 3.0;  // k in (A_sp / A_p)^k; in [0, 16]
  int coverage_samples = 64;   // target surface samples per candidate; in [8, 4096]
  int threads = 0;             // CPU worker threads; 0 = hardware concurrency; in [0, 256]
  // CPU only, for tests: false evaluates every point and tests every sphere instead of using the
  // spatial indexes. The results are bit for bit the same (culling only skips exact zeros).
  bool culling = true;
};

// Errors: kInvalidArgument naming the option and its range.
Status validateScoringOptions(const ScoringOptions& options);

struct CandidateScore {
  double score = 0.0;      // S_p
  double coverage = 0.0;   // A_sp / A_p
  double alpha_sum = 0.0;  // sum_i P_i alpha_i
  double score_lo = 0.0;   // CPU only: bounds of S_p over the classifications of borderline
  double score_hi = 0.0;   // coverage samples (both equal score when there are none)
};

// Index of the best candidate: the largest score, the lowest index on ties; -1 when empty.
int bestCandidate(std::span<const CandidateScore> scores);

// Scores a pool of candidates against one level's points. setPoints once per level, then any
// number of score() calls. One thread at a time may use a scorer.
class CandidateScorer {
 public:
  virtual ~CandidateScorer() = default;

  // Validates and indexes the points (a few tens of milliseconds for 20,000 points); on failure
  // no points are set. Errors: validateScoringPoints; kLimitExceeded (out of memory; on the GPU
  // also point sets too large or too clustered for one storage binding or the kernel's loop
  // budget, which a normal level is far from), kGpuError.
  virtual Status setPoints(const ScoringPoints& points) = 0;

  // Scores every candidate (each must pass implicit::validatePrimitive) into out[i]. Any pool
  // size: the GPU path splits it into batches and dispatches within the device's limits.
  // Errors: kInvalidArgument (no points set, sizes differ, an invalid candidate named by index),
  // kLimitExceeded (out of memory; on the GPU a candidate with more samples than the loop budget
  // allows), kGpuError. On error the contents of `out` are unspecified.
  virtual Status score(std::span<const implicit::Primitive> candidates,
                       std::span<CandidateScore> out) = 0;

  // Scores the candidates that can be among the `count` best exactly and bounds the others:
  // out[i] is what score() gives for every candidate that could rank among the `count` best, and
  // for the others out[i].score is an upper bound of their score, below every score in the
  // prefix (their other fields are unspecified). `exact_prefix` receives m >= min(count, n):
  // sorting the n entries by out[i].score, highest first and lower index first on ties, gives as
  // its first m entries the first m of the same sort of score()'s results, equal field for field.
  // This default scores everything (m = n). The CPU scorer bounds each candidate (sum_i P_i
  // alpha_i by (1 - 1/e) times the summed P of the grid cells its alpha sum does not skip, A_sp
  // by counting borderline samples as covered) and computes alpha sums in decreasing order of
  // bound until the next bound is below the count-th best score found (on the levels of a chair's
  // spectrum, 1-4% of the pool for count = 100, 4-8% for count = 400). Errors: those of score().
  virtual Status scoreBest(std::span<const implicit::Primitive> candidates,
                           std::span<CandidateScore> out, std::size_t count,
                           std::size_t& exact_prefix) {
    (void)count;
    COAB_TRY(score(candidates, out));
    exact_prefix = candidates.size();
    return Status::Ok();
  }

  virtual const char* backendName() const = 0;  // "cpu" or "gpu"
};

// The CPU specification (multithreaded with std::thread; exact queries on uniform grids).
// Errors: validateScoringOptions.
Result<std::unique_ptr<CandidateScorer>> createCpuScorer(const ScoringOptions& options = {});

// How the GPU scorer splits its work (tests lower these to exercise the splits).
struct GpuScorerLimits {
  std::uint32_t max_groups_per_dispatch = 0;   // 0: the device limit (at most 65,535)
  std::uint32_t max_candidates_per_batch = 0;  // candidates uploaded at once; 0: 16,384
};

// The GPU path on `context` (kept alive by the scorer). Errors: validateScoringOptions;
// kUnsupported (a device below the kernel's needs), kGpuError.
Result<std::unique_ptr<CandidateScorer>> createGpuScorer(const gpu::Context& context,
                                                         const ScoringOptions& options = {},
                                                         const GpuScorerLimits& limits = {});

// One-off CPU scoring of one candidate, single-threaded (for tests and the builder's checks: it
// builds the indexes each call). Errors: those of setPoints and score.
Result<CandidateScore> scoreCandidate(const ScoringPoints& points,
                                      const implicit::Primitive& candidate,
                                      const ScoringOptions& options = {});

}  // namespace coab::abstraction
