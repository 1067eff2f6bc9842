// Storage buffers: creation with a memory type chosen per MemoryKind, persistent mapping of
// host-visible buffers, and staged transfers (a host-visible staging buffer and a copy command)
// for device-local ones.
#include <algorithm>
#include <cstring>
#include <new>
#include <string>

#include "coab/gpu/runtime.h"
#include "vk_state.h"

namespace coab::gpu {

namespace {

Status checkRange(std::uint64_t buffer_size, std::uint64_t offset, std::uint64_t bytes,
                  const char* what) {
  if (offset > buffer_size || bytes > buffer_size - offset) {
    return makeError(ErrorCode::kInvalidArgument,
                     std::string(what) + ": bytes [" + std::to_string(offset) + ", " +
                         std::to_string(offset) + " + " + std::to_string(bytes) +
                         ") outside a buffer of " + std::to_string(buffer_size) + " bytes");
  }
  return Status::Ok();
}

}  // namespace

Buffer::Buffer(std::unique_ptr<detail::BufferState> state) : state_(std::move(state)) {}
Buffer::Buffer(Buffer&&) noexcept = default;
Buffer& Buffer::operator=(Buffer&&) noexcept = default;
Buffer::~Buffer() = default;

std::uint64_t Buffer::size() const {
  return state_->size;
}
MemoryKind Buffer::kind() const {
  return state_->kind;
}

Result<Buffer> Buffer::create(const Context& context, std::uint64_t bytes, MemoryKind kind) {
  if (bytes == 0) return makeError(ErrorCode::kInvalidArgument, "buffer of 0 bytes");
  const DeviceLimits& limits = context.limits();
  if (bytes > limits.max_memory_allocation_size) {
    return makeError(ErrorCode::kLimitExceeded,
                     "buffer of " + std::to_string(bytes) + " bytes exceeds the device's " +
                         std::to_string(limits.max_memory_allocation_size) +
                         "-byte allocation limit");
  }
  try {
    auto state = std::make_unique<detail::BufferState>();
    state->device = context.sharedState();
    state->size = bytes;
    state->kind = kind;
    const VkDevice device = context.state().device;

    VkBufferCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    info.size = bytes;
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                 VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    COAB_VK_TRY(vkCreateBuffer(device, &info, nullptr, &state->buffer));

    VkMemoryRequirements requirements{};
    vkGetBufferMemoryRequirements(device, state->buffer, &requirements);
    const VkPhysicalDeviceMemoryProperties& memory = context.state().memory;
    int type = -1;
    if (kind == MemoryKind::kHostVisible) {
      // Coherent so that no flush/invalidate is needed; device-local where that exists (UMA,
      // resizable BAR); cached helps readback.
      type = detail::chooseMemoryType(
          memory, requirements.memoryTypeBits,
          VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
          VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, 0);
    } else {
      type = detail::chooseMemoryType(memory, requirements.memoryTypeBits,
                                      VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0,
                                      VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT);
      if (type < 0) {  // devices whose memory types all lack DEVICE_LOCAL (rare): any type
        type = detail::chooseMemoryType(memory, requirements.memoryTypeBits, 0, 0, 0);
      }
    }
    if (type < 0) {
      return makeError(ErrorCode::kGpuError,
                       std::string("no memory type for a ") +
                           (kind == MemoryKind::kHostVisible ? "host-visible" : "device-local") +
                           " buffer");
    }

    VkMemoryAllocateInfo allocate{};
    allocate.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    allocate.allocationSize = requirements.size;
    allocate.memoryTypeIndex = static_cast<std::uint32_t>(type);
    COAB_VK_TRY(vkAllocateMemory(device, &allocate, nullptr, &state->memory));
    COAB_VK_TRY(vkBindBufferMemory(device, state->buffer, state->memory, 0));
    if (kind == MemoryKind::kHostVisible) {
      COAB_VK_TRY(vkMapMemory(device, state->memory, 0, VK_WHOLE_SIZE, 0, &state->mapped));
    }
    return Buffer(std::move(state));
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "creating a buffer: out of host memory");
  }
}

Status Buffer::upload(std::span<const std::byte> bytes, std::uint64_t offset) {
  COAB_TRY(checkRange(state_->size, offset, bytes.size(), "buffer upload"));
  if (bytes.empty()) return Status::Ok();
  if (state_->mapped != nullptr) {
    std::memcpy(static_cast<std::byte*>(state_->mapped) + offset, bytes.data(), bytes.size());
    return Status::Ok();
  }
  const Context context = Context::fromState(state_->device);
  auto staging = Buffer::create(context, bytes.size(), MemoryKind::kHostVisible);
  if (!staging.ok()) return staging.error();
  COAB_TRY(staging->upload(bytes, 0));
  auto batch = CommandBatch::begin(context);
  if (!batch.ok()) return batch.error();
  COAB_TRY(batch->copy(*staging, 0, *this, offset, bytes.size()));
  return batch->submitAndWait();
}

Status Buffer::download(std::span<std::byte> out, std::uint64_t offset) const {
  COAB_TRY(checkRange(state_->size, offset, out.size(), "buffer download"));
  if (out.empty()) return Status::Ok();
  if (state_->mapped != nullptr) {
    std::memcpy(out.data(), static_cast<const std::byte*>(state_->mapped) + offset, out.size());
    return Status::Ok();
  }
  const Context context = Context::fromState(state_->device);
  auto staging = Buffer::create(context, out.size(), MemoryKind::kHostVisible);
  if (!staging.ok()) return staging.error();
  auto batch = CommandBatch::begin(context);
  if (!batch.ok()) return batch.error();
  COAB_TRY(batch->copy(*this, offset, *staging, 0, out.size()));
  COAB_TRY(batch->submitAndWait());
  return staging->download(out, 0);
}

}  // namespace coab::gpu
