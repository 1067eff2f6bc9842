// The diffusion voxel grid over a model's bounding box and the checks on grids and boundary
// conditions (see coab/diffusion/grid.h; DESIGN.md section 5, step 2).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>

#include "coab/diffusion/grid.h"

namespace coab::diffusion {

namespace {

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

std::string cellName(const GridSpec& grid, std::size_t i) {
  const std::size_t nx = static_cast<std::size_t>(grid.dims.x);
  const std::size_t ny = static_cast<std::size_t>(grid.dims.y);
  return "cell (" + std::to_string(i % nx) + ", " + std::to_string((i / nx) % ny) + ", " +
         std::to_string(i / (nx * ny)) + ")";
}

}  // namespace

Status validateGrid(const GridSpec& grid) {
  if (!finite3(grid.origin) || !std::isfinite(grid.cell_size) || !(grid.cell_size > 0.0)) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion grid: origin and cell size must be finite, cell size > 0");
  }
  for (int a = 0; a < 3; ++a) {
    if (grid.dims[a] < 1 || grid.dims[a] > kMaxCellsPerAxis) {
      return makeError(ErrorCode::kLimitExceeded,
                       "diffusion grid: " + std::to_string(grid.dims[a]) + " cells on axis " +
                           std::to_string(a) + " (must be in [1, " +
                           std::to_string(kMaxCellsPerAxis) + "])");
    }
  }
  return Status::Ok();
}

Result<GridSpec> makeGrid(const glm::dvec3& bbox_min, const glm::dvec3& bbox_max,
                          int cells_on_longest_axis, double margin) {
  if (!finite3(bbox_min) || !finite3(bbox_max)) {
    return makeError(ErrorCode::kInvalidArgument, "diffusion grid: non-finite bounding box");
  }
  if (!(margin >= 0.0 && margin <= 10.0)) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion grid: margin " + std::to_string(margin) + " (must be in [0, 10])");
  }
  if (cells_on_longest_axis < 1) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion grid: " + std::to_string(cells_on_longest_axis) +
                         " cells on the longest axis (must be >= 1)");
  }
  if (cells_on_longest_axis > kMaxCellsPerAxis) {
    return makeError(ErrorCode::kLimitExceeded,
                     "diffusion grid: " + std::to_string(cells_on_longest_axis) +
                         " cells on the longest axis (at most " + std::to_string(kMaxCellsPerAxis) +
                         ")");
  }
  const glm::dvec3 extent = bbox_max - bbox_min;
  for (int a = 0; a < 3; ++a) {
    if (extent[a] < 0.0) {
      return makeError(ErrorCode::kInvalidArgument,
                       "diffusion grid: bounding box min > max on axis " + std::to_string(a));
    }
  }
  const glm::dvec3 grown = extent * (1.0 + margin);
  const double longest = std::max({grown.x, grown.y, grown.z});
  if (!(longest > 0.0) || !std::isfinite(longest)) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion grid: the bounding box has no extent (or an overflowing one)");
  }
  GridSpec grid;
  grid.cell_size = longest / cells_on_longest_axis;
  for (int a = 0; a < 3; ++a) {
    const double cells = std::ceil(grown[a] / grid.cell_size - 1e-9);
    grid.dims[a] = std::clamp(static_cast<int>(cells), 1, cells_on_longest_axis);
  }
  const glm::dvec3 center = 0.5 * (bbox_min + bbox_max);
  grid.origin = center - 0.5 * grid.extent();
  COAB_TRY(validateGrid(grid));
  return grid;
}

BoundaryConditions BoundaryConditions::allFree(const GridSpec& grid) {
  BoundaryConditions bc;
  bc.mask.assign(grid.cellCount(), 0);
  bc.values.assign(grid.cellCount(), 0.0f);
  return bc;
}

Status validateBoundaryConditions(const GridSpec& grid, const BoundaryConditions& bc) {
  const std::size_t n = grid.cellCount();
  if (bc.mask.size() != n || bc.values.size() != n) {
    return makeError(ErrorCode::kInvalidArgument,
                     "diffusion boundary conditions: mask has " + std::to_string(bc.mask.size()) +
                         " and values " + std::to_string(bc.values.size()) +
                         " entries; the grid has " + std::to_string(n) + " cells");
  }
  // Fast pass: a branch-free scan (it vectorizes) that only says whether a bad cell exists; the
  // loop below then finds the first one for the message. A float is finite when its exponent
  // bits are not all ones.
  const std::uint8_t* mask = bc.mask.data();
  const float* values = bc.values.data();
  std::uint32_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t exponent = std::bit_cast<std::uint32_t>(values[i]) & 0x7f800000u;
    bad |= static_cast<std::uint32_t>(mask[i] != 0) &
           static_cast<std::uint32_t>(exponent == 0x7f800000u);
  }
  if (bad == 0) return Status::Ok();
  for (std::size_t i = 0; i < n; ++i) {
    if (bc.mask[i] != 0 && !std::isfinite(bc.values[i])) {
      return makeError(ErrorCode::kInvalidArgument,
                       "diffusion boundary conditions: " + cellName(grid, i) +
                           " is Dirichlet with a non-finite value");
    }
  }
  return Status::Ok();
}

}  // namespace coab::diffusion
