// Polynomial faces: coefficient layout, evaluation with derivatives, slope bounds (the basis of
// the Lipschitz bounds of subvolume.h) and the frame of every face of every primitive type
// (paper section 3.3.1, beautification; DESIGN.md section 4). Conventions are in face.h.
#include "coab/implicit/face.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>

namespace coab::implicit {

namespace {

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, message);
}

// x^0 .. x^4.
std::array<double, 5> powers(double x) {
  std::array<double, 5> p{};
  p[0] = 1.0;
  for (int i = 1; i < 5; ++i)
    p[i] = p[i - 1] * x;
  return p;
}

}  // namespace

int coefficientCount(FaceKind kind, int degree) {
  if (degree < kMinFaceDegree || degree > kMaxFaceDegree) return 0;
  return kind == FaceKind::kPlanar ? (degree + 1) * (degree + 2) / 2 : degree + 1;
}

std::array<int, 2> planarMonomialPowers(int index) {
  int n = 0;
  while ((n + 1) * (n + 2) / 2 <= index)
    ++n;                                  // index lies in total degree n
  const int j = index - n * (n + 1) / 2;  // power of t
  return {n - j, j};
}

Status validateFacePolynomial(FaceKind kind, const FacePolynomial& p) {
  const int count = coefficientCount(kind, p.degree);
  if (count == 0) {
    return invalid("degree " + std::to_string(p.degree) + " (must be " +
                   std::to_string(kMinFaceDegree) + ".." + std::to_string(kMaxFaceDegree) + ")");
  }
  for (int i = 0; i < kMaxCoefficients; ++i) {
    const double c = p.coefficients[i];
    if (!std::isfinite(c)) return invalid("coefficient " + std::to_string(i) + " is not finite");
    if (i < count && std::abs(c) > kMaxCoefficientMagnitude) {
      return invalid("coefficient " + std::to_string(i) + " has magnitude over 1e6");
    }
    if (i >= count && c != 0.0) {
      return invalid("coefficient " + std::to_string(i) + " is beyond degree " +
                     std::to_string(p.degree) + " and must be 0");
    }
  }
  return Status::Ok();
}

double evaluatePlanar(const FacePolynomial& p, double s, double t, double* d_ds, double* d_dt) {
  const int count = coefficientCount(FaceKind::kPlanar, p.degree);
  const std::array<double, 5> ps = powers(s);
  const std::array<double, 5> pt = powers(t);
  double value = 0.0, ds = 0.0, dt = 0.0;
  for (int k = 0; k < count; ++k) {
    const auto [i, j] = planarMonomialPowers(k);
    const double c = p.coefficients[k];
    value += c * ps[i] * pt[j];
    if (i > 0) ds += c * i * ps[i - 1] * pt[j];
    if (j > 0) dt += c * j * ps[i] * pt[j - 1];
  }
  if (d_ds) *d_ds = ds;
  if (d_dt) *d_dt = dt;
  return value;
}

double evaluateProfile(const FacePolynomial& p, double t, double* d_dt) {
  const int count = coefficientCount(FaceKind::kLateral, p.degree);
  const std::array<double, 5> pt = powers(t);
  double value = 0.0, dt = 0.0;
  for (int i = 0; i < count; ++i) {
    value += p.coefficients[i] * pt[i];
    if (i > 0) dt += p.coefficients[i] * i * pt[i - 1];
  }
  if (d_dt) *d_dt = dt;
  return value;
}

double planarDerivativeBound(const FacePolynomial& p, int a, int b, double s_max, double t_max) {
  const int count = coefficientCount(FaceKind::kPlanar, p.degree);
  const std::array<double, 5> ps = powers(s_max);
  const std::array<double, 5> pt = powers(t_max);
  auto falling = [](int n, int k) {  // n! / (n - k)!
    double f = 1.0;
    for (int i = 0; i < k; ++i)
      f *= n - i;
    return f;
  };
  double bound = 0.0;
  for (int k = 0; k < count; ++k) {
    const auto [i, j] = planarMonomialPowers(k);
    if (i < a || j < b) continue;
    bound += std::abs(p.coefficients[k]) * falling(i, a) * falling(j, b) * ps[i - a] * pt[j - b];
  }
  return bound;
}

double profileDerivativeBound(const FacePolynomial& p, int a, double t_max) {
  const int count = coefficientCount(FaceKind::kLateral, p.degree);
  const std::array<double, 5> pt = powers(t_max);
  double bound = 0.0;
  for (int i = a; i < count; ++i) {
    double f = 1.0;
    for (int k = 0; k < a; ++k)
      f *= i - k;
    bound += std::abs(p.coefficients[i]) * f * pt[i - a];
  }
  return bound;
}

double planarGradientBound(const FacePolynomial& p, double s_lo, double s_hi, double t_lo,
                           double t_hi, double scale_u, double scale_v) {
  constexpr int m = kGradientBoundIntervals;
  double node_max = 0.0;
  for (int i = 0; i <= m; ++i) {
    const double s = s_lo + (s_hi - s_lo) * i / m;
    for (int j = 0; j <= m; ++j) {
      const double t = t_lo + (t_hi - t_lo) * j / m;
      double ds, dt;
      evaluatePlanar(p, s, t, &ds, &dt);
      node_max = std::max(node_max, std::hypot(ds / scale_u, dt / scale_v));
    }
  }
  const double s_max = std::max(std::abs(s_lo), std::abs(s_hi));
  const double t_max = std::max(std::abs(t_lo), std::abs(t_hi));
  const double b_ss = planarDerivativeBound(p, 2, 0, s_max, t_max);
  const double b_st = planarDerivativeBound(p, 1, 1, s_max, t_max);
  const double b_tt = planarDerivativeBound(p, 0, 2, s_max, t_max);
  const double gap_s = (s_hi - s_lo) / (2.0 * m);
  const double gap_t = (t_hi - t_lo) / (2.0 * m);
  const double e_s = (b_ss * gap_s + b_st * gap_t) / scale_u;
  const double e_t = (b_st * gap_s + b_tt * gap_t) / scale_v;
  return node_max + std::hypot(e_s, e_t);
}

double profileSlopeBound(const FacePolynomial& p, double t_lo, double t_hi) {
  constexpr int m = kProfileBoundIntervals;
  double node_max = 0.0;
  for (int i = 0; i <= m; ++i) {
    double d;
    evaluateProfile(p, t_lo + (t_hi - t_lo) * i / m, &d);
    node_max = std::max(node_max, std::abs(d));
  }
  const double t_max = std::max(std::abs(t_lo), std::abs(t_hi));
  return node_max + profileDerivativeBound(p, 2, t_max) * (t_hi - t_lo) / (2.0 * m);
}

std::string_view faceName(PrimitiveType type, int face) {
  static constexpr std::string_view kBox[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  static constexpr std::string_view kPrism[] = {"side0", "side1", "side2", "top", "bottom"};
  static constexpr std::string_view kRound[] = {"lateral", "top", "bottom"};
  if (face < 0 || face >= faceCount(type)) return "?";
  switch (type) {
    case PrimitiveType::kBox:
      return kBox[face];
    case PrimitiveType::kTriangularPrism:
      return kPrism[face];
    case PrimitiveType::kCylinder:
    case PrimitiveType::kTruncatedCone:
      return kRound[face];
  }
  return "?";
}

FaceKind faceKind(PrimitiveType type, int face) {
  const bool round = type == PrimitiveType::kCylinder || type == PrimitiveType::kTruncatedCone;
  return round && face == 0 ? FaceKind::kLateral : FaceKind::kPlanar;
}

FaceFrame faceFrame(const Primitive& p, int face) {
  FaceFrame f;
  const double hz = p.halfHeight();
  switch (p.type) {
    case PrimitiveType::kBox: {
      const glm::dvec3 h = p.halfExtents();
      const int k = face / 2;
      const double sign = face % 2 == 0 ? 1.0 : -1.0;
      f.n = glm::dvec3(0.0);
      f.u = glm::dvec3(0.0);
      f.v = glm::dvec3(0.0);
      f.n[k] = sign;
      f.u[(k + 1) % 3] = 1.0;
      f.v[(k + 2) % 3] = sign;
      f.origin = f.n * h[k];
      f.scale_u = h[(k + 1) % 3];
      f.scale_v = h[(k + 2) % 3];
      break;
    }
    case PrimitiveType::kTriangularPrism: {
      if (face < 3) {
        const glm::dvec2 a = p.corner(face);
        const glm::dvec2 b = p.corner((face + 1) % 3);
        const double len = glm::length(b - a);
        const glm::dvec2 e = (b - a) / len;
        const glm::dvec2 mid = 0.5 * (a + b);
        f.origin = {mid.x, mid.y, 0.0};
        f.u = {e.x, e.y, 0.0};
        f.v = {0.0, 0.0, 1.0};
        f.n = {e.y, -e.x, 0.0};
        f.scale_u = 0.5 * len;
        f.scale_v = hz;
      } else {
        const LocalBox b = localBounds(p);
        const double sign = face == 3 ? 1.0 : -1.0;
        f.origin = {b.center.x, b.center.y, sign * hz};
        f.u = {1.0, 0.0, 0.0};
        f.v = {0.0, sign, 0.0};
        f.n = {0.0, 0.0, sign};
        f.scale_u = b.half.x;
        f.scale_v = b.half.y;
      }
      break;
    }
    case PrimitiveType::kCylinder:
    case PrimitiveType::kTruncatedCone: {
      const double r0 = p.radiusBottom();
      const double r1 = p.radiusTop();
      if (face == 0) {
        f.kind = FaceKind::kLateral;
        f.origin = glm::dvec3(0.0);
        f.scale_v = hz;
        f.base0 = 0.5 * (r0 + r1);
        f.base1 = 0.5 * (r1 - r0);
      } else {
        const double sign = face == 1 ? 1.0 : -1.0;
        const double r = std::max(r0, r1);
        f.origin = {0.0, 0.0, sign * hz};
        f.u = {1.0, 0.0, 0.0};
        f.v = {0.0, sign, 0.0};
        f.n = {0.0, 0.0, sign};
        f.scale_u = r;
        f.scale_v = r;
      }
      break;
    }
  }
  return f;
}

glm::dvec3 faceCoordinates(const FaceFrame& f, const glm::dvec3& local) {
  if (f.kind == FaceKind::kLateral) {
    return {local.z / f.scale_v, std::hypot(local.x, local.y), 0.0};
  }
  const glm::dvec3 d = local - f.origin;
  return {glm::dot(f.u, d) / f.scale_u, glm::dot(f.v, d) / f.scale_v, glm::dot(f.n, d)};
}

double faceOffset(const FaceFrame& f, const FacePolynomial& polynomial, const glm::dvec3& local) {
  const glm::dvec3 c = faceCoordinates(f, local);
  if (f.kind == FaceKind::kLateral) {
    return c.y - (f.base0 + f.base1 * c.x + evaluateProfile(polynomial, c.x, nullptr));
  }
  return c.z - evaluatePlanar(polynomial, c.x, c.y, nullptr, nullptr);
}

}  // namespace coab::implicit
