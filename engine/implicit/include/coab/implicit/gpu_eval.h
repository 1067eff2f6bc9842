// Evaluation of an abstraction geometry's F and gradient on the GPU (compute_shaders/
// implicit_eval.comp, with the GLSL evaluator implicit_eval.glsl that later shaders include).
//
// The C++ evaluator (geometry.h) is the specification; the GPU computes the same function in
// float32 from a packed copy of the compiled geometry (coab_shaders/implicit_layout.h). Agreement
// is tested on random points near and far from the surfaces: |F_gpu - F_cpu| <= 1e-5 of the
// bounds' diagonal. No Vulkan type appears here; the runtime is coab/gpu/runtime.h.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "coab/core/result.h"
#include "coab/gpu/context.h"
#include "coab/implicit/geometry.h"
#include "coab_shaders/implicit_layout.h"

namespace coab::implicit {

// The geometry's elements in the GPU layout, in evaluation order (float32 copies of the compiled
// double values). Errors: kLimitExceeded (more than shaders::kImplicitMaxElements elements).
Result<std::vector<shaders::ImplicitElement>> packGeometry(const AbstractionGeometry& geometry);

struct GpuEvalStats {
  std::uint32_t dispatches = 0;
  double device_ns = 0.0;  // kernel time from timestamps (0 when the queue has none)
};

class GpuEvaluator {
 public:
  // Builds the pipeline on `context` (the evaluator keeps the context's device alive).
  // `max_groups_per_dispatch` (0 = the device limit) caps the workgroups of one dispatch; tests
  // lower it to exercise the split into several dispatches. Errors: kGpuError, kUnsupported (a
  // device below the kernel's needs).
  static Result<GpuEvaluator> create(const gpu::Context& context,
                                     std::uint32_t max_groups_per_dispatch = 0);

  GpuEvaluator(GpuEvaluator&&) noexcept;
  GpuEvaluator& operator=(GpuEvaluator&&) noexcept;
  ~GpuEvaluator();

  // (F, dF/dx, dF/dy, dF/dz) at each point, in order. Any number of points: they are split into
  // dispatches within the device's limits. Errors: kInvalidArgument (a non-finite point),
  // kLimitExceeded (too many elements or points for the device's buffers), kGpuError.
  Result<std::vector<glm::vec4>> evaluate(const AbstractionGeometry& geometry,
                                          std::span<const glm::vec3> points,
                                          GpuEvalStats* stats = nullptr) const;

 private:
  struct Impl;
  explicit GpuEvaluator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace coab::implicit
