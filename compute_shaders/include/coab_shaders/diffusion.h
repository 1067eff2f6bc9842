// Interface of the multigrid diffusion kernels (compute_shaders/diffusion_*.comp), shared by GLSL
// and C++ (see shared.h). The C++ specification is engine/diffusion/src (cpu_levels.h and the
// files it names); every formula below is evaluated the same way, in the same order, there.
//
// Grids are unpadded, x fastest: i = x + nx (y + ny z). Neighbours outside the grid read as 0
// (the CPU's ghost cells hold 0), and the level-0 diagonal d counts in-grid neighbours only.
//
// Formulas (all `precise` in GLSL: no contraction, no reassociation):
//   n  = v[x-1] + v[x+1] + v[y-1] + v[y+1] + v[z-1] + v[z+1]           (left to right)
//   level 0:  z = (r + n) * kInvDegree[d];   residual s = r - (float(d) * z - n)
//             r = float(n_x - double(d) * x)  in double from the iterate x; sum r^2 in double
//   coarse:   a = wx[x-1] e[x-1] + wx e[x+1] + wy[y-1] e[y-1] + wy e[y+1] + wz[z-1] e[z-1]
//               + wz e[z+1];   e = (r + a) * inv_diag;   s = r - (diag e - a), 0 if inactive
//   prolongation (per axis c0 = f / 2, c1 = clamp(c0 + (f odd ? 1 : -1)), weights 3/4, 1/4):
//     v(X) = 3/4 (3/4 e(X,Y0,Z0) + 1/4 e(X,Y1,Z0)) + 1/4 (3/4 e(X,Y0,Z1) + 1/4 e(X,Y1,Z1))
//     fine += 3/4 v(X0) + 1/4 v(X1)    (at free / active cells only)
//   restriction: its transpose, gathered per coarse cell over fine x in [2X-1, 2X+2] (and y, z)
//     with weight (c0 == X ? 3/4 : 0) + (c1 == X ? 1/4 : 0) per axis, z outer, x inner.
// Colors: (x + y + z) mod 2; red = 0.
#ifndef COAB_SHADERS_DIFFUSION_H
#define COAB_SHADERS_DIFFUSION_H

#include "coab_shaders/shared.h"

COAB_SHADERS_BEGIN

// Grid kernels run 64 x 4 x 1 workgroups over (x, y, z): dispatch (ceil(nx / 64), ceil(ny / 4),
// nz), or ceil(ceil(nx / 2) / 64) groups in x for the kernels that take a pair of cells along x
// per invocation (color passes: the pair's cell of that color; the dot-product kernels: both).
// Few, large workgroups: lavapipe's cost per workgroup and per invocation dominates these
// memory-light kernels.
COAB_CONST uint kDiffusionGroupX = 64u;
COAB_CONST uint kDiffusionGroupY = 4u;
COAB_CONST uint kDiffusionGroupSize = 256u;   // invocations per grid workgroup (one partial each)
COAB_CONST uint kDiffusionReduceSize = 256u;  // invocations of the one reduction workgroup
COAB_CONST uint kDiffusionPointsGroup = 64u;  // invocations per interpolation workgroup

// Every grid kernel takes its op as specialization constant kDiffusionSpecOp (one pipeline per
// op, so each is compiled without the others' code); the ops are the k*Op* constants below.
COAB_CONST uint kDiffusionSpecOp = 0u;

// Multigrid weights (engine/diffusion/src/cpu_levels.h).
COAB_CONST float kDiffusionCouplingScale = 0.5;
COAB_CONST float kDiffusionLeakFromFine = 1.5;
COAB_CONST float kDiffusionLeakCoarse = 0.5;

// diffusion_setup.comp: bindings and ops.
COAB_CONST uint kSetupBindingMask = 0u;    // uint[]: bit i % 32 of word i / 32 = cell i is free
COAB_CONST uint kSetupBindingValues = 1u;  // float[]: Dirichlet values (grid order)
COAB_CONST uint kSetupBindingX = 2u;       // double[]: iterate
COAB_CONST uint kSetupBindingOut = 3u;     // float[]: T
COAB_CONST uint kSetupBindingState = 4u;   // DiffusionState
COAB_CONST uint kSetupBindingCount = 5u;
COAB_CONST uint kSetupOpInitX = 0u;   // x = free ? 0 : values
COAB_CONST uint kSetupOpOutput = 1u;  // out = float(x)

// diffusion_coarsen.comp: builds level l + 1's operator from level l (0: the mask).
COAB_CONST uint kCoarsenBindingMask = 0u;
COAB_CONST uint kCoarsenBindingCoefIn = 1u;  // vec4[]: (inv_diag, wx, wy, wz) of level l
COAB_CONST uint kCoarsenBindingAuxIn = 2u;   // vec2[]: (diag, leak) of level l
COAB_CONST uint kCoarsenBindingCoefOut = 3u;
COAB_CONST uint kCoarsenBindingAuxOut = 4u;
COAB_CONST uint kCoarsenBindingCount = 5u;
COAB_CONST uint kCoarsenOpFromFine = 0u;
COAB_CONST uint kCoarsenOpFromCoarse = 1u;

// diffusion_fine.comp (no barriers) and diffusion_fine_dot.comp (the ops that also write one
// dot-product partial per workgroup, with a shared-memory tree): level-0 kernels.
COAB_CONST uint kFineBindingMask = 0u;
COAB_CONST uint kFineBindingX = 1u;         // double[]
COAB_CONST uint kFineBindingR = 2u;         // float[]
COAB_CONST uint kFineBindingZ = 3u;         // float[]
COAB_CONST uint kFineBindingP = 4u;         // float[]
COAB_CONST uint kFineBindingS = 5u;         // float[]: residual for the restriction
COAB_CONST uint kFineBindingPartials = 6u;  // double[]: one per workgroup
COAB_CONST uint kFineBindingState = 7u;     // DiffusionState
COAB_CONST uint kFineBindingCoarseE = 8u;   // float[]: level-1 correction
COAB_CONST uint kFineBindingCount = 9u;
COAB_CONST uint kFineOpUpdateX = 0u;    // x += alpha p
COAB_CONST uint kFineOpInitRed = 1u;    // z = red && free ? r / d : 0
COAB_CONST uint kFineOpColor = 2u;      // one color pass (push color); pairs
COAB_CONST uint kFineOpResidualS = 3u;  // s = r - A z
COAB_CONST uint kFineOpProlong = 4u;    // z += P e (coarse dims in push)
COAB_CONST uint kFineOpUpdateP = 5u;    // p = z + float(beta) p
// diffusion_fine_dot.comp ops, on pairs of cells; each also writes one partial per workgroup.
COAB_CONST uint kFineDotOpResidual = 0u;  // r = b - A x; partials of r^2
COAB_CONST uint kFineDotOpColorRZ = 1u;   // one color pass (push color); partials of r . z
COAB_CONST uint kFineDotOpPAp = 2u;       // partials of p . A p
COAB_CONST uint kFlagAlways = 2u;         // run even when the state has stopped (benchmarks)

// diffusion_coarse.comp: kernels of levels >= 1 (color passes on pairs, as on level 0).
COAB_CONST uint kCoarseBindingCoef = 0u;   // vec4[]
COAB_CONST uint kCoarseBindingAux = 1u;    // vec2[]
COAB_CONST uint kCoarseBindingE = 2u;      // float[]
COAB_CONST uint kCoarseBindingR = 3u;      // float[]
COAB_CONST uint kCoarseBindingS = 4u;      // float[]: residual for the restriction
COAB_CONST uint kCoarseBindingNextE = 5u;  // float[]: next (coarser) level's correction
COAB_CONST uint kCoarseBindingState = 6u;
COAB_CONST uint kCoarseBindingCount = 7u;
COAB_CONST uint kCoarseOpInitRed = 0u;
COAB_CONST uint kCoarseOpColor = 1u;
COAB_CONST uint kCoarseOpResidualS = 2u;
COAB_CONST uint kCoarseOpProlong = 3u;
COAB_CONST uint kCoarseOpExact = 4u;  // one-cell level: e = r * inv_diag

// diffusion_restrict.comp: r_coarse = R s (gather), over the coarse grid.
COAB_CONST uint kRestrictBindingS = 0u;
COAB_CONST uint kRestrictBindingR = 1u;
COAB_CONST uint kRestrictBindingState = 2u;
COAB_CONST uint kRestrictBindingCount = 3u;

// diffusion_reduce.comp: sums the partials (fixed order) and updates the PCG scalars.
COAB_CONST uint kReduceBindingPartials = 0u;
COAB_CONST uint kReduceBindingState = 1u;
COAB_CONST uint kReduceBindingCount = 2u;
COAB_CONST uint kReduceOpBB = 0u;   // bb = rr = sum; stops (converged) when bb == 0
COAB_CONST uint kReduceOpPAp = 1u;  // pap = sum; alpha = rz / pap, or stops on breakdown
COAB_CONST uint kReduceOpRR = 2u;   // rr = sum; ++iterations; stops when converged / at cap
COAB_CONST uint kReduceOpRZ = 3u;   // rz_old = rz, rz = sum (first time: rz = sum); beta
COAB_CONST uint kReduceOpSum = 4u;  // only rr = sum (tests of the reduction)

// diffusion_interpolate.comp.
COAB_CONST uint kInterpBindingT = 0u;       // float[]: T on the grid
COAB_CONST uint kInterpBindingPoints = 1u;  // double[3 n]: x, y, z per point
COAB_CONST uint kInterpBindingOut = 2u;     // double[n]
COAB_CONST uint kInterpBindingCount = 3u;

// Push constants of the grid kernels (setup, coarsen, fine, coarse, restrict).
struct DiffusionPush {
  uint nx;  // this level's (for coarsen / restrict: the finer level's) dims
  uint ny;
  uint nz;
  uint op;   // unused by the grid kernels (the op is a specialization constant); 0
  uint cnx;  // coarser level's dims (coarsen, prolong, restrict)
  uint cny;
  uint cnz;
  uint color;  // 0 red, 1 black
  uint flags;  // kFlag*
  uint reserved0;
  uint reserved1;
  uint reserved2;
};

struct DiffusionReducePush {
  uint count;  // partials to sum
  uint op;     // kReduceOp*
  uint reserved0;
  uint reserved1;
};

struct DiffusionInterpPush {
  double origin_x;
  double origin_y;
  double origin_z;
  double cell_size;
  uint nx;
  uint ny;
  uint nz;
  uint count;  // points in this dispatch
  uint first;  // index of this dispatch's first point
  uint reserved0;
  uint reserved1;
  uint reserved2;
};

// The PCG scalars, on the device for the whole solve; the host writes it once and reads it after
// each batch. `running` is 1 while iterating; every solve kernel returns at once when it is 0.
struct DiffusionState {
  double bb;  // ||b||^2
  double rr;  // ||r||^2 of the current iterate
  double rz;
  double rz_old;
  double pap;
  double alpha;
  double beta;
  double tol2;  // tolerance^2 (host)
  uint iterations;
  uint running;
  uint converged;
  uint max_iterations;  // host
  uint breakdown;       // a non-positive pap or rz stopped the iteration
  uint reserved0;
  uint reserved1;
  uint reserved2;
};

COAB_SHADERS_END

#ifdef __cplusplus
namespace coab::shaders {
static_assert(sizeof(DiffusionPush) == 48);
static_assert(sizeof(DiffusionReducePush) == 16);
static_assert(sizeof(DiffusionInterpPush) == 64);
static_assert(offsetof(DiffusionInterpPush, nx) == 32);
static_assert(sizeof(DiffusionState) == 96);
static_assert(offsetof(DiffusionState, iterations) == 64);
}  // namespace coab::shaders
#endif

#endif  // COAB_SHADERS_DIFFUSION_H
