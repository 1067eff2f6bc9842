#version 450
#extension GL_GOOGLE_include_directive : require
// Level-0 kernels of the multigrid diffusion solver without reductions, one op per dispatch
// (push constant `op`): the PCG vector updates, the red-black Gauss-Seidel color passes, the
// residual for the restriction and the prolongation from level 1 (the ops that also sum a dot
// product are in diffusion_fine_dot.comp). The specification is engine/diffusion/src/
// smoother.cpp and transfer.cpp (fine* functions); formulas and orders are in
// coab_shaders/diffusion.h. One invocation per cell; for color passes one per pair of cells
// along x, updating the pair's cell of that color. No barriers: lavapipe runs such shaders
// without its coroutine machinery.

#include "coab_shaders/diffusion.h"

layout(local_size_x = 64, local_size_y = 4, local_size_z = 1) in;

#include "coab_shaders/diffusion_common.glsl"

layout(std430, binding = kFineBindingMask) readonly buffer Mask { uint mask_bits[]; };
layout(std430, binding = kFineBindingX) buffer XBuf { double xv[]; };
layout(std430, binding = kFineBindingR) readonly buffer RBuf { float rv[]; };
layout(std430, binding = kFineBindingZ) buffer ZBuf { float zv[]; };
layout(std430, binding = kFineBindingP) buffer PBuf { float pv[]; };
layout(std430, binding = kFineBindingS) writeonly buffer SBuf { float sv[]; };
layout(std430, binding = kFineBindingPartials) writeonly buffer Partials { double partials[]; };
layout(std430, binding = kFineBindingState) readonly buffer StateBuf { DiffusionState state; };
layout(std430, binding = kFineBindingCoarseE) readonly buffer CoarseE { float ce[]; };

layout(push_constant, std430) uniform Push { DiffusionPush pc; };
layout(constant_id = kDiffusionSpecOp) const uint kOp = 0u;

bool isFree(uint i) {
  return ((mask_bits[i >> 5] >> (i & 31u)) & 1u) != 0u;
}

float zNeighbours(Neighbours nb) {
  float v[6];
  for (int k = 0; k < 6; ++k) {
    float t = zv[nb.index[k]];
    v[k] = nb.inside[k] ? t : 0.0;
  }
  precise float n = v[0] + v[1] + v[2] + v[3] + v[4] + v[5];
  return n;
}

float eAt(int x, int y, int z, ivec3 cn) {
  return ce[cellIndex(ivec3(x, y, z), cn)];
}

// The y-z interpolated coarse correction v(X) (coab_shaders/diffusion.h).
float prolongRow(int x, ivec3 c0, ivec3 c1, ivec3 cn) {
  precise float v = 0.75 * (0.75 * eAt(x, c0.y, c0.z, cn) + 0.25 * eAt(x, c1.y, c0.z, cn)) +
                    0.25 * (0.75 * eAt(x, c0.y, c1.z, cn) + 0.25 * eAt(x, c1.y, c1.z, cn));
  return v;
}

void main() {
  if (state.running == 0u && (pc.flags & kFlagAlways) == 0u) return;
  ivec3 n = ivec3(pc.nx, pc.ny, pc.nz);
  ivec3 c = ivec3(gl_GlobalInvocationID);
  if (kOp == kFineOpColor) c.x = 2 * c.x + ((c.y + c.z + int(pc.color)) & 1);
  if (!insideGrid(c, n)) return;
  uint i = cellIndex(c, n);
  int d = degreeAt(c, n);

  if (kOp == kFineOpUpdateX) {
    precise double x = xv[i] + state.alpha * double(pv[i]);
    xv[i] = x;
  } else if (kOp == kFineOpInitRed) {
    bool red = ((c.x + c.y + c.z) & 1) == 0;
    precise float t = rv[i] * kInvDegree[d];
    zv[i] = (red && isFree(i)) ? t : 0.0;
  } else if (kOp == kFineOpColor) {
    if (isFree(i)) {
      precise float t = (rv[i] + zNeighbours(neighboursOf(c, i, n))) * kInvDegree[d];
      zv[i] = t;
    }
  } else if (kOp == kFineOpResidualS) {
    precise float s = rv[i] - (float(d) * zv[i] - zNeighbours(neighboursOf(c, i, n)));
    sv[i] = isFree(i) ? s : 0.0;
  } else if (kOp == kFineOpProlong) {
    if (isFree(i)) {
      ivec3 cn = ivec3(pc.cnx, pc.cny, pc.cnz);
      ivec3 c0 = coarseNear(c);
      ivec3 c1 = coarseFar(c, cn);
      precise float add =
          0.75 * prolongRow(c0.x, c0, c1, cn) + 0.25 * prolongRow(c1.x, c0, c1, cn);
      precise float z = zv[i] + add;
      zv[i] = z;
    }
  } else if (kOp == kFineOpUpdateP) {
    precise float p = zv[i] + float(state.beta) * pv[i];
    pv[i] = p;
  }
}
