// Subvolumes: validation, compilation (face frames, clip box, per-face Lipschitz bounds) and the
// evaluation of F_s and its gradient. The definition and the proof of the Lipschitz bound are in
// subvolume.h; this file follows them line by line. compute_shaders/include/coab_shaders/
// implicit_eval.glsl is the GLSL twin of evaluateSubvolume.
#include "coab/implicit/subvolume.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

namespace coab::implicit {

namespace {

// Relative margin on every Lipschitz bound for the rounding of its own computation (a handful of
// double operations, each off by at most 2^-53 relative).
constexpr double kLipschitzMargin = 1.0 + 1e-9;

// (i, j) powers of s^i t^j for the 15 planar coefficients (face.h order).
constexpr int kPowS[kMaxCoefficients] = {0, 1, 0, 2, 1, 0, 3, 2, 1, 0, 4, 3, 2, 1, 0};
constexpr int kPowT[kMaxCoefficients] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 4};

// Planar polynomial with derivatives, from the compiled coefficient array.
double planar(const CompiledFace& f, double s, double t, double& ds, double& dt) {
  double ps[5] = {1.0, s, s * s, s * s * s, s * s * s * s};
  double pt[5] = {1.0, t, t * t, t * t * t, t * t * t * t};
  double value = 0.0;
  ds = 0.0;
  dt = 0.0;
  for (int k = 0; k < f.coefficient_count; ++k) {
    const int i = kPowS[k];
    const int j = kPowT[k];
    const double c = f.c[k];
    value += c * ps[i] * pt[j];
    if (i > 0) ds += c * i * ps[i - 1] * pt[j];
    if (j > 0) dt += c * j * ps[i] * pt[j - 1];
  }
  return value;
}

double profile(const CompiledFace& f, double t, double& dt) {
  double value = 0.0;
  double pt = 1.0;    // t^i
  double pt_1 = 0.0;  // t^(i-1)
  dt = 0.0;
  for (int i = 0; i < f.coefficient_count; ++i) {
    value += f.c[i] * pt;
    if (i > 0) dt += f.c[i] * i * pt_1;
    pt_1 = pt;
    pt *= t;
  }
  return value;
}

}  // namespace

Subvolume Subvolume::fromPrimitive(const Primitive& primitive) {
  Subvolume s;
  s.primitive = primitive;
  return s;
}

Status validateSubvolume(const Subvolume& subvolume) {
  COAB_TRY(validatePrimitive(subvolume.primitive));
  const PrimitiveType type = subvolume.primitive.type;
  const int faces = faceCount(type);
  for (int f = 0; f < kMaxFaces; ++f) {
    const FacePolynomial& p = subvolume.faces[f];
    if (f < faces) {
      if (Status s = validateFacePolynomial(faceKind(type, f), p); !s.ok()) {
        return s.error().withContext("face " + std::to_string(f) + " (" +
                                     std::string(faceName(type, f)) + ")");
      }
    } else {
      const bool is_default =
          p.degree == kMinFaceDegree && std::all_of(p.coefficients.begin(), p.coefficients.end(),
                                                    [](double c) { return c == 0.0; });
      if (!is_default) {
        return makeError(ErrorCode::kInvalidArgument,
                         "face " + std::to_string(f) + " is unused by a " +
                             std::string(primitiveTypeName(type)) + " and must be at its default");
      }
    }
  }
  return Status::Ok();
}

LocalBox clipBox(const Primitive& primitive) {
  LocalBox b = localBounds(primitive);
  b.half *= kClipGrowth;
  return b;
}

Result<CompiledSubvolume> compileSubvolume(const Subvolume& subvolume) {
  COAB_TRY(validateSubvolume(subvolume));
  const Primitive& prim = subvolume.primitive;
  CompiledSubvolume cs;
  cs.frame = orthonormalized(prim.frame);
  cs.clip = clipBox(prim);
  cs.face_count = faceCount(prim.type);
  double lipschitz = 1.0;
  for (int f = 0; f < cs.face_count; ++f) {
    const FaceFrame ff = faceFrame(prim, f);
    const FacePolynomial& poly = subvolume.faces[f];
    CompiledFace& cf = cs.faces[f];
    cf.kind = ff.kind;
    cf.origin = ff.origin;
    cf.u = ff.u;
    cf.v = ff.v;
    cf.n = ff.n;
    cf.inv_scale_u = 1.0 / ff.scale_u;
    cf.inv_scale_v = 1.0 / ff.scale_v;
    cf.degree = poly.degree;
    cf.coefficient_count = coefficientCount(ff.kind, poly.degree);
    cf.c = poly.coefficients;
    if (ff.kind == FaceKind::kLateral) {
      // R(t) = base0 + base1 t + P(t); over B, t in (c_z -+ h_z) / hz = [-1.25, 1.25].
      cf.c[0] += ff.base0;
      cf.c[1] += ff.base1;
      FacePolynomial total;
      total.degree = poly.degree;
      total.coefficients = cf.c;
      cf.t_lo = (cs.clip.center.z - cs.clip.half.z) / ff.scale_v;
      cf.t_hi = (cs.clip.center.z + cs.clip.half.z) / ff.scale_v;
      const double br = profileSlopeBound(total, cf.t_lo, cf.t_hi) / ff.scale_v;
      cf.lipschitz = std::sqrt(1.0 + br * br) * kLipschitzMargin;
    } else {
      // B's projection on the u axis: centre u.(c - o), half width sum_k h_k |u_k|.
      const glm::dvec3 rel = cs.clip.center - ff.origin;
      const glm::dvec3& h = cs.clip.half;
      const double wu = h.x * std::abs(ff.u.x) + h.y * std::abs(ff.u.y) + h.z * std::abs(ff.u.z);
      const double wv = h.x * std::abs(ff.v.x) + h.y * std::abs(ff.v.y) + h.z * std::abs(ff.v.z);
      const double cu = glm::dot(ff.u, rel), cv = glm::dot(ff.v, rel);
      cf.s_lo = (cu - wu) / ff.scale_u;
      cf.s_hi = (cu + wu) / ff.scale_u;
      cf.t_lo = (cv - wv) / ff.scale_v;
      cf.t_hi = (cv + wv) / ff.scale_v;
      const double g =
          planarGradientBound(poly, cf.s_lo, cf.s_hi, cf.t_lo, cf.t_hi, ff.scale_u, ff.scale_v);
      cf.lipschitz = std::sqrt(1.0 + g * g) * kLipschitzMargin;
    }
    lipschitz = std::max(lipschitz, cf.lipschitz);
  }
  cs.lipschitz = lipschitz;
  return cs;
}

double evaluateSubvolume(const CompiledSubvolume& sv, const glm::dvec3& world,
                         glm::dvec3* gradient) {
  // Scalar code: this is the innermost loop of tessellation and scoring, and stays fast in
  // unoptimized builds. p = R^T (x - o).
  const glm::dmat3& r = sv.frame.axes;
  const double wx = world.x - sv.frame.origin.x;
  const double wy = world.y - sv.frame.origin.y;
  const double wz = world.z - sv.frame.origin.z;
  const double p[3] = {r[0][0] * wx + r[0][1] * wy + r[0][2] * wz,
                       r[1][0] * wx + r[1][1] * wy + r[1][2] * wz,
                       r[2][0] * wx + r[2][1] * wy + r[2][2] * wz};

  // g_B: exact signed distance to the clip box.
  double rel[3], d[3];
  bool outside = false;
  for (int k = 0; k < 3; ++k) {
    rel[k] = p[k] - sv.clip.center[k];
    d[k] = std::abs(rel[k]) - sv.clip.half[k];
    outside = outside || d[k] > 0.0;
  }
  double best;
  double best_grad[3] = {0.0, 0.0, 0.0};
  if (outside) {
    const double px = std::max(d[0], 0.0), py = std::max(d[1], 0.0), pz = std::max(d[2], 0.0);
    best = std::sqrt(px * px + py * py + pz * pz);
    const double pos[3] = {px, py, pz};
    for (int k = 0; k < 3; ++k)
      best_grad[k] = (rel[k] < 0.0 ? -pos[k] : pos[k]) / best;
  } else {
    int m = 0;
    if (d[1] > d[m]) m = 1;
    if (d[2] > d[m]) m = 2;
    best = d[m];
    best_grad[m] = rel[m] < 0.0 ? -1.0 : 1.0;
  }

  // Faces at the projection q = pi_B(p); clamped components have zero derivative.
  double q[3], mask[3];
  for (int k = 0; k < 3; ++k) {
    const double lo = sv.clip.center[k] - sv.clip.half[k];
    const double hi = sv.clip.center[k] + sv.clip.half[k];
    q[k] = std::min(std::max(p[k], lo), hi);
    mask[k] = (p[k] >= lo && p[k] <= hi) ? 1.0 : 0.0;
  }
  for (int f = 0; f < sv.face_count; ++f) {
    const CompiledFace& cf = sv.faces[f];
    double g, grad[3];
    if (cf.kind == FaceKind::kPlanar) {
      const double dx = q[0] - cf.origin.x, dy = q[1] - cf.origin.y, dz = q[2] - cf.origin.z;
      const double s = (cf.u.x * dx + cf.u.y * dy + cf.u.z * dz) * cf.inv_scale_u;
      const double t = (cf.v.x * dx + cf.v.y * dy + cf.v.z * dz) * cf.inv_scale_v;
      const double w = cf.n.x * dx + cf.n.y * dy + cf.n.z * dz;
      double ds, dt;
      g = w - planar(cf, s, t, ds, dt);
      const double gu = ds * cf.inv_scale_u;
      const double gv = dt * cf.inv_scale_v;
      for (int k = 0; k < 3; ++k)
        grad[k] = cf.n[k] - gu * cf.u[k] - gv * cf.v[k];
    } else {
      const double rho = std::sqrt(q[0] * q[0] + q[1] * q[1]);
      const double t = q[2] * cf.inv_scale_v;
      double dt;
      g = rho - profile(cf, t, dt);
      grad[0] = rho > 0.0 ? q[0] / rho : 0.0;
      grad[1] = rho > 0.0 ? q[1] / rho : 0.0;
      grad[2] = -dt * cf.inv_scale_v;
    }
    if (g > best) {
      best = g;
      for (int k = 0; k < 3; ++k)
        best_grad[k] = grad[k] * mask[k];
    }
  }
  if (gradient) {
    for (int k = 0; k < 3; ++k) {
      (*gradient)[k] = r[0][k] * best_grad[0] + r[1][k] * best_grad[1] + r[2][k] * best_grad[2];
    }
  }
  return best;
}

}  // namespace coab::implicit
