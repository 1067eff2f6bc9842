// Tests of the GPU diffusion solver (coab/diffusion/gpu_solver.h) against its specification, the
// CPU solver: random masks and thin shells on grids of several (odd, unequal) sizes, the special
// cases, iteration caps and batching, and the interpolation kernel. Every test runs with Vulkan
// validation on and fails on any validation message (gpu/gpu_test_support.h).
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "coab/diffusion/gpu_solver.h"
#include "coab/diffusion/interpolate.h"
#include "coab/diffusion/solver.h"
#include "diffusion/diffusion_problems.h"
#include "gpu/gpu_test_support.h"

namespace coab::diffusion {
namespace {

using gpu::testing::GpuTest;
using testing::randomMask;
using testing::relativeResidual;
using testing::sphereShells;
using testing::unitGrid;

class DiffusionGpu : public GpuTest {
 protected:
  std::unique_ptr<GpuDiffusionSolver> makeGpu(const GridSpec& g, const SolveOptions& o = {},
                                              const GpuSolverTuning& t = {}) {
    auto s = GpuDiffusionSolver::create(context(), g, o, t);
    if (!s.ok() && s.error().code == ErrorCode::kUnsupported) {
      ADD_FAILURE() << "device cannot run the diffusion kernels: " << s.error().message;
      return nullptr;
    }
    EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
    return s.ok() ? std::move(s).value() : nullptr;
  }
};

double maxDiff(const std::vector<float>& a, const std::vector<float>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    d = std::max(d, static_cast<double>(std::fabs(a[i] - b[i])));
  }
  return d;
}

TEST_F(DiffusionGpu, MatchesTheCpuOnRandomMasksAndShells) {
  // Same hierarchy, smoother order, cycle and PCG formulas on both; only the order of the dot
  // products' and the restriction's additions differs, which moves the result by about 1e-7.
  // Required: 1e-4 (the project's GPU-CPU tolerance), the same iteration count (or one more
  // where a residual lands at the tolerance), and the tolerance met on both.
  const glm::ivec3 sizes[] = {{16, 16, 16}, {24, 17, 31}, {40, 40, 40}};
  for (const glm::ivec3& d : sizes) {
    const GridSpec g = unitGrid(d.x, d.y, d.z);
    auto gpu_solver = makeGpu(g);
    ASSERT_NE(gpu_solver, nullptr);
    auto cpu_solver = CpuDiffusionSolver::create(g);
    ASSERT_TRUE(cpu_solver.ok());
    for (int k = 0; k < 3; ++k) {
      const BoundaryConditions bc =
          k == 2 ? sphereShells(g, 5) : randomMask(g, k == 0 ? 0.03 : 0.25, 17 + k);
      Solution c, gs;
      ASSERT_TRUE((*cpu_solver)->solve(bc, c).ok());
      Status st = gpu_solver->solve(bc, gs);
      ASSERT_TRUE(st.ok()) << st.error().message;
      EXPECT_TRUE(gs.report.converged) << d.x << " case " << k;
      EXPECT_LE(gs.report.relative_residual, 1e-6);
      EXPECT_LE(std::abs(gs.report.iterations - c.report.iterations), 1) << d.x << " case " << k;
      EXPECT_LE(maxDiff(gs.values, c.values), 1e-4) << d.x << " case " << k;
      EXPECT_LE(relativeResidual(g, bc, gs.values), 2e-6);
      EXPECT_EQ(gs.report.levels, c.report.levels);
    }
  }
}

TEST_F(DiffusionGpu, SpecialCasesMatchTheCpu) {
  // No Dirichlet cell: T = 1; no free cell: the given values; b = 0: T = 0 with no iteration.
  const GridSpec g = unitGrid(9, 8, 7);
  auto solver = makeGpu(g);
  ASSERT_NE(solver, nullptr);
  Solution s;
  ASSERT_TRUE(solver->solve(BoundaryConditions::allFree(g), s).ok());
  for (float t : s.values)
    ASSERT_EQ(t, 1.0f);
  BoundaryConditions all = BoundaryConditions::allFree(g);
  for (std::size_t i = 0; i < all.mask.size(); ++i)
    all.setDirichlet(i, 0.001f * i);
  ASSERT_TRUE(solver->solve(all, s).ok());
  EXPECT_EQ(s.values, all.values);
  BoundaryConditions zero = randomMask(g, 0.1, 3);
  std::fill(zero.values.begin(), zero.values.end(), 0.0f);
  ASSERT_TRUE(solver->solve(zero, s).ok());
  EXPECT_EQ(s.report.iterations, 0);
  for (float t : s.values)
    ASSERT_EQ(t, 0.0f);
}

TEST_F(DiffusionGpu, BatchSizeDoesNotChangeTheResult) {
  // Iterations recorded past convergence are no-ops on the device, so one iteration per batch
  // and eight per batch give the same bits (same device, same kernels, same order).
  const GridSpec g = unitGrid(20, 22, 18);
  const BoundaryConditions bc = sphereShells(g, 4);
  GpuSolverTuning one;
  one.iterations_per_batch = 1;
  one.first_batch_iterations = 1;
  auto a = makeGpu(g, {}, one);
  auto b = makeGpu(g);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  Solution sa, sb;
  ASSERT_TRUE(a->solve(bc, sa).ok());
  ASSERT_TRUE(b->solve(bc, sb).ok());
  EXPECT_EQ(sa.values, sb.values);
  EXPECT_EQ(sa.report.iterations, sb.report.iterations);
  EXPECT_EQ(a->lastBatchCount(), sa.report.iterations);  // one iteration per batch
  EXPECT_EQ(b->lastBatchCount(), 1);
}

TEST_F(DiffusionGpu, IterationCapMatchesTheCpu) {
  const GridSpec g = unitGrid(18, 18, 18);
  const BoundaryConditions bc = sphereShells(g, 2);
  SolveOptions o;
  o.max_iterations = 3;
  auto gpu_solver = makeGpu(g, o);
  ASSERT_NE(gpu_solver, nullptr);
  Solution gs;
  ASSERT_TRUE(gpu_solver->solve(bc, gs).ok());
  Result<Solution> c = solveDiffusion(g, bc, o);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(gs.report.iterations, 3);
  EXPECT_FALSE(gs.report.converged);
  EXPECT_LE(maxDiff(gs.values, c->values), 1e-4);
  EXPECT_NEAR(gs.report.relative_residual, c->report.relative_residual,
              1e-3 * c->report.relative_residual);
}

TEST_F(DiffusionGpu, InterpolationKernelMatchesTheCpuFunction) {
  // The kernel interpolates the device's float field in double like interpolateTriquadratic,
  // so on the same field (the GPU's own solution, downloaded) the two agree to double rounding.
  GridSpec g = unitGrid(13, 11, 9);
  g.origin = {-2.0, 1.0, 0.5};
  g.cell_size = 0.21;
  auto solver = makeGpu(g);
  ASSERT_NE(solver, nullptr);
  const BoundaryConditions bc = randomMask(g, 0.08, 6);
  Solution s;
  ASSERT_TRUE(solver->solve(bc, s).ok());
  std::mt19937 rng(1);
  std::vector<glm::dvec3> pts;
  for (int k = 0; k < 500; ++k) {
    glm::dvec3 p;
    for (int a = 0; a < 3; ++a) {
      // Some points outside the box: both clamp them the same way.
      std::uniform_real_distribution<double> u(g.origin[a] - 0.3,
                                               g.origin[a] + g.extent()[a] + 0.3);
      p[a] = u(rng);
    }
    pts.push_back(p);
  }
  std::vector<double> on_gpu(pts.size()), on_cpu(pts.size());
  ASSERT_TRUE(solver->interpolate(pts, on_gpu).ok());
  ASSERT_TRUE(interpolateTriquadratic(g, s.values, pts, on_cpu).ok());
  for (std::size_t k = 0; k < pts.size(); ++k)
    ASSERT_NEAR(on_gpu[k], on_cpu[k], 1e-12) << k;
}

TEST_F(DiffusionGpu, ReusedSolverAndSweepTiming) {
  // Two different problems on one solver, then the first again: the repeat gives the same bits.
  const GridSpec g = unitGrid(16, 20, 12);
  auto solver = makeGpu(g);
  ASSERT_NE(solver, nullptr);
  const BoundaryConditions a = sphereShells(g, 8), b = randomMask(g, 0.05, 9);
  Solution s1, s2, s3;
  ASSERT_TRUE(solver->solve(a, s1).ok());
  ASSERT_TRUE(solver->solve(b, s2).ok());
  ASSERT_TRUE(solver->solve(a, s3).ok());
  EXPECT_EQ(s1.values, s3.values);
  EXPECT_NE(s1.values, s2.values);
  Result<double> ms = solver->measureSweepMs(3);
  ASSERT_TRUE(ms.ok()) << ms.error().message;
  EXPECT_GT(*ms, 0.0);
  EXPECT_GT(solver->lastDispatchCount(), 0);
}

TEST_F(DiffusionGpu, RejectsBadTuningAndInputs) {
  const GridSpec g = unitGrid(4, 4, 4);
  GpuSolverTuning t;
  t.iterations_per_batch = 0;
  EXPECT_EQ(GpuDiffusionSolver::create(context(), g, {}, t).error().code,
            ErrorCode::kInvalidArgument);
  auto solver = makeGpu(g);
  ASSERT_NE(solver, nullptr);
  const glm::dvec3 p(1.0);
  double out = 0.0;
  EXPECT_EQ(solver->interpolate({&p, 1}, {&out, 1}).error().code, ErrorCode::kInvalidArgument);
  Solution s;
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  bc.setDirichlet(3, std::numeric_limits<float>::infinity());
  EXPECT_EQ(solver->solve(bc, s).error().code, ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace coab::diffusion
