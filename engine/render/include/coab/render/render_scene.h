// A scene prepared for ray marching (DESIGN.md section 8): every instance of an implicit scene
// (implicit/spectrum.h: Scene) at one level, with its world transform and world bounds, and a
// bounding volume hierarchy over the instance bounds, built on the CPU.
//
// Instance i at level K of spectrum s: F_i(world) = S * F_G(frame(world)), the geometry's F in
// the normalized frame, where frame(world) = (R^T (world - t) / scale - offset) / model_scale
// (scene.h's world = scale R model + t, spectrum model = model_scale frame + offset), and
// S = scale * model_scale, so that F_i / L_G stays a lower bound of the world distance (L_G the
// geometry's Lipschitz bound). World bounds: the geometry's bounds (grown by its blend growth)
// mapped to the world (the box of the 8 transformed corners).
//
// The BVH: binary, median split on the longest axis of the centroids, leaves of at most 4
// instances; nodes flattened depth-first (a node's left child follows it, `skip` jumps past its
// subtree), so the GPU traverses it without a stack.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/geometry.h"
#include "coab/implicit/spectrum.h"
#include "coab/render/camera.h"
#include "coab/render/shading.h"

namespace coab::render {

// Which level each instance shows: its own (chosen = true: SceneInstance::level, the
// co-abstraction's choice), or (chosen = false) level `level` of every model, counted from 1 as in
// SceneInstance and clamped to each model's last level; 0 also means the first, -1 the last.
struct LevelChoice {
  bool chosen = true;
  int level = 0;
};

// The level an instance shows under `choice`: its own `instance_level` when chosen, else
// choice.level clamped to 1..level_count (-1: level_count). Assumes level_count >= 1.
int resolveLevel(const LevelChoice& choice, int instance_level, int level_count);

struct RenderInstance {
  std::uint32_t geometry = 0;  // index into RenderScene::geometries
  double scale = 1.0;          // S above: world distance per frame distance
  glm::dmat3 rotation{1.0};    // world from model
  glm::dvec3 translation{0.0};
  double model_scale = 1.0;
  glm::dvec3 model_offset{0.0};
  mesh::Aabb world_bounds;
  // world -> frame of the geometry.
  glm::dvec3 toFrame(const glm::dvec3& world) const;
};

struct BvhNode {
  mesh::Aabb bounds;
  std::uint32_t first = 0;  // leaves: first instance index in RenderScene::order
  std::uint32_t count = 0;  // leaves: instance count (1..4); inner nodes: 0
  std::uint32_t skip = 0;   // index of the node after this subtree
};

struct RenderScene {
  std::vector<implicit::AbstractionGeometry> geometries;  // one per (spectrum, level) used
  std::vector<RenderInstance> instances;
  std::vector<std::uint32_t> order;  // instance indices in BVH leaf order
  std::vector<BvhNode> nodes;
  mesh::Aabb bounds;  // of every instance
};

// Errors: kInvalidArgument (an invalid scene, a level the choice cannot resolve), kEmpty (no
// instance), those of geometryAtLevel.
Result<RenderScene> buildRenderScene(const implicit::Scene& scene, const LevelChoice& levels);

// The march of one pixel (the GPU kernel and its CPU twin compute the same, in float32):
//  1. Primary ray: the camera's ray through the pixel centre (camera.h's formula, in float32).
//     The BVH is walked without a stack (skip links); every instance whose box (widened by eps)
//     the ray meets within [0, best hit so far] is sphere traced on its own over its box
//     interval: t += d with d = F_i / L_G * S (a lower bound of the world distance to that
//     instance's surface, so no surface is stepped over), a hit where d <= eps (eps =
//     hit_epsilon * the scene diagonal), a miss past the interval or after max_steps steps. The
//     closest hit over all instances wins (the first crossing of the union of the instances).
//  2. Refinement at the crossing, from d at the hit (kept by the march, so no evaluation): if
//     F <= 0 there, the crossing is bracketed by the previous march point and the hit; else up
//     to 16 further steps of max(d, eps) until F <= 0 bracket it (none: a grazing near miss, the
//     hit itself). Regula falsi with the Illinois rule (the end kept twice in a row has its d
//     halved) on the bracket, at most 8 steps, stops at the first point with |d| <= eps / 256:
//     the crossing, whose evaluation also gives the normal. depth = the crossing's t; d <= eps
//     alone would leave an error of eps / cos(incidence). (16 bisection steps did the same with
//     about four times the evaluations: a face is affine along the ray, where one regula falsi
//     step lands on the crossing.)
//  3. Normal n: the gradient of F at the crossing mapped to the world (R grad), normalized
//     (-ray direction where the gradient vanishes): the outward normal, which steps 4-6 use. The
//     output normal is n flipped to face the camera. (Steps 4-6 used the flipped normal at
//     first: at a grazing hit on a silhouette, where n faces slightly away, it pointed into the
//     solid, and shadow and AO samples inside it gave black pixels.)
//  4. Soft shadow (shadows): from 10 eps above the hit toward the key light, each instance the
//     ray's BVH walk meets is marched the same way and shadow = min over the steps of
//     shadow_softness * d / max(t, eps) (I. Quilez's penumbra estimate), 0 on a hit; skipped (1)
//     where the surface faces away from the light.
//  5. Ambient occlusion (ambient_occlusion): at 5 points p + h_j n, h_j = (j + 1) / 5 *
//     ao_radius * (the hit instance's world-box diagonal), d_j = min over the instances whose
//     boxes lie within h_j of F S / |grad F S| (capped at h_j);
//     ao = 1 - mean_j clamp((h_j - d_j) / h_j, 0, 1).
//  6. light = lightAt(n, shadow, ao, shading) (the GPU: the same formula in float32).
struct MarchOptions {
  int width = 1280;           // [1, 8192]
  int height = 720;           // [1, 8192]
  int max_steps = 256;        // sphere-tracing steps per ray and instance; [1, 65535]
  double hit_epsilon = 1e-4;  // hit when F / L <= hit_epsilon * the scene diagonal; (0, 0.01]
  bool shadows = true;        // soft shadows (sphere-traced penumbra)
  bool ambient_occlusion = true;
  double shadow_softness = 8.0;  // the penumbra factor k; [1, 128]
  double ao_radius = 0.05;       // AO reach, relative to the hit instance's diagonal; (0, 1]
  ShadingOptions shading;
  int threads = 0;  // CPU twin only; 0 = hardware concurrency; [0, 256]
};

// The CPU twin of the GPU ray marcher: the specification of its arithmetic (float32 where the
// kernel uses float32). The output does not depend on `threads`. Errors: kInvalidArgument
// (options or camera out of range), kEmpty (no instance), kLimitExceeded (a geometry over the GPU
// layout's element count, out of memory).
Result<RenderBuffers> marchCpu(const RenderScene& scene, const Camera& camera,
                               const MarchOptions& options);

}  // namespace coab::render
