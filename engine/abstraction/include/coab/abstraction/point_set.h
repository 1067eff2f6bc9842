// The point set M of the spectrum builder and the model's normalized frame (paper section 3.3.1;
// DESIGN.md sections 3 and 5, step 1).
//
// Normalized frame: the model's bounding-box centre at the origin, uniform scale so that the box
// diagonal is 1. Everything in engine/abstraction works in that frame; the transform back to the
// model's units is kept in the spectrum (implicit::ModelTransform: model = scale * frame + offset).
//
// Point sets. The default M is the mesh surface sampled area-uniformly: sample k of n lies in the
// triangle where the cumulative area crosses (k + xi) / n of the total, for ONE xi uniform in
// [0, 1) drawn from the seed (systematic sampling: with an independent xi_k per sample a triangle
// could get one sample more or less than below), so every triangle gets exactly floor or ceil of
// n times its area share (stratified per triangle), at a uniform point of that triangle
// (barycentric sqrt mapping, whose first coordinate is the sample's position along the
// triangle's stretch of the CDF, so a triangle's samples also lie in bands of equal area), with
// the triangle's unit normal and weight 1/n. Samples are ordered by their position along the CDF,
// i.e. grouped by triangle in the mesh's triangle order. The paper-literal option is the mesh's
// vertices with their normalized Voronoi areas.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/geometry.h"
#include "coab/implicit/spectrum.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::abstraction {

// Points with unit normals and weights A_i (sum 1), in the normalized frame.
struct PointSet {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;
  std::vector<double> weights;

  std::size_t size() const { return positions.size(); }
};

// model = scale * frame + offset with offset = the box centre and scale = the box diagonal.
// Errors: kInvalidArgument (a non-finite box, min > max on an axis, or a box of zero diagonal);
// kLimitExceeded (a diagonal over implicit::kMaxModelScale or a centre component over
// implicit::kMaxModelOffset, which a spectrum could not store).
Result<implicit::ModelTransform> normalizingTransform(const mesh::Aabb& bbox);

// The mesh's bounding box in the normalized frame of `transform` (scale > 0): (bbox - offset) /
// scale. For the transform normalizingTransform(bbox) gave: centred at 0 with diagonal 1.
mesh::Aabb normalizedBounds(const mesh::Aabb& bbox, const implicit::ModelTransform& transform);

// `count` area-uniform stratified samples of the mesh surface (see above), in the normalized frame
// of `transform` (frame = (model - offset) / scale), deterministic for (mesh, transform, count,
// seed): the same bits on every platform. count in [1, 10,000,000]. Cost O(triangles + count).
// Errors: kInvalidArgument (count out of range, a transform with scale not finite > 0 or a
// non-finite offset, a mesh with no triangle, zero or non-finite area, an index out of range).
Result<PointSet> sampleSurface(const mesh::TriangleMesh& mesh,
                               const implicit::ModelTransform& transform, int count,
                               std::uint64_t seed);

// The paper-literal point set: the mesh's vertices (in the normalized frame of `transform`), their
// normals (TriangleMesh::normals: unit, or zero at a vertex where the incident face normals
// cancel exactly) and normalized Voronoi areas as weights (sum 1), in vertex order.
// Errors: kInvalidArgument (a mesh with no vertex, normals or Voronoi areas of another size than
// the positions, a transform as for sampleSurface).
Result<PointSet> vertexPoints(const mesh::TriangleMesh& mesh,
                              const implicit::ModelTransform& transform);

// Area-uniform samples of a tessellated level (positions and triangles in the normalized frame),
// as sampleSurface with the identity transform. Zero-area triangles are allowed (they get no
// sample). Used for fidelity (fidelity.h) and, later, the AD histograms.
// Errors: kInvalidArgument (count out of range, no triangle, an index out of range, a non-finite
// position, zero total area).
Result<PointSet> sampleTriangles(const std::vector<glm::vec3>& positions,
                                 const std::vector<glm::uvec3>& triangles, int count,
                                 std::uint64_t seed);

// Area-uniform samples of the surface of `geometry`: implicit::tessellate at `resolution` cells
// on the longest side (no reordering, no vertex normals, `threads` workers), then sampleTriangles
// with `count` and `seed`; normals are the triangles'. Errors: those of tessellate (kEmpty: no
// surface at this resolution) and sampleTriangles.
Result<PointSet> sampleGeometrySurface(const implicit::AbstractionGeometry& geometry,
                                       int resolution, int count, std::uint64_t seed, int threads);

}  // namespace coab::abstraction
