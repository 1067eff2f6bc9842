// Fidelity metrics of DESIGN.md section 9 (symmetric Chamfer distance, nearest-rank 95th
// percentile of the point-to-set distances) and the exact nearest-point index they and the
// symmetry test (symmetry.cpp) use.
//
// NearestPointIndex: a uniform grid of cubic cells stored as CSR (cell_start_ / cell_points_).
// The cell size starts from the bounding box's volume (2 points per cell if the set filled its
// box) and shrinks while the occupied cells hold more than 4 points on average (surface samples
// fill only a thin layer of the box: for them the occupied-cell count grows with 1/size^2), within
// a budget of 8 cells per point. A query visits the shells of cells at Chebyshev distance
// r = 0, 1, 2, ... around its (clamped) cell, skipping cells whose box is farther than the best
// distance so far, and stops once every cell outside the searched block is provably farther than
// the best point found (each bound loosened by a rounding allowance, so the answer is exact).
// Radius queries (anyWithin) visit the block of cells the ball reaches, the query's own first.
#include "coab/abstraction/fidelity.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <glm/geometric.hpp>

namespace coab::abstraction {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kCellsPerPoint = 8;
constexpr double kTargetPerCell = 2.0;

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

double maxAbs(const glm::dvec3& v) {
  return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
}

}  // namespace

NearestPointIndex::NearestPointIndex(std::span<const glm::dvec3> points, double min_cell_size)
    : points_(points.begin(), points.end()) {
  glm::dvec3 lo(kInf), hi(-kInf);
  std::int64_t finite_count = 0;
  for (const glm::dvec3& p : points_) {
    if (!finite3(p)) continue;
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
    ++finite_count;
  }
  if (finite_count == 0) {
    cell_start_.assign(2, 0);
    return;
  }
  origin_ = lo;
  const glm::dvec3 extent = hi - lo;
  const double longest = std::max({extent.x, extent.y, extent.z});
  slack_ = 1e-12 * (longest + std::max(maxAbs(lo), maxAbs(hi))) + 1e-300;

  auto dimsFor = [&](double cs, std::int64_t* total) {
    glm::ivec3 d;
    std::int64_t prod = 1;
    for (int a = 0; a < 3; ++a) {
      const double cells = std::ceil(extent[a] / cs);
      // Clamped before the conversion; a count over the budget is rejected below anyway.
      const std::int64_t c = std::max<std::int64_t>(
          1, static_cast<std::int64_t>(std::min(cells, static_cast<double>(1 << 30))));
      d[a] = static_cast<int>(c);
      prod = std::min<std::int64_t>(prod * c, std::int64_t{1} << 40);
    }
    *total = prod;
    return d;
  };
  auto cellOf = [&](const glm::dvec3& p, double cs, const glm::ivec3& d) {
    std::int64_t id = 0;
    for (int a = 2; a >= 0; --a) {
      const double f = std::floor((p[a] - origin_[a]) / cs);
      const int i = static_cast<int>(std::clamp(f, 0.0, static_cast<double>(d[a] - 1)));
      id = id * d[a] + i;
    }
    return id;
  };

  // Cell ids are 32-bit: at most 2^31 cells whatever the count.
  const std::int64_t budget = std::min<std::int64_t>(
      std::max<std::int64_t>(64, kCellsPerPoint * finite_count), std::int64_t{1} << 31);
  // A set spread over more than the double range (extent overflows) gets one cell: still exact.
  const bool gridded = longest > 0.0 && std::isfinite(longest) && std::isfinite(slack_);
  double cs = 1.0;
  glm::ivec3 dims(1);
  if (gridded) {
    // Volume guess (at most n / 2 cells in all), then shrink for sets thinner than their box.
    cs = longest / std::cbrt(static_cast<double>(finite_count) / kTargetPerCell);
    std::int64_t total = 0;
    dims = dimsFor(cs, &total);
    std::vector<std::uint8_t> occupied;
    for (int iter = 0; iter < 6; ++iter) {
      occupied.assign(static_cast<std::size_t>(total), 0);
      std::int64_t count = 0;
      for (const glm::dvec3& p : points_) {
        if (!finite3(p)) continue;
        std::uint8_t& o = occupied[static_cast<std::size_t>(cellOf(p, cs, dims))];
        count += o == 0;
        o = 1;
      }
      const double per_cell = static_cast<double>(finite_count) / static_cast<double>(count);
      if (per_cell <= 2.0 * kTargetPerCell) break;
      const double next_cs = cs * std::sqrt(kTargetPerCell / per_cell);
      std::int64_t next_total = 0;
      const glm::ivec3 next_dims = dimsFor(next_cs, &next_total);
      if (next_total > budget) break;
      cs = next_cs;
      dims = next_dims;
      total = next_total;
    }
  }
  if (gridded && std::isfinite(min_cell_size) && cs < min_cell_size) {
    cs = min_cell_size;
    std::int64_t total = 0;
    dims = dimsFor(cs, &total);
  }
  if (!std::isfinite(slack_)) slack_ = kInf;
  cell_size_ = cs;
  dims_ = dims;

  // CSR: counts, exclusive prefix sums, then a stable fill (points in index order in each cell).
  const std::size_t cells = static_cast<std::size_t>(dims_.x) * dims_.y * dims_.z;
  cell_start_.assign(cells + 1, 0);
  std::vector<std::uint32_t> cell_of(points_.size(), 0);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (!finite3(points_[i])) continue;
    cell_of[i] = static_cast<std::uint32_t>(cellOf(points_[i], cs, dims_));
    ++cell_start_[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c)
    cell_start_[c + 1] += cell_start_[c];
  cell_points_.resize(static_cast<std::size_t>(finite_count));
  std::vector<std::uint32_t> cursor(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (!finite3(points_[i])) continue;
    cell_points_[cursor[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }
}

double NearestPointIndex::nearest(const glm::dvec3& query, std::size_t* index) const {
  return search(query, kInf, false, index);
}

double NearestPointIndex::nearestWithin(const glm::dvec3& query, double max_distance,
                                        std::size_t* index) const {
  return search(query, max_distance, false, index);
}

bool NearestPointIndex::hasPointWithin(const glm::dvec3& query, double radius) const {
  return search(query, radius, true, nullptr) <= radius;
}

double NearestPointIndex::search(const glm::dvec3& query, double max_distance, bool first_hit,
                                 std::size_t* index) const {
  if (cell_points_.empty() || !finite3(query) || !(max_distance >= 0.0)) return kInf;
  const double slack = slack_ + 1e-12 * maxAbs(query);
  // Best so far: squared distance and index; `limit2` bounds what may still be accepted.
  double best2 = kInf;
  std::uint32_t best = 0;
  bool found = false;
  const double limit2 = max_distance == kInf ? kInf : max_distance * max_distance;

  // The query's cell (clamped into the grid) and its distance to the grid's box on each axis
  // (0 inside; loosened by the slack).
  glm::ivec3 c;
  glm::dvec3 outside;
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((query[a] - origin_[a]) / cell_size_);
    c[a] = static_cast<int>(std::clamp(f, 0.0, static_cast<double>(dims_[a] - 1)));
    const double grid_hi = origin_[a] + dims_[a] * cell_size_;
    outside[a] = std::max({origin_[a] - query[a] - slack, query[a] - grid_hi - slack, 0.0});
  }

  // Returns true when the search may stop (first_hit and a point found).
  auto scanCell = [&](int x, int y, int z) {
    // Lower bound of the distance from the query to the cell's box.
    double box2 = 0.0;
    const int ijk[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
      const double lo = origin_[a] + ijk[a] * cell_size_;
      const double hi = lo + cell_size_;
      const double d = std::max({lo - query[a], query[a] - hi, 0.0});
      const double dl = std::max(0.0, d - slack);
      box2 += dl * dl;
    }
    if (box2 > best2 || box2 > limit2) return false;
    const std::size_t id = (static_cast<std::size_t>(z) * dims_.y + y) * dims_.x + x;
    for (std::uint32_t k = cell_start_[id]; k < cell_start_[id + 1]; ++k) {
      const std::uint32_t i = cell_points_[k];
      const glm::dvec3 d = points_[i] - query;
      const double d2 = glm::dot(d, d);
      if (d2 > limit2) continue;
      if (!found || d2 < best2 || (d2 == best2 && i < best)) {
        best2 = d2;
        best = i;
        found = true;
        if (first_hit) return true;
      }
    }
    return false;
  };

  const int max_r = std::max({dims_.x, dims_.y, dims_.z});
  for (int r = 0; r <= max_r; ++r) {
    const int z0 = std::max(0, c.z - r), z1 = std::min(dims_.z - 1, c.z + r);
    const int y0 = std::max(0, c.y - r), y1 = std::min(dims_.y - 1, c.y + r);
    const int x0 = std::max(0, c.x - r), x1 = std::min(dims_.x - 1, c.x + r);
    bool stop = false;
    for (int z = z0; z <= z1 && !stop; ++z) {
      for (int y = y0; y <= y1 && !stop; ++y) {
        if (std::abs(z - c.z) == r || std::abs(y - c.y) == r) {
          for (int x = x0; x <= x1 && !stop; ++x)
            stop = scanCell(x, y, z);
        } else {
          if (c.x - r >= 0) stop = scanCell(c.x - r, y, z);
          if (!stop && r > 0 && c.x + r < dims_.x) stop = scanCell(c.x + r, y, z);
        }
      }
    }
    if (stop) break;
    // Every cell not yet visited lies in the grid beyond one face of the block [c - r, c + r]:
    // its distance from the query is at least that of the slab of the grid beyond that face
    // (the gap to the face along its axis, and on the other axes the query's distance to the
    // grid, which matters for queries outside it).
    double bound2 = kInf;
    for (int a = 0; a < 3; ++a) {
      double others2 = 0.0;
      for (int b = 0; b < 3; ++b) {
        if (b != a) others2 += outside[b] * outside[b];
      }
      if (c[a] - r - 1 >= 0) {
        const double gap = query[a] - (origin_[a] + (c[a] - r) * cell_size_) - slack;
        bound2 = std::min(bound2, std::max(0.0, gap) * std::max(0.0, gap) + others2);
      }
      if (c[a] + r + 1 < dims_[a]) {
        const double gap = origin_[a] + (c[a] + r + 1) * cell_size_ - query[a] - slack;
        bound2 = std::min(bound2, std::max(0.0, gap) * std::max(0.0, gap) + others2);
      }
    }
    if (bound2 == kInf) break;           // the whole grid has been searched
    if (bound2 > limit2) break;          // nothing farther can be accepted
    if (found && best2 < bound2) break;  // nothing farther can be as near
  }
  if (!found) return kInf;
  if (index) *index = best;
  return std::sqrt(best2);
}

bool NearestPointIndex::visitWithin(const glm::dvec3& query, double radius, void* context,
                                    bool (*visit)(void*, std::size_t)) const {
  if (cell_points_.empty() || !finite3(query) || !(radius >= 0.0) || !std::isfinite(radius)) {
    return false;
  }
  const double slack = slack_ + 1e-12 * maxAbs(query);
  const double r2 = radius * radius;
  // The block of cells the query's ball (grown by the slack) can reach.
  glm::ivec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double f0 = std::floor((query[a] - radius - slack - origin_[a]) / cell_size_);
    const double f1 = std::floor((query[a] + radius + slack - origin_[a]) / cell_size_);
    if (f1 < 0.0 || f0 > dims_[a] - 1) return false;
    lo[a] = static_cast<int>(std::max(f0, 0.0));
    hi[a] = static_cast<int>(std::min(f1, static_cast<double>(dims_[a] - 1)));
  }
  auto scanCell = [&](int x, int y, int z) {
    const int ijk[3] = {x, y, z};
    double box2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double cell_lo = origin_[a] + ijk[a] * cell_size_;
      const double d = std::max({cell_lo - query[a], query[a] - cell_lo - cell_size_, 0.0});
      const double dl = std::max(0.0, d - slack);
      box2 += dl * dl;
    }
    if (box2 > r2) return false;
    const std::size_t id = (static_cast<std::size_t>(z) * dims_.y + y) * dims_.x + x;
    for (std::uint32_t k = cell_start_[id]; k < cell_start_[id + 1]; ++k) {
      const std::uint32_t i = cell_points_[k];
      const glm::dvec3 d = points_[i] - query;
      if (glm::dot(d, d) <= r2 && visit(context, i)) return true;
    }
    return false;
  };
  // The query's own cell first (where an early stop is likeliest), then the rest of the block.
  glm::ivec3 c;
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((query[a] - origin_[a]) / cell_size_);
    c[a] = static_cast<int>(std::clamp(f, static_cast<double>(lo[a]), static_cast<double>(hi[a])));
  }
  if (scanCell(c.x, c.y, c.z)) return true;
  for (int z = lo.z; z <= hi.z; ++z) {
    for (int y = lo.y; y <= hi.y; ++y) {
      for (int x = lo.x; x <= hi.x; ++x) {
        if (x == c.x && y == c.y && z == c.z) continue;
        if (scanCell(x, y, z)) return true;
      }
    }
  }
  return false;
}

double nearestRankPercentile(std::span<double> values, int percent) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::uint64_t n = values.size();
  const std::uint64_t p = static_cast<std::uint64_t>(std::clamp(percent, 1, 100));
  const std::uint64_t rank = std::max<std::uint64_t>(1, (p * n + 99) / 100);  // ceil(p n / 100)
  auto nth = values.begin() + static_cast<std::ptrdiff_t>(rank - 1);
  std::nth_element(values.begin(), nth, values.end());
  return *nth;
}

Result<Fidelity> measureFidelity(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b) {
  if (a.empty() || b.empty()) {
    return makeError(ErrorCode::kInvalidArgument, "fidelity: a point set is empty");
  }
  for (int s = 0; s < 2; ++s) {
    const std::span<const glm::dvec3> set = s == 0 ? a : b;
    for (std::size_t i = 0; i < set.size(); ++i) {
      if (!finite3(set[i])) {
        return makeError(ErrorCode::kInvalidArgument, std::string("fidelity: point ") +
                                                          std::to_string(i) + " of set " +
                                                          (s == 0 ? "A" : "B") + " is not finite");
      }
    }
  }
  std::vector<double> distances(a.size() + b.size());
  double sum_a = 0.0, sum_b = 0.0;
  {
    const NearestPointIndex index_b(b);
    for (std::size_t i = 0; i < a.size(); ++i) {
      distances[i] = index_b.nearest(a[i]);
      sum_a += distances[i];
    }
  }
  {
    const NearestPointIndex index_a(a);
    for (std::size_t i = 0; i < b.size(); ++i) {
      distances[a.size() + i] = index_a.nearest(b[i]);
      sum_b += distances[a.size() + i];
    }
  }
  Fidelity out;
  out.chamfer =
      0.5 * (sum_a / static_cast<double>(a.size()) + sum_b / static_cast<double>(b.size()));
  out.hausdorff95 = nearestRankPercentile(distances, 95);
  return out;
}

}  // namespace coab::abstraction
