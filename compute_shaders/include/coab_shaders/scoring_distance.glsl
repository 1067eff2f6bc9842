// Squared distance from a point to a basic primitive's surface, in float32: the GLSL twin of
// distance2T in engine/abstraction/src/scoring_cpu.cpp (the formulas of implicit::signedDistance,
// implicit/primitive.cpp, squared, with the square roots that would be squared again left out).
// Needs coab_shaders/scoring.h.
#ifndef COAB_SHADERS_SCORING_DISTANCE_GLSL
#define COAB_SHADERS_SCORING_DISTANCE_GLSL

// Squared distance from p to the segment a -> b (inv_len2 = 1 / |b - a|^2, 0 when a == b).
float scoringSegment2(vec2 p, vec2 a, vec2 b, float inv_len2) {
  vec2 ab = b - a;
  float t = inv_len2 > 0.0 ? clamp(dot(p - a, ab) * inv_len2, 0.0, 1.0) : 0.0;
  vec2 e = p - (a + t * ab);
  return dot(e, e);
}

// Squared distance of the extrusion over |z| <= hz of a cross-section with signed distance d2.
float scoringExtrude2(float d2, float z, float hz) {
  float wy = abs(z) - hz;
  vec2 w = max(vec2(d2, wy), vec2(0.0));
  float outside2 = dot(w, w);
  float inside = max(d2, wy);
  return outside2 > 0.0 ? outside2 : inside * inside;
}

// cross2(b - a, q - a) > 0.
bool scoringLeftOf(vec2 a, vec2 b, vec2 q) {
  vec2 e = b - a;
  vec2 v = q - a;
  return e.x * v.y - e.y * v.x > 0.0;
}

float scoringDistance2(ScoringCandidate c, vec3 world) {
  vec3 v = world - c.origin.xyz;
  vec3 q = vec3(dot(c.axis_x.xyz, v), dot(c.axis_y.xyz, v), dot(c.axis_z.xyz, v));
  if (c.type == kScoringTypeBox) {
    vec3 d = abs(q) - c.params0.xyz;
    vec3 p = max(d, vec3(0.0));
    float outside2 = dot(p, p);
    float inside = max(max(d.x, d.y), d.z);
    return outside2 > 0.0 ? outside2 : inside * inside;
  }
  if (c.type == kScoringTypePrism) {
    vec2 q0 = c.params0.xy, q1 = c.params0.zw, q2 = c.params1.xy;
    float d2 = min(min(scoringSegment2(q.xy, q0, q1, c.inv_len2.x),
                       scoringSegment2(q.xy, q1, q2, c.inv_len2.y)),
                   scoringSegment2(q.xy, q2, q0, c.inv_len2.z));
    float d = sqrt(d2);
    bool inside = scoringLeftOf(q0, q1, q.xy) && scoringLeftOf(q1, q2, q.xy) &&
                  scoringLeftOf(q2, q0, q.xy);
    return scoringExtrude2(inside ? -d : d, q.z, c.params1.z);
  }
  if (c.type == kScoringTypeCylinder) {
    return scoringExtrude2(length(q.xy) - c.params0.x, q.z, c.params0.z);
  }
  // Truncated cone: the meridian half-plane (rho, z): bottom cap, side, top cap.
  float r0 = c.params0.x, r1 = c.params0.y, hz = c.params0.z;
  vec2 m = vec2(length(q.xy), q.z);
  return min(min(scoringSegment2(m, vec2(0.0, -hz), vec2(r0, -hz), c.inv_len2.x),
                 scoringSegment2(m, vec2(r0, -hz), vec2(r1, hz), c.inv_len2.y)),
             scoringSegment2(m, vec2(r1, hz), vec2(0.0, hz), c.inv_len2.z));
}

#endif  // COAB_SHADERS_SCORING_DISTANCE_GLSL
