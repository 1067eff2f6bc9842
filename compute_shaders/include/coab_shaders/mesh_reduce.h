// Interface of the mesh bounds-and-area reduction kernels (mesh_reduce.comp,
// mesh_reduce_combine.comp), shared by GLSL and C++ (see shared.h for the conventions).
//
// Pass 1 (mesh_reduce.comp) reads triangles and positions and writes one MeshReducePartial per
// workgroup; pass 2 (mesh_reduce_combine.comp) folds partials into fewer partials and is repeated
// until one is left. The C++ driver is engine/gpu/src/mesh_reduce.cpp.
//
// Values in a partial:
//  - bounds are stored as order-preserving keys of the float bits (orderedKey in
//    mesh_reduce_common.glsl): an unsigned compare of keys is the float order with -0 < +0, so
//    min/max are exact integer operations that no denormal flushing can change;
//  - the area is area_mantissa * 2^area_exponent with area_mantissa in [0.5, 1) or exactly 0
//    (exponent then 0): a float32 significand with a 32-bit exponent, so no sum of finite-input
//    triangle areas overflows or underflows.
#ifndef COAB_SHADERS_MESH_REDUCE_H
#define COAB_SHADERS_MESH_REDUCE_H

#include "coab_shaders/shared.h"

COAB_SHADERS_BEGIN

// Specialization constant ids (both kernels): the workgroup size (local_size_x_id), a power of two.
COAB_CONST uint kMeshReduceSpecWorkgroupSize = 0u;

// Largest workgroup size the kernels accept (shared memory holds one partial per invocation).
COAB_CONST uint kMeshReduceMaxWorkgroupSize = 1024u;

// Bound on items (triangles or partials) one invocation folds: no invocation loops more than
// this plus log2(workgroup size) times (lavapipe silently stops a loop after 65,535 iterations).
COAB_CONST uint kMeshReduceMaxItemsPerInvocation = 1024u;

// Pass 1 bindings (set 0). Positions are split into pages of vertices_per_page vertices, each its
// own buffer of 3 * vertices_per_page float bits (a storage binding may be as small as 128 MiB).
COAB_CONST uint kMeshReducePositionPages = 4u;
COAB_CONST uint kMeshReduceBindingPositions0 = 0u;  // pages 0..3 at bindings 0..3
COAB_CONST uint kMeshReduceBindingTriangles = 4u;   // uint[3 * triangle_count], one chunk
COAB_CONST uint kMeshReduceBindingPartials = 5u;    // MeshReducePartial[], written per group
COAB_CONST uint kMeshReduceBindingStatus = 6u;      // MeshReduceStatus
COAB_CONST uint kMeshReduceBindingCount = 7u;

// Pass 2 bindings (set 0).
COAB_CONST uint kMeshCombineBindingInput = 0u;   // MeshReducePartial[input_count]
COAB_CONST uint kMeshCombineBindingOutput = 1u;  // MeshReducePartial[], one per group
COAB_CONST uint kMeshCombineBindingCount = 2u;

struct MeshReducePartial {
  uvec3 min_key;        // orderedKey of the smallest x, y, z
  float area_mantissa;  // in [0.5, 1), or 0
  uvec3 max_key;        // orderedKey of the largest x, y, z
  int area_exponent;    // area = area_mantissa * 2^area_exponent
};

// Written with atomicMin by pass 1: the global index of the first triangle with an index out of
// range or a non-finite corner; kNoIndex when none. The host fills it with kNoIndex first.
struct MeshReduceStatus {
  uint first_invalid_triangle;
};

// Pass 1 push constants. Workgroup g = group_offset + gl_WorkGroupID.x of a dispatch folds the
// triangles g * W * K + k * W + local_id (W = workgroup size, K = items_per_invocation,
// k = 0..K-1) of the bound chunk and writes partials[output_offset + g].
struct MeshReducePush {
  uint triangle_count;        // triangles in the bound chunk
  uint triangle_base;         // global index of the chunk's first triangle (for the status)
  uint group_offset;          // chunk-relative index of this dispatch's first workgroup
  uint output_offset;         // partial index of the chunk's workgroup 0
  uint items_per_invocation;  // K, 1..kMeshReduceMaxItemsPerInvocation
  uint vertex_count;          // indices must be below this
  uint vertices_per_page;     // vertices in each position page
  uint reserved;              // 0 (keeps the block a multiple of 16 bytes)
};

// Pass 2 push constants. Workgroup g folds input[g * W * K + k * W + local_id] into output[g].
struct MeshCombinePush {
  uint input_count;
  uint group_offset;
  uint items_per_invocation;
  uint reserved;
};

COAB_SHADERS_END

#ifdef __cplusplus
namespace coab::shaders {
static_assert(sizeof(MeshReducePartial) == 32);
static_assert(offsetof(MeshReducePartial, min_key) == 0);
static_assert(offsetof(MeshReducePartial, area_mantissa) == 12);
static_assert(offsetof(MeshReducePartial, max_key) == 16);
static_assert(offsetof(MeshReducePartial, area_exponent) == 28);
static_assert(sizeof(MeshReduceStatus) == 4);
static_assert(sizeof(MeshReducePush) == 32);
static_assert(offsetof(MeshReducePush, vertices_per_page) == 24);
static_assert(sizeof(MeshCombinePush) == 16);
}  // namespace coab::shaders
#endif

#endif  // COAB_SHADERS_MESH_REDUCE_H
