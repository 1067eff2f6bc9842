// Fidelity of an abstraction level to the original model (DESIGN.md section 9): symmetric Chamfer
// distance and the 95th percentile of the symmetric point-to-set distances, over area-uniform
// samples of both surfaces, in the normalized frame (so they are fractions of the box diagonal).
//
//   d(a, B) = min_{b in B} |a - b| (exact, by an exact uniform grid over B)
//   chamfer     = (mean_{a in A} d(a, B) + mean_{b in B} d(b, A)) / 2
//   hausdorff95 = the 95th percentile of { d(a, B) : a in A } united with { d(b, A) : b in B }
//                 (nearest-rank definition: the ceil(0.95 n)-th smallest of the n = |A| + |B|
//                 values, rank computed in integers)
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"

namespace coab::abstraction {

struct Fidelity {
  double chamfer = 0.0;
  double hausdorff95 = 0.0;
};

// Errors: kInvalidArgument (an empty set, a non-finite point).
Result<Fidelity> measureFidelity(std::span<const glm::dvec3> a, std::span<const glm::dvec3> b);

// The nearest-rank percentile used above: the k-th smallest of the n `values` with
// k = ceil(percent * n / 100) computed in integers (k >= 1), percent clamped to [1, 100]; NaN for
// an empty list. Reorders `values` (partial selection, O(n)).
double nearestRankPercentile(std::span<double> values, int percent);

// Nearest-neighbour queries against a fixed point set: an exact uniform grid (cells of about
// 2 points each on average over the occupied cells, the size adapted to sets that lie on surfaces
// or curves; at most 8 cells per point), searched in growing shells of cells until the best
// distance is proven: a query's answer is exactly that of a brute-force scan over
// |p - query|^2 in double (on exact ties, the lowest index). Non-finite points are kept (so
// indices stay those of the input) but never returned. At most 2^32 - 1 points. Const queries may
// run concurrently from several threads.
class NearestPointIndex {
 public:
  // `min_cell_size` (frame units; 0 or less: none) bounds the cell edge from below, for an index
  // asked mostly radius queries of about that size (fewer, fuller cells to visit).
  explicit NearestPointIndex(std::span<const glm::dvec3> points, double min_cell_size = 0.0);
  // The distance from `query` to the nearest point (+infinity for an empty set, a set with no
  // finite point, or a non-finite query) and, when one is found and `index` is not null, its index.
  double nearest(const glm::dvec3& query, std::size_t* index = nullptr) const;
  // As nearest, but only points within `max_distance` (inclusive) are considered: +infinity (and
  // `index` untouched) when there is none. Cheaper than nearest for queries far from the set.
  double nearestWithin(const glm::dvec3& query, double max_distance,
                       std::size_t* index = nullptr) const;
  // Whether some point lies within `radius` (inclusive) of `query`: stops at the first one found,
  // so it is the cheapest query (the symmetry score's test).
  bool hasPointWithin(const glm::dvec3& query, double radius) const;
  // Calls visit(i) (a std::size_t point index; returns bool) for the finite points within `radius`
  // (inclusive) of `query`, in no fixed order, until a call returns true; returns whether one did.
  // Pass the callable as a temporary or a non-const lvalue.
  template <typename Visit>
  bool anyWithin(const glm::dvec3& query, double radius, Visit&& visit) const {
    using V = std::remove_reference_t<Visit>;
    return visitWithin(query, radius, &visit, [](void* context, std::size_t i) -> bool {
      return (*static_cast<V*>(context))(i);
    });
  }
  std::size_t size() const { return points_.size(); }
  const glm::dvec3& point(std::size_t i) const { return points_[i]; }

 private:
  bool visitWithin(const glm::dvec3& query, double radius, void* context,
                   bool (*visit)(void*, std::size_t)) const;
  // The shell search behind the queries; `first_hit` stops at the first point within
  // max_distance.
  double search(const glm::dvec3& query, double max_distance, bool first_hit,
                std::size_t* index) const;

  std::vector<glm::dvec3> points_;
  std::vector<std::uint32_t> cell_start_;  // CSR over the cells
  std::vector<std::uint32_t> cell_points_;
  glm::dvec3 origin_{0.0};
  double cell_size_ = 1.0;
  glm::ivec3 dims_{1};
  double slack_ = 0.0;  // rounding allowance of the cell bounds (frame units)
};

}  // namespace coab::abstraction
