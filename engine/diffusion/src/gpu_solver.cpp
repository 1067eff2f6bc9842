// Host driver of the GPU diffusion solver (see coab/diffusion/gpu_solver.h): buffers, pipelines
// and the recording of the solve into command batches. It records, kernel for kernel, the passes
// of CpuDiffusionSolver (pcg_cpu.cpp), which is its specification:
//   batch 1: x from the boundary conditions, the coarse operators (coarsen, level by level),
//            pass A without the x update (r = b; reduce: bb), coarse cycle, pass B (reduce: rz),
//            then `first_batch_iterations` iterations;
//   iteration: pass C (p = z + beta p; p.Ap; reduce: alpha), pass A (x += alpha p; r = b - A x;
//            reduce: rr and the convergence test; pre-smoothing; residual; restriction), the
//            coarse levels (same down pass, exact one-cell solve, up pass), pass B
//            (prolongation; post-smoothing, the last color pass also summing r.z; reduce: beta);
//   every batch ends with T = float(x) (a kernel that runs only once the device-side state says
//            the iteration has stopped) and a copy of the 96-byte state for the host.
// Between dependent dispatches: a full barrier. Dot products: diffusion_fine_dot writes one
// partial per workgroup, diffusion_reduce sums them and updates the state. The host reads the state
// after each batch and records another batch of `iterations_per_batch` while the device is still
// iterating.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "coab/diffusion/gpu_solver.h"
#include "coab/diffusion/interpolate.h"
#include "coab/gpu/runtime.h"
#include "coab_shaders/diffusion.h"

namespace coab::diffusion {

namespace sh = coab::shaders;
using gpu::Buffer;
using gpu::BufferView;
using gpu::CommandBatch;
using gpu::ComputePipeline;
using gpu::GroupCount;
using gpu::MemoryKind;

namespace {

std::uint32_t ceilDiv(std::uint32_t a, std::uint32_t b) {
  return (a + b - 1) / b;
}

GroupCount gridGroups(const glm::ivec3& d) {
  return {ceilDiv(static_cast<std::uint32_t>(d.x), sh::kDiffusionGroupX),
          ceilDiv(static_cast<std::uint32_t>(d.y), sh::kDiffusionGroupY),
          static_cast<std::uint32_t>(d.z)};
}

// Kernels that take a pair of cells along x per invocation.
GroupCount pairGroups(const glm::ivec3& d) {
  const std::uint32_t pairs = ceilDiv(static_cast<std::uint32_t>(d.x), 2);
  return {ceilDiv(pairs, sh::kDiffusionGroupX),
          ceilDiv(static_cast<std::uint32_t>(d.y), sh::kDiffusionGroupY),
          static_cast<std::uint32_t>(d.z)};
}

std::uint64_t cellsOf(const glm::ivec3& d) {
  return static_cast<std::uint64_t>(d.x) * static_cast<std::uint64_t>(d.y) *
         static_cast<std::uint64_t>(d.z);
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Error outOfMemory() {
  return makeError(ErrorCode::kLimitExceeded, "GPU diffusion: out of host memory");
}

// Push constants of a grid kernel over dims n (the op itself is the pipeline's specialization).
sh::DiffusionPush push(const glm::ivec3& n, std::uint32_t /*op*/) {
  sh::DiffusionPush p{};
  p.nx = static_cast<std::uint32_t>(n.x);
  p.ny = static_cast<std::uint32_t>(n.y);
  p.nz = static_cast<std::uint32_t>(n.z);
  return p;
}

void setCoarseDims(sh::DiffusionPush& p, const glm::ivec3& c) {
  p.cnx = static_cast<std::uint32_t>(c.x);
  p.cny = static_cast<std::uint32_t>(c.y);
  p.cnz = static_cast<std::uint32_t>(c.z);
}

}  // namespace

struct GpuLevel {
  glm::ivec3 dims{1};
  Buffer coef;  // vec4 (inv_diag, wx, wy, wz)
  Buffer aux;   // vec2 (diag, leak)
  Buffer e;
  Buffer r;
};

struct GpuDiffusionSolver::Impl {
  gpu::Context context;
  GpuSolverTuning tuning;
  int nu = 2;
  glm::ivec3 dims{1};
  // One pipeline per op of each grid kernel (the op is a specialization constant).
  std::vector<ComputePipeline> setup, coarsen, fine, fine_dot, coarse;
  std::optional<ComputePipeline> restrict_kernel, reduce, interp;
  std::optional<Buffer> mask, values, x, r, z, p, s, partials, state, state_readback, out_t;
  std::vector<GpuLevel> levels;  // levels[0] is level 1; the last has one cell
  std::uint32_t partial_count = 0;
  bool has_solution = false;
  double last_device_ms = -1.0;
  int batches = 0;
  int dispatches = 0;
  std::optional<Buffer> points, interp_out;
  std::size_t points_capacity = 0;

  explicit Impl(gpu::Context ctx) : context(std::move(ctx)) {}

  Status grid(CommandBatch& b, const ComputePipeline& pl, std::initializer_list<BufferView> v,
              const sh::DiffusionPush& pc, const glm::ivec3& over, bool pairs = false) {
    COAB_TRY(b.dispatch(pl, v, pc, pairs ? pairGroups(over) : gridGroups(over)));
    b.barrier();
    ++dispatches;
    return Status::Ok();
  }

  // A level-0 kernel: diffusion_fine (dot = false) or diffusion_fine_dot (one partial per
  // workgroup; always on pairs).
  Status fineKernel(CommandBatch& b, bool dot, std::uint32_t op, std::uint32_t color,
                    std::uint32_t flags) {
    sh::DiffusionPush pc = push(dims, op);
    pc.color = color;
    pc.flags = flags;
    if (!levels.empty()) setCoarseDims(pc, levels[0].dims);
    const Buffer& coarse_e = levels.empty() ? *z : levels[0].e;
    const bool pairs = dot || op == sh::kFineOpColor;
    return grid(b, dot ? fine_dot[op] : fine[op],
                {mask->view(), x->view(), r->view(), z->view(), p->view(), s->view(),
                 partials->view(), state->view(), coarse_e.view()},
                pc, dims, pairs);
  }
  Status fineOp(CommandBatch& b, std::uint32_t op, std::uint32_t color = 0,
                std::uint32_t flags = 0) {
    return fineKernel(b, false, op, color, flags);
  }
  Status fineDotOp(CommandBatch& b, std::uint32_t op, std::uint32_t color = 0) {
    return fineKernel(b, true, op, color, 0);
  }

  Status reduceOp(CommandBatch& b, std::uint32_t op) {
    sh::DiffusionReducePush pc{};
    pc.count = partial_count;
    pc.op = op;
    COAB_TRY(b.dispatch(*reduce, {partials->view(), state->view()}, pc, GroupCount{1, 1, 1}));
    b.barrier();
    ++dispatches;
    return Status::Ok();
  }

  Status coarseOp(CommandBatch& b, std::size_t k, std::uint32_t op, std::uint32_t color = 0) {
    GpuLevel& l = levels[k];
    sh::DiffusionPush pc = push(l.dims, op);
    pc.color = color;
    const bool has_next = k + 1 < levels.size();
    if (has_next) setCoarseDims(pc, levels[k + 1].dims);
    const Buffer& next_e = has_next ? levels[k + 1].e : l.e;
    return grid(b, coarse[op],
                {l.coef.view(), l.aux.view(), l.e.view(), l.r.view(), s->view(), next_e.view(),
                 state->view()},
                pc, l.dims, op == sh::kCoarseOpColor);
  }

  // r of coarse level k from the residual s of the level above it (dims `finer`).
  Status restrictTo(CommandBatch& b, std::size_t k, const glm::ivec3& finer) {
    sh::DiffusionPush pc = push(finer, 0);
    setCoarseDims(pc, levels[k].dims);
    return grid(b, *restrict_kernel, {s->view(), levels[k].r.view(), state->view()}, pc,
                levels[k].dims);
  }

  Status recordHierarchy(CommandBatch& b) {
    for (std::size_t k = 0; k < levels.size(); ++k) {
      GpuLevel& l = levels[k];
      const bool from_fine = k == 0;
      const glm::ivec3 finer = from_fine ? dims : levels[k - 1].dims;
      sh::DiffusionPush pc =
          push(finer, from_fine ? sh::kCoarsenOpFromFine : sh::kCoarsenOpFromCoarse);
      setCoarseDims(pc, l.dims);
      const Buffer& coef_in = from_fine ? l.coef : levels[k - 1].coef;
      const Buffer& aux_in = from_fine ? l.aux : levels[k - 1].aux;
      COAB_TRY(grid(b, coarsen[from_fine ? sh::kCoarsenOpFromFine : sh::kCoarsenOpFromCoarse],
                    {mask->view(), coef_in.view(), aux_in.view(), l.coef.view(), l.aux.view()}, pc,
                    l.dims));
    }
    return Status::Ok();
  }

  // Pre-smoothing from zero on coarse level k: red from zero, then black, nu sweeps.
  Status coarseCycle(CommandBatch& b, std::size_t k) {
    if (k + 1 == levels.size()) return coarseOp(b, k, sh::kCoarseOpExact);
    COAB_TRY(coarseOp(b, k, sh::kCoarseOpInitRed));
    COAB_TRY(coarseOp(b, k, sh::kCoarseOpColor, 1));
    for (int sweep = 1; sweep < nu; ++sweep) {
      COAB_TRY(coarseOp(b, k, sh::kCoarseOpColor, 0));
      COAB_TRY(coarseOp(b, k, sh::kCoarseOpColor, 1));
    }
    COAB_TRY(coarseOp(b, k, sh::kCoarseOpResidualS));
    COAB_TRY(restrictTo(b, k + 1, levels[k].dims));
    COAB_TRY(coarseCycle(b, k + 1));
    COAB_TRY(coarseOp(b, k, sh::kCoarseOpProlong));
    for (int sweep = 0; sweep < nu; ++sweep) {
      COAB_TRY(coarseOp(b, k, sh::kCoarseOpColor, 1));
      COAB_TRY(coarseOp(b, k, sh::kCoarseOpColor, 0));
    }
    return Status::Ok();
  }

  Status passA(CommandBatch& b, bool update_x) {
    if (update_x) COAB_TRY(fineOp(b, sh::kFineOpUpdateX));
    COAB_TRY(fineDotOp(b, sh::kFineDotOpResidual));
    COAB_TRY(reduceOp(b, update_x ? sh::kReduceOpRR : sh::kReduceOpBB));
    COAB_TRY(fineOp(b, sh::kFineOpInitRed));
    COAB_TRY(fineOp(b, sh::kFineOpColor, 1));
    for (int sweep = 1; sweep < nu; ++sweep) {
      COAB_TRY(fineOp(b, sh::kFineOpColor, 0));
      COAB_TRY(fineOp(b, sh::kFineOpColor, 1));
    }
    COAB_TRY(fineOp(b, sh::kFineOpResidualS));
    return restrictTo(b, 0, dims);
  }

  Status passB(CommandBatch& b) {
    COAB_TRY(coarseCycle(b, 0));
    COAB_TRY(fineOp(b, sh::kFineOpProlong));
    for (int sweep = 0; sweep < nu; ++sweep) {
      COAB_TRY(fineOp(b, sh::kFineOpColor, 1));
      if (sweep + 1 < nu) {
        COAB_TRY(fineOp(b, sh::kFineOpColor, 0));
      } else {
        COAB_TRY(fineDotOp(b, sh::kFineDotOpColorRZ, 0));
      }
    }
    return reduceOp(b, sh::kReduceOpRZ);
  }

  Status passC(CommandBatch& b) {
    COAB_TRY(fineOp(b, sh::kFineOpUpdateP));
    COAB_TRY(fineDotOp(b, sh::kFineDotOpPAp));
    return reduceOp(b, sh::kReduceOpPAp);
  }

  Status recordIteration(CommandBatch& b) {
    COAB_TRY(passC(b));
    COAB_TRY(passA(b, true));
    return passB(b);
  }

  Status recordEnd(CommandBatch& b) {
    sh::DiffusionPush pc = push(dims, sh::kSetupOpOutput);
    COAB_TRY(grid(b, setup[sh::kSetupOpOutput],
                  {mask->view(), values->view(), x->view(), out_t->view(), state->view()}, pc,
                  dims));
    COAB_TRY(b.copy(*state, 0, *state_readback, 0, sizeof(sh::DiffusionState)));
    b.barrier();
    return Status::Ok();
  }
};

GpuDiffusionSolver::GpuDiffusionSolver(const GridSpec& grid, const SolveOptions& options,
                                       std::unique_ptr<Impl> impl)
    : DiffusionSolver(grid, options), impl_(std::move(impl)) {}

GpuDiffusionSolver::~GpuDiffusionSolver() = default;

Result<std::unique_ptr<GpuDiffusionSolver>> GpuDiffusionSolver::create(
    const gpu::Context& context, const GridSpec& grid, const SolveOptions& options,
    const GpuSolverTuning& tuning) {
  COAB_TRY(validateGrid(grid));
  COAB_TRY(validateOptions(options));
  if (tuning.iterations_per_batch < 1 || tuning.iterations_per_batch > 64 ||
      tuning.first_batch_iterations < 1 || tuning.first_batch_iterations > 64) {
    return makeError(ErrorCode::kInvalidArgument,
                     "GPU diffusion: iterations per batch must be in [1, 64]");
  }
  const gpu::DeviceLimits& lim = context.limits();
  const std::string device = "'" + context.device().name + "'";
  const std::uint64_t cells = grid.cellCount();
  const std::uint64_t largest = cells * sizeof(double);
  if (!lim.shader_float64) {
    return makeError(ErrorCode::kUnsupported,
                     "GPU diffusion: " + device + " has no shaderFloat64 (the iterate is double)");
  }
  if (lim.max_storage_buffer_range < largest || lim.max_memory_allocation_size < largest) {
    return makeError(
        ErrorCode::kUnsupported,
        "GPU diffusion: " + device + " binds at most " +
            std::to_string(std::min(lim.max_storage_buffer_range, lim.max_memory_allocation_size)) +
            " bytes per buffer; the grid needs " + std::to_string(largest));
  }
  // The widest pipeline: the fine kernels' bindings, the reduction's workgroups.
  COAB_TRY(gpu::checkPipelineSupport(
      context, {"diffusion_fine", sh::kFineBindingCount, sizeof(sh::DiffusionPush), {}},
      sh::kDiffusionReduceSize, "GPU diffusion: " + device));
  if (lim.max_compute_work_group_count[2] < static_cast<std::uint32_t>(grid.dims.z)) {
    return makeError(ErrorCode::kUnsupported, "GPU diffusion: " + device + " lacks " +
                                                  std::to_string(grid.dims.z) + " workgroups in z");
  }
  try {
    auto impl = std::make_unique<Impl>(gpu::Context::fromState(context.sharedState()));
    auto family = [&](std::vector<ComputePipeline>& out, const char* name, std::uint32_t bindings,
                      std::uint32_t ops) -> Status {
      for (std::uint32_t op = 0; op < ops; ++op) {
        auto pl =
            ComputePipeline::create(context, {name,
                                              bindings,
                                              sizeof(sh::DiffusionPush),
                                              {gpu::SpecConstant::u32(sh::kDiffusionSpecOp, op)}});
        if (!pl.ok()) return pl.error();
        out.push_back(std::move(pl).value());
      }
      return Status::Ok();
    };
    auto single = [&](std::optional<ComputePipeline>& out, const char* name, std::uint32_t bindings,
                      std::uint32_t push_bytes) -> Status {
      auto pl = ComputePipeline::create(context, {name, bindings, push_bytes, {}});
      if (!pl.ok()) return pl.error();
      out = std::move(pl).value();
      return Status::Ok();
    };
    COAB_TRY(family(impl->setup, "diffusion_setup", sh::kSetupBindingCount, 2));
    COAB_TRY(family(impl->coarsen, "diffusion_coarsen", sh::kCoarsenBindingCount, 2));
    COAB_TRY(family(impl->fine, "diffusion_fine", sh::kFineBindingCount, sh::kFineOpUpdateP + 1));
    COAB_TRY(
        family(impl->fine_dot, "diffusion_fine_dot", sh::kFineBindingCount, sh::kFineDotOpPAp + 1));
    COAB_TRY(
        family(impl->coarse, "diffusion_coarse", sh::kCoarseBindingCount, sh::kCoarseOpExact + 1));
    COAB_TRY(single(impl->restrict_kernel, "diffusion_restrict", sh::kRestrictBindingCount,
                    sizeof(sh::DiffusionPush)));
    COAB_TRY(single(impl->reduce, "diffusion_reduce", sh::kReduceBindingCount,
                    sizeof(sh::DiffusionReducePush)));
    COAB_TRY(single(impl->interp, "diffusion_interpolate", sh::kInterpBindingCount,
                    sizeof(sh::DiffusionInterpPush)));
    impl->tuning = tuning;
    impl->nu = options.smoothing_sweeps;
    impl->dims = grid.dims;
    const gpu::Context& ctx = impl->context;

    auto buffer = [&](std::optional<Buffer>& out, std::uint64_t bytes, MemoryKind kind) -> Status {
      auto b = Buffer::create(ctx, std::max<std::uint64_t>(bytes, 16), kind);
      if (!b.ok()) return b.error();
      out = std::move(b).value();
      return Status::Ok();
    };
    const std::uint64_t words = (cells + 31) / 32;
    COAB_TRY(buffer(impl->mask, words * 4, MemoryKind::kHostVisible));
    COAB_TRY(buffer(impl->values, cells * 4, MemoryKind::kHostVisible));
    COAB_TRY(buffer(impl->out_t, cells * 4, MemoryKind::kHostVisible));
    COAB_TRY(buffer(impl->x, cells * 8, MemoryKind::kDeviceLocal));
    COAB_TRY(buffer(impl->r, cells * 4, MemoryKind::kDeviceLocal));
    COAB_TRY(buffer(impl->z, cells * 4, MemoryKind::kDeviceLocal));
    COAB_TRY(buffer(impl->p, cells * 4, MemoryKind::kDeviceLocal));
    COAB_TRY(buffer(impl->s, cells * 4, MemoryKind::kDeviceLocal));
    const GroupCount g = pairGroups(grid.dims);  // the dot kernels' workgroups
    impl->partial_count = g.x * g.y * g.z;
    COAB_TRY(
        buffer(impl->partials, std::uint64_t{impl->partial_count} * 8, MemoryKind::kDeviceLocal));
    COAB_TRY(buffer(impl->state, sizeof(sh::DiffusionState), MemoryKind::kDeviceLocal));
    COAB_TRY(buffer(impl->state_readback, sizeof(sh::DiffusionState), MemoryKind::kHostVisible));
    glm::ivec3 d = grid.dims;
    while (d.x > 1 || d.y > 1 || d.z > 1) {
      d = (d + 1) / 2;
      const std::uint64_t n = cellsOf(d);
      std::optional<Buffer> coef, aux, e, r;
      COAB_TRY(buffer(coef, n * 16, MemoryKind::kDeviceLocal));
      COAB_TRY(buffer(aux, n * 8, MemoryKind::kDeviceLocal));
      COAB_TRY(buffer(e, n * 4, MemoryKind::kDeviceLocal));
      COAB_TRY(buffer(r, n * 4, MemoryKind::kDeviceLocal));
      impl->levels.push_back(
          GpuLevel{d, std::move(*coef), std::move(*aux), std::move(*e), std::move(*r)});
    }
    // Defined contents for the sweep benchmark and the first solve.
    auto batch = CommandBatch::begin(ctx);
    if (!batch.ok()) return batch.error();
    for (const std::optional<Buffer>* b : {&impl->r, &impl->z, &impl->p, &impl->s, &impl->x}) {
      COAB_TRY(batch->fill((*b)->view(), 0u));
    }
    COAB_TRY(batch->submitAndWait());
    return std::unique_ptr<GpuDiffusionSolver>(
        new GpuDiffusionSolver(grid, options, std::move(impl)));
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

double GpuDiffusionSolver::lastDeviceMs() const {
  return impl_->last_device_ms;
}
int GpuDiffusionSolver::lastBatchCount() const {
  return impl_->batches;
}
int GpuDiffusionSolver::lastDispatchCount() const {
  return impl_->dispatches;
}

Status GpuDiffusionSolver::solve(const BoundaryConditions& bc, Solution& out) {
  const auto t_total = std::chrono::steady_clock::now();
  COAB_TRY(validateBoundaryConditions(grid_, bc));
  try {
    Impl& im = *impl_;
    const std::size_t cells = grid_.cellCount();
    out.values.resize(cells);
    out.report = SolveReport{};
    out.report.levels = 1 + static_cast<int>(im.levels.size());
    im.batches = 0;
    im.dispatches = 0;
    im.last_device_ms = -1.0;
    im.has_solution = false;

    // The mask, and the two cases without iterations (as on the CPU: no Dirichlet cell gives
    // T = 1; no free cell leaves only the given values).
    std::vector<std::uint32_t> bits((cells + 31) / 32, 0u);
    std::size_t dirichlet = 0;
    for (std::size_t i = 0; i < cells; ++i) {
      if (bc.mask[i] == 0) {
        bits[i >> 5] |= 1u << (i & 31u);
      } else {
        ++dirichlet;
      }
    }
    if (dirichlet == 0 || dirichlet == cells) {
      for (std::size_t i = 0; i < cells; ++i)
        out.values[i] = dirichlet == 0 ? 1.0f : bc.values[i];
      COAB_TRY(im.out_t->uploadValues(std::span<const float>(out.values)));
      out.report.converged = true;
      im.has_solution = true;
      out.report.total_ms = msSince(t_total);
      return Status::Ok();
    }
    COAB_TRY(im.mask->uploadValues(std::span<const std::uint32_t>(bits)));
    COAB_TRY(im.values->uploadValues(std::span<const float>(bc.values)));
    sh::DiffusionState init{};
    init.tol2 = options_.tolerance * options_.tolerance;
    init.running = 1u;
    init.max_iterations = static_cast<std::uint32_t>(options_.max_iterations);
    COAB_TRY(im.state->uploadValues(std::span<const sh::DiffusionState>(&init, 1)));

    const gpu::Context& ctx = im.context;
    const bool timed = ctx.limits().timestamps;
    const auto t_solve = std::chrono::steady_clock::now();
    double device_ms = 0.0;
    sh::DiffusionState st = init;
    int recorded = 0;
    while (true) {
      auto batch_result = CommandBatch::begin(ctx);
      if (!batch_result.ok()) return batch_result.error();
      CommandBatch& b = *batch_result;
      std::optional<std::uint32_t> t0, t_setup, t1;
      if (timed) {
        auto t = b.timestamp();
        if (t.ok()) t0 = *t;
      }
      int iterations = im.tuning.iterations_per_batch;
      if (im.batches == 0) {
        sh::DiffusionPush pc = push(im.dims, sh::kSetupOpInitX);
        COAB_TRY(im.grid(
            b, im.setup[sh::kSetupOpInitX],
            {im.mask->view(), im.values->view(), im.x->view(), im.out_t->view(), im.state->view()},
            pc, im.dims));
        COAB_TRY(b.fill(im.p->view(), 0u));
        COAB_TRY(b.fill(im.z->view(), 0u));
        b.barrier();
        COAB_TRY(im.recordHierarchy(b));
        if (t0) {
          auto t = b.timestamp();
          if (t.ok()) t_setup = *t;
        }
        COAB_TRY(im.passA(b, false));
        COAB_TRY(im.passB(b));
        iterations = im.tuning.first_batch_iterations;
      }
      iterations = std::min(iterations, options_.max_iterations - recorded);
      for (int k = 0; k < iterations; ++k)
        COAB_TRY(im.recordIteration(b));
      recorded += iterations;
      COAB_TRY(im.recordEnd(b));
      if (t0) {
        auto t = b.timestamp();
        if (t.ok()) t1 = *t;
      }
      COAB_TRY(b.submitAndWait());
      ++im.batches;
      if (t0 && t1) {
        auto ns = b.timestampsNs();
        if (ns.ok()) {
          device_ms += ((*ns)[*t1] - (*ns)[*t0]) * 1e-6;
          if (t_setup) out.report.setup_ms = ((*ns)[*t_setup] - (*ns)[*t0]) * 1e-6;
        }
      }
      COAB_TRY(im.state_readback->downloadValues(std::span<sh::DiffusionState>(&st, 1)));
      if (st.running == 0u || recorded >= options_.max_iterations) break;
    }
    if (st.running != 0u) {
      // Stopped by the iteration cap on the host side (recorded == max): the output kernel did
      // not run; produce T with one more small batch.
      auto batch_result = CommandBatch::begin(ctx);
      if (!batch_result.ok()) return batch_result.error();
      sh::DiffusionPush pc = push(im.dims, sh::kSetupOpOutput);
      pc.flags = sh::kFlagAlways;
      COAB_TRY(im.grid(
          *batch_result, im.setup[sh::kSetupOpOutput],
          {im.mask->view(), im.values->view(), im.x->view(), im.out_t->view(), im.state->view()},
          pc, im.dims));
      COAB_TRY(batch_result->submitAndWait());
      ++im.batches;
    }
    out.report.solve_ms = msSince(t_solve);
    if (timed) im.last_device_ms = device_ms;
    COAB_TRY(im.out_t->downloadValues(std::span<float>(out.values)));

    out.report.iterations = static_cast<int>(st.iterations);
    out.report.relative_residual = st.bb > 0.0 ? std::sqrt(st.rr / st.bb) : 0.0;
    out.report.converged = out.report.relative_residual <= options_.tolerance;
    im.has_solution = true;
    out.report.total_ms = msSince(t_total);
    return Status::Ok();
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

Status GpuDiffusionSolver::interpolate(std::span<const glm::dvec3> points, std::span<double> out) {
  Impl& im = *impl_;
  if (!im.has_solution) {
    return makeError(ErrorCode::kInvalidArgument, "GPU diffusion: interpolate before any solve");
  }
  if (out.size() != points.size()) {
    return makeError(ErrorCode::kInvalidArgument,
                     "GPU diffusion interpolation: " + std::to_string(points.size()) +
                         " points but room for " + std::to_string(out.size()) + " results");
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::dvec3& q = points[i];
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) {
      return makeError(ErrorCode::kInvalidArgument, "GPU diffusion interpolation: point " +
                                                        std::to_string(i) + " is not finite");
    }
  }
  if (points.empty()) return Status::Ok();
  try {
    const gpu::Context& ctx = im.context;
    if (points.size() > im.points_capacity) {
      auto pb = Buffer::create(ctx, points.size() * 24, MemoryKind::kHostVisible);
      if (!pb.ok()) return pb.error();
      auto ob = Buffer::create(ctx, points.size() * 8, MemoryKind::kHostVisible);
      if (!ob.ok()) return ob.error();
      im.points = std::move(pb).value();
      im.interp_out = std::move(ob).value();
      im.points_capacity = points.size();
    }
    std::vector<double> flat(points.size() * 3);
    for (std::size_t i = 0; i < points.size(); ++i) {
      flat[3 * i] = points[i].x;
      flat[3 * i + 1] = points[i].y;
      flat[3 * i + 2] = points[i].z;
    }
    COAB_TRY(im.points->uploadValues(std::span<const double>(flat)));
    auto batch = CommandBatch::begin(ctx);
    if (!batch.ok()) return batch.error();
    const std::uint32_t max_groups = ctx.limits().max_compute_work_group_count[0];
    const std::uint64_t per_dispatch = std::uint64_t{max_groups} * sh::kDiffusionPointsGroup;
    for (std::uint64_t first = 0; first < points.size(); first += per_dispatch) {
      const std::uint64_t n = std::min<std::uint64_t>(per_dispatch, points.size() - first);
      sh::DiffusionInterpPush pc{};
      pc.origin_x = grid_.origin.x;
      pc.origin_y = grid_.origin.y;
      pc.origin_z = grid_.origin.z;
      pc.cell_size = grid_.cell_size;
      pc.nx = static_cast<std::uint32_t>(grid_.dims.x);
      pc.ny = static_cast<std::uint32_t>(grid_.dims.y);
      pc.nz = static_cast<std::uint32_t>(grid_.dims.z);
      pc.count = static_cast<std::uint32_t>(n);
      pc.first = static_cast<std::uint32_t>(first);
      COAB_TRY(batch->dispatch(
          *im.interp, {im.out_t->view(), im.points->view(), im.interp_out->view()}, pc,
          GroupCount{ceilDiv(static_cast<std::uint32_t>(n), sh::kDiffusionPointsGroup), 1, 1}));
    }
    COAB_TRY(batch->submitAndWait());
    return im.interp_out->downloadValues(out);
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

Result<double> GpuDiffusionSolver::measureSweepMs(int repeats) {
  if (repeats < 1) {
    return makeError(ErrorCode::kInvalidArgument, "GPU diffusion: sweep repeats must be >= 1");
  }
  try {
    Impl& im = *impl_;
    const gpu::Context& ctx = im.context;
    std::vector<double> ms;
    if (ctx.limits().timestamps) {
      auto batch = CommandBatch::begin(ctx);
      if (!batch.ok()) return batch.error();
      std::vector<std::uint32_t> marks;
      auto t = batch->timestamp();
      if (!t.ok()) return t.error();
      marks.push_back(*t);
      for (int k = 0; k < repeats; ++k) {
        COAB_TRY(im.fineOp(*batch, sh::kFineOpColor, 0, sh::kFlagAlways));
        COAB_TRY(im.fineOp(*batch, sh::kFineOpColor, 1, sh::kFlagAlways));
        t = batch->timestamp();
        if (!t.ok()) return t.error();
        marks.push_back(*t);
      }
      COAB_TRY(batch->submitAndWait());
      auto ns = batch->timestampsNs();
      if (!ns.ok()) return ns.error();
      for (std::size_t k = 1; k < marks.size(); ++k) {
        ms.push_back(((*ns)[marks[k]] - (*ns)[marks[k - 1]]) * 1e-6);
      }
    } else {
      for (int k = 0; k < repeats; ++k) {
        auto batch = CommandBatch::begin(ctx);
        if (!batch.ok()) return batch.error();
        const auto t0 = std::chrono::steady_clock::now();
        COAB_TRY(im.fineOp(*batch, sh::kFineOpColor, 0, sh::kFlagAlways));
        COAB_TRY(im.fineOp(*batch, sh::kFineOpColor, 1, sh::kFlagAlways));
        COAB_TRY(batch->submitAndWait());
        ms.push_back(msSince(t0));
      }
    }
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

}  // namespace coab::diffusion
