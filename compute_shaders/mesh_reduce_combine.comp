#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 2 of the mesh bounds-and-area reduction: folds MeshReducePartial records, W * K per
// workgroup, in index order (sequentially per invocation, then the fixed workgroup tree), into
// one partial per workgroup. The host repeats it until one partial is left; see
// coab_shaders/mesh_reduce.h.

#include "coab_shaders/mesh_reduce.h"

layout(local_size_x_id = kMeshReduceSpecWorkgroupSize) in;

#include "coab_shaders/mesh_reduce_common.glsl"

layout(std430, binding = kMeshCombineBindingInput) readonly buffer Input {
  MeshReducePartial inputs[];
};
layout(std430, binding = kMeshCombineBindingOutput) writeonly buffer Output {
  MeshReducePartial outputs[];
};

layout(push_constant, std430) uniform Push { MeshCombinePush pc; };

void main() {
  uint w = gl_WorkGroupSize.x;
  uint group = pc.group_offset + gl_WorkGroupID.x;
  uint first = group * w * pc.items_per_invocation + gl_LocalInvocationID.x;
  MeshReducePartial acc = emptyPartial();
  for (uint k = 0u; k < pc.items_per_invocation; ++k) {
    uint i = first + k * w;
    if (i >= pc.input_count) break;
    foldPartial(acc, inputs[i]);
  }
  MeshReducePartial total = workgroupFold(acc);
  if (gl_LocalInvocationID.x == 0u) outputs[group] = total;
}
