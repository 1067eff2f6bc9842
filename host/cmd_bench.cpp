// `coabstract bench ...`: performance measurements of engine kernels. Subcommands:
//   bench diffusion [--grid N] [--backend gpu|cpu|both] [--problem P] [--repeats R]
//                   [--threads T] [--json]
// The diffusion benchmark solves one synthetic problem on an N^3 grid (default 64) with the CPU
// solver, the GPU solver or both, and reports, per backend: the solve time (the whole solve()
// call, median of R runs after one warm-up), PCG iterations, the true relative residual, work
// units (solve time / time of one fine-grid smoothing sweep of the same backend, measured in the
// same run), and for the CPU the sweep's bandwidth against a STREAM-like triad measured in the
// same run (coab/diffusion/bandwidth.h). With both, the largest |T_gpu - T_cpu|.
// Problems (all unaligned to the coarse grids): shells (default: one-cell-thick sphere
// surfaces with matched / unmatched patches, as the spectrum builder makes), spheres
// (concentric, T = 1 inside, 0 outside), plates (two parallel planes), random (5% of the cells).
// With --json the last line printed is one JSON object with those figures (keys listed in
// docs/BENCHMARKS.md); exit 1 when a requested backend cannot run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "coab/diffusion/bandwidth.h"
#include "coab/diffusion/gpu_solver.h"
#include "coab/diffusion/solver.h"
#include "coab/diffusion/synthetic_problems.h"
#include "coab/gpu/context.h"
#include "commands.h"

namespace coab::host {

namespace {

using diffusion::BoundaryConditions;
using diffusion::GridSpec;
using diffusion::Solution;

struct BenchDiffusionOptions {
  int grid = 64;
  std::string backend = "both";
  std::string problem = "shells";
  int repeats = 3;
  int threads = 0;
  bool json = false;
};

BoundaryConditions makeProblem(const GridSpec& g, const std::string& kind) {
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  const int n = g.dims.x;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto center = [](int i) { return i + 0.5; };
  if (kind == "plates") {
    const int a = n / 5 + 1, b = n - n / 4;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y) {
        bc.setDirichlet(g.index(a, y, z), 0.0f);
        bc.setDirichlet(g.index(b, y, z), 1.0f);
      }
  } else if (kind == "random") {
    for (std::size_t i = 0; i < g.cellCount(); ++i) {
      if (u(rng) < 0.05) bc.setDirichlet(i, u(rng) < 0.5 ? 0.0f : 1.0f);
    }
  } else if (kind == "spheres") {
    // Concentric spheres around an off-grid center: T = 1 inside radius 0.137 n, 0 outside
    // 0.431 n.
    const double ox = 0.5 * n + 0.37, oy = 0.5 * n - 0.21, oz = 0.5 * n + 0.13;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const double cx = center(x), cy = center(y), cz = center(z);
          const double r =
              std::sqrt((cx - ox) * (cx - ox) + (cy - oy) * (cy - oy) + (cz - oz) * (cz - oz));
          if (r <= 0.137 * n) bc.setDirichlet(g.index(x, y, z), 1.0f);
          if (r >= 0.431 * n) bc.setDirichlet(g.index(x, y, z), 0.0f);
        }
  } else {
    std::vector<diffusion::CellSphere> balls, patches;
    for (int k = 0; k < 6; ++k) {
      balls.push_back({n * (0.25 + 0.5 * u(rng)), n * (0.25 + 0.5 * u(rng)),
                       n * (0.25 + 0.5 * u(rng)), n * (0.08 + 0.15 * u(rng))});
    }
    for (int k = 0; k < 10; ++k) {
      patches.push_back({n * u(rng), n * u(rng), n * u(rng), n * (0.1 + 0.2 * u(rng))});
    }
    diffusion::markSphereShells(g, balls, patches, bc);
  }
  return bc;
}

struct BackendRun {
  bool ran = false;
  Solution solution;
  double solve_ms = 0.0;  // median total_ms
  double iter_ms = 0.0;   // median solve_ms (iterations only)
  double setup_ms = 0.0;
  double sweep_ms = 0.0;
  double device_ms = -1.0;
  std::string error;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

BackendRun runBackend(diffusion::DiffusionSolver& solver, const BoundaryConditions& bc,
                      int repeats) {
  BackendRun out;
  Solution s;
  Status st = solver.solve(bc, s);  // warm-up (first-touch, pipeline caches)
  if (!st.ok()) {
    out.error = st.error().message;
    return out;
  }
  std::vector<double> total, iters, setup;
  for (int k = 0; k < repeats; ++k) {
    st = solver.solve(bc, s);
    if (!st.ok()) {
      out.error = st.error().message;
      return out;
    }
    total.push_back(s.report.total_ms);
    iters.push_back(s.report.solve_ms);
    setup.push_back(s.report.setup_ms);
  }
  Result<double> sweep = solver.measureSweepMs(std::max(5, repeats));
  if (!sweep.ok()) {
    out.error = sweep.error().message;
    return out;
  }
  out.ran = true;
  out.solution = std::move(s);
  out.solve_ms = median(total);
  out.iter_ms = median(iters);
  out.setup_ms = median(setup);
  out.sweep_ms = *sweep;
  return out;
}

template <typename T>
nlohmann::json orNull(bool have, T v) {
  return have ? nlohmann::json(v) : nlohmann::json();
}

int runBenchDiffusion(const BenchDiffusionOptions& o) {
  GridSpec grid;
  grid.dims = {o.grid, o.grid, o.grid};
  grid.cell_size = 1.0 / o.grid;
  const BoundaryConditions bc = makeProblem(grid, o.problem);
  diffusion::SolveOptions options;
  options.threads = o.threads;
  const bool want_cpu = o.backend != "gpu", want_gpu = o.backend != "cpu";

  BackendRun cpu, gpu;
  int threads = 0;
  double sweep_gbps = 0.0;
  if (want_cpu) {
    auto solver = diffusion::CpuDiffusionSolver::create(grid, options);
    if (!solver.ok()) {
      std::fprintf(stderr, "coabstract: bench diffusion: %s\n", solver.error().message.c_str());
      return kExitBadInput;
    }
    cpu = runBackend(**solver, bc, o.repeats);
    if (!cpu.ran) {
      std::fprintf(stderr, "coabstract: bench diffusion (cpu): %s\n", cpu.error.c_str());
      return kExitBadInput;
    }
    threads = (*solver)->threadCount();
    sweep_gbps = static_cast<double>((*solver)->sweepBytes()) / (cpu.sweep_ms * 1e-3) / 1e9;
  }
  std::string device;
  int gpu_batches = 0, gpu_dispatches = 0;
  if (want_gpu) {
    Result<gpu::Context*> context = gpu::defaultContext();
    if (!context.ok()) {
      if (o.backend == "gpu") {
        std::fprintf(stderr, "coabstract: bench diffusion: %s\n", context.error().message.c_str());
        return kExitBadInput;
      }
    } else {
      device = (*context)->device().name;
      auto solver = diffusion::GpuDiffusionSolver::create(**context, grid, options);
      if (!solver.ok()) {
        std::fprintf(stderr, "coabstract: bench diffusion (gpu): %s\n",
                     solver.error().message.c_str());
        if (o.backend == "gpu") return kExitBadInput;
      } else {
        gpu = runBackend(**solver, bc, o.repeats);
        if (!gpu.ran) {
          std::fprintf(stderr, "coabstract: bench diffusion (gpu): %s\n", gpu.error.c_str());
          return kExitBadInput;
        }
        gpu.device_ms = (*solver)->lastDeviceMs();
        gpu_batches = (*solver)->lastBatchCount();
        gpu_dispatches = (*solver)->lastDispatchCount();
      }
    }
  }
  double triad = 0.0;
  if (want_cpu) {
    auto t = diffusion::measureTriad(std::size_t{1} << 23, 5, threads);
    if (t.ok()) triad = t->gbps;
  }
  double diff = -1.0;
  if (cpu.ran && gpu.ran) {
    diff = 0.0;
    for (std::size_t i = 0; i < cpu.solution.values.size(); ++i) {
      diff = std::max(
          diff, static_cast<double>(std::fabs(cpu.solution.values[i] - gpu.solution.values[i])));
    }
  }

  const BackendRun& main_run = cpu.ran ? cpu : gpu;
  nlohmann::json j;
  j["bench"] = "diffusion";
  j["grid"] = o.grid;
  j["problem"] = o.problem;
  j["device"] = device.empty() ? nlohmann::json() : nlohmann::json(device);
  j["threads"] = threads;
  j["levels"] = main_run.solution.report.levels;
  j["cpu_ms"] = orNull(cpu.ran, cpu.solve_ms);
  j["gpu_ms"] = orNull(gpu.ran, gpu.solve_ms);
  j["iterations"] = main_run.solution.report.iterations;
  j["rel_residual"] = main_run.solution.report.relative_residual;
  j["converged"] = main_run.solution.report.converged;
  j["max_abs_diff_gpu_cpu"] = orNull(diff >= 0.0, diff);
  j["work_units"] = main_run.solve_ms / main_run.sweep_ms;
  j["work_units_cpu"] = orNull(cpu.ran, cpu.solve_ms / cpu.sweep_ms);
  j["work_units_gpu"] = orNull(gpu.ran, gpu.solve_ms / gpu.sweep_ms);
  j["sweep_ms_cpu"] = orNull(cpu.ran, cpu.sweep_ms);
  j["sweep_ms_gpu"] = orNull(gpu.ran, gpu.sweep_ms);
  j["sweep_gbps_cpu"] = orNull(cpu.ran, sweep_gbps);
  j["triad_gbps_cpu"] = orNull(cpu.ran && triad > 0.0, triad);
  j["sweep_over_triad_cpu"] = orNull(cpu.ran && triad > 0.0, sweep_gbps / triad);
  j["cpu_setup_ms"] = orNull(cpu.ran, cpu.setup_ms);
  j["cpu_iterations_ms"] = orNull(cpu.ran, cpu.iter_ms);
  j["gpu_iterations"] = orNull(gpu.ran, gpu.solution.report.iterations);
  j["gpu_rel_residual"] = orNull(gpu.ran, gpu.solution.report.relative_residual);
  j["gpu_device_ms"] = orNull(gpu.ran && gpu.device_ms >= 0.0, gpu.device_ms);
  j["gpu_batches"] = orNull(gpu.ran, gpu_batches);
  j["gpu_dispatches"] = orNull(gpu.ran, gpu_dispatches);

  if (o.json) {
    std::cout << j.dump() << "\n";
    return kExitOk;
  }
  std::printf("diffusion %d^3 (%s), %d levels\n", o.grid, o.problem.c_str(),
              main_run.solution.report.levels);
  if (cpu.ran) {
    std::printf(
        "  cpu (%d threads): %.1f ms (setup %.1f, iterations %.1f), %d iterations, "
        "residual %.2e, %.1f work units\n",
        threads, cpu.solve_ms, cpu.setup_ms, cpu.iter_ms, cpu.solution.report.iterations,
        cpu.solution.report.relative_residual, cpu.solve_ms / cpu.sweep_ms);
    std::printf("  cpu sweep: %.3f ms, %.2f GB/s; triad %.2f GB/s (sweep/triad %.2f)\n",
                cpu.sweep_ms, sweep_gbps, triad, triad > 0.0 ? sweep_gbps / triad : 0.0);
  }
  if (gpu.ran) {
    std::printf(
        "  gpu (%s): %.1f ms (device %.1f), %d iterations, residual %.2e, %.1f work "
        "units, sweep %.3f ms, %d batches, %d dispatches\n",
        device.c_str(), gpu.solve_ms, gpu.device_ms, gpu.solution.report.iterations,
        gpu.solution.report.relative_residual, gpu.solve_ms / gpu.sweep_ms, gpu.sweep_ms,
        gpu_batches, gpu_dispatches);
  } else if (want_gpu) {
    std::printf("  gpu: not run (no usable Vulkan device)\n");
  }
  if (diff >= 0.0) std::printf("  max |T_gpu - T_cpu| = %.2e\n", diff);
  return kExitOk;
}

}  // namespace

void addBenchCommand(CLI::App& app, Action& run) {
  CLI::App* bench = app.add_subcommand("bench", "Measure the performance of engine kernels");
  bench->require_subcommand(1);
  auto options = std::make_shared<BenchDiffusionOptions>();
  CLI::App* cmd = bench->add_subcommand(
      "diffusion", "Multigrid diffusion solve (paper 3.3.1) on the CPU and the GPU");
  cmd->add_option("--grid", options->grid, "Cells per axis of the cubic grid")
      ->check(CLI::Range(8, diffusion::kMaxCellsPerAxis));
  cmd->add_option("--backend", options->backend, "gpu, cpu or both")
      ->check(CLI::IsMember({"gpu", "cpu", "both"}));
  cmd->add_option("--problem", options->problem, "shells, spheres, plates or random")
      ->check(CLI::IsMember({"shells", "spheres", "plates", "random"}));
  cmd->add_option("--repeats", options->repeats, "Timed solves per backend (median)")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--threads", options->threads, "CPU threads (0: all)")->check(CLI::Range(0, 64));
  cmd->add_flag("--json", options->json, "One JSON object (the last line printed)");
  cmd->callback([options, &run] { run = [options] { return runBenchDiffusion(*options); }; });
}

}  // namespace coab::host
