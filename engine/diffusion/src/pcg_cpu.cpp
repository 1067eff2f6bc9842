// The CPU diffusion solver: multigrid-preconditioned conjugate gradients over fused plane passes
// (solver.h states the algorithm; cpu_levels.h the storage and kernels; plane_pipeline.h the
// threading). This file is the specification of the GPU driver in gpu_solver.cpp: the same
// passes in the same order, the same scalar formulas.
//
// One PCG iteration is three fused passes over the grid plus the coarse levels:
//   C:  p = z + beta p;  pAp = p . A p                        -> alpha = rz / pAp
//   A:  x += alpha p;  r = b - A x (from x, in double), rr;   -> converged when rr <= tol^2 bb
//       pre-smoothing from z = 0 (nu red-black sweeps), residual, restriction
//   (coarse levels: the same down pass, exact solve on the one-cell level, up pass)
//   B:  prolongation, nu black-red sweeps, rz = r . z          -> beta = rz / rz_old
// The first iteration starts with pass A without the x update (x0 = 0 on free cells).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "coab/diffusion/interpolate.h"
#include "coab/diffusion/solver.h"
#include "cpu_levels.h"
#include "plane_pipeline.h"
#include "thread_pool.h"

namespace coab::diffusion {

using detail::CoarseLevel;
using detail::FineLevel;
using detail::Padded;
using detail::PlaneStage;

namespace {

// Levels with fewer cells run on one thread: the fork-join costs more than it saves.
constexpr std::size_t kParallelCells = 32 * 32 * 32;

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Error outOfMemory() {
  return makeError(ErrorCode::kLimitExceeded, "diffusion: out of host memory");
}

std::string shortNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

Status validateOptions(const SolveOptions& o) {
  if (!(o.tolerance > 0.0 && o.tolerance < 1.0)) {
    return makeError(
        ErrorCode::kInvalidArgument,
        "diffusion options: tolerance " + shortNumber(o.tolerance) + " (must be in (0, 1))");
  }
  if (o.max_iterations < 1 || o.max_iterations > 1000) {
    return makeError(ErrorCode::kInvalidArgument, "diffusion options: max_iterations " +
                                                      std::to_string(o.max_iterations) +
                                                      " (must be in [1, 1000])");
  }
  if (o.smoothing_sweeps < 1 || o.smoothing_sweeps > 8) {
    return makeError(ErrorCode::kInvalidArgument, "diffusion options: smoothing_sweeps " +
                                                      std::to_string(o.smoothing_sweeps) +
                                                      " (must be in [1, 8])");
  }
  if (o.threads < 0 || o.threads > detail::kMaxSlabs) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion options: threads " + std::to_string(o.threads) +
                         " (must be in [0, " + std::to_string(detail::kMaxSlabs) + "])");
  }
  return Status::Ok();
}

struct CpuDiffusionSolver::Impl {
  explicit Impl(int threads) : pool(threads), pipeline(pool) {}

  detail::ThreadPool pool;
  detail::PlanePipeline pipeline;
  FineLevel fine;
  std::vector<CoarseLevel> coarse;       // coarse[0] is level 1; the last one has one cell
  std::vector<double> plane_sum;         // per fine plane: deterministic dot products
  std::vector<std::size_t> plane_count;  // per fine plane: Dirichlet cells
  std::vector<float> solution;           // last solution, grid order
  bool has_solution = false;
  int nu = 2;

  int slabsFor(const Padded& g) const { return g.cells() >= kParallelCells ? pool.size() : 1; }

  void allocate(const GridSpec& grid) {
    fine.g = Padded::make(grid.dims.x, grid.dims.y, grid.dims.z);
    fine.free.assign(fine.g.size, 0);
    fine.x.assign(fine.g.size, 0.0);
    fine.r.assign(fine.g.size, 0.0f);
    fine.z.assign(fine.g.size, 0.0f);
    fine.p.assign(fine.g.size, 0.0f);
    plane_sum.assign(static_cast<std::size_t>(grid.dims.z), 0.0);
    plane_count.assign(static_cast<std::size_t>(grid.dims.z), 0);
    coarse.clear();
    int nx = grid.dims.x, ny = grid.dims.y, nz = grid.dims.z;
    while (nx > 1 || ny > 1 || nz > 1) {
      nx = detail::coarsened(nx);
      ny = detail::coarsened(ny);
      nz = detail::coarsened(nz);
      CoarseLevel c;
      c.g = Padded::make(nx, ny, nz);
      for (std::vector<float>* v :
           {&c.diag, &c.inv_diag, &c.wx, &c.wy, &c.wz, &c.leak, &c.e, &c.r}) {
        v->assign(c.g.size, 0.0f);
      }
      coarse.push_back(std::move(c));
    }
    solution.assign(grid.cellCount(), 0.0f);
  }

  // fn(z) for every plane z, spread over the pool in contiguous blocks.
  template <typename Fn>
  void forPlanes(int planes, Fn&& fn) {
    const int tasks = std::max(1, std::min(pool.size(), planes));
    pool.run(tasks, [&](int t) {
      const int z0 = planes * t / tasks, z1 = planes * (t + 1) / tasks;
      for (int z = z0; z < z1; ++z)
        fn(z);
    });
  }

  double sumPlanes(int nz) const {
    double s = 0.0;
    for (int z = 0; z < nz; ++z)
      s += plane_sum[static_cast<std::size_t>(z)];
    return s;
  }

  void buildHierarchy() {
    for (std::size_t k = 0; k < coarse.size(); ++k) {
      CoarseLevel& c = coarse[k];
      const int planes = c.g.nz;
      const int tasks = std::min(slabsFor(c.g), planes);
      pool.run(tasks, [&](int t) {
        const int z0 = planes * t / tasks, z1 = planes * (t + 1) / tasks;
        for (int z = z0; z < z1; ++z) {
          if (k == 0) {
            detail::buildFromFine(fine, c, z);
          } else {
            detail::buildFromCoarse(coarse[k - 1], c, z);
          }
        }
      });
    }
  }

  // Pre-smoothing stages of a coarse level: nu sweeps red-black from e = 0.
  void addCoarseDown(CoarseLevel& c, std::vector<PlaneStage>& st) {
    st.push_back({0, [&c](int z) { detail::coarseInitRed(c, z); }});
    st.push_back({1, [&c](int z) { detail::coarseColor(c, z, 1); }});
    for (int s = 1; s < nu; ++s) {
      st.push_back({1, [&c](int z) { detail::coarseColor(c, z, 0); }});
      st.push_back({1, [&c](int z) { detail::coarseColor(c, z, 1); }});
    }
  }

  // V-cycle on coarse level k (from a zero guess; r given).
  void coarseCycle(std::size_t k) {
    CoarseLevel& c = coarse[k];
    if (k + 1 == coarse.size()) {  // one cell: exact
      const std::size_t i = c.g.at(0, 0, 0);
      c.e[i] = c.r[i] * c.inv_diag[i];
      return;
    }
    CoarseLevel& next = coarse[k + 1];
    std::fill(next.r.begin(), next.r.end(), 0.0f);
    std::vector<PlaneStage> down;
    addCoarseDown(c, down);
    down.push_back({1, [&c, &next](int z) { detail::coarseResidualRestrict(c, next, z); }});
    pipeline.run(c.g.nz, down, slabsFor(c.g));
    coarseCycle(k + 1);
    std::vector<PlaneStage> up;
    up.push_back({0, [&c, &next](int z) { detail::coarseProlongAdd(c, next, z); }});
    for (int s = 0; s < nu; ++s) {
      up.push_back({1, [&c](int z) { detail::coarseColor(c, z, 1); }});
      up.push_back({1, [&c](int z) { detail::coarseColor(c, z, 0); }});
    }
    pipeline.run(c.g.nz, up, slabsFor(c.g));
  }

  // Pass A: [x += alpha p], r = b - A x (returns rr), pre-smoothing, restriction into level 1.
  double passA(bool update_x, double alpha) {
    FineLevel& f = fine;
    std::vector<PlaneStage> st;
    if (update_x) st.push_back({0, [&f, alpha](int z) { detail::fineUpdateX(f, z, alpha); }});
    st.push_back({update_x ? 1 : 0, [this](int z) {
                    plane_sum[static_cast<std::size_t>(z)] = detail::fineResidual(fine, z);
                  }});
    st.push_back({0, [&f](int z) { detail::fineInitRed(f, z); }});
    st.push_back({1, [&f](int z) { detail::fineColor(f, z, 1); }});
    for (int s = 1; s < nu; ++s) {
      st.push_back({1, [&f](int z) { detail::fineColor(f, z, 0); }});
      st.push_back({1, [&f](int z) { detail::fineColor(f, z, 1); }});
    }
    if (!coarse.empty()) {
      CoarseLevel& c0 = coarse[0];
      std::fill(c0.r.begin(), c0.r.end(), 0.0f);
      st.push_back({1, [&f, &c0](int z) { detail::fineResidualRestrict(f, c0, z); }});
    }
    pipeline.run(f.g.nz, st, slabsFor(f.g));
    return sumPlanes(f.g.nz);
  }

  // Coarse levels and pass B: prolongation, post-smoothing; returns rz.
  double passB() {
    FineLevel& f = fine;
    std::vector<PlaneStage> st;
    if (!coarse.empty()) {
      coarseCycle(0);
      CoarseLevel& c0 = coarse[0];
      st.push_back({0, [&f, &c0](int z) { detail::fineProlongAdd(f, c0, z); }});
    }
    for (int s = 0; s < nu; ++s) {
      st.push_back({st.empty() ? 0 : 1, [&f](int z) { detail::fineColor(f, z, 1); }});
      st.push_back({1, [&f](int z) { detail::fineColor(f, z, 0); }});
    }
    st.push_back({0, [this](int z) {
                    plane_sum[static_cast<std::size_t>(z)] = detail::fineDotRZ(fine, z);
                  }});
    pipeline.run(f.g.nz, st, slabsFor(f.g));
    return sumPlanes(f.g.nz);
  }

  // Pass C: p = z + beta p; returns p . A p.
  double passC(float beta) {
    FineLevel& f = fine;
    const std::vector<PlaneStage> st = {
        {0, [&f, beta](int z) { detail::fineUpdateP(f, z, beta); }},
        {1,
         [this](int z) { plane_sum[static_cast<std::size_t>(z)] = detail::fineDotPAp(fine, z); }},
    };
    pipeline.run(f.g.nz, st, slabsFor(f.g));
    return sumPlanes(f.g.nz);
  }
};

CpuDiffusionSolver::CpuDiffusionSolver(const GridSpec& grid, const SolveOptions& options,
                                       std::unique_ptr<Impl> impl)
    : DiffusionSolver(grid, options), impl_(std::move(impl)) {}

CpuDiffusionSolver::~CpuDiffusionSolver() = default;

Result<std::unique_ptr<CpuDiffusionSolver>> CpuDiffusionSolver::create(
    const GridSpec& grid, const SolveOptions& options) {
  COAB_TRY(validateGrid(grid));
  COAB_TRY(validateOptions(options));
  try {
    int threads = options.threads;
    if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    threads = std::min(threads, detail::kMaxSlabs);
    auto impl = std::make_unique<Impl>(threads);
    impl->nu = options.smoothing_sweeps;
    impl->allocate(grid);
    return std::unique_ptr<CpuDiffusionSolver>(
        new CpuDiffusionSolver(grid, options, std::move(impl)));
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

int CpuDiffusionSolver::threadCount() const {
  return impl_->pool.size();
}

std::uint64_t CpuDiffusionSolver::sweepBytes() const {
  // Per cell: read z (4), r (4), the free mask (1); write z (4).
  return static_cast<std::uint64_t>(grid_.cellCount()) * 13u;
}

Status CpuDiffusionSolver::solve(const BoundaryConditions& bc, Solution& out) {
  const auto t_total = std::chrono::steady_clock::now();
  COAB_TRY(validateBoundaryConditions(grid_, bc));
  try {
    Impl& im = *impl_;
    FineLevel& f = im.fine;
    const Padded& g = f.g;
    out.values.resize(grid_.cellCount());
    out.report = SolveReport{};
    out.report.levels = 1 + static_cast<int>(im.coarse.size());

    // Level 0 from the boundary conditions (one plane per task), counting the Dirichlet cells.
    // r, z and p need no clearing: the first pass writes r and z on every cell before reading
    // them, and the first p = z + beta p takes beta = 0 without reading p.
    const auto t_setup = std::chrono::steady_clock::now();
    im.forPlanes(g.nz, [&](int z) {
      std::size_t count = 0;
      for (int y = 0; y < g.ny; ++y) {
        const std::size_t i0 = grid_.index(0, y, z), j0 = g.at(0, y, z);
        const std::uint8_t* __restrict mask = bc.mask.data() + i0;
        const float* __restrict values = bc.values.data() + i0;
        std::uint8_t* __restrict free = f.free.data() + j0;
        double* __restrict xv = f.x.data() + j0;
        for (int x = 0; x < g.nx; ++x) {
          const bool is_free = mask[x] == 0;
          free[x] = is_free ? 1 : 0;
          xv[x] = is_free ? 0.0 : static_cast<double>(values[x]);
          count += is_free ? 0 : 1;
        }
      }
      im.plane_count[static_cast<std::size_t>(z)] = count;
    });
    const std::size_t dirichlet =
        std::accumulate(im.plane_count.begin(), im.plane_count.end(), std::size_t{0});
    if (dirichlet == 0) {  // no Dirichlet cell: T = 1 (solver.h)
      std::fill(out.values.begin(), out.values.end(), 1.0f);
      out.report.converged = true;
      im.solution = out.values;
      im.has_solution = true;
      out.report.total_ms = msSince(t_total);
      return Status::Ok();
    }
    im.buildHierarchy();
    out.report.setup_ms = msSince(t_setup);

    const auto t_solve = std::chrono::steady_clock::now();
    const double tol2 = options_.tolerance * options_.tolerance;
    const double bb = im.passA(false, 0.0);  // r0 = b (x0 = 0 on free cells)
    double rr = bb;
    int iterations = 0;
    if (bb > 0.0) {
      double rz = im.passB();
      double rz_old = 0.0;
      while (iterations < options_.max_iterations) {
        const float beta = iterations == 0 ? 0.0f : static_cast<float>(rz / rz_old);
        const double pap = im.passC(beta);
        if (!(pap > 0.0) || !(rz > 0.0)) break;  // breakdown (rounding): stop with what we have
        const double alpha = rz / pap;
        rr = im.passA(true, alpha);
        ++iterations;
        if (rr <= tol2 * bb) break;
        if (iterations == options_.max_iterations) break;
        rz_old = rz;
        rz = im.passB();
      }
    }
    out.report.iterations = iterations;
    out.report.relative_residual = bb > 0.0 ? std::sqrt(rr / bb) : 0.0;
    out.report.converged = out.report.relative_residual <= options_.tolerance;
    out.report.solve_ms = msSince(t_solve);

    // The solution in grid order, into the caller's array and the copy kept for interpolate().
    im.forPlanes(g.nz, [&](int z) {
      for (int y = 0; y < g.ny; ++y) {
        const std::size_t i0 = grid_.index(0, y, z), j0 = g.at(0, y, z);
        const std::uint8_t* __restrict mask = bc.mask.data() + i0;
        const float* __restrict values = bc.values.data() + i0;
        const double* __restrict xv = f.x.data() + j0;
        float* __restrict o = out.values.data() + i0;
        float* __restrict kept = im.solution.data() + i0;
        for (int x = 0; x < g.nx; ++x) {
          const float v = mask[x] != 0 ? values[x] : static_cast<float>(xv[x]);
          o[x] = v;
          kept[x] = v;
        }
      }
    });
    im.has_solution = true;
    out.report.total_ms = msSince(t_total);
    return Status::Ok();
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

Status CpuDiffusionSolver::interpolate(std::span<const glm::dvec3> points, std::span<double> out) {
  if (!impl_->has_solution) {
    return makeError(ErrorCode::kInvalidArgument, "diffusion: interpolate before any solve");
  }
  return interpolateTriquadratic(grid_, impl_->solution, points, out);
}

Result<double> CpuDiffusionSolver::measureSweepMs(int repeats) {
  if (repeats < 1) {
    return makeError(ErrorCode::kInvalidArgument, "diffusion: sweep repeats must be >= 1");
  }
  try {
    Impl& im = *impl_;
    FineLevel& f = im.fine;
    const std::vector<PlaneStage> st = {
        {0, [&f](int z) { detail::fineColor(f, z, 0); }},
        {1, [&f](int z) { detail::fineColor(f, z, 1); }},
    };
    std::vector<double> ms;
    for (int k = 0; k < repeats; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      im.pipeline.run(f.g.nz, st, im.slabsFor(f.g));
      ms.push_back(msSince(t0));
    }
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

Result<Solution> solveDiffusion(const GridSpec& grid, const BoundaryConditions& bc,
                                const SolveOptions& options) {
  auto solver = CpuDiffusionSolver::create(grid, options);
  if (!solver.ok()) return solver.error();
  Solution out;
  COAB_TRY((*solver)->solve(bc, out));
  return out;
}

}  // namespace coab::diffusion
