// Data layout of the ray marcher (compute_shaders/raymarch.comp; host driver
// engine/render/src/gpu_raymarch.cpp; CPU twin engine/render/src/render_scene.cpp, marchCpu),
// shared by GLSL and C++ (see shared.h for the conventions).
//
// Buffers (set 0):
//   kRaymarchBindingElements   ImplicitElement[] (implicit_layout.h) of every geometry, one after
//                              the other; a geometry is the range [element_offset, +count).
//   kRaymarchBindingInstances  RaymarchInstance[] in BVH leaf order (a leaf's instances are
//                              contiguous); `index` is the instance's index in the scene.
//   kRaymarchBindingNodes      RaymarchNode[]: the flattened BVH (render_scene.h: BvhNode),
//                              push.node_count nodes, then one record per RaymarchInstance
//                              holding only its bounds (the traversal's one box load).
//   kRaymarchBindingStates     RaymarchState[] per pixel of the band being rendered: the march's
//                              resumable state (of a pixel done, only the phase is kept; a pixel
//                              the walk finished has none: it missed every box).
//   kRaymarchBindingCounters   uint[kRaymarchMaxBatch + 1]: counters[push.counter] += 1 for each
//                              pixel still unfinished when its invocation stops;
//                              counters[kRaymarchListCount]: the length of the pixel list.
//   kRaymarchBindingList       uint[] (one per walk invocation: 64 per walk workgroup): the
//                              band-local indices (row * width + x) of the pixels the walk left
//                              unfinished, one run of gl_SubgroupSize entries per subgroup of the
//                              walk that left any, in lane order, the rest kNoIndex (the host
//                              fills the list with kNoIndex first).
//   kRaymarchBindingResults    RaymarchResult[] per list entry: the outputs of the entry's pixel,
//                              written by the march when the pixel is done.
//   kRaymarchBindingAffine     RaymarchAffineElement[], one per ImplicitElement, read instead of
//                              the elements when the spec constant kRaymarchSpecAffine is 1 (any
//                              buffer is bound there otherwise).
//
// Affine faces. Where every planar face of the scene has at most 3 coefficients (P = c0 + c1 s +
// c2 t, the height field of a flat face) and every lateral face at most 2 (R = c0 + c1 t), each
// face term of implicit_eval.glsl is an affine function of the clamped point q (plus rho for a
// lateral face), g = A . q + b (+ rho), with gradient A (+ (q.x, q.y, 0) / rho): the host folds
// frame, scales and coefficients into A and b in double precision (gpu_raymarch.cpp) and the
// kernel evaluates that, the same function up to float32 rounding, with a fraction of the loads.
//
// Iteration budget. Lavapipe silently stops a shader invocation after 65,535 loop iterations in
// total, and it counts the loop back-edges of a whole SIMD vector of invocations (one subgroup):
// a vector runs each loop while any of its lanes does, and every loop, even one no lane enters,
// runs at least one masked pass. So the kernel counts what the subgroup spends, the same value in
// every lane (subgroup operations over the lanes still marching): per pass of its main loop
// kRaymarchStepOverhead, plus, for the lanes evaluating a geometry in that pass, that geometry's
// `cost` (RaymarchInstance: a bound on the loop passes of one evaluation by raymarch.comp,
// computed by the host) once when they all evaluate the same geometry, else the sum over the
// lanes; the subgroup stops, saving every lane's state, before a pass would exceed
// push.loop_budget (at most kRaymarchMaxLoopBudget). A first pass over the budget lets only the
// lanes of one geometry evaluate, so every dispatch makes progress. The host repeats the dispatch
// until no pixel is left unfinished. Results do not depend on where the splits fall: the saved
// state is exactly what the next dispatch resumes from.
#ifndef COAB_SHADERS_RAYMARCH_H
#define COAB_SHADERS_RAYMARCH_H

#include "coab_shaders/implicit_layout.h"

COAB_SHADERS_BEGIN

// Workgroups are kRaymarchGroupSize * kRaymarchGroupSize invocations in a row (see below).
COAB_CONST uint kRaymarchGroupSize = 8u;

COAB_CONST uint kRaymarchBindingElements = 0u;
COAB_CONST uint kRaymarchBindingInstances = 1u;
COAB_CONST uint kRaymarchBindingNodes = 2u;
COAB_CONST uint kRaymarchBindingStates = 3u;
COAB_CONST uint kRaymarchBindingCounters = 4u;
COAB_CONST uint kRaymarchBindingAffine = 5u;
COAB_CONST uint kRaymarchBindingList = 6u;
COAB_CONST uint kRaymarchBindingResults = 7u;
COAB_CONST uint kRaymarchBindingCount = 8u;

// Two kernels per band. The walk (spec constant kRaymarchSpecWalk = 1; one invocation per pixel
// of the band, workgroups of 8 x 8 pixels, each run of 8 invocations a 4 x 2 block) initializes
// every state, takes the primary ray's BVH traversal to its first candidate or its miss, and
// appends each pixel not done to the list. The march (kRaymarchSpecWalk = 0; one invocation per
// list entry, workgroups of 64 entries, in rows of gl_NumWorkGroups.x groups) then resumes the
// listed pixels, dispatch after dispatch. On lavapipe, which runs every branch under a mask, this
// keeps the pixels that miss every box (most of a frame) out of the costly march.
COAB_CONST uint kRaymarchSpecWalk = 1u;

// Spec constant (uint): 1 = evaluate the affine elements (kRaymarchBindingAffine), 0 = the
// general ImplicitElement records.
COAB_CONST uint kRaymarchSpecAffine = 0u;

// The loop budget: well under lavapipe's 65,535 iterations (the margin covers the loops around
// the counted ones: the kernel's setup and the outer iteration guard).
COAB_CONST uint kRaymarchMaxLoopBudget = 60000u;
// Loop passes charged per pass of the main loop besides the evaluations: its own back-edge and
// the single masked passes of the evaluation's loops when no lane evaluates.
COAB_CONST uint kRaymarchStepOverhead = 8u;
// Counters per batch of dispatches (the host submits at most this many dispatches at once).
COAB_CONST uint kRaymarchMaxBatch = 64u;
// The counter holding the pixel list's length.
COAB_CONST uint kRaymarchListCount = kRaymarchMaxBatch;

// Phases of a pixel's march, in order.
COAB_CONST uint kRaymarchPhasePrimary = 0u;       // BVH traversal of the primary ray
COAB_CONST uint kRaymarchPhasePrimaryMarch = 1u;  // sphere tracing one instance
COAB_CONST uint kRaymarchPhaseRefineAhead = 2u;   // steps of max(d, eps) past the hit
COAB_CONST uint kRaymarchPhaseRoot = 3u;          // regula falsi (Illinois) on the bracket
COAB_CONST uint kRaymarchPhaseNormal = 4u;        // gradient at the crossing
COAB_CONST uint kRaymarchPhaseShadow = 5u;        // BVH traversal of the shadow ray
COAB_CONST uint kRaymarchPhaseShadowMarch = 6u;   // penumbra march through one instance
COAB_CONST uint kRaymarchPhaseAo = 7u;            // BVH query around one AO sample point
COAB_CONST uint kRaymarchPhaseAoEval = 8u;        // distance to one instance at the sample point
COAB_CONST uint kRaymarchPhaseLight = 9u;         // the lighting formula
COAB_CONST uint kRaymarchPhaseDone = 10u;

// Refinement: at most this many steps of max(d, eps) past the hit looking for F <= 0.
COAB_CONST uint kRaymarchRefineSteps = 16u;
// Refinement: at most this many regula falsi steps on the bracket of the crossing.
COAB_CONST uint kRaymarchRootSteps = 8u;
// Refinement: a regula falsi point whose distance bound |d| is at most this fraction of eps is
// the crossing (at 1/256 of eps = 1e-4 of the scene diagonal, 4e-7 of the diagonal: a few float
// ulps of a depth of one diagonal, so the search stops where float evaluation noise begins).
COAB_CONST float kRaymarchRootTolerance = 0.00390625;
// Ambient occlusion samples along the normal.
COAB_CONST uint kRaymarchAoSamples = 5u;

// One instance. Its frame point is frame = M world + c with M's rows m0..m2 (xyz; w: c's
// component); the world normal is normalize(M^T grad_frame) (M = R^T / S: same direction as
// R grad). Bounds: the world box, already widened by the hit tolerance.
struct RaymarchInstance {
  vec4 m0;
  vec4 m1;
  vec4 m2;
  vec4 bounds_min;  // xyz; w: 0
  vec4 bounds_max;  // xyz; w: 0
  vec4 scales;      // x: S; y: S / L_G (world distance bound per unit of F); z: AO radius (world)
  uint element_offset;
  uint element_count;
  uint cost;   // loop passes of one evaluation (see above; the GPU host sets it)
  uint index;  // the instance's index in the scene
};

struct RaymarchNode {
  vec4 bounds_min;  // xyz; w unused
  vec4 bounds_max;
  uint first;  // leaves: first instance (RaymarchInstance index)
  uint count;  // leaves: 1..4; inner nodes: 0
  uint skip;   // the node after this subtree
  uint reserved;
};

// An ImplicitElement with affine faces (see above): the same frame, clip box, sign, blend radius
// and mirror plane, and per face (A, b).
struct RaymarchAffineElement {
  vec4 origin;  // xyz: frame origin (world); w: blend radius
  vec4 axis_x;  // xyz: local axes in world coordinates; w: 0
  vec4 axis_y;
  vec4 axis_z;
  vec4 clip_center;  // xyz (local); w: 0
  vec4 clip_half;    // xyz; w: 0
  vec4 mirror;       // xyz: mirror plane normal; w: plane offset
  uint face_count;
  uint negative;
  uint mirrored;
  uint lateral_mask;              // bit f: face f is lateral (adds rho)
  vec4 faces[kImplicitMaxFaces];  // xyz: A; w: b
};

// A pixel's state. Outputs (valid once phase == kRaymarchPhaseDone): normal_depth (xyz: unit
// normal facing the camera, zero on a miss; w: depth, +infinity on a miss), light, instance.
struct RaymarchState {
  vec4 normal_depth;
  float light;
  uint instance;  // hit instance (RaymarchInstance index during the march; scene index at the end)
  uint phase;
  uint node;        // BVH cursor: node
  uint slot;        // BVH cursor: 0 = test the node, k >= 1 = test the leaf's instance k - 1
  uint current;     // the instance being marched or evaluated
  uint steps;       // steps of the current march / of the refinement / AO sample index
  float best_dist;  // the distance bound d = F S / L_G at best_t
  // Refinement (kRaymarchPhaseRefineAhead, kRaymarchPhaseRoot) reuses the primary march's
  // fields: the bracket [t_prev, t] of the crossing with d(t_prev) > 0 >= d(t) in t_end and
  // best_prev (RefineAhead: t_end holds d(t)), and `slot` the end the last regula falsi step
  // replaced (0 none, 1 the lower, 2 the upper: Illinois halves the other end's d after two).
  float t;          // march parameter / bracket upper end
  float t_end;      // end of the current instance's interval / d at the bracket's lower end
  float t_prev;     // the previous march point / bracket lower end
  float best_t;     // the closest hit so far (primary), +infinity before
  float best_prev;  // the march point before the closest hit / d at the bracket's upper end
  float shadow;     // the penumbra term (1 = lit)
  float occlusion;  // sum of the AO samples' occlusion
  float dmin;       // the current AO sample's distance
};

// A pixel's outputs (RaymarchState's, once done).
struct RaymarchResult {
  vec4 normal_depth;
  float light;
  uint instance;  // the scene index, or kNoIndex on a miss
  uint reserved0;
  uint reserved1;
};

struct RaymarchPush {
  vec4 eye;         // xyz; w: hit tolerance eps (world)
  vec4 forward;     // xyz: unit view direction; w: the shadow penumbra factor k
  vec4 right;       // xyz: r tan(fov / 2) aspect; w: image width (an integer, exact in float)
  vec4 up;          // xyz: u tan(fov / 2); w: image height (an integer, exact in float)
  vec4 light;       // xyz: unit direction toward the key light; w: key intensity
  vec4 sky_up;      // xyz: unit world up; w: sky ambient
  uint row_offset;  // first image row of this band
  uint band_rows;   // rows in this band (the state buffer holds width * band_rows states)
  uint node_count;
  uint max_steps;
  uint flags;        // bit 0: shadows, bit 1: ambient occlusion
  uint loop_budget;  // <= kRaymarchMaxLoopBudget
  uint counter;      // index into the counters of this dispatch
  float ground_ambient;
};

COAB_CONST uint kRaymarchFlagShadows = 1u;
COAB_CONST uint kRaymarchFlagAo = 2u;

COAB_SHADERS_END

#ifdef __cplusplus
namespace coab::shaders {
static_assert(sizeof(RaymarchInstance) == 112);
static_assert(sizeof(RaymarchNode) == 48);
static_assert(sizeof(RaymarchAffineElement) == 224);
static_assert(sizeof(RaymarchState) == 80);
static_assert(sizeof(RaymarchResult) == 32);
static_assert(offsetof(RaymarchState, t) == 48);
static_assert(sizeof(RaymarchPush) == 128);  // the minimum push-constant size Vulkan guarantees
}  // namespace coab::shaders
#endif

#endif  // COAB_SHADERS_RAYMARCH_H
