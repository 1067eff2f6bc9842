// Grid transfers of the CPU diffusion multigrid: trilinear prolongation of a coarse correction
// and its exact transpose, the restriction of a residual (see cpu_levels.h, solver.h).
//
// Cell-centered trilinear weights, per axis: fine cell f lies in coarse cell c = f / 2 and next
// to coarse cell c + s, s = +1 for odd f, -1 for even f; its weights are 3/4 on c and 1/4 on
// c + s, where c + s outside the coarse grid is clamped to c (the zero-flux face: the coarse
// field is extended by its boundary value). Prolongation, in this order (coab_shaders/
// diffusion.h; the GPU kernel evaluates the same expression):
//   v(X) = 3/4 (3/4 e(X, Y0, Z0) + 1/4 e(X, Y1, Z0)) + 1/4 (3/4 e(X, Y0, Z1) + 1/4 e(X, Y1, Z1))
//   fine += 3/4 v(X0) + 1/4 v(X1).
// Restriction adds 3/4 or 1/4 per axis of each fine residual into the same coarse cells, i.e. the
// transpose. The restriction here scatters row by row; the GPU gathers, so the order of the
// additions (and the last bit of a coarse right-hand side) may differ.
#include <algorithm>
#include <array>
#include <cstddef>

#include "coab/diffusion/grid.h"
#include "cpu_levels.h"

namespace coab::diffusion::detail {

namespace {

constexpr float kNear = 0.75f;
constexpr float kFar = 0.25f;

struct AxisPair {
  int c0, c1;
};

AxisPair axisPair(int f, int coarse_n) {
  const int c0 = f >> 1;
  const int c1 = std::clamp(c0 + ((f & 1) != 0 ? 1 : -1), 0, coarse_n - 1);
  return {c0, c1};
}

// Adds the residual row `s` (fine row y of fine plane z) into the coarse right-hand side: first
// along x, t(X) = sum over f of w(f, X) s[f] in the order f = 2X - 1 .. 2X + 2 (weights 1/4, 3/4,
// 3/4, 1/4 inside, folded by the clamp at the ends), then t scaled by the y and z weights into the
// (up to) four coarse rows it touches.
COAB_KERNEL void restrictRow(const float* s, int nx, int y, int z, CoarseLevel& next) {
  const Padded& cg = next.g;
  const int cnx = cg.nx;
  std::array<float, kMaxCellsPerAxis> t;
  auto generic = [&](int X) {
    float acc = 0.0f;
    for (int f = 2 * X - 1; f <= 2 * X + 2; ++f) {
      if (f < 0 || f >= nx) continue;
      const AxisPair a = axisPair(f, cnx);
      const float w = (a.c0 == X ? kNear : 0.0f) + (a.c1 == X ? kFar : 0.0f);
      acc += w * s[f];
    }
    return acc;
  };
  // X in [1, last_plain] has all four fine cells inside and no folding.
  const int last_plain = (nx - 3) / 2;
  t[0] = generic(0);
  for (int X = 1; X <= last_plain; ++X) {
    t[X] = kFar * s[2 * X - 1] + kNear * s[2 * X] + kNear * s[2 * X + 1] + kFar * s[2 * X + 2];
  }
  for (int X = std::max(1, last_plain + 1); X < cnx; ++X)
    t[X] = generic(X);
  const AxisPair ay = axisPair(y, cg.ny);
  const AxisPair az = axisPair(z, cg.nz);
  const int ys[2] = {ay.c0, ay.c1};
  const int zs[2] = {az.c0, az.c1};
  const float w[2] = {kNear, kFar};
  for (int c = 0; c < 2; ++c) {
    for (int b = 0; b < 2; ++b) {
      float* __restrict row = next.r.data() + cg.at(0, ys[b], zs[c]);
      const float wyz = w[b] * w[c];
      for (int X = 0; X < cnx; ++X)
        row[X] += wyz * t[X];
    }
  }
}

// The coarse correction interpolated in y and z for fine row (y, z): v(X), X in [0, NX).
COAB_KERNEL void prolongRow(const CoarseLevel& next, int y, int z,
                            std::array<float, kMaxCellsPerAxis + 2>& v) {
  const Padded& cg = next.g;
  const AxisPair ay = axisPair(y, cg.ny);
  const AxisPair az = axisPair(z, cg.nz);
  const float* __restrict e00 = next.e.data() + cg.at(0, ay.c0, az.c0);
  const float* __restrict e10 = next.e.data() + cg.at(0, ay.c1, az.c0);
  const float* __restrict e01 = next.e.data() + cg.at(0, ay.c0, az.c1);
  const float* __restrict e11 = next.e.data() + cg.at(0, ay.c1, az.c1);
  float* __restrict out = v.data() + 1;  // v[0] and v[NX + 1] replicate the ends (the clamp)
  for (int X = 0; X < cg.nx; ++X) {
    out[X] = kNear * (kNear * e00[X] + kFar * e10[X]) + kFar * (kNear * e01[X] + kFar * e11[X]);
  }
  v[0] = out[0];
  v[cg.nx + 1] = out[cg.nx - 1];
}

// The prolongation of a fine row: add[x] = 3/4 v(X0) + 1/4 v(X1), X0 = x / 2, X1 = X0 - 1 for
// even x and X0 + 1 for odd x (clamped: the replicated ends of v).
COAB_KERNEL void prolongAdds(const std::array<float, kMaxCellsPerAxis + 2>& v, int nx,
                             std::array<float, kMaxCellsPerAxis + 2>& add) {
  const float* __restrict vv = v.data() + 1;
  float* __restrict a = add.data();
  const int even = (nx + 1) / 2, odd = nx / 2;
  for (int X = 0; X < even; ++X)
    a[2 * X] = kNear * vv[X] + kFar * vv[X - 1];
  for (int X = 0; X < odd; ++X)
    a[2 * X + 1] = kNear * vv[X] + kFar * vv[X + 1];
}

}  // namespace

COAB_KERNEL void fineResidualRestrict(const FineLevel& f, CoarseLevel& coarse, int z) {
  const Padded& g = f.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  std::array<float, kMaxCellsPerAxis> s;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const std::uint8_t* __restrict m = f.free.data() + base;
    const float* __restrict r = f.r.data() + base;
    const float* __restrict zv = f.z.data() + base;
    const int d = 6 - (y == 0) - (y == g.ny - 1) - (z == 0) - (z == g.nz - 1);
    const int nx = g.nx;
    for (int i = 0; i < nx; ++i) {
      const float n = zv[i - 1] + zv[i + 1] + zv[i - px] + zv[i + px] + zv[i - pp] + zv[i + pp];
      s[i] = r[i] - (static_cast<float>(d) * zv[i] - n);
    }
    // The row ends have one neighbour fewer (d - 1, or d - 2 for a one-cell row).
    s[0] = r[0] - (static_cast<float>(d - 1 - (nx == 1 ? 1 : 0)) * zv[0] -
                   (zv[-1] + zv[1] + zv[-px] + zv[px] + zv[-pp] + zv[pp]));
    if (nx > 1) {
      const int i = nx - 1;
      s[i] = r[i] - (static_cast<float>(d - 1) * zv[i] -
                     (zv[i - 1] + zv[i + 1] + zv[i - px] + zv[i + px] + zv[i - pp] + zv[i + pp]));
    }
    for (int i = 0; i < nx; ++i) {
      const float v = s[i];
      s[i] = m[i] != 0 ? v : 0.0f;
    }
    restrictRow(s.data(), nx, y, z, coarse);
  }
}

COAB_KERNEL void coarseResidualRestrict(const CoarseLevel& c, CoarseLevel& next, int z) {
  const Padded& g = c.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  std::array<float, kMaxCellsPerAxis> s;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const float* __restrict r = c.r.data() + base;
    const float* __restrict e = c.e.data() + base;
    const float* __restrict diag = c.diag.data() + base;
    const float* __restrict wx = c.wx.data() + base;
    const float* __restrict wy = c.wy.data() + base;
    const float* __restrict wz = c.wz.data() + base;
    for (int i = 0; i < g.nx; ++i) {
      const float a = wx[i - 1] * e[i - 1] + wx[i] * e[i + 1] + wy[i - px] * e[i - px] +
                      wy[i] * e[i + px] + wz[i - pp] * e[i - pp] + wz[i] * e[i + pp];
      const float v = r[i] - (diag[i] * e[i] - a);
      // Inactive cells (diag 0) may hold restricted values in r; they contribute nothing.
      s[i] = diag[i] != 0.0f ? v : 0.0f;
    }
    restrictRow(s.data(), g.nx, y, z, next);
  }
}

COAB_KERNEL void fineProlongAdd(FineLevel& f, const CoarseLevel& coarse, int z) {
  const Padded& g = f.g;
  std::array<float, kMaxCellsPerAxis + 2> v, add;
  for (int y = 0; y < g.ny; ++y) {
    prolongRow(coarse, y, z, v);
    prolongAdds(v, g.nx, add);
    const std::size_t base = g.at(0, y, z);
    const std::uint8_t* __restrict m = f.free.data() + base;
    float* __restrict zv = f.z.data() + base;
    for (int x = 0; x < g.nx; ++x) {
      const float old = zv[x];
      const float a = add[x];
      zv[x] = m[x] != 0 ? old + a : old;
    }
  }
}

COAB_KERNEL void coarseProlongAdd(CoarseLevel& c, const CoarseLevel& next, int z) {
  const Padded& g = c.g;
  std::array<float, kMaxCellsPerAxis + 2> v, add;
  for (int y = 0; y < g.ny; ++y) {
    prolongRow(next, y, z, v);
    prolongAdds(v, g.nx, add);
    const std::size_t base = g.at(0, y, z);
    const float* __restrict inv = c.inv_diag.data() + base;
    float* __restrict e = c.e.data() + base;
    for (int x = 0; x < g.nx; ++x) {
      const float old = e[x];
      const float a = add[x];
      e[x] = inv[x] != 0.0f ? old + a : old;
    }
  }
}

}  // namespace coab::diffusion::detail
