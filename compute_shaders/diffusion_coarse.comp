#version 450
#extension GL_GOOGLE_include_directive : require
// Kernels of the coarse multigrid levels (>= 1) of the diffusion solver, one op per dispatch:
// red-black Gauss-Seidel passes with the level's 7-point coefficients, the residual for the
// restriction, the prolongation from the next level, and the exact solve of the one-cell level.
// The specification is engine/diffusion/src/smoother.cpp and transfer.cpp (coarse* functions);
// formulas and orders are in coab_shaders/diffusion.h. One invocation per cell; for color passes
// one per pair of cells along x (the pair's cell of that color).

#include "coab_shaders/diffusion.h"

layout(local_size_x = 64, local_size_y = 4, local_size_z = 1) in;

#include "coab_shaders/diffusion_common.glsl"

// (inv_diag, wx, wy, wz): wx couples a cell to its +x neighbour; zero at inactive cells.
layout(std430, binding = kCoarseBindingCoef) readonly buffer Coef { vec4 coef[]; };
layout(std430, binding = kCoarseBindingAux) readonly buffer Aux { vec2 aux[]; };  // (diag, leak)
layout(std430, binding = kCoarseBindingE) buffer EBuf { float ev[]; };
layout(std430, binding = kCoarseBindingR) readonly buffer RBuf { float rv[]; };
layout(std430, binding = kCoarseBindingS) writeonly buffer SBuf { float sv[]; };
layout(std430, binding = kCoarseBindingNextE) readonly buffer NextE { float ne[]; };
layout(std430, binding = kCoarseBindingState) readonly buffer StateBuf { DiffusionState state; };

layout(push_constant, std430) uniform Push { DiffusionPush pc; };
layout(constant_id = kDiffusionSpecOp) const uint kOp = 0u;

ivec3 g_n;

// a = sum over the six faces of w * e (coab_shaders/diffusion.h); a coupling is stored at the
// lower cell of its face; faces out of the grid contribute 0 (selects, not branches).
float couplingSum(ivec3 c, uint i) {
  Neighbours nb = neighboursOf(c, i, g_n);
  vec4 own = coef[i];
  float w[6];
  w[0] = coef[nb.index[0]].y;
  w[1] = own.y;
  w[2] = coef[nb.index[2]].z;
  w[3] = own.z;
  w[4] = coef[nb.index[4]].w;
  w[5] = own.w;
  float t[6];
  for (int k = 0; k < 6; ++k) {
    float e = ev[nb.index[k]];
    precise float we = w[k] * e;
    t[k] = nb.inside[k] ? we : 0.0;
  }
  precise float a = t[0] + t[1] + t[2] + t[3] + t[4] + t[5];
  return a;
}

float neAt(int x, int y, int z, ivec3 cn) {
  return ne[cellIndex(ivec3(x, y, z), cn)];
}

float prolongRow(int x, ivec3 c0, ivec3 c1, ivec3 cn) {
  precise float v = 0.75 * (0.75 * neAt(x, c0.y, c0.z, cn) + 0.25 * neAt(x, c1.y, c0.z, cn)) +
                    0.25 * (0.75 * neAt(x, c0.y, c1.z, cn) + 0.25 * neAt(x, c1.y, c1.z, cn));
  return v;
}

void main() {
  if (state.running == 0u && (pc.flags & kFlagAlways) == 0u) return;
  g_n = ivec3(pc.nx, pc.ny, pc.nz);
  ivec3 c = ivec3(gl_GlobalInvocationID);
  if (kOp == kCoarseOpColor) c.x = 2 * c.x + ((c.y + c.z + int(pc.color)) & 1);
  if (!insideGrid(c, g_n)) return;  // no barriers below
  uint i = cellIndex(c, g_n);
  float inv = coef[i].x;

  if (kOp == kCoarseOpInitRed) {
    bool red = ((c.x + c.y + c.z) & 1) == 0;
    precise float t = rv[i] * inv;
    ev[i] = red ? t : 0.0;
  } else if (kOp == kCoarseOpColor) {
    precise float t = (rv[i] + couplingSum(c, i)) * inv;  // c has this pass's color
    ev[i] = t;
  } else if (kOp == kCoarseOpResidualS) {
    float diag = aux[i].x;
    precise float s = rv[i] - (diag * ev[i] - couplingSum(c, i));
    sv[i] = diag != 0.0 ? s : 0.0;
  } else if (kOp == kCoarseOpProlong) {
    if (inv != 0.0) {
      ivec3 cn = ivec3(pc.cnx, pc.cny, pc.cnz);
      ivec3 c0 = coarseNear(c);
      ivec3 c1 = coarseFar(c, cn);
      precise float add = 0.75 * prolongRow(c0.x, c0, c1, cn) + 0.25 * prolongRow(c1.x, c0, c1, cn);
      precise float e = ev[i] + add;
      ev[i] = e;
    }
  } else if (kOp == kCoarseOpExact) {
    precise float e = rv[i] * inv;
    ev[i] = e;
  }
}
