// Tests of the GPU evaluation kernel (implicit_eval.comp, coab/implicit/gpu_eval.h) against the
// C++ specification (AbstractionGeometry::evaluate): random points on, near and far from the
// surfaces of the examples and of random geometries (rotated frames, quartic faces, blends,
// negatives, mirrored pairs). Every test runs with Vulkan validation on (gpu_test_support.h).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "coab/implicit/gpu_eval.h"
#include "coab/implicit/spectrum.h"
#include "coab/implicit/tessellate.h"
#include "gpu/gpu_test_support.h"
#include "implicit/implicit_test_support.h"

namespace coab::implicit {
namespace {

using gpu::testing::GpuTest;
using testing::Rng;

class ImplicitGpu : public GpuTest {};

// Points on the surface (mesh vertices), near it (offsets up to 2% of the diagonal), inside the
// bounds, and far away (up to 10 times the bounds' size).
std::vector<glm::vec3> probePoints(const AbstractionGeometry& g, Rng& rng) {
  std::vector<glm::vec3> points;
  const double diag = g.bounds().diagonal();
  Result<Tessellation> t = tessellate(g, {24, 1, false, false});
  if (t.ok()) {
    for (std::size_t i = 0; i < t->positions.size(); i += 7) {
      points.push_back(t->positions[i]);
      points.push_back(glm::vec3(glm::dvec3(t->positions[i]) +
                                 0.02 * diag * rng.uniform(0, 1) * rng.unitVector()));
    }
  }
  const glm::dvec3 c = g.bounds().center(), half = 0.5 * g.bounds().extent();
  for (int i = 0; i < 1000; ++i)
    points.push_back(glm::vec3(rng.inBox(c - 1.5 * half, c + 1.5 * half)));
  for (int i = 0; i < 200; ++i)
    points.push_back(glm::vec3(rng.inBox(c - 10.0 * half, c + 10.0 * half)));
  return points;
}

struct Comparison {
  double max_value_error = 0.0;             // max |F_gpu - F_cpu|, in units of the bounds' diagonal
  double gradient_mismatch_fraction = 0.0;  // points whose gradients differ by more than 1e-3
  std::size_t points = 0;
};

Comparison compare(const GpuEvaluator& gpu, const AbstractionGeometry& g,
                   const std::vector<glm::vec3>& points) {
  Comparison c;
  Result<std::vector<glm::vec4>> r = gpu.evaluate(g, points);
  EXPECT_TRUE(r.ok()) << r.error().message;
  if (!r.ok()) return c;
  const double diag = g.bounds().diagonal();
  std::size_t mismatched = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    glm::dvec3 grad;
    // The CPU is evaluated at the float32 point the GPU saw.
    const double f = g.evaluate(glm::dvec3(points[i]), &grad);
    const glm::vec4& v = (*r)[i];
    c.max_value_error = std::max(c.max_value_error, std::abs(v.x - f) / diag);
    if (glm::length(glm::dvec3(v.y, v.z, v.w) - grad) > 1e-3) ++mismatched;
  }
  c.points = points.size();
  c.gradient_mismatch_fraction =
      static_cast<double>(mismatched) / static_cast<double>(points.size());
  return c;
}

TEST_F(ImplicitGpu, MatchesTheCpuSpecificationWithin1e5OfTheDiagonal) {
  Result<GpuEvaluator> gpu = GpuEvaluator::create(context());
  ASSERT_TRUE(gpu.ok()) << gpu.error().message;
  Rng rng(301);
  std::vector<AbstractionGeometry> geometries;
  for (const char* name : {"box_with_hole.json", "blended_box_cone.json", "mirrored_pair.json",
                           "domed_box.json", "house.json"}) {
    const Spectrum s = testing::loadExample(name);
    geometries.push_back(*geometryAtLevel(s, s.levelCount()));
  }
  for (int i = 0; i < 6; ++i) {
    std::vector<Element> elements;
    for (int e = 0; e < 6; ++e)
      elements.push_back(testing::randomElement(rng, e == 0, 0.05));
    geometries.push_back(*AbstractionGeometry::build(elements));
  }
  double worst = 0.0, worst_gradient = 0.0;
  for (std::size_t gi = 0; gi < geometries.size(); ++gi) {
    const Comparison c = compare(*gpu, geometries[gi], probePoints(geometries[gi], rng));
    EXPECT_LE(c.max_value_error, 1e-5) << "geometry " << gi;
    // Gradients differ only where float32 and double pick different terms of a max at a kink.
    EXPECT_LE(c.gradient_mismatch_fraction, 0.01) << "geometry " << gi;
    worst = std::max(worst, c.max_value_error);
    worst_gradient = std::max(worst_gradient, c.gradient_mismatch_fraction);
  }
  std::printf("GPU-CPU on %s: max |dF| = %.3g of the diagonal, gradient mismatches %.3g%%\n",
              context().device().name.c_str(), worst, 100.0 * worst_gradient);
  RecordProperty("max_value_error_over_diagonal", std::to_string(worst));
}

TEST_F(ImplicitGpu, SplitsLargeBatchesIntoSeveralDispatches) {
  // At most 3 workgroups (192 points) per dispatch: 5000 points take 27 dispatches, and the
  // results are those of one big dispatch.
  Result<GpuEvaluator> small = GpuEvaluator::create(context(), 3);
  Result<GpuEvaluator> big = GpuEvaluator::create(context());
  ASSERT_TRUE(small.ok() && big.ok());
  const AbstractionGeometry g = *geometryAtLevel(testing::loadExample("house.json"), 2);
  Rng rng(302);
  std::vector<glm::vec3> points;
  for (int i = 0; i < 5000; ++i)
    points.push_back(glm::vec3(rng.inBox(g.bounds().min, g.bounds().max)));
  GpuEvalStats stats;
  Result<std::vector<glm::vec4>> a = small->evaluate(g, points, &stats);
  Result<std::vector<glm::vec4>> b = big->evaluate(g, points);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(stats.dispatches, 27u);
  EXPECT_EQ(*a, *b);
}

TEST_F(ImplicitGpu, EmptyGeometryAndEmptyBatches) {
  Result<GpuEvaluator> gpu = GpuEvaluator::create(context());
  ASSERT_TRUE(gpu.ok());
  const std::vector<glm::vec3> points = {{0, 0, 0}, {1, 2, 3}};
  Result<std::vector<glm::vec4>> r = gpu->evaluate(AbstractionGeometry{}, points);
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (const glm::vec4& v : *r)
    EXPECT_TRUE(std::isinf(v.x) && v.x > 0);
  const AbstractionGeometry g = *geometryAtLevel(testing::loadExample("house.json"), 1);
  Result<std::vector<glm::vec4>> none = gpu->evaluate(g, {});
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  const std::vector<glm::vec3> bad = {{0, NAN, 0}};
  EXPECT_EQ(gpu->evaluate(g, bad).error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace coab::implicit
