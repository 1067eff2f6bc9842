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
#include <algorithm>
#include <chrono>
#include <cmath>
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
#include "coab/core/random.h"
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
struct BenchBox {
  glm::dvec3 center, half;
};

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
  std::vector<double> face_area;  // 6 faces per box
  double total = 0.0;
  for (const BenchBox& b : boxes) {
    for (int f = 0; f < 6; ++f) {
      const int k = f / 2;
      const double a = 4.0 * b.half[(k + 1) % 3] * b.half[(k + 2) % 3];
      face_area.push_back(a);
      total += a;
    }
  }
  ScoringPoints p;
  double impact_sum = 0.0;
  for (int i = 0; i < count; ++i) {
    double pick = rng.uniform() * total;
    std::size_t f = 0;
    while (f + 1 < face_area.size() && pick >= face_area[f])
      pick -= face_area[f++];
    const BenchBox& b = boxes[f / 6];
    const int k = static_cast<int>(f % 6) / 2;
    glm::dvec3 x;
    x[k] = (f % 2 == 0 ? 1.0 : -1.0) * b.half[k];
    x[(k + 1) % 3] = rng.uniform(-1.0, 1.0) * b.half[(k + 1) % 3];
    x[(k + 2) % 3] = rng.uniform(-1.0, 1.0) * b.half[(k + 2) % 3];
    p.positions.push_back(b.center + x);
    p.radius.push_back(rng.uniform() < 0.5 ? 0.05 * 2.0 * glm::length(b.half) : 0.05);
    p.impact.push_back(rng.uniform(0.01, 1.0));
    impact_sum += p.impact.back();
  }
  for (double& w : p.impact)
    w /= impact_sum;
  return p;
}

// A uniformly random rotation (from a uniform unit quaternion, Shoemake 1992).
implicit::Frame randomFrame(const glm::dvec3& origin, Rng& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform() * 2.0 * std::numbers::pi,
               u3 = rng.uniform() * 2.0 * std::numbers::pi;
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double x = a * std::sin(u2), y = a * std::cos(u2), z = b * std::sin(u3),
               w = b * std::cos(u3);
  implicit::Frame f;
  f.origin = origin;
  f.axes[0] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)};
  f.axes[1] = {2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w)};
  f.axes[2] = glm::cross(f.axes[0], f.axes[1]);
  return implicit::orthonormalized(f);
}

std::vector<Primitive> benchPool(int count, const ScoringPoints& points, Rng& rng) {
  std::vector<Primitive> pool;
  pool.reserve(static_cast<std::size_t>(count));
  auto size = [&] { return 0.5 * rng.uniform(0.05, 0.8); };  // half of a size in [0.05, 0.8]
  while (static_cast<int>(pool.size()) < count) {
    const glm::dvec3 at = points.positions[rng.below(points.size())];
    const implicit::Frame f = randomFrame(at, rng);
    Primitive p;
    switch (rng.below(4)) {
      case 0:
        p = Primitive::box(f, {size(), size(), size()});
        break;
      case 1: {
        const double s = 2.0 * size();
        const double t0 = rng.uniform() * 2.0 * std::numbers::pi;
        const double t1 = t0 + rng.uniform(0.5, 2.5), t2 = t1 + rng.uniform(0.5, 2.5);
        auto corner = [&](double t) { return glm::dvec2(std::cos(t), std::sin(t)) * s * 0.5; };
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
    if (implicit::validatePrimitive(p).ok()) pool.push_back(p);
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
}

}  // namespace coab::host
