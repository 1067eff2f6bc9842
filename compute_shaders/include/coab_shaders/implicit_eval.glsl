// The abstraction geometry's implicit function F and its gradient in GLSL: the float32 twin of
// coab::implicit::evaluateSubvolume and AbstractionGeometry::evaluate (engine/implicit/src/
// subvolume.cpp and geometry.cpp, the specification), statement for statement: the same terms, the
// same order, the same tie rule (the first maximum wins), the same quadratic smooth minimum.
//
// Usage: include coab_shaders/implicit_layout.h, declare the element buffer as
//     layout(std430, binding = B) readonly buffer ImplicitElements {
//       ImplicitElement implicit_elements[];
//     };
// then include this file. implicitEvaluate(n, x, grad) returns F over the first n elements,
// implicitEvaluateRange(base, n, x, grad) over elements base..base+n-1.
#ifndef COAB_SHADERS_IMPLICIT_EVAL_GLSL
#define COAB_SHADERS_IMPLICIT_EVAL_GLSL

// Planar height field P(s, t) of face f of element e, with its partial derivatives.
float implicitPlanar(uint e, uint f, float s, float t, out float ds, out float dt) {
  float ps[5] = float[5](1.0, s, s * s, s * s * s, s * s * s * s);
  float pt[5] = float[5](1.0, t, t * t, t * t * t, t * t * t * t);
  const int kPowS[15] = int[15](0, 1, 0, 2, 1, 0, 3, 2, 1, 0, 4, 3, 2, 1, 0);
  const int kPowT[15] = int[15](0, 0, 1, 0, 1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 4);
  uint count = min(implicit_elements[e].faces[f].coefficient_count, 15u);
  float value = 0.0;
  ds = 0.0;
  dt = 0.0;
  for (uint k = 0u; k < count; ++k) {
    int i = kPowS[k];
    int j = kPowT[k];
    float c = implicit_elements[e].faces[f].c[k >> 2u][k & 3u];
    value += c * ps[i] * pt[j];
    if (i > 0) ds += c * float(i) * ps[i - 1] * pt[j];
    if (j > 0) dt += c * float(j) * ps[i] * pt[j - 1];
  }
  return value;
}

// Radius profile R(t) of lateral face f of element e, with its derivative.
float implicitProfile(uint e, uint f, float t, out float dt) {
  uint count = min(implicit_elements[e].faces[f].coefficient_count, 5u);
  float value = 0.0;
  float p = 1.0;
  float p_1 = 0.0;
  dt = 0.0;
  for (uint i = 0u; i < count; ++i) {
    float c = implicit_elements[e].faces[f].c[i >> 2u][i & 3u];
    value += c * p;
    if (i > 0u) dt += c * float(i) * p_1;
    p_1 = p;
    p *= t;
  }
  return value;
}

// F_s of element e's subvolume at world point x, and its world gradient.
float implicitSubvolume(uint e, vec3 x, out vec3 grad) {
  vec3 o = implicit_elements[e].origin.xyz;
  vec3 ax = implicit_elements[e].axis_x.xyz;
  vec3 ay = implicit_elements[e].axis_y.xyz;
  vec3 az = implicit_elements[e].axis_z.xyz;
  vec3 w = x - o;
  vec3 p = vec3(dot(ax, w), dot(ay, w), dot(az, w));
  vec3 c = implicit_elements[e].clip_center.xyz;
  vec3 h = implicit_elements[e].clip_half.xyz;

  // g_B: exact signed distance to the clip box.
  vec3 rel = p - c;
  vec3 d = abs(rel) - h;
  float best;
  vec3 best_grad = vec3(0.0);
  if (d.x > 0.0 || d.y > 0.0 || d.z > 0.0) {
    vec3 pos = max(d, vec3(0.0));
    best = length(pos);
    best_grad = vec3(rel.x < 0.0 ? -pos.x : pos.x, rel.y < 0.0 ? -pos.y : pos.y,
                     rel.z < 0.0 ? -pos.z : pos.z) / best;
  } else {
    int m = 0;
    if (d.y > d[m]) m = 1;
    if (d.z > d[m]) m = 2;
    best = d[m];
    best_grad[m] = rel[m] < 0.0 ? -1.0 : 1.0;
  }

  // Faces at the projection q onto the clip box; clamped components have zero derivative.
  vec3 lo = c - h;
  vec3 hi = c + h;
  vec3 q = min(max(p, lo), hi);
  vec3 mask = vec3(greaterThanEqual(p, lo)) * vec3(lessThanEqual(p, hi));
  uint faces = min(implicit_elements[e].face_count, kImplicitMaxFaces);
  for (uint f = 0u; f < faces; ++f) {
    float g;
    vec3 fg;
    if (implicit_elements[e].faces[f].kind == kImplicitFacePlanar) {
      vec3 dd = q - implicit_elements[e].faces[f].origin.xyz;
      float inv_u = implicit_elements[e].faces[f].origin.w;
      float inv_v = implicit_elements[e].faces[f].u.w;
      vec3 fu = implicit_elements[e].faces[f].u.xyz;
      vec3 fv = implicit_elements[e].faces[f].v.xyz;
      vec3 fn = implicit_elements[e].faces[f].n.xyz;
      float s = dot(fu, dd) * inv_u;
      float t = dot(fv, dd) * inv_v;
      float ds, dt;
      g = dot(fn, dd) - implicitPlanar(e, f, s, t, ds, dt);
      fg = fn - (ds * inv_u) * fu - (dt * inv_v) * fv;
    } else {
      float rho = sqrt(q.x * q.x + q.y * q.y);
      float inv_v = implicit_elements[e].faces[f].u.w;
      float dt;
      g = rho - implicitProfile(e, f, q.z * inv_v, dt);
      fg = vec3(rho > 0.0 ? q.x / rho : 0.0, rho > 0.0 ? q.y / rho : 0.0, -dt * inv_v);
    }
    if (g > best) {
      best = g;
      best_grad = fg * mask;
    }
  }
  grad = ax * best_grad.x + ay * best_grad.y + az * best_grad.z;
  return best;
}

// The quadratic polynomial smooth minimum (I. Quilez, "Smooth minimum", 2013); wa receives the
// partial derivative with respect to a. k = 0 is min, ties pick a.
float implicitSmoothMin(float a, float b, float k, out float wa) {
  float diff = abs(a - b);
  if (!(k > 0.0) || diff >= k) {
    wa = a <= b ? 1.0 : 0.0;
    return a <= b ? a : b;
  }
  float gap = k - diff;
  if (a <= b) {
    wa = (k + diff) / (2.0 * k);
    return a - gap * gap / (4.0 * k);
  }
  wa = (k - diff) / (2.0 * k);
  return b - gap * gap / (4.0 * k);
}

// F of elements [base, base + count) at x (+infinity when count is 0), and its gradient: one
// geometry of several packed in one buffer (the ray marcher's instances).
float implicitEvaluateRange(uint base, uint count, vec3 x, out vec3 grad) {
  grad = vec3(0.0);
  if (count == 0u) return uintBitsToFloat(0x7F800000u);
  float F = 0.0;
  bool first = true;
  for (uint i = 0u; i < count; ++i) {
    uint e = base + i;
    uint halves = implicit_elements[e].mirrored != 0u ? 2u : 1u;
    for (uint half_index = 0u; half_index < halves; ++half_index) {
      vec3 g;
      float v;
      if (half_index == 0u) {
        v = implicitSubvolume(e, x, g);
      } else {
        vec3 n = implicit_elements[e].mirror.xyz;
        vec3 mx = x - 2.0 * (dot(n, x) - implicit_elements[e].mirror.w) * n;
        v = implicitSubvolume(e, mx, g);
        g = g - 2.0 * dot(n, g) * n;
      }
      if (first) {
        F = v;
        grad = g;
        first = false;
        continue;
      }
      float k = implicit_elements[e].origin.w;
      float w;
      if (implicit_elements[e].negative == 0u) {
        F = implicitSmoothMin(F, v, k, w);
        grad = w * grad + (1.0 - w) * g;
      } else {
        // smax_k(F, -v) = -smin_k(-F, v)
        F = -implicitSmoothMin(-F, v, k, w);
        grad = w * grad - (1.0 - w) * g;
      }
    }
  }
  return F;
}

// F of the first `count` elements at x (+infinity when count is 0), and its gradient.
float implicitEvaluate(uint count, vec3 x, out vec3 grad) {
  return implicitEvaluateRange(0u, min(count, kImplicitMaxElements), x, grad);
}

#endif  // COAB_SHADERS_IMPLICIT_EVAL_GLSL
