// Tests of the CPU diffusion solver (coab/diffusion/solver.h), the grid (grid.h) and the
// triquadratic interpolation (interpolate.h): analytic solutions, convergence on geometry that
// is not aligned to the coarse grids, the documented special cases, and the error paths.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "coab/diffusion/grid.h"
#include "coab/diffusion/interpolate.h"
#include "coab/diffusion/solver.h"
#include "diffusion/diffusion_problems.h"

namespace coab::diffusion {
namespace {

using testing::randomMask;
using testing::relativeResidual;
using testing::sphereShells;
using testing::unitGrid;

Solution solveOk(const GridSpec& g, const BoundaryConditions& bc, const SolveOptions& o = {}) {
  Result<Solution> s = solveDiffusion(g, bc, o);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? std::move(s).value() : Solution{};
}

// --- Grid ---

TEST(DiffusionGrid, GrowsTheBoxAndCentersCubicCells) {
  // Extents 2, 1, 0.5 grown by 5% are 2.1, 1.05, 0.525; 40 cells on x make h = 0.0525, which
  // divides the other two exactly: 20 and 10 cells. The grid is centered on the box.
  Result<GridSpec> g = makeGrid({0, 0, 0}, {2, 1, 0.5}, 40);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g->dims, glm::ivec3(40, 20, 10));
  EXPECT_NEAR(g->cell_size, 0.0525, 1e-15);
  EXPECT_NEAR(g->origin.x, -0.05, 1e-12);
  EXPECT_NEAR(g->origin.y, -0.025, 1e-12);
  EXPECT_NEAR(g->origin.z, -0.0125, 1e-12);
  const glm::dvec3 top = g->origin + g->extent();
  EXPECT_NEAR(top.x, 2.05, 1e-12);
}

TEST(DiffusionGrid, ShortAxesRoundUpAndFlatAxesGetOneCell) {
  // x: 3 * 1.05 / 64 per cell; y = 1 needs ceil(21.33) = 22 cells; z has no extent: 1 cell.
  Result<GridSpec> g = makeGrid({-1, 0, 5}, {2, 1, 5}, 64);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g->dims, glm::ivec3(64, 22, 1));
  EXPECT_GE(g->extent().y, 1.05);  // covers the grown box
  EXPECT_NEAR(g->origin.z + 0.5 * g->extent().z, 5.0, 1e-12);
}

TEST(DiffusionGrid, RejectsBadBoxesAndSizes) {
  const double nan = std::nan("");
  EXPECT_EQ(makeGrid({nan, 0, 0}, {1, 1, 1}).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(makeGrid({0, 2, 0}, {1, 1, 1}).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(makeGrid({1, 1, 1}, {1, 1, 1}).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(makeGrid({0, 0, 0}, {1, 1, 1}, 0).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(makeGrid({0, 0, 0}, {1, 1, 1}, kMaxCellsPerAxis + 1).error().code,
            ErrorCode::kLimitExceeded);
  EXPECT_EQ(makeGrid({0, 0, 0}, {1, 1, 1}, 16, -0.1).error().code, ErrorCode::kInvalidArgument);
  GridSpec g = unitGrid(4, 4, 4);
  g.cell_size = 0.0;
  EXPECT_EQ(validateGrid(g).error().code, ErrorCode::kInvalidArgument);
}

TEST(DiffusionGrid, BoundaryConditionsAreChecked) {
  const GridSpec g = unitGrid(3, 4, 5);
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  EXPECT_TRUE(validateBoundaryConditions(g, bc).ok());
  bc.setDirichlet(g.index(2, 1, 3), std::nanf(""));
  Status st = validateBoundaryConditions(g, bc);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("cell (2, 1, 3)"), std::string::npos) << st.error().message;
  bc.values.pop_back();
  EXPECT_EQ(validateBoundaryConditions(g, bc).error().code, ErrorCode::kInvalidArgument);
  // A free cell's value is ignored, finite or not.
  BoundaryConditions free_nan = BoundaryConditions::allFree(g);
  free_nan.values[0] = std::nanf("");
  EXPECT_TRUE(validateBoundaryConditions(g, free_nan).ok());
}

// --- Special cases ---

TEST(DiffusionCpu, NoDirichletCellGivesOneEverywhere) {
  // DESIGN.md: "a free region with no Dirichlet cell gets T = 1"; with none at all that region is
  // the whole grid.
  const GridSpec g = unitGrid(9, 7, 5);
  const Solution s = solveOk(g, BoundaryConditions::allFree(g));
  EXPECT_EQ(s.report.iterations, 0);
  EXPECT_TRUE(s.report.converged);
  for (float t : s.values)
    ASSERT_EQ(t, 1.0f);
}

TEST(DiffusionCpu, OneDirichletCellGivesItsValueEverywhere) {
  // The constant field T = g satisfies every free cell's equation (all differences are 0), and
  // the solution is unique: the solver must find it.
  const GridSpec g = unitGrid(12, 10, 9);
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  bc.setDirichlet(g.index(7, 3, 5), 0.3f);
  const Solution s = solveOk(g, bc);
  EXPECT_TRUE(s.report.converged);
  for (float t : s.values)
    ASSERT_NEAR(t, 0.3f, 1e-5);
}

TEST(DiffusionCpu, EnclosedPocketTakesItsWallsValue) {
  // A free 2x2x2 pocket walled in by Dirichlet cells of value 0.7: inside, the only solution is
  // 0.7; the free cells outside see only the wall's outer faces (0.7) and zero-flux grid faces,
  // so they are 0.7 too.
  const GridSpec g = unitGrid(10, 10, 10);
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  for (int z = 2; z <= 5; ++z)
    for (int y = 2; y <= 5; ++y)
      for (int x = 2; x <= 5; ++x) {
        const bool inside = x >= 3 && x <= 4 && y >= 3 && y <= 4 && z >= 3 && z <= 4;
        if (!inside) bc.setDirichlet(g.index(x, y, z), 0.7f);
      }
  const Solution s = solveOk(g, bc);
  EXPECT_NEAR(s.values[g.index(3, 4, 3)], 0.7f, 1e-5);
  EXPECT_NEAR(s.values[g.index(0, 9, 9)], 0.7f, 1e-5);
}

TEST(DiffusionCpu, AllZeroDirichletValuesGiveZero) {
  // b = 0: T = 0 on the free cells is the solution; it is the initial guess, so no iteration.
  const GridSpec g = unitGrid(8, 8, 8);
  BoundaryConditions bc = randomMask(g, 0.1, 5);
  for (std::size_t i = 0; i < bc.values.size(); ++i)
    bc.values[i] = 0.0f;
  const Solution s = solveOk(g, bc);
  EXPECT_EQ(s.report.iterations, 0);
  EXPECT_EQ(s.report.relative_residual, 0.0);
  for (float t : s.values)
    ASSERT_EQ(t, 0.0f);
}

// --- Analytic solutions ---

TEST(DiffusionCpu, ParallelPlatesGiveALinearProfile) {
  // Dirichlet planes x = 3 (T = 0) and x = 19 (T = 1) across a non-cubic grid. T = (x - 3) / 16
  // between them and constant beyond them is an exact discrete solution: the 7-point Laplacian
  // of a linear function is zero, and it has no flux through the y and z faces. With the solve
  // taken to 1e-10 the error left is far below 1e-6 (the smallest eigenvalue of A here is about
  // (pi / 16)^2 = 0.04, so |error| <= 25 ||r|| <= 25e-10 * ||b||, ||b|| = sqrt(12 * 10)).
  const GridSpec g = unitGrid(24, 12, 10);
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  for (int z = 0; z < 10; ++z)
    for (int y = 0; y < 12; ++y) {
      bc.setDirichlet(g.index(3, y, z), 0.0f);
      bc.setDirichlet(g.index(19, y, z), 1.0f);
    }
  SolveOptions o;
  o.tolerance = 1e-10;
  const Solution s = solveOk(g, bc, o);
  ASSERT_TRUE(s.report.converged) << s.report.relative_residual;
  for (int z = 0; z < 10; ++z)
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 24; ++x) {
        const double expected = std::clamp((x - 3) / 16.0, 0.0, 1.0);
        ASSERT_NEAR(s.values[g.index(x, y, z)], expected, 1e-6) << x << " " << y << " " << z;
      }
}

// RMS error against the radial solution of concentric spheres, over the free cells.
double sphereError(int n) {
  // Inner ball of radius 0.2 (T = 1), outside radius 0.45 (T = 0), in the unit cube with n^3
  // cells, center off the grid's symmetry points. Exact: T(r) = (1/r - 1/b) / (1/a - 1/b).
  const GridSpec g = unitGrid(n, n, n);
  const double a = 0.2 * n, b = 0.45 * n;
  const glm::dvec3 c(0.5 * n + 0.31, 0.5 * n - 0.17, 0.5 * n + 0.07);
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double r = glm::length(glm::dvec3(x + 0.5, y + 0.5, z + 0.5) - c);
        if (r <= a) bc.setDirichlet(g.index(x, y, z), 1.0f);
        if (r >= b) bc.setDirichlet(g.index(x, y, z), 0.0f);
      }
  const Solution s = solveOk(g, bc);
  EXPECT_TRUE(s.report.converged);
  double sum = 0.0;
  std::size_t count = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const std::size_t i = g.index(x, y, z);
        if (bc.mask[i] != 0) continue;
        const double r = glm::length(glm::dvec3(x + 0.5, y + 0.5, z + 0.5) - c);
        const double exact = (1.0 / r - 1.0 / b) / (1.0 / a - 1.0 / b);
        sum += (s.values[i] - exact) * (s.values[i] - exact);
        ++count;
      }
  return std::sqrt(sum / static_cast<double>(count));
}

TEST(DiffusionCpu, ConcentricSpheresApproachTheRadialSolution) {
  // The staircase Dirichlet boundary moves the spheres by up to half a cell, so the error is
  // first order in h: it must shrink as the grid is refined (by about 2x per doubling), and be
  // a few percent on the coarse grids used here.
  const double e16 = sphereError(16), e24 = sphereError(24), e32 = sphereError(32);
  EXPECT_LT(e24, e16);
  EXPECT_LT(e32, e24);
  EXPECT_LT(e32, 0.7 * e16);
  EXPECT_LT(e32, 0.03);
}

// --- Convergence ---

TEST(DiffusionCpu, ConvergesOnUnalignedThinShells) {
  // One-cell-thick Dirichlet shells (the spectrum builder's matched / unmatched surface cells)
  // on grids with odd and unequal sizes: the tolerance is met, and the residual recomputed here
  // from the returned float values agrees (rounding to float adds about 1e-7).
  for (const glm::ivec3 d : {glm::ivec3(40, 40, 40), glm::ivec3(37, 29, 33)}) {
    const GridSpec g = unitGrid(d.x, d.y, d.z);
    for (unsigned seed : {1u, 2u}) {
      const BoundaryConditions bc = sphereShells(g, seed);
      const Solution s = solveOk(g, bc);
      EXPECT_TRUE(s.report.converged);
      EXPECT_LE(s.report.relative_residual, 1e-6);
      EXPECT_LE(s.report.iterations, 12) << "measured 6-8 on such shells";
      EXPECT_LE(relativeResidual(g, bc, s.values), 2e-6);
      EXPECT_EQ(s.report.levels, 7);  // 40 -> 20 -> 10 -> 5 -> 3 -> 2 -> 1; 37 -> 19 -> ... -> 1
    }
  }
}

TEST(DiffusionCpu, ConvergesOnRandomMasks) {
  // Scattered Dirichlet cells, the hardest geometry for coarse grids: every coarse cell mixes
  // free and Dirichlet children.
  const GridSpec g = unitGrid(33, 30, 27);
  for (double fraction : {0.02, 0.2}) {
    const BoundaryConditions bc = randomMask(g, fraction, 11);
    const Solution s = solveOk(g, bc);
    EXPECT_TRUE(s.report.converged) << fraction;
    EXPECT_LE(s.report.iterations, 12) << fraction;
    EXPECT_LE(relativeResidual(g, bc, s.values), 2e-6);
  }
}

TEST(DiffusionCpu, StaysWithinTheDirichletValues) {
  // Maximum principle: every free value is an average of its neighbours, so T stays within
  // [min, max] of the Dirichlet values (up to the solve's tolerance).
  const GridSpec g = unitGrid(20, 18, 16);
  BoundaryConditions bc = randomMask(g, 0.05, 3);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(0.2f, 0.7f);
  for (std::size_t i = 0; i < bc.values.size(); ++i)
    if (bc.mask[i] != 0) bc.values[i] = u(rng);
  const Solution s = solveOk(g, bc);
  for (float t : s.values) {
    ASSERT_GE(t, 0.2f - 1e-5f);
    ASSERT_LE(t, 0.7f + 1e-5f);
  }
}

TEST(DiffusionCpu, OneOrTwoThreadsGiveTheSameSolution) {
  // The plane pipeline runs every kernel on every plane once with the same inputs whatever the
  // thread count; only the order of the restriction's additions across slab faces differs, so
  // the solutions agree to rounding.
  const GridSpec g = unitGrid(48, 40, 44);
  const BoundaryConditions bc = sphereShells(g, 7);
  SolveOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const Solution a = solveOk(g, bc, one), b = solveOk(g, bc, two);
  EXPECT_EQ(a.report.iterations, b.report.iterations);
  double diff = 0.0;
  for (std::size_t i = 0; i < a.values.size(); ++i)
    diff = std::max(diff, static_cast<double>(std::fabs(a.values[i] - b.values[i])));
  EXPECT_LE(diff, 1e-6);
}

TEST(DiffusionCpu, ReusedSolverIsDeterministic) {
  // One solver, three solves: the third repeats the first bit for bit (no state leaks between
  // solves), the second differs.
  const GridSpec g = unitGrid(24, 24, 24);
  auto solver = CpuDiffusionSolver::create(g);
  ASSERT_TRUE(solver.ok());
  const BoundaryConditions a = sphereShells(g, 1), b = randomMask(g, 0.05, 2);
  Solution s1, s2, s3;
  ASSERT_TRUE((*solver)->solve(a, s1).ok());
  ASSERT_TRUE((*solver)->solve(b, s2).ok());
  ASSERT_TRUE((*solver)->solve(a, s3).ok());
  EXPECT_EQ(s1.values, s3.values);
  EXPECT_NE(s1.values, s2.values);
  EXPECT_EQ(s1.report.iterations, s3.report.iterations);
}

TEST(DiffusionCpu, OneSmoothingSweepAlsoConverges) {
  // nu = 1 is a weaker preconditioner (more iterations) for the same answer.
  const GridSpec g = unitGrid(32, 32, 32);
  const BoundaryConditions bc = sphereShells(g, 3);
  SolveOptions o1;
  o1.smoothing_sweeps = 1;
  const Solution a = solveOk(g, bc, o1), b = solveOk(g, bc);
  EXPECT_TRUE(a.report.converged);
  EXPECT_GT(a.report.iterations, b.report.iterations);
  for (std::size_t i = 0; i < a.values.size(); ++i)
    ASSERT_NEAR(a.values[i], b.values[i], 2e-5);
}

TEST(DiffusionCpu, IterationCapIsReportedNotAnError) {
  const GridSpec g = unitGrid(24, 24, 24);
  SolveOptions o;
  o.max_iterations = 2;
  const Solution s = solveOk(g, sphereShells(g, 1), o);
  EXPECT_EQ(s.report.iterations, 2);
  EXPECT_FALSE(s.report.converged);
  EXPECT_GT(s.report.relative_residual, o.tolerance);
}

TEST(DiffusionCpu, RejectsBadOptionsAndInputs) {
  const GridSpec g = unitGrid(4, 4, 4);
  SolveOptions o;
  o.tolerance = 0.0;
  EXPECT_EQ(CpuDiffusionSolver::create(g, o).error().code, ErrorCode::kInvalidArgument);
  o = {};
  o.smoothing_sweeps = 0;
  EXPECT_EQ(CpuDiffusionSolver::create(g, o).error().code, ErrorCode::kInvalidArgument);
  o = {};
  o.max_iterations = 0;
  EXPECT_EQ(CpuDiffusionSolver::create(g, o).error().code, ErrorCode::kInvalidArgument);
  o = {};
  o.threads = -1;
  EXPECT_EQ(CpuDiffusionSolver::create(g, o).error().code, ErrorCode::kInvalidArgument);
  GridSpec big = g;
  big.dims.y = kMaxCellsPerAxis + 1;
  EXPECT_EQ(CpuDiffusionSolver::create(big).error().code, ErrorCode::kLimitExceeded);

  auto solver = CpuDiffusionSolver::create(g);
  ASSERT_TRUE(solver.ok());
  const glm::dvec3 p(1.0);
  double out = 0.0;
  EXPECT_EQ((*solver)->interpolate({&p, 1}, {&out, 1}).error().code,
            ErrorCode::kInvalidArgument);  // no solution yet
  Solution s;
  BoundaryConditions wrong = BoundaryConditions::allFree(unitGrid(4, 4, 3));
  EXPECT_EQ((*solver)->solve(wrong, s).error().code, ErrorCode::kInvalidArgument);
}

// --- Interpolation ---

double quadratic(const glm::dvec3& p) {
  const double x = p.x, y = p.y, z = p.z;
  return 0.4 + 0.3 * x - 0.2 * y + 0.1 * z + 0.05 * x * x - 0.03 * x * y + 0.02 * y * z -
         0.04 * z * z + 0.01 * x * z;
}

TEST(DiffusionInterpolation, ExactForQuadraticFields) {
  // Lagrange interpolation on three centers per axis reproduces polynomials of degree <= 2 in
  // each coordinate, anywhere in the grid box (near the faces the clamped stencil extrapolates,
  // still exactly). Only the float storage of the cell values (relative 6e-8) is left.
  GridSpec g;
  g.dims = {7, 5, 9};
  g.cell_size = 0.37;
  g.origin = {-1.0, 0.5, 2.0};
  std::vector<float> v(g.cellCount());
  for (int z = 0; z < 9; ++z)
    for (int y = 0; y < 5; ++y)
      for (int x = 0; x < 7; ++x)
        v[g.index(x, y, z)] = static_cast<float>(quadratic(g.cellCenter(x, y, z)));
  std::mt19937 rng(9);
  std::vector<glm::dvec3> pts;
  for (int k = 0; k < 200; ++k) {
    glm::dvec3 p;
    for (int a = 0; a < 3; ++a) {
      std::uniform_real_distribution<double> u(g.origin[a], g.origin[a] + g.extent()[a]);
      p[a] = u(rng);
    }
    pts.push_back(p);
  }
  std::vector<double> out(pts.size());
  ASSERT_TRUE(interpolateTriquadratic(g, v, pts, out).ok());
  for (std::size_t k = 0; k < pts.size(); ++k)
    ASSERT_NEAR(out[k], quadratic(pts[k]), 2e-6);
}

TEST(DiffusionInterpolation, CellCentersAndShortAxes) {
  // At a cell center the weights are (0, 1, 0): the cell's value exactly. An axis of 2 cells is
  // linear, of 1 cell constant; outside points take the value at the nearest point of the box.
  GridSpec g;
  g.dims = {4, 2, 1};
  std::vector<float> v(g.cellCount());
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = 0.25f * static_cast<float>(i) + 1.0f;
  EXPECT_EQ(interpolateTriquadratic(g, v, g.cellCenter(2, 1, 0)), v[g.index(2, 1, 0)]);
  // y between the two centers (0.5 and 1.5): linear.
  EXPECT_NEAR(interpolateTriquadratic(g, v, {1.5, 1.0, 0.5}),
              0.5 * (v[g.index(1, 0, 0)] + v[g.index(1, 1, 0)]), 1e-12);
  // z is constant along its one cell; a point far outside is clamped to the face.
  EXPECT_NEAR(interpolateTriquadratic(g, v, {1.5, 0.5, 40.0}), v[g.index(1, 0, 0)], 1e-12);
  EXPECT_NEAR(interpolateTriquadratic(g, v, {-5.0, 0.5, 0.5}),
              interpolateTriquadratic(g, v, {0.0, 0.5, 0.5}), 1e-12);
}

TEST(DiffusionInterpolation, ChecksItsInputs) {
  const GridSpec g = unitGrid(3, 3, 3);
  std::vector<float> v(27, 0.0f), short_v(26, 0.0f);
  std::vector<glm::dvec3> pts = {{1, 1, 1}, {std::nan(""), 0, 0}};
  std::vector<double> out(2);
  EXPECT_EQ(interpolateTriquadratic(g, short_v, pts, out).error().code,
            ErrorCode::kInvalidArgument);
  Status st = interpolateTriquadratic(g, v, pts, out);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("point 1"), std::string::npos);
  std::vector<double> small(1);
  EXPECT_EQ(interpolateTriquadratic(g, v, pts, small).error().code, ErrorCode::kInvalidArgument);
}

TEST(DiffusionInterpolation, SolverInterpolatesItsLastSolution) {
  // The solver's interpolate() is the free function on the last solution: between the plates of
  // a linear profile it returns the line itself (linear fields are interpolated exactly).
  const GridSpec g = unitGrid(20, 6, 6);
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 6; ++y) {
      bc.setDirichlet(g.index(2, y, z), 0.0f);
      bc.setDirichlet(g.index(18, y, z), 1.0f);
    }
  SolveOptions o;
  o.tolerance = 1e-10;
  auto solver = CpuDiffusionSolver::create(g, o);
  ASSERT_TRUE(solver.ok());
  Solution s;
  ASSERT_TRUE((*solver)->solve(bc, s).ok());
  const std::vector<glm::dvec3> pts = {{7.3, 2.2, 4.9}, {11.05, 0.3, 0.1}};
  std::vector<double> out(2);
  ASSERT_TRUE((*solver)->interpolate(pts, out).ok());
  for (std::size_t k = 0; k < pts.size(); ++k) {
    EXPECT_NEAR(out[k], (pts[k].x - 2.5) / 16.0, 1e-6);  // centers 2.5 and 18.5
  }
}

TEST(DiffusionCpu, SweepTimingIsPositive) {
  const GridSpec g = unitGrid(16, 16, 16);
  auto solver = CpuDiffusionSolver::create(g);
  ASSERT_TRUE(solver.ok());
  Result<double> ms = (*solver)->measureSweepMs(3);
  ASSERT_TRUE(ms.ok());
  EXPECT_GT(*ms, 0.0);
  EXPECT_EQ((*solver)->sweepBytes(), 16u * 16u * 16u * 13u);
}

}  // namespace
}  // namespace coab::diffusion
