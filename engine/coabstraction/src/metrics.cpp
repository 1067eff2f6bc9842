// Identity and consistency metrics (metrics.h).
#include "coab/coabstraction/metrics.h"

#include <cassert>
#include <cmath>

namespace coab::coabstraction {

std::vector<int> nearestOriginals(std::span<const AdHistogram> abstractions,
                                  std::span<const AdHistogram> originals) {
  std::vector<int> nearest(abstractions.size(), -1);
  for (std::size_t i = 0; i < abstractions.size(); ++i) {
    double best = 0.0;
    for (std::size_t j = 0; j < originals.size(); ++j) {
      const double d = adDistance(abstractions[i], originals[j]);
      if (nearest[i] < 0 || d < best) {
        best = d;
        nearest[i] = static_cast<int>(j);
      }
    }
  }
  return nearest;
}

double identityAccuracy(std::span<const AdHistogram> abstractions,
                        std::span<const AdHistogram> originals) {
  assert(abstractions.size() == originals.size() && !abstractions.empty());
  const std::vector<int> nearest = nearestOriginals(abstractions, originals);
  int hits = 0;
  for (std::size_t i = 0; i < nearest.size(); ++i)
    hits += nearest[i] == static_cast<int>(i) ? 1 : 0;
  return static_cast<double>(hits) / static_cast<double>(nearest.size());
}

double standardDeviation(std::span<const double> values) {
  if (values.size() < 2) return 0.0;
  double mean = 0.0;
  for (double v : values)
    mean += v;
  mean /= static_cast<double>(values.size());
  double sum = 0.0;
  for (double v : values)
    sum += (v - mean) * (v - mean);
  return std::sqrt(sum / static_cast<double>(values.size()));
}

}  // namespace coab::coabstraction
