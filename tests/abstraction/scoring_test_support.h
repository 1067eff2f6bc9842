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
#include "coab/core/random.h"
#include "coab/implicit/primitive.h"

namespace coab::abstraction::testing {

using implicit::Frame;
using implicit::Primitive;

// A uniformly random rotation (Shoemake's uniform unit quaternion) at `origin`.
inline Frame randomFrame(const glm::dvec3& origin, Rng& rng) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const double u1 = rng.uniform(), u2 = rng.uniform() * kTwoPi, u3 = rng.uniform() * kTwoPi;
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double x = a * std::sin(u2), y = a * std::cos(u2), z = b * std::sin(u3),
               w = b * std::cos(u3);
  Frame f;
  f.origin = origin;
  f.axes[0] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)};
  f.axes[1] = {2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w)};
  f.axes[2] = glm::cross(f.axes[0], f.axes[1]);
  return implicit::orthonormalized(f);
}

// `count` points uniformly on the surfaces of axis-aligned boxes (centre, half extents), with
// radius R = gamma * (diagonal of the point's box) on every other point and `base_radius` on the
// others, and random impacts in [0.01, 1).
struct TestBox {
  glm::dvec3 center, half;
};

inline ScoringPoints pointsOnBoxes(const std::vector<TestBox>& boxes, int count, double base_radius,
                                   Rng& rng) {
  std::vector<double> area;
  double total = 0.0;
  for (const TestBox& b : boxes) {
    for (int f = 0; f < 6; ++f) {
      const int k = f / 2;
      area.push_back(4.0 * b.half[(k + 1) % 3] * b.half[(k + 2) % 3]);
      total += area.back();
    }
  }
  ScoringPoints p;
  for (int i = 0; i < count; ++i) {
    double pick = rng.uniform() * total;
    std::size_t f = 0;
    while (f + 1 < area.size() && pick >= area[f])
      pick -= area[f++];
    const TestBox& b = boxes[f / 6];
    const int k = static_cast<int>(f % 6) / 2;
    glm::dvec3 x;
    x[k] = (f % 2 == 0 ? 1.0 : -1.0) * b.half[k];
    x[(k + 1) % 3] = rng.uniform(-1.0, 1.0) * b.half[(k + 1) % 3];
    x[(k + 2) % 3] = rng.uniform(-1.0, 1.0) * b.half[(k + 2) % 3];
    p.positions.push_back(b.center + x);
    p.radius.push_back(i % 2 == 0 ? 0.05 * 2.0 * glm::length(b.half) : base_radius);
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

// A random primitive of type `type` (0..3) at `at`, random orientation, half sizes in
// [min_half, max_half].
inline Primitive randomPrimitive(int type, const glm::dvec3& at, double min_half, double max_half,
                                 Rng& rng) {
  auto size = [&] { return rng.uniform(min_half, max_half); };
  for (;;) {
    const Frame f = randomFrame(at, rng);
    Primitive p;
    switch (type) {
      case 0:
        p = Primitive::box(f, {size(), size(), size()});
        break;
      case 1: {
        const double s = size();
        const double t0 = rng.uniform() * 2.0 * std::numbers::pi;
        const double t1 = t0 + rng.uniform(0.5, 2.5), t2 = t1 + rng.uniform(0.5, 2.5);
        auto corner = [&](double t) { return glm::dvec2(std::cos(t), std::sin(t)) * s; };
        p = Primitive::triangularPrism(f, {corner(t0), corner(t1), corner(t2)}, size());
        break;
      }
      case 2:
        p = Primitive::cylinder(f, size(), size());
        break;
      default:
        p = Primitive::truncatedCone(f, size(), rng.uniform() < 0.3 ? 0.0 : size(), size());
        break;
    }
    if (implicit::validatePrimitive(p).ok()) return p;
  }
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
