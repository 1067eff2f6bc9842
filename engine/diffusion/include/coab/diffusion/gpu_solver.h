// The GPU backend of the multigrid diffusion: the algorithm of coab/diffusion/solver.h as GLSL
// compute kernels (compute_shaders/diffusion_*.comp) on the engine's Vulkan runtime. The CPU
// backend is its specification: same hierarchy, same smoother order, same cycle, same PCG
// formulas, so the two agree to about 1e-7 (tests require 1e-4).
//
// Execution: the hierarchy build and every iteration run on the device. Iterations are recorded
// in command batches of `iterations_per_batch`; each kernel reads the solver state (alpha, beta,
// the converged flag) from a device buffer, and once the device-side convergence test has passed
// every later kernel returns at once, so recorded iterations past convergence change nothing.
// After each batch the host reads back the 96-byte state (stopped? iteration count); the
// solution is read back once, at the end. With the defaults a 64^3 to 256^3 solve converges
// within the first batch: one submission, one state readback, one solution readback. Dot
// products are two-pass deterministic reductions on the device (one partial per workgroup, summed
// in a fixed order; then one workgroup sums the partials in a fixed order).
//
// Requirements: shaderFloat64 (the iterate is double), bindings of 8 * cells bytes (128 MiB for
// 256^3), at least 9 storage buffers per stage and 256-invocation workgroups. Missing ones give
// kUnsupported, and callers use the CPU backend.
#pragma once

#include <memory>
#include <span>

#include "coab/core/result.h"
#include "coab/diffusion/solver.h"
#include "coab/gpu/context.h"

namespace coab::diffusion {

struct GpuSolverTuning {
  int iterations_per_batch = 4;    // PCG iterations recorded per command batch; [1, 64]
  int first_batch_iterations = 8;  // iterations in the first batch (which also builds the
                                   // hierarchy and starts PCG); [1, 64]
};

class GpuDiffusionSolver final : public DiffusionSolver {
 public:
  // Builds the pipelines and allocates the device buffers for `grid`.
  // Errors: validateGrid, validateOptions; kInvalidArgument (tuning out of range);
  // kUnsupported (no shaderFloat64, bindings or storage buffers too small); kGpuError.
  static Result<std::unique_ptr<GpuDiffusionSolver>> create(const gpu::Context& context,
                                                            const GridSpec& grid,
                                                            const SolveOptions& options = {},
                                                            const GpuSolverTuning& tuning = {});
  ~GpuDiffusionSolver() override;

  Status solve(const BoundaryConditions& bc, Solution& out) override;
  // Interpolates on the device from the device-resident solution (one dispatch, one readback).
  Status interpolate(std::span<const glm::dvec3> points, std::span<double> out) override;
  // Median over `repeats` of the device time (timestamps) of one red and one black fine pass;
  // wall clock of a one-sweep batch where the device has no timestamps.
  Result<double> measureSweepMs(int repeats) override;

  // Device time of the last solve's batches (timestamps), -1 when the device has none.
  double lastDeviceMs() const;
  // Command batches and dispatches of the last solve.
  int lastBatchCount() const;
  int lastDispatchCount() const;

  struct Impl;

 private:
  GpuDiffusionSolver(const GridSpec& grid, const SolveOptions& options, std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace coab::diffusion
