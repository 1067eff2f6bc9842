// The Vulkan compute context: a headless instance, one device with a compute queue, and the log
// of validation messages. No Vulkan type appears in this header; kernels are built on it with the
// types of coab/gpu/runtime.h.
//
// Environment (read by ContextOptions::fromEnvironment, which defaultContext() uses):
//   COAB_VULKAN_DEVICE=<text>   pick the first device whose name contains <text> (any case);
//                               no match is an error that lists the devices.
//   COAB_VULKAN_VALIDATION=1    enable VK_LAYER_KHRONOS_validation (with synchronization
//                               validation); a missing layer is an error, never a silent skip.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "coab/core/result.h"

namespace coab::gpu {

namespace detail {
struct DeviceState;  // Vulkan handles; defined in engine/gpu/src/vk_state.h
}

enum class DeviceType { kDiscrete, kIntegrated, kVirtual, kCpu, kOther };

// "discrete", "integrated", "virtual", "cpu", "other".
std::string_view deviceTypeName(DeviceType type);

// "1.3.230" for a Vulkan packed version number.
std::string apiVersionString(std::uint32_t version);

// One physical device as the Vulkan loader reports it.
struct DeviceInfo {
  std::string name;  // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  DeviceType type = DeviceType::kOther;
  std::uint32_t api_version = 0;  // packed; see apiVersionString
  std::string driver_name;        // e.g. "llvmpipe" (empty before Vulkan 1.2)
  std::string driver_info;        // e.g. "Mesa 22.3.6 (LLVM 15.0.6)"
  std::uint32_t vendor_id = 0;
  std::uint32_t device_id = 0;
  bool usable = false;          // Vulkan 1.2+ and a compute queue: createContext can pick it
  std::string unusable_reason;  // why not, when !usable
};

// Every device the loader sees, in enumeration order (a temporary instance, no validation).
// Errors: kGpuUnavailable when no Vulkan instance can be created (no loader or no driver), with
// the reason. Zero devices is an empty list, not an error.
Result<std::vector<DeviceInfo>> listDevices();

// What kernels may rely on, from the chosen device and queue.
struct DeviceLimits {
  std::array<std::uint32_t, 3> max_compute_work_group_count{};  // per dimension, in groups
  std::array<std::uint32_t, 3> max_compute_work_group_size{};
  std::uint32_t max_compute_work_group_invocations = 0;
  std::uint32_t max_compute_shared_memory_bytes = 0;
  std::uint64_t max_storage_buffer_range = 0;    // bytes one storage binding may span
  std::uint64_t max_memory_allocation_size = 0;  // bytes one buffer may hold
  std::uint64_t min_storage_buffer_offset_alignment = 0;
  std::uint32_t max_push_constants_bytes = 0;
  std::uint32_t max_storage_buffers_per_stage = 0;
  std::uint32_t subgroup_size = 0;
  // Subgroup operations compute shaders may use (VkPhysicalDeviceSubgroupProperties: both the
  // compute stage and the operation class supported): GL_KHR_shader_subgroup_basic, _vote,
  // _arithmetic and _ballot.
  bool subgroup_basic = false;
  bool subgroup_vote = false;
  bool subgroup_arithmetic = false;
  bool subgroup_ballot = false;
  bool shader_float64 = false;  // supported and enabled on the device
  bool shader_int64 = false;    // supported and enabled on the device
  bool timestamps = false;      // the compute queue writes timestamps (timestampValidBits > 0)
  std::uint32_t timestamp_valid_bits = 0;
  double timestamp_period_ns = 0.0;  // nanoseconds per timestamp tick
};

struct ContextOptions {
  bool validation = false;    // require VK_LAYER_KHRONOS_validation and record its messages
  std::string device_filter;  // empty: by type preference; else a case-insensitive name match
  // Presentation (coab/gpu/presenter.h), off for compute-only contexts: the window system's
  // instance extensions (e.g. glfwGetRequiredInstanceExtensions; each must be available) are
  // enabled, the device gets VK_KHR_swapchain (required: a device without it is unusable), and
  // the queue family is one with graphics and compute (where presentation is supported in
  // practice; Presenter::create checks it for its surface).
  bool presentation = false;
  std::vector<std::string> instance_extensions;

  // From COAB_VULKAN_VALIDATION ("1" enables) and COAB_VULKAN_DEVICE.
  static ContextOptions fromEnvironment();
};

// Warning and error messages from the validation layer (and the loader) of one context. Shared
// so that it outlives the context: a test can destroy everything, then check that destruction
// reported nothing (leaked objects are reported there). Thread-safe.
class ValidationLog {
 public:
  // Messages recorded so far (all of them are counted; the first kMaxKept texts are kept).
  std::size_t count() const;
  std::vector<std::string> messages() const;
  // Messages from index `first` on, joined by newlines (for test failure output).
  std::string describeFrom(std::size_t first) const;

  void record(std::string message);  // called by the messenger callback
  static constexpr std::size_t kMaxKept = 256;

 private:
  mutable std::mutex mutex_;
  std::size_t count_ = 0;
  std::vector<std::string> messages_;
};

// An instance, a device and its compute queue. Move-only; resources made from a context keep its
// device alive, so they may be destroyed in any order. Thread-safety: creating resources and
// submitting batches from several threads is allowed (queue submission is serialized).
class Context {
 public:
  // Creates the instance (Vulkan 1.2+; window-system extensions only with presentation) and the
  // device.
  // Device choice: the first whose name contains options.device_filter (case-insensitive) when
  // set; otherwise the usable device ranked best by type (discrete, integrated, virtual, cpu,
  // other), the first enumerated on ties.
  // Errors: kGpuUnavailable (no loader/driver, no device, no usable device, no filter match: the
  // message says which and lists the devices), kUnsupported (validation requested but the layer
  // or VK_EXT_debug_utils is missing), kGpuError (a Vulkan call failed: its name and VkResult).
  static Result<Context> create(const ContextOptions& options);

  Context(Context&&) noexcept;
  Context& operator=(Context&&) noexcept;
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  ~Context();

  const DeviceInfo& device() const;
  const DeviceLimits& limits() const;
  bool validationEnabled() const;

  // Validation messages so far (always 0 without validation).
  std::size_t validationMessageCount() const;
  std::vector<std::string> validationMessages() const;
  const std::shared_ptr<ValidationLog>& validationLog() const;

  // Blocks until the device is idle. Errors: kGpuError.
  Status waitIdle() const;

  // Whether the context was created with ContextOptions::presentation.
  bool presentationEnabled() const;
  // The VkInstance as an opaque pointer, for the window library's surface creation (the
  // presenter owns the surface made with it). Valid while any object of this context lives.
  void* instanceHandle() const;

  // For engine/gpu internals: the handles, and another Context on the same device.
  detail::DeviceState& state() const { return *state_; }
  const std::shared_ptr<detail::DeviceState>& sharedState() const { return state_; }
  static Context fromState(std::shared_ptr<detail::DeviceState> state) {
    return Context(std::move(state));
  }

 private:
  explicit Context(std::shared_ptr<detail::DeviceState> state);
  std::shared_ptr<detail::DeviceState> state_;
};

// The process-wide context, created on first use with ContextOptions::fromEnvironment().
// On failure it prints ONE line to stderr, "coabstract: no Vulkan device (<reason>); using CPU
// paths", and returns the error; later calls return the same error without printing again.
// Thread-safe. The context lives until the process exits.
Result<Context*> defaultContext();

}  // namespace coab::gpu
