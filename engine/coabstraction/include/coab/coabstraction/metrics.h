// Quality metrics of a co-abstraction (DESIGN.md section 9: the paper's user study of section 4.2,
// made automatic).
//
// Identity preservation (paper figure 13a-b): each model's abstraction is matched to the original
// whose AD histogram is nearest (eq. 7's D, ad_histogram.h); the accuracy is the fraction of
// models matched to their own original. Ties go to the lowest index, so a tie with another model
// counts as a miss unless the model itself comes first. Measured for the chosen levels and for the
// fully abstracted set (level 1 of every model).
//
// Consistency (figure 13c-f): the spread of the chosen levels' individual entropies, as their
// population standard deviation (nats); 0 when every model carries the same information.
#pragma once

#include <span>
#include <vector>

#include "coab/coabstraction/ad_histogram.h"

namespace coab::coabstraction {

// For each abstraction, the index of the nearest original (lowest index on ties). Every histogram
// non-empty; sizes may differ (k abstractions against m originals).
std::vector<int> nearestOriginals(std::span<const AdHistogram> abstractions,
                                  std::span<const AdHistogram> originals);

// The fraction of abstractions i whose nearest original is i (the same number of each, >= 1).
double identityAccuracy(std::span<const AdHistogram> abstractions,
                        std::span<const AdHistogram> originals);

// Population standard deviation of `values` (0 for fewer than 2 values).
double standardDeviation(std::span<const double> values);

}  // namespace coab::coabstraction
