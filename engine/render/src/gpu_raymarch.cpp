// Host driver of compute_shaders/raymarch.comp (gpu_raymarch.h): packs the scene as the CPU twin
// does (raymarch_twin.h), adds what the kernel reads besides (instance boxes after the nodes, its
// own evaluation costs, the affine elements where every face is affine), uploads it, and per band
// of rows runs the walk, then batches of budgeted march dispatches over the walk's pixel list until
// every listed pixel is done, then reads the list and its results back once.
#include "coab/render/gpu_raymarch.h"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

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
  const std::uint64_t evals = 2 * instances * static_cast<std::uint64_t>(options.max_steps) +
                              sh::kRaymarchRefineSteps + sh::kRaymarchRootSteps + 1 +
                              sh::kRaymarchAoSamples * instances;
  return traversals * traversal + evals * eval + 8;
}

// Loop passes of one evaluation of `count` elements by raymarch.comp's rmEvaluateRange on one
// subgroup whose lanes evaluate the same geometry (raymarch.h): each loop runs at most its trip
// count plus one exit pass, and the loops nested in an exit pass one masked pass each. The bound
// 8 + sum_e (4 + halves (4 + sum_f (2 + n_f))) covers (elements + 4) + sum_e (halves + 3 +
// halves (faces + 2 + sum_f (n_f + 1))).
std::uint32_t kernelEvaluationCost(const sh::ImplicitElement* elements, std::uint32_t count) {
  return detail::evaluationCost(elements, count, detail::EvaluationLoopCost{8, 4, 4});
}

// The affine form of every element (raymarch.h), or nothing when a face is not affine.
std::optional<std::vector<sh::RaymarchAffineElement>> affineElements(
    const std::vector<sh::ImplicitElement>& elements) {
  std::vector<sh::RaymarchAffineElement> out(elements.size());
  const auto d3 = [](const glm::vec4& v) { return glm::dvec3(v.x, v.y, v.z); };
  for (std::size_t i = 0; i < elements.size(); ++i) {
    const sh::ImplicitElement& el = elements[i];
    sh::RaymarchAffineElement& a = out[i];
    a = sh::RaymarchAffineElement{};
    a.origin = el.origin;
    a.axis_x = el.axis_x;
    a.axis_y = el.axis_y;
    a.axis_z = el.axis_z;
    a.clip_center = el.clip_center;
    a.clip_half = el.clip_half;
    a.mirror = el.mirror;
    a.face_count = el.face_count;
    a.negative = el.negative;
    a.mirrored = el.mirrored;
    const std::uint32_t faces = std::min(el.face_count, sh::kImplicitMaxFaces);
    for (std::uint32_t f = 0; f < faces; ++f) {
      const sh::ImplicitFace& face = el.faces[f];
      const auto coefficient = [&](std::uint32_t k) {
        return k < face.coefficient_count ? static_cast<double>(face.c[k >> 2][k & 3]) : 0.0;
      };
      glm::dvec3 A;
      double b;
      if (face.kind == sh::kImplicitFacePlanar) {
        // g = n . (q - o) - (c0 + c1 s + c2 t), s = u . (q - o) / scale_u, t = v . (q - o) /
        // scale_v.
        if (face.coefficient_count > 3) return std::nullopt;
        const double inv_u = face.origin.w, inv_v = face.u.w;
        A = d3(face.n) - coefficient(1) * inv_u * d3(face.u) - coefficient(2) * inv_v * d3(face.v);
        b = -glm::dot(A, d3(face.origin)) - coefficient(0);
      } else {
        // g = rho - (c0 + c1 t), t = q.z / half height.
        if (face.coefficient_count > 2) return std::nullopt;
        A = glm::dvec3(0.0, 0.0, -coefficient(1) * static_cast<double>(face.u.w));
        b = -coefficient(0);
        a.lateral_mask |= 1u << f;
      }
      a.faces[f] = glm::vec4(static_cast<float>(A.x), static_cast<float>(A.y),
                             static_cast<float>(A.z), static_cast<float>(b));
    }
  }
  return out;
}

}  // namespace

struct GpuRayMarcher::Impl {
  gpu::Context context;
  gpu::ComputePipeline walk;             // the walk (raymarch.h)
  gpu::ComputePipeline pipeline;         // the march, general elements
  gpu::ComputePipeline affine_pipeline;  // the march, affine elements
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
  if (!dl.subgroup_basic || !dl.subgroup_arithmetic || !dl.subgroup_ballot) {
    return makeError(ErrorCode::kUnsupported,
                     "GPU ray marching: the device lacks subgroup arithmetic or ballot operations "
                     "in compute shaders");
  }
  try {
    gpu::PipelineDesc desc;
    desc.shader = "raymarch";
    desc.storage_buffers = sh::kRaymarchBindingCount;
    desc.push_constant_bytes = sizeof(sh::RaymarchPush);
    COAB_TRY(gpu::checkPipelineSupport(
        context, desc, sh::kRaymarchGroupSize * sh::kRaymarchGroupSize, "GPU ray marching"));
    desc.spec_constants = {gpu::SpecConstant::u32(sh::kRaymarchSpecAffine, 0),
                           gpu::SpecConstant::u32(sh::kRaymarchSpecWalk, 1)};
    Result<gpu::ComputePipeline> walk = gpu::ComputePipeline::create(context, desc);
    if (!walk.ok()) return walk.error();
    desc.spec_constants[1] = gpu::SpecConstant::u32(sh::kRaymarchSpecWalk, 0);
    Result<gpu::ComputePipeline> pipeline = gpu::ComputePipeline::create(context, desc);
    if (!pipeline.ok()) return pipeline.error();
    desc.spec_constants[0] = gpu::SpecConstant::u32(sh::kRaymarchSpecAffine, 1);
    Result<gpu::ComputePipeline> affine = gpu::ComputePipeline::create(context, desc);
    if (!affine.ok()) return affine.error();
    // The budget counts the loop passes of a whole subgroup (raymarch.h), as lavapipe's iteration
    // limit does for its SIMD vectors.
    const std::uint32_t budget = sh::kRaymarchMaxLoopBudget;
    return GpuRayMarcher(std::unique_ptr<Impl>(
        new Impl{gpu::Context::fromState(context.sharedState()), std::move(walk).value(),
                 std::move(pipeline).value(), std::move(affine).value(), limits, budget}));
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
  // After the BVH's nodes, one box per instance (RaymarchNode::bounds; raymarch.h), so that the
  // traversal loads one box whichever it tests.
  const std::uint32_t node_count = static_cast<std::uint32_t>(packed->nodes.size());
  try {
    for (const sh::RaymarchInstance& inst : packed->instances) {
      sh::RaymarchNode box{};
      box.bounds_min = inst.bounds_min;
      box.bounds_max = inst.bounds_max;
      packed->nodes.push_back(box);
    }
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
  // The kernel's own bound on the loop passes of an evaluation replaces the twin's.
  packed->max_cost = 0;
  for (sh::RaymarchInstance& inst : packed->instances) {
    inst.cost =
        kernelEvaluationCost(packed->elements.data() + inst.element_offset, inst.element_count);
    packed->max_cost = std::max(packed->max_cost, inst.cost);
  }
  const std::uint32_t budget =
      im.limits.loop_budget == 0 ? im.default_budget : im.limits.loop_budget;
  // A subgroup must be able to take one evaluation step within one dispatch.
  if (std::uint64_t{packed->max_cost} + sh::kRaymarchStepOverhead > budget) {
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
  // A dispatch advances an unfinished subgroup by at least one pass of one lane; a pass costs at
  // most kRaymarchStepOverhead times its work units, and a subgroup of s lanes holds at most s
  // times one pixel's work.
  const std::uint64_t per_dispatch = budget - packed->max_cost - sh::kRaymarchStepOverhead + 1;
  const std::uint64_t lanes = std::max<std::uint32_t>(1, im.context.limits().subgroup_size);
  const std::uint64_t max_dispatches = std::min<std::uint64_t>(
      lanes * sh::kRaymarchStepOverhead * workBound(*packed, options) / per_dispatch + 2, 10000000);

  try {
    const gpu::Context& ctx = im.context;
    auto elements = gpu::Buffer::create(ctx, element_bytes, gpu::MemoryKind::kDeviceLocal);
    if (!elements.ok()) return elements.error();
    COAB_TRY(elements->uploadValues(std::span<const sh::ImplicitElement>(packed->elements)));
    const std::optional<std::vector<sh::RaymarchAffineElement>> affine =
        affineElements(packed->elements);
    std::optional<gpu::Buffer> affine_buffer;
    if (affine) {
      const std::uint64_t affine_bytes = affine->size() * sizeof(sh::RaymarchAffineElement);
      if (affine_bytes > binding) {
        return makeError(ErrorCode::kLimitExceeded,
                         "GPU ray marching: the scene exceeds a storage binding");
      }
      auto b = gpu::Buffer::create(ctx, affine_bytes, gpu::MemoryKind::kDeviceLocal);
      if (!b.ok()) return b.error();
      COAB_TRY(b->uploadValues(std::span<const sh::RaymarchAffineElement>(*affine)));
      affine_buffer.emplace(std::move(b).value());
    }
    const gpu::ComputePipeline& pipeline = affine ? im.affine_pipeline : im.pipeline;
    auto instances = gpu::Buffer::create(ctx, instance_bytes, gpu::MemoryKind::kDeviceLocal);
    if (!instances.ok()) return instances.error();
    COAB_TRY(instances->uploadValues(std::span<const sh::RaymarchInstance>(packed->instances)));
    auto nodes = gpu::Buffer::create(ctx, node_bytes, gpu::MemoryKind::kDeviceLocal);
    if (!nodes.ok()) return nodes.error();
    COAB_TRY(nodes->uploadValues(std::span<const sh::RaymarchNode>(packed->nodes)));
    const std::uint64_t state_bytes = band_rows * width * sizeof(sh::RaymarchState);
    auto states = gpu::Buffer::create(ctx, state_bytes, gpu::MemoryKind::kHostVisible);
    if (!states.ok()) return states.error();
    auto counters = gpu::Buffer::create(ctx, (sh::kRaymarchMaxBatch + 1) * sizeof(std::uint32_t),
                                        gpu::MemoryKind::kHostVisible);
    if (!counters.ok()) return counters.error();
    // One list entry (and result) per walk invocation of a band.
    constexpr std::uint64_t kGroup = sh::kRaymarchGroupSize;
    const std::uint64_t max_entries =
        ((width + kGroup - 1) / kGroup) * ((band_rows + kGroup - 1) / kGroup) * kGroup * kGroup;
    if (max_entries * sizeof(sh::RaymarchResult) > binding) {
      return makeError(ErrorCode::kLimitExceeded,
                       "GPU ray marching: one band's results exceed a storage binding of " +
                           std::to_string(binding) + " bytes");
    }
    auto list = gpu::Buffer::create(ctx, max_entries * sizeof(std::uint32_t),
                                    gpu::MemoryKind::kHostVisible);
    if (!list.ok()) return list.error();
    auto results = gpu::Buffer::create(ctx, max_entries * sizeof(sh::RaymarchResult),
                                       gpu::MemoryKind::kHostVisible);
    if (!results.ok()) return results.error();

    RenderBuffers out;
    out.width = options.width;
    out.height = options.height;
    const std::size_t pixels = static_cast<std::size_t>(width * height);
    out.depth.resize(pixels);
    out.normal.resize(pixels);
    out.light.resize(pixels);
    out.instance.resize(pixels);
    std::vector<std::uint32_t> band_list;
    std::vector<sh::RaymarchResult> band_results;

    sh::RaymarchPush push = detail::makePush(scene, camera, options, node_count);
    push.loop_budget = budget;
    GpuMarchStats stats;
    stats.affine_faces = affine.has_value();
    for (std::uint64_t row0 = 0; row0 < height; row0 += band_rows) {
      const std::uint64_t rows = std::min(band_rows, height - row0);
      push.row_offset = static_cast<std::uint32_t>(row0);
      push.band_rows = static_cast<std::uint32_t>(rows);
      const gpu::GroupCount walk_groups{
          static_cast<std::uint32_t>((width + sh::kRaymarchGroupSize - 1) / sh::kRaymarchGroupSize),
          static_cast<std::uint32_t>((rows + sh::kRaymarchGroupSize - 1) / sh::kRaymarchGroupSize),
          1};
      const gpu::BufferView views[sh::kRaymarchBindingCount] = {
          elements->view(), instances->view(),
          nodes->view(),    states->view(0, rows * width * sizeof(sh::RaymarchState)),
          counters->view(), affine_buffer ? affine_buffer->view() : elements->view(),
          list->view(),     results->view()};
      // Records `n` dispatches of `kernel` (counters 0..n-1 cleared first; for the walk all of
      // them and the list), runs them and returns the counter of the last (the walk: the list's
      // length).
      const auto run = [&](const gpu::ComputePipeline& kernel, std::uint32_t n,
                           const gpu::GroupCount& groups, bool walk) -> Result<std::uint32_t> {
        auto batch = gpu::CommandBatch::begin(ctx);
        if (!batch.ok()) return batch.error();
        COAB_TRY(batch->fill(walk
                                 ? counters->view()
                                 : counters->view(0, sh::kRaymarchMaxBatch * sizeof(std::uint32_t)),
                             0u));
        if (walk) COAB_TRY(batch->fill(list->view(), sh::kNoIndex));
        batch->barrier();
        std::optional<std::uint32_t> t0;
        if (dl.timestamps) {
          auto t = batch->timestamp();
          if (t.ok()) t0 = *t;
        }
        for (std::uint32_t k = 0; k < n; ++k) {
          push.counter = k;
          COAB_TRY(batch->dispatch(kernel, std::span<const gpu::BufferView>(views),
                                   std::as_bytes(std::span<const sh::RaymarchPush>(&push, 1)),
                                   groups));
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
        std::uint32_t value = 0;
        COAB_TRY(counters->downloadValues(std::span<std::uint32_t>(&value, 1),
                                          walk ? sh::kRaymarchListCount : n - 1));
        return value;
      };
      Result<std::uint32_t> listed = run(im.walk, 1, walk_groups, true);
      if (!listed.ok()) return listed.error();
      if (*listed > 0) {
        constexpr std::uint32_t kEntries = sh::kRaymarchGroupSize * sh::kRaymarchGroupSize;
        const std::uint32_t list_groups = (*listed + kEntries - 1) / kEntries;
        const std::uint32_t gx = std::min<std::uint32_t>(list_groups, 32768);
        const gpu::GroupCount groups{gx, (list_groups + gx - 1) / gx, 1};
        std::uint64_t done_dispatches = 0;
        std::uint32_t batch_size = 1;
        for (;;) {
          if (done_dispatches >= max_dispatches) {
            return makeError(ErrorCode::kLimitExceeded,
                             "GPU ray marching: the march did not finish within " +
                                 std::to_string(max_dispatches) + " dispatches");
          }
          Result<std::uint32_t> unfinished = run(pipeline, batch_size, groups, false);
          if (!unfinished.ok()) return unfinished.error();
          done_dispatches += batch_size;
          if (*unfinished == 0) break;
          batch_size = std::min<std::uint32_t>(batch_size * 2, sh::kRaymarchMaxBatch);
        }
      }
      // Pixels the walk finished missed every box (the kernel's miss outputs); the others' outputs
      // are their list entries' results.
      const std::size_t band_first = static_cast<std::size_t>(row0 * width);
      const std::size_t band_pixels = static_cast<std::size_t>(rows * width);
      std::fill_n(out.depth.begin() + static_cast<std::ptrdiff_t>(band_first), band_pixels,
                  std::numeric_limits<float>::infinity());
      std::fill_n(out.normal.begin() + static_cast<std::ptrdiff_t>(band_first), band_pixels,
                  glm::vec3(0.0f));
      std::fill_n(out.light.begin() + static_cast<std::ptrdiff_t>(band_first), band_pixels, 0.0f);
      std::fill_n(out.instance.begin() + static_cast<std::ptrdiff_t>(band_first), band_pixels,
                  sh::kNoIndex);
      if (*listed > 0) {
        band_list.resize(*listed);
        band_results.resize(*listed);
        COAB_TRY(list->downloadValues(std::span<std::uint32_t>(band_list)));
        COAB_TRY(results->downloadValues(std::span<sh::RaymarchResult>(band_results)));
        for (std::size_t i = 0; i < band_list.size(); ++i) {
          if (band_list[i] == sh::kNoIndex) continue;
          const sh::RaymarchResult& r = band_results[i];
          const std::size_t p = band_first + band_list[i];
          out.depth[p] = r.normal_depth.w;
          out.normal[p] = glm::vec3(r.normal_depth);
          out.light[p] = r.light;
          out.instance[p] = r.instance;
        }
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
