// The abstraction spectrum of one model (paper section 3.3; DESIGN.md section 5): the level loop
// that turns a mesh into a coarse-to-fine sequence of implicit solids.
//
// One iteration (DESIGN.md section 5, steps 2-9), on the current geometry G:
// Distances. Wherever a distance to a surface is compared with R_i or a cell size, it is the
// first-order estimate |F| / |grad F| of the term that defines F at that point (planar faces: the
// exact offset along the face gradient), not |F| / L_G: the global bound L_G is the largest of
// every face's, and one steep face would make every estimate near zero.
//  2. surface cells of G on the diffusion grid (a sign change to a face neighbour, or
//     |F_G(centre)| / |grad| < h / 2), matched (T = 0) when the centre lies inside some shrunk
//     influence sphere |c - x_i| <= m R_i (m = `match_radius`, 0.5; the paper's rule is m = 1),
//     else unmatched (T = 1);
//  3. the multigrid diffusion (coab/diffusion) with those Dirichlet cells;
//  4. T_i by triquadratic interpolation, T_i = 1 for unclaimed points (F_G(x_i) / |grad| > R_i),
//     P_i = A_i T_i / sum_j A_j T_j (eq. 1); on the first iteration T_i = 1;
//  5. the candidate pool (candidates.h) drawn by P, filtered to those that intersect or touch G
//     (the candidate's centre or one of 16 surface samples in a grid cell whose centre has
//     F_G / |grad| < h, one cell) except while level 1 is being built;
//  6. scoring of the pool (scoring.h, eq. 2 and 3), best first: CandidateScorer::scoreBest gives
//     the exact order of the first 16 * `max_guard_tries` ranks (more on demand), the same ranks
//     as scoring every candidate;
//  7. beautification of the best (beautify.h, eq. 4);
//  8. sign by S_u against S_d (section 3.3.2; alpha against the beautified subvolume, d_i =
//     |F_s(x_i)| / |grad F_s|), the mirror decision (step 9), and the blend radius with which the
//     element joins G (blending.h: a blend where the points both surfaces claim fit it at least
//     10% better than the sharp junction; `blend`). Then the guards, on the blended geometry: the
//     outer-shell guard (the subvolume must change at least 1 in 1,000 of G's exterior surface
//     cells, the exterior found by flood fill from the grid border) and the monotonicity guard
//     (it must not lower the matched fraction of M, a point being matched when |F_G(x_i)| / |grad|
//     <= m R_i), and three not in DESIGN.md: the explained-shell guard: of the exterior surface
//     cells the subvolume creates (exterior surface after, not before), at least
//     `min_new_shell_matched` must be matched (a centre within m R_i of a point, as in step 2).
//     Without it a block under a chair's seat, whose faces pass through the four legs and the
//     rails, beat every single leg, and its empty sides stayed for the rest of the spectrum; the
//     cycle guard: an element that changes back more than `cycle_undo_fraction` of the grid cells
//     (inside or outside G, at the cell centres) that the last element changed is an undo, and an
//     undo right after an undo is discarded, so a level may correct the one before it but a box
//     is not cut away and filled in again level after level (bs0_yogurtBottle, bsby_plaidChair);
//     and, after level 1, the fidelity guard: the geometry with the subvolume, measured as the
//     level report measures it (fidelity.h), must have a Chamfer distance at most (1 +
//     `max_fidelity_loss`) times the lowest of the levels so far. Without it a negative box inside
//     a chair's seat hollowed the seat to a skin thinner than a cell: every seat point stayed
//     near the skin, so the monotonicity guard passed, while the seat vanished from the
//     tessellation (Chamfer 0.006 to 0.027, scopia_chair4). All run with `guards`; a candidate
//     that fails one is replaced by the next best, up to `max_guard_tries`;
//  9. the element (mirrored in the symmetry plane when one was found and the subvolume is not
//     itself symmetric) is rounded to float32 as the files store it and added to G; points whose
//     influence sphere meets its surface take it as parent when it is the smaller (R_i = min(R_i,
//     gamma * its primitive's box diagonal): a long box beautified short must not grow R) and
//     every point within R_i of its surface or inside it is visited.
// Level 1 repeats iterations until `visited_fraction` of M (by weight) is visited; every later
// level is one iteration. Stopping rules, in the order tested: the matched fraction reaches
// `matched_fraction_stop` (from level `matched_stop_min_level` on); sum A_i T_i = 0; no candidate;
// the best score under `min_relative_score` of level 1's first; a subvolume's normalized volume
// under `min_volume`; no candidate passing the guards (the reason counts the tries each guard
// rejected); `max_levels` levels.
//
// Normalized volume (eq. 6): the beautified subvolume's volume (the fraction of a 24^3 midpoint
// lattice over its clip box where F_s < 0, times the box's volume) over the model's box volume
// (each axis at least 1% of the diagonal), clamped to [1e-9, 1]; a mirrored pair counts twice.
// The `min_volume` stop tests the basic primitive's closed-form volume, before beautifying.
// Individual entropy: H_1 = sum over level 1's subvolumes of -log V, H_a = H_(a-1) - log V_a.
//
// Determinism: one Rng seeded by `seed` drives every draw; the CPU path gives the same spectrum
// bits for the same mesh, seed and options whatever the thread count. The GPU path makes the same
// choices wherever candidate scores differ by more than the scorers' agreed tolerance; a pool the
// device refuses (beyond its bindings or loop budget) is scored by the CPU specification instead
// and counted in SpectrumReport::cpu_fallbacks.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "coab/abstraction/beautify.h"
#include "coab/abstraction/blending.h"
#include "coab/abstraction/candidates.h"
#include "coab/abstraction/scoring.h"
#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::gpu {
class Context;
}

namespace coab::abstraction {

enum class PointSource : std::uint8_t { kSurfaceSamples = 0, kVertices = 1 };
enum class Backend : std::uint8_t { kCpu = 0, kGpu = 1 };

struct SpectrumOptions {
  std::uint64_t seed = 1;
  double gamma = 0.05;  // R_i = gamma * D_p; in (0, 1]
  int grid = 64;        // diffusion cells on the longest axis; [8, 256]
  PointSource points = PointSource::kSurfaceSamples;
  int surface_points = 20000;  // |M| for kSurfaceSamples; [100, 1,000,000]
  PoolOptions pool;            // pool.pool_size: 50,000 by default (paper 25K-100K)
  ScoringOptions scoring;      // scoring.area_exponent: k = 3 (paper: 1)
  BeautifyOptions beautify;
  bool beautify_faces = true;  // false: subvolumes are the basic primitives
  BlendOptions blend;          // blend.enabled = false: every junction sharp
  // Surface merging (merging.h; tolerance and angle in `beautify`): true merges faces onto G's
  // flat faces where the points allow. Off by default: measured no better (docs/SPECTRA.md).
  bool merge = false;
  bool guards = true;        // every guard of step 8 (and the fidelity guard)
  bool symmetry = true;      // mirrored pairs in a global symmetry plane
  int max_guard_tries = 40;  // [1, 1000]; 40 since stop 15 (docs/SPECTRA.md: 20 against 40)
  double visited_fraction = 0.75;
  int max_level_one_subvolumes = 32;
  double matched_fraction_stop = 0.98;
  // The matched stop applies from this level on: 5 by default, a measured departure
  // (docs/SPECTRA.md); 1 is the design's rule. [1, 4096]; above max_levels it never applies.
  int matched_stop_min_level = 5;
  // Matched means within match_radius * R_i (cells of step 2, the matched fraction of the guard
  // and the stop); (0, 1]. 0.5 by default, a measured departure (docs/SPECTRA.md); paper: 1.
  double match_radius = 0.5;
  // Fidelity guard (a measured departure, docs/SPECTRA.md): a later level may not raise the
  // Chamfer distance above (1 + this) times the lowest of the levels so far; 0 disables it (so
  // do fidelity_samples = 0 and guards = false). In [0, 100].
  double max_fidelity_loss = 0.25;
  double min_relative_score = 1e-3;
  double min_volume = 1e-5;
  int max_levels = 24;
  double hidden_fraction = 1e-3;  // outer-shell guard: fraction of exterior surface cells
  // Explained-shell guard (a measured departure, docs/SPECTRA.md): at least this fraction of the
  // exterior surface cells a subvolume creates must be matched; 0 disables it.
  double min_new_shell_matched = 0.5;
  // Cycle guard (a measured departure, docs/SPECTRA.md): an element that changes back more than
  // this fraction of the grid cells (inside / outside G) the last element changed undoes it; an
  // undo right after an undo (a cut-and-fill cycle) is discarded. In (0, 1]; 1 disables it.
  double cycle_undo_fraction = 0.8;
  int fidelity_samples = 10000;  // samples per surface for Chamfer / Hausdorff; 0 = skip
  int fidelity_resolution = 96;  // tessellation of each level for fidelity
  Backend backend = Backend::kCpu;
  int threads = 0;
};

// Errors: kInvalidArgument naming the option and its range.
Status validateSpectrumOptions(const SpectrumOptions& options);

struct LevelReport {
  int subvolumes = 0;  // elements added at this level (a mirrored pair counts 1)
  implicit::Sign sign = implicit::Sign::kPositive;  // of the level's last element
  bool mirrored = false;
  double volume = 0.0;    // normalized volume added (or removed) at this level
  double entropy = 0.0;   // individual entropy H_a (eq. 6)
  double chamfer = -1.0;  // fidelity to the original (fidelity.h); -1 when skipped
  double hausdorff95 = -1.0;
  double score = 0.0;             // winning score (eq. 2) of the level's last element
  double matched_fraction = 0.0;  // after the level
  double visited_fraction = 0.0;
  int candidates = 0;  // candidates scored for the level's last element
  int guard_rejections = 0;
  int fidelity_rejections = 0;  // of guard_rejections, by the fidelity guard
  int cycle_rejections = 0;     // of guard_rejections, by the cycle guard
  std::string construction;     // constructionName of the level's last element
  double blend_radius = 0.0;    // of the level's last element (blending.h); 0 = sharp
  int merged_faces = 0;         // faces of the level's elements merged onto G's planes (merging.h)
  double seconds = 0.0;
};

struct SpectrumReport {
  std::vector<LevelReport> levels;
  std::string stop_reason;
  double seconds = 0.0;
  int points = 0;
  int symmetry_planes = 0;
  std::string backend;  // "cpu" or "gpu"
  // GPU backend: pools the device refused (kLimitExceeded or kUnsupported from the scorer) and the
  // CPU specification scored instead.
  int cpu_fallbacks = 0;
  // Winners per construction over all levels, in Construction order.
  int construction_wins[kConstructionCount] = {};
  int blended_elements = 0;  // elements added with a blend radius > 0 (blending.h)
  int merged_faces = 0;      // faces merged onto a plane of G (merging.h), over all levels
};

// Progress callback: called after every iteration (level being built, iterations so far within
// it, the report so far).
using SpectrumProgress = std::function<void(int level, int iteration, const SpectrumReport&)>;

// What the level loop sees after some levels: M in the normalized frame, each point's influence
// radius R_i and its impact factor P_i (eq. 1) for the next iteration.
struct LevelState {
  implicit::ModelTransform transform;  // world = transform.apply(frame point)
  std::vector<glm::dvec3> positions;   // M, frame units
  std::vector<glm::dvec3> normals;
  std::vector<double> radius;  // R_i
  std::vector<double> impact;  // P_i, summing to 1 (all 0 when every point is explained)
};

// Replays the first `levels` levels of `spectrum`, which buildSpectrum made from `mesh` with
// `options` (the seed and point options decide M): every element is applied and claims points as
// in step 9, then steps 2-4 give the weights of the next iteration. With levels = L, scoring a
// pool against the result (scoring.h) reproduces level L + 1's scores: a diagnostic for asking
// why a candidate did or did not win. Always on the CPU path. Errors: validateSpectrumOptions;
// kEmpty (no triangle); kInvalidArgument (levels outside [0, levelCount], or a spectrum whose
// frame is not this mesh's).
Result<LevelState> replaySpectrum(const mesh::TriangleMesh& mesh, const SpectrumOptions& options,
                                  const implicit::Spectrum& spectrum, int levels);

// Builds the spectrum of `mesh`. `context` is used for Backend::kGpu (must then be non-null).
// Errors: validateSpectrumOptions; kEmpty (no level could be built: the report says why);
// kGpuError / kUnsupported (GPU backend); kLimitExceeded.
Result<implicit::Spectrum> buildSpectrum(const mesh::TriangleMesh& mesh,
                                         const SpectrumOptions& options,
                                         SpectrumReport* report = nullptr,
                                         const SpectrumProgress& progress = {},
                                         const gpu::Context* context = nullptr);

}  // namespace coab::abstraction
