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

// A bound on the loop iterations of one evaluation of `count` elements by an evaluator whose
// loops run over elements, mirror halves, faces and coefficients: base + sum over elements of
// (per_element + halves (per_half + sum over faces (2 + coefficients))), saturated to 32 bits.
struct EvaluationLoopCost {
  std::uint32_t base = 2;
  std::uint32_t per_element = 2;
  std::uint32_t per_half = 2;
};
std::uint32_t evaluationCost(const shaders::ImplicitElement* elements, std::uint32_t count,
                             const EvaluationLoopCost& model);

// implicit_eval.glsl's loops (one unit per iteration of each loop plus one per loop for its final
// test, two for the call): the bound raymarch.h states, with the default model.
inline std::uint32_t evaluationCost(const shaders::ImplicitElement* elements, std::uint32_t count) {
  return evaluationCost(elements, count, EvaluationLoopCost{});
}

}  // namespace coab::render::detail
