// Construction of the coarse operators of the CPU diffusion multigrid (solver.h, cpu_levels.h):
// one coarse z-plane per call, so planes can be built in parallel.
//
// Coarse cell C (children: the existing cells of its 2x2x2 block) is active when a child is.
// For each active child and each of its six faces:
//  - a face to a cell outside the grid is zero-flux: nothing;
//  - a coupling to an active cell of another coarse cell adds to C's coupling in that direction;
//  - (level 0 only) a face to a Dirichlet cell is a leak of 1.
// Then  w_C(dir) = beta * sum of crossing couplings,  leak_C = lambda * sum of children's leaks,
// diag_C = leak_C + sum over the six directions of w_C. Every value is a small dyadic rational
// (integers times powers of 1/2 and 3/2), so it is exact in float and independent of the order
// of the additions: the GPU builds bit-identical coefficients.
#include <array>
#include <cstddef>

#include "coab/diffusion/grid.h"

#include "cpu_levels.h"

namespace coab::diffusion::detail {

namespace {

constexpr int kDirs[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

struct CellSums {
  bool active = false;
  float leak = 0.0f;
  float face[6] = {0, 0, 0, 0, 0, 0};  // crossing couplings per direction (order of kDirs)
};

void store(CoarseLevel& coarse, std::size_t i, const CellSums& s, float lambda) {
  if (!s.active) {
    coarse.diag[i] = coarse.inv_diag[i] = 0.0f;
    coarse.wx[i] = coarse.wy[i] = coarse.wz[i] = coarse.leak[i] = 0.0f;
    return;
  }
  const float leak = lambda * s.leak;
  float sum = 0.0f;
  for (float f : s.face)
    sum += kCouplingScale * f;
  const float diag = leak + sum;
  coarse.leak[i] = leak;
  coarse.wx[i] = kCouplingScale * s.face[0];
  coarse.wy[i] = kCouplingScale * s.face[2];
  coarse.wz[i] = kCouplingScale * s.face[4];
  coarse.diag[i] = diag;
  coarse.inv_diag[i] = diag > 0.0f ? 1.0f / diag : 0.0f;
}

}  // namespace

void buildFromFine(const FineLevel& f, CoarseLevel& coarse, int cz) {
  const Padded& g = f.g;
  const Padded& cg = coarse.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  // Per coarse cell of the row: any free child; Dirichlet faces; crossing free-free faces per
  // direction (order of kDirs). Counted over the fine rows of the 2 x 2 block of rows; ghost
  // cells of the mask are 0, so faces out of the grid count nowhere.
  struct Counts {
    int active, leak, face[6];
  };
  std::array<Counts, kMaxCellsPerAxis> counts;
  for (int cy = 0; cy < cg.ny; ++cy) {
    for (int cx = 0; cx < cg.nx; ++cx)
      counts[cx] = Counts{0, 0, {0, 0, 0, 0, 0, 0}};
    for (int c = 0; c < 2; ++c) {
      const int fz = 2 * cz + c;
      if (fz >= g.nz) continue;
      for (int b = 0; b < 2; ++b) {
        const int fy = 2 * cy + b;
        if (fy >= g.ny) continue;
        const std::uint8_t* m = f.free.data() + g.at(0, fy, fz);
        const int d_row = 6 - (fy == 0) - (fy == g.ny - 1) - (fz == 0) - (fz == g.nz - 1);
        for (int fx = 0; fx < g.nx; ++fx) {
          const int self = m[fx];
          const int xp = m[fx + 1], xm = m[fx - 1], yp = m[fx + px], ym = m[fx - px];
          const int zp = m[fx + pp], zm = m[fx - pp];
          const int d = d_row - (fx == 0) - (fx == g.nx - 1);
          const int odd_x = fx & 1;
          Counts& k = counts[fx >> 1];
          k.active |= self;
          k.leak += self * (d - (xp + xm + yp + ym + zp + zm));
          k.face[0] += self * xp * odd_x;
          k.face[1] += self * xm * (1 - odd_x);
          k.face[2] += self * yp * b;
          k.face[3] += self * ym * (1 - b);
          k.face[4] += self * zp * c;
          k.face[5] += self * zm * (1 - c);
        }
      }
    }
    for (int cx = 0; cx < cg.nx; ++cx) {
      const Counts& k = counts[cx];
      CellSums s;
      s.active = k.active != 0;
      s.leak = static_cast<float>(k.leak);
      for (int d = 0; d < 6; ++d)
        s.face[d] = static_cast<float>(k.face[d]);
      store(coarse, cg.at(cx, cy, cz), s, kLeakFromFine);
    }
  }
}

void buildFromCoarse(const CoarseLevel& c, CoarseLevel& coarse, int cz) {
  const Padded& g = c.g;
  const Padded& cg = coarse.g;
  for (int cy = 0; cy < cg.ny; ++cy) {
    for (int cx = 0; cx < cg.nx; ++cx) {
      CellSums s;
      for (int cc = 0; cc < 2; ++cc) {
        for (int b = 0; b < 2; ++b) {
          for (int a = 0; a < 2; ++a) {
            const int fx = 2 * cx + a, fy = 2 * cy + b, fz = 2 * cz + cc;
            if (fx >= g.nx || fy >= g.ny || fz >= g.nz) continue;
            const std::size_t i = g.at(fx, fy, fz);
            if (c.diag[i] == 0.0f) continue;
            s.active = true;
            s.leak += c.leak[i];
            // Couplings of child i in the order of kDirs; ghosts hold 0.
            const float w[6] = {c.wx[i],        c.wx[i - 1], c.wy[i],
                                c.wy[i - g.px], c.wz[i],     c.wz[i - g.pp]};
            for (int d = 0; d < 6; ++d) {
              if (w[d] == 0.0f) continue;
              const int nx = fx + kDirs[d][0], ny = fy + kDirs[d][1], nz = fz + kDirs[d][2];
              if ((nx >> 1) != cx || (ny >> 1) != cy || (nz >> 1) != cz) s.face[d] += w[d];
            }
          }
        }
      }
      store(coarse, cg.at(cx, cy, cz), s, kLeakCoarse);
    }
  }
}

}  // namespace coab::diffusion::detail
