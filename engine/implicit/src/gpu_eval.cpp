// Host driver of the GPU evaluation kernel implicit_eval.comp: packs a compiled geometry into the
// shared layout (coab_shaders/implicit_layout.h), uploads it with the points, and dispatches one
// invocation per point in as many dispatches as the device's group-count limit needs.
#include "coab/implicit/gpu_eval.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <optional>
#include <string>

#include "coab/core/float_cast.h"
#include "coab/gpu/runtime.h"

namespace coab::implicit {

namespace sh = coab::shaders;

namespace {

constexpr std::uint32_t kWorkgroupSize = 64;

Error outOfMemory() {
  return makeError(ErrorCode::kLimitExceeded, "GPU evaluation: out of host memory");
}

}  // namespace

Result<std::vector<sh::ImplicitElement>> packGeometry(const AbstractionGeometry& geometry) {
  const std::span<const CompiledElement> elements = geometry.elements();
  if (elements.size() > sh::kImplicitMaxElements) {
    return makeError(ErrorCode::kLimitExceeded,
                     "GPU evaluation: " + std::to_string(elements.size()) + " elements (at most " +
                         std::to_string(sh::kImplicitMaxElements) + ")");
  }
  try {
    std::vector<sh::ImplicitElement> out(elements.size());
    for (std::size_t i = 0; i < elements.size(); ++i) {
      const CompiledElement& e = elements[i];
      const CompiledSubvolume& s = e.subvolume;
      sh::ImplicitElement& r = out[i];
      r = sh::ImplicitElement{};
      r.origin = toFloat4(s.frame.origin, e.blend_radius);
      r.axis_x = toFloat4(s.frame.axes[0], 0.0);
      r.axis_y = toFloat4(s.frame.axes[1], 0.0);
      r.axis_z = toFloat4(s.frame.axes[2], 0.0);
      r.clip_center = toFloat4(s.clip.center, s.lipschitz);
      r.clip_half = toFloat4(s.clip.half, 0.0);
      r.mirror = e.mirrored ? toFloat4(e.mirror.normal, e.mirror.offset) : glm::vec4(0.0f);
      r.face_count = static_cast<std::uint32_t>(s.face_count);
      r.negative = e.sign == Sign::kNegative ? 1u : 0u;
      r.mirrored = e.mirrored ? 1u : 0u;
      for (int f = 0; f < s.face_count; ++f) {
        const CompiledFace& cf = s.faces[f];
        sh::ImplicitFace& rf = r.faces[f];
        rf.origin = toFloat4(cf.origin, cf.inv_scale_u);
        rf.u = toFloat4(cf.u, cf.inv_scale_v);
        rf.v = toFloat4(cf.v, 0.0);
        rf.n = toFloat4(cf.n, 0.0);
        rf.kind = cf.kind == FaceKind::kPlanar ? sh::kImplicitFacePlanar : sh::kImplicitFaceLateral;
        rf.coefficient_count = static_cast<std::uint32_t>(cf.coefficient_count);
        for (int k = 0; k < cf.coefficient_count; ++k) {
          rf.c[k / 4][k % 4] = toFloat(cf.c[static_cast<std::size_t>(k)]);
        }
      }
    }
    return out;
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

struct GpuEvaluator::Impl {
  gpu::Context context;
  gpu::ComputePipeline pipeline;
  std::uint32_t max_groups = 0;
};

GpuEvaluator::GpuEvaluator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpuEvaluator::GpuEvaluator(GpuEvaluator&&) noexcept = default;
GpuEvaluator& GpuEvaluator::operator=(GpuEvaluator&&) noexcept = default;
GpuEvaluator::~GpuEvaluator() = default;

Result<GpuEvaluator> GpuEvaluator::create(const gpu::Context& context,
                                          std::uint32_t max_groups_per_dispatch) {
  try {
    gpu::PipelineDesc desc;
    desc.shader = "implicit_eval";
    desc.storage_buffers = sh::kImplicitEvalBindingCount;
    desc.push_constant_bytes = sizeof(sh::ImplicitEvalPush);
    desc.spec_constants = {
        gpu::SpecConstant::u32(sh::kImplicitEvalSpecWorkgroupSize, kWorkgroupSize)};
    COAB_TRY(gpu::checkPipelineSupport(context, desc, kWorkgroupSize, "GPU evaluation"));
    Result<gpu::ComputePipeline> pipeline = gpu::ComputePipeline::create(context, desc);
    if (!pipeline.ok()) return pipeline.error();
    const std::uint32_t device_groups = context.limits().max_compute_work_group_count[0];
    const std::uint32_t max_groups = max_groups_per_dispatch == 0
                                         ? device_groups
                                         : std::min(device_groups, max_groups_per_dispatch);
    return GpuEvaluator(std::unique_ptr<Impl>(new Impl{
        gpu::Context::fromState(context.sharedState()), std::move(pipeline).value(), max_groups}));
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

Result<std::vector<glm::vec4>> GpuEvaluator::evaluate(const AbstractionGeometry& geometry,
                                                      std::span<const glm::vec3> points,
                                                      GpuEvalStats* stats_out) const {
  const Impl& im = *impl_;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::vec3& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return makeError(ErrorCode::kInvalidArgument,
                       "GPU evaluation: point " + std::to_string(i) + " is not finite");
    }
  }
  if (points.empty()) return std::vector<glm::vec4>{};
  Result<std::vector<sh::ImplicitElement>> packed = packGeometry(geometry);
  if (!packed.ok()) return packed.error();
  const gpu::DeviceLimits& limits = im.context.limits();
  const std::uint64_t binding =
      std::min(limits.max_storage_buffer_range, limits.max_memory_allocation_size);
  const std::uint64_t point_bytes = points.size() * sizeof(glm::vec4);
  const std::uint64_t element_bytes =
      std::max<std::uint64_t>(1, packed->size()) * sizeof(sh::ImplicitElement);
  if (point_bytes > binding || element_bytes > binding || points.size() > 0xFFFFFFFFull) {
    return makeError(ErrorCode::kLimitExceeded, "GPU evaluation: " + std::to_string(points.size()) +
                                                    " points and " +
                                                    std::to_string(packed->size()) +
                                                    " elements exceed one storage binding of " +
                                                    std::to_string(binding) + " bytes");
  }
  try {
    const gpu::Context& ctx = im.context;
    auto elements = gpu::Buffer::create(ctx, element_bytes, gpu::MemoryKind::kHostVisible);
    if (!elements.ok()) return elements.error();
    if (!packed->empty())
      COAB_TRY(elements->uploadValues(std::span<const sh::ImplicitElement>(*packed)));
    std::vector<glm::vec4> padded(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      padded[i] = glm::vec4(points[i], 0.0f);
    auto input = gpu::Buffer::create(ctx, point_bytes, gpu::MemoryKind::kHostVisible);
    if (!input.ok()) return input.error();
    COAB_TRY(input->uploadValues(std::span<const glm::vec4>(padded)));
    auto output = gpu::Buffer::create(ctx, point_bytes, gpu::MemoryKind::kHostVisible);
    if (!output.ok()) return output.error();

    auto batch = gpu::CommandBatch::begin(ctx);
    if (!batch.ok()) return batch.error();
    GpuEvalStats stats;
    std::optional<std::uint32_t> t0;
    if (limits.timestamps) {
      auto t = batch->timestamp();
      if (t.ok()) t0 = *t;
    }
    const std::uint64_t per_dispatch = std::uint64_t{im.max_groups} * kWorkgroupSize;
    for (std::uint64_t first = 0; first < points.size(); first += per_dispatch) {
      const std::uint64_t n = std::min<std::uint64_t>(per_dispatch, points.size() - first);
      sh::ImplicitEvalPush push{};
      push.point_count = static_cast<std::uint32_t>(n);
      push.point_offset = static_cast<std::uint32_t>(first);
      push.element_count = static_cast<std::uint32_t>(packed->size());
      const auto groups = static_cast<std::uint32_t>((n + kWorkgroupSize - 1) / kWorkgroupSize);
      COAB_TRY(batch->dispatch(im.pipeline, {elements->view(), input->view(), output->view()}, push,
                               {groups, 1, 1}));
      ++stats.dispatches;
    }
    std::optional<std::uint32_t> t1;
    if (t0) {
      auto t = batch->timestamp();
      if (t.ok()) t1 = *t;
    }
    COAB_TRY(batch->submitAndWait());
    if (t0 && t1) {
      auto ns = batch->timestampsNs();
      if (ns.ok()) stats.device_ns = (*ns)[*t1] - (*ns)[*t0];
    }
    std::vector<glm::vec4> results(points.size());
    COAB_TRY(output->downloadValues(std::span<glm::vec4>(results)));
    if (stats_out) *stats_out = stats;
    return results;
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
}

}  // namespace coab::implicit
