// CPU storage of the multigrid levels and the plane kernels that act on them (internal to
// coab_diffusion). The GPU kernels (compute_shaders/diffusion_*.comp) compute the same formulas
// in the same order; coab_shaders/diffusion.h states them once for both.
//
// Layout: every array is padded with one ghost cell on each side of each axis, so the 7-point
// stencil never leaves the allocation. Ghost cells always hold 0 (coefficients, values, masks):
// a zero-flux outer face then needs no special case beyond the diagonal, which counts in-grid
// neighbours only.
//
// Level 0 (the grid): free mask (1 = free; 0 = Dirichlet or ghost), the PCG iterate x in double
// (Dirichlet cells hold their values, so A x needs no separate right-hand side), and r, z, p in
// float (zero at Dirichlet cells). Its operator has unit couplings between free cells and the
// diagonal d = number of in-grid neighbours, from the cell's position.
// Levels >= 1: the coarse operator as float coefficients (diag, 1 / diag, couplings to the +x,
// +y, +z neighbour; all zero at inactive cells), the accumulated Dirichlet leak (setup only),
// and the correction e and right-hand side r.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

// Hot kernels are compiled twice on x86-64 with GCC or Clang, for AVX2 and for the baseline,
// and the loader picks one at startup (function multiversioning). AVX2 without FMA: no
// contraction, so both clones compute the same bits as the GPU's `precise` arithmetic.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(COAB_NO_MULTIVERSIONING)
#define COAB_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define COAB_KERNEL
#endif

namespace coab::diffusion::detail {

struct Padded {
  int nx = 0, ny = 0, nz = 0;
  std::ptrdiff_t px = 0;  // row pitch: nx + 2 (signed: kernels index neighbours as i - px)
  std::ptrdiff_t pp = 0;  // plane pitch: px * (ny + 2)
  std::size_t size = 0;

  static Padded make(int x, int y, int z) {
    Padded p;
    p.nx = x;
    p.ny = y;
    p.nz = z;
    p.px = static_cast<std::ptrdiff_t>(x) + 2;
    p.pp = p.px * (static_cast<std::ptrdiff_t>(y) + 2);
    p.size = static_cast<std::size_t>(p.pp) * (static_cast<std::size_t>(z) + 2);
    return p;
  }
  // Index of interior cell (x, y, z); x, y, z may be -1 or n (ghosts).
  std::size_t at(int x, int y, int z) const {
    return static_cast<std::size_t>(static_cast<std::ptrdiff_t>(x + 1) +
                                    px * static_cast<std::ptrdiff_t>(y + 1) +
                                    pp * static_cast<std::ptrdiff_t>(z + 1));
  }
  std::size_t cells() const {
    return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) *
           static_cast<std::size_t>(nz);
  }
};

struct FineLevel {
  Padded g;
  std::vector<std::uint8_t> free;  // 1 = free cell
  std::vector<double> x;           // iterate; Dirichlet values at Dirichlet cells
  std::vector<float> r, z, p;
};

struct CoarseLevel {
  Padded g;
  std::vector<float> diag, inv_diag, wx, wy, wz, leak;
  std::vector<float> e, r;
};

// Multigrid weights (solver.h): coarse couplings beta * fine crossing couplings; coarse leaks
// lambda * children's leaks, lambda = kLeakFromFine from level 0, kLeakCoarse above.
inline constexpr float kCouplingScale = 0.5f;
inline constexpr float kLeakFromFine = 1.5f;
inline constexpr float kLeakCoarse = 0.5f;

// 1 / d for d in-grid neighbours (index 0 unused). The GPU kernels use the same table.
inline constexpr float kInvDegree[7] = {0.0f, 1.0f, 0.5f, 1.0f / 3.0f, 0.25f, 0.2f, 1.0f / 6.0f};

// Lane-split double accumulator: 8 running sums, summed in a fixed order at the end, so a dot
// product over a plane is deterministic and still vectorizable.
struct LaneSum {
  double lane[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  double total() const {
    return ((lane[0] + lane[1]) + (lane[2] + lane[3])) +
           ((lane[4] + lane[5]) + (lane[6] + lane[7]));
  }
};

// --- Level-0 plane kernels (plane z of the interior) ---

// x += alpha * p on the plane (p is zero at Dirichlet cells, so those keep their values).
void fineUpdateX(FineLevel& f, int z, double alpha);
// r = sum of the six neighbours' x - d * x at free cells, 0 elsewhere, in double; stores r as
// float and returns sum r^2 (double, before rounding) over the plane.
double fineResidual(FineLevel& f, int z);
// Red pass of the first sweep from a zero guess: z = r / d at free red cells, 0 at all others.
void fineInitRed(FineLevel& f, int z);
// One color pass: z = (r + sum of neighbour z) / d at free cells of `color` ((x+y+z) mod 2).
void fineColor(FineLevel& f, int z, int color);
// s = r - (d z - sum of neighbour z) at free cells (0 elsewhere), restricted (transpose of the
// trilinear prolongation) and added into coarse.r. The caller zeroes coarse.r first.
void fineResidualRestrict(const FineLevel& f, CoarseLevel& coarse, int z);
// z += trilinear prolongation of coarse.e at free cells.
void fineProlongAdd(FineLevel& f, const CoarseLevel& coarse, int z);
// sum r * z over the plane (double).
double fineDotRZ(const FineLevel& f, int z);
// p = z + beta * p on the plane; beta = 0 gives z + 0 without reading p (p may hold anything).
void fineUpdateP(FineLevel& f, int z, float beta);
// sum p * (A p) over the free cells of the plane (double), A the level-0 operator.
double fineDotPAp(const FineLevel& f, int z);

// --- Coarse plane kernels ---

void coarseInitRed(CoarseLevel& c, int z);
void coarseColor(CoarseLevel& c, int z, int color);
// s = r - (diag e - sum w e), restricted into next.r (zeroed by the caller).
void coarseResidualRestrict(const CoarseLevel& c, CoarseLevel& next, int z);
// e += trilinear prolongation of next.e (inactive cells stay 0).
void coarseProlongAdd(CoarseLevel& c, const CoarseLevel& next, int z);

// --- Hierarchy construction (coarse operator of `coarse` from the finer level), plane Z ---

void buildFromFine(const FineLevel& f, CoarseLevel& coarse, int cz);
void buildFromCoarse(const CoarseLevel& c, CoarseLevel& coarse, int cz);
// Coarse dims of a level with the given dims: ceil(n / 2).
inline int coarsened(int n) {
  return (n + 1) / 2;
}

}  // namespace coab::diffusion::detail
