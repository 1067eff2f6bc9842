#version 450
#extension GL_GOOGLE_include_directive : require
// Level-0 kernels of the multigrid diffusion solver that also sum a dot product: the residual of
// the double iterate (r = b - A x and r . r), the last post-smoothing color pass with r . z, and
// p . A p. Each invocation takes a pair of cells along x; each workgroup writes one partial
// (fixed shared-memory tree) that diffusion_reduce.comp sums. The specification is
// fineResidual, fineColor + fineDotRZ and fineDotPAp in engine/diffusion/src/smoother.cpp;
// formulas and orders are in coab_shaders/diffusion.h.

#include "coab_shaders/diffusion.h"

layout(local_size_x = 64, local_size_y = 4, local_size_z = 1) in;

#define DIFFUSION_WORKGROUP_SUM
#include "coab_shaders/diffusion_common.glsl"

layout(std430, binding = kFineBindingMask) readonly buffer Mask { uint mask_bits[]; };
layout(std430, binding = kFineBindingX) readonly buffer XBuf { double xv[]; };
layout(std430, binding = kFineBindingR) buffer RBuf { float rv[]; };
layout(std430, binding = kFineBindingZ) buffer ZBuf { float zv[]; };
layout(std430, binding = kFineBindingP) readonly buffer PBuf { float pv[]; };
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

double residualAt(ivec3 c, uint i, ivec3 n) {
  Neighbours nb = neighboursOf(c, i, n);
  double v[6];
  for (int k = 0; k < 6; ++k) {
    double t = xv[nb.index[k]];
    v[k] = nb.inside[k] ? t : 0.0;
  }
  precise double s = v[0] + v[1] + v[2] + v[3] + v[4] + v[5];
  precise double res = s - double(degreeAt(c, n)) * xv[i];
  return isFree(i) ? res : 0.0;
}

double pApAt(ivec3 c, uint i, ivec3 n) {
  Neighbours nb = neighboursOf(c, i, n);
  float v[6];
  for (int k = 0; k < 6; ++k) {
    float t = pv[nb.index[k]];
    v[k] = nb.inside[k] ? t : 0.0;
  }
  precise float s = v[0] + v[1] + v[2] + v[3] + v[4] + v[5];
  precise float ap = float(degreeAt(c, n)) * pv[i] - s;
  return isFree(i) ? double(pv[i]) * double(ap) : 0.0;
}

void main() {
  if (state.running == 0u && (pc.flags & kFlagAlways) == 0u) return;  // uniform: one state
  ivec3 n = ivec3(pc.nx, pc.ny, pc.nz);
  ivec3 g = ivec3(gl_GlobalInvocationID);
  bool row_inside = g.y < n.y && g.z < n.z;
  double part = 0.0;
  if (kOp == kFineDotOpColorRZ) {
    // The pair's cell of this color first (it reads only the other color), then r . z of both.
    ivec3 c = ivec3(2 * g.x + ((g.y + g.z + int(pc.color)) & 1), g.y, g.z);
    if (row_inside && c.x < n.x) {
      uint i = cellIndex(c, n);
      if (isFree(i)) {
        precise float t = (rv[i] + zNeighbours(neighboursOf(c, i, n))) * kInvDegree[degreeAt(c, n)];
        zv[i] = t;
      }
    }
  }
  for (int k = 0; k < 2; ++k) {
    ivec3 c = ivec3(2 * g.x + k, g.y, g.z);
    if (!row_inside || c.x >= n.x) continue;
    uint i = cellIndex(c, n);
    if (kOp == kFineDotOpResidual) {
      double res = residualAt(c, i, n);
      rv[i] = float(res);
      part += res * res;
    } else if (kOp == kFineDotOpColorRZ) {
      part += double(rv[i]) * double(zv[i]);
    } else {
      part += pApAt(c, i, n);
    }
  }
  double total = workgroupSumD(part);
  if (gl_LocalInvocationIndex == 0u) partials[groupLinearIndex()] = total;
}
