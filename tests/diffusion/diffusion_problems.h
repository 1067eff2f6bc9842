// Boundary-condition generators shared by the diffusion tests (CPU and GPU), and an independent
// residual check. Cell (x, y, z) has its center at (x + 0.5, y + 0.5, z + 0.5) in cell units.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "coab/diffusion/grid.h"
#include "coab/diffusion/synthetic_problems.h"

namespace coab::diffusion::testing {

// A cubic-cell grid of unit cells at the origin.
inline GridSpec unitGrid(int nx, int ny, int nz) {
  GridSpec g;
  g.dims = {nx, ny, nz};
  g.cell_size = 1.0;
  return g;
}

// Each cell Dirichlet with probability `fraction`, value 0 or 1 at random.
inline BoundaryConditions randomMask(const GridSpec& g, double fraction, unsigned seed) {
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < g.cellCount(); ++i) {
    if (u(rng) < fraction) bc.setDirichlet(i, u(rng) < 0.5 ? 0.0f : 1.0f);
  }
  return bc;
}

// The use case of the spectrum builder: the one-cell-thick surface of a union of random spheres
// (cells whose center is within half a cell of the surface), matched (0) inside random patches
// and unmatched (1) elsewhere. Nothing is aligned to the coarse grids.
inline BoundaryConditions sphereShells(const GridSpec& g, unsigned seed) {
  BoundaryConditions bc = BoundaryConditions::allFree(g);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double n = std::min({g.dims.x, g.dims.y, g.dims.z});
  std::vector<CellSphere> balls, patches;
  for (int k = 0; k < 5; ++k) {
    balls.push_back({g.dims.x * (0.3 + 0.4 * u(rng)), g.dims.y * (0.3 + 0.4 * u(rng)),
                     g.dims.z * (0.3 + 0.4 * u(rng)), n * (0.1 + 0.12 * u(rng))});
  }
  for (int k = 0; k < 8; ++k) {
    patches.push_back(
        {g.dims.x * u(rng), g.dims.y * u(rng), g.dims.z * u(rng), n * (0.1 + 0.2 * u(rng))});
  }
  markSphereShells(g, balls, patches, bc);
  return bc;
}

// ||b - A T|| / ||b|| over the free cells, in double, from the returned float values: the
// definition in coab/diffusion/solver.h, computed here without any solver code.
inline double relativeResidual(const GridSpec& g, const BoundaryConditions& bc,
                               const std::vector<float>& t) {
  double rr = 0.0, bb = 0.0;
  for (int z = 0; z < g.dims.z; ++z) {
    for (int y = 0; y < g.dims.y; ++y) {
      for (int x = 0; x < g.dims.x; ++x) {
        const std::size_t i = g.index(x, y, z);
        if (bc.mask[i] != 0) continue;
        double res = 0.0, b = 0.0;
        const int nb[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z},
                              {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
        for (const auto& q : nb) {
          if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= g.dims.x || q[1] >= g.dims.y ||
              q[2] >= g.dims.z) {
            continue;
          }
          const std::size_t j = g.index(q[0], q[1], q[2]);
          res += static_cast<double>(t[j]) - static_cast<double>(t[i]);
          if (bc.mask[j] != 0) b += bc.values[j];
        }
        rr += res * res;
        bb += b * b;
      }
    }
  }
  return bb > 0.0 ? std::sqrt(rr / bb) : 0.0;
}

}  // namespace coab::diffusion::testing
