// Tests of the Vulkan compute runtime (coab/gpu/context.h, coab/gpu/runtime.h): device choice and
// properties, error reporting without a driver, the default context's one-line fallback notice,
// buffers, pipelines with push and specialization constants, batched submits with barriers,
// timestamps, and the validation log itself (a deliberately missing barrier must be reported).

#include <algorithm>
#include <bit>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "coab/gpu/context.h"
#include "coab/gpu/runtime.h"
#include "coab/gpu/shaders.h"
#include "coab_shaders/test_kernels.h"
#include "gpu/gpu_test_support.h"

namespace coab::gpu {
namespace {

namespace sh = coab::shaders;
using testing::GpuTest;

// Sets an environment variable for the current scope, restoring the previous value after.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

ContextOptions validatedOptions() {
  ContextOptions options;
  options.validation = true;
  return options;
}

// A pipeline of test_scale_offset.comp: output = input * scale + offset.
Result<ComputePipeline> scaleOffsetPipeline(const Context& context, std::optional<float> scale,
                                            std::uint32_t workgroup = 64) {
  PipelineDesc desc;
  desc.shader = "test_scale_offset";
  desc.storage_buffers = 2;
  desc.push_constant_bytes = sizeof(sh::TestScaleOffsetPush);
  desc.spec_constants.push_back(SpecConstant::u32(sh::kTestSpecWorkgroupSize, workgroup));
  if (scale) desc.spec_constants.push_back(SpecConstant::f32(sh::kTestSpecScale, *scale));
  return ComputePipeline::create(context, desc);
}

Buffer makeBuffer(const Context& context, std::uint64_t bytes,
                  MemoryKind kind = MemoryKind::kHostVisible) {
  auto buffer = Buffer::create(context, bytes, kind);
  EXPECT_TRUE(buffer.ok()) << buffer.error().message;
  return std::move(buffer).value();
}

std::vector<float> iota(std::size_t n) {
  std::vector<float> values(n);
  std::iota(values.begin(), values.end(), 0.0f);
  return values;
}

// ---------------------------------------------------------------------------------------------
// Devices and contexts.

TEST_F(GpuTest, DeviceAndLimitsMeetTheVulkanMinimums) {
  const DeviceInfo& device = context().device();
  const DeviceLimits& limits = context().limits();
  EXPECT_FALSE(device.name.empty());
  EXPECT_TRUE(device.usable);
  EXPECT_GE(device.api_version, (1u << 22) | (2u << 12));  // packed Vulkan 1.2.0
  // Vulkan 1.2 required limits (specification table "Required Limits"): every conforming
  // device reports at least these, so smaller values mean the limits were read wrongly.
  EXPECT_GE(limits.max_compute_work_group_count[0], 65535u);
  EXPECT_GE(limits.max_compute_work_group_size[0], 128u);
  EXPECT_GE(limits.max_compute_work_group_invocations, 128u);
  EXPECT_GE(limits.max_compute_shared_memory_bytes, 16384u);
  EXPECT_GE(limits.max_storage_buffer_range, std::uint64_t{1} << 27);
  EXPECT_GE(limits.max_memory_allocation_size, std::uint64_t{1} << 30);
  EXPECT_GE(limits.max_push_constants_bytes, 128u);
  EXPECT_GE(limits.max_storage_buffers_per_stage, 4u);
  EXPECT_LE(limits.min_storage_buffer_offset_alignment, 256u);
  // Subgroups are a power of two (at least 1) on every implementation.
  EXPECT_GE(limits.subgroup_size, 1u);
  EXPECT_EQ(limits.subgroup_size & (limits.subgroup_size - 1), 0u);
  // Vulkan 1.1+ requires basic subgroup operations in compute shaders (specification: "Required
  // Limits", subgroupSupportedOperations includes VK_SUBGROUP_FEATURE_BASIC_BIT).
  EXPECT_TRUE(limits.subgroup_basic);
  if (device.type == DeviceType::kCpu) {
    // Lavapipe (Mesa 22.3) supports every subgroup class, which the ray marcher needs.
    EXPECT_TRUE(limits.subgroup_arithmetic && limits.subgroup_ballot && limits.subgroup_vote);
  }
  if (limits.timestamps) {
    EXPECT_GT(limits.timestamp_period_ns, 0.0);
    EXPECT_GE(limits.timestamp_valid_bits, 36u);  // required range is 36 to 64 bits
  }
  // The test binary runs with COAB_VULKAN_VALIDATION=1 (see gpu_test_support.h).
  EXPECT_TRUE(context().validationEnabled());
}

TEST_F(GpuTest, ListDevicesIncludesTheChosenDevice) {
  auto devices = listDevices();
  ASSERT_TRUE(devices.ok()) << devices.error().message;
  const auto found = std::find_if(devices->begin(), devices->end(), [&](const DeviceInfo& d) {
    return d.name == context().device().name;
  });
  ASSERT_NE(found, devices->end());
  EXPECT_EQ(found->type, context().device().type);
  EXPECT_EQ(found->api_version, context().device().api_version);
  EXPECT_EQ(found->driver_name, context().device().driver_name);
  EXPECT_TRUE(found->usable) << found->unusable_reason;
  // Packed version 1.2.3 prints as such (VK_MAKE_API_VERSION(0, 1, 2, 3) = 1 << 22 | 2 << 12 | 3).
  EXPECT_EQ(apiVersionString((1u << 22) | (2u << 12) | 3u), "1.2.3");
  EXPECT_EQ(deviceTypeName(DeviceType::kCpu), "cpu");
}

TEST_F(GpuTest, DeviceFilterMatchesAnyCase) {
  // The chosen device's name in upper case must select that same device.
  std::string filter = context().device().name.substr(0, 6);
  for (char& c : filter)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  ContextOptions options = validatedOptions();
  options.device_filter = filter;
  std::shared_ptr<ValidationLog> log;
  {
    auto other = Context::create(options);
    ASSERT_TRUE(other.ok()) << other.error().message;
    EXPECT_EQ(other->device().name, context().device().name);
    log = other->validationLog();
  }
  // The context is gone; its log also saw instance and device destruction.
  EXPECT_EQ(log->count(), 0u) << log->describeFrom(0);
}

TEST_F(GpuTest, UnmatchedDeviceFilterIsUnavailableAndListsTheDevices) {
  ContextOptions options;
  options.device_filter = "no-such-device-7f3a";
  auto other = Context::create(options);
  ASSERT_FALSE(other.ok());
  EXPECT_EQ(other.error().code, ErrorCode::kGpuUnavailable);
  EXPECT_NE(other.error().message.find("no-such-device-7f3a"), std::string::npos);
  EXPECT_NE(other.error().message.find(context().device().name), std::string::npos)
      << other.error().message;
}

// Not a GpuTest: it needs no device, only the loader.
TEST(GpuContext, NoDriverIsACleanUnavailableError) {
  // Pointing the loader at a driver manifest that does not exist leaves it with no driver.
  ScopedEnv icd("VK_ICD_FILENAMES", "/nonexistent/coab_no_driver.json");
  ScopedEnv driver("VK_DRIVER_FILES", "/nonexistent/coab_no_driver.json");
  auto context = Context::create(ContextOptions{});
  ASSERT_FALSE(context.ok());
  EXPECT_EQ(context.error().code, ErrorCode::kGpuUnavailable) << context.error().message;
  EXPECT_FALSE(context.error().message.empty());
  auto devices = listDevices();
  if (devices.ok()) {
    EXPECT_TRUE(devices->empty());
  } else {
    EXPECT_EQ(devices.error().code, ErrorCode::kGpuUnavailable);
  }
}

TEST(GpuContext, MissingValidationLayerIsAnErrorNotASilentSkip) {
  // VK_LAYER_PATH replaces the loader's search path for explicit layers: with an empty folder the
  // validation layer cannot be found, and asking for validation must fail with a reason (and not
  // as kGpuUnavailable, which tests would turn into a skip).
  ScopedEnv layers("VK_LAYER_PATH", "/nonexistent/coab_no_layers");
  auto context = Context::create(validatedOptions());
  ASSERT_FALSE(context.ok());
  if (context.error().code == ErrorCode::kGpuUnavailable) {
    GTEST_SKIP() << "no Vulkan device: " << context.error().message;
  }
  EXPECT_EQ(context.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(context.error().message.find("VK_LAYER_KHRONOS_validation"), std::string::npos)
      << context.error().message;
}

TEST(GpuContext, DefaultContextWithoutDevicePrintsOneLineOnce) {
  // In a fresh process (threadsafe death-test style re-runs this binary with only this test)
  // with no driver, two calls must give the same error and print exactly one line.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        ::setenv("VK_ICD_FILENAMES", "/nonexistent/coab_no_driver.json", 1);
        ::setenv("VK_DRIVER_FILES", "/nonexistent/coab_no_driver.json", 1);
        ::setenv("COAB_VULKAN_VALIDATION", "0", 1);
        auto first = defaultContext();
        auto second = defaultContext();
        const bool same = !first.ok() && !second.ok() &&
                          first.error().code == ErrorCode::kGpuUnavailable &&
                          second.error().message == first.error().message;
        std::exit(same ? 0 : 1);
      },
      ::testing::ExitedWithCode(0),
      "^coabstract: no Vulkan device \\([^\n]+\\); using CPU paths\n$");
}

// ---------------------------------------------------------------------------------------------
// Buffers.

TEST_F(GpuTest, BufferRoundTripHostVisibleAndStaged) {
  for (MemoryKind kind : {MemoryKind::kHostVisible, MemoryKind::kDeviceLocal}) {
    SCOPED_TRACE(kind == MemoryKind::kHostVisible ? "host-visible" : "device-local");
    std::vector<std::uint32_t> data(10000);
    for (std::size_t i = 0; i < data.size(); ++i)
      data[i] = static_cast<std::uint32_t>(i * 2654435761u);
    Buffer buffer = makeBuffer(context(), data.size() * 4, kind);
    EXPECT_EQ(buffer.size(), data.size() * 4);
    EXPECT_EQ(buffer.kind(), kind);
    ASSERT_TRUE(buffer.uploadValues(std::span<const std::uint32_t>(data)).ok());
    // Overwrite elements 100..109 through an offset upload.
    const std::vector<std::uint32_t> patch(10, 0xABCD1234u);
    ASSERT_TRUE(buffer.uploadValues(std::span<const std::uint32_t>(patch), 100).ok());
    std::copy(patch.begin(), patch.end(), data.begin() + 100);

    Buffer moved = std::move(buffer);  // a move keeps the contents
    std::vector<std::uint32_t> back(data.size());
    ASSERT_TRUE(moved.downloadValues(std::span<std::uint32_t>(back)).ok());
    EXPECT_EQ(back, data);
    std::vector<std::uint32_t> tail(5);
    ASSERT_TRUE(moved.downloadValues(std::span<std::uint32_t>(tail), data.size() - 5).ok());
    EXPECT_TRUE(std::equal(tail.begin(), tail.end(), data.end() - 5));

    // One element past the end is refused, without touching memory.
    const Status past = moved.uploadValues(std::span<const std::uint32_t>(patch), data.size() - 9);
    ASSERT_FALSE(past.ok());
    EXPECT_EQ(past.error().code, ErrorCode::kInvalidArgument);
  }
}

TEST_F(GpuTest, BufferSizeErrors) {
  auto empty = Buffer::create(context(), 0, MemoryKind::kHostVisible);
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidArgument);
  auto huge = Buffer::create(context(), context().limits().max_memory_allocation_size + 1,
                             MemoryKind::kDeviceLocal);
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.error().code, ErrorCode::kLimitExceeded);
}

// ---------------------------------------------------------------------------------------------
// Pipelines, push constants, specialization constants.

TEST_F(GpuTest, PushAndSpecializationConstantsReachTheKernel) {
  // 1000 items with 64-wide groups: 16 groups, the last one partly past `count`. Inputs are
  // small integers and scale/offset are dyadic, so i * 2.5 + 0.25 is exact in float32.
  constexpr std::uint32_t kCount = 1000;
  constexpr std::uint32_t kGroups = (kCount + 63) / 64;
  constexpr float kSentinel = -12345.0f;
  const std::vector<float> input = iota(kCount);
  Buffer in = makeBuffer(context(), kCount * 4);
  Buffer out = makeBuffer(context(), kGroups * 64 * 4);
  ASSERT_TRUE(in.uploadValues(std::span<const float>(input)).ok());

  struct Case {
    std::optional<float> scale;  // nullopt: the shader's default, 1.0
    float offset;
  };
  for (const Case& c : {Case{2.5f, 0.25f}, Case{-1.0f, 3.0f}, Case{std::nullopt, 0.5f}}) {
    SCOPED_TRACE(c.scale ? *c.scale : 1.0f);
    auto pipeline = scaleOffsetPipeline(context(), c.scale);
    ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
    auto batch = CommandBatch::begin(context());
    ASSERT_TRUE(batch.ok());
    ASSERT_TRUE(batch->fill(out.view(), std::bit_cast<std::uint32_t>(kSentinel)).ok());
    batch->barrier();
    const sh::TestScaleOffsetPush push{c.offset, kCount, 0, 0};
    ASSERT_TRUE(batch->dispatch(*pipeline, {in.view(), out.view()}, push, {kGroups}).ok());
    ASSERT_TRUE(batch->submitAndWait().ok());

    std::vector<float> result(kGroups * 64);
    ASSERT_TRUE(out.downloadValues(std::span<float>(result)).ok());
    const float scale = c.scale.value_or(1.0f);
    for (std::uint32_t i = 0; i < kCount; ++i) {
      ASSERT_EQ(result[i], static_cast<float>(i) * scale + c.offset) << "i = " << i;
    }
    // Invocations at i >= count wrote nothing: the fill survives.
    for (std::uint32_t i = kCount; i < result.size(); ++i)
      ASSERT_EQ(result[i], kSentinel);
  }
}

TEST_F(GpuTest, PipelineSupportNamesTheCallerAndTheLimit) {
  // Each request one past the device's limit is kUnsupported with the caller's name and the
  // limit in the message; the same request at the limit is fine.
  const DeviceLimits& l = context().limits();
  PipelineDesc desc;
  desc.shader = "test_scale_offset";
  desc.storage_buffers = 2;
  desc.push_constant_bytes = 16;
  EXPECT_TRUE(checkPipelineSupport(context(), desc, 64, "test kernel").ok());
  const std::uint32_t widest =
      std::min(l.max_compute_work_group_size[0], l.max_compute_work_group_invocations);
  EXPECT_TRUE(checkPipelineSupport(context(), desc, widest, "test kernel").ok());
  const Status wide = checkPipelineSupport(context(), desc, widest + 1, "test kernel");
  ASSERT_FALSE(wide.ok());
  EXPECT_EQ(wide.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(wide.error().message.find("test kernel: the device cannot run workgroups of " +
                                      std::to_string(widest + 1)),
            std::string::npos)
      << wide.error().message;
  PipelineDesc buffers = desc;
  buffers.storage_buffers = l.max_storage_buffers_per_stage + 1;
  const Status many = checkPipelineSupport(context(), buffers, 64, "test kernel");
  ASSERT_FALSE(many.ok());
  EXPECT_EQ(many.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(many.error().message.find("storage buffers"), std::string::npos);
  PipelineDesc push = desc;
  push.push_constant_bytes = l.max_push_constants_bytes + 4;
  const Status big = checkPipelineSupport(context(), push, 64, "test kernel");
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(big.error().message.find("push-constant bytes"), std::string::npos);
}

TEST_F(GpuTest, PipelineAndDispatchArgumentErrors) {
  PipelineDesc unknown;
  unknown.shader = "no_such_shader";
  auto missing = ComputePipeline::create(context(), unknown);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::kInvalidArgument);

  PipelineDesc odd;
  odd.shader = "test_scale_offset";
  odd.storage_buffers = 2;
  odd.push_constant_bytes = 6;  // not a multiple of 4
  auto bad_push = ComputePipeline::create(context(), odd);
  ASSERT_FALSE(bad_push.ok());
  EXPECT_EQ(bad_push.error().code, ErrorCode::kInvalidArgument);

  auto pipeline = scaleOffsetPipeline(context(), 2.0f);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  Buffer a = makeBuffer(context(), 256);
  Buffer b = makeBuffer(context(), 256);
  auto batch = CommandBatch::begin(context());
  ASSERT_TRUE(batch.ok());
  const sh::TestScaleOffsetPush push{0.0f, 64, 0, 0};
  // Each is refused before anything is recorded, so nothing reaches the validation layer.
  EXPECT_EQ(batch->dispatch(*pipeline, {a.view()}, push, {1}).error().code,
            ErrorCode::kInvalidArgument);  // one buffer for two bindings
  EXPECT_EQ(batch->dispatch(*pipeline, {a.view(), b.view()}, std::uint32_t{0}, {1}).error().code,
            ErrorCode::kInvalidArgument);  // 4 push-constant bytes for 16
  EXPECT_EQ(batch->dispatch(*pipeline, {a.view(), b.view()}, push, {0}).error().code,
            ErrorCode::kInvalidArgument);  // zero groups
  const std::uint32_t too_many = context().limits().max_compute_work_group_count[0] + 1;
  if (too_many != 0) {
    EXPECT_EQ(batch->dispatch(*pipeline, {a.view(), b.view()}, push, {too_many}).error().code,
              ErrorCode::kInvalidArgument);
  }
  EXPECT_EQ(batch->dispatch(*pipeline, {a.view(256), b.view()}, push, {1}).error().code,
            ErrorCode::kInvalidArgument);  // view starts at the end
  EXPECT_EQ(batch->dispatch(*pipeline, {a.view(0, 512), b.view()}, push, {1}).error().code,
            ErrorCode::kInvalidArgument);  // view longer than the buffer
  EXPECT_EQ(batch->dispatch(*pipeline, {BufferView{}, b.view()}, push, {1}).error().code,
            ErrorCode::kInvalidArgument);    // no buffer
  ASSERT_TRUE(batch->submitAndWait().ok());  // an empty batch is fine
  const Status again = batch->submitAndWait();
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code, ErrorCode::kInvalidArgument);
}

TEST_F(GpuTest, RunOnceDispatchesAndWaits) {
  constexpr std::uint32_t kCount = 256;
  auto pipeline = scaleOffsetPipeline(context(), 4.0f, 128);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  const std::vector<float> input = iota(kCount);
  Buffer in = makeBuffer(context(), kCount * 4);
  Buffer out = makeBuffer(context(), kCount * 4, MemoryKind::kDeviceLocal);
  ASSERT_TRUE(in.uploadValues(std::span<const float>(input)).ok());
  const sh::TestScaleOffsetPush push{1.0f, kCount, 0, 0};
  const BufferView views[] = {in.view(), out.view()};
  ASSERT_TRUE(runOnce(context(), *pipeline, views, std::as_bytes(std::span(&push, 1)), {2}).ok());
  std::vector<float> result(kCount);
  ASSERT_TRUE(out.downloadValues(std::span<float>(result)).ok());
  for (std::uint32_t i = 0; i < kCount; ++i)
    ASSERT_EQ(result[i], 4.0f * i + 1.0f);
}

// ---------------------------------------------------------------------------------------------
// Batches and barriers.

TEST_F(GpuTest, BatchedDispatchesSeeEachOthersWritesAfterBarriers) {
  // One batch: copy x0 -> buffer 0, then 8 dispatches b[k+1] = b[k] * 2 + 1 (each split into
  // two dispatches by group offset), then a copy of the last buffer. Each step reads what the
  // previous step wrote, so without working barriers the results (and the synchronization
  // validation layer) would show it. Starting from x0 = i: x8 = 256 i + 255, exact in float32
  // for i < 4096.
  constexpr std::uint32_t kCount = 4000;
  constexpr std::uint32_t kSteps = 8;
  constexpr std::uint32_t kGroups = (kCount + 63) / 64;
  auto pipeline = scaleOffsetPipeline(context(), 2.0f);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  const std::vector<float> input = iota(kCount);
  Buffer source = makeBuffer(context(), kCount * 4);
  ASSERT_TRUE(source.uploadValues(std::span<const float>(input)).ok());
  std::vector<Buffer> chain;
  for (std::uint32_t k = 0; k <= kSteps; ++k) {
    chain.push_back(makeBuffer(context(), kCount * 4, MemoryKind::kDeviceLocal));
  }
  Buffer result_buffer = makeBuffer(context(), kCount * 4);

  auto batch = CommandBatch::begin(context());
  ASSERT_TRUE(batch.ok());
  ASSERT_TRUE(batch->copy(source, 0, chain[0], 0, kCount * 4).ok());
  for (std::uint32_t k = 0; k < kSteps; ++k) {
    batch->barrier();
    const std::uint32_t half = kGroups / 2;
    const sh::TestScaleOffsetPush first{1.0f, kCount, 0, 0};
    const sh::TestScaleOffsetPush second{1.0f, kCount, half, 0};
    ASSERT_TRUE(
        batch->dispatch(*pipeline, {chain[k].view(), chain[k + 1].view()}, first, {half}).ok());
    ASSERT_TRUE(
        batch->dispatch(*pipeline, {chain[k].view(), chain[k + 1].view()}, second, {kGroups - half})
            .ok());
  }
  batch->barrier();
  ASSERT_TRUE(batch->copy(chain[kSteps], 0, result_buffer, 0, kCount * 4).ok());
  ASSERT_TRUE(batch->submitAndWait().ok());

  std::vector<float> result(kCount);
  ASSERT_TRUE(result_buffer.downloadValues(std::span<float>(result)).ok());
  for (std::uint32_t i = 0; i < kCount; ++i)
    ASSERT_EQ(result[i], 256.0f * i + 255.0f) << i;
}

// Not a GpuTest: it provokes a validation message on a context of its own.
TEST(GpuValidation, MissingBarrierIsReportedBySynchronizationValidation) {
  auto created = Context::create(validatedOptions());
  if (!created.ok() && created.error().code == ErrorCode::kGpuUnavailable &&
      !testing::gpuRequired()) {
    GTEST_SKIP() << "no Vulkan device: " << created.error().message;
  }
  ASSERT_TRUE(created.ok()) << created.error().message;
  Context& context = *created;
  auto pipeline = scaleOffsetPipeline(context, 2.0f);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  Buffer a = makeBuffer(context, 1024);
  Buffer b = makeBuffer(context, 1024);
  Buffer c = makeBuffer(context, 1024);
  auto batch = CommandBatch::begin(context);
  ASSERT_TRUE(batch.ok());
  const sh::TestScaleOffsetPush push{0.0f, 256, 0, 0};
  // The second dispatch reads what the first writes, with no barrier between them: a
  // read-after-write hazard (the results may even come out right; only validation can tell).
  ASSERT_TRUE(batch->dispatch(*pipeline, {a.view(), b.view()}, push, {4}).ok());
  ASSERT_TRUE(batch->dispatch(*pipeline, {b.view(), c.view()}, push, {4}).ok());
  ASSERT_TRUE(batch->submitAndWait().ok());
  ASSERT_GE(context.validationMessageCount(), 1u);
  const std::vector<std::string> messages = context.validationMessages();
  const bool hazard = std::any_of(messages.begin(), messages.end(), [](const std::string& m) {
    return m.find("SYNC-HAZARD-READ-AFTER-WRITE") != std::string::npos;
  });
  EXPECT_TRUE(hazard) << context.validationLog()->describeFrom(0);
}

// ---------------------------------------------------------------------------------------------
// Timestamps.

TEST_F(GpuTest, TimestampsAreNonDecreasing) {
  auto pipeline = scaleOffsetPipeline(context(), 2.0f);
  ASSERT_TRUE(pipeline.ok()) << pipeline.error().message;
  constexpr std::uint32_t kCount = 1 << 16;
  Buffer a = makeBuffer(context(), kCount * 4);
  Buffer b = makeBuffer(context(), kCount * 4);
  auto batch = CommandBatch::begin(context());
  ASSERT_TRUE(batch.ok());
  if (!context().limits().timestamps) {
    // The contract for queues without timestamps: a typed error, not garbage.
    auto t = batch->timestamp();
    ASSERT_FALSE(t.ok());
    EXPECT_EQ(t.error().code, ErrorCode::kUnsupported);
    GTEST_SKIP() << "the compute queue has no timestamps";
  }
  ASSERT_TRUE(batch->fill(a.view(), 0).ok());
  std::vector<std::uint32_t> indices;
  for (int k = 0; k < 4; ++k) {
    auto t = batch->timestamp();
    ASSERT_TRUE(t.ok()) << t.error().message;
    indices.push_back(*t);
    batch->barrier();
    const sh::TestScaleOffsetPush push{1.0f, kCount, 0, 0};
    ASSERT_TRUE(batch->dispatch(*pipeline, {a.view(), b.view()}, push, {kCount / 64}).ok());
    batch->barrier();
    ASSERT_TRUE(batch->copy(b, 0, a, 0, kCount * 4).ok());
  }
  auto last = batch->timestamp();
  ASSERT_TRUE(last.ok());
  indices.push_back(*last);
  // Not yet submitted: no values to read.
  EXPECT_FALSE(batch->timestampsNs().ok());
  ASSERT_TRUE(batch->submitAndWait().ok());
  auto ns = batch->timestampsNs();
  ASSERT_TRUE(ns.ok()) << ns.error().message;
  ASSERT_EQ(ns->size(), indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k)
    EXPECT_EQ(indices[k], k);
  // Each timestamp is written after all earlier commands completed, on one queue, so the
  // sequence cannot decrease; four dispatches over 256 KiB take more than zero time in total.
  for (std::size_t k = 1; k < ns->size(); ++k)
    EXPECT_GE((*ns)[k], (*ns)[k - 1]) << k;
  EXPECT_GT(ns->back(), ns->front());
}

TEST_F(GpuTest, EmbeddedShadersAreRegistered) {
  // The registry generated by cmake/Shaders.cmake holds every kernel, as SPIR-V (magic number).
  for (const char* name : {"mesh_reduce", "mesh_reduce_combine", "test_scale_offset"}) {
    const auto words = embeddedShader(name);
    ASSERT_FALSE(words.empty()) << name;
    EXPECT_EQ(words[0], 0x07230203u) << name;
  }
  EXPECT_TRUE(embeddedShader("missing").empty());
}

}  // namespace
}  // namespace coab::gpu
