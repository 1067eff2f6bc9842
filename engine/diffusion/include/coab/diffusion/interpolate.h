// Triquadratic interpolation of a cell-centered grid field at arbitrary points (paper section
// 3.3.1: "T_i for each vertex of the model is then determined from the resulting diffusion map
// with quadratic interpolation"; DESIGN.md section 5, step 4).
//
// Definition, per axis (the 3D weights are the products): with u = (p - origin) / h - 1/2 the
// point in cell-center coordinates (cell c's center at u = c), the stencil is the three centers
// c - 1, c, c + 1 around c = round(u) clamped to [1, n - 2], and the weights are the Lagrange
// quadratic basis at t = u - c: L-(t) = t (t - 1) / 2, L0(t) = 1 - t^2, L+(t) = t (t + 1) / 2.
// The interpolant is therefore exact (up to rounding) for any field that is a polynomial of
// degree <= 2 in each coordinate, and equals the cell value at a cell center. An axis with 2
// cells uses linear interpolation, one with 1 cell the constant. Points outside the grid box are
// first clamped onto it (vertices lie inside the grown box by construction).
#pragma once

#include <span>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/diffusion/grid.h"

namespace coab::diffusion {

// Stencil of one axis: first cell index and the three weights (unused ones are zero).
struct AxisStencil {
  int first = 0;
  double w[3] = {0.0, 0.0, 0.0};
};

// The axis stencil for coordinate u (cell-center units, already clamped to [-1/2, n - 1/2]) on
// an axis of n >= 1 cells.
AxisStencil quadraticStencil(double u, int n);

// T at one point. `values` must hold grid.cellCount() entries (checked by the batch form only).
double interpolateTriquadratic(const GridSpec& grid, std::span<const float> values,
                               const glm::dvec3& point);

// T at many points. Errors: kInvalidArgument (values.size() != cellCount, out.size() !=
// points.size(), a non-finite point, named by index).
Status interpolateTriquadratic(const GridSpec& grid, std::span<const float> values,
                               std::span<const glm::dvec3> points, std::span<double> out);

}  // namespace coab::diffusion
