// Incremental evaluation of the abstraction geometry (incremental_field.h).
#include "coab/abstraction/incremental_field.h"

#include <algorithm>

#include <glm/geometric.hpp>

namespace coab::abstraction {

FieldSample subvolumeSample(const implicit::CompiledSubvolume& subvolume, const glm::dvec3& x) {
  glm::dvec3 grad;
  const double v = implicit::evaluateSubvolume(subvolume, x, &grad);
  return {v, std::max(1.0, glm::length(grad))};
}

Result<FoldElement> FoldElement::make(const implicit::Element& element) {
  Result<implicit::CompiledSubvolume> cs = implicit::compileSubvolume(element.subvolume);
  if (!cs.ok()) return cs.error();
  FoldElement f;
  f.subvolume_ = *cs;
  f.sign_ = element.sign;
  f.blend_ = element.blend_radius;
  f.mirrored_ = element.mirrored;
  f.mirror_ = element.mirror;
  return f;
}

FoldElement::Values FoldElement::values(const glm::dvec3& x) const {
  Values v;
  v.direct = subvolumeSample(subvolume_, x);
  if (mirrored_) v.image = subvolumeSample(subvolume_, mirror_.reflect(x));
  return v;
}

FieldSample FoldElement::combine(FieldSample cur, const Values& v, double blend) const {
  const FieldSample* halves[2] = {&v.direct, &v.image};
  for (int half = 0; half < (mirrored_ ? 2 : 1); ++half) {
    const FieldSample& s = *halves[half];
    if (cur.f == std::numeric_limits<double>::infinity()) {
      if (sign_ == implicit::Sign::kPositive) cur = s;  // the first element is positive
      continue;
    }
    double w = 1.0;  // weight of the current value in the blend
    if (sign_ == implicit::Sign::kPositive) {
      cur.f = implicit::smoothMin(cur.f, s.f, blend, &w);
    } else {
      cur.f = implicit::smoothMax(cur.f, -s.f, blend, &w);
    }
    cur.g = w * cur.g + (1.0 - w) * s.g;
  }
  return cur;
}

void FoldElement::contact(const glm::dvec3& x, double& distance, bool& inside) const {
  const Values v = values(x);
  distance = mirrored_ ? std::min(v.direct.distance(), v.image.distance()) : v.direct.distance();
  inside = v.direct.f < 0.0 || (mirrored_ && v.image.f < 0.0);
}

}  // namespace coab::abstraction
