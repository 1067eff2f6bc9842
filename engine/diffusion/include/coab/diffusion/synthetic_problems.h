// Synthetic boundary conditions shaped like the spectrum builder's (paper 3.3.1): the surface
// cells of an abstraction, matched (T = 0) where influence spheres cover them and unmatched
// (T = 1) elsewhere. Shared by the diffusion tests and `coabstract bench diffusion`, so that both
// measure the same kind of problem.
#pragma once

#include <algorithm>
#include <cmath>
#include <span>

#include "coab/diffusion/grid.h"

namespace coab::diffusion {

// A sphere in cell units: cell (x, y, z) has its center at (x + 0.5, y + 0.5, z + 0.5).
struct CellSphere {
  double x = 0, y = 0, z = 0, r = 0;
};

// Makes Dirichlet every cell whose center lies within half a cell of the surface of the union of
// `surfaces` (|min_s (|c - s| - r_s)| < 0.5): value 0 when the center is strictly inside one of
// the `matched` spheres, else 1. Other cells are left as they are. Nothing is aligned to the
// coarse grids unless the spheres are.
inline void markSphereShells(const GridSpec& g, std::span<const CellSphere> surfaces,
                             std::span<const CellSphere> matched, BoundaryConditions& bc) {
  for (int z = 0; z < g.dims.z; ++z) {
    for (int y = 0; y < g.dims.y; ++y) {
      for (int x = 0; x < g.dims.x; ++x) {
        const double cx = x + 0.5, cy = y + 0.5, cz = z + 0.5;
        double f = 1e30;
        for (const CellSphere& b : surfaces) {
          f = std::min(f, std::sqrt((cx - b.x) * (cx - b.x) + (cy - b.y) * (cy - b.y) +
                                    (cz - b.z) * (cz - b.z)) -
                              b.r);
        }
        if (std::fabs(f) >= 0.5) continue;
        float v = 1.0f;
        for (const CellSphere& p : matched) {
          if ((cx - p.x) * (cx - p.x) + (cy - p.y) * (cy - p.y) + (cz - p.z) * (cz - p.z) <
              p.r * p.r) {
            v = 0.0f;
          }
        }
        bc.setDirichlet(g.index(x, y, z), v);
      }
    }
  }
}

}  // namespace coab::diffusion
