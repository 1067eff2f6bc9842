#version 450
#extension GL_GOOGLE_include_directive : require
// The ray marcher: one invocation per pixel of a band of rows, each advancing its pixel's march
// (render_scene.h, MarchOptions) by at most push.loop_budget loop units and saving its state
// (coab_shaders/raymarch.h). Its specification is the CPU twin, marchPixel in
// engine/render/src/render_scene.cpp, which this file follows statement for statement in float32.
// Host driver: engine/render/src/gpu_raymarch.cpp.

#include "coab_shaders/raymarch.h"

layout(local_size_x = kRaymarchGroupSize, local_size_y = kRaymarchGroupSize) in;

layout(std430, binding = kRaymarchBindingElements) readonly buffer ImplicitElements {
  ImplicitElement implicit_elements[];
};
layout(std430, binding = kRaymarchBindingInstances) readonly buffer Instances {
  RaymarchInstance instances[];
};
layout(std430, binding = kRaymarchBindingNodes) readonly buffer Nodes { RaymarchNode nodes[]; };
layout(std430, binding = kRaymarchBindingStates) buffer States { RaymarchState states[]; };
layout(std430, binding = kRaymarchBindingCounters) buffer Counters { uint counters[]; };

layout(push_constant, std430) uniform Push { RaymarchPush pc; };

#include "coab_shaders/implicit_eval.glsl"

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

void main() {
  uint width = uint(pc.right.w);
  uint x = gl_GlobalInvocationID.x;
  uint row = gl_GlobalInvocationID.y;
  if (x >= width || row >= pc.band_rows) return;
  uint y = pc.row_offset + row;
  uint index = row * width + x;

  RaymarchState s;
  if ((pc.flags & kRaymarchFlagInit) != 0u) {
    s.normal_depth = vec4(0.0, 0.0, 0.0, kInf);
    s.light = 0.0;
    s.instance = kNoIndex;
    s.phase = kRaymarchPhasePrimary;
    s.node = 0u;
    s.slot = 0u;
    s.current = kNoIndex;
    s.steps = 0u;
    s.reserved = 0u;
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
  }
  if (s.phase == kRaymarchPhaseDone) {
    if ((pc.flags & kRaymarchFlagInit) != 0u) states[index] = s;
    return;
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

  uint used = 0u;
  // The guard bounds the loop by the budget even if the accounting were wrong.
  for (uint guard = 0u; guard < kRaymarchMaxLoopBudget; ++guard) {
    if (s.phase == kRaymarchPhaseDone) break;
    if (used + 1u > budget) break;
    used += 1u;
    uint phase = s.phase;
    if (phase == kRaymarchPhasePrimary || phase == kRaymarchPhaseShadow ||
        phase == kRaymarchPhaseAo) {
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
            s.phase = kRaymarchPhaseRefine;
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
        continue;
      }
      uint node_first = nodes[s.node].first;
      uint node_count = nodes[s.node].count;
      vec3 bmin, bmax;
      if (s.slot == 0u) {
        bmin = nodes[s.node].bounds_min.xyz;
        bmax = nodes[s.node].bounds_max.xyz;
      } else {
        uint k = s.slot - 1u;
        if (k >= node_count) {
          s.node = nodes[s.node].skip;
          s.slot = 0u;
          continue;
        }
        bmin = instances[node_first + k].bounds_min.xyz;
        bmax = instances[node_first + k].bounds_max.xyz;
      }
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
          s.node = nodes[s.node].skip;
        } else if (node_count == 0u) {
          s.node += 1u;
        } else {
          s.slot = 1u;
        }
        continue;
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
      continue;
    }
    if (phase == kRaymarchPhaseLight) {
      vec3 n = s.normal_depth.xyz;
      float ao = (pc.flags & kRaymarchFlagAo) != 0u ? 1.0 - s.occlusion / ao_count : 1.0;
      float hemisphere = 0.5 * (1.0 + dot(n, pc.sky_up.xyz));
      float ambient = pc.ground_ambient + (pc.sky_up.w - pc.ground_ambient) * hemisphere;
      float key = pc.light.w * max(0.0, dot(n, l)) * s.shadow;
      s.light = clamp(key + ao * ambient, 0.0, 1.0);
      s.instance = instances[s.instance].index;
      s.phase = kRaymarchPhaseDone;
      continue;
    }
    uint which = (phase == kRaymarchPhasePrimaryMarch || phase == kRaymarchPhaseShadowMarch ||
                  phase == kRaymarchPhaseAoEval)
                     ? s.current
                     : s.instance;
    uint cost = instances[which].cost;
    if (used + cost > budget) break;
    used += cost;
    vec3 point;
    if (phase == kRaymarchPhasePrimaryMarch) {
      point = o + s.t * d;
    } else if (phase == kRaymarchPhaseRefine) {
      point = o + s.best_t * d;
    } else if (phase == kRaymarchPhaseRefineAhead) {
      point = o + (s.t + max(s.t_end, eps)) * d;
    } else if (phase == kRaymarchPhaseBisect) {
      point = o + (0.5 * (s.t_prev + s.t)) * d;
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
    float F = implicitEvaluateRange(instances[which].element_offset,
                                    instances[which].element_count, frame, g);
    float dist = F * scales.y;
    if (phase == kRaymarchPhasePrimaryMarch) {
      if (dist <= eps) {
        s.best_t = s.t;
        s.best_prev = s.t_prev;
        s.instance = s.current;
        s.phase = kRaymarchPhasePrimary;
      } else {
        s.t_prev = s.t;
        s.t += dist;
        s.steps += 1u;
        if (s.t > s.t_end || s.steps >= pc.max_steps) s.phase = kRaymarchPhasePrimary;
      }
    } else if (phase == kRaymarchPhaseRefine) {
      if (F <= 0.0) {
        if (s.best_prev < s.best_t) {
          s.t_prev = s.best_prev;
          s.t = s.best_t;
          s.steps = 0u;
          s.phase = kRaymarchPhaseBisect;
        } else {
          s.t = s.best_t;
          s.phase = kRaymarchPhaseNormal;
        }
      } else {
        s.t = s.best_t;
        s.t_end = dist;
        s.steps = 0u;
        s.phase = kRaymarchPhaseRefineAhead;
      }
    } else if (phase == kRaymarchPhaseRefineAhead) {
      float next = s.t + max(s.t_end, eps);
      if (F <= 0.0) {
        s.t_prev = s.t;
        s.t = next;
        s.steps = 0u;
        s.phase = kRaymarchPhaseBisect;
      } else {
        s.t = next;
        s.t_end = dist;
        s.steps += 1u;
        if (s.steps >= kRaymarchRefineSteps) {
          s.t = s.best_t;
          s.phase = kRaymarchPhaseNormal;
        }
      }
    } else if (phase == kRaymarchPhaseBisect) {
      float m = 0.5 * (s.t_prev + s.t);
      if (F <= 0.0) {
        s.t = m;
      } else {
        s.t_prev = m;
      }
      s.steps += 1u;
      if (s.steps >= kRaymarchBisectionSteps) {
        s.t = 0.5 * (s.t_prev + s.t);
        s.phase = kRaymarchPhaseNormal;
      }
    } else if (phase == kRaymarchPhaseNormal) {
      vec3 n = g.x * m0.xyz + g.y * m1.xyz + g.z * m2.xyz;
      float len = length(n);
      n = len > 0.0 ? n / len : -d;
      if (dot(n, d) > 0.0) n = -n;
      s.normal_depth = vec4(n, s.t);
      startShadowOrLater(s, false);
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
  }
  states[index] = s;
  if (s.phase != kRaymarchPhaseDone) atomicAdd(counters[pc.counter], 1u);
}
