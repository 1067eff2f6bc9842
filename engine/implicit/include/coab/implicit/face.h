// Polynomial faces of subvolumes (paper section 3.3.1, "primitive beautification"; DESIGN.md
// section 4): each face of a basic primitive is replaced by a polynomial height field of degree
// 1..4 in the face's own frame.
//
// Faces of each primitive type, in this order (the order of Subvolume::faces and of the files):
//   kBox              0 "+x", 1 "-x", 2 "+y", 3 "-y", 4 "+z", 5 "-z"
//   kTriangularPrism  0 "side0" (corner 0 -> 1), 1 "side1" (1 -> 2), 2 "side2" (2 -> 0),
//                     3 "top" (+z), 4 "bottom" (-z)
//   kCylinder         0 "lateral", 1 "top", 2 "bottom"
//   kTruncatedCone    0 "lateral", 1 "top", 2 "bottom"
//
// Planar faces (every face but "lateral"). The face frame has its origin on the primitive's face,
// unit axes u, v in the face plane and the outward normal n = u x v, all in the primitive's local
// frame. A local point p has normalized face coordinates
//     s = u.(p - origin) / scale_u,   t = v.(p - origin) / scale_v,   w = n.(p - origin)
// (scale_u, scale_v: the face's half extents, so the face itself spans about [-1, 1]^2), and the
// beautified surface is w = P(s, t). Its signed offset g(p) = w - P(s, t) is negative inside.
// Axes: box face +-k has n = +-e_k, u = e_(k+1), v = +-e_(k+2) (indices mod 3); side faces of a
// triangular prism have u along the edge, v = +z; caps have u = +x and v = +y (top), -y (bottom).
// The caps' origins are the centre of the cross-section's bounding box at z = +-hz and their
// scales are its half extents (for a cylinder or cone: the larger radius).
//
// Lateral faces (cylinder, truncated cone). With t = z / hz and rho the distance from the local z
// axis, the surface is the radius profile rho = R(t) = base0 + base1 t + P(t): the primitive's own
// (linear) profile plus the polynomial P. Its signed offset is g(p) = rho - R(t).
//
// Polynomials. A planar P of degree d has (d+1)(d+2)/2 coefficients (3, 6, 10, 15), monomials
// ordered by total degree, then by falling power of s:
//     1, s, t, s^2, s t, t^2, s^3, s^2 t, s t^2, t^3, s^4, s^3 t, s^2 t^2, s t^3, t^4.
// A lateral P of degree d has d+1 coefficients (2, 3, 4, 5): 1, t, t^2, t^3, t^4.
// The basic primitive itself is every face at degree 1 with all coefficients zero.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/primitive.h"

namespace coab::implicit {

enum class FaceKind : std::uint8_t { kPlanar = 0, kLateral = 1 };

inline constexpr int kMinFaceDegree = 1;
inline constexpr int kMaxFaceDegree = 4;
inline constexpr int kMaxCoefficients = 15;
// Bound on |coefficient| (frame units): far beyond any fit in the unit-diagonal frame, and small
// enough that no evaluation can overflow.
inline constexpr double kMaxCoefficientMagnitude = 1e6;

// (d+1)(d+2)/2 for planar faces, d+1 for lateral ones; 0 when degree is outside 1..4.
int coefficientCount(FaceKind kind, int degree);

// Powers (i, j) of s^i t^j for planar coefficient `index` (0..14).
std::array<int, 2> planarMonomialPowers(int index);

struct FacePolynomial {
  int degree = kMinFaceDegree;
  std::array<double, kMaxCoefficients> coefficients{};  // coefficientCount used, the rest zero
};

// Ok when degree is in 1..4, the used coefficients are finite with magnitude <= 1e6 and the
// unused ones are zero. Errors: kInvalidArgument.
Status validateFacePolynomial(FaceKind kind, const FacePolynomial& polynomial);

// P(s, t) of a planar polynomial and its partial derivatives (outputs may be null).
double evaluatePlanar(const FacePolynomial& p, double s, double t, double* d_ds, double* d_dt);
// P(t) of a lateral polynomial and its derivative (output may be null).
double evaluateProfile(const FacePolynomial& p, double t, double* d_dt);

// Upper bound on |d^(a+b) P / ds^a dt^b| over |s| <= s_max, |t| <= t_max (s_max, t_max >= 0) by
// the triangle inequality on the monomials: sum_ij |c_ij| i!/(i-a)! j!/(j-b)! s_max^(i-a)
// t_max^(j-b) over i >= a, j >= b (each monomial's magnitude is largest at the box's corner).
double planarDerivativeBound(const FacePolynomial& p, int a, int b, double s_max, double t_max);
// The same for a lateral polynomial: |d^a P / dt^a| over |t| <= t_max.
double profileDerivativeBound(const FacePolynomial& p, int a, double t_max);

// Node grid of the gradient bounds below: kGradientBoundIntervals intervals per side.
inline constexpr int kGradientBoundIntervals = 64;
// The same for profiles (one dimension: a finer grid costs little).
inline constexpr int kProfileBoundIntervals = 256;

// Upper bound on |G| = sqrt((P_s / scale_u)^2 + (P_t / scale_v)^2) over the rectangle
// [s_lo, s_hi] x [t_lo, t_hi]: the largest |G| at the nodes of a regular grid of
// m = kGradientBoundIntervals intervals per side, plus the most |G| can grow between a point and
// its nearest node. That node is within ds = (s_hi - s_lo) / 2m and dt = (t_hi - t_lo) / 2m along
// each axis, and by the mean value theorem along the two axis-parallel segments (inside the
// rectangle), |P_s(x) - P_s(node)| <= B_ss ds + B_st dt and |P_t(x) - P_t(node)| <= B_st ds + B_tt
// dt, with B the second-derivative bounds of planarDerivativeBound over the enclosing symmetric
// box. So |G(x)| <= max_node |G| + sqrt(e_s^2 + e_t^2), e_s = (B_ss ds + B_st dt) / scale_u and e_t
// = (B_st ds + B_tt dt) / scale_v. Nearly tight, unlike the triangle inequality alone.
double planarGradientBound(const FacePolynomial& p, double s_lo, double s_hi, double t_lo,
                           double t_hi, double scale_u, double scale_v);
// The same for a lateral polynomial: an upper bound on |P'(t)| over [t_lo, t_hi]: the largest
// |P'| at kProfileBoundIntervals + 1 nodes plus B_tt (t_hi - t_lo) / 2m.
double profileSlopeBound(const FacePolynomial& p, double t_lo, double t_hi);

struct FaceFrame {
  FaceKind kind = FaceKind::kPlanar;
  glm::dvec3 origin{0.0};  // primitive-local
  glm::dvec3 u{1, 0, 0};   // planar only
  glm::dvec3 v{0, 1, 0};   // planar only
  glm::dvec3 n{0, 0, 1};   // planar only: outward normal
  double scale_u = 1.0;    // planar: s = u.(p - origin) / scale_u
  double scale_v = 1.0;    // planar: t = v.(p - origin) / scale_v; lateral: t = z / scale_v (= hz)
  double base0 = 0.0;      // lateral: the primitive's radius profile base0 + base1 t
  double base1 = 0.0;
};

// "+x", "side1", "lateral", ... (see the table above); "?" for an index out of range.
std::string_view faceName(PrimitiveType type, int face);

// The kind of face `face` of a primitive type.
FaceKind faceKind(PrimitiveType type, int face);

// The frame of face `face` (0 <= face < faceCount(type)) of a valid primitive.
FaceFrame faceFrame(const Primitive& primitive, int face);

// The face coordinates of a primitive-local point: planar (s, t, w), lateral (t, rho, 0).
glm::dvec3 faceCoordinates(const FaceFrame& frame, const glm::dvec3& local);

// The signed offset g(p) of a primitive-local point from the beautified face (negative on the
// inner side): planar w - P(s, t), lateral rho - R(t). Not clipped (see subvolume.h).
double faceOffset(const FaceFrame& frame, const FacePolynomial& polynomial,
                  const glm::dvec3& local);

}  // namespace coab::implicit
