// The GPU ray marcher (DESIGN.md section 8): compute_shaders/raymarch.comp marches every pixel of
// a RenderScene on the device, with the BVH built on the CPU (render_scene.h) and no tessellation
// anywhere. Its specification is marchCpu (render_scene.h documents the march); the two agree up
// to float32 rounding differences (tested in tests/render/test_raymarch_gpu.cpp: depth within
// 1e-3 of the scene diagonal, normals within 3 degrees, the same instance, on >= 99% of the
// pixels away from silhouettes).
//
// Dispatches. Lavapipe stops a shader invocation after 65,535 loop iterations in total, silently,
// counting the loop back-edges of a whole SIMD vector (one subgroup), so one invocation cannot
// march a whole ray through a scene of many elements. Per band of rows (as many as fit in one
// storage binding: 80 bytes of state per pixel; 128 MiB on lavapipe: 1920 x 1080 fits in one), a
// walk dispatch initializes every pixel and takes its primary ray through the BVH to its first
// candidate instance, listing the pixels that meet one; then the march resumes the listed pixels,
// each subgroup advancing by a bounded budget of loop passes that all its lanes count alike
// (coab_shaders/raymarch.h) and saving their state in a buffer; the host records batches of march
// dispatches (1, then doubling up to 64 per batch), reads back one counter of unfinished pixels
// after each batch (4 bytes), and repeats until none is left. The list and its results are read
// back once per band; the other pixels missed every box.
// Cost on lavapipe (which runs every branch of a SIMD vector under a mask, so code costs the same
// for every lane whether it needs it or not): the pixels that miss (most of a frame) never run
// the march; the march walks the BVH in a cheap inner loop and takes one evaluation step per pass
// of its main loop; where every face is affine, a folded form of the faces replaces the general
// evaluation (raymarch.h: the same function up to float32 rounding).
// No Vulkan type appears here; the runtime is coab/gpu/runtime.h.
#pragma once

#include <cstdint>
#include <memory>

#include "coab/core/result.h"
#include "coab/gpu/context.h"
#include "coab/render/camera.h"
#include "coab/render/render_scene.h"

namespace coab::render {

struct GpuMarchLimits {
  // Loop passes one subgroup of invocations may spend per dispatch (raymarch.h); 0 = the kernel's
  // maximum (shaders::kRaymarchMaxLoopBudget, 60,000). Tests lower it to force many dispatches; it
  // must exceed the costliest evaluation of the scene plus shaders::kRaymarchStepOverhead (else
  // render fails with kLimitExceeded).
  std::uint32_t loop_budget = 0;
  // Rows per band; 0 = as many as one storage binding holds. Tests lower it to exercise bands.
  std::uint32_t band_rows = 0;
};

struct GpuMarchStats {
  std::uint32_t dispatches = 0;  // per band: one walk, then the march's
  std::uint32_t bands = 0;
  bool affine_faces = false;  // the kernel evaluated the affine form of the faces (raymarch.h)
  double device_ns = 0.0;     // summed kernel time from timestamps (0 without timestamps)
};

class GpuRayMarcher {
 public:
  // Builds the pipeline on `context` (the marcher keeps the context's device alive).
  // Errors: kGpuError, kUnsupported (a device below the kernel's needs), kInvalidArgument
  // (limits out of range).
  static Result<GpuRayMarcher> create(const gpu::Context& context,
                                      const GpuMarchLimits& limits = {});

  GpuRayMarcher(GpuRayMarcher&&) noexcept;
  GpuRayMarcher& operator=(GpuRayMarcher&&) noexcept;
  ~GpuRayMarcher();

  // The buffers marchCpu computes (options.threads is ignored). Errors: those of marchCpu;
  // kLimitExceeded (a geometry whose single evaluation exceeds the loop budget, buffers over the
  // device's binding size, a march that did not finish within a bound on the dispatches),
  // kGpuError.
  Result<RenderBuffers> render(const RenderScene& scene, const Camera& camera,
                               const MarchOptions& options, GpuMarchStats* stats = nullptr) const;

 private:
  struct Impl;
  explicit GpuRayMarcher(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace coab::render
