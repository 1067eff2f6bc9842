// VkResult names, the Vulkan -> coab::Error conversion, memory-type choice, and the destructors of
// the handle holders declared in vk_state.h.
#include <string>

#include "vk_state.h"

namespace coab::gpu::detail {

const char* vkResultName(VkResult result) {
  switch (result) {
    case VK_SUCCESS:
      return "VK_SUCCESS";
    case VK_NOT_READY:
      return "VK_NOT_READY";
    case VK_TIMEOUT:
      return "VK_TIMEOUT";
    case VK_EVENT_SET:
      return "VK_EVENT_SET";
    case VK_EVENT_RESET:
      return "VK_EVENT_RESET";
    case VK_INCOMPLETE:
      return "VK_INCOMPLETE";
    case VK_ERROR_OUT_OF_HOST_MEMORY:
      return "VK_ERROR_OUT_OF_HOST_MEMORY";
    case VK_ERROR_OUT_OF_DEVICE_MEMORY:
      return "VK_ERROR_OUT_OF_DEVICE_MEMORY";
    case VK_ERROR_INITIALIZATION_FAILED:
      return "VK_ERROR_INITIALIZATION_FAILED";
    case VK_ERROR_DEVICE_LOST:
      return "VK_ERROR_DEVICE_LOST";
    case VK_ERROR_MEMORY_MAP_FAILED:
      return "VK_ERROR_MEMORY_MAP_FAILED";
    case VK_ERROR_LAYER_NOT_PRESENT:
      return "VK_ERROR_LAYER_NOT_PRESENT";
    case VK_ERROR_EXTENSION_NOT_PRESENT:
      return "VK_ERROR_EXTENSION_NOT_PRESENT";
    case VK_ERROR_FEATURE_NOT_PRESENT:
      return "VK_ERROR_FEATURE_NOT_PRESENT";
    case VK_ERROR_INCOMPATIBLE_DRIVER:
      return "VK_ERROR_INCOMPATIBLE_DRIVER";
    case VK_ERROR_TOO_MANY_OBJECTS:
      return "VK_ERROR_TOO_MANY_OBJECTS";
    case VK_ERROR_FORMAT_NOT_SUPPORTED:
      return "VK_ERROR_FORMAT_NOT_SUPPORTED";
    case VK_ERROR_FRAGMENTED_POOL:
      return "VK_ERROR_FRAGMENTED_POOL";
    case VK_ERROR_UNKNOWN:
      return "VK_ERROR_UNKNOWN";
    case VK_ERROR_OUT_OF_POOL_MEMORY:
      return "VK_ERROR_OUT_OF_POOL_MEMORY";
    case VK_ERROR_INVALID_EXTERNAL_HANDLE:
      return "VK_ERROR_INVALID_EXTERNAL_HANDLE";
    case VK_ERROR_FRAGMENTATION:
      return "VK_ERROR_FRAGMENTATION";
    case VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS:
      return "VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS";
    case VK_PIPELINE_COMPILE_REQUIRED:
      return "VK_PIPELINE_COMPILE_REQUIRED";
    default:
      return nullptr;
  }
}

Error vkError(std::string_view call, VkResult result) {
  const std::string_view name = call.substr(0, call.find('('));
  const char* result_name = vkResultName(result);
  std::string message(name);
  message += " failed: ";
  message += result_name != nullptr ? std::string(result_name)
                                    : "VkResult(" + std::to_string(static_cast<int>(result)) + ")";
  return makeError(ErrorCode::kGpuError, std::move(message));
}

int chooseMemoryType(const VkPhysicalDeviceMemoryProperties& memory, std::uint32_t type_bits,
                     VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred,
                     VkMemoryPropertyFlags avoided) {
  int best = -1;
  int best_score = -1;
  for (std::uint32_t i = 0; i < memory.memoryTypeCount && i < 32; ++i) {
    if ((type_bits & (1u << i)) == 0) continue;
    const VkMemoryPropertyFlags flags = memory.memoryTypes[i].propertyFlags;
    if ((flags & required) != required) continue;
    const int score = 2 * __builtin_popcount(flags & preferred) + ((flags & avoided) == 0 ? 1 : 0);
    if (score > best_score) {
      best = static_cast<int>(i);
      best_score = score;
    }
  }
  return best;
}

DeviceState::~DeviceState() {
  if (device != VK_NULL_HANDLE) {
    vkDeviceWaitIdle(device);
    vkDestroyDevice(device, nullptr);
  }
  if (messenger != VK_NULL_HANDLE && destroy_messenger != nullptr) {
    destroy_messenger(instance, messenger, nullptr);
  }
  if (instance != VK_NULL_HANDLE) vkDestroyInstance(instance, nullptr);
}

BufferState::~BufferState() {
  if (!device) return;
  const VkDevice dev = device->device;
  if (mapped != nullptr) vkUnmapMemory(dev, memory);
  if (buffer != VK_NULL_HANDLE) vkDestroyBuffer(dev, buffer, nullptr);
  if (memory != VK_NULL_HANDLE) vkFreeMemory(dev, memory, nullptr);
}

PipelineState::~PipelineState() {
  if (!device) return;
  const VkDevice dev = device->device;
  if (pipeline != VK_NULL_HANDLE) vkDestroyPipeline(dev, pipeline, nullptr);
  if (layout != VK_NULL_HANDLE) vkDestroyPipelineLayout(dev, layout, nullptr);
  if (set_layout != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(dev, set_layout, nullptr);
}

BatchState::~BatchState() {
  if (!device) return;
  const VkDevice dev = device->device;
  if (in_flight && fence != VK_NULL_HANDLE) {
    // Never destroy what the device may still use (only reachable after a failed wait).
    vkWaitForFences(dev, 1, &fence, VK_TRUE, UINT64_MAX);
  }
  for (const Pool& p : descriptor_pools)
    vkDestroyDescriptorPool(dev, p.pool, nullptr);
  if (query_pool != VK_NULL_HANDLE) vkDestroyQueryPool(dev, query_pool, nullptr);
  if (fence != VK_NULL_HANDLE) vkDestroyFence(dev, fence, nullptr);
  if (command_pool != VK_NULL_HANDLE) vkDestroyCommandPool(dev, command_pool, nullptr);
}

}  // namespace coab::gpu::detail
