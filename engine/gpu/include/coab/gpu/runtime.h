// Building blocks of compute kernels, with no Vulkan type in sight: storage buffers, compute
// pipelines made from the embedded SPIR-V (coab/gpu/shaders.h), and command batches that record
// dispatches, barriers, fills, copies and timestamps and submit them at once.
//
// All objects are RAII and move-only (a moved-from object may only be destroyed or assigned to).
// Each keeps its context's device alive. A batch must stay
// alive, and the buffers and pipelines it records must not be destroyed, until its
// submitAndWait() has returned.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "coab/core/result.h"
#include "coab/gpu/context.h"

namespace coab::gpu {

namespace detail {
struct BufferState;
struct PipelineState;
struct BatchState;
}  // namespace detail

enum class MemoryKind {
  // Mapped host-visible, host-coherent memory (device-local too where the device has such a
  // type). upload/download are memcpy. For inputs read once and for results.
  kHostVisible,
  // Device-local memory, never mapped: upload/download go through a host-visible staging buffer
  // and a copy command (always, even on devices whose device-local memory is host-visible).
  kDeviceLocal,
};

class Buffer;

// A byte range of a buffer for a storage binding. size kWholeSize = to the end.
struct BufferView {
  static constexpr std::uint64_t kWholeSize = ~std::uint64_t{0};
  const Buffer* buffer = nullptr;
  std::uint64_t offset = 0;
  std::uint64_t size = kWholeSize;
};

class Buffer {
 public:
  // A storage buffer of `bytes` bytes (also usable as copy source and destination), contents
  // undefined. Errors: kInvalidArgument (bytes == 0), kLimitExceeded (bytes over the device's
  // max_memory_allocation_size), kGpuError (allocation failed, e.g. out of device memory).
  static Result<Buffer> create(const Context& context, std::uint64_t bytes, MemoryKind kind);

  Buffer(Buffer&&) noexcept;
  Buffer& operator=(Buffer&&) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer();

  std::uint64_t size() const;
  MemoryKind kind() const;

  // Copies bytes in at `offset` (blocking; device-local buffers submit a staging copy).
  // Errors: kInvalidArgument (range outside the buffer), kGpuError.
  Status upload(std::span<const std::byte> bytes, std::uint64_t offset = 0);
  // Copies bytes out from `offset` into `out` (blocking, after all submitted work completed).
  Status download(std::span<std::byte> out, std::uint64_t offset = 0) const;

  template <typename T>
  Status uploadValues(std::span<const T> values, std::uint64_t first_element = 0) {
    static_assert(std::is_trivially_copyable_v<T>);
    return upload(std::as_bytes(values), first_element * sizeof(T));
  }
  template <typename T>
  Status downloadValues(std::span<T> out, std::uint64_t first_element = 0) const {
    static_assert(std::is_trivially_copyable_v<T>);
    return download(std::as_writable_bytes(out), first_element * sizeof(T));
  }

  BufferView view(std::uint64_t offset = 0, std::uint64_t size = BufferView::kWholeSize) const {
    return {this, offset, size};
  }

  detail::BufferState& state() const { return *state_; }

 private:
  explicit Buffer(std::unique_ptr<detail::BufferState> state);
  std::unique_ptr<detail::BufferState> state_;
};

// A 32-bit specialization constant (int, uint, float or bool, as the shader declares it).
struct SpecConstant {
  std::uint32_t id = 0;
  std::uint32_t bits = 0;

  static SpecConstant u32(std::uint32_t id, std::uint32_t value) { return {id, value}; }
  static SpecConstant i32(std::uint32_t id, std::int32_t value) {
    return {id, static_cast<std::uint32_t>(value)};
  }
  static SpecConstant f32(std::uint32_t id, float value) {
    return {id, std::bit_cast<std::uint32_t>(value)};
  }
  static SpecConstant boolean(std::uint32_t id, bool value) { return {id, value ? 1u : 0u}; }
};

// A compute kernel's interface. The shader's storage buffers are bindings 0..storage_buffers-1
// of set 0; its push-constant block is push_constant_bytes bytes (0: none).
struct PipelineDesc {
  std::string shader;  // embedded shader name (the .comp file stem)
  std::uint32_t storage_buffers = 0;
  std::uint32_t push_constant_bytes = 0;
  std::vector<SpecConstant> spec_constants;
};

// Whether `context`'s device can run a pipeline of `desc`'s shape in one-dimensional workgroups
// of `workgroup_invocations`: Ok, or kUnsupported naming `what` (the caller, e.g. "GPU scoring")
// and the first limit that falls short (workgroup size, storage buffers per stage, push-constant
// bytes). A clear "this device cannot" before ComputePipeline::create, which reports the last
// two as kInvalidArgument.
Status checkPipelineSupport(const Context& context, const PipelineDesc& desc,
                            std::uint32_t workgroup_invocations, std::string_view what);

class ComputePipeline {
 public:
  // Errors: kInvalidArgument (unknown shader name; push constants not a multiple of 4 or over
  // the device limit; more storage buffers than the device allows per stage; duplicate spec
  // constant ids), kGpuError (shader module or pipeline creation failed).
  static Result<ComputePipeline> create(const Context& context, const PipelineDesc& desc);

  ComputePipeline(ComputePipeline&&) noexcept;
  ComputePipeline& operator=(ComputePipeline&&) noexcept;
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;
  ~ComputePipeline();

  const std::string& shaderName() const;
  std::uint32_t storageBufferCount() const;
  std::uint32_t pushConstantBytes() const;

  detail::PipelineState& state() const { return *state_; }

 private:
  explicit ComputePipeline(std::unique_ptr<detail::PipelineState> state);
  std::unique_ptr<detail::PipelineState> state_;
};

struct GroupCount {
  std::uint32_t x = 1;
  std::uint32_t y = 1;
  std::uint32_t z = 1;
};

// Commands recorded in order into one command buffer and submitted once. Between commands that
// depend on each other, call barrier(): commands are otherwise unordered on the device (the
// synchronization validation layer reports a missing barrier as a hazard).
class CommandBatch {
 public:
  // Errors: kGpuError.
  static Result<CommandBatch> begin(const Context& context);

  CommandBatch(CommandBatch&&) noexcept;
  CommandBatch& operator=(CommandBatch&&) noexcept;
  CommandBatch(const CommandBatch&) = delete;
  CommandBatch& operator=(const CommandBatch&) = delete;
  ~CommandBatch();

  // Binds `buffers` to bindings 0..n-1 (n must equal the pipeline's storage buffer count), sets
  // the push constants (exactly the pipeline's push-constant size) and dispatches `groups`.
  // Errors: kInvalidArgument (count or size mismatch, a null or out-of-range view, an offset not
  // a multiple of min_storage_buffer_offset_alignment, a zero group count, a group count over
  // max_compute_work_group_count), kLimitExceeded (a view over max_storage_buffer_range),
  // kGpuError; and any error after submitAndWait.
  Status dispatch(const ComputePipeline& pipeline, std::span<const BufferView> buffers,
                  std::span<const std::byte> push_constants, GroupCount groups);

  template <typename Push>
  Status dispatch(const ComputePipeline& pipeline, std::initializer_list<BufferView> buffers,
                  const Push& push, GroupCount groups) {
    static_assert(std::is_trivially_copyable_v<Push>);
    return dispatch(pipeline, std::span<const BufferView>(buffers.begin(), buffers.size()),
                    std::as_bytes(std::span<const Push>(&push, 1)), groups);
  }
  Status dispatch(const ComputePipeline& pipeline, std::initializer_list<BufferView> buffers,
                  GroupCount groups) {
    return dispatch(pipeline, std::span<const BufferView>(buffers.begin(), buffers.size()), {},
                    groups);
  }

  // Fills the view (offset and size multiples of 4) with a 32-bit pattern.
  Status fill(BufferView view, std::uint32_t value);
  // Copies `bytes` bytes between buffers (the ranges must not overlap if src == dst).
  Status copy(const Buffer& src, std::uint64_t src_offset, const Buffer& dst,
              std::uint64_t dst_offset, std::uint64_t bytes);

  // Makes the writes of every earlier command (dispatch, fill, copy) visible to every later one.
  void barrier();

  // Records a timestamp taken when all earlier commands have completed; returns its index.
  // Errors: kUnsupported (the queue has no timestamps: DeviceLimits::timestamps is false),
  // kLimitExceeded (more than kMaxTimestamps in one batch).
  Result<std::uint32_t> timestamp();
  static constexpr std::uint32_t kMaxTimestamps = 256;

  // Ends recording, submits, and waits for completion (the results are then visible to
  // download()). A batch is submitted at most once. Errors: kInvalidArgument (already
  // submitted), kGpuError (vkQueueSubmit / vkWaitForFences, e.g. device lost).
  Status submitAndWait();

  // Timestamps in nanoseconds (ticks * timestamp_period_ns), in recording order. Only after a
  // successful submitAndWait. Errors: kInvalidArgument (not submitted), kGpuError.
  Result<std::vector<double>> timestampsNs() const;

  detail::BatchState& state() const { return *state_; }

 private:
  explicit CommandBatch(std::unique_ptr<detail::BatchState> state);
  std::unique_ptr<detail::BatchState> state_;
};

// One-shot submission: a batch with one dispatch, submitted and waited for.
Status runOnce(const Context& context, const ComputePipeline& pipeline,
               std::span<const BufferView> buffers, std::span<const std::byte> push_constants,
               GroupCount groups);

}  // namespace coab::gpu
