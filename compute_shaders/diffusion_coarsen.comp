#version 450
#extension GL_GOOGLE_include_directive : require
// Builds the operator of multigrid level l + 1 of the diffusion solver from level l (level 0:
// the free mask), one invocation per coarse cell. The specification is
// engine/diffusion/src/hierarchy.cpp: a coarse cell is active when a child is; crossing
// couplings sum into its face couplings (times kDiffusionCouplingScale), children's Dirichlet
// leaks into its leak (times kDiffusionLeakFromFine from level 0, kDiffusionLeakCoarse above);
// diag = leak + the six couplings. All values are small dyadic rationals, exact in float, so
// they equal the CPU's bit for bit (1 / diag may differ in the last bit where the device's
// division is not correctly rounded).

#include "coab_shaders/diffusion.h"

layout(local_size_x = 64, local_size_y = 4, local_size_z = 1) in;

#include "coab_shaders/diffusion_common.glsl"

layout(std430, binding = kCoarsenBindingMask) readonly buffer Mask { uint mask_bits[]; };
layout(std430, binding = kCoarsenBindingCoefIn) readonly buffer CoefIn { vec4 coef_in[]; };
layout(std430, binding = kCoarsenBindingAuxIn) readonly buffer AuxIn { vec2 aux_in[]; };
layout(std430, binding = kCoarsenBindingCoefOut) writeonly buffer CoefOut { vec4 coef_out[]; };
layout(std430, binding = kCoarsenBindingAuxOut) writeonly buffer AuxOut { vec2 aux_out[]; };

// nx, ny, nz: level l's dims; cnx, cny, cnz: level l + 1's.
layout(push_constant, std430) uniform Push { DiffusionPush pc; };
layout(constant_id = kDiffusionSpecOp) const uint kOp = 0u;

const ivec3 kDirs[6] = ivec3[6](ivec3(1, 0, 0), ivec3(-1, 0, 0), ivec3(0, 1, 0), ivec3(0, -1, 0),
                                ivec3(0, 0, 1), ivec3(0, 0, -1));

bool isFree(uint i) {
  return ((mask_bits[i >> 5] >> (i & 31u)) & 1u) != 0u;
}

void main() {
  ivec3 n = ivec3(pc.nx, pc.ny, pc.nz);
  ivec3 cn = ivec3(pc.cnx, pc.cny, pc.cnz);
  ivec3 cc = ivec3(gl_GlobalInvocationID);
  if (!insideGrid(cc, cn)) return;
  bool from_fine = kOp == kCoarsenOpFromFine;
  bool any_active = false;
  precise float leak = 0.0;
  float face[6] = float[6](0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
  for (int k = 0; k < 8; ++k) {
    ivec3 f = 2 * cc + ivec3(k & 1, (k >> 1) & 1, (k >> 2) & 1);
    if (!all(lessThan(f, n))) continue;
    uint i = cellIndex(f, n);
    if (from_fine) {
      if (!isFree(i)) continue;
      any_active = true;
      for (int d = 0; d < 6; ++d) {
        ivec3 nb = f + kDirs[d];
        if (!insideGrid(nb, n)) continue;
        if (!isFree(cellIndex(nb, n))) {
          leak += 1.0;
        } else if (any(notEqual(nb >> 1, cc))) {
          face[d] += 1.0;
        }
      }
    } else {
      if (aux_in[i].x == 0.0) continue;
      any_active = true;
      leak += aux_in[i].y;
      // Couplings in the order of kDirs: +x, -x, +y, -y, +z, -z (0 outside the grid).
      float w[6];
      w[0] = coef_in[i].y;
      w[1] = f.x > 0 ? coef_in[cellIndex(f - ivec3(1, 0, 0), n)].y : 0.0;
      w[2] = coef_in[i].z;
      w[3] = f.y > 0 ? coef_in[cellIndex(f - ivec3(0, 1, 0), n)].z : 0.0;
      w[4] = coef_in[i].w;
      w[5] = f.z > 0 ? coef_in[cellIndex(f - ivec3(0, 0, 1), n)].w : 0.0;
      for (int d = 0; d < 6; ++d) {
        if (w[d] == 0.0) continue;
        ivec3 nb = f + kDirs[d];
        if (any(notEqual(nb >> 1, cc))) face[d] += w[d];
      }
    }
  }
  uint o = cellIndex(cc, cn);
  if (!any_active) {
    coef_out[o] = vec4(0.0);
    aux_out[o] = vec2(0.0);
    return;
  }
  precise float scaled_leak = (from_fine ? kDiffusionLeakFromFine : kDiffusionLeakCoarse) * leak;
  precise float sum = 0.0;
  for (int d = 0; d < 6; ++d) sum += kDiffusionCouplingScale * face[d];
  precise float diag = scaled_leak + sum;
  float inv = diag > 0.0 ? 1.0 / diag : 0.0;
  coef_out[o] = vec4(inv, kDiffusionCouplingScale * face[0], kDiffusionCouplingScale * face[2],
                     kDiffusionCouplingScale * face[4]);
  aux_out[o] = vec2(diag, scaled_leak);
}
