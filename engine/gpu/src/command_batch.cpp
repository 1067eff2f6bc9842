// Command batches: dispatches (descriptor sets allocated per dispatch from batch-owned pools),
// fills, copies, global memory barriers and timestamp queries recorded into one command buffer,
// submitted once and waited for with a fence.
#include <algorithm>
#include <new>
#include <string>
#include <vector>

#include "coab/gpu/runtime.h"
#include "vk_state.h"

namespace coab::gpu {

namespace {

constexpr std::uint32_t kSetsPerPool = 64;
constexpr std::uint32_t kDescriptorsPerPool = 512;

Error invalid(std::string message) {
  return makeError(ErrorCode::kInvalidArgument, std::move(message));
}

// Resolves a view against its buffer and the device limits; returns the byte count it spans.
Result<std::uint64_t> resolveView(const detail::BatchState& batch, const BufferView& view,
                                  std::size_t index) {
  const std::string where = "binding " + std::to_string(index) + ": ";
  if (view.buffer == nullptr) return invalid(where + "no buffer");
  const detail::BufferState& buffer = view.buffer->state();
  if (buffer.device != batch.device) return invalid(where + "buffer of another context");
  if (view.offset >= buffer.size) {
    return invalid(where + "offset " + std::to_string(view.offset) + " outside a buffer of " +
                   std::to_string(buffer.size) + " bytes");
  }
  const std::uint64_t size =
      view.size == BufferView::kWholeSize ? buffer.size - view.offset : view.size;
  if (size == 0 || size > buffer.size - view.offset) {
    return invalid(where + "range of " + std::to_string(size) + " bytes at offset " +
                   std::to_string(view.offset) + " outside a buffer of " +
                   std::to_string(buffer.size) + " bytes");
  }
  const DeviceLimits& limits = batch.device->limits;
  if (limits.min_storage_buffer_offset_alignment > 0 &&
      view.offset % limits.min_storage_buffer_offset_alignment != 0) {
    return invalid(where + "offset " + std::to_string(view.offset) + " is not a multiple of " +
                   std::to_string(limits.min_storage_buffer_offset_alignment));
  }
  if (size > limits.max_storage_buffer_range) {
    return makeError(ErrorCode::kLimitExceeded,
                     where + std::to_string(size) + " bytes exceed the device's " +
                         std::to_string(limits.max_storage_buffer_range) +
                         "-byte storage binding range");
  }
  return size;
}

Result<VkDescriptorSet> allocateSet(detail::BatchState& batch, VkDescriptorSetLayout layout,
                                    std::uint32_t descriptors) {
  const VkDevice device = batch.device->device;
  if (batch.descriptor_pools.empty() || batch.descriptor_pools.back().sets_left == 0 ||
      batch.descriptor_pools.back().descriptors_left < descriptors) {
    const std::uint32_t capacity = std::max(kDescriptorsPerPool, descriptors);
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, capacity};
    VkDescriptorPoolCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    info.maxSets = kSetsPerPool;
    info.poolSizeCount = 1;
    info.pPoolSizes = &size;
    detail::BatchState::Pool pool;
    COAB_VK_TRY(vkCreateDescriptorPool(device, &info, nullptr, &pool.pool));
    pool.sets_left = kSetsPerPool;
    pool.descriptors_left = capacity;
    batch.descriptor_pools.push_back(pool);
  }
  detail::BatchState::Pool& pool = batch.descriptor_pools.back();
  VkDescriptorSetAllocateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  info.descriptorPool = pool.pool;
  info.descriptorSetCount = 1;
  info.pSetLayouts = &layout;
  VkDescriptorSet set = VK_NULL_HANDLE;
  COAB_VK_TRY(vkAllocateDescriptorSets(device, &info, &set));
  pool.sets_left -= 1;
  pool.descriptors_left -= descriptors;
  return set;
}

Status notRecording(const detail::BatchState& batch) {
  if (batch.submitted) return invalid("command batch already submitted");
  return Status::Ok();
}

// Makes earlier transfer and compute writes available and visible to later transfer and compute
// accesses (and, with `host`, to host reads after the fence).
void recordBarrier(VkCommandBuffer commands, bool host) {
  VkMemoryBarrier barrier{};
  barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  barrier.dstAccessMask = host ? VK_ACCESS_HOST_READ_BIT
                               : VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                                     VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  const VkPipelineStageFlags stages =
      VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  const VkPipelineStageFlags dst_stages =
      host ? VkPipelineStageFlags{VK_PIPELINE_STAGE_HOST_BIT} : stages;
  vkCmdPipelineBarrier(commands, stages, dst_stages, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

}  // namespace

CommandBatch::CommandBatch(std::unique_ptr<detail::BatchState> state) : state_(std::move(state)) {}
CommandBatch::CommandBatch(CommandBatch&&) noexcept = default;
CommandBatch& CommandBatch::operator=(CommandBatch&&) noexcept = default;
CommandBatch::~CommandBatch() = default;

Result<CommandBatch> CommandBatch::begin(const Context& context) {
  try {
    auto state = std::make_unique<detail::BatchState>();
    state->device = context.sharedState();
    const VkDevice device = context.state().device;

    VkCommandPoolCreateInfo pool_info{};
    pool_info.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pool_info.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
    pool_info.queueFamilyIndex = context.state().queue_family;
    COAB_VK_TRY(vkCreateCommandPool(device, &pool_info, nullptr, &state->command_pool));

    VkCommandBufferAllocateInfo alloc{};
    alloc.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    alloc.commandPool = state->command_pool;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    COAB_VK_TRY(vkAllocateCommandBuffers(device, &alloc, &state->commands));

    VkFenceCreateInfo fence_info{};
    fence_info.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    COAB_VK_TRY(vkCreateFence(device, &fence_info, nullptr, &state->fence));

    VkCommandBufferBeginInfo begin_info{};
    begin_info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin_info.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    COAB_VK_TRY(vkBeginCommandBuffer(state->commands, &begin_info));
    // A barrier's first scope reaches back over earlier submissions to the queue, so this one
    // makes the writes of previous batches (staged uploads, earlier kernels) visible here.
    recordBarrier(state->commands, /*host=*/false);
    return CommandBatch(std::move(state));
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "command batch: out of host memory");
  }
}

Status CommandBatch::dispatch(const ComputePipeline& pipeline, std::span<const BufferView> buffers,
                              std::span<const std::byte> push_constants, GroupCount groups) {
  detail::BatchState& batch = *state_;
  COAB_TRY(notRecording(batch));
  const detail::PipelineState& p = pipeline.state();
  const std::string where = "dispatch of '" + p.shader + "': ";
  if (p.device != batch.device) return invalid(where + "pipeline of another context");
  if (buffers.size() != p.storage_buffers) {
    return invalid(where + std::to_string(buffers.size()) + " buffers for " +
                   std::to_string(p.storage_buffers) + " bindings");
  }
  if (push_constants.size() != p.push_constant_bytes) {
    return invalid(where + std::to_string(push_constants.size()) + " push-constant bytes, " +
                   std::to_string(p.push_constant_bytes) + " expected");
  }
  const auto& max = batch.device->limits.max_compute_work_group_count;
  if (groups.x == 0 || groups.y == 0 || groups.z == 0 || groups.x > max[0] || groups.y > max[1] ||
      groups.z > max[2]) {
    return invalid(where + "group count (" + std::to_string(groups.x) + ", " +
                   std::to_string(groups.y) + ", " + std::to_string(groups.z) + ") outside [1, (" +
                   std::to_string(max[0]) + ", " + std::to_string(max[1]) + ", " +
                   std::to_string(max[2]) + ")]");
  }
  try {
    std::vector<VkDescriptorBufferInfo> infos(buffers.size());
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      auto size = resolveView(batch, buffers[i], i);
      if (!size.ok()) return size.error().withContext(where.substr(0, where.size() - 2));
      infos[i] = {buffers[i].buffer->state().buffer, buffers[i].offset, *size};
    }
    const VkCommandBuffer commands = batch.commands;
    vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
    if (!buffers.empty()) {
      auto set = allocateSet(batch, p.set_layout, static_cast<std::uint32_t>(buffers.size()));
      if (!set.ok()) return set.error();
      std::vector<VkWriteDescriptorSet> writes(buffers.size());
      for (std::size_t i = 0; i < buffers.size(); ++i) {
        writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        writes[i].dstSet = *set;
        writes[i].dstBinding = static_cast<std::uint32_t>(i);
        writes[i].descriptorCount = 1;
        writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[i].pBufferInfo = &infos[i];
      }
      vkUpdateDescriptorSets(batch.device->device, static_cast<std::uint32_t>(writes.size()),
                             writes.data(), 0, nullptr);
      vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, 0, 1, &*set, 0,
                              nullptr);
    }
    if (!push_constants.empty()) {
      vkCmdPushConstants(commands, p.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0,
                         static_cast<std::uint32_t>(push_constants.size()), push_constants.data());
    }
    vkCmdDispatch(commands, groups.x, groups.y, groups.z);
    return Status::Ok();
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, where + "out of host memory");
  }
}

Status CommandBatch::fill(BufferView view, std::uint32_t value) {
  detail::BatchState& batch = *state_;
  COAB_TRY(notRecording(batch));
  if (view.buffer == nullptr) return invalid("fill: no buffer");
  const detail::BufferState& buffer = view.buffer->state();
  if (buffer.device != batch.device) return invalid("fill: buffer of another context");
  const std::uint64_t size = view.size == BufferView::kWholeSize && view.offset <= buffer.size
                                 ? buffer.size - view.offset
                                 : view.size;
  if (view.offset % 4 != 0 || size % 4 != 0 || size == 0 || view.offset > buffer.size ||
      size > buffer.size - view.offset) {
    return invalid("fill: range of " + std::to_string(size) + " bytes at offset " +
                   std::to_string(view.offset) + " in a buffer of " + std::to_string(buffer.size) +
                   " bytes (multiples of 4 inside it needed)");
  }
  vkCmdFillBuffer(batch.commands, buffer.buffer, view.offset, size, value);
  return Status::Ok();
}

Status CommandBatch::copy(const Buffer& src, std::uint64_t src_offset, const Buffer& dst,
                          std::uint64_t dst_offset, std::uint64_t bytes) {
  detail::BatchState& batch = *state_;
  COAB_TRY(notRecording(batch));
  const detail::BufferState& s = src.state();
  const detail::BufferState& d = dst.state();
  if (s.device != batch.device || d.device != batch.device) {
    return invalid("copy: buffer of another context");
  }
  const auto inside = [&](std::uint64_t offset, std::uint64_t size) {
    return offset <= size && bytes <= size - offset;
  };
  if (bytes == 0 || !inside(src_offset, s.size) || !inside(dst_offset, d.size)) {
    return invalid("copy: " + std::to_string(bytes) + " bytes from offset " +
                   std::to_string(src_offset) + " of " + std::to_string(s.size) + " to offset " +
                   std::to_string(dst_offset) + " of " + std::to_string(d.size));
  }
  if (&s == &d && src_offset < dst_offset + bytes && dst_offset < src_offset + bytes) {
    return invalid("copy: overlapping ranges in one buffer");
  }
  VkBufferCopy region{src_offset, dst_offset, bytes};
  vkCmdCopyBuffer(batch.commands, s.buffer, d.buffer, 1, &region);
  return Status::Ok();
}

void CommandBatch::barrier() {
  if (state_->submitted) return;
  recordBarrier(state_->commands, /*host=*/false);
}

Result<std::uint32_t> CommandBatch::timestamp() {
  detail::BatchState& batch = *state_;
  COAB_TRY(notRecording(batch));
  if (!batch.device->limits.timestamps) {
    return makeError(ErrorCode::kUnsupported, "the compute queue of '" + batch.device->info.name +
                                                  "' has no timestamp support");
  }
  if (batch.timestamps >= kMaxTimestamps) {
    return makeError(ErrorCode::kLimitExceeded, "more than " + std::to_string(kMaxTimestamps) +
                                                    " timestamps in one command batch");
  }
  if (batch.query_pool == VK_NULL_HANDLE) {
    VkQueryPoolCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = kMaxTimestamps;
    COAB_VK_TRY(vkCreateQueryPool(batch.device->device, &info, nullptr, &batch.query_pool));
    vkCmdResetQueryPool(batch.commands, batch.query_pool, 0, kMaxTimestamps);
  }
  vkCmdWriteTimestamp(batch.commands, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, batch.query_pool,
                      batch.timestamps);
  return batch.timestamps++;
}

Status CommandBatch::submitAndWait() {
  detail::BatchState& batch = *state_;
  COAB_TRY(notRecording(batch));
  batch.submitted = true;  // recording is over, whatever happens next
  recordBarrier(batch.commands, /*host=*/true);
  COAB_VK_TRY(vkEndCommandBuffer(batch.commands));
  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &batch.commands;
  {
    std::lock_guard lock(batch.device->queue_mutex);
    COAB_VK_TRY(vkQueueSubmit(batch.device->queue, 1, &submit, batch.fence));
  }
  batch.in_flight = true;
  COAB_VK_TRY(vkWaitForFences(batch.device->device, 1, &batch.fence, VK_TRUE, UINT64_MAX));
  batch.in_flight = false;
  batch.completed = true;
  return Status::Ok();
}

Result<std::vector<double>> CommandBatch::timestampsNs() const {
  const detail::BatchState& batch = *state_;
  if (!batch.completed) return invalid("timestamps of a batch that has not completed");
  std::vector<double> out;
  if (batch.timestamps == 0) return out;
  try {
    std::vector<std::uint64_t> ticks(batch.timestamps);
    COAB_VK_TRY(vkGetQueryPoolResults(batch.device->device, batch.query_pool, 0, batch.timestamps,
                                      ticks.size() * sizeof(std::uint64_t), ticks.data(),
                                      sizeof(std::uint64_t),
                                      VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const std::uint32_t bits = batch.device->limits.timestamp_valid_bits;
    const std::uint64_t mask = bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
    out.reserve(ticks.size());
    for (std::uint64_t t : ticks) {
      out.push_back(static_cast<double>(t & mask) * batch.device->limits.timestamp_period_ns);
    }
    return out;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "timestamps: out of host memory");
  }
}

Status runOnce(const Context& context, const ComputePipeline& pipeline,
               std::span<const BufferView> buffers, std::span<const std::byte> push_constants,
               GroupCount groups) {
  auto batch = CommandBatch::begin(context);
  if (!batch.ok()) return batch.error();
  COAB_TRY(batch->dispatch(pipeline, buffers, push_constants, groups));
  return batch->submitAndWait();
}

}  // namespace coab::gpu
