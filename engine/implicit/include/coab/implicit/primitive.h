// Basic volumetric primitives (paper section 3.3.1): rectangular prism (box), triangular prism,
// cylinder and truncated cone, each placed by an oriented frame.
//
// Every primitive is described in its local frame, where its axis (the extrusion or revolution
// axis) is local z and it spans z in [-half_height, +half_height]:
//
//   type              params (the order of Primitive::params and of the file formats)
//   kBox              [hx, hy, hz]                      half extents along local x, y, z
//   kTriangularPrism  [x0, y0, x1, y1, x2, y2, hz]      triangle corners in the local xy plane
//                                                       (counter-clockwise seen from +z), hz
//   kCylinder         [r, hz]                           radius, half height
//   kTruncatedCone    [r_bottom, r_top, hz]             radius at z = -hz, at z = +hz (one may be
//   0)
//
// Everything here is exact and in double precision: volumes and areas in closed form, the
// Euclidean signed distance to the surface, and a deterministic stratified set of surface samples
// whose areas sum to the surface area.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "coab/core/result.h"

namespace coab::implicit {

// A right-handed orthonormal frame: world = origin + axes * local. The columns of `axes` are the
// local x, y and z axes in world coordinates.
struct Frame {
  glm::dvec3 origin{0.0};
  glm::dmat3 axes{1.0};

  glm::dvec3 toLocal(const glm::dvec3& world) const;
  glm::dvec3 toWorld(const glm::dvec3& local) const { return origin + axes * local; }
  glm::dvec3 directionToWorld(const glm::dvec3& local) const { return axes * local; }
};

// Largest deviation |A^T A - I| (any entry) a stored frame may have: float32 storage leaves about
// 1e-7, so 1e-5 accepts every frame written by the engine and rejects anything not a rotation.
inline constexpr double kFrameTolerance = 1e-5;

// Ok when every number is finite, the axes are orthonormal within kFrameTolerance and right-handed
// (determinant > 0). Errors (kInvalidArgument) say which check failed.
Status validateFrame(const Frame& frame);

// The nearest exact rotation to a frame that passed validateFrame (modified Gram-Schmidt on the
// columns in the order x, y, z; z is then x cross y). Evaluators use it so that the local
// transform is an isometry, which the Lipschitz bounds rely on.
Frame orthonormalized(const Frame& frame);

enum class PrimitiveType : std::uint8_t {
  kBox = 0,
  kTriangularPrism = 1,
  kCylinder = 2,
  kTruncatedCone = 3,
};
inline constexpr int kPrimitiveTypeCount = 4;
inline constexpr int kMaxParams = 7;
inline constexpr int kMaxFaces = 6;

// "box", "triangular_prism", "cylinder", "truncated_cone".
std::string_view primitiveTypeName(PrimitiveType type);
// Inverse of primitiveTypeName; false when `name` is none of them.
bool primitiveTypeFromName(std::string_view name, PrimitiveType& type);

int paramCount(PrimitiveType type);  // 3, 7, 2, 3
int faceCount(PrimitiveType type);   // 6, 5, 3, 3 (see face.h for the face order)

// Lower bound on lengths (half extents, radii, half heights, triangle edges), in frame units: the
// engine works in a frame whose bounding-box diagonal is 1, so anything under 1e-6 of it is a
// degenerate primitive. The upper bound keeps every computed quantity far from overflow.
inline constexpr double kMinLength = 1e-6;
inline constexpr double kMaxLength = 1e6;

struct Primitive {
  PrimitiveType type = PrimitiveType::kBox;
  Frame frame;
  std::array<double, kMaxParams> params{};  // paramCount(type) used, the rest zero

  static Primitive box(const Frame& frame, const glm::dvec3& half_extents);
  static Primitive triangularPrism(const Frame& frame, const std::array<glm::dvec2, 3>& corners,
                                   double half_height);
  static Primitive cylinder(const Frame& frame, double radius, double half_height);
  static Primitive truncatedCone(const Frame& frame, double radius_bottom, double radius_top,
                                 double half_height);

  // Accessors; each is meaningful only for the types named.
  glm::dvec3 halfExtents() const;  // kBox
  glm::dvec2 corner(int i) const;  // kTriangularPrism, i in 0..2
  double halfHeight() const;       // every type (the box's hz)
  double radiusBottom() const;     // kCylinder (its radius), kTruncatedCone
  double radiusTop() const;        // kCylinder (its radius), kTruncatedCone
};

// Ok when the frame is valid, every used param is finite, lengths are in [kMinLength, kMaxLength]
// (a cone may have one zero radius, not two), unused params are zero, and a triangle is
// counter-clockwise with area > 1e-6 * (longest edge)^2 and edges >= kMinLength.
// Errors: kInvalidArgument naming the parameter.
Status validatePrimitive(const Primitive& primitive);

// An axis-aligned box in the primitive's local frame.
struct LocalBox {
  glm::dvec3 center{0.0};
  glm::dvec3 half{0.0};
};

// The smallest local axis-aligned box holding the primitive (for a cone: the larger radius).
LocalBox localBounds(const Primitive& primitive);

// Closed forms (volume in frame units^3, area in frame units^2).
double volume(const Primitive& primitive);
double surfaceArea(const Primitive& primitive);

// The exact Euclidean distance from `world` to the primitive's surface, negative inside.
//  - box: the classic box distance (outside: length of the positive part of |p| - h; inside:
//    the largest component of |p| - h);
//  - triangular prism and cylinder: the 2D signed distance d to the cross-section combined with
//    the z slab as for any extrusion: with w = (d, |z| - hz), min(max(w), 0) + |max(w, 0)|;
//  - truncated cone: the 2D distance, in the meridian half-plane (rho, z), to the three boundary
//    segments (bottom cap, slant, top cap) of the cross-section trapezoid. The nearest surface
//    point of a solid of revolution lies in the meridian half-plane of the query point, so this
//    is the 3D distance.
double signedDistance(const Primitive& primitive, const glm::dvec3& world);

// signedDistance < 0.
bool contains(const Primitive& primitive, const glm::dvec3& world);

struct SurfaceSample {
  glm::dvec3 position{0.0};  // world
  glm::dvec3 normal{0.0};    // world, unit, outward
  double area = 0.0;         // the surface area this sample stands for
  int face = 0;              // face index (face.h order)
};

// A fixed stratified set of about `target_count` surface samples (at least one on each face of
// nonzero area; a cone's zero-radius cap has none):
// each face gets a share of the count proportional to its area and is cut into cells of equal
// parameter size (rectangles: a grid; triangles: m^2 congruent sub-triangles; disks: equal-area
// rings cut into sectors; lateral faces: a (angle, height) grid). Each sample sits in its cell
// and carries the cell's exact area, so the areas sum to surfaceArea() up to rounding.
// Deterministic: the same primitive and count give the same samples. target_count is clamped to
// [faceCount, 1,000,000].
std::vector<SurfaceSample> surfaceSamples(const Primitive& primitive, int target_count);

// The same samples as surfaceSamples(primitive, target_count), in the same order and bit for bit,
// without normals or faces: xyz = world position, w = area. For hot loops (candidate scoring):
// `out` is cleared first and its storage reused; `trig_scratch` is scratch storage.
void surfaceSamplePositions(const Primitive& primitive, int target_count,
                            std::vector<glm::dvec4>& out, std::vector<double>& trig_scratch);

}  // namespace coab::implicit
