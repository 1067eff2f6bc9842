// Fused, multithreaded passes over the z-planes of a grid (internal to coab_diffusion).
//
// A pass is a list of stages, each a function that updates one z-plane. Stage k may read the
// outputs of stage k - 1 on the planes within `halo` of its own (0 or 1 for the 7-point kernels)
// and the outputs of any earlier stage on its own plane. Running the stages plane by plane with
// lags (a wavefront) keeps the few planes in flight in cache, so a pass that smooths twice,
// computes a residual and restricts it reads and writes the grid about once instead of once per
// stage.
//
// Threads: the planes are cut into slabs, one per thread. Phase 1 runs, in every slab at once,
// each stage on the planes whose inputs lie in the slab (the slab shrunk by the stage's lag at
// inner slab faces); phase 2, after all slabs are done, fills the planes left out around each
// inner slab face, also in wavefront order. Every (stage, plane) runs exactly once and sees
// exactly the inputs it would in a one-thread stage-by-stage pass, so the results are the same
// bits for any thread count (as long as each stage's arithmetic on a plane does not depend on
// which thread runs it, which holds for the kernels here).
//
// Rules the stages must keep (the kernels in this library do):
//  - a stage writes only its own plane of the arrays it owns (a restriction stage may also add
//    into coarse planes, which no stage of the same pass reads);
//  - a stage with halo 0 must not overwrite an array that the stage before it reads with a halo.
#pragma once

#include <cstddef>
#include <functional>
#include <span>

#include "thread_pool.h"

namespace coab::diffusion::detail {

inline constexpr std::size_t kMaxStages = 32;  // stages per pass (extra ones are ignored)
inline constexpr int kMaxSlabs = 64;           // threads per pass

struct PlaneStage {
  int halo = 0;                        // planes of the previous stage's output read on each side
  std::function<void(int plane)> run;  // updates one plane
};

class PlanePipeline {
 public:
  explicit PlanePipeline(ThreadPool& pool) : pool_(pool) {}

  // Runs every stage on every plane in [0, planes), using at most `max_slabs` slabs (1 runs the
  // pass on the calling thread). Slabs are at least 2 * (total lag) + 6 planes thick
  // and start on even planes (so a restriction stage's coarse planes never get contributions
  // from two slabs at once). Allocates nothing (workers must not throw).
  void run(int planes, std::span<const PlaneStage> stages, int max_slabs);

 private:
  ThreadPool& pool_;
};

}  // namespace coab::diffusion::detail
