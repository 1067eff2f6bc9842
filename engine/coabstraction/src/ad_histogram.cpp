// Angle-distance histograms (see ad_histogram.h). The pair loop is the hot part: n = 2048 samples
// give n (n - 1) / 2 = 2,096,128 unordered pairs per histogram. Each pair is counted once (i < j)
// and stands for both ordered pairs, which share the bin. Per row i the bin indices of all pairs
// (i, j > i) are computed first, branch-free, over float arrays (structure of arrays), four pairs
// at a time with SSE2, then counted into integer bins. Rows are split into contiguous
// ranges of about equal pair counts, one per thread; every pair's bin is computed by the same
// float operations whatever thread runs it, and integer sums do not depend on their order, so the
// histogram is the same bits for every thread count.
#include "coab/coabstraction/ad_histogram.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <glm/geometric.hpp>

#include "coab/abstraction/point_set.h"
#include "coab/implicit/tessellate.h"

namespace coab::coabstraction {

namespace {

// Coordinates are clamped to this magnitude before they are rounded to float, so that the float
// conversion is always defined; a pair with such a coordinate is far beyond distance 1 anyway.
constexpr double kMaxCoordinate = 1e30;

using Counts = std::array<std::uint64_t, kAdBins>;

// The samples as float arrays.
struct SoaPoints {
  std::vector<float> px, py, pz, nx, ny, nz;
};

float toFloat(double v) {
  return static_cast<float>(std::clamp(v, -kMaxCoordinate, kMaxCoordinate));
}

constexpr float kDistanceScale = static_cast<float>(kAdDistanceBins);
constexpr float kAngleScale = static_cast<float>(kAdAngleBins);
constexpr float kLastDistance = static_cast<float>(kAdDistanceBins - 1);
constexpr float kLastAngle = static_cast<float>(kAdAngleBins - 1);
static_assert(kAdAngleBins == 32, "the SSE path shifts the distance bin by 5");
static_assert(kAdBins <= 32767, "bin indices are packed as signed 16-bit");

// Bin indices (x * kAdAngleBins + y) of the pairs (i, j) for j in [i + 1, n), into out[j - i - 1].
// `a < b ? a : b` (and _mm_min_ps, which is the same operation) maps NaN, from infinite products
// of clamped coordinates, to the last bin and keeps the float-to-int conversion in range. The
// SSE2 path (baseline on x86-64) does four pairs at a time with the same float operations in the
// same order, so its bins are those of the scalar loop; it exists because std::sqrt's errno
// handling keeps the compiler from vectorizing the scalar loop. Which pairs of a row take which
// path depends only on the row, never on the thread count.
void rowBins(const SoaPoints& s, std::size_t i, std::size_t n, std::uint16_t* out) {
  const float* __restrict px = s.px.data();
  const float* __restrict py = s.py.data();
  const float* __restrict pz = s.pz.data();
  const float* __restrict nx = s.nx.data();
  const float* __restrict ny = s.ny.data();
  const float* __restrict nz = s.nz.data();
  const float xi = px[i], yi = py[i], zi = pz[i];
  const float ui = nx[i], vi = ny[i], wi = nz[i];
  const std::size_t first = i + 1;
  std::size_t j = first;
#if defined(__SSE2__)
  {
    const __m128 vx = _mm_set1_ps(xi), vy = _mm_set1_ps(yi), vz = _mm_set1_ps(zi);
    const __m128 vu = _mm_set1_ps(ui), vv = _mm_set1_ps(vi), vw = _mm_set1_ps(wi);
    const __m128 distance_scale = _mm_set1_ps(kDistanceScale);
    const __m128 angle_scale = _mm_set1_ps(kAngleScale);
    const __m128 last_distance = _mm_set1_ps(kLastDistance);
    const __m128 last_angle = _mm_set1_ps(kLastAngle);
    const __m128 sign = _mm_set1_ps(-0.0f);
    for (; j + 4 <= n; j += 4) {
      const __m128 dx = _mm_sub_ps(_mm_loadu_ps(px + j), vx);
      const __m128 dy = _mm_sub_ps(_mm_loadu_ps(py + j), vy);
      const __m128 dz = _mm_sub_ps(_mm_loadu_ps(pz + j), vz);
      const __m128 d2 =
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
      const __m128 d = _mm_min_ps(_mm_mul_ps(_mm_sqrt_ps(d2), distance_scale), last_distance);
      const __m128 dot = _mm_add_ps(
          _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(nx + j), vu), _mm_mul_ps(_mm_loadu_ps(ny + j), vv)),
          _mm_mul_ps(_mm_loadu_ps(nz + j), vw));
      const __m128 a = _mm_min_ps(_mm_mul_ps(_mm_andnot_ps(sign, dot), angle_scale), last_angle);
      const __m128i bin =
          _mm_add_epi32(_mm_slli_epi32(_mm_cvttps_epi32(d), 5), _mm_cvttps_epi32(a));
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out + (j - first)), _mm_packs_epi32(bin, bin));
    }
  }
#endif
  for (; j < n; ++j) {
    const float dx = px[j] - xi;
    const float dy = py[j] - yi;
    const float dz = pz[j] - zi;
    float d = std::sqrt(dx * dx + dy * dy + dz * dz) * kDistanceScale;
    d = d < kLastDistance ? d : kLastDistance;
    float a = std::fabs(nx[j] * ui + ny[j] * vi + nz[j] * wi) * kAngleScale;
    a = a < kLastAngle ? a : kLastAngle;
    const int bin = static_cast<int>(d) * kAdAngleBins + static_cast<int>(a);
    out[j - first] = static_cast<std::uint16_t>(bin);
  }
}

// Counts the pairs of rows [row_begin, row_end) into `counts` (uint32 per bin: a thread counts at
// most n (n - 1) / 2 < 2^31 pairs for n <= 65536). Four interleaved sub-histograms break the
// store-to-load dependency between consecutive pairs that fall in the same bin (neighbouring
// samples lie on the same triangle, so this is common).
void countRows(const SoaPoints& s, std::size_t row_begin, std::size_t row_end, Counts& counts) {
  const std::size_t n = s.px.size();
  std::vector<std::uint32_t> sub(4 * static_cast<std::size_t>(kAdBins), 0);
  std::vector<std::uint16_t> bins(n);
  std::uint32_t* c0 = sub.data();
  std::uint32_t* c1 = c0 + kAdBins;
  std::uint32_t* c2 = c1 + kAdBins;
  std::uint32_t* c3 = c2 + kAdBins;
  for (std::size_t i = row_begin; i < row_end; ++i) {
    rowBins(s, i, n, bins.data());
    const std::size_t m = n - 1 - i;
    std::size_t k = 0;
    for (; k + 4 <= m; k += 4) {
      ++c0[bins[k]];
      ++c1[bins[k + 1]];
      ++c2[bins[k + 2]];
      ++c3[bins[k + 3]];
    }
    for (; k < m; ++k)
      ++c0[bins[k]];
  }
  for (int b = 0; b < kAdBins; ++b) {
    counts[b] = std::uint64_t{c0[b]} + c1[b] + c2[b] + c3[b];
  }
}

// Row ranges [bounds[t], bounds[t + 1]) of about equal pair counts: row i holds n - 1 - i pairs.
std::vector<std::size_t> balancedRows(std::size_t n, std::size_t parts) {
  const std::size_t rows = n - 1;
  const std::uint64_t total = static_cast<std::uint64_t>(n) * (n - 1) / 2;
  std::vector<std::size_t> bounds(parts + 1, rows);
  bounds[0] = 0;
  std::uint64_t done = 0;
  std::size_t row = 0;
  for (std::size_t t = 1; t < parts; ++t) {
    const std::uint64_t target = total * t / parts;
    while (row < rows && done < target) {
      done += n - 1 - row;
      ++row;
    }
    bounds[t] = row;
  }
  return bounds;
}

int resolveThreads(int threads) {
  if (threads > 0) return threads;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

Status checkOptions(const AdOptions& o) {
  if (o.samples < 2 || o.samples > kAdMaxPoints) {
    return makeError(ErrorCode::kInvalidArgument, "AD options: samples " +
                                                      std::to_string(o.samples) + " outside [2, " +
                                                      std::to_string(kAdMaxPoints) + "]");
  }
  if (o.resolution < 16 || o.resolution > 512) {
    return makeError(
        ErrorCode::kInvalidArgument,
        "AD options: resolution " + std::to_string(o.resolution) + " outside [16, 512]");
  }
  if (o.threads < 0) {
    return makeError(ErrorCode::kInvalidArgument,
                     "AD options: threads " + std::to_string(o.threads) + " is negative");
  }
  return Status::Ok();
}

}  // namespace

Result<AdHistogram> computeAdHistogram(std::span<const glm::dvec3> positions,
                                       std::span<const glm::dvec3> normals, int threads) {
  const std::size_t n = positions.size();
  if (n < 2) {
    return makeError(ErrorCode::kInvalidArgument,
                     "AD histogram: " + std::to_string(n) + " points (at least 2 needed)");
  }
  if (n > static_cast<std::size_t>(kAdMaxPoints)) {
    return makeError(ErrorCode::kInvalidArgument, "AD histogram: " + std::to_string(n) +
                                                      " points (at most " +
                                                      std::to_string(kAdMaxPoints) + ")");
  }
  if (normals.size() != n) {
    return makeError(ErrorCode::kInvalidArgument,
                     "AD histogram: " + std::to_string(normals.size()) + " normals for " +
                         std::to_string(n) + " positions");
  }
  if (threads < 0) {
    return makeError(ErrorCode::kInvalidArgument,
                     "AD histogram: threads " + std::to_string(threads) + " is negative");
  }
  auto finite = [](const glm::dvec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite(positions[i])) {
      return makeError(ErrorCode::kInvalidArgument,
                       "AD histogram: position " + std::to_string(i) + " is not finite");
    }
    if (!finite(normals[i])) {
      return makeError(ErrorCode::kInvalidArgument,
                       "AD histogram: normal " + std::to_string(i) + " is not finite");
    }
  }

  try {
    SoaPoints s;
    for (std::vector<float>* v : {&s.px, &s.py, &s.pz, &s.nx, &s.ny, &s.nz})
      v->resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      s.px[i] = toFloat(positions[i].x);
      s.py[i] = toFloat(positions[i].y);
      s.pz[i] = toFloat(positions[i].z);
      s.nx[i] = toFloat(normals[i].x);
      s.ny[i] = toFloat(normals[i].y);
      s.nz[i] = toFloat(normals[i].z);
    }

    const std::size_t parts =
        std::min<std::size_t>(static_cast<std::size_t>(resolveThreads(threads)), n - 1);
    const std::vector<std::size_t> bounds = balancedRows(n, parts);
    std::vector<Counts> counts(parts);
    {
      std::vector<std::jthread> workers;
      workers.reserve(parts - 1);
      for (std::size_t t = 1; t < parts; ++t) {
        workers.emplace_back([&, t] { countRows(s, bounds[t], bounds[t + 1], counts[t]); });
      }
      countRows(s, bounds[0], bounds[1], counts[0]);
    }  // joins

    // Each unordered pair stands for two ordered ones: bin = 2 c / (n (n - 1)) = c / pairs.
    const double pairs = static_cast<double>(n) * static_cast<double>(n - 1) / 2.0;
    AdHistogram h;
    h.bins.resize(kAdBins);
    for (int b = 0; b < kAdBins; ++b) {
      std::uint64_t c = 0;
      for (const Counts& part : counts)
        c += part[b];
      h.bins[b] = static_cast<float>(static_cast<double>(c) / pairs);
    }
    return h;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "AD histogram: out of memory");
  } catch (const std::system_error& e) {
    return makeError(ErrorCode::kInternal,
                     std::string("AD histogram: cannot start a thread: ") + e.what());
  }
}

double adDistance(const AdHistogram& a, const AdHistogram& b) {
  if (a.bins.size() != static_cast<std::size_t>(kAdBins) ||
      b.bins.size() != static_cast<std::size_t>(kAdBins)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double sum = 0.0;
  for (int x = 0; x < kAdDistanceBins; ++x) {
    // Four independent partial sums (bins y = 4m + lane), added in a fixed order: the same result
    // on every platform, and no chain of 32 dependent additions.
    double lane[4] = {0.0, 0.0, 0.0, 0.0};
    const std::size_t at = static_cast<std::size_t>(x) * kAdAngleBins;
    for (int y = 0; y < kAdAngleBins; y += 4) {
      for (int k = 0; k < 4; ++k) {
        const double d =
            static_cast<double>(a.bins[at + y + k]) - static_cast<double>(b.bins[at + y + k]);
        lane[k] += d * d;
      }
    }
    sum += std::sqrt((lane[0] + lane[1]) + (lane[2] + lane[3]));
  }
  return sum;
}

Result<AdHistogram> meshAdHistogram(const mesh::TriangleMesh& mesh,
                                    const implicit::ModelTransform& transform,
                                    const AdOptions& options) {
  COAB_TRY(checkOptions(options));
  Result<abstraction::PointSet> points =
      abstraction::sampleSurface(mesh, transform, options.samples, options.seed);
  if (!points.ok()) return points.error().withContext("AD histogram of a mesh");
  return computeAdHistogram(points->positions, points->normals, options.threads);
}

Result<AdHistogram> levelAdHistogram(const implicit::Spectrum& spectrum, int level,
                                     const AdOptions& options) {
  COAB_TRY(checkOptions(options));
  const std::string context = "AD histogram of level " + std::to_string(level);
  Result<implicit::AbstractionGeometry> geometry = implicit::geometryAtLevel(spectrum, level);
  if (!geometry.ok()) return geometry.error().withContext(context);
  Result<abstraction::PointSet> points = abstraction::sampleGeometrySurface(
      *geometry, options.resolution, options.samples, options.seed, options.threads);
  if (!points.ok()) return points.error().withContext(context);
  // Normals from grad F, not from the marching-cubes triangles: on a slanted face the triangles
  // form a staircase whose normals scatter over the angle bins, and that scatter, not the shape,
  // dominated the distance to the original's histogram (docs/COABSTRACTION.md: identity matching
  // on the chairs went from 0.3 to 0.6 with this change).
  for (std::size_t k = 0; k < points->size(); ++k) {
    glm::dvec3 gradient(0.0);
    geometry->evaluate(points->positions[k], &gradient);
    const double length = glm::length(gradient);
    if (length > 0.0 && std::isfinite(length)) points->normals[k] = gradient / length;
  }
  return computeAdHistogram(points->positions, points->normals, options.threads);
}

}  // namespace coab::coabstraction
