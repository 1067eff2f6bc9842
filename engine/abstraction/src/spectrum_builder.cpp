// The spectrum builder: the level loop of Yumer and Kara 2012, section 3.3 (3.3.1 primitive
// fitting, 3.3.2 construction of the abstraction geometry, "Computation of the Initial
// Abstraction"), with the rules DESIGN.md section 5 settles. See spectrum_builder.h for the steps.
//
// Incremental evaluation. G is combined element by element in order (geometry.h), so F_G after a
// new element is a function of F_G before it and the element's F_s only. The builder keeps F_G at
// every grid cell centre and at every point of M, and folds each accepted element into both with
// exactly the arithmetic of AbstractionGeometry::evaluate (incremental_field.h): no level
// re-evaluates the whole of G.
#include "coab/abstraction/spectrum_builder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <new>
#include <numeric>
#include <span>
#include <string>
#include <thread>

#include <glm/geometric.hpp>

#include "coab/abstraction/blending.h"
#include "coab/abstraction/fidelity.h"
#include "coab/abstraction/incremental_field.h"
#include "coab/abstraction/merging.h"
#include "coab/abstraction/point_set.h"
#include "coab/abstraction/symmetry.h"
#include "coab/diffusion/gpu_solver.h"
#include "coab/diffusion/grid.h"
#include "coab/diffusion/solver.h"
#include "coab/implicit/tessellate.h"

namespace coab::abstraction {

namespace {

using implicit::CompiledSubvolume;
using implicit::Element;
using implicit::Sign;
using Clock = std::chrono::steady_clock;

const double kInf = std::numeric_limits<double>::infinity();
const double kExpMinusOne = std::exp(-1.0);

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

int resolveThreads(int threads) {
  if (threads > 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(std::min(hw, 64u));
}

// Runs fn(begin, end) over [0, n) in `threads` contiguous chunks. Results must not depend on the
// split (every use writes per-index outputs only).
template <typename Fn>
void parallelFor(std::size_t n, int threads, const Fn& fn) {
  const std::size_t t = std::min<std::size_t>(static_cast<std::size_t>(threads), (n + 4095) / 4096);
  if (t <= 1) {
    fn(std::size_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(t - 1);
  const std::size_t chunk = (n + t - 1) / t;
  for (std::size_t i = 1; i < t; ++i) {
    const std::size_t b = i * chunk, e = std::min(n, b + chunk);
    if (b < e) pool.emplace_back([&fn, b, e] { fn(b, e); });
  }
  fn(0, std::min(n, chunk));
  for (std::thread& th : pool)
    th.join();
}

// The diagonal of a primitive's local bounding box: D_p of the points it parents.
double boxDiagonal(const implicit::Primitive& p) {
  return 2.0 * glm::length(implicit::localBounds(p).half);
}

class Builder {
 public:
  Builder(const mesh::TriangleMesh& mesh, const SpectrumOptions& options,
          const gpu::Context* context)
      : mesh_(mesh),
        o_(options),
        context_(context),
        threads_(resolveThreads(options.threads)),
        rng_(options.seed) {}

  Result<implicit::Spectrum> run(SpectrumReport& report, const SpectrumProgress& progress);
  // The state after the first `levels` levels of `spectrum` (replaySpectrum).
  Result<LevelState> replay(const implicit::Spectrum& spectrum, int levels);

 private:
  Status prepare(SpectrumReport& report);
  Status computeWeights(std::vector<double>& at, bool& all_zero);
  void computeCovered();
  double matchedFraction(const std::vector<FieldSample>& point_f) const;
  std::vector<std::uint8_t> exteriorSurface(const std::vector<FieldSample>& cell_f) const;
  bool intersectsG(const implicit::Primitive& p) const;
  bool isSelfSymmetric(const implicit::Subvolume& s, const CompiledSubvolume& cs) const;
  double normalizedVolume(double volume) const;
  // Fidelity (fidelity.h) of the geometry made of `elements`; kEmpty when it has no surface at
  // the fidelity resolution.
  Result<Fidelity> fidelityOf(std::span<const Element> elements) const;
  // Fills the level's fidelity fields for the geometry of elements_ (the spectrum so far).
  Status measureLevel(LevelReport& level);

  // One iteration: finds, checks and applies one element. `level_one` while level 1 is built.
  // Returns false (with `stop` set) when the spectrum ends.
  Result<bool> iterate(bool level_one, LevelReport& level, std::string& stop);
  // F_G with `fold` folded in, at the cell centres and the points.
  void foldAll(const FoldElement& fold, std::vector<FieldSample>& cell_new,
               std::vector<FieldSample>& point_new) const;
  // Step 9 for an accepted element whose folded values are cell_new and point_new.
  void apply(const Element& element, const FoldElement& fold, std::vector<FieldSample>&& cell_new,
             std::vector<FieldSample>&& point_new, bool undo);
  // Whether G with the element (its cell values `cell_new`) changes back more than
  // cycle_undo_fraction of the cells the last element changed (SpectrumOptions).
  bool undoesLast(const std::vector<FieldSample>& cell_new) const;

  const mesh::TriangleMesh& mesh_;
  SpectrumOptions o_;
  const gpu::Context* context_;
  int threads_;
  Rng rng_;

  implicit::ModelTransform transform_;
  mesh::Aabb bbox_;
  double box_volume_ = 1.0;
  PointSet m_;
  std::vector<double> radius_;
  std::vector<FieldSample> point_f_;
  std::vector<std::uint8_t> visited_;
  diffusion::GridSpec grid_;
  std::vector<glm::dvec3> centers_;
  std::vector<FieldSample> cell_f_;
  // The cycle guard: which cells were inside G before the last element, and whether that element
  // undid the one before it.
  std::vector<std::uint8_t> inside_before_last_;
  bool last_was_undo_ = false;
  std::vector<std::uint8_t> covered_;  // cell centres within match_radius * R_i of a point
  std::unique_ptr<diffusion::DiffusionSolver> solver_;
  std::unique_ptr<CandidateScorer> scorer_;
  std::unique_ptr<CandidateScorer> cpu_fallback_;  // GPU backend: for pools the device refuses
  int fallbacks_ = 0;
  bool has_plane_ = false;
  implicit::MirrorPlane plane_;

  std::vector<Element> elements_;
  double first_score_ = 0.0;
  int wins_[kConstructionCount] = {};
  int blended_ = 0;             // elements added with a blend radius > 0
  PointSet reference_;          // fidelity samples of the original
  double best_chamfer_ = -1.0;  // the lowest Chamfer distance of the levels so far; -1: none
  // The fidelity guard's measurement of the geometry of the first `checked_elements_` elements,
  // reused by measureLevel (the same geometry, samples and seed give the same numbers).
  std::size_t checked_elements_ = 0;
  Fidelity checked_;
};

Status Builder::prepare(SpectrumReport& report) {
  Result<implicit::ModelTransform> t = normalizingTransform(mesh_.bbox);
  if (!t.ok()) return t.error();
  transform_ = *t;
  bbox_ = normalizedBounds(mesh_.bbox, transform_);
  const glm::dvec3 ext = glm::max(bbox_.extent(), glm::dvec3(0.01));  // flat models: 1% thick
  box_volume_ = ext.x * ext.y * ext.z;

  // Step 1: the point set M, densified when the spacing exceeds R / 2 (R = gamma at the start).
  if (o_.points == PointSource::kVertices) {
    Result<PointSet> v = vertexPoints(mesh_, transform_);
    if (!v.ok()) return v.error();
    m_ = std::move(*v);
  } else {
    const double area = mesh_.surface_area / (transform_.scale * transform_.scale);
    const double spacing = 0.5 * o_.gamma;
    const double needed = std::ceil(area / (spacing * spacing));
    const int count =
        static_cast<int>(std::clamp(needed, static_cast<double>(o_.surface_points), 1000000.0));
    Result<PointSet> s = sampleSurface(mesh_, transform_, count, o_.seed);
    if (!s.ok()) return s.error();
    m_ = std::move(*s);
  }
  const std::size_t n = m_.size();
  report.points = static_cast<int>(n);
  try {
    radius_.assign(n, o_.gamma * 1.0);  // parent: the model's box, diagonal 1
    point_f_.assign(n, FieldSample{});
    visited_.assign(n, 0);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "spectrum: out of memory for the point set");
  }

  if (o_.symmetry) {
    const std::vector<SymmetryPlane> planes = findSymmetryPlanes(m_);
    report.symmetry_planes = static_cast<int>(planes.size());
    if (!planes.empty()) {
      has_plane_ = true;
      plane_ = planes.front().plane;
    }
  }

  // Steps 2-3: the diffusion grid and its solver, reused by every level.
  Result<diffusion::GridSpec> g = diffusion::makeGrid(bbox_.min, bbox_.max, o_.grid, 0.05);
  if (!g.ok()) return g.error();
  grid_ = *g;
  const std::size_t cells = grid_.cellCount();
  try {
    centers_.resize(cells);
    cell_f_.assign(cells, FieldSample{});
    covered_.assign(cells, 0);
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "spectrum: out of memory for the grid");
  }
  for (int z = 0; z < grid_.dims.z; ++z) {
    for (int y = 0; y < grid_.dims.y; ++y) {
      for (int x = 0; x < grid_.dims.x; ++x)
        centers_[grid_.index(x, y, z)] = grid_.cellCenter(x, y, z);
    }
  }
  diffusion::SolveOptions solve;
  solve.threads = o_.threads;
  ScoringOptions scoring = o_.scoring;
  scoring.threads = o_.threads;
  if (o_.backend == Backend::kGpu) {
    if (!context_)
      return makeError(ErrorCode::kInvalidArgument, "spectrum: GPU backend without a context");
    auto s = diffusion::GpuDiffusionSolver::create(*context_, grid_, solve);
    if (!s.ok()) return s.error();
    solver_ = std::move(*s);
    auto sc = createGpuScorer(*context_, scoring);
    if (!sc.ok()) return sc.error();
    scorer_ = std::move(*sc);
    report.backend = "gpu";
  } else {
    auto s = diffusion::CpuDiffusionSolver::create(grid_, solve);
    if (!s.ok()) return s.error();
    solver_ = std::move(*s);
    auto sc = createCpuScorer(scoring);
    if (!sc.ok()) return sc.error();
    scorer_ = std::move(*sc);
    report.backend = "cpu";
  }

  if (o_.fidelity_samples > 0) {
    Result<PointSet> r = sampleSurface(mesh_, transform_, o_.fidelity_samples, o_.seed + 1);
    if (!r.ok()) return r.error();
    reference_ = std::move(*r);
  }
  return Status::Ok();
}

// Which cell centres lie inside some sphere of radius match_radius * R_i (step 2's "matched").
void Builder::computeCovered() {
  std::fill(covered_.begin(), covered_.end(), std::uint8_t{0});
  const double h = grid_.cell_size;
  for (std::size_t i = 0; i < m_.size(); ++i) {
    const glm::dvec3& x = m_.positions[i];
    const double r = o_.match_radius * radius_[i];
    const glm::ivec3 lo = glm::clamp(glm::ivec3(glm::floor((x - r - grid_.origin) / h - 0.5)),
                                     glm::ivec3(0), grid_.dims - 1);
    const glm::ivec3 hi = glm::clamp(glm::ivec3(glm::ceil((x + r - grid_.origin) / h - 0.5)),
                                     glm::ivec3(0), grid_.dims - 1);
    const double r2 = r * r;
    for (int cz = lo.z; cz <= hi.z; ++cz) {
      for (int cy = lo.y; cy <= hi.y; ++cy) {
        for (int cx = lo.x; cx <= hi.x; ++cx) {
          const std::size_t c = grid_.index(cx, cy, cz);
          const glm::dvec3 d = centers_[c] - x;
          if (glm::dot(d, d) <= r2) covered_[c] = 1;
        }
      }
    }
  }
}

// Steps 2-4: A_i T_i for every point (the unnormalized eq. 1).
Status Builder::computeWeights(std::vector<double>& at, bool& all_zero) {
  const std::size_t n = m_.size();
  std::vector<double> t(n, 1.0);
  if (!elements_.empty()) {
    computeCovered();
    diffusion::BoundaryConditions bc = diffusion::BoundaryConditions::allFree(grid_);
    const double half = 0.5 * grid_.cell_size;
    const glm::ivec3 d = grid_.dims;
    for (int z = 0; z < d.z; ++z) {
      for (int y = 0; y < d.y; ++y) {
        for (int x = 0; x < d.x; ++x) {
          const std::size_t c = grid_.index(x, y, z);
          bool surface = cell_f_[c].distance() < half;
          const bool in = cell_f_[c].f < 0.0;
          auto differs = [&](int nx, int ny, int nz) {
            return (cell_f_[grid_.index(nx, ny, nz)].f < 0.0) != in;
          };
          surface = surface || (x > 0 && differs(x - 1, y, z)) ||
                    (x + 1 < d.x && differs(x + 1, y, z)) || (y > 0 && differs(x, y - 1, z)) ||
                    (y + 1 < d.y && differs(x, y + 1, z)) || (z > 0 && differs(x, y, z - 1)) ||
                    (z + 1 < d.z && differs(x, y, z + 1));
          if (surface) bc.setDirichlet(c, covered_[c] ? 0.0f : 1.0f);
        }
      }
    }
    diffusion::Solution solution;
    COAB_TRY(solver_->solve(bc, solution));
    COAB_TRY(solver_->interpolate(m_.positions, t));
    for (std::size_t i = 0; i < n; ++i) {
      t[i] = std::clamp(t[i], 0.0, 1.0);
      // Unclaimed: outside G, and the influence sphere does not reach G's surface.
      if (point_f_[i].f > 0.0 && point_f_[i].distance() > radius_[i]) t[i] = 1.0;
    }
  }
  at.resize(n);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    at[i] = m_.weights[i] * t[i];
    sum += at[i];
  }
  all_zero = !(sum > 0.0);
  if (!all_zero) {
    for (double& v : at)
      v /= sum;
  }
  return Status::Ok();
}

double Builder::matchedFraction(const std::vector<FieldSample>& point_f) const {
  double matched = 0.0;
  for (std::size_t i = 0; i < m_.size(); ++i) {
    if (point_f[i].f != kInf && point_f[i].distance() <= o_.match_radius * radius_[i]) {
      matched += m_.weights[i];
    }
  }
  return matched;
}

// Cells outside G reachable from the grid border through cells outside G (flood fill), that
// touch a cell inside G across a face: the exterior surface an outside observer sees.
std::vector<std::uint8_t> Builder::exteriorSurface(const std::vector<FieldSample>& cell_f) const {
  const glm::ivec3 d = grid_.dims;
  const std::size_t cells = grid_.cellCount();
  std::vector<std::uint8_t> exterior(cells, 0);
  std::vector<std::uint32_t> stack;
  auto push = [&](int x, int y, int z) {
    const std::size_t c = grid_.index(x, y, z);
    if (!exterior[c] && !(cell_f[c].f < 0.0)) {
      exterior[c] = 1;
      stack.push_back(static_cast<std::uint32_t>(c));
    }
  };
  for (int z = 0; z < d.z; ++z) {
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x) {
        if (x == 0 || y == 0 || z == 0 || x == d.x - 1 || y == d.y - 1 || z == d.z - 1)
          push(x, y, z);
      }
    }
  }
  while (!stack.empty()) {
    const std::uint32_t c = stack.back();
    stack.pop_back();
    const int x = static_cast<int>(c % d.x), y = static_cast<int>((c / d.x) % d.y),
              z = static_cast<int>(c / (static_cast<std::size_t>(d.x) * d.y));
    if (x > 0) push(x - 1, y, z);
    if (x + 1 < d.x) push(x + 1, y, z);
    if (y > 0) push(x, y - 1, z);
    if (y + 1 < d.y) push(x, y + 1, z);
    if (z > 0) push(x, y, z - 1);
    if (z + 1 < d.z) push(x, y, z + 1);
  }
  std::vector<std::uint8_t> surface(cells, 0);
  for (int z = 0; z < d.z; ++z) {
    for (int y = 0; y < d.y; ++y) {
      for (int x = 0; x < d.x; ++x) {
        const std::size_t c = grid_.index(x, y, z);
        if (!exterior[c]) continue;
        auto in = [&](int nx, int ny, int nz) { return cell_f[grid_.index(nx, ny, nz)].f < 0.0; };
        surface[c] = (x > 0 && in(x - 1, y, z)) || (x + 1 < d.x && in(x + 1, y, z)) ||
                     (y > 0 && in(x, y - 1, z)) || (y + 1 < d.y && in(x, y + 1, z)) ||
                     (z > 0 && in(x, y, z - 1)) || (z + 1 < d.z && in(x, y, z + 1));
      }
    }
  }
  return surface;
}

// Step 5's filter: the candidate's centre or one of 16 surface samples lies in a grid cell whose
// centre is inside G or within one cell of it (F_G / L_G < h), so that a part meeting G's surface
// (a leg under a seat) counts as intersecting it.
bool Builder::intersectsG(const implicit::Primitive& p) const {
  const double touch = grid_.cell_size;
  auto inside = [&](const glm::dvec3& x) {
    const glm::ivec3 c = glm::clamp(glm::ivec3(glm::floor((x - grid_.origin) / grid_.cell_size)),
                                    glm::ivec3(0), grid_.dims - 1);
    const FieldSample& v = cell_f_[grid_.index(c.x, c.y, c.z)];
    return v.f < 0.0 || v.distance() < touch;
  };
  if (inside(p.frame.origin)) return true;
  for (const implicit::SurfaceSample& s : implicit::surfaceSamples(p, 16)) {
    if (inside(s.position)) return true;
  }
  return false;
}

// A subvolume is its own mirror image when F_s agrees with its reflection within 1% of the
// diagonal (|F_s(M y) - F_s(y)| / L_s <= 0.01) at 64 surface samples y of its primitive and at
// 125 points of a lattice over its clip box.
bool Builder::isSelfSymmetric(const implicit::Subvolume& s, const CompiledSubvolume& cs) const {
  std::vector<glm::dvec3> probes;
  for (const implicit::SurfaceSample& q : implicit::surfaceSamples(s.primitive, 64)) {
    probes.push_back(q.position);
  }
  for (int i = 0; i < 125; ++i) {
    const glm::dvec3 u(i % 5, (i / 5) % 5, i / 25);
    probes.push_back(cs.frame.toWorld(cs.clip.center + cs.clip.half * (u / 2.0 - 1.0)));
  }
  for (const glm::dvec3& y : probes) {
    const double a = implicit::evaluateSubvolume(cs, y, nullptr);
    const double b = implicit::evaluateSubvolume(cs, plane_.reflect(y), nullptr);
    if (std::abs(a - b) / cs.lipschitz > 0.01) return false;
  }
  return true;
}

// The volume of the beautified subvolume {F_s < 0}: the fraction of the midpoints of a 24^3
// lattice over its clip box (which holds it) with F_s < 0, times the box's volume.
double subvolumeVolume(const CompiledSubvolume& cs) {
  constexpr int n = 24;
  int inside = 0;
  for (int i = 0; i < n * n * n; ++i) {
    const glm::dvec3 u(i % n, (i / n) % n, i / (n * n));
    const glm::dvec3 local = cs.clip.center + cs.clip.half * (2.0 * (u + 0.5) / double(n) - 1.0);
    if (implicit::evaluateSubvolume(cs, cs.frame.toWorld(local), nullptr) < 0.0) ++inside;
  }
  const glm::dvec3 size = 2.0 * cs.clip.half;
  return size.x * size.y * size.z * inside / double(n * n * n);
}

double Builder::normalizedVolume(double volume) const {
  return std::clamp(volume / box_volume_, 1e-9, 1.0);
}

Result<Fidelity> Builder::fidelityOf(std::span<const Element> elements) const {
  Result<implicit::AbstractionGeometry> g = implicit::AbstractionGeometry::build(elements);
  if (!g.ok()) return g.error();
  Result<PointSet> s = sampleGeometrySurface(*g, o_.fidelity_resolution, o_.fidelity_samples,
                                             o_.seed + 2, o_.threads);
  if (!s.ok()) return s.error();
  return measureFidelity(s->positions, reference_.positions);
}

// The spectrum's levels hold exactly elements_, in order, so the level's geometry is theirs.
Status Builder::measureLevel(LevelReport& level) {
  if (o_.fidelity_samples <= 0) return Status::Ok();
  Fidelity f = checked_;
  if (checked_elements_ != elements_.size()) {
    Result<Fidelity> r = fidelityOf(elements_);
    if (!r.ok()) {
      if (r.error().code == ErrorCode::kEmpty) return Status::Ok();  // no surface: stays -1
      return r.error();
    }
    f = *r;
  }
  level.chamfer = f.chamfer;
  level.hausdorff95 = f.hausdorff95;
  if (best_chamfer_ < 0.0 || f.chamfer < best_chamfer_) best_chamfer_ = f.chamfer;
  return Status::Ok();
}

// The cycle guard's measure (spectrum_builder.h, step 8): the cells whose inside / outside state
// the last element changed, and of those the ones G with the new element has back as before it.
bool Builder::undoesLast(const std::vector<FieldSample>& cell_new) const {
  if (inside_before_last_.empty() || o_.cycle_undo_fraction >= 1.0) return false;
  std::size_t last_changed = 0, restored = 0;
  for (std::size_t c = 0; c < cell_new.size(); ++c) {
    const std::uint8_t before = inside_before_last_[c];
    if ((cell_f_[c].f < 0.0 ? 1 : 0) == before) continue;
    ++last_changed;
    restored += (cell_new[c].f < 0.0 ? 1 : 0) == before ? 1 : 0;
  }
  return last_changed > 0 &&
         static_cast<double>(restored) > o_.cycle_undo_fraction * static_cast<double>(last_changed);
}

// Step 9: apply, claim and visit. A point takes the new subvolume as parent only when that
// shrinks its sphere: a parent is never larger than the one it replaces.
void Builder::apply(const Element& element, const FoldElement& fold,
                    std::vector<FieldSample>&& cell_new, std::vector<FieldSample>&& point_new,
                    bool undo) {
  const double parent_radius = o_.gamma * boxDiagonal(element.subvolume.primitive);
  for (std::size_t i = 0; i < m_.size(); ++i) {
    double d;
    bool in;
    fold.contact(m_.positions[i], d, in);
    if (d <= radius_[i] || in) visited_[i] = 1;
    if (d <= radius_[i]) radius_[i] = std::min(radius_[i], parent_radius);
  }
  if (o_.guards && o_.cycle_undo_fraction < 1.0) {  // the cycle guard's memory of G before
    inside_before_last_.resize(cell_f_.size());
    for (std::size_t c = 0; c < cell_f_.size(); ++c)
      inside_before_last_[c] = cell_f_[c].f < 0.0 ? 1 : 0;
  }
  last_was_undo_ = undo;
  cell_f_ = std::move(cell_new);
  point_f_ = std::move(point_new);
  elements_.push_back(element);
}

void Builder::foldAll(const FoldElement& fold, std::vector<FieldSample>& cell_new,
                      std::vector<FieldSample>& point_new) const {
  cell_new.resize(cell_f_.size());
  point_new.resize(m_.size());
  parallelFor(cell_f_.size(), threads_, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      cell_new[i] = fold.fold(cell_f_[i], centers_[i]);
  });
  parallelFor(m_.size(), threads_, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      point_new[i] = fold.fold(point_f_[i], m_.positions[i]);
  });
}

Result<LevelState> Builder::replay(const implicit::Spectrum& spectrum, int levels) {
  SpectrumReport report;
  COAB_TRY(prepare(report));
  // The file stores the frame as float32: equal within float rounding (relative 6e-8 of each
  // number; 1e-6 of the largest leaves a margin).
  const double tolerance =
      1e-6 * std::max(transform_.scale, std::max(glm::length(transform_.offset), 1e-30));
  if (std::abs(spectrum.transform.scale - transform_.scale) > tolerance ||
      glm::length(spectrum.transform.offset - transform_.offset) > tolerance) {
    return makeError(
        ErrorCode::kInvalidArgument,
        "replaySpectrum: the spectrum was not built from this mesh (its frame differs)");
  }
  for (int l = 0; l < levels; ++l) {
    for (const Element& element : spectrum.levels[static_cast<std::size_t>(l)].elements) {
      Result<FoldElement> fold = FoldElement::make(element);
      if (!fold.ok()) return fold.error();
      std::vector<FieldSample> cell_new, point_new;
      foldAll(*fold, cell_new, point_new);
      // The cycle flag only steers later guards, which a replay does not run.
      apply(element, *fold, std::move(cell_new), std::move(point_new), false);
    }
  }
  LevelState state;
  bool all_zero = false;
  COAB_TRY(computeWeights(state.impact, all_zero));
  state.positions = m_.positions;
  state.normals = m_.normals;
  state.radius = radius_;
  state.transform = transform_;
  return state;
}

Result<bool> Builder::iterate(bool level_one, LevelReport& level, std::string& stop) {
  std::vector<double> at;
  bool all_zero = false;
  COAB_TRY(computeWeights(at, all_zero));
  if (all_zero) {
    stop = "every point is explained (sum of A_i T_i is 0)";
    return false;
  }
  Result<AliasTable> table = AliasTable::build(at);
  if (!table.ok()) return table.error();
  Result<std::vector<Candidate>> pool =
      generatePool(m_.positions, m_.normals, *table, o_.pool, rng_);
  if (!pool.ok()) return pool.error();
  std::vector<Candidate> candidates;
  if (level_one || elements_.empty()) {
    candidates = std::move(*pool);
  } else {
    std::vector<std::uint8_t> keep(pool->size(), 0);
    parallelFor(pool->size(), threads_, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i)
        keep[i] = intersectsG((*pool)[i].primitive) ? 1 : 0;
    });
    for (std::size_t i = 0; i < pool->size(); ++i) {
      if (keep[i]) candidates.push_back((*pool)[i]);
    }
  }
  if (candidates.empty()) {
    stop = "no candidate intersects the abstraction";
    return false;
  }

  // Step 6: score the pool. The loop below takes candidates best first and rarely goes past a
  // few hundred ranks: scoreBest scores exactly every candidate that can rank among the first
  // `exact_ranks` (the CPU scorer bounds the others; the GPU scores all), and a loop that goes
  // past the exactly ordered prefix asks for eight times as many (at most the whole pool). The
  // ranks it visits, and so the spectrum, are bit for bit those of scoring every candidate.
  ScoringPoints sp;
  sp.positions = m_.positions;
  sp.radius = radius_;
  sp.impact = at;
  COAB_TRY(scorer_->setPoints(sp));
  bool points_on_fallback = false;
  std::vector<implicit::Primitive> prims(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i)
    prims[i] = candidates[i].primitive;
  std::vector<CandidateScore> scores(candidates.size());
  std::size_t exact_ranks = 16 * static_cast<std::size_t>(o_.max_guard_tries);
  std::size_t exact_prefix = candidates.size();
  if (Status scored = scorer_->scoreBest(prims, scores, exact_ranks, exact_prefix); !scored.ok()) {
    // The GPU refuses a pool beyond its limits (kLimitExceeded: bindings, loop budget) or a
    // feature (kUnsupported): the CPU specification scores it instead.
    const ErrorCode code = scored.error().code;
    if (o_.backend != Backend::kGpu ||
        (code != ErrorCode::kLimitExceeded && code != ErrorCode::kUnsupported)) {
      return scored.error();
    }
    if (!cpu_fallback_) {
      ScoringOptions so = o_.scoring;
      so.threads = o_.threads;
      Result<std::unique_ptr<CandidateScorer>> cpu = createCpuScorer(so);
      if (!cpu.ok()) return cpu.error();
      cpu_fallback_ = std::move(*cpu);
    }
    if (!points_on_fallback) COAB_TRY(cpu_fallback_->setPoints(sp));
    points_on_fallback = true;
    COAB_TRY(cpu_fallback_->score(prims, scores));
    exact_prefix = candidates.size();
    ++fallbacks_;
  }
  std::vector<std::uint32_t> order(candidates.size());
  auto sortByScore = [&] {
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return scores[a].score > scores[b].score;
    });
  };
  sortByScore();
  level.candidates = static_cast<int>(candidates.size());
  const double best = scores[order[0]].score;
  if (!(best > 0.0)) {
    stop = "no candidate has a positive score";
    return false;
  }
  if (first_score_ > 0.0 && best < o_.min_relative_score * first_score_) {
    stop = "best score under " + std::to_string(o_.min_relative_score) + " of level 1's";
    return false;
  }

  const double matched_before = elements_.empty() ? 0.0 : matchedFraction(point_f_);
  const std::vector<std::uint8_t> shell_before =
      elements_.empty() || !o_.guards ? std::vector<std::uint8_t>{} : exteriorSurface(cell_f_);
  std::size_t shell_count = 0;
  for (std::uint8_t v : shell_before)
    shell_count += v;

  // Candidates are tried best first. One that resembles an already rejected one (centre within
  // 5% of the diagonal, volume within 25%) would fail the same way and is skipped without a try:
  // the top of a pool is often many near-copies of one shape.
  std::vector<std::pair<glm::dvec3, double>> rejected;
  auto resemblesRejected = [&](const implicit::Primitive& p) {
    const double v = implicit::volume(p);
    for (const auto& [centre, volume] : rejected) {
      if (glm::length(p.frame.origin - centre) < 0.05 && std::abs(v - volume) <= 0.25 * volume) {
        return true;
      }
    }
    return false;
  };
  // G's flat faces, the planes a new face may be merged onto (merging.h).
  const std::vector<SurfacePlane> planes =
      o_.merge ? flatFacePlanes(elements_) : std::vector<SurfacePlane>{};
  int tries = 0;
  // Rejections of this iteration by guard, for the stop reason, and of the level in its report.
  enum Guard { kHidden, kMonotonicity, kExplainedShell, kCycle, kFidelity };
  int rejected_by[5] = {};
  auto reject = [&](Guard guard) {
    ++rejected_by[guard];
    ++level.guard_rejections;
    if (guard == kFidelity) ++level.fidelity_rejections;
    if (guard == kCycle) ++level.cycle_rejections;
  };
  for (std::size_t rank = 0; rank < order.size() && tries < o_.max_guard_tries; ++rank) {
    while (rank >= exact_prefix) {  // past the exactly ordered ranks: 8 times as many
      exact_ranks *= 8;
      COAB_TRY(scorer_->scoreBest(prims, scores, exact_ranks, exact_prefix));
      sortByScore();  // the first `rank` ranks stay as they were
    }
    const std::uint32_t ci = order[rank];
    if (!(scores[ci].score > 0.0)) break;
    if (resemblesRejected(candidates[ci].primitive)) continue;
    ++tries;
    rejected.emplace_back(candidates[ci].primitive.frame.origin,
                          implicit::volume(candidates[ci].primitive));  // until it is accepted
    const implicit::Primitive& prim = candidates[ci].primitive;
    if (normalizedVolume(implicit::volume(prim)) < o_.min_volume) {
      stop = "subvolume volume under " + std::to_string(o_.min_volume);
      return false;
    }

    // Step 7: beautify, merging faces onto G's planes where the points allow (merging.h).
    Element element;
    int merged = 0;
    if (o_.beautify_faces) {
      BeautifyReport br;
      Result<implicit::Subvolume> s =
          beautify(prim, m_.positions, radius_, rng_, o_.beautify, &br, planes);
      if (!s.ok()) return s.error();
      element.subvolume = *s;
      merged = br.merged;
    } else {
      element.subvolume = implicit::Subvolume::fromPrimitive(prim);
    }
    implicit::quantizeToFloat32(element);
    Result<FoldElement> fold = FoldElement::make(element);
    if (!fold.ok()) continue;  // rounding broke the frame: take the next candidate

    // Step 8: the sign, by S_u against S_d (alpha against the beautified subvolume).
    std::vector<FieldSample> fs(m_.size());
    parallelFor(m_.size(), threads_, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        fs[i] = subvolumeSample(fold->subvolume(), m_.positions[i]);
      }
    });
    if (!elements_.empty()) {
      double su = 0.0, sd = 0.0;
      for (std::size_t i = 0; i < m_.size(); ++i) {
        const double d = fs[i].distance();
        if (d > radius_[i]) continue;
        const double a = at[i] * (std::exp(-(d / radius_[i]) * (d / radius_[i])) - kExpMinusOne);
        (point_f_[i].f < 0.0 ? sd : su) += a;
      }
      element.sign = su >= sd ? Sign::kPositive : Sign::kNegative;
    }
    if (has_plane_ && !isSelfSymmetric(element.subvolume, fold->subvolume())) {
      element.mirrored = true;
      element.mirror = plane_;
      implicit::quantizeToFloat32(element);
    }
    // Blend where the points the two surfaces claim continue smoothly across the junction
    // (blending.h); the guards below see the blended geometry.
    if (o_.blend.enabled && !elements_.empty()) {
      Result<BlendChoice> b =
          chooseBlendRadius(m_.positions, radius_, point_f_, element, o_.blend, fs);
      if (!b.ok()) continue;  // the element does not compile: take the next candidate
      element.blend_radius = b->radius;
      implicit::quantizeToFloat32(element);
    }
    fold = FoldElement::make(element);
    if (!fold.ok() || !implicit::validateElement(element).ok()) continue;
    const double volume = normalizedVolume(subvolumeVolume(fold->subvolume()));

    // The geometry with the element, at the cells and the points.
    std::vector<FieldSample> cell_new, point_new;
    foldAll(*fold, cell_new, point_new);

    bool undo = false;  // changes back what the last element changed (the cycle guard)
    if (o_.guards && !elements_.empty()) {
      const std::vector<std::uint8_t> shell_after = exteriorSurface(cell_new);
      std::size_t changed = 0;
      for (std::size_t c = 0; c < shell_after.size(); ++c)
        changed += shell_after[c] != shell_before[c];
      if (static_cast<double>(changed) < o_.hidden_fraction * static_cast<double>(shell_count)) {
        reject(kHidden);
        continue;  // hidden: changes nothing an outside observer sees
      }
      if (matchedFraction(point_new) < matched_before) {
        reject(kMonotonicity);
        continue;  // lowers the matched fraction of M
      }
      if (o_.min_new_shell_matched > 0.0) {
        std::size_t fresh = 0, fresh_matched = 0;
        for (std::size_t c = 0; c < shell_after.size(); ++c) {
          if (shell_after[c] && !shell_before[c]) {
            ++fresh;
            fresh_matched += covered_[c];
          }
        }
        if (fresh > 0 && static_cast<double>(fresh_matched) <
                             o_.min_new_shell_matched * static_cast<double>(fresh)) {
          reject(kExplainedShell);
          continue;  // the exterior surface it creates is mostly where the model is not
        }
      }
      undo = undoesLast(cell_new);
      if (undo && last_was_undo_) {
        reject(kCycle);
        continue;  // the last element undid the one before it, and this one would redo it
      }
      if (o_.max_fidelity_loss > 0.0 && best_chamfer_ > 0.0) {
        std::vector<Element> with = elements_;
        with.push_back(element);
        Result<Fidelity> f = fidelityOf(with);
        if (!f.ok() && f.error().code != ErrorCode::kEmpty) return f.error();
        if (!f.ok() || f->chamfer > (1.0 + o_.max_fidelity_loss) * best_chamfer_) {
          reject(kFidelity);
          continue;  // moves the abstraction away from the model
        }
        checked_elements_ = with.size();
        checked_ = *f;
      }
    }

    apply(element, *fold, std::move(cell_new), std::move(point_new), undo);
    if (first_score_ <= 0.0) first_score_ = scores[ci].score;

    level.subvolumes += 1;
    level.sign = element.sign;
    level.mirrored = element.mirrored;
    level.volume += (element.mirrored ? 2.0 : 1.0) * volume;
    level.entropy += (element.mirrored ? 2.0 : 1.0) * -std::log(volume);
    level.score = scores[ci].score;
    level.construction = std::string(constructionName(candidates[ci].construction));
    level.blend_radius = element.blend_radius;
    if (element.blend_radius > 0.0) ++blended_;
    level.merged_faces += merged;
    ++wins_[static_cast<int>(candidates[ci].construction)];
    return true;
  }
  stop = "no candidate passed the guards (" + std::to_string(tries) + " tried: hidden " +
         std::to_string(rejected_by[kHidden]) + ", monotonicity " +
         std::to_string(rejected_by[kMonotonicity]) + ", explained shell " +
         std::to_string(rejected_by[kExplainedShell]) + ", cycle " +
         std::to_string(rejected_by[kCycle]) + ", fidelity " +
         std::to_string(rejected_by[kFidelity]) + ")";
  return false;
}

Result<implicit::Spectrum> Builder::run(SpectrumReport& report, const SpectrumProgress& progress) {
  const Clock::time_point t0 = Clock::now();
  COAB_TRY(prepare(report));
  implicit::Spectrum spectrum;
  spectrum.transform = transform_;
  spectrum.bbox = bbox_;

  double entropy = 0.0;
  std::string stop;
  bool go_on = true;
  for (int level = 1; go_on && level <= o_.max_levels; ++level) {
    const Clock::time_point tl = Clock::now();
    LevelReport lr;
    const std::size_t first_element = elements_.size();
    int iteration = 0;
    for (;;) {
      Result<bool> r = iterate(level == 1, lr, stop);
      if (!r.ok()) return r.error();
      ++iteration;
      if (!*r) {
        go_on = false;
        break;
      }
      if (progress) progress(level, iteration, report);
      if (level > 1) break;
      double visited = 0.0;
      for (std::size_t i = 0; i < m_.size(); ++i)
        visited += visited_[i] ? m_.weights[i] : 0.0;
      if (visited >= o_.visited_fraction || iteration >= o_.max_level_one_subvolumes) break;
    }
    if (elements_.size() == first_element) break;  // nothing added: the spectrum ended
    implicit::Level out;
    out.elements.assign(elements_.begin() + static_cast<std::ptrdiff_t>(first_element),
                        elements_.end());
    spectrum.levels.push_back(std::move(out));
    entropy += lr.entropy;
    lr.entropy = entropy;
    lr.matched_fraction = matchedFraction(point_f_);
    double visited = 0.0;
    for (std::size_t i = 0; i < m_.size(); ++i)
      visited += visited_[i] ? m_.weights[i] : 0.0;
    lr.visited_fraction = visited;
    COAB_TRY(measureLevel(lr));
    lr.seconds = secondsSince(tl);
    report.levels.push_back(lr);
    if (progress) progress(level, -1, report);
    if (go_on && level >= o_.matched_stop_min_level &&
        lr.matched_fraction >= o_.matched_fraction_stop) {
      stop = "matched fraction reached " + std::to_string(o_.matched_fraction_stop);
      go_on = false;
    }
    if (go_on && level == o_.max_levels) stop = "maximum number of levels";
  }
  report.stop_reason = stop;
  for (int k = 0; k < kConstructionCount; ++k)
    report.construction_wins[k] = wins_[k];
  report.cpu_fallbacks = fallbacks_;
  report.blended_elements = blended_;
  report.merged_faces = 0;
  for (const LevelReport& l : report.levels)
    report.merged_faces += l.merged_faces;
  report.seconds = secondsSince(t0);
  if (spectrum.levels.empty()) {
    return makeError(ErrorCode::kEmpty, "spectrum: no level could be built (" + stop + ")");
  }
  return spectrum;
}

}  // namespace

Status validateSpectrumOptions(const SpectrumOptions& o) {
  auto bad = [](const std::string& what) {
    return Status(makeError(ErrorCode::kInvalidArgument, "spectrum options: " + what));
  };
  if (!(o.gamma > 0.0 && o.gamma <= 1.0)) return bad("gamma must be in (0, 1]");
  if (o.grid < 8 || o.grid > diffusion::kMaxCellsPerAxis) return bad("grid must be in [8, 256]");
  if (o.surface_points < 100 || o.surface_points > 1000000) {
    return bad("surface points must be in [100, 1000000]");
  }
  COAB_TRY(validatePoolOptions(o.pool));
  COAB_TRY(validateScoringOptions(o.scoring));
  COAB_TRY(validateBeautifyOptions(o.beautify));
  COAB_TRY(validateBlendOptions(o.blend));
  if (o.max_guard_tries < 1 || o.max_guard_tries > 1000)
    return bad("guard tries must be in [1, 1000]");
  if (!(o.visited_fraction > 0.0 && o.visited_fraction <= 1.0)) {
    return bad("visited fraction must be in (0, 1]");
  }
  if (o.max_level_one_subvolumes < 1 || o.max_level_one_subvolumes > 4096) {
    return bad("level-one subvolumes must be in [1, 4096]");
  }
  if (!(o.matched_fraction_stop > 0.0 && o.matched_fraction_stop <= 1.0)) {
    return bad("matched fraction stop must be in (0, 1]");
  }
  if (o.matched_stop_min_level < 1 ||
      o.matched_stop_min_level > static_cast<int>(implicit::kMaxLevels)) {
    return bad("matched stop minimum level must be in [1, 4096]");
  }
  if (!(o.match_radius > 0.0 && o.match_radius <= 1.0)) {
    return bad("match radius must be in (0, 1]");
  }
  if (!(o.max_fidelity_loss >= 0.0 && o.max_fidelity_loss <= 100.0)) {
    return bad("maximum fidelity loss must be in [0, 100]");
  }
  if (!(o.min_relative_score >= 0.0 && o.min_relative_score < 1.0)) {
    return bad("minimum relative score must be in [0, 1)");
  }
  if (!(o.min_volume >= 0.0 && o.min_volume < 1.0)) return bad("minimum volume must be in [0, 1)");
  if (o.max_levels < 1 || o.max_levels > static_cast<int>(implicit::kMaxLevels)) {
    return bad("maximum levels must be in [1, 4096]");
  }
  if (!(o.cycle_undo_fraction > 0.0 && o.cycle_undo_fraction <= 1.0)) {
    return bad("cycle undo fraction must be in (0, 1]");
  }
  if (!(o.min_new_shell_matched >= 0.0 && o.min_new_shell_matched <= 1.0)) {
    return bad("minimum matched fraction of the new shell must be in [0, 1]");
  }
  if (!(o.hidden_fraction >= 0.0 && o.hidden_fraction < 1.0)) {
    return bad("hidden fraction must be in [0, 1)");
  }
  if (o.fidelity_samples < 0 || o.fidelity_samples > 1000000) {
    return bad("fidelity samples must be in [0, 1000000]");
  }
  if (o.fidelity_resolution < implicit::kMinResolution || o.fidelity_resolution > 512) {
    return bad("fidelity resolution must be in [4, 512]");
  }
  if (o.threads < 0 || o.threads > 256) return bad("threads must be in [0, 256]");
  return Status::Ok();
}

Result<LevelState> replaySpectrum(const mesh::TriangleMesh& mesh, const SpectrumOptions& options,
                                  const implicit::Spectrum& spectrum, int levels) {
  COAB_TRY(validateSpectrumOptions(options));
  if (mesh.triangles.empty())
    return makeError(ErrorCode::kEmpty, "replaySpectrum: the mesh has no triangle");
  if (levels < 0 || levels > spectrum.levelCount()) {
    return makeError(ErrorCode::kInvalidArgument, "replaySpectrum: levels must be in [0, " +
                                                      std::to_string(spectrum.levelCount()) + "]");
  }
  SpectrumOptions cpu = options;
  cpu.backend = Backend::kCpu;
  cpu.fidelity_samples = 0;  // the replay measures no level: no reference samples to draw
  Builder replayer(mesh, cpu, nullptr);
  return replayer.replay(spectrum, levels);
}

Result<implicit::Spectrum> buildSpectrum(const mesh::TriangleMesh& mesh,
                                         const SpectrumOptions& options, SpectrumReport* report,
                                         const SpectrumProgress& progress,
                                         const gpu::Context* context) {
  COAB_TRY(validateSpectrumOptions(options));
  if (mesh.triangles.empty())
    return makeError(ErrorCode::kEmpty, "spectrum: the mesh has no triangle");
  SpectrumReport local;
  SpectrumReport& r = report ? *report : local;
  r = SpectrumReport{};
  Builder builder(mesh, options, context);
  return builder.run(r, progress);
}

}  // namespace coab::abstraction
