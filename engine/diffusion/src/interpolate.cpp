// Triquadratic (Lagrange, 3x3x3 cell centers) interpolation of the diffusion field at points
// (see coab/diffusion/interpolate.h). The GPU kernel diffusion_interpolate.comp evaluates the
// same stencil and weights, in double, in the same order.
#include <algorithm>
#include <cmath>
#include <string>

#include "coab/diffusion/interpolate.h"

namespace coab::diffusion {

AxisStencil quadraticStencil(double u, int n) {
  AxisStencil s;
  if (n <= 1) {
    s.first = 0;
    s.w[0] = 1.0;
    return s;
  }
  if (n == 2) {  // linear between the two centers (clamped u in [-1/2, 3/2] extrapolates)
    s.first = 0;
    s.w[0] = 1.0 - u;
    s.w[1] = u;
    return s;
  }
  const int c = std::clamp(static_cast<int>(std::floor(u + 0.5)), 1, n - 2);
  const double t = u - c;
  s.first = c - 1;
  s.w[0] = 0.5 * t * (t - 1.0);
  s.w[1] = (1.0 - t) * (1.0 + t);
  s.w[2] = 0.5 * t * (t + 1.0);
  return s;
}

double interpolateTriquadratic(const GridSpec& grid, std::span<const float> values,
                               const glm::dvec3& point) {
  AxisStencil s[3];
  for (int a = 0; a < 3; ++a) {
    const double u = (point[a] - grid.origin[a]) / grid.cell_size - 0.5;
    const double lo = -0.5, hi = grid.dims[a] - 0.5;
    s[a] = quadraticStencil(std::clamp(u, lo, hi), grid.dims[a]);
  }
  const int kx = std::min(3, grid.dims.x), ky = std::min(3, grid.dims.y),
            kz = std::min(3, grid.dims.z);
  double sum = 0.0;
  for (int k = 0; k < kz; ++k) {
    double plane = 0.0;
    for (int j = 0; j < ky; ++j) {
      const std::size_t row = grid.index(s[0].first, s[1].first + j, s[2].first + k);
      double line = 0.0;
      for (int i = 0; i < kx; ++i)
        line += s[0].w[i] * static_cast<double>(values[row + i]);
      plane += s[1].w[j] * line;
    }
    sum += s[2].w[k] * plane;
  }
  return sum;
}

Status interpolateTriquadratic(const GridSpec& grid, std::span<const float> values,
                               std::span<const glm::dvec3> points, std::span<double> out) {
  if (values.size() != grid.cellCount()) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion interpolation: " + std::to_string(values.size()) +
                         " values for a grid of " + std::to_string(grid.cellCount()) + " cells");
  }
  if (out.size() != points.size()) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion interpolation: " + std::to_string(points.size()) +
                         " points but room for " + std::to_string(out.size()) + " results");
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::dvec3& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return makeError(ErrorCode::kInvalidArgument,
                       "diffusion interpolation: point " + std::to_string(i) + " is not finite");
    }
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    out[i] = interpolateTriquadratic(grid, values, points[i]);
  }
  return Status::Ok();
}

}  // namespace coab::diffusion
