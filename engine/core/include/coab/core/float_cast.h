// Doubles to the float32 of GPU buffers and of the kernels' CPU twins.
#pragma once

#include <algorithm>
#include <limits>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace coab {

// float32 of a double, saturated to +-FLT_MAX: a valid but extreme value (a Lipschitz bound of a
// steep face, a far coordinate) stays finite, where a cast out of float's range would be
// undefined behaviour. NaN stays NaN.
inline float toFloat(double x) {
  constexpr double kMax = std::numeric_limits<float>::max();
  return static_cast<float>(std::clamp(x, -kMax, kMax));
}

// (v, w) as a float32 vec4, each component by toFloat.
inline glm::vec4 toFloat4(const glm::dvec3& v, double w) {
  return {toFloat(v.x), toFloat(v.y), toFloat(v.z), toFloat(w)};
}

}  // namespace coab
