// GLSL helpers of the mesh reduction kernels: the partial record's identity and fold, and the
// fixed-order workgroup tree. Included after the kernel declares
//   layout(local_size_x_id = kMeshReduceSpecWorkgroupSize) in;
// Everything here is deterministic: integer min/max, and float additions in a fixed order.
#ifndef COAB_SHADERS_MESH_REDUCE_COMMON_GLSL
#define COAB_SHADERS_MESH_REDUCE_COMMON_GLSL

#include "coab_shaders/mesh_reduce.h"

// Order-preserving key of a float's bits: for finite a, b, a < b (with -0 < +0) iff key(a) <
// key(b) as unsigned integers. Negative floats have their bits flipped, others the sign bit set.
uint orderedKey(uint bits) {
  return (bits & 0x80000000u) != 0u ? ~bits : (bits | 0x80000000u);
}

// 2^p as a float for p in [-126, 127], built from its exponent bits (exact).
float pow2(int p) {
  return uintBitsToFloat(uint(p + 127) << 23);
}

MeshReducePartial emptyPartial() {
  MeshReducePartial p;
  p.min_key = uvec3(0xFFFFFFFFu);
  p.max_key = uvec3(0u);
  p.area_mantissa = 0.0;
  p.area_exponent = 0;
  return p;
}

// (m, e) += (m2, e2) for areas m * 2^e with m in [0.5, 1) or 0. The smaller term is aligned to
// the larger one's exponent (an exact power-of-two scaling); a term more than 25 binades smaller
// is below half an ulp of the larger and is dropped, which is what float rounding would do.
void addArea(inout float m, inout int e, float m2, int e2) {
  if (m2 == 0.0) return;
  if (m == 0.0) {
    m = m2;
    e = e2;
    return;
  }
  float big = m, small = m2;
  int big_e = e, d = e2 - e;
  if (d > 0) {
    big = m2;
    small = m;
    big_e = e2;
    d = -d;
  }
  if (d < -25) {
    m = big;
    e = big_e;
    return;
  }
  precise float sum = big + small * pow2(d);  // in [0.5, 2)
  if (sum >= 1.0) {
    sum *= 0.5;
    big_e += 1;
  }
  m = sum;
  e = big_e;
}

// a := a folded with b (bounds: exact; area: one rounded float addition).
void foldPartial(inout MeshReducePartial a, MeshReducePartial b) {
  a.min_key = min(a.min_key, b.min_key);
  a.max_key = max(a.max_key, b.max_key);
  addArea(a.area_mantissa, a.area_exponent, b.area_mantissa, b.area_exponent);
}

shared MeshReducePartial s_partials[gl_WorkGroupSize.x];

// Tree over the workgroup in a fixed order: at each level invocation i < stride folds i + stride
// into i. Returns the workgroup's fold in invocation 0 (other invocations get garbage).
// Called by every invocation of the workgroup (it contains barriers).
MeshReducePartial workgroupFold(MeshReducePartial mine) {
  uint lid = gl_LocalInvocationID.x;
  s_partials[lid] = mine;
  barrier();
  for (uint stride = gl_WorkGroupSize.x / 2u; stride > 0u; stride >>= 1) {
    if (lid < stride) {
      MeshReducePartial acc = s_partials[lid];
      foldPartial(acc, s_partials[lid + stride]);
      s_partials[lid] = acc;
    }
    barrier();
  }
  return s_partials[0];
}

#endif  // COAB_SHADERS_MESH_REDUCE_COMMON_GLSL
