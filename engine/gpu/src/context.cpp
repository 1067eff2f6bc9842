// The Vulkan context: headless instance creation (optionally with the Khronos validation layer
// and a VK_EXT_debug_utils messenger that records every warning and error), physical device
// enumeration and choice, logical device and compute queue creation, and the process-wide
// default context.
//
// References: the Vulkan 1.2 specification (sections "Initialization", "Devices and Queues",
// "Debugging: Debug Utilities"), and the Khronos validation layer documentation for
// VK_EXT_validation_features (synchronization validation).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "coab/gpu/context.h"
#include "vk_state.h"

namespace coab::gpu {

using detail::DeviceState;

// ---------------------------------------------------------------------------------------------
// Small public helpers.

std::string_view deviceTypeName(DeviceType type) {
  switch (type) {
    case DeviceType::kDiscrete:
      return "discrete";
    case DeviceType::kIntegrated:
      return "integrated";
    case DeviceType::kVirtual:
      return "virtual";
    case DeviceType::kCpu:
      return "cpu";
    case DeviceType::kOther:
      return "other";
  }
  return "other";
}

std::string apiVersionString(std::uint32_t version) {
  return std::to_string(VK_API_VERSION_MAJOR(version)) + "." +
         std::to_string(VK_API_VERSION_MINOR(version)) + "." +
         std::to_string(VK_API_VERSION_PATCH(version));
}

ContextOptions ContextOptions::fromEnvironment() {
  ContextOptions options;
  const char* validation = std::getenv("COAB_VULKAN_VALIDATION");
  options.validation = validation != nullptr && std::strcmp(validation, "1") == 0;
  const char* device = std::getenv("COAB_VULKAN_DEVICE");
  if (device != nullptr) options.device_filter = device;
  return options;
}

// ---------------------------------------------------------------------------------------------
// ValidationLog.

std::size_t ValidationLog::count() const {
  std::lock_guard lock(mutex_);
  return count_;
}

std::vector<std::string> ValidationLog::messages() const {
  std::lock_guard lock(mutex_);
  return messages_;
}

std::string ValidationLog::describeFrom(std::size_t first) const {
  std::lock_guard lock(mutex_);
  std::string text;
  for (std::size_t i = first; i < messages_.size(); ++i) {
    if (!text.empty()) text += '\n';
    text += messages_[i];
  }
  if (count_ > messages_.size() && count_ > first) {
    text += "\n(" + std::to_string(count_ - std::max(first, messages_.size())) +
            " more messages not kept)";
  }
  return text;
}

void ValidationLog::record(std::string message) {
  std::lock_guard lock(mutex_);
  ++count_;
  if (messages_.size() < kMaxKept) messages_.push_back(std::move(message));
}

namespace {

// ---------------------------------------------------------------------------------------------
// Instance.

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

VKAPI_ATTR VkBool32 VKAPI_CALL onDebugMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT types,
                                              const VkDebugUtilsMessengerCallbackDataEXT* data,
                                              void* user_data) {
  // A C callback: nothing may propagate out of it.
  try {
    auto* log = static_cast<ValidationLog*>(user_data);
    std::string text =
        (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) != 0 ? "error" : "warning";
    if ((types & VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT) != 0) text += " [validation]";
    if ((types & VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT) != 0) text += " [performance]";
    if ((types & VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT) != 0) text += " [general]";
    if (data != nullptr && data->pMessageIdName != nullptr) {
      text += " ";
      text += data->pMessageIdName;
    }
    text += ": ";
    text += data != nullptr && data->pMessage != nullptr ? data->pMessage : "(no message)";
    log->record(std::move(text));
  } catch (...) {
    // Out of memory while recording: the message is lost, the application goes on.
  }
  return VK_FALSE;  // never abort the call that triggered the message
}

VkDebugUtilsMessengerCreateInfoEXT messengerInfo(ValidationLog* log) {
  VkDebugUtilsMessengerCreateInfoEXT info{};
  info.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
  info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                         VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  info.pfnUserCallback = onDebugMessage;
  info.pUserData = log;
  return info;
}

bool hasExtension(const std::vector<VkExtensionProperties>& list, const char* name) {
  return std::any_of(list.begin(), list.end(), [&](const VkExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

Result<std::vector<VkExtensionProperties>> instanceExtensions(const char* layer) {
  std::uint32_t count = 0;
  VkResult r = vkEnumerateInstanceExtensionProperties(layer, &count, nullptr);
  if (r != VK_SUCCESS) return detail::vkError("vkEnumerateInstanceExtensionProperties", r);
  std::vector<VkExtensionProperties> list(count);
  r = vkEnumerateInstanceExtensionProperties(layer, &count, list.data());
  if (r != VK_SUCCESS && r != VK_INCOMPLETE) {
    return detail::vkError("vkEnumerateInstanceExtensionProperties", r);
  }
  list.resize(count);
  return list;
}

Error unavailable(std::string reason) {
  return makeError(ErrorCode::kGpuUnavailable, std::move(reason));
}

// Creates the instance into state.instance (and the messenger when validating).
Status createInstance(DeviceState& state, bool validation,
                      const std::vector<std::string>& window_extensions = {}) {
  // vkEnumerateInstanceVersion is Vulkan 1.1; look it up so that a 1.0 loader reads as "too old".
  auto enumerate_version = reinterpret_cast<PFN_vkEnumerateInstanceVersion>(
      vkGetInstanceProcAddr(VK_NULL_HANDLE, "vkEnumerateInstanceVersion"));
  std::uint32_t loader_version = VK_API_VERSION_1_0;
  if (enumerate_version != nullptr && enumerate_version(&loader_version) != VK_SUCCESS) {
    loader_version = VK_API_VERSION_1_0;
  }
  if (loader_version < VK_API_VERSION_1_2) {
    return unavailable("the Vulkan loader is version " + apiVersionString(loader_version) +
                       ", 1.2 or later is needed");
  }

  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  VkInstanceCreateFlags flags = 0;

  auto available = instanceExtensions(nullptr);
  if (!available.ok()) return unavailable(available.error().message);
  if (hasExtension(*available, VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME)) {
    // Lists portability (layered) implementations such as MoltenVK too.
    extensions.push_back(VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME);
    flags |= VK_INSTANCE_CREATE_ENUMERATE_PORTABILITY_BIT_KHR;
  }
  for (const std::string& name : window_extensions) {
    if (!hasExtension(*available, name.c_str())) {
      return makeError(ErrorCode::kUnsupported,
                       "the Vulkan instance lacks " + name + ", needed to show a window");
    }
    if (std::none_of(extensions.begin(), extensions.end(),
                     [&](const char* e) { return name == e; })) {
      extensions.push_back(name.c_str());
    }
  }

  VkValidationFeaturesEXT features{};
  const VkValidationFeatureEnableEXT enabled_features[] = {
      VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
  VkDebugUtilsMessengerCreateInfoEXT messenger = messengerInfo(state.log.get());
  const void* next = nullptr;
  if (validation) {
    std::uint32_t count = 0;
    VkResult r = vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layer_list(r == VK_SUCCESS ? count : 0);
    if (r == VK_SUCCESS) r = vkEnumerateInstanceLayerProperties(&count, layer_list.data());
    if (r != VK_SUCCESS && r != VK_INCOMPLETE) {
      return detail::vkError("vkEnumerateInstanceLayerProperties", r);
    }
    layer_list.resize(std::min<std::size_t>(count, layer_list.size()));
    const bool has_layer = std::any_of(
        layer_list.begin(), layer_list.end(),
        [](const VkLayerProperties& l) { return std::strcmp(l.layerName, kValidationLayer) == 0; });
    if (!has_layer) {
      return makeError(ErrorCode::kUnsupported,
                       std::string("Vulkan validation was requested but ") + kValidationLayer +
                           " is not installed (Debian: vulkan-validationlayers)");
    }
    layers.push_back(kValidationLayer);
    auto layer_extensions = instanceExtensions(kValidationLayer);
    const bool debug_utils = hasExtension(*available, VK_EXT_DEBUG_UTILS_EXTENSION_NAME) ||
                             (layer_extensions.ok() &&
                              hasExtension(*layer_extensions, VK_EXT_DEBUG_UTILS_EXTENSION_NAME));
    if (!debug_utils) {
      return makeError(ErrorCode::kUnsupported,
                       "Vulkan validation was requested but VK_EXT_debug_utils is missing");
    }
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    // Messages of vkCreateInstance / vkDestroyInstance themselves reach this chained messenger.
    next = &messenger;
    if (layer_extensions.ok() &&
        hasExtension(*layer_extensions, VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME)) {
      extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
      features.sType = VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT;
      features.pNext = next;
      features.enabledValidationFeatureCount = 1;
      features.pEnabledValidationFeatures = enabled_features;
      next = &features;
    }
  }

  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "coabstract";
  app.applicationVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
  app.pEngineName = "coab";
  app.engineVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
  app.apiVersion = VK_API_VERSION_1_2;

  VkInstanceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  info.pNext = next;
  info.flags = flags;
  info.pApplicationInfo = &app;
  info.enabledLayerCount = static_cast<std::uint32_t>(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  const VkResult r = vkCreateInstance(&info, nullptr, &state.instance);
  if (r != VK_SUCCESS) {
    state.instance = VK_NULL_HANDLE;
    return unavailable(std::string("vkCreateInstance failed: ") +
                       (detail::vkResultName(r) != nullptr ? detail::vkResultName(r) : "?") +
                       (r == VK_ERROR_INCOMPATIBLE_DRIVER ? " (no Vulkan driver found)" : ""));
  }

  if (validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(state.instance, "vkCreateDebugUtilsMessengerEXT"));
    state.destroy_messenger = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(state.instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (create == nullptr || state.destroy_messenger == nullptr) {
      return makeError(ErrorCode::kUnsupported,
                       "Vulkan validation was requested but vkCreateDebugUtilsMessengerEXT is "
                       "missing");
    }
    COAB_VK_TRY(create(state.instance, &messenger, nullptr, &state.messenger));
  }
  state.validation = validation;
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// Physical devices.

DeviceType toDeviceType(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return DeviceType::kDiscrete;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return DeviceType::kIntegrated;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return DeviceType::kVirtual;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return DeviceType::kCpu;
    default:
      return DeviceType::kOther;
  }
}

int typeRank(DeviceType type) {  // lower is preferred
  switch (type) {
    case DeviceType::kDiscrete:
      return 0;
    case DeviceType::kIntegrated:
      return 1;
    case DeviceType::kVirtual:
      return 2;
    case DeviceType::kCpu:
      return 3;
    case DeviceType::kOther:
      return 4;
  }
  return 4;
}

std::vector<VkQueueFamilyProperties> queueFamilies(VkPhysicalDevice physical) {
  std::uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical, &count, families.data());
  families.resize(count);
  return families;
}

// The compute queue family to use: prefer timestamps, then a compute-only family (with
// `presentation`: only graphics + compute families); -1 if none.
int chooseQueueFamily(const std::vector<VkQueueFamilyProperties>& families,
                      bool presentation = false) {
  int best = -1;
  int best_score = -1;
  for (std::size_t i = 0; i < families.size(); ++i) {
    const VkQueueFamilyProperties& f = families[i];
    if ((f.queueFlags & VK_QUEUE_COMPUTE_BIT) == 0 || f.queueCount == 0) continue;
    if (presentation && (f.queueFlags & VK_QUEUE_GRAPHICS_BIT) == 0) continue;
    const int score =
        (f.timestampValidBits > 0 ? 2 : 0) + ((f.queueFlags & VK_QUEUE_GRAPHICS_BIT) == 0 ? 1 : 0);
    if (score > best_score) {
      best = static_cast<int>(i);
      best_score = score;
    }
  }
  return best;
}

DeviceInfo describe(VkPhysicalDevice physical) {
  VkPhysicalDeviceProperties props{};
  vkGetPhysicalDeviceProperties(physical, &props);
  DeviceInfo info;
  info.name = props.deviceName;
  info.type = toDeviceType(props.deviceType);
  info.api_version = props.apiVersion;
  info.vendor_id = props.vendorID;
  info.device_id = props.deviceID;
  if (props.apiVersion >= VK_API_VERSION_1_2) {
    VkPhysicalDeviceDriverProperties driver{};
    driver.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
    VkPhysicalDeviceProperties2 props2{};
    props2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    props2.pNext = &driver;
    vkGetPhysicalDeviceProperties2(physical, &props2);
    info.driver_name = driver.driverName;
    info.driver_info = driver.driverInfo;
  }
  if (props.apiVersion < VK_API_VERSION_1_2) {
    info.unusable_reason =
        "supports Vulkan " + apiVersionString(props.apiVersion) + ", 1.2 or later is needed";
  } else if (chooseQueueFamily(queueFamilies(physical)) < 0) {
    info.unusable_reason = "has no compute queue";
  }
  info.usable = info.unusable_reason.empty();
  return info;
}

Result<std::vector<VkPhysicalDevice>> physicalDevices(VkInstance instance) {
  std::uint32_t count = 0;
  COAB_VK_TRY(vkEnumeratePhysicalDevices(instance, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  const VkResult r = vkEnumeratePhysicalDevices(instance, &count, devices.data());
  if (r != VK_SUCCESS && r != VK_INCOMPLETE)
    return detail::vkError("vkEnumeratePhysicalDevices", r);
  devices.resize(count);
  return devices;
}

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string deviceList(const std::vector<DeviceInfo>& infos) {
  std::string text;
  for (const DeviceInfo& d : infos) {
    if (!text.empty()) text += "; ";
    text += "'" + d.name + "' (" + std::string(deviceTypeName(d.type)) +
            (d.usable ? "" : ", " + d.unusable_reason) + ")";
  }
  return text.empty() ? "none" : text;
}

// Picks the physical device per the options; sets state.physical and state.info.
Status choosePhysicalDevice(DeviceState& state, const ContextOptions& options) {
  auto devices = physicalDevices(state.instance);
  if (!devices.ok()) return devices.error();
  if (devices->empty()) return unavailable("the Vulkan loader found no physical device");
  std::vector<DeviceInfo> infos;
  for (VkPhysicalDevice d : *devices)
    infos.push_back(describe(d));

  int chosen = -1;
  if (!options.device_filter.empty()) {
    const std::string needle = lower(options.device_filter);
    for (std::size_t i = 0; i < infos.size() && chosen < 0; ++i) {
      if (lower(infos[i].name).find(needle) != std::string::npos) chosen = static_cast<int>(i);
    }
    if (chosen < 0) {
      return unavailable("no Vulkan device name contains '" + options.device_filter +
                         "' (COAB_VULKAN_DEVICE); devices: " + deviceList(infos));
    }
    if (!infos[chosen].usable) {
      return unavailable("Vulkan device '" + infos[chosen].name + "' " +
                         infos[chosen].unusable_reason);
    }
  } else {
    for (std::size_t i = 0; i < infos.size(); ++i) {
      if (!infos[i].usable) continue;
      if (chosen < 0 || typeRank(infos[i].type) < typeRank(infos[chosen].type)) {
        chosen = static_cast<int>(i);
      }
    }
    if (chosen < 0) return unavailable("no usable Vulkan device; devices: " + deviceList(infos));
  }
  state.physical = (*devices)[chosen];
  state.info = infos[chosen];
  return Status::Ok();
}

// ---------------------------------------------------------------------------------------------
// Logical device.

Status createDevice(DeviceState& state) {
  const std::vector<VkQueueFamilyProperties> families = queueFamilies(state.physical);
  const int family = chooseQueueFamily(families, state.presentation);
  if (family < 0) {
    return unavailable("Vulkan device '" + state.info.name + "' has no " +
                       (state.presentation ? "graphics and compute queue" : "compute queue"));
  }
  state.queue_family = static_cast<std::uint32_t>(family);

  VkPhysicalDeviceFeatures supported{};
  vkGetPhysicalDeviceFeatures(state.physical, &supported);
  VkPhysicalDeviceFeatures enabled{};
  enabled.shaderFloat64 = supported.shaderFloat64;
  enabled.shaderInt64 = supported.shaderInt64;

  std::uint32_t count = 0;
  COAB_VK_TRY(vkEnumerateDeviceExtensionProperties(state.physical, nullptr, &count, nullptr));
  std::vector<VkExtensionProperties> device_extensions(count);
  COAB_VK_TRY(vkEnumerateDeviceExtensionProperties(state.physical, nullptr, &count,
                                                   device_extensions.data()));
  device_extensions.resize(count);
  std::vector<const char*> extensions;
  // The specification requires enabling it on portability (layered) implementations.
  constexpr const char* kPortabilitySubset = "VK_KHR_portability_subset";
  if (hasExtension(device_extensions, kPortabilitySubset)) extensions.push_back(kPortabilitySubset);
  if (state.presentation) {
    if (!hasExtension(device_extensions, VK_KHR_SWAPCHAIN_EXTENSION_NAME)) {
      return makeError(
          ErrorCode::kUnsupported,
          "Vulkan device '" + state.info.name + "' has no VK_KHR_swapchain: cannot show a window");
    }
    extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  }

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue{};
  queue.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  queue.queueFamilyIndex = state.queue_family;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;

  VkDeviceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue;
  info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  info.pEnabledFeatures = &enabled;
  COAB_VK_TRY(vkCreateDevice(state.physical, &info, nullptr, &state.device));
  vkGetDeviceQueue(state.device, state.queue_family, 0, &state.queue);
  vkGetPhysicalDeviceMemoryProperties(state.physical, &state.memory);

  VkPhysicalDeviceSubgroupProperties subgroup{};
  subgroup.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
  VkPhysicalDeviceMaintenance3Properties maintenance3{};
  maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  maintenance3.pNext = &subgroup;
  VkPhysicalDeviceProperties2 props2{};
  props2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  props2.pNext = &maintenance3;
  vkGetPhysicalDeviceProperties2(state.physical, &props2);
  const VkPhysicalDeviceLimits& l = props2.properties.limits;

  DeviceLimits& out = state.limits;
  for (int i = 0; i < 3; ++i) {
    out.max_compute_work_group_count[i] = l.maxComputeWorkGroupCount[i];
    out.max_compute_work_group_size[i] = l.maxComputeWorkGroupSize[i];
  }
  out.max_compute_work_group_invocations = l.maxComputeWorkGroupInvocations;
  out.max_compute_shared_memory_bytes = l.maxComputeSharedMemorySize;
  out.max_storage_buffer_range = l.maxStorageBufferRange;
  out.max_memory_allocation_size = maintenance3.maxMemoryAllocationSize;
  out.min_storage_buffer_offset_alignment = l.minStorageBufferOffsetAlignment;
  out.max_push_constants_bytes = l.maxPushConstantsSize;
  out.max_storage_buffers_per_stage = l.maxPerStageDescriptorStorageBuffers;
  out.subgroup_size = subgroup.subgroupSize;
  const bool compute_subgroups = (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) != 0;
  const VkSubgroupFeatureFlags ops = compute_subgroups ? subgroup.supportedOperations : 0;
  out.subgroup_basic = (ops & VK_SUBGROUP_FEATURE_BASIC_BIT) != 0;
  out.subgroup_vote = (ops & VK_SUBGROUP_FEATURE_VOTE_BIT) != 0;
  out.subgroup_arithmetic = (ops & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT) != 0;
  out.subgroup_ballot = (ops & VK_SUBGROUP_FEATURE_BALLOT_BIT) != 0;
  out.shader_float64 = enabled.shaderFloat64 == VK_TRUE;
  out.shader_int64 = enabled.shaderInt64 == VK_TRUE;
  out.timestamp_valid_bits = families[state.queue_family].timestampValidBits;
  out.timestamps = out.timestamp_valid_bits > 0 && l.timestampPeriod > 0.0f;
  out.timestamp_period_ns = l.timestampPeriod;
  return Status::Ok();
}

Error outOfMemory(std::string_view what) {
  return makeError(ErrorCode::kLimitExceeded, std::string(what) + ": out of host memory");
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public functions.

Result<std::vector<DeviceInfo>> listDevices() {
  try {
    DeviceState state;  // destroys the temporary instance on every path
    COAB_TRY(createInstance(state, /*validation=*/false));
    auto devices = physicalDevices(state.instance);
    if (!devices.ok()) return devices.error();
    std::vector<DeviceInfo> infos;
    for (VkPhysicalDevice d : *devices)
      infos.push_back(describe(d));
    return infos;
  } catch (const std::bad_alloc&) {
    return outOfMemory("listing Vulkan devices");
  }
}

Context::Context(std::shared_ptr<detail::DeviceState> state) : state_(std::move(state)) {}
Context::Context(Context&&) noexcept = default;
Context& Context::operator=(Context&&) noexcept = default;
Context::~Context() = default;

Result<Context> Context::create(const ContextOptions& options) {
  try {
    auto state = std::make_shared<DeviceState>();
    state->presentation = options.presentation;
    COAB_TRY(createInstance(
        *state, options.validation,
        options.presentation ? options.instance_extensions : std::vector<std::string>{}));
    COAB_TRY(choosePhysicalDevice(*state, options));
    COAB_TRY(createDevice(*state));
    return Context(std::move(state));
  } catch (const std::bad_alloc&) {
    return outOfMemory("creating the Vulkan context");
  }
}

const DeviceInfo& Context::device() const {
  return state_->info;
}
const DeviceLimits& Context::limits() const {
  return state_->limits;
}
bool Context::validationEnabled() const {
  return state_->validation;
}
bool Context::presentationEnabled() const {
  return state_->presentation;
}
void* Context::instanceHandle() const {
  return static_cast<void*>(state_->instance);
}
std::size_t Context::validationMessageCount() const {
  return state_->log->count();
}
std::vector<std::string> Context::validationMessages() const {
  return state_->log->messages();
}
const std::shared_ptr<ValidationLog>& Context::validationLog() const {
  return state_->log;
}

Status Context::waitIdle() const {
  std::lock_guard lock(state_->queue_mutex);
  COAB_VK_TRY(vkQueueWaitIdle(state_->queue));
  return Status::Ok();
}

namespace {

struct DefaultContext {
  std::unique_ptr<Context> context;
  Error error;
};

DefaultContext makeDefaultContext() {
  DefaultContext holder;
  try {
    auto created = Context::create(ContextOptions::fromEnvironment());
    if (created.ok()) {
      holder.context = std::make_unique<Context>(std::move(created).value());
      return holder;
    }
    holder.error = created.error();
  } catch (const std::bad_alloc&) {
    holder.error = outOfMemory("creating the Vulkan context");
  }
  std::fprintf(stderr, "coabstract: no Vulkan device (%s); using CPU paths\n",
               holder.error.message.c_str());
  return holder;
}

}  // namespace

Result<Context*> defaultContext() {
  static DefaultContext holder = makeDefaultContext();  // created once, thread-safe
  if (holder.context) return holder.context.get();
  return holder.error;
}

}  // namespace coab::gpu
