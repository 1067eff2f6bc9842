// Bounding box and surface area of a triangle mesh, on the GPU (kernels mesh_reduce.comp and
// mesh_reduce_combine.comp) and on the CPU (the twin that specifies what the GPU computes).
//
// Definition: bounds = the componentwise min and max over the corners of the triangles (vertices
// no triangle uses do not count); area = the sum over triangles of 0.5 |(b - a) x (c - a)|.
//
// Agreement (tested in tests/gpu/test_mesh_reduce.cpp): the bounds are bit-exact (min and max of
// floats are exact). The GPU sums float32 areas in a fixed tree, the CPU sums double areas in
// order, so the areas agree to a relative 1e-5 (the tree adds at most about 40 roundings of
// 2^-24 each); a triangle whose area is under 2^-60 of its largest squared edge component counts
// as zero on the GPU (float32 rounding noise). The GPU result is deterministic: the same input on
// the same device and tuning gives the same bits.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/gpu/context.h"

namespace coab::gpu {

struct MeshBoundsArea {
  glm::dvec3 min{0.0};
  glm::dvec3 max{0.0};
  double area = 0.0;
};

// The CPU twin: bounds and area in double precision, triangles in order.
// Errors (the GPU path reports the same, with the same message): kEmpty (no triangle),
// kInvalidArgument for the first triangle with an index >= positions.size() or a corner with a
// non-finite coordinate ("triangle 7: vertex index 12 out of range (12 vertices)").
Result<MeshBoundsArea> reduceMeshBoundsAreaCpu(std::span<const glm::vec3> positions,
                                               std::span<const glm::uvec3> triangles);

// Knobs for tests and benchmarks; zero means "the default / the device's limit".
struct MeshReduceTuning {
  std::uint32_t workgroup_size = 0;           // power of two, <= 1024; default 128
  std::uint32_t items_per_invocation = 0;     // triangles per invocation; default 4 (raised when
                                              // needed to keep the partials in one binding)
  std::uint64_t max_binding_bytes = 0;        // cap on each input binding (a position page or a
                                              // triangle chunk); partials use the device limit
  std::uint32_t max_groups_per_dispatch = 0;  // cap on groups per dispatch (<= device limit)
};

// How the last reduction was laid out and how long the device took.
struct MeshReduceStats {
  std::uint32_t position_pages = 0;         // position buffers (bindings) used
  std::uint32_t triangle_chunks = 0;        // triangle buffers, one pass-1 binding each
  std::uint64_t pass1_groups = 0;           // workgroups of pass 1, over all chunks
  std::uint32_t dispatches = 0;             // all dispatches, both passes
  std::uint32_t combine_levels = 0;         // pass-2 rounds
  std::uint64_t largest_binding_bytes = 0;  // largest input binding (page or chunk)
  double device_ns = -1.0;                  // first dispatch to last, by timestamps; -1 if none
};

// Reusable reduction: pipelines are built once per reducer.
class MeshReducer {
 public:
  // Errors: kInvalidArgument (a tuning value out of range), kUnsupported (the device has fewer
  // than 7 storage buffers per stage or too little shared memory), kGpuError.
  static Result<MeshReducer> create(const Context& context, const MeshReduceTuning& tuning = {});

  MeshReducer(MeshReducer&&) noexcept;
  MeshReducer& operator=(MeshReducer&&) noexcept;
  MeshReducer(const MeshReducer&) = delete;
  MeshReducer& operator=(const MeshReducer&) = delete;
  ~MeshReducer();

  // Errors: those of reduceMeshBoundsAreaCpu (same messages); kLimitExceeded (2^32 - 1 triangles
  // or more, or more vertices than 4 position bindings hold: 4 * floor(binding / 12)); kGpuError.
  Result<MeshBoundsArea> reduce(std::span<const glm::vec3> positions,
                                std::span<const glm::uvec3> triangles,
                                MeshReduceStats* stats = nullptr) const;

 private:
  struct Impl;
  explicit MeshReducer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// One-off reduction (builds a MeshReducer with default tuning).
Result<MeshBoundsArea> reduceMeshBoundsArea(const Context& context,
                                            std::span<const glm::vec3> positions,
                                            std::span<const glm::uvec3> triangles);

}  // namespace coab::gpu
