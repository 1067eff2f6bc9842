// Internal to coab_render: the packed form of a RenderScene that both the GPU ray marcher
// (compute_shaders/raymarch.comp) and its CPU twin (marchCpu) read, and the per-pixel state
// machine of the march in C++: the specification the kernel transliterates statement for
// statement, in float32 (coab_shaders/raymarch.h describes the phases and the loop budget).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "coab/core/result.h"
#include "coab/render/camera.h"
#include "coab/render/render_scene.h"
#include "coab_shaders/implicit_layout.h"
#include "coab_shaders/raymarch.h"

namespace coab::render::detail {

struct PackedScene {
  std::vector<shaders::ImplicitElement> elements;    // every geometry's, concatenated
  std::vector<shaders::RaymarchInstance> instances;  // BVH leaf order
  std::vector<shaders::RaymarchNode> nodes;
  std::uint32_t max_cost = 0;  // the largest evaluation cost of any instance
};

// Errors: kLimitExceeded (a geometry with more elements than the GPU layout holds), kEmpty.
Result<PackedScene> packScene(const RenderScene& scene, const MarchOptions& options);

// Camera and options for the march (everything but the band, budget, counter and init flag).
// The caller validated camera and options.
shaders::RaymarchPush makePush(const RenderScene& scene, const Camera& camera,
                               const MarchOptions& options, std::uint32_t node_count);

// Options in range and a valid camera. Errors: kInvalidArgument.
Status validateMarch(const Camera& camera, const MarchOptions& options);

// Pixel (x, y)'s start state.
shaders::RaymarchState initialState();

// Advances pixel (x, y)'s march by at most `budget` loop units (raymarch.h); returns true when
// the pixel is done. With a budget >= that of the whole march (~0u) it runs to the end.
// `options` gives the shading for lightAt.
bool marchPixel(const PackedScene& scene, const shaders::RaymarchPush& push,
                const ShadingOptions& shading, std::uint32_t x, std::uint32_t y,
                std::uint32_t budget, shaders::RaymarchState& state);

// The float32 twin of implicitEvaluate over elements [0, count) of `elements`.
float evaluatePacked(const shaders::ImplicitElement* elements, std::uint32_t count,
                     const glm::vec3& x, glm::vec3& grad);

// Loop iterations of one evaluation of `count` elements (an upper bound, see raymarch.h).
std::uint32_t evaluationCost(const shaders::ImplicitElement* elements, std::uint32_t count);

}  // namespace coab::render::detail
