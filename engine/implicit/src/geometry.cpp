// The abstraction geometry: signed CSG of subvolumes with the quadratic polynomial smooth minimum
// (I. Quilez, "Smooth minimum", 2013) at each junction, mirrored pairs, the Lipschitz bound and
// the bounding box of G. Definitions and proofs are in geometry.h; implicit_eval.glsl is the GLSL
// twin of AbstractionGeometry::evaluate.
#include "coab/implicit/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <string>

#include <glm/geometric.hpp>

namespace coab::implicit {

namespace {

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, message);
}

glm::dvec3 reflectVector(const MirrorPlane& m, const glm::dvec3& v) {
  return v - 2.0 * glm::dot(m.normal, v) * m.normal;
}

// World AABB of a subvolume's clip box, optionally reflected.
mesh::Aabb clipBoxBounds(const CompiledSubvolume& sv, const MirrorPlane* mirror) {
  mesh::Aabb box;
  box.min = glm::dvec3(std::numeric_limits<double>::infinity());
  box.max = -box.min;
  for (int corner = 0; corner < 8; ++corner) {
    glm::dvec3 local = sv.clip.center;
    for (int k = 0; k < 3; ++k)
      local[k] += ((corner >> k) & 1) ? sv.clip.half[k] : -sv.clip.half[k];
    glm::dvec3 w = sv.frame.toWorld(local);
    if (mirror) w = mirror->reflect(w);
    box.min = glm::min(box.min, w);
    box.max = glm::max(box.max, w);
  }
  return box;
}

}  // namespace

glm::dvec3 MirrorPlane::reflect(const glm::dvec3& x) const {
  return x - 2.0 * (glm::dot(normal, x) - offset) * normal;
}

Status validateElement(const Element& e) {
  COAB_TRY(validateSubvolume(e.subvolume));
  if (e.sign != Sign::kPositive && e.sign != Sign::kNegative) {
    return invalid("sign " + std::to_string(static_cast<int>(e.sign)) + " is unknown");
  }
  if (!std::isfinite(e.blend_radius) || e.blend_radius < 0.0 || e.blend_radius > kMaxBlendRadius) {
    return invalid("blend radius must be finite and in [0, 1e6]");
  }
  const glm::dvec3& n = e.mirror.normal;
  if (e.mirrored) {
    if (!std::isfinite(n.x) || !std::isfinite(n.y) || !std::isfinite(n.z) ||
        !std::isfinite(e.mirror.offset)) {
      return invalid("mirror plane is not finite");
    }
    if (!(std::abs(glm::length(n) - 1.0) <= kFrameTolerance)) {
      return invalid("mirror plane normal is not a unit vector");
    }
    if (std::abs(e.mirror.offset) > kMaxLength) return invalid("mirror plane offset is beyond 1e6");
  } else if (n != glm::dvec3(1.0, 0.0, 0.0) || e.mirror.offset != 0.0) {
    return invalid("an element that is not mirrored must leave its mirror plane at the default");
  }
  return Status::Ok();
}

double smoothMin(double a, double b, double k, double* weight_a) {
  const double diff = std::abs(a - b);
  if (!(k > 0.0) || diff >= k) {
    if (weight_a) *weight_a = a <= b ? 1.0 : 0.0;
    return a <= b ? a : b;
  }
  const double gap = k - diff;  // in (0, k]
  if (a <= b) {
    if (weight_a) *weight_a = (k + diff) / (2.0 * k);
    return a - gap * gap / (4.0 * k);
  }
  if (weight_a) *weight_a = (k - diff) / (2.0 * k);
  return b - gap * gap / (4.0 * k);
}

double smoothMax(double a, double b, double k, double* weight_a) {
  return -smoothMin(-a, -b, k, weight_a);
}

Result<AbstractionGeometry> AbstractionGeometry::build(std::span<const Element> elements) {
  AbstractionGeometry g;
  try {
    g.elements_.reserve(elements.size());
    bool first_box = true;
    for (std::size_t i = 0; i < elements.size(); ++i) {
      const Element& e = elements[i];
      const std::string where = "element " + std::to_string(i);
      if (Status s = validateElement(e); !s.ok()) return s.error().withContext(where);
      if (i == 0 && e.sign != Sign::kPositive) {
        return invalid(where + ": the first element must be positive");
      }
      Result<CompiledSubvolume> sv = compileSubvolume(e.subvolume);
      if (!sv.ok()) return sv.error().withContext(where);
      CompiledElement ce{std::move(sv).value(), e.sign, e.blend_radius, e.mirrored, e.mirror};
      g.lipschitz_ = std::max(g.lipschitz_, ce.subvolume.lipschitz);
      if (e.sign == Sign::kPositive) {
        const int junctions = (i == 0 ? 0 : 1) + (e.mirrored ? 1 : 0);
        g.blend_growth_ += junctions * e.blend_radius / 4.0;
        for (int half = 0; half < (e.mirrored ? 2 : 1); ++half) {
          const mesh::Aabb b = clipBoxBounds(ce.subvolume, half == 1 ? &e.mirror : nullptr);
          if (first_box) {
            g.bounds_ = b;
            first_box = false;
          } else {
            g.bounds_.min = glm::min(g.bounds_.min, b.min);
            g.bounds_.max = glm::max(g.bounds_.max, b.max);
          }
        }
      }
      g.elements_.push_back(std::move(ce));
    }
    g.bounds_.min -= glm::dvec3(g.blend_growth_);
    g.bounds_.max += glm::dvec3(g.blend_growth_);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "abstraction geometry: out of memory");
  }
  return g;
}

double AbstractionGeometry::evaluate(const glm::dvec3& x, glm::dvec3* gradient) const {
  if (elements_.empty()) {
    if (gradient) *gradient = glm::dvec3(0.0);
    return std::numeric_limits<double>::infinity();
  }
  double f = 0.0;
  glm::dvec3 grad(0.0);
  bool first = true;
  for (const CompiledElement& e : elements_) {
    for (int half = 0; half < (e.mirrored ? 2 : 1); ++half) {
      glm::dvec3 g;
      double v;
      if (half == 0) {
        v = evaluateSubvolume(e.subvolume, x, &g);
      } else {
        v = evaluateSubvolume(e.subvolume, e.mirror.reflect(x), &g);
        g = reflectVector(e.mirror, g);  // d/dx F_s(M x) = M^T grad = M grad (M symmetric)
      }
      if (first) {
        f = v;
        grad = g;
        first = false;
        continue;
      }
      double w;
      if (e.sign == Sign::kPositive) {
        f = smoothMin(f, v, e.blend_radius, &w);
        grad = w * grad + (1.0 - w) * g;
      } else {
        f = smoothMax(f, -v, e.blend_radius, &w);
        grad = w * grad - (1.0 - w) * g;
      }
    }
  }
  if (gradient) *gradient = grad;
  return f;
}

}  // namespace coab::implicit
