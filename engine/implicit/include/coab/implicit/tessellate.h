// Tessellation of an abstraction geometry into a closed, outward-oriented triangle mesh, and mesh
// export of a spectrum level (DESIGN.md section 7).
//
// Method: marching cubes without case tables, on a cubic grid over geometry.bounds() grown by one
// cell. Signs: a grid vertex is inside when F < 0 (F = 0 counts as outside). In each cell:
//  1. every cell edge whose ends differ in sign has one surface vertex, shared with the other
//     cells around that edge (keyed by the grid edge), at the linear-interpolation zero crossing
//     (clamped to [1e-3, 1 - 1e-3] along the edge so that no two vertices coincide);
//  2. every cell face with crossings gets segments joining them: two crossings make one segment;
//     four (an ambiguous face, diagonal corners inside) are paired by the asymptotic decider:
//     the inside corners are joined through the face when the bilinear interpolant's saddle value
//     (f00 f11 - f01 f10) / (f00 + f11 - f01 - f10) is negative. It is computed from the four
//     values in one fixed order of the face's grid corners, so both cells sharing the face pair
//     its crossings the same way: this is what makes the mesh watertight;
//  3. each segment is directed so that, seen from outside the cell, the face's inside region lies
//     on its left. Every crossing then starts one segment and ends one, so the segments form
//     closed loops (the boundaries of the inside region on the cell's surface), and the two cells
//     sharing a face run its segments in opposite directions;
//  4. each loop is triangulated, wound so that the normals point from inside to outside: as a fan
//     from its first vertex, or, when it passes through an ambiguous face, around a new vertex at
//     the loop's centroid (a fan diagonal could otherwise join two crossings of that face, lie in
//     it, and coincide with the neighbour cell's diagonal). A face with at most two crossings
//     joins them by a segment, so its crossings are adjacent on the loop and no fan diagonal lies
//     in it.
// Every mesh edge is then a segment used by the two cells sharing its face, or a diagonal or
// spoke used twice inside one cell: every edge is in exactly two triangles, with opposite
// directions. The grid's outer vertices are always outside (the grid extends past bounds()), so
// the mesh is closed.
//
// Cost. The grid is processed in slabs of 8 cell layers, so memory is O(resolution^2). F is
// evaluated only where needed: a box of cells whose centre c has |F(c)| > L * (half the box's
// diagonal) cannot contain the surface (|F(x) - F(c)| <= L |x - c|, L = geometry.lipschitz()),
// so F keeps the sign of F(c) on all of it. Each 8 x 8 x 8 block is tested so, and split in
// halves until its parts pass the test or are at most 2 cells on a side; only the vertices of
// the parts that fail are evaluated, so the work grows with the surface area, not the volume.
// Blocks that pass as a whole are skipped by the mesher. Vertex values are computed in parallel
// (options.threads); the result does not depend on the thread count.
//
// After meshing, meshoptimizer reorders triangles for the vertex cache and vertices for fetch
// locality (options.optimize); it changes no connectivity (no welding is needed: vertices are
// shared by construction). Normals are the normalized gradient of F at each vertex.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/geometry.h"
#include "coab/implicit/spectrum.h"
#include "coab/mesh/mesh_io.h"

namespace coab::implicit {

inline constexpr int kMinResolution = 4;
inline constexpr int kMaxResolution = 2048;

struct TessellationOptions {
  int resolution = 128;  // cells along the longest side of the grid
  int threads = 0;       // 0 = std::thread::hardware_concurrency(); 1 = this thread only
  bool optimize = true;  // meshoptimizer vertex-cache and vertex-fetch reordering
  bool normals = true;   // per-vertex normals from grad F
};

struct Tessellation {
  std::vector<glm::vec3> positions;   // geometry (frame) coordinates
  std::vector<glm::uvec3> triangles;  // counter-clockwise seen from outside
  std::vector<glm::vec3> normals;     // empty unless options.normals
  glm::dvec3 grid_origin{0.0};        // the grid's minimum corner
  double cell_size = 0.0;
  glm::ivec3 cells{0};            // cells along x, y, z
  std::uint64_t evaluations = 0;  // F evaluations at grid vertices
};

// Errors: kInvalidArgument (resolution outside [kMinResolution, kMaxResolution]), kEmpty (an
// empty geometry, or no surface found at this resolution), kLimitExceeded (over 2^31 vertices or
// out of memory).
Result<Tessellation> tessellate(const AbstractionGeometry& geometry,
                                const TessellationOptions& options = {});

// The volume enclosed by a closed, consistently oriented mesh (divergence theorem, in double):
// positive when it is outward oriented.
double enclosedVolume(const std::vector<glm::vec3>& positions,
                      const std::vector<glm::uvec3>& triangles);

// Applies a model transform to a tessellation (positions scaled and offset, normals unchanged).
void applyTransform(const ModelTransform& transform, Tessellation& tessellation);

// Tessellates level `level` (1..levelCount()) in model units and writes it as `format` (obj, gltf
// or glb; mesh_writer.h). Errors: those of geometryAtLevel, tessellate and writeMesh.
Status exportLevel(const Spectrum& spectrum, int level, const TessellationOptions& options,
                   mesh::MeshFormat format, const std::filesystem::path& path);

}  // namespace coab::implicit
