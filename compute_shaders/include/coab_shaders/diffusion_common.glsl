// GLSL helpers of the diffusion kernels (see coab_shaders/diffusion.h for the formulas): cell
// indexing, the level-0 diagonal, the prolongation weights, and the fixed-order workgroup sum of
// doubles. A kernel that calls workgroupSumD declares `#define DIFFUSION_WORKGROUP_SUM` before
// including this file (the shared array then exists), and runs with kDiffusionGroupSize
// invocations.
#ifndef COAB_SHADERS_DIFFUSION_COMMON_GLSL
#define COAB_SHADERS_DIFFUSION_COMMON_GLSL

#include "coab_shaders/diffusion.h"

// 1 / d for d in-grid neighbours (engine/diffusion/src/cpu_levels.h kInvDegree).
const float kInvDegree[7] = float[7](0.0, 1.0, 0.5, 1.0 / 3.0, 0.25, 0.2, 1.0 / 6.0);

uint cellIndex(ivec3 c, ivec3 n) {
  return uint(c.x) + uint(n.x) * (uint(c.y) + uint(n.y) * uint(c.z));
}

bool insideGrid(ivec3 c, ivec3 n) {
  return all(greaterThanEqual(c, ivec3(0))) && all(lessThan(c, n));
}

// In-grid face neighbours of cell c: the level-0 diagonal.
int degreeAt(ivec3 c, ivec3 n) {
  return 6 - int(c.x == 0) - int(c.x == n.x - 1) - int(c.y == 0) - int(c.y == n.y - 1) -
         int(c.z == 0) - int(c.z == n.z - 1);
}

// Which of the six face neighbours (-x, +x, -y, +y, -z, +z) of cell c exist, and their indices
// (the cell's own index where they do not: loads stay in bounds, and their value is replaced by
// 0 with a select, not a branch).
struct Neighbours {
  uint index[6];
  bool inside[6];
};

Neighbours neighboursOf(ivec3 c, uint i, ivec3 n) {
  uint sy = uint(n.x), sz = uint(n.x) * uint(n.y);
  Neighbours nb;
  nb.inside[0] = c.x > 0;
  nb.inside[1] = c.x < n.x - 1;
  nb.inside[2] = c.y > 0;
  nb.inside[3] = c.y < n.y - 1;
  nb.inside[4] = c.z > 0;
  nb.inside[5] = c.z < n.z - 1;
  nb.index[0] = nb.inside[0] ? i - 1u : i;
  nb.index[1] = nb.inside[1] ? i + 1u : i;
  nb.index[2] = nb.inside[2] ? i - sy : i;
  nb.index[3] = nb.inside[3] ? i + sy : i;
  nb.index[4] = nb.inside[4] ? i - sz : i;
  nb.index[5] = nb.inside[5] ? i + sz : i;
  return nb;
}

// Per axis: the coarse cell a fine index lies in and its other trilinear neighbour (clamped).
ivec3 coarseNear(ivec3 f) {
  return f >> 1;
}
ivec3 coarseFar(ivec3 f, ivec3 cn) {
  return clamp((f >> 1) + (f & 1) * 2 - 1, ivec3(0), cn - 1);
}

// Restriction weight of fine index f into coarse index c on one axis of cn coarse cells.
float restrictWeight(int f, int c, int cn) {
  int c0 = f >> 1;
  int c1 = clamp(c0 + (f & 1) * 2 - 1, 0, cn - 1);
  return (c0 == c ? 0.75 : 0.0) + (c1 == c ? 0.25 : 0.0);
}

#ifdef DIFFUSION_WORKGROUP_SUM
shared double s_sum[kDiffusionGroupSize];

// Sum over the workgroup in a fixed order: after one barrier, invocation 0 adds the values in
// invocation order (one barrier instead of a tree's eight: lavapipe pays per barrier). Every
// invocation must call it; the result is valid in invocation 0.
double workgroupSumD(double v) {
  uint lid = gl_LocalInvocationIndex;
  s_sum[lid] = v;
  barrier();
  precise double total = 0.0;
  if (lid == 0u) {
    for (uint k = 0u; k < kDiffusionGroupSize; ++k) total += s_sum[k];
  }
  return total;
}

uint groupLinearIndex() {
  return gl_WorkGroupID.x + gl_NumWorkGroups.x * (gl_WorkGroupID.y + gl_NumWorkGroups.y * gl_WorkGroupID.z);
}
#endif

#endif  // COAB_SHADERS_DIFFUSION_COMMON_GLSL
