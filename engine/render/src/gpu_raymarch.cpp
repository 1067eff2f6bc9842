// Host driver of compute_shaders/raymarch.comp (gpu_raymarch.h): packs the scene as the CPU twin
// does (raymarch_twin.h), uploads it, and runs batches of budgeted dispatches per band of rows
// until every pixel of the band is done, then reads the band's states back once.
#include "coab/render/gpu_raymarch.h"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "coab/gpu/runtime.h"
#include "coab_shaders/raymarch.h"
#include "raymarch_twin.h"

namespace coab::render {

namespace sh = coab::shaders;

namespace {

Error outOfMemory() {
  return makeError(ErrorCode::kLimitExceeded, "GPU ray marching: out of host memory");
}

// A bound on the loop units one pixel's whole march can take (raymarch.h): every traversal
// visits each node and leaf slot at most once, and every march at most max_steps evaluations.
std::uint64_t workBound(const detail::PackedScene& scene, const MarchOptions& options) {
  const std::uint64_t nodes = scene.nodes.size();
  const std::uint64_t instances = scene.instances.size();
  const std::uint64_t eval = std::uint64_t{scene.max_cost} + 1;
  const std::uint64_t traversal = 2 * (nodes + instances) + 2;
  const std::uint64_t traversals = 2 + sh::kRaymarchAoSamples;
  const std::uint64_t evals = 2 * instances * static_cast<std::uint64_t>(options.max_steps) + 3 +
                              sh::kRaymarchBisectionSteps + sh::kRaymarchAoSamples * instances;
  return traversals * traversal + evals * eval + 8;
}

}  // namespace

struct GpuRayMarcher::Impl {
  gpu::Context context;
  gpu::ComputePipeline pipeline;
  GpuMarchLimits limits;
  std::uint32_t default_budget = sh::kRaymarchMaxLoopBudget;
};

GpuRayMarcher::GpuRayMarcher(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpuRayMarcher::GpuRayMarcher(GpuRayMarcher&&) noexcept = default;
GpuRayMarcher& GpuRayMarcher::operator=(GpuRayMarcher&&) noexcept = default;
GpuRayMarcher::~GpuRayMarcher() = default;

Result<GpuRayMarcher> GpuRayMarcher::create(const gpu::Context& context,
                                            const GpuMarchLimits& limits) {
  if (limits.loop_budget > sh::kRaymarchMaxLoopBudget) {
    return makeError(ErrorCode::kInvalidArgument, "GPU ray marching: loop budget over " +
                                                      std::to_string(sh::kRaymarchMaxLoopBudget));
  }
  const gpu::DeviceLimits& dl = context.limits();
  constexpr std::uint32_t kGroup = sh::kRaymarchGroupSize;
  if (kGroup > dl.max_compute_work_group_size[0] || kGroup > dl.max_compute_work_group_size[1] ||
      kGroup * kGroup > dl.max_compute_work_group_invocations) {
    return makeError(ErrorCode::kUnsupported,
                     "GPU ray marching: the device cannot run 8 x 8 workgroups");
  }
  if (dl.max_storage_buffers_per_stage < sh::kRaymarchBindingCount ||
      dl.max_push_constants_bytes < sizeof(sh::RaymarchPush)) {
    return makeError(ErrorCode::kUnsupported,
                     "GPU ray marching: too few storage buffers or push-constant bytes");
  }
  try {
    gpu::PipelineDesc desc;
    desc.shader = "raymarch";
    desc.storage_buffers = sh::kRaymarchBindingCount;
    desc.push_constant_bytes = sizeof(sh::RaymarchPush);
    Result<gpu::ComputePipeline> pipeline = gpu::ComputePipeline::create(context, desc);
    if (!pipeline.ok()) return pipeline.error();
    // On a CPU device (lavapipe) the iteration limit counts the loop back-edges of a whole SIMD
    // vector of invocations (subgroup_size lanes), which is at most the sum of the lanes' own
    // counts: each lane gets 1 / subgroup_size of the limit.
    std::uint32_t budget = sh::kRaymarchMaxLoopBudget;
    if (context.device().type == gpu::DeviceType::kCpu) {
      budget /= std::max<std::uint32_t>(1, dl.subgroup_size);
    }
    return GpuRayMarcher(
        std::unique_ptr<Impl>(new Impl{gpu::Context::fromState(context.sharedState()),
                                       std::move(pipeline).value(), limits, budget}));
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

Result<RenderBuffers> GpuRayMarcher::render(const RenderScene& scene, const Camera& camera,
                                            const MarchOptions& options,
                                            GpuMarchStats* stats_out) const {
  const Impl& im = *impl_;
  COAB_TRY(detail::validateMarch(camera, options));
  Result<detail::PackedScene> packed = detail::packScene(scene, options);
  if (!packed.ok()) return packed.error();
  const std::uint32_t budget =
      im.limits.loop_budget == 0 ? im.default_budget : im.limits.loop_budget;
  // A pixel must be able to take one evaluation step within one dispatch.
  if (std::uint64_t{packed->max_cost} + 2 > budget) {
    return makeError(
        ErrorCode::kLimitExceeded,
        "GPU ray marching: one evaluation of a geometry takes " + std::to_string(packed->max_cost) +
            " loop iterations, over the per-dispatch budget of " + std::to_string(budget));
  }
  const gpu::DeviceLimits& dl = im.context.limits();
  const std::uint64_t binding =
      std::min(dl.max_storage_buffer_range, dl.max_memory_allocation_size);
  const std::uint64_t width = static_cast<std::uint64_t>(options.width);
  const std::uint64_t height = static_cast<std::uint64_t>(options.height);
  std::uint64_t band_rows = binding / (width * sizeof(sh::RaymarchState));
  if (im.limits.band_rows != 0) band_rows = std::min<std::uint64_t>(band_rows, im.limits.band_rows);
  band_rows = std::min(band_rows, height);
  const std::uint64_t element_bytes = packed->elements.size() * sizeof(sh::ImplicitElement);
  const std::uint64_t instance_bytes = packed->instances.size() * sizeof(sh::RaymarchInstance);
  const std::uint64_t node_bytes = packed->nodes.size() * sizeof(sh::RaymarchNode);
  if (band_rows == 0 || element_bytes > binding || instance_bytes > binding ||
      node_bytes > binding || element_bytes == 0) {
    return makeError(ErrorCode::kLimitExceeded,
                     "GPU ray marching: the scene or one image row exceeds a storage binding of " +
                         std::to_string(binding) + " bytes");
  }
  const std::uint64_t per_dispatch = budget - packed->max_cost - 1;
  const std::uint64_t max_dispatches =
      std::min<std::uint64_t>(workBound(*packed, options) / per_dispatch + 2, 10000000);

  try {
    const gpu::Context& ctx = im.context;
    auto elements = gpu::Buffer::create(ctx, element_bytes, gpu::MemoryKind::kDeviceLocal);
    if (!elements.ok()) return elements.error();
    COAB_TRY(elements->uploadValues(std::span<const sh::ImplicitElement>(packed->elements)));
    auto instances = gpu::Buffer::create(ctx, instance_bytes, gpu::MemoryKind::kDeviceLocal);
    if (!instances.ok()) return instances.error();
    COAB_TRY(instances->uploadValues(std::span<const sh::RaymarchInstance>(packed->instances)));
    auto nodes = gpu::Buffer::create(ctx, node_bytes, gpu::MemoryKind::kDeviceLocal);
    if (!nodes.ok()) return nodes.error();
    COAB_TRY(nodes->uploadValues(std::span<const sh::RaymarchNode>(packed->nodes)));
    const std::uint64_t state_bytes = band_rows * width * sizeof(sh::RaymarchState);
    auto states = gpu::Buffer::create(ctx, state_bytes, gpu::MemoryKind::kHostVisible);
    if (!states.ok()) return states.error();
    auto counters = gpu::Buffer::create(ctx, sh::kRaymarchMaxBatch * sizeof(std::uint32_t),
                                        gpu::MemoryKind::kHostVisible);
    if (!counters.ok()) return counters.error();

    RenderBuffers out;
    out.width = options.width;
    out.height = options.height;
    const std::size_t pixels = static_cast<std::size_t>(width * height);
    out.depth.resize(pixels);
    out.normal.resize(pixels);
    out.light.resize(pixels);
    out.instance.resize(pixels);
    std::vector<sh::RaymarchState> band_states;

    sh::RaymarchPush push =
        detail::makePush(scene, camera, options, static_cast<std::uint32_t>(packed->nodes.size()));
    push.loop_budget = budget;
    const std::uint32_t base_flags = push.flags;
    GpuMarchStats stats;
    for (std::uint64_t row0 = 0; row0 < height; row0 += band_rows) {
      const std::uint64_t rows = std::min(band_rows, height - row0);
      push.row_offset = static_cast<std::uint32_t>(row0);
      push.band_rows = static_cast<std::uint32_t>(rows);
      const gpu::GroupCount groups{
          static_cast<std::uint32_t>((width + sh::kRaymarchGroupSize - 1) / sh::kRaymarchGroupSize),
          static_cast<std::uint32_t>((rows + sh::kRaymarchGroupSize - 1) / sh::kRaymarchGroupSize),
          1};
      std::uint64_t done_dispatches = 0;
      std::uint32_t batch_size = 1;
      bool first = true;
      for (;;) {
        if (done_dispatches >= max_dispatches) {
          return makeError(ErrorCode::kLimitExceeded,
                           "GPU ray marching: the march did not finish within " +
                               std::to_string(max_dispatches) + " dispatches");
        }
        auto batch = gpu::CommandBatch::begin(ctx);
        if (!batch.ok()) return batch.error();
        COAB_TRY(batch->fill(counters->view(), 0u));
        batch->barrier();
        std::optional<std::uint32_t> t0;
        if (dl.timestamps) {
          auto t = batch->timestamp();
          if (t.ok()) t0 = *t;
        }
        const std::uint32_t n = batch_size;
        for (std::uint32_t k = 0; k < n; ++k) {
          push.flags = base_flags | (first ? sh::kRaymarchFlagInit : 0u);
          push.counter = k;
          first = false;
          COAB_TRY(batch->dispatch(
              im.pipeline,
              {elements->view(), instances->view(), nodes->view(),
               states->view(0, rows * width * sizeof(sh::RaymarchState)), counters->view()},
              push, groups));
          batch->barrier();
        }
        std::optional<std::uint32_t> t1;
        if (t0) {
          auto t = batch->timestamp();
          if (t.ok()) t1 = *t;
        }
        COAB_TRY(batch->submitAndWait());
        if (t0 && t1) {
          auto ns = batch->timestampsNs();
          if (ns.ok()) stats.device_ns += (*ns)[*t1] - (*ns)[*t0];
        }
        stats.dispatches += n;
        done_dispatches += n;
        std::uint32_t unfinished = 0;
        COAB_TRY(counters->downloadValues(std::span<std::uint32_t>(&unfinished, 1), n - 1));
        if (unfinished == 0) break;
        batch_size = std::min<std::uint32_t>(batch_size * 2, sh::kRaymarchMaxBatch);
      }
      band_states.resize(static_cast<std::size_t>(rows * width));
      COAB_TRY(states->downloadValues(std::span<sh::RaymarchState>(band_states)));
      for (std::size_t i = 0; i < band_states.size(); ++i) {
        const sh::RaymarchState& s = band_states[i];
        const std::size_t p = static_cast<std::size_t>(row0 * width) + i;
        out.depth[p] = s.normal_depth.w;
        out.normal[p] = glm::vec3(s.normal_depth);
        out.light[p] = s.light;
        out.instance[p] = s.instance;
      }
      ++stats.bands;
    }
    if (stats_out) *stats_out = stats;
    return out;
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

}  // namespace coab::render
