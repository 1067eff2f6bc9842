// Shared fixture of the GPU tests: every test runs on the process-wide default context with
// Vulkan validation on, and fails if the validation layer reported anything while it ran.
//
// No device: the test is skipped with the reason, unless COAB_REQUIRE_GPU=1, where it fails.
// Validation: COAB_VULKAN_VALIDATION defaults to 1 in this binary (ctest sets it too); a missing
// layer is an error (kUnsupported), which fails the tests rather than skipping them.
#pragma once

#include <cstdlib>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "coab/gpu/context.h"

namespace coab::gpu::testing {

inline bool gpuRequired() {
  const char* value = std::getenv("COAB_REQUIRE_GPU");
  return value != nullptr && std::strcmp(value, "1") == 0;
}

class GpuTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Before the first defaultContext() call: validation on unless set otherwise.
    ::setenv("COAB_VULKAN_VALIDATION", "1", /*overwrite=*/0);
    auto context = defaultContext();
    if (!context.ok()) {
      const Error& error = context.error();
      if (error.code == ErrorCode::kGpuUnavailable && !gpuRequired()) {
        GTEST_SKIP() << "no Vulkan device: " << error.message;
      }
      FAIL() << "no GPU context (" << errorCodeName(error.code) << "): " << error.message;
    }
    context_ = *context;
    messages_before_ = context_->validationMessageCount();
  }

  void TearDown() override {
    if (context_ == nullptr) return;
    EXPECT_TRUE(context_->waitIdle().ok());
    EXPECT_EQ(context_->validationMessageCount(), messages_before_)
        << "validation messages:\n"
        << context_->validationLog()->describeFrom(messages_before_);
  }

  Context& context() { return *context_; }

 private:
  Context* context_ = nullptr;
  std::size_t messages_before_ = 0;
};

}  // namespace coab::gpu::testing
