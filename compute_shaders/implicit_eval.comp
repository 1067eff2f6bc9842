#version 450
#extension GL_GOOGLE_include_directive : require
// Evaluates the abstraction geometry's F and gradient at a batch of points: results[i] =
// (F, grad F) at points[point_offset + i]. The function is implicit_eval.glsl (the float32 twin of
// the C++ specification in engine/implicit/); the layout is coab_shaders/implicit_layout.h; the
// host driver is engine/implicit/src/gpu_eval.cpp.

#include "coab_shaders/implicit_layout.h"

layout(local_size_x_id = kImplicitEvalSpecWorkgroupSize) in;

layout(std430, binding = kImplicitEvalBindingElements) readonly buffer ImplicitElements {
  ImplicitElement implicit_elements[];
};
layout(std430, binding = kImplicitEvalBindingPoints) readonly buffer Points { vec4 points[]; };
layout(std430, binding = kImplicitEvalBindingResults) writeonly buffer Results { vec4 results[]; };

layout(push_constant, std430) uniform Push { ImplicitEvalPush pc; };

#include "coab_shaders/implicit_eval.glsl"

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.point_count) return;
  uint index = pc.point_offset + i;
  vec3 grad;
  float f = implicitEvaluate(pc.element_count, points[index].xyz, grad);
  results[index] = vec4(f, grad);
}
