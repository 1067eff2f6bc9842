// The abstraction geometry G (paper section 3.3.2; DESIGN.md section 4): an ordered list of
// positive and negative subvolumes combined by signed CSG with a blend radius per junction.
//
//   F = F_0                         (element 0 must be positive)
//   positive element s:  F = smin_k(F, F_s)
//   negative element s:  F = smax_k(F, -F_s)
// with k the element's blend radius (0 = sharp union / difference). A mirrored element is a pair:
// the subvolume, then its mirror image x -> F_s(M x) (M the reflection in the element's plane),
// each combined the same way with the same k, the mirror image second. F < 0 inside G.
//
// Blending: the quadratic polynomial smooth minimum (I. Quilez, "Smooth minimum", 2013,
// iquilezles.org/articles/smin):
//     smin_k(a, b) = min(a, b) - h^2 k / 4,   h = max(k - |a - b|, 0) / k      (k > 0)
//     smax_k(a, b) = -smin_k(-a, -b)
// It is C1, equals min(a, b) when |a - b| >= k, and min(a, b) - k/4 <= smin_k <= min(a, b).
// Where |a - b| < k (take a <= b, d = b - a) it is a - (k - d)^2 / (4k), whose partial
// derivatives are (k + d) / (2k) in [1/2, 1] and (k - d) / (2k) in [0, 1/2]: non-negative and
// summing to 1. So smin_k is 1-Lipschitz in the max-norm of (a, b), and
//     |smin_k(a(x), b(x)) - smin_k(a(y), b(y))| <= max(L_a, L_b) |x - y|:
// blending keeps the Lipschitz bound of its inputs, and so does smax_k. The gradient of the blend
// is the convex combination w grad a + (1 - w) grad b with w the first partial.
// Hence L_G = max over the elements of their L_s (subvolume.h), and |F(x)| / L_G never exceeds
// the distance from x to G's surface.
//
// Where the union is blended, G grows beyond its inputs: smin_k(a, b) >= min(a, b) - k / 4 and
// smax_k(a, b) >= max(a, b), so F >= (min over the positive subvolumes of F_s) - (sum of k / 4 over
// the positive junctions), and F_s(x) >= distance(x, B_s) outside the clip box B_s: G lies inside
// the union of the positive elements' clip boxes grown by that sum.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/subvolume.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::implicit {

enum class Sign : std::uint8_t { kPositive = 0, kNegative = 1 };

// The plane n.x = offset (n unit). reflect(x) = x - 2 (n.x - offset) n.
struct MirrorPlane {
  glm::dvec3 normal{1.0, 0.0, 0.0};
  double offset = 0.0;
  glm::dvec3 reflect(const glm::dvec3& x) const;
};

// Bound on blend radii (frame units), as for lengths.
inline constexpr double kMaxBlendRadius = kMaxLength;

struct Element {
  Subvolume subvolume;
  Sign sign = Sign::kPositive;
  double blend_radius = 0.0;  // k of each junction this element makes; 0 = sharp
  bool mirrored = false;      // a mirrored pair: the subvolume and its image in `mirror`
  MirrorPlane mirror;         // used when mirrored; otherwise normal (1, 0, 0), offset 0
};

// validateSubvolume; blend radius finite in [0, kMaxBlendRadius]; a mirror plane with finite
// values, unit normal within kFrameTolerance and |offset| <= kMaxLength; an unmirrored element's
// plane at its default. Errors: kInvalidArgument.
Status validateElement(const Element& element);

// smin_k / smax_k as above (k >= 0; k = 0 is min / max). `weight_a` (may be null) receives the
// partial derivative with respect to a (that with respect to b is 1 - weight_a). Ties at k = 0
// pick a.
double smoothMin(double a, double b, double k, double* weight_a);
double smoothMax(double a, double b, double k, double* weight_a);

struct CompiledElement {
  CompiledSubvolume subvolume;
  Sign sign = Sign::kPositive;
  double blend_radius = 0.0;
  bool mirrored = false;
  MirrorPlane mirror;
};

class AbstractionGeometry {
 public:
  // An empty geometry: F = +infinity everywhere.
  AbstractionGeometry() = default;

  // Validates and compiles the elements. Errors (kInvalidArgument): an invalid element (the
  // message names its index), a first element that is negative.
  static Result<AbstractionGeometry> build(std::span<const Element> elements);

  // F at a world point (+infinity when empty); `gradient` (may be null) receives grad F.
  double evaluate(const glm::dvec3& x, glm::dvec3* gradient = nullptr) const;

  // L_G: the largest Lipschitz bound of the elements (1 when empty). F / L_G is a lower bound of
  // the distance to the surface.
  double lipschitz() const { return lipschitz_; }

  // A world box holding {F <= 0} (see above); empty geometry: min = max = 0.
  const mesh::Aabb& bounds() const { return bounds_; }

  // The sum of k / 4 over the positive junctions: how far blending can grow G beyond its clip
  // boxes.
  double blendGrowth() const { return blend_growth_; }

  std::span<const CompiledElement> elements() const { return elements_; }
  bool empty() const { return elements_.empty(); }

 private:
  std::vector<CompiledElement> elements_;
  double lipschitz_ = 1.0;
  double blend_growth_ = 0.0;
  mesh::Aabb bounds_;
};

}  // namespace coab::implicit
