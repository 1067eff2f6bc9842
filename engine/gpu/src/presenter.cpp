// Presentation of CPU-composed images through a Vulkan swapchain (presenter.h).
//
// References: the Vulkan 1.2 specification, chapters "Window System Integration (WSI)"
// (VK_KHR_surface, VK_KHR_swapchain: surface capabilities, image acquisition and presentation)
// and "Copy Commands" (vkCmdCopyBufferToImage, vkCmdCopyImageToBuffer), and "Synchronization"
// for the layout transitions around the copies.
#include "coab/gpu/presenter.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <new>
#include <string>
#include <utility>

#include "coab/gpu/runtime.h"
#include "vk_state.h"

namespace coab::gpu {

namespace detail {

struct PresenterState {
  std::shared_ptr<DeviceState> device;
  VkSurfaceKHR surface = VK_NULL_HANDLE;
  VkSwapchainKHR swapchain = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
  bool bgra = false;  // the swapchain's byte order (else RGBA)
  bool can_read_back = false;
  VkExtent2D extent{0, 0};            // the swapchain's
  VkExtent2D requested{0, 0};         // the image size it was made for
  bool stale = true;                  // recreate before the next acquire
  std::vector<VkImage> images;        // owned by the swapchain
  std::vector<VkSemaphore> rendered;  // one per image: the copy finished, present may read it
  VkSemaphore acquired = VK_NULL_HANDLE;
  VkCommandPool pool = VK_NULL_HANDLE;
  VkCommandBuffer commands = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  std::unique_ptr<Buffer> staging;   // width * height * 4 bytes, host-visible
  std::unique_ptr<Buffer> readback;  // the same size, host-visible

  PresenterState() = default;
  PresenterState(const PresenterState&) = delete;
  PresenterState& operator=(const PresenterState&) = delete;
  ~PresenterState();
  void destroySwapchain();
};

void PresenterState::destroySwapchain() {
  if (device == nullptr) return;
  VkDevice d = device->device;
  for (VkSemaphore s : rendered)
    vkDestroySemaphore(d, s, nullptr);
  rendered.clear();
  images.clear();
  if (swapchain != VK_NULL_HANDLE) vkDestroySwapchainKHR(d, swapchain, nullptr);
  swapchain = VK_NULL_HANDLE;
}

PresenterState::~PresenterState() {
  if (device == nullptr) return;
  {
    std::lock_guard lock(device->queue_mutex);
    vkQueueWaitIdle(device->queue);
  }
  VkDevice d = device->device;
  destroySwapchain();
  if (acquired != VK_NULL_HANDLE) vkDestroySemaphore(d, acquired, nullptr);
  if (fence != VK_NULL_HANDLE) vkDestroyFence(d, fence, nullptr);
  if (pool != VK_NULL_HANDLE) vkDestroyCommandPool(d, pool, nullptr);
  staging.reset();
  readback.reset();
  if (surface != VK_NULL_HANDLE) vkDestroySurfaceKHR(device->instance, surface, nullptr);
}

}  // namespace detail

namespace {

using detail::DeviceState;
using detail::PresenterState;

constexpr int kMaxSide = 16384;
constexpr std::uint64_t kAcquireTimeoutNs = 10'000'000'000ull;

// An 8-bit UNORM or SRGB RGBA/BGRA format: the copy moves bytes unchanged, so either encoding
// shows the composed display values (the window system treats them as sRGB-encoded).
bool usableFormat(VkFormat f, bool* bgra) {
  switch (f) {
    case VK_FORMAT_B8G8R8A8_UNORM:
    case VK_FORMAT_B8G8R8A8_SRGB:
      *bgra = true;
      return true;
    case VK_FORMAT_R8G8B8A8_UNORM:
    case VK_FORMAT_R8G8B8A8_SRGB:
      *bgra = false;
      return true;
    default:
      return false;
  }
}

Status createSwapchain(PresenterState& s, int width, int height) {
  DeviceState& dev = *s.device;
  VkSurfaceCapabilitiesKHR caps{};
  COAB_VK_TRY(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(dev.physical, s.surface, &caps));
  std::uint32_t count = 0;
  COAB_VK_TRY(vkGetPhysicalDeviceSurfaceFormatsKHR(dev.physical, s.surface, &count, nullptr));
  std::vector<VkSurfaceFormatKHR> formats(count);
  COAB_VK_TRY(
      vkGetPhysicalDeviceSurfaceFormatsKHR(dev.physical, s.surface, &count, formats.data()));
  formats.resize(count);
  const VkSurfaceFormatKHR* chosen = nullptr;
  bool bgra = false;
  for (const VkSurfaceFormatKHR& f : formats) {
    // UNORM first: nothing converts either way, but UNORM says so.
    bool b = false;
    if (usableFormat(f.format, &b) && (chosen == nullptr || f.format == VK_FORMAT_B8G8R8A8_UNORM ||
                                       f.format == VK_FORMAT_R8G8B8A8_UNORM)) {
      chosen = &f;
      bgra = b;
    }
  }
  if (chosen == nullptr) {
    return makeError(ErrorCode::kUnsupported,
                     "the window surface offers no 8-bit RGBA or BGRA format");
  }
  if ((caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT) == 0) {
    return makeError(ErrorCode::kUnsupported,
                     "the window surface's images cannot be copied into (no transfer usage)");
  }
  VkExtent2D extent = caps.currentExtent;
  if (extent.width == std::numeric_limits<std::uint32_t>::max()) {
    // The surface takes the swapchain's size.
    extent.width = std::clamp(static_cast<std::uint32_t>(width), caps.minImageExtent.width,
                              caps.maxImageExtent.width);
    extent.height = std::clamp(static_cast<std::uint32_t>(height), caps.minImageExtent.height,
                               caps.maxImageExtent.height);
  }
  s.destroySwapchain();
  s.extent = extent;
  s.requested = {static_cast<std::uint32_t>(width), static_cast<std::uint32_t>(height)};
  s.stale = false;
  if (extent.width == 0 || extent.height == 0) return Status::Ok();  // minimized

  std::uint32_t images = std::max<std::uint32_t>(caps.minImageCount, 2);
  if (caps.maxImageCount != 0) images = std::min(images, caps.maxImageCount);
  VkCompositeAlphaFlagBitsKHR alpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  if ((caps.supportedCompositeAlpha & alpha) == 0) {
    for (std::uint32_t bit = 1; bit != 0 && bit <= caps.supportedCompositeAlpha; bit <<= 1) {
      if ((caps.supportedCompositeAlpha & bit) != 0) {
        alpha = static_cast<VkCompositeAlphaFlagBitsKHR>(bit);
        break;
      }
    }
  }
  s.can_read_back = (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) != 0;
  VkSwapchainCreateInfoKHR info{};
  info.sType = VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR;
  info.surface = s.surface;
  info.minImageCount = images;
  info.imageFormat = chosen->format;
  info.imageColorSpace = chosen->colorSpace;
  info.imageExtent = extent;
  info.imageArrayLayers = 1;
  info.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  if (s.can_read_back) info.imageUsage |= VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
  info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.preTransform = caps.currentTransform;
  info.compositeAlpha = alpha;
  info.presentMode = VK_PRESENT_MODE_FIFO_KHR;  // the one mode every implementation has
  info.clipped = VK_TRUE;
  COAB_VK_TRY(vkCreateSwapchainKHR(dev.device, &info, nullptr, &s.swapchain));
  s.format = chosen->format;
  s.bgra = bgra;
  COAB_VK_TRY(vkGetSwapchainImagesKHR(dev.device, s.swapchain, &count, nullptr));
  s.images.resize(count);
  COAB_VK_TRY(vkGetSwapchainImagesKHR(dev.device, s.swapchain, &count, s.images.data()));
  s.images.resize(count);
  VkSemaphoreCreateInfo sem{};
  sem.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
  for (std::uint32_t i = 0; i < count; ++i) {
    VkSemaphore semaphore = VK_NULL_HANDLE;
    COAB_VK_TRY(vkCreateSemaphore(dev.device, &sem, nullptr, &semaphore));
    s.rendered.push_back(semaphore);
  }
  return Status::Ok();
}

// A buffer of at least `bytes` (grown by reallocation only).
Status ensureBuffer(const std::shared_ptr<DeviceState>& device, std::unique_ptr<Buffer>& buffer,
                    std::uint64_t bytes) {
  if (buffer && buffer->size() >= bytes) return Status::Ok();
  buffer.reset();
  Result<Buffer> b = Buffer::create(Context::fromState(device), bytes, MemoryKind::kHostVisible);
  if (!b.ok()) return b.error();
  buffer = std::make_unique<Buffer>(std::move(b).value());
  return Status::Ok();
}

void transition(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to,
                VkAccessFlags src_access, VkAccessFlags dst_access, VkPipelineStageFlags src_stage,
                VkPipelineStageFlags dst_stage) {
  VkImageMemoryBarrier b{};
  b.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER;
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

}  // namespace

Presenter::Presenter(std::unique_ptr<detail::PresenterState> state) : state_(std::move(state)) {}
Presenter::Presenter(Presenter&&) noexcept = default;
Presenter& Presenter::operator=(Presenter&&) noexcept = default;
Presenter::~Presenter() = default;

int Presenter::swapchainWidth() const {
  return static_cast<int>(state_->extent.width);
}
int Presenter::swapchainHeight() const {
  return static_cast<int>(state_->extent.height);
}

Result<Presenter> Presenter::create(const Context& context, std::uint64_t surface) {
  const VkSurfaceKHR handle = reinterpret_cast<VkSurfaceKHR>(surface);
  DeviceState& dev = context.state();
  if (handle == VK_NULL_HANDLE) {
    return makeError(ErrorCode::kInvalidArgument, "presenting: no window surface");
  }
  if (!context.presentationEnabled()) {
    vkDestroySurfaceKHR(dev.instance, handle, nullptr);
    return makeError(ErrorCode::kInvalidArgument,
                     "presenting: the Vulkan context was created without presentation");
  }
  try {
    auto s = std::make_unique<PresenterState>();
    s->device = context.sharedState();
    s->surface = handle;  // owned from here on
    VkBool32 supported = VK_FALSE;
    COAB_VK_TRY(
        vkGetPhysicalDeviceSurfaceSupportKHR(dev.physical, dev.queue_family, handle, &supported));
    if (supported != VK_TRUE) {
      return makeError(ErrorCode::kUnsupported, "Vulkan device '" + dev.info.name +
                                                    "' cannot present to this window from its "
                                                    "queue family");
    }
    VkCommandPoolCreateInfo pool{};
    pool.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pool.queueFamilyIndex = dev.queue_family;
    COAB_VK_TRY(vkCreateCommandPool(dev.device, &pool, nullptr, &s->pool));
    VkCommandBufferAllocateInfo alloc{};
    alloc.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    alloc.commandPool = s->pool;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    COAB_VK_TRY(vkAllocateCommandBuffers(dev.device, &alloc, &s->commands));
    VkFenceCreateInfo fence{};
    fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    COAB_VK_TRY(vkCreateFence(dev.device, &fence, nullptr, &s->fence));
    VkSemaphoreCreateInfo sem{};
    sem.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
    COAB_VK_TRY(vkCreateSemaphore(dev.device, &sem, nullptr, &s->acquired));
    return Presenter(std::move(s));
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "presenting: out of host memory");
  }
}

Status Presenter::present(std::span<const std::uint8_t> rgb, int width, int height,
                          std::vector<std::uint8_t>* readback) {
  PresenterState& s = *state_;
  DeviceState& dev = *s.device;
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide ||
      rgb.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3) {
    return makeError(ErrorCode::kInvalidArgument,
                     "presenting: an image of " + std::to_string(width) + " x " +
                         std::to_string(height) + " pixels needs " +
                         std::to_string(std::max(0, width) * std::max(0, height) * 3) +
                         " RGB bytes, got " + std::to_string(rgb.size()));
  }
  try {
    std::uint32_t index = 0;
    for (int attempt = 0;; ++attempt) {
      if (s.stale || s.requested.width != static_cast<std::uint32_t>(width) ||
          s.requested.height != static_cast<std::uint32_t>(height)) {
        {
          std::lock_guard lock(dev.queue_mutex);
          COAB_VK_TRY(vkQueueWaitIdle(dev.queue));
        }
        COAB_TRY(createSwapchain(s, width, height));
      }
      if (readback) readback->assign(rgb.size(), 0);
      if (s.swapchain == VK_NULL_HANDLE) return Status::Ok();  // minimized: nothing to show
      if (readback && !s.can_read_back) {
        return makeError(ErrorCode::kUnsupported,
                         "the window surface's images cannot be copied from (screenshots)");
      }
      const VkResult acquired = vkAcquireNextImageKHR(dev.device, s.swapchain, kAcquireTimeoutNs,
                                                      s.acquired, VK_NULL_HANDLE, &index);
      if (acquired == VK_ERROR_OUT_OF_DATE_KHR && attempt < 2) {
        s.stale = true;  // the window changed under the swapchain: make a new one and retry
        continue;
      }
      if (acquired == VK_TIMEOUT || acquired == VK_NOT_READY) {
        return makeError(ErrorCode::kGpuError,
                         "presenting: no swapchain image became available within 10 seconds");
      }
      if (acquired != VK_SUCCESS && acquired != VK_SUBOPTIMAL_KHR) {
        return detail::vkError("vkAcquireNextImageKHR", acquired);
      }
      if (acquired == VK_SUBOPTIMAL_KHR) s.stale = true;  // shown now, remade next time
      break;
    }

    const std::uint64_t pixel_bytes =
        static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) * 4;
    COAB_TRY(ensureBuffer(s.device, s.staging, pixel_bytes));
    {
      std::vector<std::uint8_t> packed(static_cast<std::size_t>(pixel_bytes));
      const int r = s.bgra ? 2 : 0, b = s.bgra ? 0 : 2;
      for (std::size_t p = 0, n = rgb.size() / 3; p < n; ++p) {
        packed[4 * p + r] = rgb[3 * p];
        packed[4 * p + 1] = rgb[3 * p + 1];
        packed[4 * p + b] = rgb[3 * p + 2];
        packed[4 * p + 3] = 255;
      }
      COAB_TRY(s.staging->upload(std::as_bytes(std::span<const std::uint8_t>(packed))));
    }
    const std::uint32_t copy_w = std::min(s.extent.width, static_cast<std::uint32_t>(width));
    const std::uint32_t copy_h = std::min(s.extent.height, static_cast<std::uint32_t>(height));
    const std::uint64_t extent_bytes = std::uint64_t{s.extent.width} * s.extent.height * 4;
    if (readback) COAB_TRY(ensureBuffer(s.device, s.readback, extent_bytes));
    const VkImage image = s.images[index];

    VkCommandBuffer cmd = s.commands;
    COAB_VK_TRY(vkResetCommandBuffer(cmd, 0));
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    COAB_VK_TRY(vkBeginCommandBuffer(cmd, &begin));
    transition(cmd, image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
               VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
               VK_PIPELINE_STAGE_TRANSFER_BIT);
    if (copy_w < s.extent.width || copy_h < s.extent.height) {
      const VkClearColorValue black{{0.0f, 0.0f, 0.0f, 1.0f}};
      const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
      vkCmdClearColorImage(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &black, 1, &range);
      transition(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                 VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT,
                 VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                 VK_PIPELINE_STAGE_TRANSFER_BIT);
    }
    VkBufferImageCopy region{};
    region.bufferRowLength = static_cast<std::uint32_t>(width);
    region.bufferImageHeight = static_cast<std::uint32_t>(height);
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {copy_w, copy_h, 1};
    vkCmdCopyBufferToImage(cmd, s.staging->state().buffer, image,
                           VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    VkImageLayout layout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    if (readback) {
      transition(cmd, image, layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                 VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT,
                 VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
      layout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
      VkBufferImageCopy back{};
      back.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
      back.imageExtent = {s.extent.width, s.extent.height, 1};
      vkCmdCopyImageToBuffer(cmd, image, layout, s.readback->state().buffer, 1, &back);
      VkBufferMemoryBarrier host{};
      host.sType = VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER;
      host.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
      host.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
      host.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
      host.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
      host.buffer = s.readback->state().buffer;
      host.size = VK_WHOLE_SIZE;
      vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0,
                           nullptr, 1, &host, 0, nullptr);
    }
    // Presentation reads the image after the semaphore wait; no access mask is needed for it.
    transition(cmd, image, layout, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR,
               readback ? VK_ACCESS_TRANSFER_READ_BIT : VK_ACCESS_TRANSFER_WRITE_BIT, 0,
               VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
    COAB_VK_TRY(vkEndCommandBuffer(cmd));

    const VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_TRANSFER_BIT;
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.waitSemaphoreCount = 1;
    submit.pWaitSemaphores = &s.acquired;
    submit.pWaitDstStageMask = &wait_stage;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd;
    submit.signalSemaphoreCount = 1;
    submit.pSignalSemaphores = &s.rendered[index];
    VkPresentInfoKHR show{};
    show.sType = VK_STRUCTURE_TYPE_PRESENT_INFO_KHR;
    show.waitSemaphoreCount = 1;
    show.pWaitSemaphores = &s.rendered[index];
    show.swapchainCount = 1;
    show.pSwapchains = &s.swapchain;
    show.pImageIndices = &index;
    VkResult presented = VK_SUCCESS;
    {
      std::lock_guard lock(dev.queue_mutex);
      COAB_VK_TRY(vkQueueSubmit(dev.queue, 1, &submit, s.fence));
      presented = vkQueuePresentKHR(dev.queue, &show);
    }
    COAB_VK_TRY(vkWaitForFences(dev.device, 1, &s.fence, VK_TRUE, kAcquireTimeoutNs));
    COAB_VK_TRY(vkResetFences(dev.device, 1, &s.fence));
    if (presented == VK_ERROR_OUT_OF_DATE_KHR || presented == VK_SUBOPTIMAL_KHR) {
      s.stale = true;
    } else if (presented != VK_SUCCESS) {
      return detail::vkError("vkQueuePresentKHR", presented);
    }

    if (readback) {
      std::vector<std::uint8_t> shown(static_cast<std::size_t>(extent_bytes));
      COAB_TRY(s.readback->download(std::as_writable_bytes(std::span<std::uint8_t>(shown))));
      const int r = s.bgra ? 2 : 0, b = s.bgra ? 0 : 2;
      for (std::uint32_t y = 0; y < copy_h; ++y) {
        for (std::uint32_t x = 0; x < copy_w; ++x) {
          const std::size_t src = (std::size_t{y} * s.extent.width + x) * 4;
          const std::size_t dst = (std::size_t{y} * static_cast<std::size_t>(width) + x) * 3;
          (*readback)[dst] = shown[src + r];
          (*readback)[dst + 1] = shown[src + 1];
          (*readback)[dst + 2] = shown[src + b];
        }
      }
    }
    return Status::Ok();
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "presenting: out of host memory");
  }
}

}  // namespace coab::gpu
