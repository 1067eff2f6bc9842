// Internal to engine/gpu: the Vulkan handles behind the opaque types of context.h and runtime.h,
// and helpers that turn VkResult into coab::Error.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <vulkan/vulkan.h>

#include "coab/core/result.h"
#include "coab/gpu/context.h"
#include "coab/gpu/runtime.h"

namespace coab::gpu::detail {

// "VK_ERROR_OUT_OF_DEVICE_MEMORY" etc.; nullptr for codes it does not know.
const char* vkResultName(VkResult result);

// kGpuError "<call> failed: <VkResult name>". `call` may be a whole call expression; only the
// function name (up to the first parenthesis) is kept.
Error vkError(std::string_view call, VkResult result);

// Evaluates a Vulkan call; on failure returns vkError naming the call from the enclosing function.
#define COAB_VK_TRY(call)                                          \
  do {                                                             \
    const VkResult coab_vk_result_ = (call);                       \
    if (coab_vk_result_ != VK_SUCCESS) {                           \
      return ::coab::gpu::detail::vkError(#call, coab_vk_result_); \
    }                                                              \
  } while (false)

// Everything a context owns. Destroyed when the last Context / Buffer / pipeline / batch that
// shares it goes away: device first, then messenger and instance.
struct DeviceState {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  PFN_vkDestroyDebugUtilsMessengerEXT destroy_messenger = nullptr;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  std::uint32_t queue_family = 0;
  VkPhysicalDeviceMemoryProperties memory{};
  DeviceInfo info;
  DeviceLimits limits;
  bool validation = false;
  bool presentation = false;  // VK_KHR_swapchain enabled, graphics + compute queue family
  std::shared_ptr<ValidationLog> log = std::make_shared<ValidationLog>();
  std::mutex queue_mutex;  // vkQueueSubmit / vkQueueWaitIdle need external synchronization

  DeviceState() = default;
  DeviceState(const DeviceState&) = delete;
  DeviceState& operator=(const DeviceState&) = delete;
  ~DeviceState();
};

struct BufferState {
  std::shared_ptr<DeviceState> device;
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  void* mapped = nullptr;  // kHostVisible only
  std::uint64_t size = 0;
  MemoryKind kind = MemoryKind::kHostVisible;
  ~BufferState();
};

struct PipelineState {
  std::shared_ptr<DeviceState> device;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
  std::string shader;
  std::uint32_t storage_buffers = 0;
  std::uint32_t push_constant_bytes = 0;
  ~PipelineState();
};

struct BatchState {
  std::shared_ptr<DeviceState> device;
  VkCommandPool command_pool = VK_NULL_HANDLE;
  VkCommandBuffer commands = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  VkQueryPool query_pool = VK_NULL_HANDLE;
  std::uint32_t timestamps = 0;
  struct Pool {
    VkDescriptorPool pool = VK_NULL_HANDLE;
    std::uint32_t sets_left = 0;
    std::uint32_t descriptors_left = 0;
  };
  std::vector<Pool> descriptor_pools;
  bool submitted = false;  // recording closed (submitAndWait was called)
  bool in_flight = false;  // queued and not yet waited for
  bool completed = false;  // the fence signalled
  ~BatchState();
};

// Index of a memory type allowed by `type_bits` that has all `required` flags, preferring one
// with the most `preferred` flags and none of `avoided`; -1 when none has the required flags.
int chooseMemoryType(const VkPhysicalDeviceMemoryProperties& memory, std::uint32_t type_bits,
                     VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred,
                     VkMemoryPropertyFlags avoided);

}  // namespace coab::gpu::detail
