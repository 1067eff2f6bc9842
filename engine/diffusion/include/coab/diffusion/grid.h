// The voxel grid of the volumetric diffusion (paper section 3.3.1; DESIGN.md section 5, step 2)
// and its boundary conditions.
//
// Cells are cubes of side `cell_size`; cell (x, y, z) spans origin + h * [x, x+1] x [y, y+1] x
// [z, z+1] and its value lives at its center. Linear index: x + nx * (y + ny * z) (x fastest).
// A cell is free (its value is solved for) or Dirichlet (its value is given). The outer faces
// of the grid are zero-flux (Neumann) boundaries.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"

namespace coab::diffusion {

// Most cells per axis the engine accepts (the paper-scale default is 64; 256 is the top of the
// documented range, and 256^3 cells is the size the GPU bindings are planned for).
inline constexpr int kMaxCellsPerAxis = 256;

struct GridSpec {
  glm::dvec3 origin{0.0};  // minimum corner of the grid box
  double cell_size = 1.0;  // h > 0
  glm::ivec3 dims{1};      // cells per axis, each in [1, kMaxCellsPerAxis]

  std::size_t cellCount() const {
    return static_cast<std::size_t>(dims.x) * static_cast<std::size_t>(dims.y) *
           static_cast<std::size_t>(dims.z);
  }
  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(dims.x) *
               (static_cast<std::size_t>(y) + static_cast<std::size_t>(dims.y) * z);
  }
  glm::dvec3 cellCenter(int x, int y, int z) const {
    return origin + cell_size * (glm::dvec3(x, y, z) + 0.5);
  }
  glm::dvec3 extent() const { return cell_size * glm::dvec3(dims); }
};

// Checks that dims are in [1, kMaxCellsPerAxis] and origin / cell_size are finite with h > 0.
// Errors: kInvalidArgument (non-finite or non-positive values), kLimitExceeded (dims).
Status validateGrid(const GridSpec& grid);

// The grid of the paper's diffusion over a bounding box: the box is grown by `margin` of its
// extent on every axis (0.05: 5%, split evenly between the two sides), the longest grown axis
// gets `cells_on_longest_axis` cells, the others ceil(grown extent / h) cells (at least 1), and
// the grid is centered on the box (so it covers the grown box; the short axes overhang it by
// less than one cell). A flat axis (zero extent) gets one cell.
// Errors: kInvalidArgument (non-finite corners, min > max on an axis, a zero-size box on every
// axis, margin not in [0, 10], cells_on_longest_axis < 1), kLimitExceeded
// (cells_on_longest_axis > kMaxCellsPerAxis).
Result<GridSpec> makeGrid(const glm::dvec3& bbox_min, const glm::dvec3& bbox_max,
                          int cells_on_longest_axis = 64, double margin = 0.05);

// Which cells are Dirichlet and their values; one entry per cell, in the grid's linear order.
//   mask[i] == 0: free cell (values[i] is ignored); mask[i] != 0: Dirichlet cell, T = values[i].
// The paper uses the values 0 (matched surface cells) and 1 (unmatched); the solver takes any
// finite values, and by the maximum principle the solution stays within their range.
struct BoundaryConditions {
  std::vector<std::uint8_t> mask;
  std::vector<float> values;

  // All cells free, values 0.
  static BoundaryConditions allFree(const GridSpec& grid);
  void setDirichlet(std::size_t index, float value) {
    mask[index] = 1;
    values[index] = value;
  }
};

// Checks sizes against the grid (both must equal cellCount()) and that every Dirichlet value is
// finite. Errors: kInvalidArgument naming the first bad cell by its (x, y, z).
Status validateBoundaryConditions(const GridSpec& grid, const BoundaryConditions& bc);

}  // namespace coab::diffusion
