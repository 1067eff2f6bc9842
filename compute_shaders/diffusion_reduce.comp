#version 450
#extension GL_GOOGLE_include_directive : require
// Second pass of the diffusion solver's dot products, and the PCG scalar updates: one workgroup
// sums the per-workgroup partials in a fixed order (invocation t takes t, t + 256, ... in turn,
// then a fixed tree), and invocation 0 updates the solver state (coab_shaders/diffusion.h,
// kReduceOp*). The specification of the scalar updates is the iteration loop of
// CpuDiffusionSolver::solve (engine/diffusion/src/pcg_cpu.cpp). At most ceil(count / 256)
// loop iterations per invocation (count <= 32 * 32 * 256 partials: 1024).

#include "coab_shaders/diffusion.h"

layout(local_size_x = 256, local_size_y = 1, local_size_z = 1) in;

layout(std430, binding = kReduceBindingPartials) readonly buffer Partials { double partials[]; };
layout(std430, binding = kReduceBindingState) buffer StateBuf { DiffusionState state; };

layout(push_constant, std430) uniform Push { DiffusionReducePush pc; };

shared double s_sum[kDiffusionReduceSize];

void main() {
  if (state.running == 0u) return;  // uniform: one state
  uint t = gl_LocalInvocationIndex;
  precise double acc = 0.0;
  for (uint k = t; k < pc.count; k += kDiffusionReduceSize) acc += partials[k];
  s_sum[t] = acc;
  barrier();
  for (uint stride = kDiffusionReduceSize / 2u; stride > 0u; stride >>= 1) {
    if (t < stride) {
      precise double v = s_sum[t] + s_sum[t + stride];
      s_sum[t] = v;
    }
    barrier();
  }
  if (t != 0u) return;
  double total = s_sum[0];
  if (pc.op == kReduceOpBB) {
    state.bb = total;
    state.rr = total;
    if (!(total > 0.0)) {  // b = 0: x = 0 on the free cells is the solution
      state.running = 0u;
      state.converged = 1u;
    }
  } else if (pc.op == kReduceOpPAp) {
    state.pap = total;
    if (!(total > 0.0) || !(state.rz > 0.0)) {
      state.running = 0u;
      state.breakdown = 1u;
    } else {
      state.alpha = state.rz / total;
    }
  } else if (pc.op == kReduceOpRR) {
    state.rr = total;
    state.iterations += 1u;
    if (total <= state.tol2 * state.bb) {
      state.running = 0u;
      state.converged = 1u;
    } else if (state.iterations >= state.max_iterations) {
      state.running = 0u;
    }
  } else if (pc.op == kReduceOpRZ) {
    if (state.iterations > 0u) state.rz_old = state.rz;
    state.rz = total;
    state.beta = state.iterations == 0u ? 0.0 : total / state.rz_old;
  } else if (pc.op == kReduceOpSum) {
    state.rr = total;
  }
}
