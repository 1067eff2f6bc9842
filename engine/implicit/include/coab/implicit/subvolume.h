// Subvolumes (paper section 3.2; DESIGN.md section 4): a basic primitive whose faces are
// polynomial height fields (face.h), as one implicit function F_s, negative inside.
//
// Definition. Let B be the primitive's local bounding box grown by 25% about its centre (the clip
// box), pi_B the closest-point projection onto B, g_B the exact signed distance to B's surface and
// g_f the signed offset of face f (face.h). Then
//     F_s(x) = max( g_B(p), max_f g_f(pi_B(p)) ),   p = the local coordinates of x.
// Inside B this is max(g_B, max_f g_f): the intersection of the half-spaces the faces bound,
// clipped to B. Outside B, F_s >= g_B > 0. Evaluating the faces at pi_B(p) rather than at p is what
// keeps F_s globally Lipschitz: a quartic grows without bound, its value at the projection does
// not.
//
// Lipschitz bound (the contract every consumer relies on: |F_s(x) - F_s(y)| <= L |x - y|, hence
// |F_s(x)| / L <= the distance from x to the surface F_s = 0):
//   L = max(1, max_f L_f), computed per face over the part of B the face sees:
//   - planar face: g_f = w - P(s, t) has gradient n - (P_s / scale_u) u - (P_t / scale_v) v, of
//     norm sqrt(1 + |G|^2), G = (P_s / scale_u, P_t / scale_v) (u, v, n orthonormal). Over B the
//     face coordinates lie in [s_lo, s_hi] x [t_lo, t_hi]: s_lo,hi = (u.(c - o) -+ sum_k h_k |u_k|)
//     / scale_u (c, h: B's centre and half extents; o the face origin), since B's projection onto
//     the u axis is the interval of that centre and half width; likewise t. With gb >= |G| there
//     (face.h, planarGradientBound: a node grid plus a second-derivative bound on the gaps),
//     L_f = sqrt(1 + gb^2) bounds |grad g_f| on B, and B is convex, so g_f is L_f-Lipschitz on B.
//   - lateral face: g_f = rho - R(z / hz) = phi(rho, z) with phi(a, b) = a - R(b / hz). The map
//     x -> (rho, z) is 1-Lipschitz (|rho_x - rho_y| <= |x_perp - y_perp|), its image of B lies in
//     the convex set [0, inf) x [-1.25 hz, 1.25 hz], where |grad phi| = sqrt(1 + (R'/hz)^2) <=
//     sqrt(1 + (br/hz)^2) = L_f with br >= |R'| over t in [-1.25, 1.25] (profileSlopeBound).
//   - g_B is a Euclidean distance: 1-Lipschitz. pi_B is 1-Lipschitz (projection onto a convex
//     set), so g_f(pi_B(.)) is L_f-Lipschitz everywhere, and a maximum of L_i-Lipschitz functions
//     is (max_i L_i)-Lipschitz. The local transform is an exact rotation (orthonormalized frame).
// Every L_f >= 1, so L >= 1 and |F_s| / L never exceeds the distance to the surface.
//
// Gradient: the gradient of the term that attains the maximum (the first one on ties, in the
// order g_B, face 0, face 1, ...), with the components that pi_B clamps set to zero. On the local
// z axis the lateral term's rho has no gradient; its radial part is taken as zero there.
#pragma once

#include <array>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/face.h"
#include "coab/implicit/primitive.h"

namespace coab::implicit {

// The clip box is the primitive's local bounds grown by this factor about their centre.
inline constexpr double kClipGrowth = 1.25;

struct Subvolume {
  Primitive primitive;
  std::array<FacePolynomial, kMaxFaces> faces{};  // faceCount(primitive.type) used

  // The basic primitive as a subvolume: every face degree 1 with zero coefficients.
  static Subvolume fromPrimitive(const Primitive& primitive);
};

// validatePrimitive, then each used face's polynomial (validateFacePolynomial), and unused faces
// at their default (degree 1, zeros). Errors: kInvalidArgument naming the face.
Status validateSubvolume(const Subvolume& subvolume);

// The clip box B: localBounds(primitive) with half extents times kClipGrowth.
LocalBox clipBox(const Primitive& primitive);

// A face ready for evaluation: its frame, the polynomial (lateral: the whole radius profile
// R = base + P, so R's coefficients 0 and 1 include the primitive's own radii) and its Lipschitz
// bound over B.
struct CompiledFace {
  FaceKind kind = FaceKind::kPlanar;
  glm::dvec3 origin{0.0};
  glm::dvec3 u{1, 0, 0};
  glm::dvec3 v{0, 1, 0};
  glm::dvec3 n{0, 0, 1};
  double inv_scale_u = 1.0;  // planar: 1 / scale_u
  double inv_scale_v = 1.0;  // planar: 1 / scale_v; lateral: 1 / hz
  int degree = 1;
  int coefficient_count = 3;
  std::array<double, kMaxCoefficients> c{};
  double s_lo = 0.0;  // planar: the range of s over B (for the Lipschitz bound)
  double s_hi = 0.0;
  double t_lo = 0.0;  // planar: the range of t over B; lateral: [-1.25, 1.25]
  double t_hi = 0.0;
  double lipschitz = 1.0;
};

// A subvolume ready for evaluation (see compileSubvolume). Plain data so that the GPU packer can
// read it; build it only with compileSubvolume.
struct CompiledSubvolume {
  Frame frame;  // orthonormalized
  LocalBox clip;
  int face_count = 0;
  std::array<CompiledFace, kMaxFaces> faces{};
  double lipschitz = 1.0;  // max(1, max_f faces[f].lipschitz)
};

// Validates and compiles. Errors: those of validateSubvolume.
Result<CompiledSubvolume> compileSubvolume(const Subvolume& subvolume);

// F_s at a world point; `gradient` (may be null) receives its world gradient.
double evaluateSubvolume(const CompiledSubvolume& subvolume, const glm::dvec3& world,
                         glm::dvec3* gradient);

}  // namespace coab::implicit
