// F_G kept at fixed points and updated one element at a time (the spectrum builder's incremental
// evaluation; geometry.h gives the order and the arithmetic).
//
// G is combined element by element, so F_G after a new element is a function of F_G before it and
// of the element's F_s only: F = smin_k(F, F_s) for a positive element, smax_k(F, -F_s) for a
// negative one, the mirror image second for a mirrored pair. FoldElement does exactly the
// arithmetic of AbstractionGeometry::evaluate, so a value folded element by element from +infinity
// is bit for bit the geometry's.
//
// Besides F, a FieldSample carries g, the gradient norm of the term that defines F at the point,
// folded with the blend's weights (geometry.h: grad = w grad a + (1 - w) grad b). |F| / g is the
// first-order distance to G's surface that the builder compares with R_i and cell sizes: for a
// planar face term it is the exact offset along the face's gradient, and unlike |F| / L_G it is
// not spoiled by one steep face elsewhere in G. g >= 1 (every term of F_s has a gradient of norm
// at least 1: planar faces sqrt(1 + |grad P|^2), profiles sqrt(1 + R'^2), the clip-box distance
// 1), so |F| / g <= |F|.
#pragma once

#include <limits>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/geometry.h"
#include "coab/implicit/subvolume.h"

namespace coab::abstraction {

struct FieldSample {
  double f = std::numeric_limits<double>::infinity();  // F (+infinity: G is empty)
  double g = 1.0;                                      // |grad| of the defining term, >= 1
  // The first-order distance |F| / g to the surface.
  double distance() const { return (f < 0.0 ? -f : f) / g; }
};

// F_s and max(1, |grad F_s|) at a world point.
FieldSample subvolumeSample(const implicit::CompiledSubvolume& subvolume, const glm::dvec3& x);

// One element compiled for folding into cached values.
class FoldElement {
 public:
  // The element's values at a point: its subvolume at x, and at x's mirror image for a mirrored
  // pair (image.f = +infinity otherwise; a reflection keeps |grad|).
  struct Values {
    FieldSample direct;
    FieldSample image;
  };

  // Compiles the element's subvolume. Errors: those of implicit::compileSubvolume.
  static Result<FoldElement> make(const implicit::Element& element);

  Values values(const glm::dvec3& x) const;
  // `current` (F_G before the element at a point) combined with the element's values there, with
  // blend radius `blend` in place of the element's own (for trying radii; 0 = sharp).
  FieldSample combine(FieldSample current, const Values& v, double blend) const;
  // F_G after the element, from F_G before it, at x.
  FieldSample fold(FieldSample current, const glm::dvec3& x) const {
    return combine(current, values(x), blend_);
  }
  // First-order distance to the element's surface (the nearer of a pair) and whether x is inside
  // either half, from one evaluation of each half.
  void contact(const glm::dvec3& x, double& distance, bool& inside) const;

  const implicit::CompiledSubvolume& subvolume() const { return subvolume_; }
  bool mirrored() const { return mirrored_; }

 private:
  implicit::CompiledSubvolume subvolume_;
  implicit::Sign sign_ = implicit::Sign::kPositive;
  double blend_ = 0.0;
  bool mirrored_ = false;
  implicit::MirrorPlane mirror_;
};

}  // namespace coab::abstraction
