// Candidate scoring on the CPU: the specification of eq. 2 and 3 (paper section 3.3.1; DESIGN.md
// section 5, step 6). See scoring.h for the formulas and scoring_index.h for the indexes:
//  - sum_i P_i alpha_i over a uniform grid of the points (blocks of cells), skipping blocks and
//    cells whose centre is provably farther than their largest R_i from the primitive's surface;
//  - A_sp / A_p on the fixed stratified surface samples, each decided by one cell of an exact
//    coverage grid of the influence spheres, with the bounds [score_lo, score_hi] over the samples
//    that lie within the borderline margin of a sphere's boundary;
//  - candidates spread over std::threads in tasks taken from an atomic counter; each candidate is
//    scored by one thread with sums in a fixed order, so the results do not depend on the number
//    of threads.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <new>
#include <numeric>
#include <string>
#include <system_error>
#include <thread>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <glm/geometric.hpp>

#include "coab/abstraction/scoring.h"
#include "scoring_index.h"

// No fused multiply-add anywhere in this file (GCC contracts a * b + c where the target has FMA,
// as the AVX-512 clones do): every instruction set must compute the same bits.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("fp-contract=off")
#endif

namespace coab::abstraction {

namespace {

using implicit::Primitive;
using implicit::PrimitiveType;

constexpr std::size_t kMaxPoints = std::size_t{1} << 24;
constexpr double kMaxCoordinate = 1e3;
constexpr double kMaxRadius = 1e3;
constexpr int kMaxThreads = 256;
// Cells of the CPU coverage grid (4 bytes each for the list start and count).
constexpr std::size_t kCpuCoverageCells = std::size_t{1} << 21;
// Cell visits of one coverage-grid pass, at most (about 0.1 s).
constexpr double kMaxCoverageVisits = 3e7;
// Candidates per task of the thread pool.
constexpr std::size_t kTaskSize = 32;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, message);
}

Error outOfMemory(const char* what) {
  return makeError(ErrorCode::kLimitExceeded, std::string("scoring: out of memory ") + what);
}

}  // namespace

Status validateScoringPoints(const ScoringPoints& points) {
  const std::size_t n = points.positions.size();
  if (points.radius.size() != n || points.impact.size() != n) {
    return invalid("scoring points: " + std::to_string(n) + " positions, " +
                   std::to_string(points.radius.size()) + " radii and " +
                   std::to_string(points.impact.size()) + " impacts (must be equal)");
  }
  if (n == 0) return invalid("scoring points: none (at least 1)");
  if (n > kMaxPoints) {
    return invalid("scoring points: " + std::to_string(n) + " (at most " +
                   std::to_string(kMaxPoints) + ")");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3& p = points.positions[i];
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(p[k]) || std::fabs(p[k]) > kMaxCoordinate) {
        return invalid("scoring points: point " + std::to_string(i) + " coordinate " +
                       std::to_string(k) + " is " + num(p[k]) +
                       " (must be finite, |x| <= " + num(kMaxCoordinate) + ")");
      }
    }
    const double r = points.radius[i];
    if (!std::isfinite(r) || !(r > 0.0) || r > kMaxRadius) {
      return invalid("scoring points: point " + std::to_string(i) + " radius is " + num(r) +
                     " (must be in (0, " + num(kMaxRadius) + "])");
    }
    const double w = points.impact[i];
    if (!std::isfinite(w) || !(w >= 0.0)) {
      return invalid("scoring points: point " + std::to_string(i) + " impact is " + num(w) +
                     " (must be finite and >= 0)");
    }
  }
  return Status::Ok();
}

Status validateScoringOptions(const ScoringOptions& options) {
  if (!std::isfinite(options.area_exponent) || options.area_exponent < 0.0 ||
      options.area_exponent > 16.0) {
    return invalid("scoring options: area_exponent is " + num(options.area_exponent) +
                   " (must be in [0, 16])");
  }
  if (options.coverage_samples < 8 || options.coverage_samples > 4096) {
    return invalid("scoring options: coverage_samples is " +
                   std::to_string(options.coverage_samples) + " (must be in [8, 4096])");
  }
  if (options.threads < 0 || options.threads > kMaxThreads) {
    return invalid("scoring options: threads is " + std::to_string(options.threads) +
                   " (must be in [0, " + std::to_string(kMaxThreads) + "])");
  }
  return Status::Ok();
}

int bestCandidate(std::span<const CandidateScore> scores) {
  int best = -1;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (best < 0 || scores[i].score > scores[static_cast<std::size_t>(best)].score) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

namespace detail {

// ---------------------------------------------------------------------------------------------
// Point bins.

namespace {

// A centre c (of the bounding box of points [begin, end)) and max |x_j - c| + R_j over them.
struct Bound {
  glm::dvec3 center{0.0};
  double bound = 0.0;
};

Bound boundOf(const PointBins& b, std::size_t begin, std::size_t end) {
  glm::dvec3 lo(b.x[begin], b.y[begin], b.z[begin]), hi = lo;
  for (std::size_t t = begin; t < end; ++t) {
    const glm::dvec3 x(b.x[t], b.y[t], b.z[t]);
    lo = glm::min(lo, x);
    hi = glm::max(hi, x);
  }
  Bound out;
  out.center = 0.5 * (lo + hi);
  for (std::size_t t = begin; t < end; ++t) {
    const glm::dvec3 x(b.x[t], b.y[t], b.z[t]);
    out.bound = std::max(out.bound, glm::length(x - out.center) + b.radius[t]);
  }
  return out;
}

}  // namespace

Result<PointBins> buildPointBins(const ScoringPoints& all) {
  try {
    PointBins b;
    // Only the points with P_i > 0: the others add P_i alpha_i = 0 whatever the candidate. The
    // bins keep the points' relative order, so the kept points are summed in index order. When
    // no impact is positive, point 0 stays (it adds exact zeros too): the index is never empty.
    ScoringPoints points;
    auto keep = [&](std::size_t i) {
      points.positions.push_back(all.positions[i]);
      points.radius.push_back(all.radius[i]);
      points.impact.push_back(all.impact[i]);
    };
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (all.impact[i] > 0.0) keep(i);
    }
    if (points.size() == 0) keep(0);
    const std::size_t n = points.size();
    glm::dvec3 lo = points.positions[0], hi = points.positions[0];
    double max_radius = 0.0;
    std::vector<double> radii(points.radius);
    for (std::size_t i = 0; i < n; ++i) {
      lo = glm::min(lo, points.positions[i]);
      hi = glm::max(hi, points.positions[i]);
      max_radius = std::max(max_radius, points.radius[i]);
    }
    const glm::dvec3 extent = hi - lo;
    const double longest = std::max({extent.x, extent.y, extent.z});
    // Cell edge: about 8 points per cell of a surface-sampled model (the box's surface area
    // spread over the points), no smaller than the typical radius's half (finer cells only add
    // tests), and within [longest / 128, longest / 2].
    const std::size_t mid = n / 2;
    std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(mid), radii.end());
    const double median_radius = radii[mid];
    const double area = 2.0 * (extent.x * extent.y + extent.y * extent.z + extent.z * extent.x);
    double cell = std::sqrt(12.0 * area / static_cast<double>(n));
    cell = std::max(cell, 0.5 * median_radius);
    cell = std::clamp(cell, longest / 128.0, std::max(longest / 2.0, 1e-9));
    if (!(cell > 0.0)) cell = std::max(max_radius, 1e-9);
    const double block_edge = cell * kBlockCells;
    for (int k = 0; k < 3; ++k) {
      b.blocks[k] = std::max(1, static_cast<int>(std::floor(extent[k] / block_edge)) + 1);
    }
    b.origin = lo;
    b.cell = cell;
    b.max_radius = max_radius;
    b.max_abs = std::max(maxAbs(lo), maxAbs(hi));

    const glm::ivec3 cells_per_axis = b.blocks * kBlockCells;
    constexpr int kLocal = kBlockCells * kBlockCells * kBlockCells;
    const std::size_t block_count =
        static_cast<std::size_t>(b.blocks.x) * b.blocks.y * static_cast<std::size_t>(b.blocks.z);
    // Key of a point: block linear index * kLocal + cell index inside the block.
    std::vector<std::uint32_t> key(n);
    for (std::size_t i = 0; i < n; ++i) {
      glm::ivec3 c;
      for (int k = 0; k < 3; ++k) {
        const double g = (points.positions[i][k] - lo[k]) / cell;
        c[k] = std::clamp(static_cast<int>(g), 0, cells_per_axis[k] - 1);
      }
      const glm::ivec3 bc = c / kBlockCells;
      const glm::ivec3 lc = c - bc * kBlockCells;
      const std::size_t block =
          static_cast<std::size_t>(bc.x) +
          static_cast<std::size_t>(b.blocks.x) *
              (static_cast<std::size_t>(bc.y) + static_cast<std::size_t>(b.blocks.y) * bc.z);
      const int local = lc.x + kBlockCells * (lc.y + kBlockCells * lc.z);
      key[i] = static_cast<std::uint32_t>(block * kLocal + static_cast<std::size_t>(local));
    }
    // Sort by (key, index): the summation order.
    std::vector<std::uint64_t> sorted(n);
    for (std::size_t i = 0; i < n; ++i)
      sorted[i] = (std::uint64_t{key[i]} << 32) | i;
    std::sort(sorted.begin(), sorted.end());
    std::vector<std::uint32_t> order(n);
    for (std::size_t j = 0; j < n; ++j)
      order[j] = static_cast<std::uint32_t>(sorted[j]);
    b.point_count = n;
    const std::size_t padded = n + kLanes - 1;
    b.x.assign(padded, 0.0);
    b.y.assign(padded, 0.0);
    b.z.assign(padded, 0.0);
    b.radius.assign(padded, 1.0);
    b.radius2.assign(padded, 1.0);
    b.inv_radius2.assign(padded, 1.0);
    b.impact.assign(padded, 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      const std::uint32_t i = order[j];
      b.x[j] = points.positions[i].x;
      b.y[j] = points.positions[i].y;
      b.z[j] = points.positions[i].z;
      b.radius[j] = points.radius[i];
      b.radius2[j] = points.radius[i] * points.radius[i];
      b.inv_radius2[j] = 1.0 / b.radius2[j];
      b.impact[j] = points.impact[i];
    }
    b.block.resize(block_count);
    // Runs of equal keys are the non-empty cells, in block order.
    std::size_t j = 0;
    while (j < n) {
      const std::uint32_t k = key[order[j]];
      std::size_t e = j + 1;
      while (e < n && key[order[e]] == k)
        ++e;
      const std::size_t bl = k / kLocal;
      PointBins::Block& blk = b.block[bl];
      if (blk.cell_begin == blk.cell_end)
        blk.cell_begin = static_cast<std::uint32_t>(b.cell_x.size());
      const Bound cb = boundOf(b, j, e);
      b.cell_x.push_back(cb.center.x);
      b.cell_y.push_back(cb.center.y);
      b.cell_z.push_back(cb.center.z);
      b.cell_bound.push_back(cb.bound);
      b.cell_begin.push_back(static_cast<std::uint32_t>(j));
      b.cell_end.push_back(static_cast<std::uint32_t>(e));
      double impact = 0.0;
      for (std::size_t t = j; t < e; ++t)
        impact += b.impact[t];
      b.cell_impact.push_back(impact);
      blk.cell_end = static_cast<std::uint32_t>(b.cell_x.size());
      j = e;
    }
    for (PointBins::Block& blk : b.block) {
      if (blk.cell_begin == blk.cell_end) continue;
      const Bound bb = boundOf(b, b.cell_begin[blk.cell_begin], b.cell_end[blk.cell_end - 1]);
      blk.center = bb.center;
      blk.bound = bb.bound;
    }
    b.cell_count = b.cell_x.size();
    for (int pad = 0; pad < kLanes - 1; ++pad) {
      b.cell_x.push_back(0.0);
      b.cell_y.push_back(0.0);
      b.cell_z.push_back(0.0);
      b.cell_bound.push_back(0.0);
      b.cell_begin.push_back(0);
      b.cell_end.push_back(0);
      b.cell_impact.push_back(0.0);
    }
    return b;
  } catch (const std::bad_alloc&) {
    return outOfMemory("indexing the points");
  }
}

// ---------------------------------------------------------------------------------------------
// Coverage grid.

Result<CoverageGrid> buildCoverageGrid(const ScoringPoints& points, std::size_t max_cells) {
  try {
    CoverageGrid g;
    const std::size_t n = points.size();
    // Spheres, sorted by (centre, radius) with exact duplicates removed (they cover nothing more).
    std::vector<std::uint32_t> order(n);
    for (std::size_t i = 0; i < n; ++i)
      order[i] = static_cast<std::uint32_t>(i);
    auto less = [&](std::uint32_t a, std::uint32_t b) {
      const glm::dvec3& pa = points.positions[a];
      const glm::dvec3& pb = points.positions[b];
      if (pa.x != pb.x) return pa.x < pb.x;
      if (pa.y != pb.y) return pa.y < pb.y;
      if (pa.z != pb.z) return pa.z < pb.z;
      if (points.radius[a] != points.radius[b]) return points.radius[a] < points.radius[b];
      return a < b;
    };
    std::sort(order.begin(), order.end(), less);
    g.spheres.reserve(n);
    for (std::size_t j = 0; j < n; ++j) {
      const std::uint32_t i = order[j];
      const glm::dvec4 s(points.positions[i], points.radius[i]);
      if (!g.spheres.empty() && g.spheres.back() == s) continue;
      g.spheres.push_back(s);
    }
    const std::size_t m = g.spheres.size();
    g.sphere_inf.resize(m);
    glm::dvec3 lo(g.spheres[0]), hi(g.spheres[0]);
    double max_radius = 0.0, max_inf = 0.0;
    std::vector<double> radii(m);
    for (std::size_t i = 0; i < m; ++i) {
      const glm::dvec3 c(g.spheres[i]);
      g.sphere_inf[i] = maxAbs(c);
      lo = glm::min(lo, c);
      hi = glm::max(hi, c);
      max_radius = std::max(max_radius, g.spheres[i].w);
      max_inf = std::max(max_inf, g.sphere_inf[i]);
      radii[i] = g.spheres[i].w;
    }
    // Grown so that a sample outside the grid is farther than R_i + margin from every centre
    // (see scoring_index.h): with d >= grow, |s|_inf <= |x_i|_inf + d and the margin's terms.
    const double grow =
        (max_radius * (1.0 + 2e-5) + 0x1p-19 * max_inf) * (1.0 + 0x1p-19) * (1.0 + 1e-9) + 1e-12;
    lo -= grow;
    hi += grow;
    const glm::dvec3 extent = hi - lo;
    std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(m / 2),
                     radii.end());
    double cell = 0.5 * radii[m / 2];
    auto cellsFor = [&](double h, glm::ivec3& dims) {
      double total = 1.0;
      for (int k = 0; k < 3; ++k) {
        const double c = std::max(1.0, std::ceil(extent[k] / h));
        dims[k] = c > 2e9 ? 2000000000 : static_cast<int>(c);
        total *= c;
      }
      return total;
    };
    glm::ivec3 dims;
    const double volume_cell = std::cbrt(extent.x * extent.y * extent.z / double(max_cells));
    cell = std::max(cell, volume_cell);
    while (cellsFor(cell, dims) > static_cast<double>(max_cells))
      cell *= 1.05;
    // Bound the build's work (cells visited per sphere, three passes): a few spheres far larger
    // than the typical one would otherwise visit most of a fine grid each.
    auto visits = [&](double h, const glm::ivec3& d) {
      double total = 0.0;
      for (std::size_t i = 0; i < m; ++i) {
        double v = 1.0;
        for (int k = 0; k < 3; ++k)
          v *= std::min(static_cast<double>(d[k]), 2.0 * g.spheres[i].w / h + 2.0);
        total += v;
      }
      return total;
    };
    while (visits(cell, dims) > kMaxCoverageVisits) {
      cell *= 1.25;
      cellsFor(cell, dims);
    }
    g.origin = lo;
    g.cell = cell;
    g.dims = dims;
    const std::size_t cells =
        static_cast<std::size_t>(dims.x) * dims.y * static_cast<std::size_t>(dims.z);

    // Per axis: cell bounds and the largest |coordinate| in each cell.
    std::vector<double> bound[3], cell_abs[3];
    for (int k = 0; k < 3; ++k) {
      bound[k].resize(static_cast<std::size_t>(dims[k]) + 1);
      cell_abs[k].resize(static_cast<std::size_t>(dims[k]));
      for (int i = 0; i <= dims[k]; ++i)
        bound[k][i] = lo[k] + i * cell;
      for (int i = 0; i < dims[k]; ++i)
        cell_abs[k][i] = std::max(std::fabs(bound[k][i]), std::fabs(bound[k][i + 1]));
    }
    const double grid_abs = std::max(maxAbs(lo), maxAbs(hi));
    auto range = [&](int k, double a, double b, int& i0, int& i1) {
      const double ga = std::floor((a - lo[k]) / cell);
      const double gb = std::floor((b - lo[k]) / cell);
      i0 = static_cast<int>(std::clamp(ga, 0.0, double(dims[k] - 1)));
      i1 = static_cast<int>(std::clamp(gb, 0.0, double(dims[k] - 1)));
    };
    auto axisNear = [&](int k, int i, double x) {
      const double d = std::max({bound[k][i] - x, x - bound[k][i + 1], 0.0});
      return d * d;
    };
    auto axisFar = [&](int k, int i, double x) {
      const double d = std::max(std::fabs(x - bound[k][i]), std::fabs(x - bound[k][i + 1]));
      return d * d;
    };
    std::vector<std::uint8_t> full(cells, 0);
    // Visits the cells a sphere grown by the largest margin may meet; fn(cell, near2, far2, delta).
    auto forCells = [&](std::size_t i, bool only_inner, auto&& fn) {
      const glm::dvec4& s = g.spheres[i];
      const double r = s.w;
      const double xi = g.sphere_inf[i];
      const double delta_hi = borderMargin(r, grid_abs, xi);
      const double delta_lo = borderMargin(r, 0.0, xi);
      const double reach = only_inner ? r - delta_lo : r + delta_hi;
      if (!(reach > 0.0)) return;
      int x0, x1, y0, y1, z0, z1;
      range(0, s.x - reach, s.x + reach, x0, x1);
      range(1, s.y - reach, s.y + reach, y0, y1);
      range(2, s.z - reach, s.z + reach, z0, z1);
      const double reach2 = reach * reach;
      for (int iz = z0; iz <= z1; ++iz) {
        const double nz = axisNear(2, iz, s.z), fz = axisFar(2, iz, s.z);
        if ((only_inner ? fz : nz) > reach2) continue;
        for (int iy = y0; iy <= y1; ++iy) {
          const double ny = axisNear(1, iy, s.y), fy = axisFar(1, iy, s.y);
          if ((only_inner ? fy + fz : ny + nz) > reach2) continue;
          const std::size_t row =
              static_cast<std::size_t>(dims.x) *
              (static_cast<std::size_t>(iy) + static_cast<std::size_t>(dims.y) * iz);
          const double abs_yz = std::max(cell_abs[1][iy], cell_abs[2][iz]);
          for (int ix = x0; ix <= x1; ++ix) {
            const double near2 = axisNear(0, ix, s.x) + ny + nz;
            const double far2 = axisFar(0, ix, s.x) + fy + fz;
            const double delta = borderMargin(r, std::max(cell_abs[0][ix], abs_yz), xi);
            fn(row + static_cast<std::size_t>(ix), near2, far2, delta, r);
          }
        }
      }
    };
    // Pass 1: full cells (inside a sphere shrunk by the margin).
    for (std::size_t i = 0; i < m; ++i) {
      forCells(i, true, [&](std::size_t c, double, double far2, double delta, double r) {
        const double inner = r - delta;
        if (inner > 0.0 && far2 < inner * inner) full[c] = 1;
      });
    }
    // Pass 2: list lengths of the other cells; pass 3: the lists.
    g.first.assign(cells, 0);
    g.count.assign(cells, 0);
    for (std::size_t i = 0; i < m; ++i) {
      forCells(i, false, [&](std::size_t c, double near2, double, double delta, double r) {
        const double outer = r + delta;
        if (!full[c] && near2 <= outer * outer) ++g.count[c];
      });
    }
    std::size_t total = 0;
    for (std::size_t c = 0; c < cells; ++c) {
      if (full[c]) {
        g.first[c] = 0;
        g.count[c] = CoverageGrid::kFull;
        continue;
      }
      if (total + g.count[c] > 0xFFFFFFF0ull) return outOfMemory("indexing the spheres");
      g.first[c] = static_cast<std::uint32_t>(total);
      total += g.count[c];
      g.max_list = std::max(g.max_list, g.count[c]);
    }
    g.list.resize(total);
    std::vector<std::uint32_t> fill(g.first);
    for (std::size_t i = 0; i < m; ++i) {
      forCells(i, false, [&](std::size_t c, double near2, double, double delta, double r) {
        const double outer = r + delta;
        if (!full[c] && near2 <= outer * outer) g.list[fill[c]++] = static_cast<std::uint32_t>(i);
      });
    }
    // Each list from the sphere that reaches deepest past the cell's centre (the likeliest to
    // cover a sample there, which ends the scan) to the shallowest; ties by index. The order
    // changes no answer: a sample is covered when any listed sphere covers it.
    std::vector<std::pair<double, std::uint32_t>> keyed;
    for (std::size_t c = 0; c < cells; ++c) {
      if (g.count[c] == CoverageGrid::kFull || g.count[c] < 2) continue;
      const glm::dvec3 center(
          lo.x + (static_cast<double>(c % dims.x) + 0.5) * cell,
          lo.y + (static_cast<double>((c / dims.x) % dims.y) + 0.5) * cell,
          lo.z +
              (static_cast<double>(c / (static_cast<std::size_t>(dims.x) * dims.y)) + 0.5) * cell);
      std::uint32_t* l = g.list.data() + g.first[c];
      keyed.clear();
      for (std::uint32_t k = 0; k < g.count[c]; ++k) {
        const glm::dvec4& sp = g.spheres[l[k]];
        keyed.emplace_back(glm::length(glm::dvec3(sp) - center) - sp.w, l[k]);
      }
      std::sort(keyed.begin(), keyed.end());
      for (std::uint32_t k = 0; k < g.count[c]; ++k)
        l[k] = keyed[k].second;
    }
    return g;
  } catch (const std::bad_alloc&) {
    return outOfMemory("indexing the spheres");
  }
}

namespace {

// Tests sphere i against sample s (|s|_inf = s_inf); true when s is surely covered.
inline bool testSphere(const CoverageGrid& g, std::uint32_t i, const glm::dvec3& s, double s_inf,
                       SampleCoverage& out) {
  const glm::dvec4& sp = g.spheres[i];
  const double dx = s.x - sp.x, dy = s.y - sp.y, dz = s.z - sp.z;
  const double d2 = dx * dx + dy * dy + dz * dz;
  const double r = sp.w;
  const double delta = borderMargin(r, s_inf, g.sphere_inf[i]);
  const double outer = r + delta;
  if (d2 > outer * outer) return false;
  out.possible = true;
  if (d2 <= r * r) out.exact = true;
  const double inner = r - delta;
  if (inner > 0.0 && d2 < inner * inner) {
    out.sure = true;
    return true;
  }
  return false;
}

}  // namespace

SampleCoverage classifySample(const CoverageGrid& g, const glm::dvec3& s) {
  SampleCoverage out;
  double gc[3];
  for (int k = 0; k < 3; ++k) {
    gc[k] = std::floor((s[k] - g.origin[k]) / g.cell);
    if (!(gc[k] >= 0.0) || gc[k] >= static_cast<double>(g.dims[k])) return out;
  }
  const std::size_t c = static_cast<std::size_t>(gc[0]) +
                        static_cast<std::size_t>(g.dims.x) *
                            (static_cast<std::size_t>(gc[1]) +
                             static_cast<std::size_t>(g.dims.y) * static_cast<std::size_t>(gc[2]));
  const std::uint32_t count = g.count[c];
  if (count == CoverageGrid::kFull) return {true, true, true};
  if (count == 0) return out;
  const double s_inf = maxAbs(s);
  const std::uint32_t* it = g.list.data() + g.first[c];
  for (const std::uint32_t* end = it + count; it != end; ++it) {
    if (testSphere(g, *it, s, s_inf, out)) break;
  }
  return out;
}

SampleCoverage classifySampleExhaustive(const CoverageGrid& g, const glm::dvec3& s) {
  SampleCoverage out;
  const double s_inf = maxAbs(s);
  for (std::size_t i = 0; i < g.spheres.size(); ++i) {
    if (testSphere(g, static_cast<std::uint32_t>(i), s, s_inf, out)) break;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Prepared primitives and their distances (implicit/primitive.cpp's formulas).

PreparedPrimitive prepare(const Primitive& p) {
  PreparedPrimitive q;
  q.type = p.type;
  q.origin = p.frame.origin;
  q.ax = p.frame.axes[0];
  q.ay = p.frame.axes[1];
  q.az = p.frame.axes[2];
  q.hz = p.halfHeight();
  switch (p.type) {
    case PrimitiveType::kBox:
      q.half = p.halfExtents();
      break;
    case PrimitiveType::kTriangularPrism:
      for (int i = 0; i < 3; ++i)
        q.q[i] = p.corner(i);
      for (int i = 0; i < 3; ++i) {
        const glm::dvec2 e = q.q[(i + 1) % 3] - q.q[i];
        q.inv_len2[i] = 1.0 / (e.x * e.x + e.y * e.y);
      }
      break;
    case PrimitiveType::kCylinder:
    case PrimitiveType::kTruncatedCone: {
      q.r0 = p.radiusBottom();
      q.r1 = p.radiusTop();
      const double dr = q.r1 - q.r0, dz = 2.0 * q.hz;
      q.inv_len2[0] = q.r0 > 0.0 ? 1.0 / (q.r0 * q.r0) : 0.0;
      q.inv_len2[1] = 1.0 / (dr * dr + dz * dz);
      q.inv_len2[2] = q.r1 > 0.0 ? 1.0 / (q.r1 * q.r1) : 0.0;
      break;
    }
  }
  const implicit::LocalBox box = implicit::localBounds(p);
  const glm::dvec3 center = p.frame.toWorld(box.center);
  glm::dvec3 half(0.0);
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < 3; ++j)
      half[k] += std::fabs(p.frame.axes[j][k]) * box.half[j];
  }
  q.lo = center - half;
  q.hi = center + half;
  q.slack = 1e-9 * (1.0 + maxAbs(q.origin) + glm::length(box.half) + maxAbs(box.center));
  return q;
}

namespace {

// Eight-lane vectors (GCC and Clang vector extensions). Every operation below is an IEEE
// operation lane by lane (+, -, *, /, sqrt, comparisons, selections), so the scalar (double) and
// the vector (V8) instantiations of a formula give the same bits on every instruction set (the
// compiler splits V8 into the registers the target has).
using V8 = double __attribute__((vector_size(64)));
using M8 = std::int64_t __attribute__((vector_size(64)));

#define COAB_INLINE [[gnu::always_inline]] inline

// The helpers pass V8 by value; they are always inlined, so the ABI note does not apply.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

COAB_INLINE V8 splat(double a) {
  return V8{a, a, a, a, a, a, a, a};
}
COAB_INLINE V8 loadV(const double* p) {
  V8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
COAB_INLINE T constant(double a) {
  if constexpr (std::is_same_v<T, double>) {
    return a;
  } else {
    return splat(a);
  }
}

COAB_INLINE double vmax(double a, double b) {
  return a < b ? b : a;  // std::max
}
COAB_INLINE double vmin(double a, double b) {
  return b < a ? b : a;  // std::min
}
COAB_INLINE double vabs(double a) {
  return std::fabs(a);
}
COAB_INLINE double vsqrt(double a) {
  return std::sqrt(a);
}
COAB_INLINE double select(bool m, double a, double b) {
  return m ? a : b;
}
COAB_INLINE bool both(bool a, bool b) {
  return a && b;
}

COAB_INLINE V8 select(M8 m, V8 a, V8 b) {
  return reinterpret_cast<V8>((reinterpret_cast<M8>(a) & m) | (reinterpret_cast<M8>(b) & ~m));
}
COAB_INLINE M8 both(M8 a, M8 b) {
  return a & b;
}
COAB_INLINE V8 vmax(V8 a, V8 b) {
  return select(a < b, b, a);
}
COAB_INLINE V8 vmin(V8 a, V8 b) {
  return select(b < a, b, a);
}
COAB_INLINE V8 vabs(V8 a) {
  constexpr std::int64_t kBits = 0x7FFFFFFFFFFFFFFF;
  const M8 mask = {kBits, kBits, kBits, kBits, kBits, kBits, kBits, kBits};
  return reinterpret_cast<V8>(reinterpret_cast<M8>(a) & mask);
}
COAB_INLINE V8 vsqrt(V8 a) {
#if defined(__SSE2__)
  using V2 = double __attribute__((vector_size(16)));
  const V2 r0 = _mm_sqrt_pd(V2{a[0], a[1]}), r1 = _mm_sqrt_pd(V2{a[2], a[3]});
  const V2 r2 = _mm_sqrt_pd(V2{a[4], a[5]}), r3 = _mm_sqrt_pd(V2{a[6], a[7]});
  return V8{r0[0], r0[1], r1[0], r1[1], r2[0], r2[1], r3[0], r3[1]};
#else
  V8 r;
  for (int i = 0; i < 8; ++i)
    r[i] = std::sqrt(a[i]);
  return r;
#endif
}

// 1 / k!, k = 0..15, correctly rounded (constant-evaluated in double).
constexpr std::array<double, 16> kInvFactorial = [] {
  std::array<double, 16> c{};
  double f = 1.0;
  for (int k = 0; k < 16; ++k) {
    if (k > 0) f *= k;
    c[static_cast<std::size_t>(k)] = 1.0 / f;
  }
  return c;
}();
constexpr double kExpMinusHalf = 0.60653065971263342;  // exp(-1/2)

// exp(x) on [-1, 0] as e^-1/2 exp(y), y = x + 1/2 in [-1/2, 1/2], from the Taylor series to
// degree 15 (truncation under 1e-18) evaluated by Estrin's scheme (dependency depth 8 instead of
// Horner's 30: this is the alpha kernel's critical path).
template <class T>
COAB_INLINE T expUnit(T x) {
  const auto& c = kInvFactorial;
  const T y = x + 0.5;
  const T y2 = y * y;
  const T y4 = y2 * y2;
  const T y8 = y4 * y4;
  const T a0 = c[0] + c[1] * y, a1 = c[2] + c[3] * y, a2 = c[4] + c[5] * y, a3 = c[6] + c[7] * y;
  const T a4 = c[8] + c[9] * y, a5 = c[10] + c[11] * y, a6 = c[12] + c[13] * y;
  const T a7 = c[14] + c[15] * y;
  const T b0 = a0 + a1 * y2, b1 = a2 + a3 * y2, b2 = a4 + a5 * y2, b3 = a6 + a7 * y2;
  const T d0 = b0 + b1 * y4, d1 = b2 + b3 * y4;
  return (d0 + d1 * y8) * kExpMinusHalf;
}

// implicit/primitive.cpp's distance formulas, for T = double or V8, as squared unsigned
// distances: alpha needs only (d / R)^2 and the culling tests compare d with a bound, so the
// square roots that would only be squared again are left out (and min over segments is taken on
// the squares, with one root where a signed distance is needed).
template <class T>
COAB_INLINE T segmentDistance2(T px, T py, double ax, double ay, double bx, double by,
                               double inv_len2) {
  const double abx = bx - ax, aby = by - ay;
  T t = constant<T>(0.0);
  if (inv_len2 > 0.0) t = ((px - ax) * abx + (py - ay) * aby) * inv_len2;
  t = vmin(vmax(t, constant<T>(0.0)), constant<T>(1.0));  // std::clamp(t, 0, 1)
  const T ex = px - (ax + t * abx), ey = py - (ay + t * aby);
  return ex * ex + ey * ey;
}

// Squared distance of the extrusion of a cross-section with signed distance d2 over |z| <= hz.
template <class T>
COAB_INLINE T extrude2(T d2, T z, double hz) {
  const T zero = constant<T>(0.0);
  const T wy = vabs(z) - hz;
  const T px = vmax(d2, zero), py = vmax(wy, zero);
  const T outside2 = px * px + py * py;
  const T inside = vmax(d2, wy);  // <= 0 where outside2 == 0
  return select(outside2 > zero, outside2, inside * inside);
}

// cross2(b - a, x - a) > 0 (x strictly left of the edge a -> b).
template <class T>
COAB_INLINE auto leftOf(const glm::dvec2& a, const glm::dvec2& b, T qx, T qy) {
  return (b.x - a.x) * (qy - a.y) - (b.y - a.y) * (qx - a.x) > constant<T>(0.0);
}

template <PrimitiveType Ty, class T>
COAB_INLINE T distance2T(const PreparedPrimitive& p, T wx, T wy, T wz) {
  const T vx = wx - p.origin.x, vy = wy - p.origin.y, vz = wz - p.origin.z;
  const T qx = p.ax.x * vx + p.ax.y * vy + p.ax.z * vz;
  const T qy = p.ay.x * vx + p.ay.y * vy + p.ay.z * vz;
  const T qz = p.az.x * vx + p.az.y * vy + p.az.z * vz;
  const T zero = constant<T>(0.0);
  if constexpr (Ty == PrimitiveType::kBox) {
    const T dx = vabs(qx) - p.half.x;
    const T dy = vabs(qy) - p.half.y;
    const T dz = vabs(qz) - p.half.z;
    const T px = vmax(dx, zero), py = vmax(dy, zero), pz = vmax(dz, zero);
    const T outside2 = px * px + py * py + pz * pz;
    const T inside = vmax(vmax(dx, dy), dz);
    return select(outside2 > zero, outside2, inside * inside);
  } else if constexpr (Ty == PrimitiveType::kTriangularPrism) {
    const glm::dvec2* c = p.q;
    const T d2 = vmin(vmin(segmentDistance2(qx, qy, c[0].x, c[0].y, c[1].x, c[1].y, p.inv_len2[0]),
                           segmentDistance2(qx, qy, c[1].x, c[1].y, c[2].x, c[2].y, p.inv_len2[1])),
                      segmentDistance2(qx, qy, c[2].x, c[2].y, c[0].x, c[0].y, p.inv_len2[2]));
    const T d = vsqrt(d2);
    const auto inside = both(both(leftOf(c[0], c[1], qx, qy), leftOf(c[1], c[2], qx, qy)),
                             leftOf(c[2], c[0], qx, qy));
    return extrude2(select(inside, -d, d), qz, p.hz);
  } else if constexpr (Ty == PrimitiveType::kCylinder) {
    return extrude2(vsqrt(qx * qx + qy * qy) - p.r0, qz, p.hz);
  } else {
    // The meridian half-plane (rho, z): bottom cap, slant side, top cap.
    const double hz = p.hz;
    const T mx = vsqrt(qx * qx + qy * qy);
    return vmin(vmin(segmentDistance2(mx, qz, 0.0, -hz, p.r0, -hz, p.inv_len2[0]),
                     segmentDistance2(mx, qz, p.r0, -hz, p.r1, hz, p.inv_len2[1])),
                segmentDistance2(mx, qz, p.r1, hz, 0.0, hz, p.inv_len2[2]));
  }
}

// Adds the contributions of the points [begin, end) to the lanes of acc: point j goes to lane
// j mod 8, so the groups are aligned and a point's lane does not depend on the run it is in.
template <PrimitiveType Ty>
COAB_INLINE void runSum(const PointBins& b, const PreparedPrimitive& p, std::uint32_t begin,
                        std::uint32_t end, V8& acc) {
  const V8 lane = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0};
  const V8 zero = splat(0.0);
  const double lo = static_cast<double>(begin), hi = static_cast<double>(end);
  for (std::uint32_t j = begin & ~std::uint32_t{kLanes - 1}; j < end; j += kLanes) {
    const V8 x = loadV(&b.x[j]), y = loadV(&b.y[j]), z = loadV(&b.z[j]);
    const V8 d2 = distance2T<Ty, V8>(p, x, y, z);
    const V8 index = lane + static_cast<double>(j);
    const M8 in = both(both(d2 <= loadV(&b.radius2[j]), index >= lo), index < hi);
    const V8 t2 = vmin(d2 * loadV(&b.inv_radius2[j]), splat(1.0));
    const V8 alpha = vmax(expUnit(-t2) - kInvE, zero);
    acc += select(in, loadV(&b.impact[j]) * alpha, zero);
  }
}

// What the cell walk of alphaSumT computes: the alpha sum, or the impact bound (the sum of the
// kept cells' P, in cell order).
enum class Walk { kAlpha, kImpactBound };

// The alpha kernel (see kLanes in scoring_index.h for the summation order). A block or cell is
// skipped when |d(centre)| > its bound + slack (tested on squares). With Walk::kImpactBound the
// same cells are kept and their impact sums added instead of their points' contributions.
template <PrimitiveType Ty, Walk kWalk = Walk::kAlpha>
COAB_INLINE double alphaSumT(const PointBins& b, const PreparedPrimitive& p, bool cull) {
  const double reach = b.max_radius + p.slack;
  const double block_edge = b.cell * kBlockCells;
  int first[3], last[3];
  for (int k = 0; k < 3; ++k) {
    if (!cull) {
      first[k] = 0;
      last[k] = b.blocks[k] - 1;
      continue;
    }
    const double g0 = std::floor((p.lo[k] - reach - b.origin[k]) / block_edge);
    const double g1 = std::floor((p.hi[k] + reach - b.origin[k]) / block_edge);
    if (g1 < 0.0 || g0 > static_cast<double>(b.blocks[k] - 1)) return 0.0;
    first[k] = static_cast<int>(std::max(g0, 0.0));
    last[k] = static_cast<int>(std::min(g1, static_cast<double>(b.blocks[k] - 1)));
  }
  const V8 lane = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0};
  V8 acc = splat(0.0);
  double impact = 0.0;
  // The kept cells' points, merged into runs of consecutive indices.
  std::uint32_t run_begin = 0, run_end = 0;
  for (int bz = first[2]; bz <= last[2]; ++bz) {
    for (int by = first[1]; by <= last[1]; ++by) {
      const std::size_t row = static_cast<std::size_t>(b.blocks.x) *
                              (static_cast<std::size_t>(by) +
                               static_cast<std::size_t>(b.blocks.y) * static_cast<std::size_t>(bz));
      for (int bx = first[0]; bx <= last[0]; ++bx) {
        const PointBins::Block& blk = b.block[row + static_cast<std::size_t>(bx)];
        if (blk.cell_begin == blk.cell_end) continue;
        if (cull) {
          const double db2 = distance2T<Ty, double>(p, blk.center.x, blk.center.y, blk.center.z);
          const double bound = blk.bound + p.slack;
          if (db2 > bound * bound) continue;
        }
        const double cell_end = static_cast<double>(blk.cell_end);
        for (std::uint32_t ci = blk.cell_begin; ci < blk.cell_end; ci += kLanes) {
          int keep = 0;
          if (cull) {
            const V8 dc2 = distance2T<Ty, V8>(p, loadV(&b.cell_x[ci]), loadV(&b.cell_y[ci]),
                                              loadV(&b.cell_z[ci]));
            const V8 bound = loadV(&b.cell_bound[ci]) + p.slack;
            const M8 k = both(dc2 <= bound * bound, lane + static_cast<double>(ci) < cell_end);
            for (int l = 0; l < kLanes; ++l)
              keep |= k[l] ? 1 << l : 0;
          } else {
            keep = static_cast<int>(std::min<std::uint32_t>(blk.cell_end - ci, kLanes));
            keep = (1 << keep) - 1;
          }
          for (int l = 0; l < kLanes; ++l) {
            if (!(keep & (1 << l))) continue;
            if constexpr (kWalk == Walk::kImpactBound) {
              impact += b.cell_impact[ci + l];
              continue;
            }
            const std::uint32_t begin = b.cell_begin[ci + l], end = b.cell_end[ci + l];
            if (begin != run_end) {
              runSum<Ty>(b, p, run_begin, run_end, acc);
              run_begin = begin;
            }
            run_end = end;
          }
        }
      }
    }
  }
  if constexpr (kWalk == Walk::kImpactBound) return impact;
  runSum<Ty>(b, p, run_begin, run_end, acc);
  return ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
}

// One entry point per type, compiled for AVX-512, AVX2 and the baseline (chosen at load time
// where the toolchain supports function multiversioning; all give the same bits: no FMA).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define COAB_SCORING_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define COAB_SCORING_CLONES
#endif

COAB_SCORING_CLONES double alphaSumBox(const PointBins& b, const PreparedPrimitive& p, bool c) {
  return alphaSumT<PrimitiveType::kBox>(b, p, c);
}
COAB_SCORING_CLONES double alphaSumPrism(const PointBins& b, const PreparedPrimitive& p, bool c) {
  return alphaSumT<PrimitiveType::kTriangularPrism>(b, p, c);
}
COAB_SCORING_CLONES double alphaSumCylinder(const PointBins& b, const PreparedPrimitive& p,
                                            bool c) {
  return alphaSumT<PrimitiveType::kCylinder>(b, p, c);
}
COAB_SCORING_CLONES double alphaSumCone(const PointBins& b, const PreparedPrimitive& p, bool c) {
  return alphaSumT<PrimitiveType::kTruncatedCone>(b, p, c);
}
COAB_SCORING_CLONES double impactBoundBox(const PointBins& b, const PreparedPrimitive& p) {
  return alphaSumT<PrimitiveType::kBox, Walk::kImpactBound>(b, p, true);
}
COAB_SCORING_CLONES double impactBoundPrism(const PointBins& b, const PreparedPrimitive& p) {
  return alphaSumT<PrimitiveType::kTriangularPrism, Walk::kImpactBound>(b, p, true);
}
COAB_SCORING_CLONES double impactBoundCylinder(const PointBins& b, const PreparedPrimitive& p) {
  return alphaSumT<PrimitiveType::kCylinder, Walk::kImpactBound>(b, p, true);
}
COAB_SCORING_CLONES double impactBoundCone(const PointBins& b, const PreparedPrimitive& p) {
  return alphaSumT<PrimitiveType::kTruncatedCone, Walk::kImpactBound>(b, p, true);
}

}  // namespace

double distance2(const PreparedPrimitive& p, const glm::dvec3& w) {
  switch (p.type) {
    case PrimitiveType::kBox:
      return distance2T<PrimitiveType::kBox, double>(p, w.x, w.y, w.z);
    case PrimitiveType::kTriangularPrism:
      return distance2T<PrimitiveType::kTriangularPrism, double>(p, w.x, w.y, w.z);
    case PrimitiveType::kCylinder:
      return distance2T<PrimitiveType::kCylinder, double>(p, w.x, w.y, w.z);
    case PrimitiveType::kTruncatedCone:
      return distance2T<PrimitiveType::kTruncatedCone, double>(p, w.x, w.y, w.z);
  }
  return 0.0;
}

double alphaSum(const PointBins& b, const PreparedPrimitive& p, bool cull) {
  switch (p.type) {
    case PrimitiveType::kBox:
      return alphaSumBox(b, p, cull);
    case PrimitiveType::kTriangularPrism:
      return alphaSumPrism(b, p, cull);
    case PrimitiveType::kCylinder:
      return alphaSumCylinder(b, p, cull);
    case PrimitiveType::kTruncatedCone:
      return alphaSumCone(b, p, cull);
  }
  return 0.0;
}

double impactBound(const PointBins& b, const PreparedPrimitive& p) {
  switch (p.type) {
    case PrimitiveType::kBox:
      return impactBoundBox(b, p);
    case PrimitiveType::kTriangularPrism:
      return impactBoundPrism(b, p);
    case PrimitiveType::kCylinder:
      return impactBoundCylinder(b, p);
    case PrimitiveType::kTruncatedCone:
      return impactBoundCone(b, p);
  }
  return 0.0;
}

double expUnitInterval(double x) {
  return expUnit(x);
}

}  // namespace detail

// -----------------------------------------------------------------------------------------------
// The CPU scorer.

namespace {

using detail::CoverageGrid;
using detail::PointBins;

struct Scratch {
  std::vector<glm::dvec4> samples;
  std::vector<double> trig;
};

// The coverage sample areas of one candidate: all, exactly covered, surely covered (borderline
// samples counted as uncovered) and possibly covered (borderline counted as covered).
struct CoverageAreas {
  double total = 0.0, covered = 0.0, sure = 0.0, possible = 0.0;
};

CoverageAreas coverageOf(const CoverageGrid& grid, const Primitive& p,
                         const ScoringOptions& options, Scratch& scratch) {
  implicit::surfaceSamplePositions(p, options.coverage_samples, scratch.samples, scratch.trig);
  CoverageAreas a;
  for (const glm::dvec4& s : scratch.samples) {
    const double area = s.w;
    a.total += area;
    const detail::SampleCoverage c = options.culling
                                         ? detail::classifySample(grid, glm::dvec3(s))
                                         : detail::classifySampleExhaustive(grid, glm::dvec3(s));
    if (c.exact) a.covered += area;
    if (c.sure) a.sure += area;
    if (c.possible) a.possible += area;
  }
  return a;
}

double areaFraction(double area, const CoverageAreas& a) {
  return a.total > 0.0 ? std::min(area / a.total, 1.0) : 0.0;
}

CandidateScore finish(double alpha_sum, const CoverageAreas& a, double k) {
  CandidateScore out;
  out.alpha_sum = alpha_sum;
  out.coverage = areaFraction(a.covered, a);
  out.score = std::pow(areaFraction(a.covered, a), k) * alpha_sum;
  out.score_lo = std::pow(areaFraction(a.sure, a), k) * alpha_sum;
  out.score_hi = std::pow(areaFraction(a.possible, a), k) * alpha_sum;
  return out;
}

CandidateScore scoreOne(const PointBins& bins, const CoverageGrid& grid, const Primitive& p,
                        const ScoringOptions& options, Scratch& scratch) {
  const double alpha_sum = detail::alphaSum(bins, detail::prepare(p), options.culling);
  return finish(alpha_sum, coverageOf(grid, p, options, scratch), options.area_exponent);
}

// An upper bound of 1 - 1/e = 0.63212..., the largest alpha_i.
constexpr double kAlphaBound = 0.6322;
// Relative margin of a bound over the score it bounds: the alpha sum and the impact bound add
// the same positive terms (or fewer) in different orders, so they differ by rounding only
// (under 1e-12 relative for a million points).
constexpr double kBoundMargin = 1e-9;
// Candidates scored exactly per round of scoreBest.
constexpr std::size_t kBestBatch = 512;

class CpuScorer final : public CandidateScorer {
 public:
  explicit CpuScorer(const ScoringOptions& options) : options_(options) {
    const unsigned hw = std::thread::hardware_concurrency();
    threads_ = options.threads > 0 ? options.threads : std::max(1, static_cast<int>(hw));
  }

  Status setPoints(const ScoringPoints& points) override {
    has_points_ = false;
    COAB_TRY(validateScoringPoints(points));
    Result<PointBins> bins = detail::buildPointBins(points);
    if (!bins.ok()) return bins.error();
    Result<CoverageGrid> grid = detail::buildCoverageGrid(points, kCpuCoverageCells);
    if (!grid.ok()) return grid.error();
    bins_ = std::move(bins).value();
    grid_ = std::move(grid).value();
    has_points_ = true;
    return Status::Ok();
  }

  Status score(std::span<const Primitive> candidates, std::span<CandidateScore> out) override {
    COAB_TRY(checkCall(candidates, out));
    return scoreAll(candidates, out);
  }

  Status scoreBest(std::span<const Primitive> candidates, std::span<CandidateScore> out,
                   std::size_t count, std::size_t& exact_prefix) override {
    COAB_TRY(checkCall(candidates, out));
    const std::size_t n = candidates.size();
    exact_prefix = n;
    if (count >= n) return scoreAll(candidates, out);
    count = std::max<std::size_t>(count, 1);
    const double k = options_.area_exponent;
    std::vector<CoverageAreas> areas;
    std::vector<double> bound;
    std::vector<std::uint32_t> order;
    std::vector<double> found;  // the exact scores so far
    try {
      areas.resize(n);
      bound.resize(n);
      order.resize(n);
      found.reserve(n);
    } catch (const std::bad_alloc&) {
      return outOfMemory("scoring candidates");
    }
    COAB_TRY(forEach(n, [&](std::size_t i, Scratch& scratch) {
      areas[i] = coverageOf(grid_, candidates[i], options_, scratch);
      const double alpha_bound =
          kAlphaBound * detail::impactBound(bins_, detail::prepare(candidates[i]));
      bound[i] = std::pow(areaFraction(areas[i].possible, areas[i]), k) * alpha_bound *
                 (1.0 + kBoundMargin);
    }));
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return bound[a] > bound[b]; });
    // Exact scores in decreasing order of bound, a batch at a time, until the count-th best score
    // found is above the next bound: every candidate left then scores below it.
    double threshold = -std::numeric_limits<double>::infinity();
    std::size_t done = 0;
    while (done < n && !(found.size() >= count && bound[order[done]] < threshold)) {
      const std::size_t first = done, end = std::min(n, done + kBestBatch);
      COAB_TRY(forEach(end - first, [&](std::size_t t, Scratch&) {
        const std::uint32_t i = order[first + t];
        const double alpha_sum =
            detail::alphaSum(bins_, detail::prepare(candidates[i]), options_.culling);
        out[i] = finish(alpha_sum, areas[i], k);
      }));
      for (std::size_t t = first; t < end; ++t)
        found.push_back(out[order[t]].score);
      done = end;
      if (found.size() >= count) {
        std::vector<double> top(found);
        std::nth_element(top.begin(), top.begin() + static_cast<std::ptrdiff_t>(count - 1),
                         top.end(), std::greater<double>());
        threshold = top[count - 1];
      }
    }
    if (done == n) return Status::Ok();
    for (std::size_t t = done; t < n; ++t) {
      CandidateScore bounded;
      bounded.score = bounded.score_lo = bounded.score_hi = bound[order[t]];
      bounded.alpha_sum = -1.0;
      out[order[t]] = bounded;
    }
    exact_prefix = 0;
    for (double f : found)
      exact_prefix += f >= threshold ? 1 : 0;
    return Status::Ok();
  }

  const char* backendName() const override { return "cpu"; }

 private:
  Status checkCall(std::span<const Primitive> candidates, std::span<CandidateScore> out) const {
    if (!has_points_) return invalid("scoring: no points set (call setPoints first)");
    if (candidates.size() != out.size()) {
      return invalid("scoring: " + std::to_string(candidates.size()) + " candidates but " +
                     std::to_string(out.size()) + " results");
    }
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      Status s = implicit::validatePrimitive(candidates[i]);
      if (!s.ok())
        return invalid("scoring: candidate " + std::to_string(i) + ": " + s.error().message);
    }
    return Status::Ok();
  }

  // score() on arguments checkCall accepted.
  Status scoreAll(std::span<const Primitive> candidates, std::span<CandidateScore> out) {
    return forEach(candidates.size(), [&](std::size_t i, Scratch& scratch) {
      out[i] = scoreOne(bins_, grid_, candidates[i], options_, scratch);
    });
  }

  // fn(i, scratch) for every i in [0, n), in tasks of kTaskSize taken from an atomic counter by
  // up to threads_ threads (this one included). fn writes only its own results, so the results
  // do not depend on which thread runs a task.
  template <typename Fn>
  Status forEach(std::size_t n, Fn&& fn) {
    if (n == 0) return Status::Ok();
    const std::size_t tasks = (n + kTaskSize - 1) / kTaskSize;
    const int workers = static_cast<int>(std::min<std::size_t>(threads_, tasks));
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    auto work = [&] {
      try {
        Scratch scratch;
        scratch.samples.reserve(static_cast<std::size_t>(options_.coverage_samples) + 256);
        for (;;) {
          const std::size_t t = next.fetch_add(1, std::memory_order_relaxed);
          if (t >= tasks) break;
          const std::size_t end = std::min(n, (t + 1) * kTaskSize);
          for (std::size_t i = t * kTaskSize; i < end; ++i)
            fn(i, scratch);
        }
      } catch (const std::bad_alloc&) {
        failed = true;
        next = tasks;  // the others stop at their next task
      }
    };
    std::vector<std::thread> pool;
    try {
      for (int w = 1; w < workers; ++w)
        pool.emplace_back(work);
    } catch (const std::system_error&) {
      // Fewer threads than asked: the ones started and this one share the work.
    } catch (const std::bad_alloc&) {
    }
    work();
    for (std::thread& t : pool)
      t.join();
    if (failed) return outOfMemory("scoring candidates");
    return Status::Ok();
  }

  ScoringOptions options_;
  int threads_ = 1;
  bool has_points_ = false;
  PointBins bins_;
  CoverageGrid grid_;
};

}  // namespace

Result<std::unique_ptr<CandidateScorer>> createCpuScorer(const ScoringOptions& options) {
  COAB_TRY(validateScoringOptions(options));
  try {
    return std::unique_ptr<CandidateScorer>(new CpuScorer(options));
  } catch (const std::bad_alloc&) {
    return outOfMemory("creating the scorer");
  }
}

Result<CandidateScore> scoreCandidate(const ScoringPoints& points, const Primitive& candidate,
                                      const ScoringOptions& options) {
  ScoringOptions one = options;
  one.threads = 1;
  Result<std::unique_ptr<CandidateScorer>> scorer = createCpuScorer(one);
  if (!scorer.ok()) return scorer.error();
  COAB_TRY((*scorer)->setPoints(points));
  CandidateScore out;
  COAB_TRY((*scorer)->score(std::span<const Primitive>(&candidate, 1),
                            std::span<CandidateScore>(&out, 1)));
  return out;
}

}  // namespace coab::abstraction
