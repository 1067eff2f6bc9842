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
//
//   bench scoring [--pool N] [--points N] [--backend gpu|cpu|both] [--threads T] [--samples S]
//                 [--seed S] [--json]
// The scoring benchmark (paper eq. 2 and 3, coab/abstraction/scoring.h) scores one synthetic
// level: N points sampled area-uniformly on the six boxes of a chair-like model in a unit-diagonal
// frame (R_i = 0.05 times the diagonal of the point's box for half of them, 0.05 for the others,
// random impacts), and a pool of random boxes, triangular prisms, cylinders and cones (sizes
// 0.05-0.8, random orientations) placed at random points, as the builder draws them. It reports,
// per backend: setPoints time, scoring time (median of R runs after a warm-up) and candidates x
// points per second; with both, the largest relative score difference (outside the CPU's
// borderline bounds) and whether the best candidates agree.
//
//   bench coabstraction [--models N] [--levels N] [--relative paper|anchored]
//                       [--normalize collection|fixed] [--input histograms|distances]
//                       [--clusters C] [--threads T] [--seed S] [--max-generations G]
//                       [--paper-literal] [--json]
// The co-abstraction benchmark (paper section 4.1, coab/coabstraction/entropy.h, optimizer.h)
// makes a synthetic collection of N models of `levels` levels each in ceil(N / 5) clusters of
// similar shapes (coab/coabstraction/synthetic_collection.h; not timed), builds the objective
// from AD histograms of its signature points (--input histograms: the work once spectra and
// their histograms exist, eq. 7 distances included) or from the distances directly, and
// searches the levels the way the collection pipeline does (method auto: exhaustive up to 10^6
// combinations, else the genetic search). Where the level space is small it also times the
// genetic search and says whether it found the exhaustive optimum. --max-generations caps the
// genetic search and --paper-literal turns its three additions off (optimizer.h), to measure
// their cost. It reports build_ms,
// optimize_ms, total_ms (build + optimize), the method, generations and evaluations; with
// --json the last line is one JSON object (docs/BENCHMARKS.md).
//
//   bench render [--instances N] [--width W] [--height H] [--backend all|gpu|march-cpu|cpu]
//                [--resolution R] [--repeats K] [--threads T] [--json]
// The render benchmark (DESIGN.md section 8) draws a synthetic scene of N instances (default 100)
// of four small built-in spectra (a box with a hole, a house, a blended box and cylinder, a
// truncated cone), on a grid in the xz plane, each turned about y and scaled, framed by
// render::frameBounds, at W x H (default 1280 x 720), on each backend: the GPU ray marcher (when
// a Vulkan device can run it), its CPU twin (march-cpu) and the Embree reference on a
// tessellation at R cells per geometry (default 256; timed with and without the tessellation and
// Embree build). Per backend it reports the frame time with full shading (soft or hard shadows
// and AO; median of K frames after one warm-up, K = 3 by default; march-cpu: one frame), the frame
// time of primary rays alone (shadows and AO off), and rays per second = pixels / that primary
// frame time, so the marcher and Embree are compared on the same rays in the same run. Where
// both ran, it also reports the fraction of the pixels away from silhouettes where the marcher
// and Embree agree (depth within 1% of the instance's diagonal, normals within 5 degrees).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "coab/abstraction/scoring.h"
#include "coab/abstraction/synthetic_scoring.h"
#include "coab/coabstraction/entropy.h"
#include "coab/coabstraction/optimizer.h"
#include "coab/coabstraction/synthetic_collection.h"
#include "coab/core/random.h"
#include "coab/diffusion/bandwidth.h"
#include "coab/diffusion/gpu_solver.h"
#include "coab/diffusion/solver.h"
#include "coab/diffusion/synthetic_problems.h"
#include "coab/gpu/context.h"
#include "coab/implicit/spectrum.h"
#include "coab/implicit/subvolume.h"
#include "coab/implicit/tessellate.h"
#include "coab/render/camera.h"
#include "coab/render/gpu_raymarch.h"
#include "coab/render/reference_renderer.h"
#include "coab/render/render_scene.h"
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

// ---------------------------------------------------------------------------------------------
// bench scoring

struct BenchScoringOptions {
  int pool = 50000;
  int points = 20000;
  std::string backend = "both";
  int threads = 0;
  int samples = 64;
  int repeats = 3;
  std::uint64_t seed = 1;
  bool json = false;
};

using abstraction::CandidateScore;
using abstraction::ScoringPoints;
using implicit::Primitive;

// The chair-like model: seat, back and four legs, as (centre, half extents), in a frame whose
// bounding box has diagonal 1 (the boxes span [-0.3, 0.3] x [-0.3, 0.3] x [-0.4, 0.45], scaled).
using BenchBox = abstraction::SyntheticBox;

std::vector<BenchBox> chairBoxes() {
  std::vector<BenchBox> boxes = {
      {{0.0, 0.0, 0.0}, {0.3, 0.3, 0.03}},          // seat
      {{0.0, 0.27, 0.24}, {0.3, 0.03, 0.21}},       // back
      {{-0.26, -0.26, -0.22}, {0.03, 0.03, 0.19}},  // legs
      {{0.26, -0.26, -0.22}, {0.03, 0.03, 0.19}},  {{-0.26, 0.26, -0.22}, {0.03, 0.03, 0.19}},
      {{0.26, 0.26, -0.22}, {0.03, 0.03, 0.19}},
  };
  glm::dvec3 lo(1e9), hi(-1e9);
  for (const BenchBox& b : boxes) {
    lo = glm::min(lo, b.center - b.half);
    hi = glm::max(hi, b.center + b.half);
  }
  const double scale = 1.0 / glm::length(hi - lo);
  const glm::dvec3 mid = 0.5 * (lo + hi);
  for (BenchBox& b : boxes) {
    b.center = (b.center - mid) * scale;
    b.half *= scale;
  }
  return boxes;
}

ScoringPoints benchPoints(int count, Rng& rng) {
  const std::vector<BenchBox> boxes = chairBoxes();
  const abstraction::BoxSurfaceSampler sampler(boxes);
  ScoringPoints p;
  double impact_sum = 0.0;
  for (int i = 0; i < count; ++i) {
    std::size_t box = 0;
    p.positions.push_back(sampler.sample(rng, &box));
    p.radius.push_back(rng.uniform() < 0.5 ? 0.05 * 2.0 * glm::length(boxes[box].half) : 0.05);
    p.impact.push_back(rng.uniform(0.01, 1.0));
    impact_sum += p.impact.back();
  }
  for (double& w : p.impact)
    w /= impact_sum;
  return p;
}

// Candidates of the four types in turn at random points, sizes in [0.025, 0.4].
std::vector<Primitive> benchPool(int count, const ScoringPoints& points, Rng& rng) {
  std::vector<Primitive> pool;
  pool.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const glm::dvec3 at = points.positions[rng.below(points.size())];
    pool.push_back(abstraction::randomPrimitive(i % 4, at, 0.025, 0.4, rng));
  }
  return pool;
}

struct ScoringRun {
  bool ran = false;
  double set_ms = 0.0;
  double score_ms = 0.0;
  std::vector<CandidateScore> scores;
  std::string error;
};

ScoringRun runScorer(abstraction::CandidateScorer& scorer, const ScoringPoints& points,
                     const std::vector<Primitive>& pool, int repeats) {
  using Clock = std::chrono::steady_clock;
  ScoringRun out;
  out.scores.resize(pool.size());
  const auto t0 = Clock::now();
  Status st = scorer.setPoints(points);
  out.set_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!st.ok()) {
    out.error = st.error().message;
    return out;
  }
  std::vector<double> times;
  for (int r = 0; r <= repeats; ++r) {  // run 0 is the warm-up
    const auto t1 = Clock::now();
    st = scorer.score(pool, out.scores);
    if (!st.ok()) {
      out.error = st.error().message;
      return out;
    }
    if (r > 0)
      times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
  }
  out.score_ms = median(times);
  out.ran = true;
  return out;
}

int runBenchScoring(const BenchScoringOptions& o) {
  Rng rng(o.seed);
  const ScoringPoints points = benchPoints(o.points, rng);
  const std::vector<Primitive> pool = benchPool(o.pool, points, rng);
  abstraction::ScoringOptions options;
  options.threads = o.threads;
  options.coverage_samples = o.samples;
  const bool want_cpu = o.backend != "gpu", want_gpu = o.backend != "cpu";
  const double pairs = static_cast<double>(o.pool) * o.points;

  ScoringRun cpu, gpu;
  int threads = o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency());
  if (want_cpu) {
    auto scorer = abstraction::createCpuScorer(options);
    if (!scorer.ok()) {
      std::fprintf(stderr, "coabstract: bench scoring: %s\n", scorer.error().message.c_str());
      return kExitBadInput;
    }
    cpu = runScorer(**scorer, points, pool, o.repeats);
    if (!cpu.ran) {
      std::fprintf(stderr, "coabstract: bench scoring (cpu): %s\n", cpu.error.c_str());
      return kExitBadInput;
    }
  }
  std::string device;
  if (want_gpu) {
    Result<gpu::Context*> context = gpu::defaultContext();
    if (!context.ok()) {
      if (o.backend == "gpu") {
        std::fprintf(stderr, "coabstract: bench scoring: %s\n", context.error().message.c_str());
        return kExitBadInput;
      }
    } else {
      device = (*context)->device().name;
      auto scorer = abstraction::createGpuScorer(**context, options);
      if (!scorer.ok()) {
        std::fprintf(stderr, "coabstract: bench scoring (gpu): %s\n",
                     scorer.error().message.c_str());
        if (o.backend == "gpu") return kExitBadInput;
      } else {
        gpu = runScorer(**scorer, points, pool, o.repeats);
        if (!gpu.ran) {
          std::fprintf(stderr, "coabstract: bench scoring (gpu): %s\n", gpu.error.c_str());
          return kExitBadInput;
        }
      }
    }
  }
  // Agreement: the relative difference of each score from the CPU's [score_lo, score_hi] (1e-9
  // absolute floor, as in scoring.h).
  double max_rel = -1.0;
  int mismatches = 0;
  bool same_best = false;
  if (cpu.ran && gpu.ran) {
    max_rel = 0.0;
    for (std::size_t i = 0; i < pool.size(); ++i) {
      const CandidateScore& c = cpu.scores[i];
      const double g = gpu.scores[i].score;
      const double lo = std::min(c.score, c.score_lo), hi = std::max(c.score, c.score_hi);
      const double out_by = g < lo ? lo - g : (g > hi ? g - hi : 0.0);
      const double rel = out_by / std::max(std::fabs(c.score), 1e-9);
      if (rel > 1e-4) ++mismatches;
      max_rel = std::max(max_rel, rel);
    }
    const int bc = abstraction::bestCandidate(cpu.scores),
              bg = abstraction::bestCandidate(gpu.scores);
    same_best = bc == bg;
  }
  const int best = abstraction::bestCandidate(cpu.ran ? cpu.scores : gpu.scores);
  const ScoringRun& main_run = cpu.ran ? cpu : gpu;

  nlohmann::json j;
  j["bench"] = "scoring";
  j["pool"] = o.pool;
  j["points"] = o.points;
  j["coverage_samples"] = o.samples;
  j["device"] = device.empty() ? nlohmann::json() : nlohmann::json(device);
  j["threads"] = threads;
  j["cpu_ms"] = orNull(cpu.ran, cpu.score_ms);
  j["gpu_ms"] = orNull(gpu.ran, gpu.score_ms);
  j["cpu_set_points_ms"] = orNull(cpu.ran, cpu.set_ms);
  j["gpu_set_points_ms"] = orNull(gpu.ran, gpu.set_ms);
  j["cpu_pairs_per_s"] = orNull(cpu.ran, pairs / (cpu.score_ms * 1e-3));
  j["gpu_pairs_per_s"] = orNull(gpu.ran, pairs / (gpu.score_ms * 1e-3));
  j["max_rel_diff"] = orNull(max_rel >= 0.0, max_rel);
  j["mismatches"] = orNull(max_rel >= 0.0, mismatches);
  j["same_best"] = orNull(max_rel >= 0.0, same_best);
  j["best"] = best;
  j["best_score"] = best >= 0 ? main_run.scores[static_cast<std::size_t>(best)].score : 0.0;
  if (o.json) {
    std::cout << j.dump() << "\n";
    return kExitOk;
  }
  std::printf("scoring: %d candidates x %d points, %d coverage samples\n", o.pool, o.points,
              o.samples);
  if (cpu.ran) {
    std::printf("  cpu (%d threads): setPoints %.1f ms, score %.1f ms, %.3g pairs/s\n", threads,
                cpu.set_ms, cpu.score_ms, pairs / (cpu.score_ms * 1e-3));
  }
  if (gpu.ran) {
    std::printf("  gpu (%s): setPoints %.1f ms, score %.1f ms, %.3g pairs/s\n", device.c_str(),
                gpu.set_ms, gpu.score_ms, pairs / (gpu.score_ms * 1e-3));
  } else if (want_gpu) {
    std::printf("  gpu: not run\n");
  }
  if (max_rel >= 0.0) {
    std::printf("  max relative difference %.2e (%d over 1e-4), same best: %s\n", max_rel,
                mismatches, same_best ? "yes" : "no");
  }
  if (best >= 0) {
    std::printf("  best: candidate %d, score %.6g\n", best,
                main_run.scores[static_cast<std::size_t>(best)].score);
  }
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// bench coabstraction

struct BenchCoabstractionOptions {
  int models = 10;
  int levels = 12;
  std::string relative = coabstraction::relativeTermName(coabstraction::EntropyOptions{}.relative);
  std::string normalize =
      coabstraction::normalizationName(coabstraction::EntropyOptions{}.normalization);
  std::string input = "histograms";
  int clusters = 0;  // 0: ceil(models / 5)
  int threads = 0;
  std::uint64_t seed = 1;
  int max_generations = 1000;
  bool paper_literal = false;
  bool json = false;
};

int runBenchCoabstraction(const BenchCoabstractionOptions& o) {
  using Clock = std::chrono::steady_clock;
  using namespace coabstraction;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const bool paper = o.relative == "paper";
  const bool histograms = o.input == "histograms";
  SyntheticCollectionOptions so;
  so.models = o.models;
  so.min_levels = so.max_levels = o.levels;
  so.clusters = o.clusters > 0 ? std::min(o.clusters, o.models) : (o.models + 4) / 5;
  so.pair_tables = paper && !histograms;
  so.seed = o.seed;
  const auto t0 = Clock::now();
  Result<SyntheticCollection> synth = makeSyntheticCollection(so);
  if (!synth.ok()) {
    std::fprintf(stderr, "coabstract: bench coabstraction: %s\n", synth.error().message.c_str());
    return kExitBadInput;
  }
  std::vector<ModelEntropyInput> inputs;
  if (histograms) inputs = syntheticModelInputs(*synth);
  const double synth_ms = ms(t0, Clock::now());

  EntropyOptions eo;
  eo.relative = paper ? RelativeTerm::kPaper : RelativeTerm::kAnchored;
  eo.normalization = o.normalize == "fixed" ? Normalization::kFixed : Normalization::kCollection;
  eo.threads = o.threads;
  const auto t1 = Clock::now();
  Result<CoabstractionObjective> objective =
      histograms ? CoabstractionObjective::build(inputs, eo)
                 : CoabstractionObjective::buildFromDistances(synth->individual,
                                                              std::move(synth->distances), eo);
  const double build_ms = ms(t1, Clock::now());
  if (!objective.ok()) {
    std::fprintf(stderr, "coabstract: bench coabstraction: %s\n",
                 objective.error().message.c_str());
    return kExitBadInput;
  }
  inputs.clear();

  OptimizerOptions oo;
  oo.seed = o.seed;
  oo.genetic.max_generations = o.max_generations;
  if (o.paper_literal) {
    oo.genetic.distinct_children = false;
    oo.genetic.restarts = 0;
    oo.genetic.polish = false;
  }
  const auto t2 = Clock::now();
  Result<OptimizerResult> best = optimizeLevels(*objective, oo);
  const double optimize_ms = ms(t2, Clock::now());
  if (!best.ok()) {
    std::fprintf(stderr, "coabstract: bench coabstraction: %s\n", best.error().message.c_str());
    return kExitBadInput;
  }
  // Where the search was exhaustive, the genetic search on the same objective, for comparison.
  double genetic_ms = -1.0;
  Result<OptimizerResult> genetic = *best;
  if (best->method == SearchMethod::kExhaustive) {
    oo.method = SearchMethod::kGenetic;
    const auto t3 = Clock::now();
    genetic = optimizeLevels(*objective, oo);
    genetic_ms = ms(t3, Clock::now());
    if (!genetic.ok()) {
      std::fprintf(stderr, "coabstract: bench coabstraction: %s\n",
                   genetic.error().message.c_str());
      return kExitBadInput;
    }
  }
  const bool compared = genetic_ms >= 0.0;
  const bool matches = compared && genetic->total == best->total;
  double space_log10 = 0.0;
  for (int i = 0; i < objective->modelCount(); ++i)
    space_log10 += std::log10(static_cast<double>(objective->levelCount(i)));
  const int threads = o.threads > 0
                          ? o.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const EntropyTerms terms = objective->terms(best->levels);

  nlohmann::json j;
  j["bench"] = "coabstraction";
  j["models"] = o.models;
  j["levels"] = o.levels;
  j["relative"] = o.relative;
  j["normalize"] = o.normalize;
  j["input"] = o.input;
  j["clusters"] = so.clusters;
  j["threads"] = threads;
  j["level_space_log10"] = space_log10;
  j["paper_literal"] = o.paper_literal;
  j["restarts"] = best->restarts;
  j["polish_evaluations"] = best->polish_evaluations;
  j["synthetic_ms"] = synth_ms;
  j["build_ms"] = build_ms;
  j["optimize_ms"] = optimize_ms;
  j["total_ms"] = build_ms + optimize_ms;
  j["method"] = searchMethodName(best->method);
  j["generations"] = best->generations;
  j["evaluations"] = best->evaluations;
  j["total"] = best->total;
  j["individual"] = terms.individual;
  j["relative_term"] = terms.relative;
  j["mutual"] = terms.mutual;
  j["genetic_ms"] = orNull(compared, genetic_ms);
  j["genetic_total"] = orNull(compared, compared ? genetic->total : 0.0);
  j["genetic_matches_exhaustive"] = orNull(compared, matches);
  j["evaluate_us"] =
      optimize_ms * 1e3 / static_cast<double>(std::max<std::uint64_t>(1, best->evaluations));
  std::printf(
      "coabstraction: %d models x %d levels (%s, %s, from %s, %d threads): build %.1f ms, "
      "%s search %.1f ms (%d generations, %llu evaluations), total %.1f ms; H^t %.6g\n",
      o.models, o.levels, o.relative.c_str(), o.normalize.c_str(), o.input.c_str(), threads,
      build_ms, searchMethodName(best->method).c_str(), optimize_ms, best->generations,
      static_cast<unsigned long long>(best->evaluations), build_ms + optimize_ms, best->total);
  if (compared) {
    std::printf("  genetic search: %.1f ms, H^t %.6g (%s the exhaustive optimum)\n", genetic_ms,
                genetic->total, matches ? "equals" : "above");
  }
  if (o.json) std::cout << j.dump() << "\n";
  return kExitOk;
}

// ---------------------------------------------------------------------------------------------
// bench render

struct BenchRenderOptions {
  int instances = 100;
  int width = 1280;
  int height = 720;
  std::string backend = "all";
  int resolution = render::kDefaultReferenceResolution;
  int repeats = 3;
  int threads = 0;
  bool json = false;
};

implicit::Element benchElement(const Primitive& p, implicit::Sign sign, double blend) {
  implicit::Element e;
  e.subvolume = implicit::Subvolume::fromPrimitive(p);
  e.sign = sign;
  e.blend_radius = blend;
  return e;
}

// The four built-in spectra (frame = model units, y up), two levels each but the cone.
std::vector<implicit::Spectrum> benchSpectra() {
  using implicit::Frame;
  using implicit::Sign;
  Frame up_axis;  // local z along world y
  up_axis.axes[0] = {1.0, 0.0, 0.0};
  up_axis.axes[1] = {0.0, 0.0, -1.0};
  up_axis.axes[2] = {0.0, 1.0, 0.0};
  std::vector<implicit::Spectrum> out(4);
  // A box with a hole through it.
  out[0].source = "bench: box with hole";
  out[0].levels.push_back(
      {{benchElement(Primitive::box({}, {0.35, 0.3, 0.25}), Sign::kPositive, 0.0)}});
  out[0].levels.push_back(
      {{benchElement(Primitive::cylinder({}, 0.12, 0.4), Sign::kNegative, 0.0)}});
  // A house: a box and a prism roof.
  out[1].source = "bench: house";
  out[1].levels.push_back(
      {{benchElement(Primitive::box({}, {0.3, 0.2, 0.25}), Sign::kPositive, 0.0)}});
  out[1].levels.push_back({{benchElement(
      Primitive::triangularPrism(
          {}, {glm::dvec2(-0.35, 0.2), glm::dvec2(0.35, 0.2), glm::dvec2(0.0, 0.45)}, 0.25),
      Sign::kPositive, 0.0)}});
  // A box with a cylinder on top, blended.
  out[2].source = "bench: blended box and cylinder";
  out[2].levels.push_back(
      {{benchElement(Primitive::box({}, {0.3, 0.15, 0.3}), Sign::kPositive, 0.0)}});
  Frame column = up_axis;
  column.origin = {0.0, 0.3, 0.0};
  out[2].levels.push_back(
      {{benchElement(Primitive::cylinder(column, 0.12, 0.2), Sign::kPositive, 0.08)}});
  // A truncated cone.
  out[3].source = "bench: cone";
  out[3].levels.push_back(
      {{benchElement(Primitive::truncatedCone(up_axis, 0.3, 0.1, 0.3), Sign::kPositive, 0.0)}});
  for (implicit::Spectrum& s : out) {
    Result<implicit::AbstractionGeometry> g = implicit::geometryAtLevel(s, s.levelCount());
    if (g.ok()) s.bbox = g->bounds();
  }
  return out;
}

// N instances on a square grid (spacing 1.2) in the xz plane, turned and scaled.
implicit::Scene benchScene(int instances) {
  implicit::Scene scene;
  scene.spectra = benchSpectra();
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(instances))));
  for (int i = 0; i < instances; ++i) {
    implicit::SceneInstance inst;
    inst.spectrum = static_cast<std::uint32_t>(i % 4);
    inst.level = scene.spectra[inst.spectrum].levelCount();
    inst.scale = 0.8 + 0.1 * (i % 5);
    const double a = (37.0 * i) * std::numbers::pi / 180.0;
    inst.rotation = glm::dmat3(1.0);
    inst.rotation[0] = {std::cos(a), 0.0, -std::sin(a)};
    inst.rotation[2] = {std::sin(a), 0.0, std::cos(a)};
    inst.translation = {1.2 * (i % columns), 0.0, -1.2 * (i / columns)};
    scene.instances.push_back(inst);
  }
  return scene;
}

// The fraction of pixels away from silhouettes (3 x 3 neighbourhoods of one instance in both)
// where depth agrees within 1% of the instance's diagonal and normals within 5 degrees.
double agreement(const render::RenderScene& rs, const render::RenderBuffers& a,
                 const render::RenderBuffers& b) {
  std::size_t interior = 0, agree = 0;
  const double cos_tol = std::cos(5.0 * std::numbers::pi / 180.0);
  for (int y = 1; y + 1 < a.height; ++y) {
    for (int x = 1; x + 1 < a.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * a.width + x;
      const std::uint32_t id = a.instance[i];
      if (id == render::kNoInstance) continue;
      bool inside = true;
      for (int dy = -1; dy <= 1 && inside; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const std::size_t j = static_cast<std::size_t>(y + dy) * a.width + (x + dx);
          if (a.instance[j] != id || b.instance[j] != id) inside = false;
        }
      }
      if (!inside) continue;
      ++interior;
      const mesh::Aabb& box = rs.instances[id].world_bounds;
      const double diag = glm::length(box.max - box.min);
      const bool depth_ok = std::fabs(static_cast<double>(a.depth[i]) - b.depth[i]) <= 0.01 * diag;
      const bool normal_ok = glm::dot(a.normal[i], b.normal[i]) >= cos_tol;
      if (depth_ok && normal_ok) ++agree;
    }
  }
  return interior ? static_cast<double>(agree) / static_cast<double>(interior) : 0.0;
}

struct RenderRun {
  bool ran = false;
  double full_ms = 0.0;     // median frame with shadows and AO
  double primary_ms = 0.0;  // median frame of primary rays only
  render::RenderBuffers buffers;
  std::string error;
};

// Times `frame(full)` (full = shadows and AO on): one warm-up of each kind, then the median of
// `repeats`.
template <typename Frame>
RenderRun timeFrames(Frame frame, int repeats) {
  using Clock = std::chrono::steady_clock;
  RenderRun out;
  for (const bool full : {false, true}) {
    std::vector<double> times;
    for (int r = 0; r <= repeats; ++r) {
      if (r == 0 && repeats == 1) continue;  // a single timed frame: no warm-up
      const auto t0 = Clock::now();
      Result<render::RenderBuffers> b = frame(full);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (!b.ok()) {
        out.error = b.error().message;
        return out;
      }
      if (r > 0) times.push_back(ms);
      if (!full) out.buffers = std::move(b).value();
    }
    (full ? out.full_ms : out.primary_ms) = median(times);
  }
  out.ran = true;
  return out;
}

int runBenchRender(const BenchRenderOptions& o) {
  const implicit::Scene scene = benchScene(o.instances);
  if (Status s = implicit::validateScene(scene); !s.ok()) {
    std::fprintf(stderr, "coabstract: bench render: %s\n", s.error().message.c_str());
    return kExitBadInput;
  }
  Result<render::RenderScene> rs = render::buildRenderScene(scene, render::LevelChoice{});
  if (!rs.ok()) {
    std::fprintf(stderr, "coabstract: bench render: %s\n", rs.error().message.c_str());
    return kExitBadInput;
  }
  const render::Camera camera =
      render::frameBounds(rs->bounds, static_cast<double>(o.width) / o.height);
  const double pixels = static_cast<double>(o.width) * o.height;
  const bool want_gpu = o.backend == "all" || o.backend == "gpu";
  const bool want_march = o.backend == "all" || o.backend == "march-cpu";
  const bool want_cpu = o.backend == "all" || o.backend == "cpu";
  const int threads = o.threads > 0
                          ? o.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  render::MarchOptions mo;
  mo.width = o.width;
  mo.height = o.height;
  mo.threads = o.threads;
  auto marchOptions = [&](bool full) {
    render::MarchOptions m = mo;
    m.shadows = m.ambient_occlusion = full;
    return m;
  };

  RenderRun gpu, march, cpu;
  std::string device;
  if (want_gpu) {
    Result<gpu::Context*> context = gpu::defaultContext();
    if (!context.ok()) {
      if (o.backend == "gpu") {
        std::fprintf(stderr, "coabstract: bench render: %s\n", context.error().message.c_str());
        return kExitBadInput;
      }
    } else {
      device = (*context)->device().name;
      Result<render::GpuRayMarcher> marcher = render::GpuRayMarcher::create(**context);
      if (!marcher.ok()) {
        std::fprintf(stderr, "coabstract: bench render (gpu): %s\n",
                     marcher.error().message.c_str());
        if (o.backend == "gpu") return kExitBadInput;
      } else {
        gpu = timeFrames(
            [&](bool full) { return marcher->render(*rs, camera, marchOptions(full)); }, o.repeats);
        if (!gpu.ran) {
          std::fprintf(stderr, "coabstract: bench render (gpu): %s\n", gpu.error.c_str());
          return kExitBadInput;
        }
      }
    }
  }
  if (want_march) {
    march =
        timeFrames([&](bool full) { return render::marchCpu(*rs, camera, marchOptions(full)); }, 1);
    if (!march.ran) {
      std::fprintf(stderr, "coabstract: bench render (march-cpu): %s\n", march.error.c_str());
      return kExitBadInput;
    }
  }
  render::ReferenceStats stats;
  if (want_cpu) {
    render::ReferenceBuildOptions bo;
    bo.resolution = o.resolution;
    bo.threads = o.threads;
    Result<render::ReferenceScene> ref = render::ReferenceScene::build(*rs, bo);
    if (!ref.ok()) {
      std::fprintf(stderr, "coabstract: bench render (cpu): %s\n", ref.error().message.c_str());
      return kExitBadInput;
    }
    stats = ref->stats();
    render::ReferenceOptions ro;
    ro.width = o.width;
    ro.height = o.height;
    ro.threads = o.threads;
    cpu = timeFrames(
        [&](bool full) {
          render::ReferenceOptions r = ro;
          r.shadows = r.ambient_occlusion = full;
          return ref->render(camera, r);
        },
        o.repeats);
    if (!cpu.ran) {
      std::fprintf(stderr, "coabstract: bench render (cpu): %s\n", cpu.error.c_str());
      return kExitBadInput;
    }
  }
  const render::RenderBuffers* marched =
      gpu.ran ? &gpu.buffers : (march.ran ? &march.buffers : nullptr);
  const bool compared = marched && cpu.ran;
  const double agree = compared ? agreement(*rs, cpu.buffers, *marched) : 0.0;
  const double cpu_build_ms = stats.tessellate_ms + stats.build_ms;

  nlohmann::json j;
  j["bench"] = "render";
  j["instances"] = o.instances;
  j["width"] = o.width;
  j["height"] = o.height;
  j["device"] = device.empty() ? nlohmann::json() : nlohmann::json(device);
  j["threads"] = threads;
  j["gpu_ms"] = orNull(gpu.ran, gpu.full_ms);
  j["gpu_primary_ms"] = orNull(gpu.ran, gpu.primary_ms);
  j["gpu_rays_per_s"] = orNull(gpu.ran, pixels / (gpu.primary_ms * 1e-3));
  j["march_cpu_ms"] = orNull(march.ran, march.full_ms);
  j["march_cpu_primary_ms"] = orNull(march.ran, march.primary_ms);
  j["march_cpu_rays_per_s"] = orNull(march.ran, pixels / (march.primary_ms * 1e-3));
  j["cpu_ms"] = orNull(cpu.ran, cpu.full_ms);
  j["cpu_primary_ms"] = orNull(cpu.ran, cpu.primary_ms);
  j["cpu_rays_per_s"] = orNull(cpu.ran, pixels / (cpu.primary_ms * 1e-3));
  j["cpu_resolution"] = orNull(cpu.ran, o.resolution);
  j["cpu_triangles"] = orNull(cpu.ran, stats.scene_triangles);
  j["cpu_geometry_triangles"] = orNull(cpu.ran, stats.geometry_triangles);
  j["cpu_tessellate_ms"] = orNull(cpu.ran, stats.tessellate_ms);
  j["cpu_build_ms"] = orNull(cpu.ran, stats.build_ms);
  j["cpu_total_ms"] = orNull(cpu.ran, cpu_build_ms + cpu.full_ms);
  j["march_vs_embree_agreement"] = orNull(compared, agree);
  j["march_vs_embree_against"] = orNull(compared, std::string(gpu.ran ? "gpu" : "march-cpu"));
  if (o.json) {
    std::cout << j.dump() << "\n";
    return kExitOk;
  }
  std::printf("render: %d instances, %d x %d\n", o.instances, o.width, o.height);
  auto line = [&](const char* name, const RenderRun& r, const std::string& where) {
    std::printf("  %-9s (%s): %.1f ms shaded, %.1f ms primary rays, %.3g rays/s\n", name,
                where.c_str(), r.full_ms, r.primary_ms, pixels / (r.primary_ms * 1e-3));
  };
  if (gpu.ran) {
    line("gpu", gpu, device);
  } else if (want_gpu) {
    std::printf("  gpu: not run (no usable Vulkan device)\n");
  }
  const std::string cpu_where = std::to_string(threads) + " threads";
  if (march.ran) line("march-cpu", march, cpu_where);
  if (cpu.ran) {
    line("cpu", cpu, cpu_where + ", Embree");
    std::printf(
        "  cpu tessellation: %zu triangles in the scene (%zu per geometry set) at %d cells, "
        "tessellate %.1f ms, Embree build %.1f ms, shaded frame with them %.1f ms\n",
        stats.scene_triangles, stats.geometry_triangles, o.resolution, stats.tessellate_ms,
        stats.build_ms, cpu_build_ms + cpu.full_ms);
  }
  if (compared) {
    std::printf("  %s vs Embree: %.2f%% of the pixels away from silhouettes agree\n",
                gpu.ran ? "gpu" : "march-cpu", 100.0 * agree);
  }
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

  auto sopt = std::make_shared<BenchScoringOptions>();
  CLI::App* sc =
      bench->add_subcommand("scoring", "Candidate scoring (paper eq. 2, 3) on the CPU and the GPU");
  sc->add_option("--pool", sopt->pool, "Candidates")->check(CLI::Range(1, 1000000));
  sc->add_option("--points", sopt->points, "Surface points")->check(CLI::Range(1, 4000000));
  sc->add_option("--backend", sopt->backend, "gpu, cpu or both")
      ->check(CLI::IsMember({"gpu", "cpu", "both"}));
  sc->add_option("--threads", sopt->threads, "CPU threads (0: all)")->check(CLI::Range(0, 256));
  sc->add_option("--samples", sopt->samples, "Coverage samples per candidate")
      ->check(CLI::Range(8, 4096));
  sc->add_option("--repeats", sopt->repeats, "Timed runs per backend (median)")
      ->check(CLI::Range(1, 100));
  sc->add_option("--seed", sopt->seed, "Random seed");
  sc->add_flag("--json", sopt->json, "One JSON object (the last line printed)");
  sc->callback([sopt, &run] { run = [sopt] { return runBenchScoring(*sopt); }; });

  auto copt = std::make_shared<BenchCoabstractionOptions>();
  CLI::App* co = bench->add_subcommand(
      "coabstraction",
      "Entropy objective and level search (paper eq. 5-8) on a synthetic collection");
  co->add_option("--models", copt->models, "Models in the collection")
      ->check(CLI::Range(1, 100000));
  co->add_option("--levels", copt->levels, "Levels of every model's spectrum")
      ->check(CLI::Range(1, 4096));
  co->add_option("--relative", copt->relative, "Relative term: paper (eq. 7) or anchored")
      ->check(CLI::IsMember({"paper", "anchored"}));
  co->add_option("--normalize", copt->normalize, "Term normalization: collection or fixed")
      ->check(CLI::IsMember({"collection", "fixed"}));
  co->add_option("--input", copt->input,
                 "Build the objective from AD histograms or from precomputed distances")
      ->check(CLI::IsMember({"histograms", "distances"}));
  co->add_option("--clusters", copt->clusters, "Clusters of similar models (0: models / 5)")
      ->check(CLI::Range(0, 100000));
  co->add_option("--threads", copt->threads, "Threads building the tables (0: all)")
      ->check(CLI::Range(0, 256));
  co->add_option("--seed", copt->seed, "Random seed (collection and search)");
  co->add_option("--max-generations", copt->max_generations, "Generation cap of the genetic search")
      ->check(CLI::Range(1, 100000));
  co->add_flag("--paper-literal", copt->paper_literal,
               "Genetic search without distinct children, restarts and polish (optimizer.h)");
  co->add_flag("--json", copt->json, "One JSON object (the last line printed)");
  co->callback([copt, &run] { run = [copt] { return runBenchCoabstraction(*copt); }; });

  auto ropt = std::make_shared<BenchRenderOptions>();
  CLI::App* re = bench->add_subcommand(
      "render", "Scene rendering: the GPU ray marcher, its CPU twin and the Embree reference");
  re->add_option("--instances", ropt->instances, "Instances in the synthetic scene")
      ->check(CLI::Range(1, 100000));
  re->add_option("--width", ropt->width, "Image width")->check(CLI::Range(1, 8192));
  re->add_option("--height", ropt->height, "Image height")->check(CLI::Range(1, 8192));
  re->add_option("--backend", ropt->backend, "all, gpu, march-cpu or cpu")
      ->check(CLI::IsMember({"all", "gpu", "march-cpu", "cpu"}));
  re->add_option("--resolution", ropt->resolution,
                 "Embree reference: tessellation cells per geometry (default 256)")
      ->check(CLI::Range(implicit::kMinResolution, implicit::kMaxResolution));
  re->add_option("--repeats", ropt->repeats, "Timed frames per backend (median; march-cpu: 1)")
      ->check(CLI::Range(1, 100));
  re->add_option("--threads", ropt->threads, "CPU threads (0: all)")->check(CLI::Range(0, 256));
  re->add_flag("--json", ropt->json, "One JSON object (the last line printed)");
  re->callback([ropt, &run] { run = [ropt] { return runBenchRender(*ropt); }; });
}

}  // namespace coab::host
