// Shared inputs of the scoring tests (test_scoring_cpu.cpp, test_scoring_gpu.cpp): points sampled
// on boxes, random primitives of the four types, and an independent reference scorer written
// from the formulas of scoring.h with implicit::signedDistance, std::exp and
// implicit::surfaceSamples over all points (no index, no culling).
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

#include "coab/abstraction/scoring.h"
#include "coab/abstraction/synthetic_scoring.h"
#include "coab/core/random.h"
#include "coab/implicit/primitive.h"

namespace coab::abstraction::testing {

using abstraction::randomFrame;
using abstraction::randomPrimitive;
using implicit::Frame;
using implicit::Primitive;

// `count` points uniformly on the surfaces of axis-aligned boxes (centre, half extents), with
// radius R = gamma * (diagonal of the point's box) on every other point and `base_radius` on the
// others, and random impacts in [0.01, 1).
using TestBox = SyntheticBox;

inline ScoringPoints pointsOnBoxes(const std::vector<TestBox>& boxes, int count, double base_radius,
                                   Rng& rng) {
  const BoxSurfaceSampler sampler(boxes);
  ScoringPoints p;
  for (int i = 0; i < count; ++i) {
    std::size_t box = 0;
    p.positions.push_back(sampler.sample(rng, &box));
    p.radius.push_back(i % 2 == 0 ? 0.05 * 2.0 * glm::length(boxes[box].half) : base_radius);
    p.impact.push_back(rng.uniform(0.01, 1.0));
  }
  return p;
}

// A chair-like set: seat, back, four legs, inside a box of diagonal about 1.
inline std::vector<TestBox> chairBoxes() {
  return {
      {{0.0, 0.0, 0.0}, {0.24, 0.24, 0.024}},        {{0.0, 0.216, 0.19}, {0.24, 0.024, 0.17}},
      {{-0.21, -0.21, -0.18}, {0.024, 0.024, 0.15}}, {{0.21, -0.21, -0.18}, {0.024, 0.024, 0.15}},
      {{-0.21, 0.21, -0.18}, {0.024, 0.024, 0.15}},  {{0.21, 0.21, -0.18}, {0.024, 0.024, 0.15}}};
}

// A pool of `count` primitives of all four types, placed at random points of `points`.
inline std::vector<Primitive> randomPool(const ScoringPoints& points, int count, double min_half,
                                         double max_half, Rng& rng) {
  std::vector<Primitive> pool;
  for (int i = 0; i < count; ++i) {
    const glm::dvec3 at = points.positions[rng.below(points.size())];
    pool.push_back(randomPrimitive(i % 4, at, min_half, max_half, rng));
  }
  return pool;
}

// The reference: eq. 2 and 3 over all points and all surface samples, straight from the formulas.
inline CandidateScore referenceScore(const ScoringPoints& points, const Primitive& p,
                                     const ScoringOptions& options) {
  CandidateScore out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d = std::fabs(implicit::signedDistance(p, points.positions[i]));
    const double r = points.radius[i];
    if (d <= r) out.alpha_sum += points.impact[i] * (std::exp(-(d / r) * (d / r)) - std::exp(-1.0));
  }
  double total = 0.0, covered = 0.0;
  for (const implicit::SurfaceSample& s : implicit::surfaceSamples(p, options.coverage_samples)) {
    total += s.area;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const glm::dvec3 v = s.position - points.positions[i];
      if (v.x * v.x + v.y * v.y + v.z * v.z <= points.radius[i] * points.radius[i]) {
        covered += s.area;
        break;
      }
    }
  }
  out.coverage = std::min(covered / total, 1.0);
  out.score = std::pow(out.coverage, options.area_exponent) * out.alpha_sum;
  out.score_lo = out.score_hi = out.score;
  return out;
}

}  // namespace coab::abstraction::testing
