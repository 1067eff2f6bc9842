// Mesh bounds and surface area: the CPU twin (the specification) and the GPU driver of the
// kernels mesh_reduce.comp (pass 1: triangles -> one partial per workgroup) and
// mesh_reduce_combine.comp (pass 2, repeated: partials -> fewer partials).
//
// Layout on the device (all sizes respect DeviceLimits; see coab_shaders/mesh_reduce.h):
//  - positions in up to 4 pages of floor(B / 12) vertices, one buffer and binding each, where B
//    is the binding size (max_storage_buffer_range, max_memory_allocation_size, tuning cap);
//  - triangles in chunks of floor(B / 12), one buffer each, one set of pass-1 dispatches each;
//  - dispatches of at most max_compute_work_group_count[0] groups, the excess in further
//    dispatches with a group offset;
//  - each invocation folds K items (K <= kMeshReduceMaxItemsPerInvocation), so no invocation
//    loops more than K + log2(W) times.
// Everything is recorded into one command batch with a barrier between dependent passes.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "coab/gpu/mesh_reduce.h"
#include "coab/gpu/runtime.h"
#include "coab_shaders/mesh_reduce.h"

namespace coab::gpu {

namespace sh = coab::shaders;

namespace {

constexpr std::uint32_t kDefaultWorkgroupSize = 128;
constexpr std::uint32_t kDefaultItemsPerInvocation = 4;
constexpr std::uint32_t kCombineItemsPerInvocation = 8;
constexpr std::uint64_t kVertexBytes = 3 * sizeof(float);
constexpr std::uint64_t kTriangleBytes = 3 * sizeof(std::uint32_t);
constexpr std::uint64_t kPartialBytes = sizeof(sh::MeshReducePartial);

// Why triangle t cannot be reduced (an index out of range or a non-finite corner), or nullopt.
// The CPU twin and the GPU path both describe the first such triangle with it.
std::optional<std::string> triangleProblem(std::span<const glm::vec3> positions,
                                           std::span<const glm::uvec3> triangles, std::size_t t) {
  const glm::uvec3& tri = triangles[t];
  for (int k = 0; k < 3; ++k) {
    if (tri[k] >= positions.size()) {
      return "triangle " + std::to_string(t) + ": vertex index " + std::to_string(tri[k]) +
             " out of range (" + std::to_string(positions.size()) + " vertices)";
    }
  }
  for (int k = 0; k < 3; ++k) {
    const glm::vec3& p = positions[tri[k]];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return "triangle " + std::to_string(t) + ": vertex " + std::to_string(tri[k]) +
             " has a non-finite coordinate";
    }
  }
  return std::nullopt;
}

Error emptyMesh() {
  return makeError(ErrorCode::kEmpty, "no triangles to reduce");
}

std::uint64_t ceilDiv(std::uint64_t a, std::uint64_t b) {
  return (a + b - 1) / b;
}

// Inverse of orderedKey in mesh_reduce_common.glsl.
double fromKey(std::uint32_t key) {
  const std::uint32_t bits = (key & 0x80000000u) != 0 ? (key & 0x7FFFFFFFu) : ~key;
  return static_cast<double>(std::bit_cast<float>(bits));
}

Error outOfMemory(const char* what) {
  return makeError(ErrorCode::kLimitExceeded, std::string(what) + ": out of host memory");
}

}  // namespace

Result<MeshBoundsArea> reduceMeshBoundsAreaCpu(std::span<const glm::vec3> positions,
                                               std::span<const glm::uvec3> triangles) {
  if (triangles.empty()) return emptyMesh();
  try {
    // Plain scalar code: this is also the CPU fallback path, and it must stay quick in Debug
    // builds. Bounds are taken over floats (exact; converted to double at the end); the area of
    // each triangle is mesh::triangleArea's formula, term for term: corners widened to double,
    // 0.5 * sqrt(dot(w, w)) with w = (b - a) x (c - a).
    constexpr float kInf = std::numeric_limits<float>::infinity();
    constexpr float kMax = std::numeric_limits<float>::max();
    float lo[3] = {kInf, kInf, kInf};
    float hi[3] = {-kInf, -kInf, -kInf};
    double area = 0.0;
    const std::size_t n = positions.size();
    for (std::size_t t = 0; t < triangles.size(); ++t) {
      const glm::uvec3 tri = triangles[t];
      if (tri.x >= n || tri.y >= n || tri.z >= n) {
        return makeError(ErrorCode::kInvalidArgument, *triangleProblem(positions, triangles, t));
      }
      const glm::vec3 corners[3] = {positions[tri.x], positions[tri.y], positions[tri.z]};
      bool finite = true;
      for (const glm::vec3& p : corners) {
        // Finite iff within [-max, max]: NaN fails every comparison.
        finite = finite && p.x >= -kMax && p.x <= kMax && p.y >= -kMax && p.y <= kMax &&
                 p.z >= -kMax && p.z <= kMax;
        if (p.x < lo[0]) lo[0] = p.x;
        if (p.y < lo[1]) lo[1] = p.y;
        if (p.z < lo[2]) lo[2] = p.z;
        if (p.x > hi[0]) hi[0] = p.x;
        if (p.y > hi[1]) hi[1] = p.y;
        if (p.z > hi[2]) hi[2] = p.z;
      }
      if (!finite) {
        return makeError(ErrorCode::kInvalidArgument, *triangleProblem(positions, triangles, t));
      }
      const glm::vec3& a = corners[0];
      const glm::vec3& b = corners[1];
      const glm::vec3& c = corners[2];
      const double ux = double{b.x} - double{a.x}, uy = double{b.y} - double{a.y},
                   uz = double{b.z} - double{a.z};
      const double vx = double{c.x} - double{a.x}, vy = double{c.y} - double{a.y},
                   vz = double{c.z} - double{a.z};
      const double wx = uy * vz - vy * uz, wy = uz * vx - vz * ux, wz = ux * vy - vx * uy;
      area += 0.5 * std::sqrt(wx * wx + wy * wy + wz * wz);
    }
    MeshBoundsArea out;
    out.min = glm::dvec3(lo[0], lo[1], lo[2]);
    out.max = glm::dvec3(hi[0], hi[1], hi[2]);
    out.area = area;
    return out;
  } catch (const std::bad_alloc&) {
    return outOfMemory("mesh reduction");
  }
}

struct MeshReducer::Impl {
  Context context;
  ComputePipeline pass1;
  ComputePipeline combine;
  std::uint32_t workgroup = kDefaultWorkgroupSize;
  std::uint32_t items = kDefaultItemsPerInvocation;
  std::uint64_t input_binding_bytes = 0;    // position pages and triangle chunks
  std::uint64_t partial_binding_bytes = 0;  // partial buffers
  std::uint32_t max_groups = 0;
};

MeshReducer::MeshReducer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MeshReducer::MeshReducer(MeshReducer&&) noexcept = default;
MeshReducer& MeshReducer::operator=(MeshReducer&&) noexcept = default;
MeshReducer::~MeshReducer() = default;

Result<MeshReducer> MeshReducer::create(const Context& context, const MeshReduceTuning& tuning) {
  const DeviceLimits& limits = context.limits();
  const std::uint32_t w =
      tuning.workgroup_size == 0 ? kDefaultWorkgroupSize : tuning.workgroup_size;
  if (!std::has_single_bit(w) || w > sh::kMeshReduceMaxWorkgroupSize) {
    return makeError(ErrorCode::kInvalidArgument,
                     "mesh reduction: workgroup size " + std::to_string(w) +
                         " (a power of two up to " +
                         std::to_string(sh::kMeshReduceMaxWorkgroupSize) + " is needed)");
  }
  if (tuning.items_per_invocation > sh::kMeshReduceMaxItemsPerInvocation) {
    return makeError(ErrorCode::kInvalidArgument,
                     "mesh reduction: " + std::to_string(tuning.items_per_invocation) +
                         " items per invocation (at most " +
                         std::to_string(sh::kMeshReduceMaxItemsPerInvocation) + ")");
  }
  if (w * kPartialBytes > limits.max_compute_shared_memory_bytes) {
    return makeError(ErrorCode::kUnsupported,
                     "mesh reduction: workgroups of " + std::to_string(w) + " invocations need " +
                         std::to_string(w * kPartialBytes) +
                         " bytes of shared memory, the device has " +
                         std::to_string(limits.max_compute_shared_memory_bytes));
  }
  try {
    const std::vector<SpecConstant> spec = {SpecConstant::u32(sh::kMeshReduceSpecWorkgroupSize, w)};
    const PipelineDesc pass1_desc{"mesh_reduce", sh::kMeshReduceBindingCount,
                                  sizeof(sh::MeshReducePush), spec};
    COAB_TRY(checkPipelineSupport(context, pass1_desc, w, "mesh reduction"));
    auto pass1 = ComputePipeline::create(context, pass1_desc);
    if (!pass1.ok()) return pass1.error();
    auto combine = ComputePipeline::create(
        context,
        {"mesh_reduce_combine", sh::kMeshCombineBindingCount, sizeof(sh::MeshCombinePush), spec});
    if (!combine.ok()) return combine.error();

    auto impl =
        std::unique_ptr<Impl>(new Impl{Context::fromState(context.sharedState()),
                                       std::move(pass1).value(), std::move(combine).value()});
    impl->workgroup = w;
    impl->items =
        tuning.items_per_invocation == 0 ? kDefaultItemsPerInvocation : tuning.items_per_invocation;
    const std::uint64_t device_binding =
        std::min(limits.max_storage_buffer_range, limits.max_memory_allocation_size);
    impl->partial_binding_bytes = device_binding;
    impl->input_binding_bytes = tuning.max_binding_bytes == 0
                                    ? device_binding
                                    : std::min(device_binding, tuning.max_binding_bytes);
    if (impl->input_binding_bytes < kVertexBytes) {
      return makeError(ErrorCode::kInvalidArgument, "mesh reduction: bindings of " +
                                                        std::to_string(impl->input_binding_bytes) +
                                                        " bytes cannot hold one vertex");
    }
    impl->max_groups =
        tuning.max_groups_per_dispatch == 0
            ? limits.max_compute_work_group_count[0]
            : std::min(limits.max_compute_work_group_count[0], tuning.max_groups_per_dispatch);
    return MeshReducer(std::move(impl));
  } catch (const std::bad_alloc&) {
    return outOfMemory("mesh reduction");
  }
}

Result<MeshBoundsArea> MeshReducer::reduce(std::span<const glm::vec3> positions,
                                           std::span<const glm::uvec3> triangles,
                                           MeshReduceStats* stats_out) const {
  const Impl& im = *impl_;
  if (triangles.empty()) return emptyMesh();
  if (triangles.size() >= sh::kNoIndex) {
    return makeError(ErrorCode::kLimitExceeded,
                     "mesh reduction: " + std::to_string(triangles.size()) +
                         " triangles (the GPU path takes fewer than 2^32 - 1)");
  }
  if (positions.empty()) {  // every index is out of range: report triangle 0, as the CPU does
    return makeError(ErrorCode::kInvalidArgument, *triangleProblem(positions, triangles, 0));
  }
  const std::uint64_t vertices_per_page = im.input_binding_bytes / kVertexBytes;
  const std::uint64_t pages = ceilDiv(positions.size(), vertices_per_page);
  if (pages > sh::kMeshReducePositionPages || vertices_per_page > sh::kNoIndex) {
    return makeError(ErrorCode::kLimitExceeded,
                     "mesh reduction: " + std::to_string(positions.size()) +
                         " vertices exceed the GPU path's " +
                         std::to_string(sh::kMeshReducePositionPages * vertices_per_page) +
                         " (4 bindings of " + std::to_string(vertices_per_page) + ")");
  }
  const std::uint64_t triangles_per_chunk = im.input_binding_bytes / kTriangleBytes;
  const std::uint64_t chunks = ceilDiv(triangles.size(), triangles_per_chunk);

  // Items per invocation: raised (doubling) until pass 1's partials fit one binding.
  const std::uint64_t w = im.workgroup;
  std::uint64_t items = im.items;
  std::uint64_t pass1_groups = 0;
  for (;;) {
    pass1_groups = 0;
    for (std::uint64_t c = 0; c < chunks; ++c) {
      const std::uint64_t n =
          std::min(triangles_per_chunk, triangles.size() - c * triangles_per_chunk);
      pass1_groups += ceilDiv(n, w * items);
    }
    if (pass1_groups * kPartialBytes <= im.partial_binding_bytes) break;
    if (items * 2 > sh::kMeshReduceMaxItemsPerInvocation) {
      return makeError(ErrorCode::kLimitExceeded,
                       "mesh reduction: " + std::to_string(triangles.size()) +
                           " triangles need more partials than one binding holds");
    }
    items *= 2;
  }

  try {
    MeshReduceStats stats;
    stats.position_pages = static_cast<std::uint32_t>(pages);
    stats.triangle_chunks = static_cast<std::uint32_t>(chunks);
    stats.pass1_groups = pass1_groups;
    const Context& ctx = im.context;

    // Inputs: host-visible buffers, written by memcpy and read once by the kernel.
    std::vector<Buffer> page_buffers;
    for (std::uint64_t p = 0; p < pages; ++p) {
      const std::uint64_t first = p * vertices_per_page;
      const std::uint64_t n = std::min(vertices_per_page, positions.size() - first);
      auto buffer = Buffer::create(ctx, n * kVertexBytes, MemoryKind::kHostVisible);
      if (!buffer.ok()) return buffer.error();
      COAB_TRY(buffer->uploadValues(positions.subspan(first, n)));
      stats.largest_binding_bytes = std::max(stats.largest_binding_bytes, buffer->size());
      page_buffers.push_back(std::move(buffer).value());
    }
    std::vector<Buffer> chunk_buffers;
    for (std::uint64_t c = 0; c < chunks; ++c) {
      const std::uint64_t first = c * triangles_per_chunk;
      const std::uint64_t n = std::min(triangles_per_chunk, triangles.size() - first);
      auto buffer = Buffer::create(ctx, n * kTriangleBytes, MemoryKind::kHostVisible);
      if (!buffer.ok()) return buffer.error();
      COAB_TRY(buffer->uploadValues(triangles.subspan(first, n)));
      stats.largest_binding_bytes = std::max(stats.largest_binding_bytes, buffer->size());
      chunk_buffers.push_back(std::move(buffer).value());
    }

    // Partial levels: pass 1 writes level 0; each combine round writes the next. The last
    // level (one partial) is host-visible for the readback.
    std::vector<std::uint64_t> level_counts = {pass1_groups};
    while (level_counts.back() > 1) {
      level_counts.push_back(ceilDiv(level_counts.back(), w * kCombineItemsPerInvocation));
    }
    std::vector<Buffer> levels;
    for (std::size_t l = 0; l < level_counts.size(); ++l) {
      const bool last = l + 1 == level_counts.size();
      auto buffer = Buffer::create(ctx, level_counts[l] * kPartialBytes,
                                   last ? MemoryKind::kHostVisible : MemoryKind::kDeviceLocal);
      if (!buffer.ok()) return buffer.error();
      levels.push_back(std::move(buffer).value());
    }
    auto status_buffer =
        Buffer::create(ctx, sizeof(sh::MeshReduceStatus), MemoryKind::kHostVisible);
    if (!status_buffer.ok()) return status_buffer.error();

    auto batch_result = CommandBatch::begin(ctx);
    if (!batch_result.ok()) return batch_result.error();
    CommandBatch& batch = *batch_result;
    const bool timed = ctx.limits().timestamps;
    std::optional<std::uint32_t> t_begin;
    COAB_TRY(batch.fill(status_buffer->view(), sh::kNoIndex));
    batch.barrier();
    if (timed) {
      auto t = batch.timestamp();
      if (t.ok()) t_begin = *t;
    }

    // Pass 1.
    std::uint64_t output_offset = 0;
    for (std::uint64_t c = 0; c < chunks; ++c) {
      const std::uint64_t first = c * triangles_per_chunk;
      const std::uint64_t n = std::min(triangles_per_chunk, triangles.size() - first);
      const std::uint64_t groups = ceilDiv(n, w * items);
      const Buffer& page0 = page_buffers[0];
      const BufferView views[sh::kMeshReduceBindingCount] = {
          page0.view(),
          (pages > 1 ? page_buffers[1] : page0).view(),
          (pages > 2 ? page_buffers[2] : page0).view(),
          (pages > 3 ? page_buffers[3] : page0).view(),
          chunk_buffers[c].view(),
          levels[0].view(),
          status_buffer->view()};
      for (std::uint64_t g = 0; g < groups; g += im.max_groups) {
        sh::MeshReducePush push{};
        push.triangle_count = static_cast<std::uint32_t>(n);
        push.triangle_base = static_cast<std::uint32_t>(first);
        push.group_offset = static_cast<std::uint32_t>(g);
        push.output_offset = static_cast<std::uint32_t>(output_offset);
        push.items_per_invocation = static_cast<std::uint32_t>(items);
        push.vertex_count = static_cast<std::uint32_t>(positions.size());
        push.vertices_per_page = static_cast<std::uint32_t>(vertices_per_page);
        const auto count =
            static_cast<std::uint32_t>(std::min<std::uint64_t>(im.max_groups, groups - g));
        COAB_TRY(
            batch.dispatch(im.pass1, views, std::as_bytes(std::span(&push, 1)), {count, 1, 1}));
        ++stats.dispatches;
      }
      output_offset += groups;
    }

    // Pass 2 rounds.
    for (std::size_t l = 1; l < level_counts.size(); ++l) {
      batch.barrier();
      const BufferView views[sh::kMeshCombineBindingCount] = {levels[l - 1].view(),
                                                              levels[l].view()};
      for (std::uint64_t g = 0; g < level_counts[l]; g += im.max_groups) {
        sh::MeshCombinePush push{};
        push.input_count = static_cast<std::uint32_t>(level_counts[l - 1]);
        push.group_offset = static_cast<std::uint32_t>(g);
        push.items_per_invocation = kCombineItemsPerInvocation;
        const auto count =
            static_cast<std::uint32_t>(std::min<std::uint64_t>(im.max_groups, level_counts[l] - g));
        COAB_TRY(
            batch.dispatch(im.combine, views, std::as_bytes(std::span(&push, 1)), {count, 1, 1}));
        ++stats.dispatches;
      }
      ++stats.combine_levels;
    }
    std::optional<std::uint32_t> t_end;
    if (t_begin) {
      auto t = batch.timestamp();
      if (t.ok()) t_end = *t;
    }
    COAB_TRY(batch.submitAndWait());
    if (t_begin && t_end) {
      auto ns = batch.timestampsNs();
      if (ns.ok()) stats.device_ns = (*ns)[*t_end] - (*ns)[*t_begin];
    }

    sh::MeshReduceStatus status{};
    COAB_TRY(status_buffer->downloadValues(std::span(&status, 1)));
    if (status.first_invalid_triangle != sh::kNoIndex) {
      const std::size_t t = status.first_invalid_triangle;
      auto problem = t < triangles.size() ? triangleProblem(positions, triangles, t) : std::nullopt;
      if (!problem) {
        return makeError(ErrorCode::kInternal, "mesh reduction: the GPU flagged triangle " +
                                                   std::to_string(t) + ", which is valid");
      }
      return makeError(ErrorCode::kInvalidArgument, *problem);
    }
    sh::MeshReducePartial total{};
    COAB_TRY(levels.back().downloadValues(std::span(&total, 1)));
    MeshBoundsArea out;
    for (int k = 0; k < 3; ++k) {
      out.min[k] = fromKey(total.min_key[k]);
      out.max[k] = fromKey(total.max_key[k]);
    }
    out.area = std::ldexp(static_cast<double>(total.area_mantissa), total.area_exponent);
    if (stats_out != nullptr) *stats_out = stats;
    return out;
  } catch (const std::bad_alloc&) {
    return outOfMemory("mesh reduction");
  }
}

Result<MeshBoundsArea> reduceMeshBoundsArea(const Context& context,
                                            std::span<const glm::vec3> positions,
                                            std::span<const glm::uvec3> triangles) {
  auto reducer = MeshReducer::create(context);
  if (!reducer.ok()) return reducer.error();
  return reducer->reduce(positions, triangles);
}

}  // namespace coab::gpu
