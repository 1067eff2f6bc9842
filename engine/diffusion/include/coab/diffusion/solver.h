// Multigrid volumetric diffusion (paper section 3.3.1; DESIGN.md section 5, step 3): the Laplace
// equation for T on the voxel grid with Dirichlet cells and zero-flux outer faces, solved by
// conjugate gradients preconditioned with one geometric multigrid V-cycle per iteration.
//
// The discrete problem. For every free cell i with in-grid face neighbours N(i):
//   sum_{j in N(i)} (T_j - T_i) = 0,
// where T_j of a Dirichlet neighbour is its given value (7-point Laplacian, cell-centered; a
// missing neighbour outside the grid is a zero-flux face). Written A T = b over the free cells,
// A is symmetric positive definite as soon as the grid has one Dirichlet cell: every connected
// free region then touches one (a free region with no Dirichlet neighbour is closed under
// adjacency, hence the whole grid). A grid with no Dirichlet cell at all is solved as T = 1
// everywhere (DESIGN.md: "a free region with no Dirichlet cell gets T = 1"), 0 iterations.
//
// Convergence: ||b - A T||_2 / ||b||_2 <= tolerance over the free cells, with the residual of the
// double-precision iterate computed afresh from it every iteration (not a recursively updated
// one), so the reported relative residual is the true one of the iterate. The returned values are
// that iterate rounded to float; rounding adds about 1e-7 relative residual on a 128^3 grid.
//
// The algorithm (both backends; the CPU one is the specification of the GPU kernels):
//  - PCG (Hestenes-Stiefel) on the free cells; iterate x in double, the other vectors in float,
//    dot products accumulated in double; x0 = 0 on free cells.
//  - Preconditioner: one V(nu, nu) cycle from a zero initial guess, nu = smoothing_sweeps.
//    Smoother: red-black Gauss-Seidel, color (x + y + z) mod 2; red first before the coarse
//    correction, black first after it, so the cycle is a symmetric operator (as PCG requires).
//  - Hierarchy: cell-centered coarsening, coarse cell = its 2x2x2 children (ceil on odd sizes),
//    down to one cell, which is solved exactly. A coarse cell is active when any child is; its
//    7-point operator is a scaled Galerkin aggregation of its children's: face couplings
//    beta * (sum of the fine couplings across the coarse face), beta = 1/2, and Dirichlet leaks
//    lambda * (sum of the children's leaks), lambda = 3/2 from the finest level (a Dirichlet cell's
//    value sits at its center, half a cell beyond the fine face) and 1/2 further up. These weights
//    keep the coarse correction consistent near Dirichlet cells that are not aligned to the coarse
//    grids (see docs/BENCHMARKS.md for the measurements that chose them).
//  - Transfers: trilinear prolongation (weights 3/4, 1/4 per axis, clamped at the grid faces),
//    restriction its exact transpose. Dirichlet cells get no correction (their error is zero)
//    and inactive coarse cells hold zero, so neither transfer moves values across them.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/diffusion/grid.h"

namespace coab::diffusion {

struct SolveOptions {
  double tolerance = 1e-6;   // relative residual ||b - A T|| / ||b||; in (0, 1)
  int max_iterations = 100;  // PCG iterations; in [1, 1000]
  int smoothing_sweeps = 2;  // nu: red-black sweeps before and after each coarse correction; [1, 8]
  int threads = 0;           // CPU worker threads; 0 = std::thread::hardware_concurrency()
};

// Errors: kInvalidArgument naming the option and its range.
Status validateOptions(const SolveOptions& options);

struct SolveReport {
  int iterations = 0;              // PCG iterations (updates of the iterate)
  double relative_residual = 0.0;  // ||b - A x|| / ||b|| of the double iterate; 0 when b = 0
  bool converged = false;          // relative_residual <= tolerance
  int levels = 0;                  // multigrid levels, the finest included
  double setup_ms = 0.0;           // hierarchy construction (coarse operators)
  double solve_ms = 0.0;           // the iterations (host wall clock)
  double total_ms = 0.0;           // the whole solve() call
};

// One solve's result: T per cell (grid order) and how it went.
struct Solution {
  std::vector<float> values;
  SolveReport report;
};

// A solver bound to one grid, reused for many boundary conditions (the spectrum builder solves
// once per abstraction level on the same grid); buffers and threads are allocated once. One
// thread at a time may use a solver; separate solvers are independent.
class DiffusionSolver {
 public:
  virtual ~DiffusionSolver() = default;

  const GridSpec& grid() const { return grid_; }
  const SolveOptions& options() const { return options_; }

  // Solves for T with `bc` (validated: validateBoundaryConditions). out.values is resized to the
  // cell count; Dirichlet cells get their given value. Not converging within max_iterations is
  // not an error: out.report.converged is false and the values are the last iterate.
  // Errors: those of validateBoundaryConditions; kLimitExceeded (out of memory); kGpuError (GPU).
  virtual Status solve(const BoundaryConditions& bc, Solution& out) = 0;

  // Triquadratic interpolation (coab/diffusion/interpolate.h) of the last solution at `points`
  // (world coordinates), written to out[i]. Errors: kInvalidArgument (no solution yet, sizes
  // differ, a non-finite point).
  virtual Status interpolate(std::span<const glm::dvec3> points, std::span<double> out) = 0;

  // Times one fine-grid smoothing sweep (red then black, general right-hand side) of this
  // backend, the unit of "work units" (solve time / sweep time). Median of `repeats` runs, in
  // milliseconds. Uses the solver's buffers: call it before or after a solve, not during one.
  virtual Result<double> measureSweepMs(int repeats) = 0;

 protected:
  DiffusionSolver(const GridSpec& grid, const SolveOptions& options)
      : grid_(grid), options_(options) {}
  GridSpec grid_;
  SolveOptions options_;
};

// The multithreaded CPU backend: the specification of the GPU backend.
class CpuDiffusionSolver final : public DiffusionSolver {
 public:
  // Errors: validateGrid, validateOptions; kLimitExceeded (out of memory).
  static Result<std::unique_ptr<CpuDiffusionSolver>> create(const GridSpec& grid,
                                                            const SolveOptions& options = {});
  ~CpuDiffusionSolver() override;

  Status solve(const BoundaryConditions& bc, Solution& out) override;
  Status interpolate(std::span<const glm::dvec3> points, std::span<double> out) override;
  Result<double> measureSweepMs(int repeats) override;

  // Bytes one fine sweep must move at least (read z, r, mask; write z): for bandwidth figures.
  std::uint64_t sweepBytes() const;
  int threadCount() const;

  struct Impl;

 private:
  CpuDiffusionSolver(const GridSpec& grid, const SolveOptions& options, std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// One-off CPU solve: creates a solver, solves once. Errors: those of create and solve.
Result<Solution> solveDiffusion(const GridSpec& grid, const BoundaryConditions& bc,
                                const SolveOptions& options = {});

}  // namespace coab::diffusion
