// Data layout of the abstraction geometry on the GPU, shared by GLSL (implicit_eval.glsl and the
// kernels that include it) and C++ (engine/implicit/src/gpu_eval.cpp packs it); see shared.h for
// the conventions.
//
// A geometry is an array of ImplicitElement records in one std430 storage buffer, in evaluation
// order. Each record holds one compiled subvolume (coab/implicit/subvolume.h) in float32: its
// frame (world origin and axis columns, orthonormalized), clip box, sign, blend radius, mirror
// plane, and up to six faces. A lateral face's coefficients are the whole radius profile
// R(t) = base + P(t). The record is a direct copy of CompiledSubvolume / CompiledElement, so the
// GLSL evaluator is the same function as the C++ specification, in float32.
#ifndef COAB_SHADERS_IMPLICIT_LAYOUT_H
#define COAB_SHADERS_IMPLICIT_LAYOUT_H

#include "coab_shaders/shared.h"

COAB_SHADERS_BEGIN

COAB_CONST uint kImplicitMaxFaces = 6u;
COAB_CONST uint kImplicitFacePlanar = 0u;
COAB_CONST uint kImplicitFaceLateral = 1u;

// Bound on the elements one evaluation walks: every loop over them stays under lavapipe's
// 65,535-iteration limit.
COAB_CONST uint kImplicitMaxElements = 65535u;

struct ImplicitFace {
  vec4 origin;  // xyz: face origin in the primitive's local frame; w: 1 / scale_u
  vec4 u;       // xyz: in-plane axis u (local); w: 1 / scale_v (lateral: 1 / half height)
  vec4 v;       // xyz: in-plane axis v (local); w: 0
  vec4 n;       // xyz: outward normal (local); w: 0
  uint kind;    // kImplicitFacePlanar or kImplicitFaceLateral
  uint coefficient_count;
  uint reserved0;
  uint reserved1;
  vec4 c[4];  // coefficients 0..14 (face.h order); c[3].w = 0
};

struct ImplicitElement {
  vec4 origin;  // xyz: frame origin (world); w: blend radius
  vec4 axis_x;  // xyz: local x axis in world coordinates (a rotation's column); w: 0
  vec4 axis_y;
  vec4 axis_z;
  vec4 clip_center;  // xyz: clip box centre (local); w: the subvolume's Lipschitz bound
  vec4 clip_half;    // xyz: clip box half extents (local); w: 0
  vec4 mirror;       // xyz: mirror plane normal; w: plane offset (used when mirrored != 0)
  uint face_count;   // 3..6
  uint negative;     // 1 for a negative (subtracted) element
  uint mirrored;     // 1 for a mirrored pair
  uint reserved;
  ImplicitFace faces[kImplicitMaxFaces];
};

// implicit_eval.comp: results[i] = (F, dF/dx, dF/dy, dF/dz) at points[point_offset + i].xyz for
// i < point_count, over the first element_count elements.
COAB_CONST uint kImplicitEvalSpecWorkgroupSize = 0u;  // local_size_x_id
COAB_CONST uint kImplicitEvalBindingElements = 0u;    // ImplicitElement[]
COAB_CONST uint kImplicitEvalBindingPoints = 1u;      // vec4[] (xyz used)
COAB_CONST uint kImplicitEvalBindingResults = 2u;     // vec4[]
COAB_CONST uint kImplicitEvalBindingCount = 3u;

struct ImplicitEvalPush {
  uint point_count;    // points in this dispatch
  uint point_offset;   // index of this dispatch's first point (and result)
  uint element_count;  // <= kImplicitMaxElements; 0 = empty geometry (F = +infinity)
  uint reserved;
};

COAB_SHADERS_END

#ifdef __cplusplus
namespace coab::shaders {
static_assert(sizeof(ImplicitFace) == 144);
static_assert(offsetof(ImplicitFace, kind) == 64);
static_assert(offsetof(ImplicitFace, c) == 80);
static_assert(sizeof(ImplicitElement) == 128 + 6 * 144);
static_assert(offsetof(ImplicitElement, face_count) == 112);
static_assert(offsetof(ImplicitElement, faces) == 128);
static_assert(sizeof(ImplicitEvalPush) == 16);
}  // namespace coab::shaders
#endif

#endif  // COAB_SHADERS_IMPLICIT_LAYOUT_H
