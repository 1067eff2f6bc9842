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

struct CellSums {
  bool active = false;
  float leak = 0.0f;
  float face[6] = {0, 0, 0, 0, 0, 0};  // crossing couplings: +x, -x, +y, -y, +z, -z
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

COAB_KERNEL void buildFromFine(const FineLevel& f, CoarseLevel& coarse, int cz) {
  const Padded& g = f.g;
  const Padded& cg = coarse.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  // The children of coarse cell X along a fine row are fine cells 2X and 2X + 1 (the second one
  // missing at the end of an odd row: there the loop reads a ghost, whose mask is 0). Per
  // coarse cell, summed over its rows: any free child; Dirichlet faces (in-grid neighbours that
  // are not free); crossing free-free faces per direction (the order of CellSums::face). A child
  // crosses the block's -x face when it is even, +x when odd; the same in y and z by the row's b
  // and c.
  std::array<int, kMaxCellsPerAxis> active, leak, face[6];
  const int cnx = cg.nx;
  for (int cy = 0; cy < cg.ny; ++cy) {
    active.fill(0);
    leak.fill(0);
    for (auto& fc : face)
      fc.fill(0);
    for (int c = 0; c < 2; ++c) {
      const int fz = 2 * cz + c;
      if (fz >= g.nz) continue;
      for (int b = 0; b < 2; ++b) {
        const int fy = 2 * cy + b;
        if (fy >= g.ny) continue;
        const std::uint8_t* m = f.free.data() + g.at(0, fy, fz);
        const int d_row = 6 - (fy == 0) - (fy == g.ny - 1) - (fz == 0) - (fz == g.nz - 1);
        // In-grid neighbours of fine cell fx of this row; ghost cells of the mask are 0, so
        // faces out of the grid count nowhere.
        auto degree = [&](int fx) { return d_row - (fx == 0) - (fx == g.nx - 1); };
        for (int X = 0; X < cnx; ++X) {
          const int f0 = 2 * X, f1 = 2 * X + 1;
          const int s0 = m[f0], s1 = m[f1];  // m[f1] is a ghost (0) past an odd row's end
          const int n0 = m[f0 - 1] + m[f0 + 1] + m[f0 - px] + m[f0 + px] + m[f0 - pp] + m[f0 + pp];
          const int n1 = m[f1 - 1] + m[f1 + 1] + m[f1 - px] + m[f1 + px] + m[f1 - pp] + m[f1 + pp];
          active[X] |= s0 | s1;
          leak[X] += s0 * (degree(f0) - n0) + s1 * (degree(f1) - n1);
          face[0][X] += s1 * m[f1 + 1];
          face[1][X] += s0 * m[f0 - 1];
          const int yp = s0 * m[f0 + px] + s1 * m[f1 + px];
          const int ym = s0 * m[f0 - px] + s1 * m[f1 - px];
          const int zp = s0 * m[f0 + pp] + s1 * m[f1 + pp];
          const int zm = s0 * m[f0 - pp] + s1 * m[f1 - pp];
          face[2][X] += b * yp;
          face[3][X] += (1 - b) * ym;
          face[4][X] += c * zp;
          face[5][X] += (1 - c) * zm;
        }
      }
    }
    for (int cx = 0; cx < cnx; ++cx) {
      CellSums s;
      s.active = active[cx] != 0;
      s.leak = static_cast<float>(leak[cx]);
      for (int d = 0; d < 6; ++d)
        s.face[d] = static_cast<float>(face[d][cx]);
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
            // Couplings of child i, in the order of CellSums::face (ghosts hold 0). The +x face of
            // the child leaves the block when the child is odd in x (a = 1), the -x face when it is
            // even; the same in y (b) and z (cc).
            if (a == 1) s.face[0] += c.wx[i];
            if (a == 0) s.face[1] += c.wx[i - 1];
            if (b == 1) s.face[2] += c.wy[i];
            if (b == 0) s.face[3] += c.wy[i - g.px];
            if (cc == 1) s.face[4] += c.wz[i];
            if (cc == 0) s.face[5] += c.wz[i - g.pp];
          }
        }
      }
      store(coarse, cg.at(cx, cy, cz), s, kLeakCoarse);
    }
  }
}

}  // namespace coab::diffusion::detail
