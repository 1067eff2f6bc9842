// Basic primitives: frames, validation, closed-form volume and area, exact signed distance and
// stratified surface samples (paper section 3.3.1; the primitives are those of the paper's
// candidate pool). See primitive.h for the parametrization of each type.
#include "coab/implicit/primitive.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

namespace coab::implicit {

namespace {

constexpr double kPi = std::numbers::pi;

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, message);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Distance from point p to segment [a, b] in 2D (a zero-length segment is a point).
double segmentDistance(const glm::dvec2& p, const glm::dvec2& a, const glm::dvec2& b) {
  const glm::dvec2 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  double t = len2 > 0.0 ? glm::dot(p - a, ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

double cross2(const glm::dvec2& a, const glm::dvec2& b) {
  return a.x * b.y - a.y * b.x;
}

// Signed distance to a counter-clockwise triangle in 2D (negative inside).
double triangleDistance2d(const glm::dvec2& p, const glm::dvec2& q0, const glm::dvec2& q1,
                          const glm::dvec2& q2) {
  const double d = std::min(
      {segmentDistance(p, q0, q1), segmentDistance(p, q1, q2), segmentDistance(p, q2, q0)});
  const bool inside = cross2(q1 - q0, p - q0) > 0.0 && cross2(q2 - q1, p - q1) > 0.0 &&
                      cross2(q0 - q2, p - q2) > 0.0;
  return inside ? -d : d;
}

// Exact distance of an extrusion: cross-section signed distance d2, slab |z| <= hz.
double extrude(double d2, double z, double hz) {
  const double wx = d2;
  const double wy = std::abs(z) - hz;
  const double outside = std::hypot(std::max(wx, 0.0), std::max(wy, 0.0));
  return std::min(std::max(wx, wy), 0.0) + outside;
}

// Where the samplers below put their samples (local position, local outward normal, area, face):
// the full samples of surfaceSamples, or the positions of surfaceSamplePositions. One sampler
// serves both, so the two sets are the same samples in the same order, bit for bit.
struct FullSink {
  const Frame& frame;
  std::vector<SurfaceSample>& out;
  void add(const glm::dvec3& local_pos, const glm::dvec3& local_normal, double area, int face) {
    out.push_back({frame.toWorld(local_pos), frame.directionToWorld(local_normal), area, face});
  }
};

struct PositionSink {
  const Frame& frame;
  std::vector<glm::dvec4>& out;
  void add(const glm::dvec3& local_pos, const glm::dvec3&, double area, int) {
    out.emplace_back(frame.toWorld(local_pos), area);
  }
};

// Splits `n` samples over a rectangle of sides a (along u) x b (along v) into a grid of square-ish
// cells; returns (nu, nv) with nu * nv >= 1.
std::pair<int, int> gridShape(int n, double a, double b) {
  const double ratio = a / b;
  int nu = std::max(1, static_cast<int>(std::lround(std::sqrt(n * ratio))));
  int nv = std::max(1, static_cast<int>(std::lround(static_cast<double>(n) / nu)));
  return {nu, nv};
}

// Rectangle centred at `c` with unit axes u, v, half sides hu, hv, normal `normal`.
template <typename Sink>
void sampleRectangle(Sink& sink, const glm::dvec3& c, const glm::dvec3& u, const glm::dvec3& v,
                     double hu, double hv, const glm::dvec3& normal, int n, int face) {
  const auto [nu, nv] = gridShape(n, hu, hv);
  const double cell = (2.0 * hu / nu) * (2.0 * hv / nv);
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const double su = -hu + (i + 0.5) * (2.0 * hu / nu);
      const double sv = -hv + (j + 0.5) * (2.0 * hv / nv);
      sink.add(c + su * u + sv * v, normal, cell, face);
    }
  }
}

// Triangle (3D corners) cut into m^2 congruent sub-triangles; one sample at each centroid.
template <typename Sink>
void sampleTriangle(Sink& sink, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
                    const glm::dvec3& normal, int n, int face) {
  const int m = std::max(1, static_cast<int>(std::lround(std::sqrt(static_cast<double>(n)))));
  const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
  const double cell = area / (static_cast<double>(m) * m);
  const glm::dvec3 eu = (b - a) / static_cast<double>(m);
  const glm::dvec3 ev = (c - a) / static_cast<double>(m);
  for (int j = 0; j < m; ++j) {
    for (int i = 0; i + j < m; ++i) {
      const glm::dvec3 p = a + static_cast<double>(i) * eu + static_cast<double>(j) * ev;
      // "Upward" sub-triangle (p, p + eu, p + ev).
      sink.add(p + (eu + ev) / 3.0, normal, cell, face);
      // "Downward" sub-triangle (p + eu, p + eu + ev, p + ev), when inside.
      if (i + j + 1 < m) sink.add(p + (2.0 * eu + 2.0 * ev) / 3.0, normal, cell, face);
    }
  }
}

// Disk of radius r at height z with normal `normal` (+z or -z): m equal-area rings, ring j cut
// into 3 (2j + 1) sectors (cells of about equal area and near-square shape).
template <typename Sink>
void sampleDisk(Sink& sink, double r, double z, const glm::dvec3& normal, int n, int face) {
  if (r <= 0.0) return;
  const int m = std::max(1, static_cast<int>(std::lround(std::sqrt(n / 3.0))));
  for (int j = 0; j < m; ++j) {
    const double r0 = r * static_cast<double>(j) / m;
    const double r1 = r * static_cast<double>(j + 1) / m;
    const int sectors = 3 * (2 * j + 1);
    const double ring_area = kPi * (r1 * r1 - r0 * r0);
    const double rs = std::sqrt(0.5 * (r0 * r0 + r1 * r1));  // splits the ring's area in half
    for (int k = 0; k < sectors; ++k) {
      const double phi = 2.0 * kPi * (k + 0.5) / sectors;
      sink.add({rs * std::cos(phi), rs * std::sin(phi), z}, normal, ring_area / sectors, face);
    }
  }
}

// Lateral surface of a cone frustum (cylinder when r0 == r1), z from -hz (radius r0) to hz (r1):
// a grid in (angle, slant position); each cell's exact area is pi (ra + rb) * band / sectors.
// `trig` holds each sector's cosine and sine (scratch, computed once for all bands).
template <typename Sink>
void sampleLateral(Sink& sink, double r0, double r1, double hz, int n, int face,
                   std::vector<double>& trig) {
  const double slant = std::hypot(r1 - r0, 2.0 * hz);
  const double mean_circumference = kPi * (r0 + r1);
  const auto [nphi, nz] = gridShape(n, mean_circumference, slant);
  // Outward normal of the slanted side in the meridian plane: (2 hz, r0 - r1) / slant.
  const double nr = 2.0 * hz / slant;
  const double nzc = (r0 - r1) / slant;
  trig.resize(2 * static_cast<std::size_t>(nphi));
  for (int i = 0; i < nphi; ++i) {
    const double phi = 2.0 * kPi * (i + 0.5) / nphi;
    trig[2 * static_cast<std::size_t>(i)] = std::cos(phi);
    trig[2 * static_cast<std::size_t>(i) + 1] = std::sin(phi);
  }
  for (int j = 0; j < nz; ++j) {
    const double ta = static_cast<double>(j) / nz;
    const double tb = static_cast<double>(j + 1) / nz;
    const double ra = r0 + (r1 - r0) * ta;
    const double rb = r0 + (r1 - r0) * tb;
    const double band_area = kPi * (ra + rb) * slant / nz;
    const double tm = 0.5 * (ta + tb);
    const double rm = r0 + (r1 - r0) * tm;
    const double zm = -hz + 2.0 * hz * tm;
    for (int i = 0; i < nphi; ++i) {
      const double c = trig[2 * static_cast<std::size_t>(i)];
      const double s = trig[2 * static_cast<std::size_t>(i) + 1];
      sink.add({rm * c, rm * s, zm}, {nr * c, nr * s, nzc}, band_area / nphi, face);
    }
  }
}

double lateralArea(double r0, double r1, double hz) {
  return kPi * (r0 + r1) * std::hypot(r1 - r0, 2.0 * hz);
}

}  // namespace

glm::dvec3 Frame::toLocal(const glm::dvec3& world) const {
  return glm::transpose(axes) * (world - origin);
}

Status validateFrame(const Frame& frame) {
  if (!finite3(frame.origin)) return invalid("frame origin is not finite");
  for (int c = 0; c < 3; ++c) {
    if (!finite3(frame.axes[c])) return invalid("frame axes are not finite");
  }
  if (std::abs(frame.origin.x) > kMaxLength || std::abs(frame.origin.y) > kMaxLength ||
      std::abs(frame.origin.z) > kMaxLength) {
    return invalid("frame origin is beyond " + num(kMaxLength));
  }
  const glm::dmat3 gram = glm::transpose(frame.axes) * frame.axes;
  double worst = 0.0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      worst = std::max(worst, std::abs(gram[i][j] - (i == j ? 1.0 : 0.0)));
  }
  if (!(worst <= kFrameTolerance)) {
    return invalid("frame axes are not orthonormal (|A^T A - I| = " + num(worst) + ", tolerance " +
                   num(kFrameTolerance) + ")");
  }
  if (glm::determinant(frame.axes) <= 0.0) return invalid("frame axes are left-handed");
  return Status::Ok();
}

Frame orthonormalized(const Frame& frame) {
  Frame out = frame;
  glm::dvec3 x = glm::normalize(frame.axes[0]);
  glm::dvec3 y = frame.axes[1] - glm::dot(frame.axes[1], x) * x;
  y = glm::normalize(y);
  out.axes[0] = x;
  out.axes[1] = y;
  out.axes[2] = glm::cross(x, y);
  return out;
}

std::string_view primitiveTypeName(PrimitiveType type) {
  switch (type) {
    case PrimitiveType::kBox:
      return "box";
    case PrimitiveType::kTriangularPrism:
      return "triangular_prism";
    case PrimitiveType::kCylinder:
      return "cylinder";
    case PrimitiveType::kTruncatedCone:
      return "truncated_cone";
  }
  return "?";
}

bool primitiveTypeFromName(std::string_view name, PrimitiveType& type) {
  for (int i = 0; i < kPrimitiveTypeCount; ++i) {
    const auto t = static_cast<PrimitiveType>(i);
    if (primitiveTypeName(t) == name) {
      type = t;
      return true;
    }
  }
  return false;
}

int paramCount(PrimitiveType type) {
  switch (type) {
    case PrimitiveType::kBox:
      return 3;
    case PrimitiveType::kTriangularPrism:
      return 7;
    case PrimitiveType::kCylinder:
      return 2;
    case PrimitiveType::kTruncatedCone:
      return 3;
  }
  return 0;
}

int faceCount(PrimitiveType type) {
  switch (type) {
    case PrimitiveType::kBox:
      return 6;
    case PrimitiveType::kTriangularPrism:
      return 5;
    case PrimitiveType::kCylinder:
    case PrimitiveType::kTruncatedCone:
      return 3;
  }
  return 0;
}

Primitive Primitive::box(const Frame& frame, const glm::dvec3& half_extents) {
  Primitive p;
  p.type = PrimitiveType::kBox;
  p.frame = frame;
  p.params = {half_extents.x, half_extents.y, half_extents.z, 0, 0, 0, 0};
  return p;
}

Primitive Primitive::triangularPrism(const Frame& frame, const std::array<glm::dvec2, 3>& corners,
                                     double half_height) {
  Primitive p;
  p.type = PrimitiveType::kTriangularPrism;
  p.frame = frame;
  p.params = {corners[0].x, corners[0].y, corners[1].x, corners[1].y,
              corners[2].x, corners[2].y, half_height};
  return p;
}

Primitive Primitive::cylinder(const Frame& frame, double radius, double half_height) {
  Primitive p;
  p.type = PrimitiveType::kCylinder;
  p.frame = frame;
  p.params = {radius, half_height, 0, 0, 0, 0, 0};
  return p;
}

Primitive Primitive::truncatedCone(const Frame& frame, double radius_bottom, double radius_top,
                                   double half_height) {
  Primitive p;
  p.type = PrimitiveType::kTruncatedCone;
  p.frame = frame;
  p.params = {radius_bottom, radius_top, half_height, 0, 0, 0, 0};
  return p;
}

glm::dvec3 Primitive::halfExtents() const {
  return {params[0], params[1], params[2]};
}

glm::dvec2 Primitive::corner(int i) const {
  return {params[2 * i], params[2 * i + 1]};
}

double Primitive::halfHeight() const {
  switch (type) {
    case PrimitiveType::kBox:
      return params[2];
    case PrimitiveType::kTriangularPrism:
      return params[6];
    case PrimitiveType::kCylinder:
      return params[1];
    case PrimitiveType::kTruncatedCone:
      return params[2];
  }
  return 0.0;
}

double Primitive::radiusBottom() const {
  return params[0];
}

double Primitive::radiusTop() const {
  return type == PrimitiveType::kTruncatedCone ? params[1] : params[0];
}

Status validatePrimitive(const Primitive& primitive) {
  const int type_index = static_cast<int>(primitive.type);
  if (type_index < 0 || type_index >= kPrimitiveTypeCount) {
    return invalid("primitive type " + std::to_string(type_index) + " is unknown");
  }
  if (Status s = validateFrame(primitive.frame); !s.ok()) return s;
  const int count = paramCount(primitive.type);
  for (int i = 0; i < kMaxParams; ++i) {
    const double v = primitive.params[i];
    if (!std::isfinite(v)) return invalid("param " + std::to_string(i) + " is not finite");
    if (i >= count && v != 0.0) {
      return invalid("param " + std::to_string(i) + " is unused by a " +
                     std::string(primitiveTypeName(primitive.type)) + " and must be 0");
    }
  }
  auto length_ok = [](double v) { return v >= kMinLength && v <= kMaxLength; };
  auto range_text = [] {
    return " (must be in [" + num(kMinLength) + ", " + num(kMaxLength) + "])";
  };
  switch (primitive.type) {
    case PrimitiveType::kBox:
      for (int i = 0; i < 3; ++i) {
        if (!length_ok(primitive.params[i])) {
          return invalid("half extent " + std::to_string(i) + " is " + num(primitive.params[i]) +
                         range_text());
        }
      }
      break;
    case PrimitiveType::kTriangularPrism: {
      if (!length_ok(primitive.params[6])) {
        return invalid("half height is " + num(primitive.params[6]) + range_text());
      }
      double longest2 = 0.0;
      for (int i = 0; i < 3; ++i) {
        const glm::dvec2 q = primitive.corner(i);
        if (std::abs(q.x) > kMaxLength || std::abs(q.y) > kMaxLength) {
          return invalid("triangle corner " + std::to_string(i) + " is beyond " + num(kMaxLength));
        }
        const glm::dvec2 e = primitive.corner((i + 1) % 3) - q;
        const double len = glm::length(e);
        if (!(len >= kMinLength)) {
          return invalid("triangle edge " + std::to_string(i) + " is " + num(len) +
                         " long (at least " + num(kMinLength) + ")");
        }
        longest2 = std::max(longest2, len * len);
      }
      const double twice_area = cross2(primitive.corner(1) - primitive.corner(0),
                                       primitive.corner(2) - primitive.corner(0));
      if (twice_area <= 0.0) return invalid("triangle corners are not counter-clockwise");
      if (0.5 * twice_area <= 1e-6 * longest2) return invalid("triangle is degenerate (too thin)");
      break;
    }
    case PrimitiveType::kCylinder:
      if (!length_ok(primitive.params[0])) {
        return invalid("radius is " + num(primitive.params[0]) + range_text());
      }
      if (!length_ok(primitive.params[1])) {
        return invalid("half height is " + num(primitive.params[1]) + range_text());
      }
      break;
    case PrimitiveType::kTruncatedCone: {
      const double r0 = primitive.params[0];
      const double r1 = primitive.params[1];
      for (int i = 0; i < 2; ++i) {
        const double r = primitive.params[i];
        if (r != 0.0 && !length_ok(r)) {
          return invalid(std::string(i == 0 ? "bottom" : "top") + " radius is " + num(r) +
                         " (must be 0 or in [" + num(kMinLength) + ", " + num(kMaxLength) + "])");
        }
      }
      if (r0 == 0.0 && r1 == 0.0) return invalid("both cone radii are 0");
      if (!length_ok(primitive.params[2])) {
        return invalid("half height is " + num(primitive.params[2]) + range_text());
      }
      break;
    }
  }
  return Status::Ok();
}

LocalBox localBounds(const Primitive& p) {
  switch (p.type) {
    case PrimitiveType::kBox:
      return {glm::dvec3(0.0), p.halfExtents()};
    case PrimitiveType::kTriangularPrism: {
      glm::dvec2 lo = p.corner(0);
      glm::dvec2 hi = p.corner(0);
      for (int i = 1; i < 3; ++i) {
        lo = glm::min(lo, p.corner(i));
        hi = glm::max(hi, p.corner(i));
      }
      const glm::dvec2 c = 0.5 * (lo + hi);
      const glm::dvec2 h = 0.5 * (hi - lo);
      return {{c.x, c.y, 0.0}, {h.x, h.y, p.halfHeight()}};
    }
    case PrimitiveType::kCylinder:
    case PrimitiveType::kTruncatedCone: {
      const double r = std::max(p.radiusBottom(), p.radiusTop());
      return {glm::dvec3(0.0), {r, r, p.halfHeight()}};
    }
  }
  return {};
}

double volume(const Primitive& p) {
  const double hz = p.halfHeight();
  switch (p.type) {
    case PrimitiveType::kBox: {
      const glm::dvec3 h = p.halfExtents();
      return 8.0 * h.x * h.y * h.z;
    }
    case PrimitiveType::kTriangularPrism: {
      const double area = 0.5 * cross2(p.corner(1) - p.corner(0), p.corner(2) - p.corner(0));
      return area * 2.0 * hz;
    }
    case PrimitiveType::kCylinder:
      return kPi * p.radiusBottom() * p.radiusBottom() * 2.0 * hz;
    case PrimitiveType::kTruncatedCone: {
      const double r0 = p.radiusBottom();
      const double r1 = p.radiusTop();
      return kPi * (2.0 * hz) / 3.0 * (r0 * r0 + r0 * r1 + r1 * r1);
    }
  }
  return 0.0;
}

double surfaceArea(const Primitive& p) {
  const double hz = p.halfHeight();
  switch (p.type) {
    case PrimitiveType::kBox: {
      const glm::dvec3 h = p.halfExtents();
      return 8.0 * (h.x * h.y + h.y * h.z + h.x * h.z);
    }
    case PrimitiveType::kTriangularPrism: {
      const double area = 0.5 * cross2(p.corner(1) - p.corner(0), p.corner(2) - p.corner(0));
      double perimeter = 0.0;
      for (int i = 0; i < 3; ++i)
        perimeter += glm::length(p.corner((i + 1) % 3) - p.corner(i));
      return 2.0 * area + perimeter * 2.0 * hz;
    }
    case PrimitiveType::kCylinder: {
      const double r = p.radiusBottom();
      return 2.0 * kPi * r * r + 2.0 * kPi * r * 2.0 * hz;
    }
    case PrimitiveType::kTruncatedCone: {
      const double r0 = p.radiusBottom();
      const double r1 = p.radiusTop();
      return kPi * (r0 * r0 + r1 * r1) + lateralArea(r0, r1, hz);
    }
  }
  return 0.0;
}

double signedDistance(const Primitive& p, const glm::dvec3& world) {
  const glm::dvec3 q = p.frame.toLocal(world);
  const double hz = p.halfHeight();
  switch (p.type) {
    case PrimitiveType::kBox: {
      const glm::dvec3 d = glm::abs(q) - p.halfExtents();
      const glm::dvec3 pos = glm::max(d, glm::dvec3(0.0));
      return glm::length(pos) + std::min(std::max({d.x, d.y, d.z}), 0.0);
    }
    case PrimitiveType::kTriangularPrism: {
      const double d2 = triangleDistance2d({q.x, q.y}, p.corner(0), p.corner(1), p.corner(2));
      return extrude(d2, q.z, hz);
    }
    case PrimitiveType::kCylinder:
      return extrude(std::hypot(q.x, q.y) - p.radiusBottom(), q.z, hz);
    case PrimitiveType::kTruncatedCone: {
      const double r0 = p.radiusBottom();
      const double r1 = p.radiusTop();
      const glm::dvec2 m(std::hypot(q.x, q.y), q.z);
      const glm::dvec2 a(0.0, -hz), b(r0, -hz), c(r1, hz), d(0.0, hz);
      const double dist =
          std::min({segmentDistance(m, a, b), segmentDistance(m, b, c), segmentDistance(m, c, d)});
      const double radius_here = r0 + (r1 - r0) * (q.z + hz) / (2.0 * hz);
      const bool inside = std::abs(q.z) < hz && m.x < radius_here;
      return inside ? -dist : dist;
    }
  }
  return 0.0;
}

bool contains(const Primitive& primitive, const glm::dvec3& world) {
  return signedDistance(primitive, world) < 0.0;
}

namespace {

// The samples of surfaceSamples(p, target_count), in order, into `sink`.
template <typename Sink>
void sampleSurface(const Primitive& p, int target_count, Sink& sink, std::vector<double>& trig) {
  const int faces = faceCount(p.type);
  const int n = std::clamp(target_count, faces, 1000000);
  const double total = surfaceArea(p);
  auto share = [&](double face_area) {
    return std::max(1, static_cast<int>(std::lround(n * face_area / total)));
  };
  const double hz = p.halfHeight();
  switch (p.type) {
    case PrimitiveType::kBox: {
      const glm::dvec3 h = p.halfExtents();
      for (int face = 0; face < 6; ++face) {
        const int k = face / 2;
        const double sign = face % 2 == 0 ? 1.0 : -1.0;
        glm::dvec3 nrm(0.0), u(0.0), v(0.0);
        nrm[k] = sign;
        u[(k + 1) % 3] = 1.0;
        v[(k + 2) % 3] = sign;
        const double hu = h[(k + 1) % 3];
        const double hv = h[(k + 2) % 3];
        sampleRectangle(sink, nrm * h[k], u, v, hu, hv, nrm, share(4.0 * hu * hv), face);
      }
      break;
    }
    case PrimitiveType::kTriangularPrism: {
      for (int i = 0; i < 3; ++i) {
        const glm::dvec2 a = p.corner(i);
        const glm::dvec2 b = p.corner((i + 1) % 3);
        const double len = glm::length(b - a);
        const glm::dvec2 e = (b - a) / len;
        const glm::dvec2 mid = 0.5 * (a + b);
        sampleRectangle(sink, {mid.x, mid.y, 0.0}, {e.x, e.y, 0.0}, {0.0, 0.0, 1.0}, 0.5 * len, hz,
                        {e.y, -e.x, 0.0}, share(len * 2.0 * hz), i);
      }
      const double area = 0.5 * cross2(p.corner(1) - p.corner(0), p.corner(2) - p.corner(0));
      const glm::dvec3 a(p.corner(0), hz), b(p.corner(1), hz), c(p.corner(2), hz);
      sampleTriangle(sink, a, b, c, {0, 0, 1}, share(area), 3);
      const glm::dvec3 z(0.0, 0.0, 2.0 * hz);
      sampleTriangle(sink, a - z, c - z, b - z, {0, 0, -1}, share(area), 4);
      break;
    }
    case PrimitiveType::kCylinder:
    case PrimitiveType::kTruncatedCone: {
      const double r0 = p.radiusBottom();
      const double r1 = p.radiusTop();
      sampleLateral(sink, r0, r1, hz, share(lateralArea(r0, r1, hz)), 0, trig);
      if (r1 > 0.0) sampleDisk(sink, r1, hz, {0, 0, 1}, share(kPi * r1 * r1), 1);
      if (r0 > 0.0) sampleDisk(sink, r0, -hz, {0, 0, -1}, share(kPi * r0 * r0), 2);
      break;
    }
  }
}

}  // namespace

std::vector<SurfaceSample> surfaceSamples(const Primitive& p, int target_count) {
  std::vector<SurfaceSample> out;
  out.reserve(static_cast<std::size_t>(std::clamp(target_count, 1, 1000000)) + 64);
  std::vector<double> trig;
  FullSink sink{p.frame, out};
  sampleSurface(p, target_count, sink, trig);
  return out;
}

void surfaceSamplePositions(const Primitive& p, int target_count, std::vector<glm::dvec4>& out,
                            std::vector<double>& trig_scratch) {
  out.clear();
  PositionSink sink{p.frame, out};
  sampleSurface(p, target_count, sink, trig_scratch);
}

}  // namespace coab::implicit
