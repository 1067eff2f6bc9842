// The in-memory model: an indexed triangle soup with the per-vertex quantities the paper needs.
//
// References:
//   M. Meyer, M. Desbrun, P. Schroeder, A. H. Barr. "Discrete Differential-Geometry Operators for
//   Triangulated 2-Manifolds." VisMath 2002 / Springer 2003. (Mixed Voronoi areas, section 3.3.)
//
// The paper (Yumer and Kara 2012, section 3.3.1) weights each vertex by its Voronoi area A_i; the
// mixed area is used because the plain Voronoi region of an obtuse triangle leaves the triangle.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"

namespace coab::mesh {

struct Aabb {
  glm::dvec3 min{0.0};
  glm::dvec3 max{0.0};
  glm::dvec3 extent() const { return max - min; }
  glm::dvec3 center() const { return 0.5 * (min + max); }
  double diagonal() const;
};

// What a reader produced: positions exactly as stored in the file (glTF: after node transforms,
// one copy per node instance) and triangles after fan triangulation, before any dropping.
// Every index is < positions.size() (readers range-check before returning).
struct RawMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;
  std::vector<std::string> warnings;  // non-fatal oddities, one line each
};

// A finalized mesh. Invariants (checked by tests):
//  - every vertex is referenced by at least one triangle, every index is in range;
//  - no triangle is degenerate (see buildTriangleMesh);
//  - normals[i] is the unit area-weighted mean of the incident face normals (zero only where
//    they cancel exactly);
//  - voronoi_areas[i] >= 0 and they sum to 1 (mixed Voronoi areas, Meyer et al. 2003);
//  - bbox bounds every position; surface_area is the sum of the triangle areas (file units^2).
struct TriangleMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::uvec3> triangles;
  std::vector<glm::vec3> normals;
  std::vector<double> voronoi_areas;
  Aabb bbox;
  double surface_area = 0.0;

  std::size_t vertexCount() const { return positions.size(); }
  std::size_t triangleCount() const { return triangles.size(); }
};

// What finalization dropped, for the load report.
struct BuildStats {
  std::size_t input_vertices = 0;
  std::size_t input_triangles = 0;
  std::size_t dropped_degenerate = 0;     // zero-area triangles removed
  std::size_t unreferenced_vertices = 0;  // vertices used by no remaining triangle, removed
};

// Relative threshold below which a triangle counts as zero-area: area <= kDegenerateRatio * e^2,
// e = its longest edge (a triangle whose height is under 2e-10 of its longest edge). Repeated
// indices and exactly collinear corners always count.
inline constexpr double kDegenerateRatio = 1e-10;

// Area of triangle (a, b, c) in double precision.
double triangleArea(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c);

// Finalizes a RawMesh: drops degenerate triangles, then unreferenced vertices (reindexing,
// keeping the order of the survivors), and computes normals, mixed Voronoi areas, bbox and area.
// Errors: kEmpty when no triangle survives; kParseError when an index is out of range.
Result<TriangleMesh> buildTriangleMesh(RawMesh raw, BuildStats* stats = nullptr);

// Mixed Voronoi area of each vertex of a valid mesh, in file units^2 (not normalized):
// per non-obtuse triangle the Voronoi region, (|PR|^2 cot Q + |PQ|^2 cot R) / 8 at P; per obtuse
// triangle area/2 at the obtuse corner and area/4 at the others (Meyer et al. 2003, figure 4).
// The values sum to the surface area.
std::vector<double> mixedVoronoiAreas(const std::vector<glm::vec3>& positions,
                                      const std::vector<glm::uvec3>& triangles);

}  // namespace coab::mesh
