// Interface of the runtime's test kernels (test_*.comp), shared by GLSL and C++ (see shared.h).
// They exist to exercise the runtime (push constants, specialization constants, barriers) in
// tests/gpu/test_gpu_runtime.cpp; no engine code uses them.
#ifndef COAB_SHADERS_TEST_KERNELS_H
#define COAB_SHADERS_TEST_KERNELS_H

#include "coab_shaders/shared.h"

COAB_SHADERS_BEGIN

// test_scale_offset.comp: output[i] = input[i] * kScale + offset for i < count, where kScale is a
// specialization constant and offset a push constant. Workgroup size: specialization constant.
COAB_CONST uint kTestSpecWorkgroupSize = 0u;  // local_size_x_id
COAB_CONST uint kTestSpecScale = 1u;          // float, default 1.0
COAB_CONST uint kTestBindingInput = 0u;       // float[]
COAB_CONST uint kTestBindingOutput = 1u;      // float[]

struct TestScaleOffsetPush {
  float offset;
  uint count;
  uint group_offset;  // added to gl_WorkGroupID.x
  uint reserved;
};

COAB_SHADERS_END

#ifdef __cplusplus
namespace coab::shaders {
static_assert(sizeof(TestScaleOffsetPush) == 16);
}  // namespace coab::shaders
#endif

#endif  // COAB_SHADERS_TEST_KERNELS_H
