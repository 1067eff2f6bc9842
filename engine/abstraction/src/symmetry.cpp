// Global reflective symmetry planes (paper section 3.2; DESIGN.md section 5, step 10).
//
// Candidates (symmetry.h): planes through the weighted centroid of M normal to the frame axes
// x, y, z and to the principal axes of the weighted covariance (eigenvectors by cyclic Jacobi
// rotations, largest variance first). A candidate is screened on a spread subset of M; one that
// passes is measured on all of M and refined by point-to-plane ICP on mirrored correspondences:
// each query point x_i is mirrored to y_i = reflect(x_i) and paired with the nearest point z_j of M
// within a search radius whose normal m_j agrees with x_i's mirrored normal (within 60 degrees,
// so a point on one face of a thin part is not paired with the opposite face), and a Gauss-Newton
// step moves the plane to minimize sum_i w_i (m_j . (y_i - z_j))^2. The radius shrinks from 4 to 1
// tolerance over the first steps against a coarser subset (a plane a few degrees off is pulled in
// without pairing points with the wrong part), then three steps against all of M polish it.
//
// Why refine: the axis-based candidates are exact only for an axis-aligned model (frame axes) or
// an exactly symmetric point set (principal axes). M is a random sample, so on the four chairs of
// scenes/default turned by arbitrary angles the principal axis is off by up to 0.73 degrees
// (mean 0.1-0.3), while its score is already 1.0; after refinement the error is 0.001-0.006
// degrees on the three exactly symmetric chairs (measurements in
// tests/abstraction/test_symmetry.cpp).
//
// Distances to M use the disk model of symmetry.h (each point stands for a disk of radius
// tolerance in its tangent plane), found by a radius query on a grid of cells at least 2
// tolerances wide.
//
// Selection: the score (fraction within tolerance) saturates at 1 and moves by single points
// between nearly equal planes, so it cannot tell a plane 0.1 degrees off from the exact one. The
// continuous mean_distance (weighted mean of min(mirror distance, tolerance)) can: among the raw
// and refined planes of all candidates, those within 1 degree of each other are one plane, and
// the one with the lowest mean_distance represents it.
#include "coab/abstraction/symmetry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "coab/abstraction/fidelity.h"

namespace coab::abstraction {

namespace {

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Ok when positions and weights have the same, non-zero size, every position is finite and every
// weight finite >= 0 with a positive sum (returned in *total).
bool validPoints(const PointSet& points, double* total) {
  if (points.positions.empty() || points.weights.size() != points.positions.size()) return false;
  double sum = 0.0;
  for (std::size_t i = 0; i < points.positions.size(); ++i) {
    if (!finite3(points.positions[i])) return false;
    const double w = points.weights[i];
    if (!std::isfinite(w) || w < 0.0) return false;
    sum += w;
  }
  *total = sum;
  return sum > 0.0 && std::isfinite(sum);
}

// Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations. Returns the
// eigenvalues in decreasing order (ties keep the axis order) and the unit eigenvectors, each with
// its largest-magnitude component positive.
void symmetricEigen(const glm::dmat3& m, std::array<double, 3>* values,
                    std::array<glm::dvec3, 3>* vectors) {
  double a[3][3];
  double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      a[i][j] = m[j][i];
  for (int sweep = 0; sweep < 64; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-30 * diag || off == 0.0) break;
    for (int p = 0; p < 2; ++p) {
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        // Rotation zeroing a[p][q] (Golub and Van Loan, algorithm 8.4.1).
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t =
            (theta >= 0.0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < 3; ++k) {  // A <- A J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A <- J^T A
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {  // V <- V J
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  std::array<int, 3> order = {0, 1, 2};
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return a[x][x] > a[y][y]; });
  for (int r = 0; r < 3; ++r) {
    const int k = order[r];
    (*values)[r] = a[k][k];
    glm::dvec3 e(v[0][k], v[1][k], v[2][k]);
    e = glm::normalize(e);
    int big = 0;
    for (int i = 1; i < 3; ++i)
      if (std::abs(e[i]) > std::abs(e[big])) big = i;
    if (e[big] < 0.0) e = -e;
    (*vectors)[r] = e;
  }
}

// The plane n . x = offset with its normal made unit and canonical (largest-magnitude component
// positive; the offset follows).
implicit::MirrorPlane canonicalPlane(glm::dvec3 n, double offset) {
  const double len = glm::length(n);
  n /= len;
  offset /= len;
  int big = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(n[i]) > std::abs(n[big])) big = i;
  if (n[big] < 0.0) {
    n = -n;
    offset = -offset;
  }
  implicit::MirrorPlane plane;
  plane.normal = n;
  plane.offset = offset;
  return plane;
}

// About `m` indices spread evenly over [0, n) (all of them when n <= m).
std::vector<std::size_t> spreadIndices(std::size_t n, std::size_t m) {
  std::vector<std::size_t> out;
  const std::size_t k = std::min(n, m);
  out.reserve(k);
  for (std::size_t i = 0; i < k; ++i)
    out.push_back(i * n / k);
  return out;
}

// The distance from y to M's surface as M's points stand for it (symmetry.h): min over the points
// z_j within tolerance + rho of y of the distance from y to the disk of radius rho around z_j in
// its tangent plane (rho = tolerance with normals; 0, the point itself, without). A value over
// `tolerance` (or +infinity) means unmatched. The search stops once the distance is at most
// `good_enough` (tolerance: any match will do; smaller: the distance itself is wanted).
double surfaceDistance(const PointSet& points, bool has_normals, const NearestPointIndex& index,
                       const glm::dvec3& y, double tolerance, double good_enough) {
  const double rho = has_normals ? tolerance : 0.0;
  const double rho2 = rho * rho;
  const double stop2 = good_enough * good_enough;
  double best2 = std::numeric_limits<double>::infinity();
  index.anyWithin(y, tolerance + rho, [&](std::size_t j) {
    const glm::dvec3 v = y - points.positions[j];
    double d2 = glm::dot(v, v);
    if (has_normals) {
      const glm::dvec3& m = points.normals[j];
      if (glm::dot(m, m) > 0.25) {  // a unit normal (a zero one: the point itself)
        const double h = glm::dot(m, v);
        const double t2 = std::max(0.0, d2 - h * h);  // squared tangential offset
        if (t2 <= rho2) {
          d2 = h * h;
        } else {
          const double e = std::sqrt(t2) - rho;
          d2 = h * h + e * e;
        }
      }
    }
    best2 = std::min(best2, d2);
    return best2 <= stop2;
  });
  return std::sqrt(best2);
}

// The weighted fraction of the points `queries` of `points` whose mirror image is matched.
double scoreWith(const PointSet& points, bool has_normals, std::span<const std::size_t> queries,
                 const NearestPointIndex& index, const implicit::MirrorPlane& plane,
                 double tolerance) {
  double matched = 0.0, total = 0.0;
  for (const std::size_t i : queries) {
    const double w = points.weights[i];
    if (w == 0.0) continue;
    total += w;
    const glm::dvec3 y = plane.reflect(points.positions[i]);
    if (surfaceDistance(points, has_normals, index, y, tolerance, tolerance) <= tolerance) {
      matched += w;
    }
  }
  return total > 0.0 ? std::min(1.0, matched / total) : 0.0;
}

// Point-to-plane ICP on mirrored correspondences (see the file comment): each Gauss-Newton step
// minimizes sum_i w_i (m_j . (reflect(x_i) - z_j))^2 over the plane, for x_i in `queries`, z_j the
// nearest point of `target` to reflect(x_i) within the current search radius and m_j its unit
// normal. With reflect(x) = x - 2 s n, s = n . x - d, a step n += a u + b v (u, v spanning the
// plane), d += e changes the residual by
//   -2 a ((u . x)(m . n) + s (m . u)) - 2 b ((v . x)(m . n) + s (m . v)) + 2 e (m . n).
// This is one such step with correspondences searched within `radius`; false when there are too
// few pairs or the system is singular (the plane is then left as it is).
bool icpStep(const PointSet& points, std::span<const std::size_t> queries, const PointSet& target,
             const NearestPointIndex& target_index, double radius, implicit::MirrorPlane* plane) {
  const glm::dvec3 n = plane->normal;
  // Tangent basis of the plane.
  const glm::dvec3 helper =
      std::abs(n.x) < 0.9 ? glm::dvec3(1.0, 0.0, 0.0) : glm::dvec3(0.0, 1.0, 0.0);
  const glm::dvec3 u = glm::normalize(glm::cross(n, helper));
  const glm::dvec3 v = glm::cross(n, u);
  glm::dmat3 jtj(0.0);
  glm::dvec3 jtr(0.0);
  std::size_t pairs = 0;
  for (const std::size_t i : queries) {
    const double w = points.weights[i];
    if (w == 0.0) continue;
    const glm::dvec3& x = points.positions[i];
    const glm::dvec3 y = plane->reflect(x);
    std::size_t j = 0;
    if (!(target_index.nearestWithin(y, radius, &j) <= radius)) continue;
    const glm::dvec3& m = target.normals[j];
    if (!(glm::dot(m, m) > 0.25)) continue;  // no usable normal
    // The mirrored normal of x_i must agree with m_j (either orientation: normals of a soup are
    // not consistently oriented).
    const glm::dvec3& nx = points.normals[i];
    const glm::dvec3 ny = nx - 2.0 * glm::dot(n, nx) * n;
    if (std::abs(glm::dot(m, ny)) < 0.5) continue;
    const double s = glm::dot(n, x) - plane->offset;
    const double mn = glm::dot(m, n);
    const glm::dvec3 jac(-2.0 * (glm::dot(u, x) * mn + s * glm::dot(m, u)),
                         -2.0 * (glm::dot(v, x) * mn + s * glm::dot(m, v)), 2.0 * mn);
    const double residual = glm::dot(m, y - target.positions[j]);
    jtj += w * glm::outerProduct(jac, jac);
    jtr += w * residual * jac;
    ++pairs;
  }
  if (pairs < 8) return false;
  const double trace = jtj[0][0] + jtj[1][1] + jtj[2][2];
  if (!(trace > 0.0) || !std::isfinite(trace)) return false;
  jtj += glm::dmat3(1e-9 * trace);
  const double det = glm::determinant(jtj);
  if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
  glm::dvec3 step = -(glm::inverse(jtj) * jtr);
  if (!finite3(step)) return false;
  // Bound the rotation of one step (0.1 rad): bad correspondences must not throw the plane.
  const double turn = std::hypot(step.x, step.y);
  if (turn > 0.1) step *= 0.1 / turn;
  *plane = canonicalPlane(glm::normalize(n + step.x * u + step.y * v), plane->offset + step.z);
  return true;
}

implicit::MirrorPlane refinePlane(const PointSet& points, std::span<const std::size_t> queries,
                                  const PointSet& target, const NearestPointIndex& target_index,
                                  std::span<const std::size_t> polish_queries,
                                  const NearestPointIndex& full_index, implicit::MirrorPlane plane,
                                  double tolerance) {
  constexpr double kRadii[] = {4.0, 2.0, 1.0, 1.0, 1.0, 1.0};
  for (const double radius_factor : kRadii) {
    if (!icpStep(points, queries, target, target_index, radius_factor * tolerance, &plane)) break;
  }
  for (int k = 0; k < 3; ++k) {
    if (!icpStep(points, polish_queries, points, full_index, tolerance, &plane)) break;
  }
  return plane;
}

// Score and mean truncated mirror distance of a plane over all of M. A point's distance is
// resolved down to kDistancePrecision tolerances (a match that close ends its search).
constexpr double kDistancePrecision = 1e-2;

SymmetryPlane evaluate(const PointSet& points, bool has_normals, double total,
                       const NearestPointIndex& index, const implicit::MirrorPlane& plane,
                       double tolerance) {
  double matched = 0.0, distance = 0.0;
  for (std::size_t i = 0; i < points.positions.size(); ++i) {
    const double w = points.weights[i];
    if (w == 0.0) continue;
    const double d = surfaceDistance(points, has_normals, index, plane.reflect(points.positions[i]),
                                     tolerance, kDistancePrecision * tolerance);
    if (d <= tolerance) {
      matched += w;
      distance += w * d;
    } else {
      distance += w * tolerance;
    }
  }
  SymmetryPlane out;
  out.plane = plane;
  out.score = std::min(1.0, matched / total);
  out.mean_distance = distance / total;
  return out;
}

}  // namespace

double symmetryScore(const PointSet& points, const implicit::MirrorPlane& plane, double tolerance) {
  double total = 0.0;
  if (!validPoints(points, &total) || !(tolerance > 0.0) || !std::isfinite(tolerance)) return 0.0;
  const double len = glm::length(plane.normal);
  if (!(len > 0.0) || !std::isfinite(len) || !std::isfinite(plane.offset)) return 0.0;
  const implicit::MirrorPlane unit = canonicalPlane(plane.normal, plane.offset);
  const NearestPointIndex index(points.positions, 2.0 * tolerance);
  const std::vector<std::size_t> all = spreadIndices(points.size(), points.size());
  return scoreWith(points, points.normals.size() == points.size(), all, index, unit, tolerance);
}

std::vector<SymmetryPlane> findSymmetryPlanes(const PointSet& points,
                                              const SymmetryOptions& options) {
  double total = 0.0;
  if (!validPoints(points, &total)) return {};
  if (!(options.tolerance > 0.0) || !std::isfinite(options.tolerance) ||
      !(options.min_score >= 0.0 && options.min_score <= 1.0)) {
    return {};
  }
  const std::size_t n = points.size();

  // Weighted centroid and covariance.
  glm::dvec3 centroid(0.0);
  for (std::size_t i = 0; i < n; ++i)
    centroid += points.weights[i] * points.positions[i];
  centroid /= total;
  glm::dmat3 covariance(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 d = points.positions[i] - centroid;
    covariance += (points.weights[i] / total) * glm::outerProduct(d, d);
  }
  std::array<double, 3> values{};
  std::array<glm::dvec3, 3> axes{};
  symmetricEigen(covariance, &values, &axes);

  // Frame axes first, then the principal axes.
  std::vector<glm::dvec3> normals = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
  normals.insert(normals.end(), axes.begin(), axes.end());

  // Cells of at least 2 tolerances: a disk query reaches over 2 tolerances.
  const NearestPointIndex index(points.positions, 2.0 * options.tolerance);
  // Screening and refinement work on spread subsets: kScreen queries estimate a candidate's score
  // (to within about 0.02), kRefineQueries queries against kRefineTargets targets drive the coarse
  // ICP steps (a coarser target set keeps the wide search radius a few cells across), and
  // kPolishQueries queries against all of M the fine ones.
  constexpr std::size_t kScreen = 2000, kRefineQueries = 2000, kRefineTargets = 5000,
                        kPolishQueries = 5000;
  const std::vector<std::size_t> screen = spreadIndices(n, kScreen);
  const std::vector<std::size_t> refine_queries = spreadIndices(n, kRefineQueries);
  const std::vector<std::size_t> polish_queries = spreadIndices(n, kPolishQueries);
  const bool has_normals = points.normals.size() == n;
  PointSet target;
  if (has_normals) {
    for (const std::size_t i : spreadIndices(n, kRefineTargets)) {
      target.positions.push_back(points.positions[i]);
      target.normals.push_back(points.normals[i]);
    }
  }
  const NearestPointIndex target_index(target.positions);

  // Raw and refined planes of every candidate that passes the screening, in candidate order.
  std::vector<SymmetryPlane> fits;
  const double cos_limit = std::cos(std::numbers::pi / 180.0);
  auto nearFit = [&](const glm::dvec3& normal) {
    for (const SymmetryPlane& f : fits) {
      if (std::abs(glm::dot(f.plane.normal, normal)) >= cos_limit) return true;
    }
    return false;
  };
  for (const glm::dvec3& normal : normals) {
    const implicit::MirrorPlane raw = canonicalPlane(normal, glm::dot(normal, centroid));
    // A candidate within 1 degree of a plane already measured (a principal axis next to a frame
    // axis) would refine to the same plane: skipped. One whose screened score is under half of
    // min_score is neither refined (the ICP only pulls in planes that are nearly right) nor
    // reported.
    if (nearFit(raw.normal)) continue;
    if (scoreWith(points, has_normals, screen, index, raw, options.tolerance) <
        0.5 * options.min_score) {
      continue;
    }
    fits.push_back(evaluate(points, has_normals, total, index, raw, options.tolerance));
    if (has_normals) {
      const implicit::MirrorPlane refined =
          refinePlane(points, refine_queries, target, target_index, polish_queries, index, raw,
                      options.tolerance);
      fits.push_back(evaluate(points, has_normals, total, index, refined, options.tolerance));
    }
  }

  // Group the fits whose normals are within 1 degree; the lowest mean_distance represents a group
  // (stable: on ties the earlier fit). Then keep those with score >= min_score, best first.
  std::stable_sort(fits.begin(), fits.end(), [](const SymmetryPlane& x, const SymmetryPlane& y) {
    return x.mean_distance < y.mean_distance;
  });
  std::vector<SymmetryPlane> groups;
  for (const SymmetryPlane& f : fits) {
    bool duplicate = false;
    for (const SymmetryPlane& g : groups) {
      if (std::abs(glm::dot(g.plane.normal, f.plane.normal)) >= cos_limit) duplicate = true;
    }
    if (!duplicate) groups.push_back(f);
  }
  std::vector<SymmetryPlane> out;
  for (const SymmetryPlane& g : groups) {
    if (g.score >= options.min_score) out.push_back(g);
  }
  std::stable_sort(out.begin(), out.end(), [](const SymmetryPlane& x, const SymmetryPlane& y) {
    return x.score > y.score;
  });
  return out;
}

}  // namespace coab::abstraction
