// Angle-distance (AD) shape histograms (R. Ohbuchi, T. Minamitani, T. Takei, "Shape-similarity
// search of 3D models by using enhanced shape functions", IJCAT 2005), the shape signature of the
// paper's relative entropy (section 4.1, eq. 7; DESIGN.md section 6).
//
// A histogram is computed from kAdSamples area-uniform surface samples with unit normals, in the
// model's normalized frame (box diagonal 1): for every ordered pair (i, j), i != j, of samples,
// the distance |p_i - p_j| (over the diagonal, which is 1) goes into one of kAdDistanceBins equal
// bins over [0, 1] and |n_i . n_j| into one of kAdAngleBins equal bins over [0, 1]; values at or
// beyond the upper end go into the last bin (an abstraction can reach slightly outside the
// model's box). The counts are then divided by their total, so the bins sum to 1. Self pairs are
// left out: they carry no shape and would put the same mass into bin (0, last) of every histogram.
//
// Counting is exact (integer counts per thread, summed), so a histogram does not depend on the
// thread count: the same inputs give the same bits for threads = 1, 2, 3, ... Each unordered pair
// i < j is computed once, in float (positions and normals are rounded to float32 first), and
// counted for both of its ordered pairs, which share the bin; so every bin is a multiple of
// 1 / (n (n - 1) / 2) for n points. Cost: n (n - 1) / 2 pair evaluations (about 2.1 million for
// kAdSamples), split over the threads in row ranges of equal pair counts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "coab/core/result.h"
#include "coab/implicit/spectrum.h"
#include "coab/mesh/triangle_mesh.h"

namespace coab::coabstraction {

inline constexpr int kAdSamples = 2048;
inline constexpr int kAdDistanceBins = 128;
inline constexpr int kAdAngleBins = 32;
inline constexpr int kAdBins = kAdDistanceBins * kAdAngleBins;
// Changes whenever the histograms of the same input change (part of the spectrum cache key):
// 2 = level normals from grad F.
inline constexpr int kAdMethodVersion = 2;
inline constexpr int kAdMaxPoints = 65536;

// bins[x * kAdAngleBins + y]: distance bin x, angle bin y. Either empty (no histogram) or kAdBins
// values summing to 1 (within float rounding).
struct AdHistogram {
  std::vector<float> bins;

  bool empty() const { return bins.empty(); }
  float at(int distance_bin, int angle_bin) const {
    return bins[static_cast<std::size_t>(distance_bin) * kAdAngleBins + angle_bin];
  }
};

// The histogram of oriented points (positions in a frame of box diagonal 1, normals of unit
// length; a zero normal counts as angle bin 0 with every other normal). 2..kAdMaxPoints points.
// Coordinates beyond +-1e30 are clamped there (a pair with one is far past distance 1 anyway).
// threads: 0 = hardware concurrency; at most n - 1 are used. Errors: kInvalidArgument (fewer than
// 2 or more than kAdMaxPoints points, sizes that differ, a non-finite coordinate, threads < 0);
// kLimitExceeded (out of memory); kInternal (a thread could not be started).
Result<AdHistogram> computeAdHistogram(std::span<const glm::dvec3> positions,
                                       std::span<const glm::dvec3> normals, int threads = 0);

// The denominator of eq. 7: D(h_a, h_b) = sum over distance bins x of
//   sqrt(sum over angle bins y of (h_a(x, y) - h_b(x, y))^2),
// computed in double. D is a metric (a sum of Euclidean norms of row differences); for histograms
// that sum to 1 it lies in [0, 2] (each row term is at most the row's mass in a plus that in b).
// Cost: kAdBins operations. Both must hold kAdBins bins; otherwise the result is NaN.
double adDistance(const AdHistogram& a, const AdHistogram& b);

// Checked by meshAdHistogram and levelAdHistogram: kInvalidArgument naming the option.
struct AdOptions {
  int samples = kAdSamples;  // [2, kAdMaxPoints]
  int resolution = 96;       // tessellation of a level: cells on the longest side [16, 512]
  std::uint64_t seed = 1;    // sample positions (any value)
  int threads = 0;           // >= 0; 0 = hardware concurrency
};

// The histogram of a mesh in the normalized frame of `transform` (abstraction::sampleSurface with
// options.samples points and options.seed; normals are the sampled triangles'). Errors: invalid
// options; those of sampleSurface and computeAdHistogram.
Result<AdHistogram> meshAdHistogram(const mesh::TriangleMesh& mesh,
                                    const implicit::ModelTransform& transform,
                                    const AdOptions& options = {});

// The histogram of level `level` (1..levelCount()) of a spectrum: the level is tessellated
// (implicit::tessellate at options.resolution) in the normalized frame and sampled
// (abstraction::sampleTriangles, options.samples points, options.seed); each sample's normal is
// the normalized gradient of F there (the triangle's normal where the gradient vanishes), since
// marching-cubes triangles on slanted faces form a staircase whose normals would scatter over the
// angle bins. The tessellation is not reordered and computes no vertex normals. Errors: invalid
// options; those of geometryAtLevel, tessellate (kEmpty: no surface at this resolution),
// sampleTriangles, each prefixed "AD histogram of level N".
Result<AdHistogram> levelAdHistogram(const implicit::Spectrum& spectrum, int level,
                                     const AdOptions& options = {});

}  // namespace coab::coabstraction
