// The point set M and the normalized frame (paper section 3.3.1; DESIGN.md sections 3 and 5,
// step 1).
//
// Area-uniform stratified sampling along the cumulative-area CDF ("systematic sampling"): with the
// triangles' areas laid end to end on [0, total), sample k of n sits at u_k = (k + xi) / n * total
// for one uniform xi in [0, 1). Any interval of the CDF of length L * total then holds
// floor(n L) or ceil(n L) samples, so every triangle gets floor or ceil of its area share, and
// since xi is uniform every point of the CDF is equally likely to carry a sample (area-uniform).
// Inside its triangle (a, b, c), the sample's CDF fraction r1 = (u_k - start) / area and a fresh
// uniform r2 give the point through the square-root barycentric mapping (Osada et al. 2002,
// "Shape distributions", eq. 1):
//     p = (1 - sqrt(r1)) a + sqrt(r1) (1 - r2) b + sqrt(r1) r2 c
// r1 is the area fraction of the sub-triangle (a, b', c') that p's band closes, so it is uniform
// and a triangle's several samples fall in bands of equal area (stratified inside it as well).
// The samples are produced in increasing u, so one merged sweep over the CDF finds every sample's
// triangle: O(triangles + samples).
#include "coab/abstraction/point_set.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>

#include <glm/geometric.hpp>

#include "coab/core/random.h"
#include "coab/implicit/tessellate.h"

namespace coab::abstraction {

namespace {

constexpr int kMaxSamples = 10'000'000;

Error invalid(const std::string& message) {
  return makeError(ErrorCode::kInvalidArgument, message);
}

bool finite3(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// The stratified sampler shared by sampleSurface and sampleTriangles. Positions are mapped to the
// frame by (p - offset) / scale (scale > 0); the CDF is built in input units (it is invariant
// under the uniform scale). `what` names the input in messages.
Result<PointSet> sampleArea(std::span<const glm::vec3> positions,
                            std::span<const glm::uvec3> triangles, double scale,
                            const glm::dvec3& offset, int count, std::uint64_t seed,
                            const char* what) {
  if (count < 1 || count > kMaxSamples) {
    return invalid(std::string(what) + ": sample count " + std::to_string(count) +
                   " is outside [1, " + std::to_string(kMaxSamples) + "]");
  }
  if (triangles.empty()) return invalid(std::string(what) + ": no triangle to sample");

  // Cumulative areas of the triangles of positive area (cum[j] = end of triangle tri[j]).
  std::vector<double> cum;
  std::vector<std::uint32_t> tri;
  cum.reserve(triangles.size());
  tri.reserve(triangles.size());
  const std::size_t vertex_count = positions.size();
  double total = 0.0;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const glm::uvec3& f = triangles[t];
    if (f.x >= vertex_count || f.y >= vertex_count || f.z >= vertex_count) {
      return invalid(std::string(what) + ": triangle " + std::to_string(t) +
                     " has a vertex index out of range");
    }
    const glm::dvec3 a(positions[f.x]), b(positions[f.y]), c(positions[f.z]);
    const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
    if (!std::isfinite(area)) {
      return invalid(std::string(what) + ": triangle " + std::to_string(t) +
                     " has a non-finite area");
    }
    if (!(area > 0.0)) continue;
    total += area;
    cum.push_back(total);
    tri.push_back(static_cast<std::uint32_t>(t));
  }
  if (!(total > 0.0) || !std::isfinite(total)) {
    return invalid(std::string(what) + ": the surface has zero or non-finite area");
  }

  Rng rng(seed);
  const double xi = rng.uniform();
  const double inv_scale = 1.0 / scale;
  const std::size_t n = static_cast<std::size_t>(count);
  const std::size_t m = cum.size();

  PointSet out;
  out.positions.resize(n);
  out.normals.resize(n);
  out.weights.assign(n, 1.0 / static_cast<double>(n));

  std::size_t j = 0;  // the triangle (index into tri) holding the current sample
  for (std::size_t k = 0; k < n; ++k) {
    const double u = (static_cast<double>(k) + xi) / static_cast<double>(n) * total;
    while (j + 1 < m && cum[j] <= u)
      ++j;  // u is non-decreasing in k: one sweep in all
    const double start = j > 0 ? cum[j - 1] : 0.0;
    const double span = cum[j] - start;
    // span is 0 only for a last triangle whose area vanished in the running sum.
    const double r1 = span > 0.0 ? std::clamp((u - start) / span, 0.0, 1.0) : 0.5;
    const double r2 = rng.uniform();
    const glm::uvec3& f = triangles[tri[j]];
    const glm::dvec3 a = (glm::dvec3(positions[f.x]) - offset) * inv_scale;
    const glm::dvec3 b = (glm::dvec3(positions[f.y]) - offset) * inv_scale;
    const glm::dvec3 c = (glm::dvec3(positions[f.z]) - offset) * inv_scale;
    const double s = std::sqrt(r1);
    out.positions[k] = (1.0 - s) * a + (s * (1.0 - r2)) * b + (s * r2) * c;
    // The triangle's unit normal (computed in input units: the uniform scale keeps it).
    const glm::dvec3 pa(positions[f.x]);
    const glm::dvec3 cr =
        glm::cross(glm::dvec3(positions[f.y]) - pa, glm::dvec3(positions[f.z]) - pa);
    out.normals[k] = cr / glm::length(cr);
  }
  return out;
}

}  // namespace

Result<implicit::ModelTransform> normalizingTransform(const mesh::Aabb& bbox) {
  if (!finite3(bbox.min) || !finite3(bbox.max)) {
    return invalid("normalizing transform: the bounding box is not finite");
  }
  if (bbox.min.x > bbox.max.x || bbox.min.y > bbox.max.y || bbox.min.z > bbox.max.z) {
    return invalid("normalizing transform: the bounding box has min > max");
  }
  const double diagonal = bbox.diagonal();
  if (!(diagonal > 0.0)) {
    return invalid("normalizing transform: the bounding box has zero diagonal");
  }
  const glm::dvec3 center = bbox.center();
  if (!(diagonal <= implicit::kMaxModelScale) ||
      !(std::max({std::abs(center.x), std::abs(center.y), std::abs(center.z)}) <=
        implicit::kMaxModelOffset)) {
    return makeError(ErrorCode::kLimitExceeded,
                     "normalizing transform: the bounding box is too large or too far from the "
                     "origin (diagonal and centre must be within 1e9)");
  }
  implicit::ModelTransform transform;
  transform.scale = diagonal;
  transform.offset = center;
  return transform;
}

mesh::Aabb normalizedBounds(const mesh::Aabb& bbox, const implicit::ModelTransform& transform) {
  mesh::Aabb out;
  out.min = (bbox.min - transform.offset) / transform.scale;
  out.max = (bbox.max - transform.offset) / transform.scale;
  return out;
}

Result<PointSet> sampleSurface(const mesh::TriangleMesh& mesh,
                               const implicit::ModelTransform& transform, int count,
                               std::uint64_t seed) {
  if (!(transform.scale > 0.0) || !std::isfinite(transform.scale) || !finite3(transform.offset)) {
    return invalid("surface samples: the transform needs a finite scale > 0 and a finite offset");
  }
  return sampleArea(mesh.positions, mesh.triangles, transform.scale, transform.offset, count, seed,
                    "surface samples");
}

Result<PointSet> vertexPoints(const mesh::TriangleMesh& mesh,
                              const implicit::ModelTransform& transform) {
  if (!(transform.scale > 0.0) || !std::isfinite(transform.scale) || !finite3(transform.offset)) {
    return invalid("vertex points: the transform needs a finite scale > 0 and a finite offset");
  }
  const std::size_t n = mesh.positions.size();
  if (n == 0) return invalid("vertex points: the mesh has no vertex");
  if (mesh.normals.size() != n || mesh.voronoi_areas.size() != n) {
    return invalid("vertex points: the mesh's normals or Voronoi areas do not match its vertices");
  }
  PointSet out;
  out.positions.resize(n);
  out.normals.resize(n);
  out.weights.resize(n);
  const double inv_scale = 1.0 / transform.scale;
  for (std::size_t i = 0; i < n; ++i) {
    out.positions[i] = (glm::dvec3(mesh.positions[i]) - transform.offset) * inv_scale;
    out.normals[i] = glm::dvec3(mesh.normals[i]);
    out.weights[i] = mesh.voronoi_areas[i];
  }
  return out;
}

Result<PointSet> sampleTriangles(const std::vector<glm::vec3>& positions,
                                 const std::vector<glm::uvec3>& triangles, int count,
                                 std::uint64_t seed) {
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!finite3(glm::dvec3(positions[i]))) {
      return invalid("triangle samples: position " + std::to_string(i) + " is not finite");
    }
  }
  return sampleArea(positions, triangles, 1.0, glm::dvec3(0.0), count, seed, "triangle samples");
}

Result<PointSet> sampleGeometrySurface(const implicit::AbstractionGeometry& geometry,
                                       int resolution, int count, std::uint64_t seed, int threads) {
  implicit::TessellationOptions to;
  to.resolution = resolution;
  to.threads = threads;
  to.optimize = false;
  to.normals = false;
  Result<implicit::Tessellation> t = implicit::tessellate(geometry, to);
  if (!t.ok()) return t.error();
  return sampleTriangles(t->positions, t->triangles, count, seed);
}

}  // namespace coab::abstraction
