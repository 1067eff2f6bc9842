// Finalization of a loaded mesh: degenerate-triangle and unreferenced-vertex removal, area-weighted
// vertex normals, mixed Voronoi areas, bounding box and surface area.
//
// References:
//   M. Meyer, M. Desbrun, P. Schroeder, A. H. Barr. "Discrete Differential-Geometry Operators for
//   Triangulated 2-Manifolds." Visualization and Mathematics III, Springer 2003, section 3.3 and
//   figure 4 (the mixed area A_mixed).
#include "coab/mesh/triangle_mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

namespace coab::mesh {

double Aabb::diagonal() const {
  return glm::length(max - min);
}

double triangleArea(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
  const glm::dvec3 pa(a), pb(b), pc(c);
  return 0.5 * glm::length(glm::cross(pb - pa, pc - pa));
}

namespace {

bool isDegenerate(const RawMesh& raw, const glm::uvec3& t) {
  if (t.x == t.y || t.y == t.z || t.x == t.z) return true;
  const glm::dvec3 a(raw.positions[t.x]), b(raw.positions[t.y]), c(raw.positions[t.z]);
  const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
  const double longest2 =
      std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
  // Exactly collinear (area 0) or a height under 2e-10 of the longest edge.
  return !(area > kDegenerateRatio * longest2);
}

}  // namespace

std::vector<double> mixedVoronoiAreas(const std::vector<glm::vec3>& positions,
                                      const std::vector<glm::uvec3>& triangles) {
  std::vector<double> areas(positions.size(), 0.0);
  for (const glm::uvec3& t : triangles) {
    const glm::dvec3 p[3] = {glm::dvec3(positions[t.x]), glm::dvec3(positions[t.y]),
                             glm::dvec3(positions[t.z])};
    const unsigned idx[3] = {t.x, t.y, t.z};
    const double area = 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
    if (!(area > 0.0)) continue;
    // dot[k]: dot product of the two edges leaving corner k; negative means corner k is obtuse.
    double dot[3];
    for (int k = 0; k < 3; ++k) {
      dot[k] = glm::dot(p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
    }
    const int obtuse = dot[0] < 0 ? 0 : dot[1] < 0 ? 1 : dot[2] < 0 ? 2 : -1;
    if (obtuse >= 0) {
      // Obtuse triangle: the Voronoi region would leave the triangle; Meyer et al. give area/2 to
      // the obtuse corner and area/4 to each other corner.
      for (int k = 0; k < 3; ++k)
        areas[idx[k]] += (k == obtuse ? 0.5 : 0.25) * area;
      continue;
    }
    // Non-obtuse: Voronoi region of corner k = (|e_kj|^2 cot(angle at l) + |e_kl|^2 cot(angle at
    // j)) / 8, with cot(angle at m) = dot[m] / (2 * area).
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3, l = (k + 2) % 3;
      const glm::dvec3 ekj = p[j] - p[k], ekl = p[l] - p[k];
      const double cot_l = dot[l] / (2.0 * area), cot_j = dot[j] / (2.0 * area);
      areas[idx[k]] += (glm::dot(ekj, ekj) * cot_l + glm::dot(ekl, ekl) * cot_j) / 8.0;
    }
  }
  return areas;
}

Result<TriangleMesh> buildTriangleMesh(RawMesh raw, BuildStats* stats) {
  BuildStats local;
  local.input_vertices = raw.positions.size();
  local.input_triangles = raw.triangles.size();
  const std::size_t n = raw.positions.size();
  for (std::size_t i = 0; i < raw.triangles.size(); ++i) {
    const glm::uvec3& t = raw.triangles[i];
    if (t.x >= n || t.y >= n || t.z >= n) {
      return makeError(ErrorCode::kParseError, "triangle " + std::to_string(i) +
                                                   " has a vertex index out of range (" +
                                                   std::to_string(n) + " vertices)");
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec3& p = raw.positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return makeError(ErrorCode::kParseError,
                       "vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
  }

  // Drop degenerate triangles, then vertices no surviving triangle uses (order kept).
  std::vector<glm::uvec3> kept;
  kept.reserve(raw.triangles.size());
  for (const glm::uvec3& t : raw.triangles) {
    if (isDegenerate(raw, t)) {
      ++local.dropped_degenerate;
    } else {
      kept.push_back(t);
    }
  }
  constexpr unsigned kUnused = std::numeric_limits<unsigned>::max();
  std::vector<unsigned> remap(n, kUnused);
  for (const glm::uvec3& t : kept) {
    remap[t.x] = remap[t.y] = remap[t.z] = 0;
  }
  TriangleMesh mesh;
  for (std::size_t i = 0; i < n; ++i) {
    if (remap[i] == kUnused) continue;
    remap[i] = static_cast<unsigned>(mesh.positions.size());
    mesh.positions.push_back(raw.positions[i]);
  }
  local.unreferenced_vertices = n - mesh.positions.size();
  if (stats) *stats = local;
  if (kept.empty()) {
    return makeError(ErrorCode::kEmpty,
                     "no triangles (" + std::to_string(local.input_vertices) + " vertices, " +
                         std::to_string(local.input_triangles) + " triangles of which " +
                         std::to_string(local.dropped_degenerate) + " degenerate)");
  }
  mesh.triangles.reserve(kept.size());
  for (const glm::uvec3& t : kept)
    mesh.triangles.push_back({remap[t.x], remap[t.y], remap[t.z]});
  raw = RawMesh{};  // release the input's memory before allocating per-vertex arrays

  // Area-weighted normals: the unnormalized face normal (b - a) x (c - a) has length 2 * area,
  // so summing it weights each face by its area.
  std::vector<glm::dvec3> normal_sum(mesh.positions.size(), glm::dvec3(0.0));
  double area_sum = 0.0;
  for (const glm::uvec3& t : mesh.triangles) {
    const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
    const glm::dvec3 face = glm::cross(b - a, c - a);
    normal_sum[t.x] += face;
    normal_sum[t.y] += face;
    normal_sum[t.z] += face;
    area_sum += 0.5 * glm::length(face);
  }
  mesh.normals.resize(mesh.positions.size());
  for (std::size_t i = 0; i < normal_sum.size(); ++i) {
    const double len = glm::length(normal_sum[i]);
    mesh.normals[i] = len > 0.0 ? glm::vec3(normal_sum[i] / len) : glm::vec3(0.0f);
  }
  mesh.surface_area = area_sum;

  mesh.voronoi_areas = mixedVoronoiAreas(mesh.positions, mesh.triangles);
  double voronoi_total = 0.0;
  for (double a : mesh.voronoi_areas)
    voronoi_total += a;
  for (double& a : mesh.voronoi_areas)
    a /= voronoi_total;  // > 0: kept triangles have area

  mesh.bbox.min = glm::dvec3(std::numeric_limits<double>::infinity());
  mesh.bbox.max = glm::dvec3(-std::numeric_limits<double>::infinity());
  for (const glm::vec3& p : mesh.positions) {
    mesh.bbox.min = glm::min(mesh.bbox.min, glm::dvec3(p));
    mesh.bbox.max = glm::max(mesh.bbox.max, glm::dvec3(p));
  }
  return mesh;
}

}  // namespace coab::mesh
