#version 450
#extension GL_GOOGLE_include_directive : require
// Restriction of a residual to the next coarser level of the diffusion multigrid: each coarse
// cell gathers the fine residuals of its 4 x 4 x 4 neighbourhood with the transposed trilinear
// weights (coab_shaders/diffusion.h). The specification is restrictRow in
// engine/diffusion/src/transfer.cpp, which scatters the same products row by row (so the order
// of the additions, and at most the last bits, differ). One invocation per coarse cell.

#include "coab_shaders/diffusion.h"

layout(local_size_x = 64, local_size_y = 4, local_size_z = 1) in;

#include "coab_shaders/diffusion_common.glsl"

layout(std430, binding = kRestrictBindingS) readonly buffer SBuf { float sv[]; };
layout(std430, binding = kRestrictBindingR) writeonly buffer RBuf { float rv[]; };
layout(std430, binding = kRestrictBindingState) readonly buffer StateBuf { DiffusionState state; };

// nx, ny, nz: the fine level's dims; cnx, cny, cnz: the coarse level's.
layout(push_constant, std430) uniform Push { DiffusionPush pc; };

void main() {
  if (state.running == 0u && (pc.flags & kFlagAlways) == 0u) return;
  ivec3 n = ivec3(pc.nx, pc.ny, pc.nz);
  ivec3 cn = ivec3(pc.cnx, pc.cny, pc.cnz);
  ivec3 c = ivec3(gl_GlobalInvocationID);
  if (!insideGrid(c, cn)) return;
  precise float sum = 0.0;
  for (int dz = -1; dz <= 2; ++dz) {
    int fz = 2 * c.z + dz;
    if (fz < 0 || fz >= n.z) continue;
    float wz = restrictWeight(fz, c.z, cn.z);
    precise float plane = 0.0;
    for (int dy = -1; dy <= 2; ++dy) {
      int fy = 2 * c.y + dy;
      if (fy < 0 || fy >= n.y) continue;
      float wy = restrictWeight(fy, c.y, cn.y);
      precise float row = 0.0;
      for (int dx = -1; dx <= 2; ++dx) {
        int fx = 2 * c.x + dx;
        if (fx < 0 || fx >= n.x) continue;
        row += restrictWeight(fx, c.x, cn.x) * sv[cellIndex(ivec3(fx, fy, fz), n)];
      }
      plane += wy * row;
    }
    sum += wz * plane;
  }
  rv[cellIndex(c, cn)] = sum;
}
