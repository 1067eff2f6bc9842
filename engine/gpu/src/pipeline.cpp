// Compute pipelines from the embedded SPIR-V (coab/gpu/shaders.h): one descriptor set of storage
// buffers, an optional push-constant range, and specialization constants.
#include <algorithm>
#include <new>
#include <set>
#include <string>
#include <vector>

#include "coab/gpu/runtime.h"
#include "coab/gpu/shaders.h"
#include "vk_state.h"

namespace coab::gpu {

ComputePipeline::ComputePipeline(std::unique_ptr<detail::PipelineState> state)
    : state_(std::move(state)) {}
ComputePipeline::ComputePipeline(ComputePipeline&&) noexcept = default;
ComputePipeline& ComputePipeline::operator=(ComputePipeline&&) noexcept = default;
ComputePipeline::~ComputePipeline() = default;

const std::string& ComputePipeline::shaderName() const {
  return state_->shader;
}
std::uint32_t ComputePipeline::storageBufferCount() const {
  return state_->storage_buffers;
}
std::uint32_t ComputePipeline::pushConstantBytes() const {
  return state_->push_constant_bytes;
}

Status checkPipelineSupport(const Context& context, const PipelineDesc& desc,
                            std::uint32_t workgroup_invocations, std::string_view what) {
  const DeviceLimits& l = context.limits();
  const std::string who(what);
  if (workgroup_invocations > l.max_compute_work_group_size[0] ||
      workgroup_invocations > l.max_compute_work_group_invocations) {
    return makeError(ErrorCode::kUnsupported, who + ": the device cannot run workgroups of " +
                                                  std::to_string(workgroup_invocations) +
                                                  " invocations");
  }
  if (desc.storage_buffers > l.max_storage_buffers_per_stage) {
    return makeError(
        ErrorCode::kUnsupported,
        who + ": the device allows " + std::to_string(l.max_storage_buffers_per_stage) +
            " storage buffers per shader, " + std::to_string(desc.storage_buffers) + " are needed");
  }
  if (desc.push_constant_bytes > l.max_push_constants_bytes) {
    return makeError(ErrorCode::kUnsupported,
                     who + ": the device allows " + std::to_string(l.max_push_constants_bytes) +
                         " push-constant bytes, " + std::to_string(desc.push_constant_bytes) +
                         " are needed");
  }
  return Status::Ok();
}

Result<ComputePipeline> ComputePipeline::create(const Context& context, const PipelineDesc& desc) {
  const std::span<const std::uint32_t> code = embeddedShader(desc.shader);
  if (code.empty()) {
    return makeError(ErrorCode::kInvalidArgument, "no embedded shader named '" + desc.shader + "'");
  }
  const DeviceLimits& limits = context.limits();
  const std::string where = "pipeline '" + desc.shader + "': ";
  if (desc.push_constant_bytes % 4 != 0 ||
      desc.push_constant_bytes > limits.max_push_constants_bytes) {
    return makeError(ErrorCode::kInvalidArgument,
                     where + std::to_string(desc.push_constant_bytes) +
                         " push-constant bytes (a multiple of 4, at most " +
                         std::to_string(limits.max_push_constants_bytes) + ", is needed)");
  }
  if (desc.storage_buffers > limits.max_storage_buffers_per_stage) {
    return makeError(ErrorCode::kInvalidArgument,
                     where + std::to_string(desc.storage_buffers) +
                         " storage buffers, the device allows " +
                         std::to_string(limits.max_storage_buffers_per_stage));
  }
  try {
    std::set<std::uint32_t> ids;
    for (const SpecConstant& c : desc.spec_constants) {
      if (!ids.insert(c.id).second) {
        return makeError(ErrorCode::kInvalidArgument,
                         where + "specialization constant " + std::to_string(c.id) + " set twice");
      }
    }

    auto state = std::make_unique<detail::PipelineState>();
    state->device = context.sharedState();
    state->shader = desc.shader;
    state->storage_buffers = desc.storage_buffers;
    state->push_constant_bytes = desc.push_constant_bytes;
    const VkDevice device = context.state().device;

    std::vector<VkDescriptorSetLayoutBinding> bindings(desc.storage_buffers);
    for (std::uint32_t i = 0; i < desc.storage_buffers; ++i) {
      bindings[i].binding = i;
      bindings[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      bindings[i].descriptorCount = 1;
      bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo set_info{};
    set_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    set_info.bindingCount = desc.storage_buffers;
    set_info.pBindings = bindings.data();
    COAB_VK_TRY(vkCreateDescriptorSetLayout(device, &set_info, nullptr, &state->set_layout));

    VkPushConstantRange push{};
    push.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    push.offset = 0;
    push.size = desc.push_constant_bytes;
    VkPipelineLayoutCreateInfo layout_info{};
    layout_info.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
    layout_info.setLayoutCount = 1;
    layout_info.pSetLayouts = &state->set_layout;
    layout_info.pushConstantRangeCount = desc.push_constant_bytes > 0 ? 1 : 0;
    layout_info.pPushConstantRanges = &push;
    COAB_VK_TRY(vkCreatePipelineLayout(device, &layout_info, nullptr, &state->layout));

    VkShaderModuleCreateInfo module_info{};
    module_info.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
    module_info.codeSize = code.size_bytes();
    module_info.pCode = code.data();
    VkShaderModule module = VK_NULL_HANDLE;
    COAB_VK_TRY(vkCreateShaderModule(device, &module_info, nullptr, &module));

    std::vector<VkSpecializationMapEntry> entries;
    std::vector<std::uint32_t> values;
    for (const SpecConstant& c : desc.spec_constants) {
      entries.push_back({c.id, static_cast<std::uint32_t>(values.size() * 4), 4});
      values.push_back(c.bits);
    }
    VkSpecializationInfo specialization{};
    specialization.mapEntryCount = static_cast<std::uint32_t>(entries.size());
    specialization.pMapEntries = entries.data();
    specialization.dataSize = values.size() * sizeof(std::uint32_t);
    specialization.pData = values.data();

    VkComputePipelineCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
    info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = module;
    info.stage.pName = "main";
    info.stage.pSpecializationInfo = entries.empty() ? nullptr : &specialization;
    info.layout = state->layout;
    const VkResult r =
        vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &info, nullptr, &state->pipeline);
    vkDestroyShaderModule(device, module, nullptr);
    if (r != VK_SUCCESS) {
      state->pipeline = VK_NULL_HANDLE;
      return detail::vkError("vkCreateComputePipelines", r);
    }
    return ComputePipeline(std::move(state));
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, where + "out of host memory");
  }
}

}  // namespace coab::gpu
