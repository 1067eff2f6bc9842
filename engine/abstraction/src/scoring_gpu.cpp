// Host driver of the candidate scoring kernel compute_shaders/scoring.comp (paper section 3.3.1,
// eq. 2 and 3; DESIGN.md section 5, step 6). setPoints builds the CPU specification's indexes
// (scoring_index.h: point bins and the coverage grid), converts them to float32 in the shared
// layout coab_shaders/scoring.h and uploads them once per level. score() generates each
// candidate's coverage samples on the CPU (the same implicit::surfaceSamples set as the CPU path,
// in parallel), uploads them with the candidates in batches, and dispatches one workgroup per
// candidate, in as many dispatches as the device's group-count limit needs.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <new>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec4.hpp>

#include "coab/abstraction/scoring.h"
#include "coab/core/float_cast.h"
#include "coab/gpu/runtime.h"
#include "coab_shaders/scoring.h"
#include "scoring_index.h"

namespace coab::abstraction {

namespace {

namespace sh = coab::shaders;
using detail::CoverageGrid;
using detail::PointBins;
using implicit::Primitive;
using implicit::PrimitiveType;

// Cells of the GPU coverage grid (8 bytes each on the device).
constexpr std::size_t kGpuCoverageCells = std::size_t{1} << 21;
constexpr std::uint32_t kDefaultBatch = 16384;
// Loop iterations one invocation may run in total (lavapipe stops at 65,535), with room for the
// reduction and the loop overheads.
constexpr std::uint64_t kIterationBudget = 65000;

Error outOfMemory(const char* what) {
  return makeError(ErrorCode::kLimitExceeded,
                   std::string("GPU scoring: out of host memory ") + what);
}

std::uint64_t ceilDiv(std::uint64_t a, std::uint64_t b) {
  return (a + b - 1) / b;
}

sh::ScoringCandidate packCandidate(const Primitive& p, double points_abs) {
  const detail::PreparedPrimitive q = detail::prepare(p);
  sh::ScoringCandidate c{};
  // Float32 rounding of the coordinates (2^-24 relative) moves the computed distances by a few
  // 1e-7 of the coordinates' size: the culling tests allow 64 times that.
  const implicit::LocalBox box = implicit::localBounds(p);
  const double scale = 1.0 + detail::maxAbs(q.origin) + glm::length(box.half) + points_abs;
  const double slack = 4e-6 * scale;
  c.origin = toFloat4(q.origin, slack);
  c.axis_x = toFloat4(q.ax, 0.0);
  c.axis_y = toFloat4(q.ay, 0.0);
  c.axis_z = toFloat4(q.az, 0.0);
  switch (p.type) {
    case PrimitiveType::kBox:
      c.type = sh::kScoringTypeBox;
      c.params0 = toFloat4(q.half, 0.0);
      break;
    case PrimitiveType::kTriangularPrism:
      c.type = sh::kScoringTypePrism;
      c.params0 = {toFloat(q.q[0].x), toFloat(q.q[0].y), toFloat(q.q[1].x), toFloat(q.q[1].y)};
      c.params1 = {toFloat(q.q[2].x), toFloat(q.q[2].y), toFloat(q.hz), 0.0f};
      break;
    case PrimitiveType::kCylinder:
      c.type = sh::kScoringTypeCylinder;
      c.params0 = {toFloat(q.r0), toFloat(q.r0), toFloat(q.hz), 0.0f};
      break;
    case PrimitiveType::kTruncatedCone:
      c.type = sh::kScoringTypeCone;
      c.params0 = {toFloat(q.r0), toFloat(q.r1), toFloat(q.hz), 0.0f};
      break;
  }
  // The reciprocals are recomputed from the float32 lengths the kernel sees.
  auto inv = [](glm::vec2 a, glm::vec2 b) {
    const glm::vec2 e = b - a;
    const float len2 = e.x * e.x + e.y * e.y;
    return len2 > 0.0f ? 1.0f / len2 : 0.0f;
  };
  if (p.type == PrimitiveType::kTriangularPrism) {
    const glm::vec2 q0(c.params0.x, c.params0.y), q1(c.params0.z, c.params0.w),
        q2(c.params1.x, c.params1.y);
    c.inv_len2 = {inv(q0, q1), inv(q1, q2), inv(q2, q0), 0.0f};
  } else if (p.type != PrimitiveType::kBox) {
    const float r0 = c.params0.x, r1 = c.params0.y, hz = c.params0.z;
    c.inv_len2 = {inv({0.0f, -hz}, {r0, -hz}), inv({r0, -hz}, {r1, hz}), inv({r1, hz}, {0.0f, hz}),
                  0.0f};
  }
  c.lo = toFloat4(q.lo, 0.0);
  c.hi = toFloat4(q.hi, 0.0);
  return c;
}

class GpuScorer final : public CandidateScorer {
 public:
  GpuScorer(gpu::Context context, gpu::ComputePipeline pipeline, const ScoringOptions& options,
            const GpuScorerLimits& limits)
      : context_(std::move(context)), pipeline_(std::move(pipeline)), options_(options) {
    const std::uint32_t device_groups =
        std::min<std::uint32_t>(context_.limits().max_compute_work_group_count[0], 65535u);
    max_groups_ = limits.max_groups_per_dispatch == 0
                      ? device_groups
                      : std::min(device_groups, limits.max_groups_per_dispatch);
    batch_ = limits.max_candidates_per_batch == 0 ? kDefaultBatch : limits.max_candidates_per_batch;
    const unsigned hw = std::thread::hardware_concurrency();
    threads_ = options.threads > 0 ? options.threads : std::max(1, static_cast<int>(hw));
  }

  Status setPoints(const ScoringPoints& points) override {
    ready_ = false;
    COAB_TRY(validateScoringPoints(points));
    Result<PointBins> bins = detail::buildPointBins(points);
    if (!bins.ok()) return bins.error();
    Result<CoverageGrid> grid = detail::buildCoverageGrid(points, kGpuCoverageCells);
    if (!grid.ok()) return grid.error();
    try {
      return upload(*bins, *grid);
    } catch (const std::bad_alloc&) {
      return outOfMemory("packing the points");
    }
  }

  Status score(std::span<const Primitive> candidates, std::span<CandidateScore> out) override {
    if (!ready_) {
      return makeError(ErrorCode::kInvalidArgument,
                       "GPU scoring: no points set (call setPoints first)");
    }
    if (candidates.size() != out.size()) {
      return makeError(ErrorCode::kInvalidArgument,
                       "GPU scoring: " + std::to_string(candidates.size()) + " candidates but " +
                           std::to_string(out.size()) + " results");
    }
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      Status s = implicit::validatePrimitive(candidates[i]);
      if (!s.ok()) {
        return makeError(ErrorCode::kInvalidArgument,
                         "GPU scoring: candidate " + std::to_string(i) + ": " + s.error().message);
      }
    }
    try {
      for (std::size_t first = 0; first < candidates.size(); first += batch_) {
        const std::size_t n = std::min<std::size_t>(batch_, candidates.size() - first);
        COAB_TRY(scoreBatch(candidates.subspan(first, n), out.subspan(first, n), first));
      }
    } catch (const std::bad_alloc&) {
      return outOfMemory("packing the candidates");
    }
    return Status::Ok();
  }

  const char* backendName() const override { return "gpu"; }

 private:
  std::uint64_t bindingLimit() const {
    const gpu::DeviceLimits& l = context_.limits();
    return std::min(l.max_storage_buffer_range, l.max_memory_allocation_size);
  }

  template <typename T>
  Result<gpu::Buffer> deviceBuffer(const std::vector<T>& values, const char* what) {
    const std::uint64_t bytes = std::max<std::uint64_t>(sizeof(T), values.size() * sizeof(T));
    if (bytes > bindingLimit()) {
      return makeError(ErrorCode::kLimitExceeded, std::string("GPU scoring: the ") + what +
                                                      " need " + std::to_string(bytes) +
                                                      " bytes, over one storage binding (" +
                                                      std::to_string(bindingLimit()) + ")");
    }
    Result<gpu::Buffer> buffer =
        gpu::Buffer::create(context_, bytes, gpu::MemoryKind::kDeviceLocal);
    if (!buffer.ok()) return buffer.error();
    if (!values.empty()) COAB_TRY(buffer->uploadValues(std::span<const T>(values)));
    return buffer;
  }

  Status upload(const PointBins& bins, const CoverageGrid& grid) {
    std::vector<sh::ScoringChunk> chunks;
    for (std::size_t c = 0; c < bins.cell_count; ++c) {
      for (std::uint32_t j = bins.cell_begin[c]; j < bins.cell_end[c];
           j += sh::kScoringChunkPoints) {
        sh::ScoringChunk ch{};
        ch.center = toFloat4({bins.cell_x[c], bins.cell_y[c], bins.cell_z[c]}, bins.cell_bound[c]);
        ch.first = j;
        ch.count = std::min(sh::kScoringChunkPoints, bins.cell_end[c] - j);
        chunks.push_back(ch);
      }
    }
    std::vector<glm::vec4> pts(bins.point_count);
    std::vector<float> impacts(bins.point_count);
    for (std::size_t j = 0; j < bins.point_count; ++j) {
      pts[j] = toFloat4({bins.x[j], bins.y[j], bins.z[j]}, bins.radius[j]);
      impacts[j] = toFloat(bins.impact[j]);
    }
    const std::size_t cell_count =
        static_cast<std::size_t>(grid.dims.x) * grid.dims.y * static_cast<std::size_t>(grid.dims.z);
    std::vector<std::uint32_t> cells(2 * cell_count);
    for (std::size_t c = 0; c < cell_count; ++c) {
      cells[2 * c] = grid.first[c];
      cells[2 * c + 1] =
          grid.count[c] == CoverageGrid::kFull ? sh::kScoringCellFull : grid.count[c];
    }
    std::vector<glm::vec4> spheres(grid.spheres.size());
    for (std::size_t i = 0; i < grid.spheres.size(); ++i)
      spheres[i] = toFloat4(glm::dvec3(grid.spheres[i]), grid.spheres[i].w);

    alpha_iterations_ = ceilDiv(chunks.size(), sh::kScoringGroupSize) *
                        (1 + std::uint64_t{sh::kScoringChunkPoints});
    max_list_ = grid.max_list;
    if (alpha_iterations_ + 2 * (1 + std::uint64_t{max_list_}) > kIterationBudget) {
      return makeError(ErrorCode::kLimitExceeded,
                       "GPU scoring: " + std::to_string(bins.point_count) + " points in " +
                           std::to_string(chunks.size()) + " chunks (longest sphere list " +
                           std::to_string(max_list_) + ") exceed the kernel's loop budget of " +
                           std::to_string(kIterationBudget) + " iterations per invocation");
    }
    Result<gpu::Buffer> b_chunks = deviceBuffer(chunks, "point chunks");
    if (!b_chunks.ok()) return b_chunks.error();
    Result<gpu::Buffer> b_points = deviceBuffer(pts, "points");
    if (!b_points.ok()) return b_points.error();
    Result<gpu::Buffer> b_impacts = deviceBuffer(impacts, "impacts");
    if (!b_impacts.ok()) return b_impacts.error();
    Result<gpu::Buffer> b_cells = deviceBuffer(cells, "coverage cells");
    if (!b_cells.ok()) return b_cells.error();
    Result<gpu::Buffer> b_lists = deviceBuffer(grid.list, "sphere lists");
    if (!b_lists.ok()) return b_lists.error();
    Result<gpu::Buffer> b_spheres = deviceBuffer(spheres, "spheres");
    if (!b_spheres.ok()) return b_spheres.error();
    chunks_.emplace(std::move(b_chunks).value());
    points_.emplace(std::move(b_points).value());
    impacts_.emplace(std::move(b_impacts).value());
    cells_.emplace(std::move(b_cells).value());
    lists_.emplace(std::move(b_lists).value());
    spheres_.emplace(std::move(b_spheres).value());
    push_ = sh::ScoringPush{};
    push_.grid_origin = toFloat4(grid.origin, grid.cell);
    push_.grid_x = static_cast<std::uint32_t>(grid.dims.x);
    push_.grid_y = static_cast<std::uint32_t>(grid.dims.y);
    push_.grid_z = static_cast<std::uint32_t>(grid.dims.z);
    push_.chunk_count = static_cast<std::uint32_t>(chunks.size());
    push_.area_exponent = static_cast<float>(options_.area_exponent);
    points_abs_ = bins.max_abs;
    ready_ = true;
    return Status::Ok();
  }

  // A host-visible buffer of at least `bytes`, reused while large enough.
  Status ensure(std::optional<gpu::Buffer>& buffer, std::uint64_t bytes, const char* what) {
    bytes = std::max<std::uint64_t>(bytes, 16);
    if (bytes > bindingLimit()) {
      return makeError(ErrorCode::kLimitExceeded,
                       std::string("GPU scoring: the ") + what + " of one batch need " +
                           std::to_string(bytes) + " bytes, over one storage binding (" +
                           std::to_string(bindingLimit()) + ")");
    }
    if (buffer && buffer->size() >= bytes) return Status::Ok();
    buffer.reset();
    Result<gpu::Buffer> b = gpu::Buffer::create(context_, bytes, gpu::MemoryKind::kHostVisible);
    if (!b.ok()) return b.error();
    buffer.emplace(std::move(b).value());
    return Status::Ok();
  }

  Status scoreBatch(std::span<const Primitive> candidates, std::span<CandidateScore> out,
                    std::size_t first_index) {
    const std::size_t n = candidates.size();
    // Samples, generated in parallel: worker w takes a contiguous share of the candidates and
    // its samples are appended in candidate order, so the layout does not depend on timing.
    const int workers = static_cast<int>(std::clamp<std::size_t>(n / 256, 1, threads_));
    std::vector<std::vector<glm::vec4>> parts(static_cast<std::size_t>(workers));
    std::vector<sh::ScoringCandidate> packed(n);
    std::vector<std::uint32_t> counts(n);
    std::atomic<bool> failed{false};
    auto work = [&](int w) {
      try {
        std::vector<glm::dvec4> samples;
        std::vector<double> trig;
        const std::size_t begin = n * static_cast<std::size_t>(w) / workers;
        const std::size_t end = n * static_cast<std::size_t>(w + 1) / workers;
        for (std::size_t i = begin; i < end; ++i) {
          packed[i] = packCandidate(candidates[i], points_abs_);
          implicit::surfaceSamplePositions(candidates[i], options_.coverage_samples, samples, trig);
          counts[i] = static_cast<std::uint32_t>(samples.size());
          for (const glm::dvec4& s : samples)
            parts[static_cast<std::size_t>(w)].push_back(toFloat4(glm::dvec3(s), s.w));
        }
      } catch (const std::bad_alloc&) {
        failed = true;
      }
    };
    {
      std::vector<std::thread> pool;
      int started = 1;
      try {
        for (int w = 1; w < workers; ++w) {
          pool.emplace_back(work, w);
          ++started;
        }
      } catch (const std::system_error&) {
      }
      work(0);
      for (std::thread& t : pool)
        t.join();
      for (int w = started; w < workers; ++w)
        work(w);  // the shares of threads that could not start
    }
    if (failed) return outOfMemory("generating coverage samples");
    std::uint64_t total = 0;
    std::uint32_t max_samples = 0;
    for (std::size_t i = 0; i < n; ++i) {
      packed[i].sample_first = static_cast<std::uint32_t>(total);
      packed[i].sample_count = counts[i];
      total += counts[i];
      max_samples = std::max(max_samples, counts[i]);
    }
    const std::uint64_t iterations =
        alpha_iterations_ +
        ceilDiv(max_samples, sh::kScoringGroupSize) * (1 + std::uint64_t{max_list_});
    if (iterations > kIterationBudget || total > 0xFFFFFFFFull) {
      return makeError(ErrorCode::kLimitExceeded,
                       "GPU scoring: candidates from " + std::to_string(first_index) + " need " +
                           std::to_string(iterations) +
                           " loop iterations per invocation (the kernel's budget is " +
                           std::to_string(kIterationBudget) + ")");
    }
    std::vector<glm::vec4> samples;
    samples.reserve(total);
    for (const auto& part : parts)
      samples.insert(samples.end(), part.begin(), part.end());

    COAB_TRY(ensure(candidates_, n * sizeof(sh::ScoringCandidate), "candidates"));
    COAB_TRY(ensure(samples_, total * sizeof(glm::vec4), "coverage samples"));
    COAB_TRY(ensure(results_, n * sizeof(glm::vec4), "results"));
    COAB_TRY(candidates_->uploadValues(std::span<const sh::ScoringCandidate>(packed)));
    if (!samples.empty()) COAB_TRY(samples_->uploadValues(std::span<const glm::vec4>(samples)));

    Result<gpu::CommandBatch> batch = gpu::CommandBatch::begin(context_);
    if (!batch.ok()) return batch.error();
    for (std::size_t first = 0; first < n; first += max_groups_) {
      const auto groups = static_cast<std::uint32_t>(std::min<std::size_t>(max_groups_, n - first));
      sh::ScoringPush push = push_;
      push.candidate_offset = static_cast<std::uint32_t>(first);
      push.candidate_count = groups;
      if (first > 0) batch->barrier();
      COAB_TRY(batch->dispatch(
          pipeline_,
          {candidates_->view(), samples_->view(), chunks_->view(), points_->view(),
           impacts_->view(), cells_->view(), lists_->view(), spheres_->view(), results_->view()},
          push, {groups, 1, 1}));
    }
    COAB_TRY(batch->submitAndWait());
    std::vector<glm::vec4> results(n);
    COAB_TRY(results_->downloadValues(std::span<glm::vec4>(results)));
    for (std::size_t i = 0; i < n; ++i) {
      CandidateScore& s = out[i];
      s.score = results[i].x;
      s.coverage = results[i].y;
      s.alpha_sum = results[i].z;
      s.score_lo = s.score;
      s.score_hi = s.score;
    }
    return Status::Ok();
  }

  gpu::Context context_;
  gpu::ComputePipeline pipeline_;
  ScoringOptions options_;
  std::uint32_t max_groups_ = 65535;
  std::uint32_t batch_ = kDefaultBatch;
  int threads_ = 1;
  bool ready_ = false;
  // Per level.
  std::optional<gpu::Buffer> chunks_, points_, impacts_, cells_, lists_, spheres_;
  sh::ScoringPush push_{};
  std::uint64_t alpha_iterations_ = 0;
  std::uint32_t max_list_ = 0;
  double points_abs_ = 0.0;
  // Per batch, reused.
  std::optional<gpu::Buffer> candidates_, samples_, results_;
};

}  // namespace

Result<std::unique_ptr<CandidateScorer>> createGpuScorer(const gpu::Context& context,
                                                         const ScoringOptions& options,
                                                         const GpuScorerLimits& limits) {
  COAB_TRY(validateScoringOptions(options));
  try {
    gpu::PipelineDesc desc;
    desc.shader = "scoring";
    desc.storage_buffers = sh::kScoringBindingCount;
    desc.push_constant_bytes = sizeof(sh::ScoringPush);
    COAB_TRY(gpu::checkPipelineSupport(context, desc, sh::kScoringGroupSize, "GPU scoring"));
    Result<gpu::ComputePipeline> pipeline = gpu::ComputePipeline::create(context, desc);
    if (!pipeline.ok()) return pipeline.error();
    return std::unique_ptr<CandidateScorer>(
        new GpuScorer(gpu::Context::fromState(context.sharedState()), std::move(pipeline).value(),
                      options, limits));
  } catch (const std::bad_alloc&) {
    return outOfMemory("creating the scorer");
  }
}

}  // namespace coab::abstraction
