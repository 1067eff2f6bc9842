// Synthetic scoring inputs (paper 3.3.1, eq. 2 and 3): points on the faces of boxes and random
// candidate primitives. Shared by the scoring tests and `coabstract bench scoring`, so both
// measure the same kind of problem. Deterministic: everything comes from the caller's Rng, in a
// fixed order of draws.
#pragma once

#include <cmath>
#include <cstddef>
#include <numbers>
#include <span>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "coab/core/random.h"
#include "coab/implicit/primitive.h"

namespace coab::abstraction {

// An axis-aligned box: centre and half extents.
struct SyntheticBox {
  glm::dvec3 center{0.0};
  glm::dvec3 half{0.0};
};

// Area-uniform random points on the faces of a set of boxes (each box's six faces, overlaps
// between boxes not removed). Face f of box b is index 6 b + f; f / 2 is the axis, even f the +
// side.
class BoxSurfaceSampler {
 public:
  explicit BoxSurfaceSampler(std::span<const SyntheticBox> boxes)
      : boxes_(boxes.begin(), boxes.end()) {
    for (const SyntheticBox& b : boxes_) {
      for (int f = 0; f < 6; ++f) {
        const int k = f / 2;
        face_area_.push_back(4.0 * b.half[(k + 1) % 3] * b.half[(k + 2) % 3]);
        total_ += face_area_.back();
      }
    }
  }

  // One point: three draws (the face by area, then the two coordinates on it). `box`, when not
  // null, receives the index of the point's box.
  glm::dvec3 sample(Rng& rng, std::size_t* box = nullptr) const {
    double pick = rng.uniform() * total_;
    std::size_t f = 0;
    while (f + 1 < face_area_.size() && pick >= face_area_[f])
      pick -= face_area_[f++];
    const SyntheticBox& b = boxes_[f / 6];
    const int k = static_cast<int>(f % 6) / 2;
    glm::dvec3 x;
    x[k] = (f % 2 == 0 ? 1.0 : -1.0) * b.half[k];
    x[(k + 1) % 3] = rng.uniform(-1.0, 1.0) * b.half[(k + 1) % 3];
    x[(k + 2) % 3] = rng.uniform(-1.0, 1.0) * b.half[(k + 2) % 3];
    if (box) *box = f / 6;
    return b.center + x;
  }

  const std::vector<SyntheticBox>& boxes() const { return boxes_; }

 private:
  std::vector<SyntheticBox> boxes_;
  std::vector<double> face_area_;  // 6 per box
  double total_ = 0.0;
};

// A uniformly random rotation at `origin`: Shoemake's uniform unit quaternion (1992), three draws.
inline implicit::Frame randomFrame(const glm::dvec3& origin, Rng& rng) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const double u1 = rng.uniform(), u2 = rng.uniform() * kTwoPi, u3 = rng.uniform() * kTwoPi;
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double x = a * std::sin(u2), y = a * std::cos(u2), z = b * std::sin(u3),
               w = b * std::cos(u3);
  implicit::Frame f;
  f.origin = origin;
  f.axes[0] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w)};
  f.axes[1] = {2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w)};
  f.axes[2] = glm::cross(f.axes[0], f.axes[1]);
  return implicit::orthonormalized(f);
}

// A random valid primitive of type `type` (0 box, 1 triangular prism, 2 cylinder, 3 truncated
// cone, 30% of them pointed) at `at`, random orientation, every size (half extent, radius, half
// height, the prism's circumradius) uniform in [min_half, max_half]; invalid draws are drawn
// again.
inline implicit::Primitive randomPrimitive(int type, const glm::dvec3& at, double min_half,
                                           double max_half, Rng& rng) {
  using implicit::Primitive;
  auto size = [&] { return rng.uniform(min_half, max_half); };
  for (;;) {
    const implicit::Frame f = randomFrame(at, rng);
    Primitive p;
    switch (type) {
      case 0:
        p = Primitive::box(f, {size(), size(), size()});
        break;
      case 1: {
        const double s = size();
        const double t0 = rng.uniform() * 2.0 * std::numbers::pi;
        const double t1 = t0 + rng.uniform(0.5, 2.5), t2 = t1 + rng.uniform(0.5, 2.5);
        auto corner = [&](double t) { return glm::dvec2(std::cos(t), std::sin(t)) * s; };
        p = Primitive::triangularPrism(f, {corner(t0), corner(t1), corner(t2)}, size());
        break;
      }
      case 2:
        p = Primitive::cylinder(f, size(), size());
        break;
      default:
        p = Primitive::truncatedCone(f, size(), rng.uniform() < 0.3 ? 0.0 : size(), size());
        break;
    }
    if (implicit::validatePrimitive(p).ok()) return p;
  }
}

}  // namespace coab::abstraction
