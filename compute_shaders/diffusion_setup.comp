#version 450
#extension GL_GOOGLE_include_directive : require
// Start and end of a diffusion solve on the device: the iterate from the boundary conditions
// (x = 0 at free cells, the Dirichlet value elsewhere) and the solution T = float(x) after the
// last iteration. The specification is CpuDiffusionSolver::solve (engine/diffusion/src/
// pcg_cpu.cpp). One invocation per cell, 64 x 4 x 1 groups. The output op runs only once the
// solve has stopped (kFlagAlways aside), so it can be recorded after every batch of iterations.

#include "coab_shaders/diffusion.h"

layout(local_size_x = 64, local_size_y = 4, local_size_z = 1) in;

#include "coab_shaders/diffusion_common.glsl"

layout(std430, binding = kSetupBindingMask) readonly buffer Mask { uint mask_bits[]; };
layout(std430, binding = kSetupBindingValues) readonly buffer Values { float values[]; };
layout(std430, binding = kSetupBindingX) buffer XBuf { double xv[]; };
layout(std430, binding = kSetupBindingOut) writeonly buffer OutBuf { float out_t[]; };
layout(std430, binding = kSetupBindingState) readonly buffer StateBuf { DiffusionState state; };

layout(push_constant, std430) uniform Push { DiffusionPush pc; };
layout(constant_id = kDiffusionSpecOp) const uint kOp = 0u;

void main() {
  if (kOp == kSetupOpOutput && state.running != 0u && (pc.flags & kFlagAlways) == 0u) return;
  ivec3 n = ivec3(pc.nx, pc.ny, pc.nz);
  ivec3 c = ivec3(gl_GlobalInvocationID);
  if (!insideGrid(c, n)) return;
  uint i = cellIndex(c, n);
  if (kOp == kSetupOpInitX) {
    bool free_cell = ((mask_bits[i >> 5] >> (i & 31u)) & 1u) != 0u;
    xv[i] = free_cell ? 0.0 : double(values[i]);
  } else {
    out_t[i] = float(xv[i]);
  }
}
