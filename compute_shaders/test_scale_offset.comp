#version 450
#extension GL_GOOGLE_include_directive : require
// Test kernel of the GPU runtime: output[i] = input[i] * kScale + offset, with kScale a
// specialization constant and offset a push constant (see coab_shaders/test_kernels.h).

#include "coab_shaders/test_kernels.h"

layout(local_size_x_id = kTestSpecWorkgroupSize) in;
layout(constant_id = kTestSpecScale) const float kScale = 1.0;

layout(std430, binding = kTestBindingInput) readonly buffer Input { float inputs[]; };
layout(std430, binding = kTestBindingOutput) writeonly buffer Output { float outputs[]; };

layout(push_constant, std430) uniform Push { TestScaleOffsetPush pc; };

void main() {
  uint i = (pc.group_offset + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  if (i < pc.count) {
    precise float y = inputs[i] * kScale + pc.offset;
    outputs[i] = y;
  }
}
