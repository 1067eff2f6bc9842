#version 450
#extension GL_GOOGLE_include_directive : require
// Candidate scoring (paper eq. 2 and 3): one workgroup per candidate computes
//   alpha_sum = sum_i P_i (exp(-(d_i / R_i)^2) - e^-1) over the points with d_i <= R_i,
//   coverage  = (area of the samples inside some influence sphere) / (area of all samples),
//   score     = coverage^k * alpha_sum,
// in float32. The specification is engine/abstraction/src/scoring_cpu.cpp; the layout and the
// loop bounds are in coab_shaders/scoring.h; the host driver is engine/abstraction/src/
// scoring_gpu.cpp. Each invocation sums its share in a fixed order and a fixed tree adds the
// shares, so the results do not depend on scheduling.

#include "coab_shaders/scoring.h"

layout(local_size_x = kScoringGroupSize, local_size_y = 1, local_size_z = 1) in;

layout(std430, binding = kScoringBindingCandidates) readonly buffer Candidates {
  ScoringCandidate candidates[];
};
layout(std430, binding = kScoringBindingSamples) readonly buffer Samples { vec4 samples[]; };
layout(std430, binding = kScoringBindingChunks) readonly buffer Chunks { ScoringChunk chunks[]; };
layout(std430, binding = kScoringBindingPoints) readonly buffer Points { vec4 points[]; };
layout(std430, binding = kScoringBindingImpacts) readonly buffer Impacts { float impacts[]; };
layout(std430, binding = kScoringBindingCells) readonly buffer Cells { uint cells[]; };
layout(std430, binding = kScoringBindingLists) readonly buffer Lists { uint lists[]; };
layout(std430, binding = kScoringBindingSpheres) readonly buffer Spheres { vec4 spheres[]; };
layout(std430, binding = kScoringBindingResults) writeonly buffer Results { vec4 results[]; };

layout(push_constant, std430) uniform Push { ScoringPush pc; };

#include "coab_shaders/scoring_distance.glsl"

const float kInvE = 0.36787944117144233;

shared float s_alpha[kScoringGroupSize];
shared float s_area[kScoringGroupSize];
shared float s_covered[kScoringGroupSize];

// Is s inside some influence sphere? Decided by its coverage cell (see scoring.h).
bool covered(vec3 s) {
  vec3 g = floor((s - pc.grid_origin.xyz) / pc.grid_origin.w);
  if (any(lessThan(g, vec3(0.0))) || any(greaterThanEqual(g, vec3(pc.grid_x, pc.grid_y, pc.grid_z)))) {
    return false;
  }
  uvec3 gi = uvec3(g);
  uint cell = gi.x + pc.grid_x * (gi.y + pc.grid_y * gi.z);
  uint first = cells[2u * cell];
  uint count = cells[2u * cell + 1u];
  if (count == kScoringCellFull) return true;
  for (uint k = 0u; k < count; ++k) {
    vec4 sp = spheres[lists[first + k]];
    vec3 d = s - sp.xyz;
    if (dot(d, d) <= sp.w * sp.w) return true;
  }
  return false;
}

void main() {
  uint t = gl_LocalInvocationID.x;
  uint index = pc.candidate_offset + gl_WorkGroupID.x;
  ScoringCandidate c = candidates[index];
  float slack = c.origin.w;

  // Alpha sum over the chunks t, t + 64, ...: a chunk is skipped when its bound sphere misses
  // the candidate's box, or its centre is farther from the surface than its bound. (Compacting
  // the kept chunks' points through shared memory, to keep the lanes dense, costs more on
  // lavapipe than it saves: a barrier per step of the scan.)
  float alpha = 0.0;
  uint chunk_count = pc.chunk_count;
  for (uint k = t; k < chunk_count; k += kScoringGroupSize) {
    ScoringChunk ch = chunks[k];
    vec3 center = ch.center.xyz;
    float bound = ch.center.w + slack;
    vec3 outside = max(max(c.lo.xyz - center, center - c.hi.xyz), vec3(0.0));
    if (dot(outside, outside) > bound * bound) continue;
    if (scoringDistance2(c, center) > bound * bound) continue;
    for (uint j = ch.first; j < ch.first + ch.count; ++j) {
      vec4 p = points[j];
      float d2 = scoringDistance2(c, p.xyz);
      float r2 = p.w * p.w;
      if (d2 <= r2) alpha += impacts[j] * max(exp(-min(d2 / r2, 1.0)) - kInvE, 0.0);
    }
  }

  // Coverage over the samples t, t + 64, ...
  float area = 0.0, covered_area = 0.0;
  for (uint k = t; k < c.sample_count; k += kScoringGroupSize) {
    vec4 s = samples[c.sample_first + k];
    area += s.w;
    if (covered(s.xyz)) covered_area += s.w;
  }

  s_alpha[t] = alpha;
  s_area[t] = area;
  s_covered[t] = covered_area;
  barrier();
  for (uint stride = kScoringGroupSize / 2u; stride > 0u; stride >>= 1u) {
    if (t < stride) {
      s_alpha[t] += s_alpha[t + stride];
      s_area[t] += s_area[t + stride];
      s_covered[t] += s_covered[t + stride];
    }
    barrier();
  }
  if (t != 0u) return;
  float total = s_area[0];
  float coverage = total > 0.0 ? min(s_covered[0] / total, 1.0) : 0.0;
  float k = pc.area_exponent;
  float factor = k == 0.0 ? 1.0 : (coverage > 0.0 ? exp2(k * log2(coverage)) : 0.0);
  results[index] = vec4(factor * s_alpha[0], coverage, s_alpha[0], 0.0);
}
