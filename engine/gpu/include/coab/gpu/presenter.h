// Showing CPU-composed images in a window through a Vulkan swapchain (the viewer of
// coab/render/viewer.h). No Vulkan type appears here: the window library creates the surface
// on Context::instanceHandle() and hands it over as its 64-bit handle value.
//
// Each present() writes the image into a host-visible staging buffer, acquires a swapchain
// image, copies the buffer into it (vkCmdCopyBufferToImage: the bytes are shown as they are, no
// colour conversion, on an 8-bit RGBA or BGRA swapchain), optionally copies the image back out
// (a screenshot of exactly what the window shows), and presents it (FIFO, always available).
// One frame is in flight at a time: present() returns once the copy has completed, so the
// staging and readback buffers are reused safely and a readback is ready on return.
//
// The swapchain is created on the first present and recreated when the requested size changes
// or the window system reports it out of date or suboptimal. When the surface's current extent
// differs from the image (a resize between the caller's query and the present), the overlapping
// top-left part is copied and the rest cleared to black; a zero extent (a minimized window)
// shows nothing and returns Ok.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "coab/core/result.h"
#include "coab/gpu/context.h"

namespace coab::gpu {

namespace detail {
struct PresenterState;
}

class Presenter {
 public:
  // `context` must have been created with ContextOptions::presentation. Takes ownership of
  // `surface` (a VkSurfaceKHR made on context.instanceHandle()), also on failure.
  // Errors: kInvalidArgument (a null surface, a context without presentation), kUnsupported
  // (the context's queue family cannot present to the surface), kGpuError.
  static Result<Presenter> create(const Context& context, std::uint64_t surface);

  Presenter(Presenter&&) noexcept;
  Presenter& operator=(Presenter&&) noexcept;
  Presenter(const Presenter&) = delete;
  Presenter& operator=(const Presenter&) = delete;
  ~Presenter();  // waits for the device, then destroys the swapchain and the surface

  // Shows `rgb` (width * height * 3 bytes, 8-bit display values, row-major from the top-left
  // corner). With `readback`, it receives the swapchain image's bytes as shown, in the same RGB
  // layout (width * height * 3 bytes; pixels outside the surface's extent are black).
  // Errors: kInvalidArgument (sizes: 1..16384 per side and rgb.size() == width * height * 3),
  // kUnsupported (no 8-bit RGBA/BGRA surface format; transfer usage missing; a readback
  // where the swapchain images cannot be copied from), kGpuError (including an image not
  // acquired within 10 seconds).
  Status present(std::span<const std::uint8_t> rgb, int width, int height,
                 std::vector<std::uint8_t>* readback = nullptr);

  // The swapchain's size after the last present (0 x 0 before the first).
  int swapchainWidth() const;
  int swapchainHeight() const;

 private:
  explicit Presenter(std::unique_ptr<detail::PresenterState> state);
  std::unique_ptr<detail::PresenterState> state_;
};

}  // namespace coab::gpu
