// Wavefront scheduling of fused plane passes over slabs of threads (see plane_pipeline.h).
//
// Stage k has lag L_k = sum of the halos of stages 1..k (L_0 = 0). In a wavefront over planes,
// step s runs stage k on plane s - L_k for k = 0, 1, ...: when stage k reads stage k - 1 on
// plane q + h_k, that plane was done earlier in the same step or before, and no later stage has
// yet overwritten an input stage k needs (the later stage runs on that plane at a later step).
// Slab [a, b) runs stage k on [a + L_k, b - L_k) (no margin at the grid's own faces) in phase 1;
// phase 2 runs stage k on [B - L_k, B + L_k) around every inner face B, again as a wavefront.
#include "plane_pipeline.h"

#include <algorithm>
#include <array>

namespace coab::diffusion::detail {

namespace {

using Bounds = std::array<int, kMaxStages>;

// Wavefront over [first, last) planes, stage k restricted to [lo[k], hi[k]).
void wavefront(std::span<const PlaneStage> stages, const Bounds& lag, const Bounds& lo,
               const Bounds& hi, int first, int last) {
  const int stage_count = static_cast<int>(stages.size());
  const int max_lag = lag[stage_count - 1];
  for (int s = first; s < last + max_lag; ++s) {
    for (int k = 0; k < stage_count; ++k) {
      const int q = s - lag[k];
      if (q >= lo[k] && q < hi[k]) stages[k].run(q);
    }
  }
}

}  // namespace

void PlanePipeline::run(int planes, std::span<const PlaneStage> stages, int max_slabs) {
  if (planes <= 0 || stages.empty()) return;
  const int stage_count = static_cast<int>(std::min(stages.size(), kMaxStages));
  Bounds lag{};
  for (int k = 1; k < stage_count; ++k)
    lag[k] = lag[k - 1] + stages[k].halo;
  const int max_lag = lag[stage_count - 1];

  // Slabs: even boundaries, each at least 2 * max_lag + 6 planes thick so that the phase-2
  // regions (and their coarse planes) of different faces never overlap.
  const int min_thickness = 2 * max_lag + 6;
  const int slabs =
      std::clamp(std::min({max_slabs, planes / min_thickness, kMaxSlabs}), 1, pool_.size());
  std::array<int, kMaxSlabs + 1> bounds{};
  for (int t = 0; t <= slabs; ++t) {
    int b = static_cast<int>(static_cast<long long>(planes) * t / slabs);
    if (t > 0 && t < slabs) b &= ~1;
    bounds[t] = b;
  }
  if (slabs == 1) {
    Bounds lo{}, hi{};
    hi.fill(planes);
    wavefront(stages.first(stage_count), lag, lo, hi, 0, planes);
    return;
  }

  pool_.run(slabs, [&](int t) {
    const int a = bounds[t], b = bounds[t + 1];
    Bounds lo{}, hi{};
    for (int k = 0; k < stage_count; ++k) {
      lo[k] = t > 0 ? a + lag[k] : a;
      hi[k] = t + 1 < slabs ? b - lag[k] : b;
    }
    wavefront(stages.first(stage_count), lag, lo, hi, a, b);
  });
  pool_.run(slabs - 1, [&](int f) {
    const int face = bounds[f + 1];
    Bounds lo{}, hi{};
    for (int k = 0; k < stage_count; ++k) {
      lo[k] = face - lag[k];
      hi[k] = face + lag[k];
    }
    wavefront(stages.first(stage_count), lag, lo, hi, face - max_lag, face + max_lag);
  });
}

}  // namespace coab::diffusion::detail
