#version 450
#extension GL_GOOGLE_include_directive : require
// Pass 1 of the mesh bounds-and-area reduction: each workgroup folds up to W * K triangles of one
// chunk into a MeshReducePartial (bounds of the triangles' corners, sum of their areas). The
// specification is the CPU twin reduceMeshBoundsAreaCpu in engine/gpu/src/mesh_reduce.cpp; the
// interface (bindings, push constants, records) is coab_shaders/mesh_reduce.h.
//
// Area of one triangle, for any finite float corners: the edge vectors u = b - a, v = c - a
// (computed from halved corners when a difference overflows), scaled by an exact power of two so
// that their largest component is in [0.5, 1), give 0.5 |u x v| in float32, and the scale goes into
// the exponent of the (mantissa, exponent) pair. A triangle whose scaled area is below 2^-60
// counts as zero: float32 rounding of u x v is already about 2^-24 of the scaled edges, so such
// an area is rounding noise, and skipping it keeps every intermediate out of the denormal range
// that devices may flush.

#include "coab_shaders/mesh_reduce.h"

layout(local_size_x_id = kMeshReduceSpecWorkgroupSize) in;

#include "coab_shaders/mesh_reduce_common.glsl"

// Position pages: float bits (read as uint so no load or compare can flush or canonicalize them).
layout(std430, binding = kMeshReduceBindingPositions0 + 0u) readonly buffer Positions0 { uint pos0[]; };
layout(std430, binding = kMeshReduceBindingPositions0 + 1u) readonly buffer Positions1 { uint pos1[]; };
layout(std430, binding = kMeshReduceBindingPositions0 + 2u) readonly buffer Positions2 { uint pos2[]; };
layout(std430, binding = kMeshReduceBindingPositions0 + 3u) readonly buffer Positions3 { uint pos3[]; };
layout(std430, binding = kMeshReduceBindingTriangles) readonly buffer Triangles { uint tri[]; };
layout(std430, binding = kMeshReduceBindingPartials) writeonly buffer Partials {
  MeshReducePartial partials[];
};
layout(std430, binding = kMeshReduceBindingStatus) buffer Status { MeshReduceStatus status; };

layout(push_constant, std430) uniform Push { MeshReducePush pc; };

uvec3 fetchBits(uint v) {
  uint page = v / pc.vertices_per_page;
  uint i = (v - page * pc.vertices_per_page) * 3u;
  if (page == 0u) return uvec3(pos0[i], pos0[i + 1u], pos0[i + 2u]);
  if (page == 1u) return uvec3(pos1[i], pos1[i + 1u], pos1[i + 2u]);
  if (page == 2u) return uvec3(pos2[i], pos2[i + 1u], pos2[i + 2u]);
  return uvec3(pos3[i], pos3[i + 1u], pos3[i + 2u]);
}

bool allFinite(uvec3 bits) {
  uvec3 exponent = (bits >> 23) & 0xFFu;
  return all(notEqual(exponent, uvec3(0xFFu)));
}

float maxComponent(vec3 x) {
  return max(x.x, max(x.y, x.z));
}

// Area of triangle (a, b, c) as (m, e): m * 2^e, m in [0.5, 1) or 0.
void triangleArea(vec3 a, vec3 b, vec3 c, out float m, out int e) {
  precise vec3 u = b - a;
  precise vec3 v = c - a;
  int extra = 0;
  if (!allFinite(floatBitsToUint(u)) || !allFinite(floatBitsToUint(v))) {
    // |b - a| can exceed the float range only when |corners| > 2^126, where halving is exact.
    u = b * 0.5 - a * 0.5;
    v = c * 0.5 - a * 0.5;
    extra = 2;  // the area of the halved triangle is a quarter
  }
  float largest = max(maxComponent(abs(u)), maxComponent(abs(v)));
  uint biased = (floatBitsToUint(largest) >> 23) & 0xFFu;
  m = 0.0;
  e = 0;
  if (biased == 0u) return;  // corners coincide (or differ by denormals only)
  int k = int(biased) - 126;  // largest * 2^-k is in [0.5, 1); k in [-125, 128]
  int k1 = k >> 1;
  float s1 = pow2(-k1), s2 = pow2(k1 - k);  // two steps keep each factor a normal float
  precise vec3 us = (u * s1) * s2;
  precise vec3 vs = (v * s1) * s2;
  precise vec3 w = cross(us, vs);
  precise float scaled = 0.5 * sqrt(dot(w, w));  // < 1.5
  uint bits = floatBitsToUint(scaled);
  uint scaled_biased = (bits >> 23) & 0xFFu;
  if (scaled_biased < uint(127 - 60)) return;  // below 2^-60: rounding noise, counts as zero
  m = uintBitsToFloat((bits & 0x007FFFFFu) | (126u << 23));
  e = int(scaled_biased) - 126 + 2 * k + extra;
}

// The partial of one triangle (chunk-relative index t), or the empty partial (after recording
// the triangle in the status) when it has an index out of range or a non-finite corner.
MeshReducePartial trianglePartial(uint t) {
  MeshReducePartial p = emptyPartial();
  uvec3 idx = uvec3(tri[3u * t], tri[3u * t + 1u], tri[3u * t + 2u]);
  if (any(greaterThanEqual(idx, uvec3(pc.vertex_count)))) {
    atomicMin(status.first_invalid_triangle, pc.triangle_base + t);
    return p;
  }
  uvec3 a = fetchBits(idx.x), b = fetchBits(idx.y), c = fetchBits(idx.z);
  if (!allFinite(a) || !allFinite(b) || !allFinite(c)) {
    atomicMin(status.first_invalid_triangle, pc.triangle_base + t);
    return p;
  }
  uvec3 ka = uvec3(orderedKey(a.x), orderedKey(a.y), orderedKey(a.z));
  uvec3 kb = uvec3(orderedKey(b.x), orderedKey(b.y), orderedKey(b.z));
  uvec3 kc = uvec3(orderedKey(c.x), orderedKey(c.y), orderedKey(c.z));
  p.min_key = min(ka, min(kb, kc));
  p.max_key = max(ka, max(kb, kc));
  triangleArea(uintBitsToFloat(a), uintBitsToFloat(b), uintBitsToFloat(c), p.area_mantissa,
               p.area_exponent);
  return p;
}

void main() {
  uint w = gl_WorkGroupSize.x;
  uint group = pc.group_offset + gl_WorkGroupID.x;
  uint first = group * w * pc.items_per_invocation + gl_LocalInvocationID.x;
  MeshReducePartial acc = emptyPartial();
  for (uint k = 0u; k < pc.items_per_invocation; ++k) {
    uint t = first + k * w;
    if (t >= pc.triangle_count) break;
    foldPartial(acc, trianglePartial(t));
  }
  MeshReducePartial total = workgroupFold(acc);
  if (gl_LocalInvocationID.x == 0u) partials[pc.output_offset + group] = total;
}
