// Interface of the candidate scoring kernel (compute_shaders/scoring.comp), shared by GLSL and C++
// (engine/abstraction/src/scoring_gpu.cpp packs it); see shared.h for the conventions. The C++
// specification is engine/abstraction/src/scoring_cpu.cpp (paper eq. 2 and 3, scoring.h).
//
// One workgroup scores one candidate: its invocations stride over the point chunks (alpha sum)
// and over the candidate's coverage samples (coverage), each summing its share in a fixed order,
// then a fixed shared-memory tree adds the 64 partial sums. Per invocation the loops run at most
// ceil(chunks / 64) * (1 + kScoringChunkPoints) + ceil(samples / 64) * (1 + longest list) + 6
// iterations; the host checks that this stays under lavapipe's 65,535.
//
// Data (all float32, rounded from the CPU's doubles):
//  - points: the CPU's point bins order, split into chunks of at most kScoringChunkPoints points
//    of one cell; a chunk is skipped when the distance from its centre to the candidate's
//    surface exceeds its bound (max |x - c| + R over the cell) plus the candidate's slack;
//  - coverage grid: per cell (first, count) into the sphere lists, count kScoringCellFull for a
//    cell inside a sphere, 0 for a cell no sphere meets; samples outside the grid are uncovered;
//  - samples: implicit::surfaceSamples positions (world) and areas, generated on the CPU.
#ifndef COAB_SHADERS_SCORING_H
#define COAB_SHADERS_SCORING_H

#include "coab_shaders/shared.h"

COAB_SHADERS_BEGIN

COAB_CONST uint kScoringGroupSize = 64u;    // invocations per workgroup (one candidate)
COAB_CONST uint kScoringChunkPoints = 32u;  // points per chunk, at most
COAB_CONST uint kScoringCellFull = 0xFFFFFFFFu;

COAB_CONST uint kScoringTypeBox = 0u;
COAB_CONST uint kScoringTypePrism = 1u;
COAB_CONST uint kScoringTypeCylinder = 2u;
COAB_CONST uint kScoringTypeCone = 3u;

COAB_CONST uint kScoringBindingCandidates = 0u;  // ScoringCandidate[]
COAB_CONST uint kScoringBindingSamples = 1u;     // vec4[]: world position, area
COAB_CONST uint kScoringBindingChunks = 2u;      // ScoringChunk[]
COAB_CONST uint kScoringBindingPoints = 3u;      // vec4[]: position, R
COAB_CONST uint kScoringBindingImpacts = 4u;     // float[]: P
COAB_CONST uint kScoringBindingCells = 5u;       // uint[2 * cells]: first, count
COAB_CONST uint kScoringBindingLists = 6u;       // uint[]: sphere indices
COAB_CONST uint kScoringBindingSpheres = 7u;     // vec4[]: centre, R
COAB_CONST uint kScoringBindingResults = 8u;     // vec4[]: score, coverage, alpha sum, 0
COAB_CONST uint kScoringBindingCount = 9u;

struct ScoringCandidate {
  vec4 origin;  // xyz: frame origin (world); w: slack of the culling tests
  vec4 axis_x;  // xyz: the frame's local x axis (world); w: 0
  vec4 axis_y;
  vec4 axis_z;
  // box: (hx, hy, hz, 0), (0, 0, 0, 0); triangular prism: (x0, y0, x1, y1), (x2, y2, hz, 0);
  // cylinder: (r, r, hz, 0), 0; truncated cone: (r_bottom, r_top, hz, 0), 0.
  vec4 params0;
  vec4 params1;
  // 1 / |b - a|^2 of the triangle's edges (corner i to i + 1) or of the cone's meridian segments
  // (bottom cap, side, top cap), 0 for a zero-length segment; w: 0.
  vec4 inv_len2;
  vec4 lo;  // xyz: the primitive's world bounding box; w: 0
  vec4 hi;
  uint type;  // kScoringType*
  uint sample_first;
  uint sample_count;
  uint reserved;
};

struct ScoringChunk {
  vec4 center;  // xyz: centre; w: bound
  uint first;   // first point
  uint count;   // 1..kScoringChunkPoints
  uint reserved0;
  uint reserved1;
};

struct ScoringPush {
  vec4 grid_origin;  // xyz: corner of coverage cell (0, 0, 0); w: cell edge
  uint grid_x;       // coverage cells per axis
  uint grid_y;
  uint grid_z;
  uint chunk_count;       // point chunks
  uint candidate_offset;  // this dispatch's first candidate (workgroup x = candidate - offset)
  uint candidate_count;   // candidates in this dispatch
  float area_exponent;    // k
  uint reserved;
};

COAB_SHADERS_END

#ifdef __cplusplus
namespace coab::shaders {
static_assert(sizeof(ScoringCandidate) == 160);
static_assert(offsetof(ScoringCandidate, type) == 144);
static_assert(sizeof(ScoringChunk) == 32);
static_assert(sizeof(ScoringPush) == 48);
static_assert(offsetof(ScoringPush, candidate_offset) == 32);
}  // namespace coab::shaders
#endif

#endif  // COAB_SHADERS_SCORING_H
