// Red-black Gauss-Seidel smoothing and the pointwise PCG kernels of the CPU diffusion solver, one
// z-plane per call (see cpu_levels.h). Formulas and summation orders are those of
// coab_shaders/diffusion.h, which the GPU kernels follow:
//   neighbour sum n = v[x-1] + v[x+1] + v[y-1] + v[y+1] + v[z-1] + v[z+1], left to right;
//   level 0:  z = (r + n) * (1 / d),          residual r - (d z - n);
//   coarse:   a = wx[-x] e[-x] + wx e[+x] + wy[-y] e[-y] + wy e[+y] + wz[-z] e[-z] + wz e[+z],
//             e = (r + a) * inv_diag,         residual r - (diag e - a).
// A color pass does a row in two vector loops: the new value of every cell into a scratch row
// (the two row ends, which have fewer neighbours, redone with their own diagonal), then a select
// that stores it only at the free cells of the pass's color. That is exact, because a color
// pass reads only cells of the other color, and it lets the compiler vectorize both loops (a
// conditional in-place update does not; a stride-2 loop over one color does, but measured
// slower than computing both colors).
#include <array>
#include <cstddef>

#include "coab/diffusion/grid.h"
#include "cpu_levels.h"

namespace coab::diffusion::detail {

namespace {

using Row = std::array<float, kMaxCellsPerAxis + 2>;
using RowD = std::array<double, kMaxCellsPerAxis + 2>;

// kAlternate[i] = 1 for even i: cells of x parity q are where kAlternate[x + q] == 1.
struct Alternate {
  std::uint8_t v[2 * kMaxCellsPerAxis + 8];
  constexpr Alternate() : v{} {
    for (int i = 0; i < 2 * kMaxCellsPerAxis + 8; ++i)
      v[i] = (i & 1) == 0 ? 1 : 0;
  }
};
constexpr Alternate kAlternate;

// Diagonal of the level-0 operator along interior row (y, z): d at x = 0, inside, x = nx - 1.
struct RowDegrees {
  float d_first, d_mid, d_last;
  float inv_first, inv_mid, inv_last;
};

RowDegrees rowDegrees(const Padded& g, int y, int z) {
  const int d = 6 - (y == 0) - (y == g.ny - 1) - (z == 0) - (z == g.nz - 1);
  const int first = d - 1 - (g.nx == 1 ? 1 : 0);
  const int last = g.nx == 1 ? first : d - 1;
  return {static_cast<float>(first), static_cast<float>(d), static_cast<float>(last),
          kInvDegree[first],         kInvDegree[d],         kInvDegree[last]};
}

double laneTotal(const double* sq, int nx) {
  LaneSum acc;
  int i = 0;
  for (; i + 8 <= nx; i += 8) {
    for (int k = 0; k < 8; ++k)
      acc.lane[k] += sq[i + k];
  }
  for (int k = 0; i < nx; ++i, ++k)
    acc.lane[k] += sq[i];
  return acc.total();
}

}  // namespace

COAB_KERNEL void fineUpdateX(FineLevel& f, int z, double alpha) {
  const Padded& g = f.g;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    double* __restrict x = f.x.data() + base;
    const float* __restrict p = f.p.data() + base;
    for (int i = 0; i < g.nx; ++i)
      x[i] += alpha * static_cast<double>(p[i]);
  }
}

COAB_KERNEL double fineResidual(FineLevel& f, int z) {
  const Padded& g = f.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  const int nx = g.nx;
  double total = 0.0;
  RowD v, sq;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const double* xv = f.x.data() + base;
    const std::uint8_t* __restrict m = f.free.data() + base;
    float* __restrict r = f.r.data() + base;
    const RowDegrees rd = rowDegrees(g, y, z);
    auto cell = [&](int i, float d) {
      const double n = xv[i - 1] + xv[i + 1] + xv[i - px] + xv[i + px] + xv[i - pp] + xv[i + pp];
      return n - static_cast<double>(d) * xv[i];
    };
    for (int i = 0; i < nx; ++i) {
      const double n = xv[i - 1] + xv[i + 1] + xv[i - px] + xv[i + px] + xv[i - pp] + xv[i + pp];
      v[i] = n - static_cast<double>(rd.d_mid) * xv[i];
    }
    v[0] = cell(0, rd.d_first);  // the row ends have fewer in-grid neighbours
    v[nx - 1] = cell(nx - 1, rd.d_last);
    for (int i = 0; i < nx; ++i) {
      const double t = v[i];
      const double res = m[i] != 0 ? t : 0.0;
      r[i] = static_cast<float>(res);
      sq[i] = res * res;
    }
    total += laneTotal(sq.data(), nx);
  }
  return total;
}

COAB_KERNEL void fineInitRed(FineLevel& f, int z) {
  const Padded& g = f.g;
  const int nx = g.nx;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const std::uint8_t* __restrict m = f.free.data() + base;
    const float* __restrict r = f.r.data() + base;
    float* __restrict zv = f.z.data() + base;
    const std::uint8_t* __restrict red = kAlternate.v + ((y + z) & 1);
    const RowDegrees rd = rowDegrees(g, y, z);
    for (int i = 0; i < nx; ++i) {
      const float t = r[i] * rd.inv_mid;
      zv[i] = (m[i] & red[i]) != 0 ? t : 0.0f;
    }
    zv[0] = (m[0] & red[0]) != 0 ? r[0] * rd.inv_first : 0.0f;
    zv[nx - 1] = (m[nx - 1] & red[nx - 1]) != 0 ? r[nx - 1] * rd.inv_last : 0.0f;
  }
}

COAB_KERNEL void fineColor(FineLevel& f, int z, int color) {
  const Padded& g = f.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  const int nx = g.nx;
  Row t;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const std::uint8_t* __restrict m = f.free.data() + base;
    const float* __restrict r = f.r.data() + base;
    const float* zv = f.z.data() + base;
    const std::uint8_t* __restrict mine = kAlternate.v + ((color + y + z) & 1);
    const RowDegrees rd = rowDegrees(g, y, z);
    auto cell = [&](int i, float inv) {
      const float n = zv[i - 1] + zv[i + 1] + zv[i - px] + zv[i + px] + zv[i - pp] + zv[i + pp];
      return (r[i] + n) * inv;
    };
    for (int i = 0; i < nx; ++i) {
      const float n = zv[i - 1] + zv[i + 1] + zv[i - px] + zv[i + px] + zv[i - pp] + zv[i + pp];
      t[i] = (r[i] + n) * rd.inv_mid;
    }
    t[0] = cell(0, rd.inv_first);  // the row ends have fewer in-grid neighbours
    t[nx - 1] = cell(nx - 1, rd.inv_last);
    {
      float* __restrict out = f.z.data() + base;
      for (int i = 0; i < nx; ++i) {
        const float v = t[i];
        const float old = out[i];
        out[i] = (m[i] & mine[i]) != 0 ? v : old;
      }
    }
  }
}

COAB_KERNEL double fineDotRZ(const FineLevel& f, int z) {
  const Padded& g = f.g;
  const int nx = g.nx;
  double total = 0.0;
  RowD sq;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const float* __restrict r = f.r.data() + base;
    const float* __restrict zv = f.z.data() + base;
    for (int i = 0; i < nx; ++i)
      sq[i] = static_cast<double>(r[i]) * static_cast<double>(zv[i]);
    total += laneTotal(sq.data(), nx);
  }
  return total;
}

COAB_KERNEL void fineUpdateP(FineLevel& f, int z, float beta) {
  const Padded& g = f.g;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    float* __restrict p = f.p.data() + base;
    const float* __restrict zv = f.z.data() + base;
    if (beta == 0.0f) {  // the first direction: p is not read (it may hold anything)
      for (int i = 0; i < g.nx; ++i)
        p[i] = zv[i] + 0.0f;  // the bits of z + 0 * p for a finite p >= 0 (-0 becomes +0)
    } else {
      for (int i = 0; i < g.nx; ++i)
        p[i] = zv[i] + beta * p[i];
    }
  }
}

COAB_KERNEL double fineDotPAp(const FineLevel& f, int z) {
  const Padded& g = f.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  const int nx = g.nx;
  double total = 0.0;
  RowD sq;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const float* __restrict p = f.p.data() + base;
    const std::uint8_t* __restrict m = f.free.data() + base;
    const RowDegrees rd = rowDegrees(g, y, z);
    auto term = [&](int i, float d) {
      const float n = p[i - 1] + p[i + 1] + p[i - px] + p[i + px] + p[i - pp] + p[i + pp];
      const float ap = d * p[i] - n;
      return static_cast<double>(p[i]) * static_cast<double>(ap);
    };
    for (int i = 0; i < nx; ++i) {
      const float n = p[i - 1] + p[i + 1] + p[i - px] + p[i + px] + p[i - pp] + p[i + pp];
      const float ap = rd.d_mid * p[i] - n;
      sq[i] = static_cast<double>(p[i]) * static_cast<double>(ap);
    }
    sq[0] = term(0, rd.d_first);
    sq[nx - 1] = term(nx - 1, rd.d_last);
    for (int i = 0; i < nx; ++i) {
      const double v = sq[i];
      sq[i] = m[i] != 0 ? v : 0.0;
    }
    total += laneTotal(sq.data(), nx);
  }
  return total;
}

COAB_KERNEL void coarseInitRed(CoarseLevel& c, int z) {
  const Padded& g = c.g;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const float* __restrict r = c.r.data() + base;
    const float* __restrict inv = c.inv_diag.data() + base;
    float* __restrict e = c.e.data() + base;
    const std::uint8_t* __restrict red = kAlternate.v + ((y + z) & 1);
    for (int i = 0; i < g.nx; ++i) {
      const float t = r[i] * inv[i];
      e[i] = red[i] != 0 ? t : 0.0f;
    }
  }
}

COAB_KERNEL void coarseColor(CoarseLevel& c, int z, int color) {
  const Padded& g = c.g;
  const std::ptrdiff_t px = g.px, pp = g.pp;
  const int nx = g.nx;
  Row t;
  for (int y = 0; y < g.ny; ++y) {
    const std::size_t base = g.at(0, y, z);
    const float* __restrict r = c.r.data() + base;
    const float* __restrict inv = c.inv_diag.data() + base;
    const float* __restrict wx = c.wx.data() + base;
    const float* __restrict wy = c.wy.data() + base;
    const float* __restrict wz = c.wz.data() + base;
    const float* e = c.e.data() + base;
    const std::uint8_t* __restrict mine = kAlternate.v + ((color + y + z) & 1);
    for (int i = 0; i < nx; ++i) {
      const float a = wx[i - 1] * e[i - 1] + wx[i] * e[i + 1] + wy[i - px] * e[i - px] +
                      wy[i] * e[i + px] + wz[i - pp] * e[i - pp] + wz[i] * e[i + pp];
      t[i] = (r[i] + a) * inv[i];
    }
    {
      float* __restrict out = c.e.data() + base;
      for (int i = 0; i < nx; ++i) {
        const float v = t[i];
        const float old = out[i];
        out[i] = mine[i] != 0 ? v : old;
      }
    }
  }
}

}  // namespace coab::diffusion::detail
