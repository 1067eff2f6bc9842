// Internal to coab_abstraction: the spatial indexes of candidate scoring (scoring.h), built once
// per level by setPoints and shared by the CPU specification (scoring_cpu.cpp) and the GPU driver
// (scoring_gpu.cpp), and the fast exact evaluators both use.
//
//  - PointBins: the points with P_i > 0 (the others add exact zeros to every sum, and in a late
//    level most points are matched, with T_i = 0) sorted into a uniform grid of cells grouped in
//    blocks of kBlockCells^3 cells. The sum of eq. 2 runs over the points in this sorted order
//    (blocks, then cells, then points, each in increasing index; see kLanes); a block or cell is
//    skipped when the distance from its centre to the surface exceeds its bound (max |x_j - c| +
//    R_j), which proves that every point in it has d_j > R_j (the distance is 1-Lipschitz), so
//    skipping adds exact zeros and changes no bit of the sum.
//  - CoverageGrid: a uniform grid over the influence spheres (exact duplicates removed). Each
//    cell is full (inside one sphere shrunk by the borderline margin: every sample there is
//    covered), empty (no sphere grown by the margin meets it: none is), or partial, with the list
//    of the spheres grown by the margin that meet it (in increasing sphere index). A sample's
//    coverage is decided by its cell alone; for a partial cell by the exact test on the listed
//    spheres. Cells are closed boxes and the margins exceed any rounding of the cell lookup, so a
//    sample on (or within rounding of) a cell boundary gets the same answer from either cell.
//  - Borderline margin: a sample s is borderline for sphere i when ||s - x_i| - R_i| <=
//    borderMargin(R_i, |s|_inf, |x_i|_inf). It is at least 16 times the worst float32 error of
//    |s - x_i| and R_i from coordinates rounded to float (2^-24 relative each), so outside it the
//    GPU's float32 test cannot disagree with the exact one.
//  - PreparedPrimitive: the candidate in the form the inner loops use. distance2() is the square
//    of |implicit::signedDistance| by the same formulas, except that std::hypot is replaced by
//    sqrt(x^2 + y^2) (about 20 times faster here), divisions by fixed lengths by products with
//    their reciprocals, and square roots that would be squared again are left out; tests check
//    that the two agree to 1e-14 of the primitive's size.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "coab/abstraction/scoring.h"
#include "coab/core/result.h"
#include "coab/implicit/primitive.h"

namespace coab::abstraction::detail {

inline constexpr double kInvE = 0.36787944117144233;  // exp(-1)

// Borderline margin (see above): 1e-5 relative to R_i, plus 2^-20 of the coordinates' size.
inline constexpr double kBorderRelative = 1e-5;
inline constexpr double kBorderAbsolute = 0x1p-20;
inline double borderMargin(double radius, double sample_inf, double point_inf) {
  return kBorderRelative * radius + kBorderAbsolute * (sample_inf + point_inf + radius);
}

inline double maxAbs(const glm::dvec3& v) {
  return std::fmax(std::fabs(v.x), std::fmax(std::fabs(v.y), std::fabs(v.z)));
}

// ---------------------------------------------------------------------------------------------
// Points for the alpha sums.

inline constexpr int kBlockCells = 4;  // cells per block edge

struct PointBins {
  glm::dvec3 origin{0.0};   // corner of cell (0, 0, 0)
  double cell = 1.0;        // cell edge
  glm::ivec3 blocks{1};     // blocks per axis (the cell grid is kBlockCells times as many)
  double max_radius = 0.0;  // over all points
  double max_abs = 0.0;     // max |coordinate| over the points' box

  // A block or cell holds the points of a contiguous index range, with a centre c (of their
  // bounding box) and bound = max over them of |x_j - c| + R_j: when |d(c)| > bound, every point
  // j there has d_j > R_j (d is 1-Lipschitz) and adds exactly zero.
  struct Block {
    std::uint32_t cell_begin = 0;  // range in the cell arrays
    std::uint32_t cell_end = 0;
    glm::dvec3 center{0.0};
    double bound = 0.0;
  };
  std::vector<Block> block;  // dense, x fastest
  // The non-empty cells, block by block, each block's in x-fastest order (structure of arrays,
  // padded with kLanes - 1 unused entries): centre, bound, range in the point arrays.
  std::vector<double> cell_x, cell_y, cell_z, cell_bound;
  std::vector<std::uint32_t> cell_begin, cell_end;
  std::vector<double> cell_impact;  // sum of P_j over the cell's points (for impactBound)
  std::size_t cell_count = 0;
  // The points in summation order (padded with kLanes - 1 unused entries): position, R, R^2,
  // 1 / R^2, P.
  std::vector<double> x, y, z, radius, radius2, inv_radius2, impact;
  std::size_t point_count = 0;
};

// Lanes of the alpha kernel. The sum of eq. 2 is defined lane by lane: lane l accumulates, in
// increasing order, the contributions of the points j = l mod 8 of the bins' order; the result
// is ((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7)). Skipped points add exact zeros, so culling
// changes no bit, and every instruction set computes the same bits (no FMA is used).
inline constexpr int kLanes = 8;

// Sorts the points (which passed validateScoringPoints) into bins. Errors: kLimitExceeded (out of
// memory).
Result<PointBins> buildPointBins(const ScoringPoints& points);

// ---------------------------------------------------------------------------------------------
// Influence spheres for the coverage test.

struct CoverageGrid {
  glm::dvec3 origin{0.0};  // corner of cell (0, 0, 0)
  double cell = 1.0;
  glm::ivec3 dims{1};
  // Per cell: kFull, or the list range [first, first + count) in `list` (count 0: empty).
  static constexpr std::uint32_t kFull = 0xFFFFFFFFu;
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> count;
  std::vector<std::uint32_t> list;  // sphere indices
  std::vector<glm::dvec4> spheres;  // centre, radius (exact duplicates removed)
  std::vector<double> sphere_inf;   // |centre|_inf
  std::uint32_t max_list = 0;       // longest list
};

// Builds the grid with at most `max_cells` cells (cell edge about half the median radius where
// that fits). Errors: kLimitExceeded (out of memory).
Result<CoverageGrid> buildCoverageGrid(const ScoringPoints& points, std::size_t max_cells);

// Coverage of one sample: exact (|s - x_i| <= R_i for some i), sure (covered with the margin
// to spare: any classification agrees) and possible (some classification says covered).
struct SampleCoverage {
  bool exact = false;
  bool sure = false;
  bool possible = false;
};
SampleCoverage classifySample(const CoverageGrid& grid, const glm::dvec3& s);
// The same by testing every sphere (for tests: must agree with the grid on every sample).
SampleCoverage classifySampleExhaustive(const CoverageGrid& grid, const glm::dvec3& s);

// ---------------------------------------------------------------------------------------------
// Candidates.

struct PreparedPrimitive {
  implicit::PrimitiveType type = implicit::PrimitiveType::kBox;
  glm::dvec3 origin{0.0};
  glm::dvec3 ax{1, 0, 0}, ay{0, 1, 0}, az{0, 0, 1};  // the frame's columns
  double hz = 0.0;
  glm::dvec3 half{0.0};  // box
  glm::dvec2 q[3]{};     // triangle corners
  double r0 = 0.0, r1 = 0.0;
  // 1 / |b - a|^2 of the triangle's edges (q[i] to q[i + 1]) or the cone's meridian segments
  // (bottom cap, side, top cap); 0 for a zero-length segment.
  double inv_len2[3]{};
  // World bounding box of the primitive, and the slack that covers rounding in the culling
  // tests.
  glm::dvec3 lo{0.0}, hi{0.0};
  double slack = 0.0;
};

PreparedPrimitive prepare(const implicit::Primitive& p);

// The squared distance from `world` to the primitive's surface (see the header comment).
double distance2(const PreparedPrimitive& p, const glm::dvec3& world);

// sum_i P_i alpha_i over the bins (eq. 2 and 3), in the bins' order (see kLanes). cull = false
// evaluates every point (the same bits: tests check that culling skips only zeros).
double alphaSum(const PointBins& bins, const PreparedPrimitive& p, bool cull = true);

// sum of P_j over the points of the cells that alphaSum(bins, p) does not skip: with
// alpha_j <= 1 - 1/e, (1 - 1/e) times this bounds the alpha sum from above (up to the rounding of
// two sums of positive terms in different orders; callers add a margin).
double impactBound(const PointBins& bins, const PreparedPrimitive& p);

// exp(x) for x in [-1, 0]: e^-1/2 times the degree-15 Taylor polynomial of exp(x + 1/2), within
// 3 ulp of the exact value. Deterministic and the same on every instruction set.
double expUnitInterval(double x);

}  // namespace coab::abstraction::detail
