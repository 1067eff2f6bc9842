#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
// The ray marcher, two kernels by spec constant (coab_shaders/raymarch.h): the walk (one
// invocation per pixel of a band: the primary ray's BVH walk to its first candidate, listing the
// pixels not done) and the march (one invocation per list entry, each subgroup advancing its
// pixels by at most push.loop_budget loop passes and saving their state). Its specification is the
// CPU twin, marchPixel in engine/render/src/render_scene.cpp, whose phases and arithmetic it
// follows in float32 (the order of the phases' steps within a pass differs, not their results;
// affine faces are evaluated in folded form, raymarch.h). Host driver:
// engine/render/src/gpu_raymarch.cpp.

#include "coab_shaders/raymarch.h"

// Workgroups of 64 invocations (raymarch.h: the walk and the march). In the walk, each run of 8
// consecutive invocations (one SIMD vector on lavapipe) takes a 4 x 2 block of pixels, more
// compact than a row of 8, so its rays stay together longer; the list keeps that order.
layout(local_size_x = kRaymarchGroupSize * kRaymarchGroupSize) in;

layout(std430, binding = kRaymarchBindingElements) readonly buffer ImplicitElements {
  ImplicitElement implicit_elements[];
};
layout(std430, binding = kRaymarchBindingInstances) readonly buffer Instances {
  RaymarchInstance instances[];
};
layout(std430, binding = kRaymarchBindingNodes) readonly buffer Nodes { RaymarchNode nodes[]; };
layout(std430, binding = kRaymarchBindingStates) buffer States { RaymarchState states[]; };
layout(std430, binding = kRaymarchBindingCounters) buffer Counters { uint counters[]; };
layout(std430, binding = kRaymarchBindingAffine) readonly buffer AffineElements {
  RaymarchAffineElement affine_elements[];
};
layout(std430, binding = kRaymarchBindingList) buffer PixelList { uint pixel_list[]; };
layout(std430, binding = kRaymarchBindingResults) writeonly buffer Results {
  RaymarchResult results[];
};
layout(constant_id = kRaymarchSpecAffine) const uint kAffine = 0u;
layout(constant_id = kRaymarchSpecWalk) const uint kWalk = 0u;

layout(push_constant, std430) uniform Push { RaymarchPush pc; };

#include "coab_shaders/implicit_eval.glsl"

// The evaluation of implicit_eval.glsl (implicitEvaluateRange) with the same arithmetic, term for
// term, written for SIMD-on-CPU devices (lavapipe), which execute every branch of the code under
// a lane mask and every local-array or buffer access with a dynamic index as one load per lane:
// the subvolume is evaluated at one call site per half (the original's two call sites, one per
// half, both run there), the polynomial's monomials are picked by selects instead of local arrays
// indexed dynamically, and planar and lateral faces share one coefficient loop. Its loop passes
// are bounded by rmEvaluationCost in engine/render/src/gpu_raymarch.cpp (raymarch.h).
float rmPow(float p1, float p2, float p3, float p4, int i) {
  return i == 0 ? 1.0 : (i == 1 ? p1 : (i == 2 ? p2 : (i == 3 ? p3 : p4)));
}

float rmSubvolume(uint e, vec3 x, out vec3 grad) {
  vec3 o = implicit_elements[e].origin.xyz;
  vec3 ax = implicit_elements[e].axis_x.xyz;
  vec3 ay = implicit_elements[e].axis_y.xyz;
  vec3 az = implicit_elements[e].axis_z.xyz;
  vec3 w = x - o;
  vec3 p = vec3(dot(ax, w), dot(ay, w), dot(az, w));
  vec3 c = implicit_elements[e].clip_center.xyz;
  vec3 h = implicit_elements[e].clip_half.xyz;

  vec3 rel = p - c;
  vec3 d = abs(rel) - h;
  vec3 pos = max(d, vec3(0.0));
  bool outside = d.x > 0.0 || d.y > 0.0 || d.z > 0.0;
  int m = 0;
  if (d.y > d[m]) m = 1;
  if (d.z > d[m]) m = 2;
  float best = outside ? length(pos) : d[m];
  vec3 best_grad = vec3(0.0);
  if (outside) {
    best_grad = vec3(rel.x < 0.0 ? -pos.x : pos.x, rel.y < 0.0 ? -pos.y : pos.y,
                     rel.z < 0.0 ? -pos.z : pos.z) / best;
  } else {
    best_grad[m] = rel[m] < 0.0 ? -1.0 : 1.0;
  }

  vec3 lo = c - h;
  vec3 hi = c + h;
  vec3 q = min(max(p, lo), hi);
  vec3 mask = vec3(greaterThanEqual(p, lo)) * vec3(lessThanEqual(p, hi));
  float rho = sqrt(q.x * q.x + q.y * q.y);
  uint faces = min(implicit_elements[e].face_count, kImplicitMaxFaces);
  uint f = 0u;
  do {
    bool planar = implicit_elements[e].faces[f].kind == kImplicitFacePlanar;
    vec4 f_origin = implicit_elements[e].faces[f].origin;
    vec4 f_u = implicit_elements[e].faces[f].u;
    vec3 fv = implicit_elements[e].faces[f].v.xyz;
    vec3 fn = implicit_elements[e].faces[f].n.xyz;
    vec3 dd = q - f_origin.xyz;
    float inv_u = f_origin.w;
    float inv_v = f_u.w;
    vec3 fu = f_u.xyz;
    float s = dot(fu, dd) * inv_u;
    float t = planar ? dot(fv, dd) * inv_v : q.z * inv_v;
    float s2 = s * s, s3 = s2 * s, s4 = s3 * s;
    float t2 = t * t, t3 = t2 * t, t4 = t3 * t;
    uint count = min(implicit_elements[e].faces[f].coefficient_count, planar ? 15u : 5u);
    float value = 0.0;
    float ds = 0.0;
    float dt = 0.0;
    float pp = 1.0;
    float pp_1 = 0.0;
    uint k = 0u;
    do {
      if (k >= count) break;
      float cf = implicit_elements[e].faces[f].c[k >> 2u][k & 3u];
      // Planar: total degree n = floor of the triangular root, i = n - (k - n (n + 1) / 2).
      int n = k < 1u ? 0 : (k < 3u ? 1 : (k < 6u ? 2 : (k < 10u ? 3 : 4)));
      int jj = int(k) - n * (n + 1) / 2;
      int ii = n - jj;
      int i = planar ? ii : int(k);
      float psi = rmPow(s, s2, s3, s4, ii);
      float ptj = rmPow(t, t2, t3, t4, jj);
      float term = planar ? cf * psi * ptj : cf * pp;
      value += term;
      float dsi = i > 0 ? (planar ? cf * float(ii) * rmPow(s, s2, s3, s4, ii - 1) * ptj
                                  : cf * float(i) * pp_1)
                        : 0.0;
      if (planar) {
        if (ii > 0) ds += dsi;
        if (jj > 0) dt += cf * float(jj) * psi * rmPow(t, t2, t3, t4, jj - 1);
      } else {
        if (i > 0) dt += dsi;
      }
      pp_1 = pp;
      pp *= t;
      ++k;
    } while (k < count);
    float g;
    vec3 fg;
    if (planar) {
      g = dot(fn, dd) - value;
      fg = fn - (ds * inv_u) * fu - (dt * inv_v) * fv;
    } else {
      g = rho - value;
      fg = vec3(rho > 0.0 ? q.x / rho : 0.0, rho > 0.0 ? q.y / rho : 0.0, -dt * inv_v);
    }
    if (f < faces && g > best) {
      best = g;
      best_grad = fg * mask;
    }
    ++f;
  } while (f < faces);
  grad = ax * best_grad.x + ay * best_grad.y + az * best_grad.z;
  return best;
}

// rmSubvolume on an affine element (raymarch.h): the same clip box term and tie rule.
float rmSubvolumeAffine(uint e, vec3 x, out vec3 grad) {
  vec3 o = affine_elements[e].origin.xyz;
  vec3 ax = affine_elements[e].axis_x.xyz;
  vec3 ay = affine_elements[e].axis_y.xyz;
  vec3 az = affine_elements[e].axis_z.xyz;
  vec3 w = x - o;
  vec3 p = vec3(dot(ax, w), dot(ay, w), dot(az, w));
  vec3 c = affine_elements[e].clip_center.xyz;
  vec3 h = affine_elements[e].clip_half.xyz;

  vec3 rel = p - c;
  vec3 d = abs(rel) - h;
  vec3 pos = max(d, vec3(0.0));
  bool outside = d.x > 0.0 || d.y > 0.0 || d.z > 0.0;
  int m = 0;
  if (d.y > d[m]) m = 1;
  if (d.z > d[m]) m = 2;
  float best = outside ? length(pos) : d[m];
  vec3 best_grad = vec3(0.0);
  if (outside) {
    best_grad = vec3(rel.x < 0.0 ? -pos.x : pos.x, rel.y < 0.0 ? -pos.y : pos.y,
                     rel.z < 0.0 ? -pos.z : pos.z) / best;
  } else {
    best_grad[m] = rel[m] < 0.0 ? -1.0 : 1.0;
  }

  vec3 lo = c - h;
  vec3 hi = c + h;
  vec3 q = min(max(p, lo), hi);
  vec3 mask = vec3(greaterThanEqual(p, lo)) * vec3(lessThanEqual(p, hi));
  float rho = sqrt(q.x * q.x + q.y * q.y);
  vec3 radial = vec3(rho > 0.0 ? q.x / rho : 0.0, rho > 0.0 ? q.y / rho : 0.0, 0.0);
  uint lateral = affine_elements[e].lateral_mask;
  uint faces = min(affine_elements[e].face_count, kImplicitMaxFaces);
  // The loop keeps the winning face's index; its gradient is formed once after the loop (a
  // vector updated under the loop's lane mask came out zero on lavapipe at some points).
  uint best_face = kNoIndex;
  uint f = 0u;
  do {
    vec4 a = affine_elements[e].faces[f];
    bool is_lateral = ((lateral >> f) & 1u) != 0u;
    float g = dot(a.xyz, q) + a.w + (is_lateral ? rho : 0.0);
    if (f < faces && g > best) {
      best = g;
      best_face = f;
    }
    ++f;
  } while (f < faces);
  if (best_face != kNoIndex) {
    vec3 a = affine_elements[e].faces[best_face].xyz;
    best_grad = (((lateral >> best_face) & 1u) != 0u ? a + radial : a) * mask;
  }
  grad = ax * best_grad.x + ay * best_grad.y + az * best_grad.z;
  return best;
}

float rmEvaluateRange(uint base, uint count, vec3 x, out vec3 grad) {
  grad = vec3(0.0);
  if (count == 0u) return uintBitsToFloat(0x7F800000u);
  float F = 0.0;
  bool first = true;
  uint i = 0u;
  do {
    uint e = base + i;
    uint halves;
    vec4 mirror;
    float k;
    bool negative;
    if (kAffine != 0u) {
      halves = affine_elements[e].mirrored != 0u ? 2u : 1u;
      mirror = affine_elements[e].mirror;
      k = affine_elements[e].origin.w;
      negative = affine_elements[e].negative != 0u;
    } else {
      halves = implicit_elements[e].mirrored != 0u ? 2u : 1u;
      mirror = implicit_elements[e].mirror;
      k = implicit_elements[e].origin.w;
      negative = implicit_elements[e].negative != 0u;
    }
    uint half_index = 0u;
    do {
      vec3 n = mirror.xyz;
      vec3 px = half_index == 0u ? x : x - 2.0 * (dot(n, x) - mirror.w) * n;
      vec3 g;
      float v = kAffine != 0u ? rmSubvolumeAffine(e, px, g) : rmSubvolume(e, px, g);
      if (half_index != 0u) g = g - 2.0 * dot(n, g) * n;
      if (first) {
        F = v;
        grad = g;
        first = false;
      } else {
        float w;
        float sm = implicitSmoothMin(negative ? -F : F, v, k, w);
        F = negative ? -sm : sm;
        grad = negative ? w * grad - (1.0 - w) * g : w * grad + (1.0 - w) * g;
      }
      ++half_index;
    } while (half_index < halves);
    ++i;
  } while (i < count);
  return F;
}

#define kInf uintBitsToFloat(0x7F800000u)

bool rayBox(vec3 o, vec3 inv, vec3 bmin, vec3 bmax, float tmin, float tmax, out float t0,
            out float t1) {
  vec3 ta = (bmin - o) * inv;
  vec3 tb = (bmax - o) * inv;
  vec3 tn = min(ta, tb);
  vec3 tf = max(ta, tb);
  t0 = max(max(tn.x, tn.y), max(tn.z, tmin));
  t1 = min(min(tf.x, tf.y), min(tf.z, tmax));
  return t0 <= t1;
}

float safeInverse(float d) {
  float s = abs(d) < 1e-20 ? (d < 0.0 ? -1e-20 : 1e-20) : d;
  return 1.0 / s;
}

float boxDistance(vec3 q, vec3 bmin, vec3 bmax) {
  vec3 e = max(max(bmin - q, q - bmax), vec3(0.0));
  return length(e);
}

void startShadowOrLater(inout RaymarchState s, bool after_shadow) {
  s.node = 0u;
  s.slot = 0u;
  s.steps = 0u;
  if (!after_shadow && (pc.flags & kRaymarchFlagShadows) != 0u &&
      dot(s.normal_depth.xyz, pc.light.xyz) > 0.0) {
    s.phase = kRaymarchPhaseShadow;
    return;
  }
  if ((pc.flags & kRaymarchFlagAo) != 0u) {
    s.phase = kRaymarchPhaseAo;
    s.occlusion = 0.0;
    s.dmin = kInf;
    return;
  }
  s.phase = kRaymarchPhaseLight;
}

// Where a pixel goes once the walk of its primary ray is over with a hit (the twin's
// startRefinement): no evaluation, the march kept d at the hit.
void startRefinement(inout RaymarchState s) {
  s.steps = 0u;
  s.slot = 0u;
  s.t = s.best_t;
  if (s.best_dist > 0.0) {
    s.t_end = s.best_dist;
    s.phase = kRaymarchPhaseRefineAhead;
  } else if (s.best_prev < s.best_t) {
    s.t_prev = s.best_prev;
    s.t_end = s.best_t - s.best_prev;
    s.best_prev = s.best_dist;
    s.phase = kRaymarchPhaseRoot;
  } else {
    s.phase = kRaymarchPhaseNormal;
  }
}

// The regula falsi point of the bracket (the twin's rootPoint).
float rootPoint(RaymarchState s) {
  float denom = s.t_end - s.best_prev;
  float m = denom > 0.0 ? s.t_prev + (s.t - s.t_prev) * (s.t_end / denom) : 0.5 * (s.t_prev + s.t);
  return min(max(m, s.t_prev), s.t);
}

bool rmTraversalPhase(uint phase) {
  return phase == kRaymarchPhasePrimary || phase == kRaymarchPhaseShadow ||
         phase == kRaymarchPhaseAo;
}

// One step of a stackless BVH traversal (the twin's first branch of marchPixel): the primary ray
// over [0, best_t], the shadow ray from just above the hit, or the boxes within the AO sample's
// current distance.
// `primary_only`: the caller knows the phase is kRaymarchPhasePrimary (the walk), so the shadow
// and AO code folds away.
void rmTraverse(inout RaymarchState s, vec3 o, vec3 d, vec3 inv_d, float eps, vec3 inv_l,
                bool primary_only) {
  uint phase = primary_only ? kRaymarchPhasePrimary : s.phase;
  float ao_count = float(kRaymarchAoSamples);
  bool primary = phase == kRaymarchPhasePrimary;
  bool shadow = phase == kRaymarchPhaseShadow;
  vec3 hit_n = s.normal_depth.xyz;
  vec3 hit_p = o + s.normal_depth.w * d;
  vec3 so = hit_p + (10.0 * eps) * hit_n;
  float ao_h = 0.0;
  vec3 q = vec3(0.0);
  if (phase == kRaymarchPhaseAo) {
    ao_h = instances[s.instance].scales.z * (float(s.steps) + 1.0) / ao_count;
    if (!(s.dmin <= ao_h)) s.dmin = ao_h;
    q = hit_p + ao_h * hit_n;
  }
  if (s.node >= pc.node_count) {
    if (primary) {
      if (s.instance == kNoIndex) {
        s.phase = kRaymarchPhaseDone;
      } else {
        startRefinement(s);
      }
    } else if (shadow) {
      startShadowOrLater(s, true);
    } else {
      s.occlusion += clamp((ao_h - s.dmin) / ao_h, 0.0, 1.0);
      s.steps += 1u;
      s.node = 0u;
      s.slot = 0u;
      s.dmin = kInf;
      if (s.steps >= kRaymarchAoSamples) s.phase = kRaymarchPhaseLight;
    }
    return;
  }
  uint node_first = nodes[s.node].first;
  uint node_count = nodes[s.node].count;
  uint node_skip = nodes[s.node].skip;
  if (s.slot != 0u && s.slot - 1u >= node_count) {
    s.node = node_skip;
    s.slot = 0u;
    return;
  }
  // The node's box, or its instance's (stored after the nodes, raymarch.h).
  uint box = s.slot == 0u ? s.node : pc.node_count + node_first + s.slot - 1u;
  vec3 bmin = nodes[box].bounds_min.xyz;
  vec3 bmax = nodes[box].bounds_max.xyz;
  float t0 = 0.0;
  float t1 = 0.0;
  bool pass;
  if (primary) {
    pass = rayBox(o, inv_d, bmin, bmax, 0.0, s.best_t, t0, t1);
  } else if (shadow) {
    pass = rayBox(so, inv_l, bmin, bmax, 0.0, kInf, t0, t1);
  } else {
    pass = boxDistance(q, bmin, bmax) < s.dmin;
  }
  if (s.slot == 0u) {
    if (!pass) {
      s.node = node_skip;
    } else if (node_count == 0u) {
      s.node += 1u;
    } else {
      s.slot = 1u;
    }
    return;
  }
  uint candidate = node_first + s.slot - 1u;
  s.slot += 1u;
  if (pass) {
    s.current = candidate;
    s.t = t0;
    s.t_end = t1;
    s.t_prev = t0;
    if (primary || shadow) s.steps = 0u;
    s.phase = primary ? kRaymarchPhasePrimaryMarch
                      : (shadow ? kRaymarchPhaseShadowMarch : kRaymarchPhaseAoEval);
  }
}

// The crossing found at t with the world gradient n there: the outward normal for shadows, AO and
// light (rmLight turns the output to the camera), then the next phase.
void rmCrossing(inout RaymarchState s, vec3 n, vec3 d, float t) {
  float len = length(n);
  s.normal_depth = vec4(len > 0.0 ? n / len : -d, t);
  startShadowOrLater(s, false);
}

// The lighting formula (phase kRaymarchPhaseLight).
void rmLight(inout RaymarchState s, vec3 l, vec3 d) {
  float ao_count = float(kRaymarchAoSamples);
  vec3 n = s.normal_depth.xyz;
  float ao = (pc.flags & kRaymarchFlagAo) != 0u ? 1.0 - s.occlusion / ao_count : 1.0;
  float hemisphere = 0.5 * (1.0 + dot(n, pc.sky_up.xyz));
  float ambient = pc.ground_ambient + (pc.sky_up.w - pc.ground_ambient) * hemisphere;
  float key = pc.light.w * max(0.0, dot(n, l)) * s.shadow;
  s.light = clamp(key + ao * ambient, 0.0, 1.0);
  if (dot(n, d) > 0.0) s.normal_depth.xyz = -n;  // the output normal faces the camera
  s.instance = instances[s.instance].index;
  s.phase = kRaymarchPhaseDone;
}

void main() {
  uint width = uint(pc.right.w);
  uint x;
  uint row;
  uint entry = 0u;
  if (kWalk != 0u) {
    uint local = gl_LocalInvocationIndex;
    uint block = local >> 3u;
    uint lane = local & 7u;
    x = gl_WorkGroupID.x * kRaymarchGroupSize + (block & 1u) * 4u + (lane & 3u);
    row = gl_WorkGroupID.y * kRaymarchGroupSize + (block >> 1u) * 2u + (lane >> 2u);
    if (x >= width || row >= pc.band_rows) return;
  } else {
    entry = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) *
                     (kRaymarchGroupSize * kRaymarchGroupSize) +
                 gl_LocalInvocationIndex;
    if (entry >= counters[kRaymarchListCount]) return;
    uint pixel = pixel_list[entry];
    if (pixel == kNoIndex) return;
    x = pixel % width;
    row = pixel / width;
  }
  uint y = pc.row_offset + row;
  uint index = row * width + x;

  RaymarchState s;
  if (kWalk != 0u) {
    s.normal_depth = vec4(0.0, 0.0, 0.0, kInf);
    s.light = 0.0;
    s.instance = kNoIndex;
    s.phase = kRaymarchPhasePrimary;
    s.node = 0u;
    s.slot = 0u;
    s.current = kNoIndex;
    s.steps = 0u;
    s.best_dist = 0.0;
    s.t = 0.0;
    s.t_end = 0.0;
    s.t_prev = 0.0;
    s.best_t = kInf;
    s.best_prev = 0.0;
    s.shadow = 1.0;
    s.occlusion = 0.0;
    s.dmin = 0.0;
  } else {
    s = states[index];
    if (s.phase == kRaymarchPhaseDone) return;
  }

  float width_f = pc.right.w;
  float height_f = pc.up.w;
  float sx = 2.0 * (float(x) + 0.5) / width_f - 1.0;
  float sy = 1.0 - 2.0 * (float(y) + 0.5) / height_f;
  vec3 o = pc.eye.xyz;
  vec3 dv = pc.forward.xyz + sx * pc.right.xyz + sy * pc.up.xyz;
  vec3 d = dv / length(dv);
  vec3 inv_d = vec3(safeInverse(d.x), safeInverse(d.y), safeInverse(d.z));
  float eps = pc.eye.w;
  vec3 l = pc.light.xyz;
  vec3 inv_l = vec3(safeInverse(l.x), safeInverse(l.y), safeInverse(l.z));
  float ao_count = float(kRaymarchAoSamples);
  uint budget = min(pc.loop_budget, kRaymarchMaxLoopBudget);

  if (kWalk != 0u) {
    // The walk: the primary ray's BVH traversal up to its first candidate (or the miss), in one
    // loop whose passes stay within the budget; every pixel not done joins the list.
    uint cap = budget > kRaymarchStepOverhead ? budget - kRaymarchStepOverhead : 0u;
    for (uint k = 0u; k < cap; ++k) {
      if (!rmTraversalPhase(s.phase)) break;
      rmTraverse(s, o, d, inv_d, eps, inv_l, true);
    }
    // A pixel done here missed every box: the host knows its outputs. The others join the list,
    // each subgroup's in one run of gl_SubgroupSize entries of its own (the rest stay kNoIndex):
    // a subgroup of the march then holds the same pixels whatever order the subgroups of the walk
    // ran in, so the march's splits, and with them its results, are deterministic.
    bool listed = s.phase != kRaymarchPhaseDone;
    if (listed) states[index] = s;
    uvec4 ballot = subgroupBallot(listed);
    uint first_entry = 0u;
    if (subgroupElect() && subgroupBallotBitCount(ballot) > 0u) {
      first_entry = atomicAdd(counters[kRaymarchListCount], gl_SubgroupSize);
    }
    first_entry = subgroupMax(first_entry);
    if (listed) pixel_list[first_entry + subgroupBallotExclusiveBitCount(ballot)] = index;
    return;
  }

  // Loop passes the whole subgroup (one SIMD vector on lavapipe, where the iteration limit counts
  // the vector's loop back-edges) has spent: every lane computes the same value from subgroup
  // operations over the lanes still in the loop, so all of them stop together. Each pass of the
  // main loop walks the BVH in an inner loop (cheap passes: no evaluation code) until the lane
  // reaches a phase that evaluates, then takes one evaluation step, so lanes that traverse and
  // lanes that evaluate share the costly evaluation passes.
  uint used = 0u;
  bool progressed = false;
  // The guard bounds the loop by the budget even if the accounting were wrong.
  for (uint guard = 0u; guard < kRaymarchMaxLoopBudget; ++guard) {
    if (s.phase == kRaymarchPhaseDone) break;
    uint reserve = used + 2u * kRaymarchStepOverhead;
    uint cap = reserve < budget ? budget - reserve : 0u;
    if (cap == 0u) break;
    uint walked = 0u;
    for (uint k = 0u; k < cap; ++k) {
      if (!rmTraversalPhase(s.phase)) break;
      rmTraverse(s, o, d, inv_d, eps, inv_l, false);
      walked += 1u;
    }
    // The inner loop ran the longest walk plus its exit pass.
    uint walk_passes = subgroupMax(walked) + 1u;
    used += walk_passes;
    if (walk_passes > 1u) progressed = true;
    uint phase = s.phase;
    bool evaluates = !rmTraversalPhase(phase) && phase != kRaymarchPhaseLight &&
                     phase != kRaymarchPhaseDone;
    uint which = (phase == kRaymarchPhasePrimaryMarch || phase == kRaymarchPhaseShadowMarch ||
                  phase == kRaymarchPhaseAoEval)
                     ? s.current
                     : s.instance;
    uint cost = evaluates ? instances[which].cost : 0u;
    uint geometry = evaluates ? instances[which].element_offset : kNoIndex;
    // Lanes evaluating one geometry run its loops in lockstep (cost passes for all); different
    // geometries at most add up.
    uint geometry_min = subgroupMin(geometry);
    uint geometry_max = subgroupMax(evaluates ? geometry : 0u);
    uint step = kRaymarchStepOverhead +
                (geometry_min == geometry_max || geometry_min == kNoIndex ? subgroupMax(cost)
                                                                          : subgroupAdd(cost));
    bool wait = false;
    if (used + step > budget) {
      if (progressed) break;
      // No progress yet in this dispatch: only the lanes of the lowest geometry evaluate now (the
      // host checked that one evaluation fits), the others wait for the next pass.
      wait = evaluates && geometry != geometry_min;
      step = kRaymarchStepOverhead + subgroupMax(wait ? 0u : cost);
    }
    used += step;
    if (step > kRaymarchStepOverhead) progressed = true;
    if (evaluates && !wait) {
      float ahead = s.t + max(s.t_end, eps);
      float root = rootPoint(s);
      vec3 point;
      if (phase == kRaymarchPhasePrimaryMarch) {
        point = o + s.t * d;
      } else if (phase == kRaymarchPhaseRefineAhead) {
        point = o + ahead * d;
      } else if (phase == kRaymarchPhaseRoot) {
        point = o + root * d;
      } else if (phase == kRaymarchPhaseNormal) {
        point = o + s.t * d;
      } else if (phase == kRaymarchPhaseShadowMarch) {
        point = o + s.normal_depth.w * d + (10.0 * eps) * s.normal_depth.xyz + s.t * l;
      } else {
        float h = instances[s.instance].scales.z * (float(s.steps) + 1.0) / ao_count;
        point = o + s.normal_depth.w * d + h * s.normal_depth.xyz;
      }
      vec4 m0 = instances[which].m0;
      vec4 m1 = instances[which].m1;
      vec4 m2 = instances[which].m2;
      vec4 scales = instances[which].scales;
      vec3 frame = vec3(dot(m0.xyz, point) + m0.w, dot(m1.xyz, point) + m1.w,
                        dot(m2.xyz, point) + m2.w);
      vec3 g;
      float F = rmEvaluateRange(instances[which].element_offset,
                                      instances[which].element_count, frame, g);
      float dist = F * scales.y;
      float tolerance = kRaymarchRootTolerance * eps;
      bool crossing = false;
      float crossing_t = 0.0;
      if (phase == kRaymarchPhasePrimaryMarch) {
        if (dist <= eps) {
          s.best_t = s.t;
          s.best_prev = s.t_prev;
          s.best_dist = dist;
          s.instance = s.current;
          s.phase = kRaymarchPhasePrimary;
        } else {
          s.t_prev = s.t;
          s.t += dist;
          s.steps += 1u;
          if (s.t > s.t_end || s.steps >= pc.max_steps) s.phase = kRaymarchPhasePrimary;
        }
      } else if (phase == kRaymarchPhaseRefineAhead) {
        if (abs(dist) <= tolerance) {
          crossing = true;
          crossing_t = ahead;
        } else if (F <= 0.0) {
          s.t_prev = s.t;
          s.t = ahead;
          s.best_prev = dist;
          s.steps = 0u;
          s.slot = 0u;
          s.phase = kRaymarchPhaseRoot;
        } else {
          s.t = ahead;
          s.t_end = dist;
          s.steps += 1u;
          if (s.steps >= kRaymarchRefineSteps) {
            s.t = s.best_t;
            s.phase = kRaymarchPhaseNormal;
          }
        }
      } else if (phase == kRaymarchPhaseRoot) {
        s.steps += 1u;
        if (abs(dist) <= tolerance || s.steps >= kRaymarchRootSteps) {
          crossing = true;
          crossing_t = root;
        } else if (F <= 0.0) {
          s.t = root;
          s.best_prev = dist;
          if (s.slot == 2u) s.t_end *= 0.5;
          s.slot = 2u;
        } else {
          s.t_prev = root;
          s.t_end = dist;
          if (s.slot == 1u) s.best_prev *= 0.5;
          s.slot = 1u;
        }
      } else if (phase == kRaymarchPhaseNormal) {
        crossing = true;
        crossing_t = s.t;
      } else if (phase == kRaymarchPhaseShadowMarch) {
        s.shadow = min(s.shadow, pc.forward.w * dist / max(s.t, eps));
        if (dist <= eps || s.shadow <= 0.0) {
          s.shadow = 0.0;
          startShadowOrLater(s, true);
        } else {
          s.t += dist;
          s.steps += 1u;
          if (s.t > s.t_end || s.steps >= pc.max_steps) s.phase = kRaymarchPhaseShadow;
        }
      } else {
        vec3 gw = g.x * m0.xyz + g.y * m1.xyz + g.z * m2.xyz;
        float glen = length(gw) * scales.x;
        float ad = glen > 0.0 ? F * scales.x / glen : dist;
        s.dmin = min(s.dmin, ad);
        s.phase = kRaymarchPhaseAo;
      }
      if (crossing) {
        rmCrossing(s, g.x * m0.xyz + g.y * m1.xyz + g.z * m2.xyz, d, crossing_t);
      }
    }
    if (s.phase == kRaymarchPhaseLight) rmLight(s, l, d);
  }
  if (s.phase == kRaymarchPhaseDone) {
    // The outputs go to the entry's result; the state keeps only its phase.
    results[entry].normal_depth = s.normal_depth;
    results[entry].light = s.light;
    results[entry].instance = s.instance;
    states[index].phase = kRaymarchPhaseDone;
  } else {
    states[index] = s;
    atomicAdd(counters[pc.counter], 1u);
  }
}
